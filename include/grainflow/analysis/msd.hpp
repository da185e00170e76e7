#pragma once
// Mean square displacement per species from the reference time, and trajectories of chosen ids.
#include <grainflow/analysis/csv.hpp>
#include <grainflow/analysis/id_map.hpp>
#include <grainflow/concepts/analyser.hpp>
#include <grainflow/core/error.hpp>
#include <grainflow/core/state.hpp>
#include <grainflow/particles/particle_set.hpp>
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace grainflow::analysis {

/// MSD_k(t) = 1/N_k sum_{i in k} |x_i(t) - x_i(t0)|^2 per species k (the reference study's
/// definition), with t0 the time of the first sample (call it at t = 0, or `set_reference`).
/// Particles are matched by `id`, so re-sorting the arrays between samples changes nothing. The
/// species of a particle is its species at t0. A particle missing at a later sample (lost) is left
/// out of that sample's mean, and the count used is reported; particles created after t0 are
/// ignored.
class MeanSquareDisplacement {
public:
    static constexpr std::string_view name = "msd";

    struct Sample {
        double time = 0.0;
        std::vector<double> msd;          ///< per species, m^2
        std::vector<std::size_t> count;   ///< particles of the species found
    };

    void set_reference(double time, const particles::ParticleSet& p) {
        t0_ = time;
        ids_.assign(p.id);
        x0_ = p.position;
        species0_ = p.species;
        species_count_ = 0;
        for (auto s : p.species) species_count_ = std::max<std::size_t>(species_count_, s + 1);
        sum_.assign(species_count_, 0.0);
        n_.assign(species_count_, 0);
        has_reference_ = true;
        samples_.clear();
    }

    void sample(double time, const particles::ParticleSet& p) {
        if (!has_reference_) set_reference(time, p);
        std::fill(sum_.begin(), sum_.end(), 0.0);
        std::fill(n_.begin(), n_.end(), 0);
        for (std::size_t i = 0; i < p.size(); ++i) {
            const std::uint32_t k = ids_[p.id[i]];
            if (k == detail::IdMap::none) continue;
            const std::uint32_t s = species0_[k];
            sum_[s] += (p.position[i] - x0_[k]).squaredNorm();
            ++n_[s];
        }
        Sample out{time, std::vector<double>(species_count_), n_};
        for (std::size_t s = 0; s < species_count_; ++s)
            out.msd[s] = n_[s] ? sum_[s] / static_cast<double>(n_[s]) : std::numeric_limits<double>::quiet_NaN();
        samples_.push_back(std::move(out));
    }

    bool has_reference() const { return has_reference_; }
    double reference_time() const { return t0_; }
    std::size_t species_count() const { return species_count_; }
    const std::vector<Sample>& samples() const { return samples_; }
    /// MSD of species s at the last sample (NaN before any sample).
    double final_msd(std::uint32_t s) const {
        return samples_.empty() || s >= species_count_ ? std::numeric_limits<double>::quiet_NaN()
                                                       : samples_.back().msd[s];
    }

    /// Columns: time_s, then msd_species_<k>_m2 for each species.
    void write_csv(const std::filesystem::path& path) const {
        std::string header = "time_s";
        for (std::size_t s = 0; s < species_count_; ++s) header += fmt::format(",msd_species_{}_m2", s);
        detail::CsvFile f(path, header);
        for (const auto& smp : samples_) {
            f << smp.time;
            for (double v : smp.msd) f << ',' << v;
            f << '\n';
        }
        f.close();
    }

    /// Restart state (core/state.hpp): the reference (time, id map, positions and species at t0,
    /// species count) and every sample, stored as the sample times and one row per sample of
    /// MSDs and of counts. The per-species sums are scratch, re-sized in `after_restore`.
    template <class V>
    void visit_state(V&& v) {
        v("has_reference", has_reference_);
        v("reference/time", t0_);
        state::visit_nested(v, "reference/ids", ids_);
        v("reference/position", x0_);
        v("reference/species", species0_);
        v("species", species_count_);
        std::vector<double> times;
        std::vector<std::vector<double>> msd;
        std::vector<std::vector<std::size_t>> count;
        for (const auto& s : samples_) {
            times.push_back(s.time);
            msd.push_back(s.msd);
            count.push_back(s.count);
        }
        v("sample_times", times);
        v("sample_msd", msd);
        v("sample_count", count);
        // Re-join the samples (a writer gets back what it wrote).
        if (msd.size() != times.size() || count.size() != times.size())
            grainflow::detail::fail("mean square displacement: the checkpoint holds {} sample times, {} MSD rows and "
                                    "{} count rows: it is damaged",
                                    times.size(), msd.size(), count.size());
        samples_.resize(times.size());
        for (std::size_t k = 0; k < times.size(); ++k)
            samples_[k] = {times[k], std::move(msd[k]), std::move(count[k])};
    }
    /// After visit_state restored the state: checks that the reference and the samples fit
    /// together, and re-sizes the per-species sums.
    void after_restore() {
        bool ok = x0_.size() == species0_.size() && ids_.slots_below(x0_.size());
        for (auto s : species0_) ok = ok && s < species_count_;
        for (const auto& s : samples_) ok = ok && s.msd.size() == species_count_ && s.count.size() == species_count_;
        if (!ok)
            grainflow::detail::fail("mean square displacement: the checkpoint's reference ({} positions, {} species "
                                    "labels of {} species) and samples do not fit together: it is damaged",
                                    x0_.size(), species0_.size(), species_count_);
        sum_.assign(species_count_, 0.0);
        n_.assign(species_count_, 0);
    }

private:
    bool has_reference_ = false;
    double t0_ = 0.0;
    detail::IdMap ids_;
    std::vector<Vec3> x0_;
    std::vector<std::uint32_t> species0_;
    std::size_t species_count_ = 0;
    std::vector<double> sum_;
    std::vector<std::size_t> n_;
    std::vector<Sample> samples_;
};

/// Positions of chosen particles (by id) at every sample. A chosen id absent at a sample gets a
/// NaN position.
class Trajectories {
public:
    static constexpr std::string_view name = "trajectories";

    explicit Trajectories(std::vector<std::uint64_t> ids) : chosen_(std::move(ids)) {
        map_.assign(chosen_);
        paths_.resize(chosen_.size());
    }

    void sample(double time, const particles::ParticleSet& p) {
        times_.push_back(time);
        const Vec3 nan = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
        for (auto& path : paths_) path.push_back(nan);
        for (std::size_t i = 0; i < p.size(); ++i) {
            const std::uint32_t k = map_[p.id[i]];
            if (k != detail::IdMap::none) paths_[k].back() = p.position[i];
        }
    }

    const std::vector<std::uint64_t>& ids() const { return chosen_; }
    const std::vector<double>& times() const { return times_; }
    /// Positions of the k-th chosen id, one per sample.
    const std::vector<Vec3>& path(std::size_t k) const { return paths_.at(k); }

    /// Long format: time_s,id,x_m,y_m,z_m, one row per sample and id.
    void write_csv(const std::filesystem::path& path) const {
        detail::CsvFile f(path, "time_s,id,x_m,y_m,z_m");
        for (std::size_t t = 0; t < times_.size(); ++t)
            for (std::size_t k = 0; k < chosen_.size(); ++k) {
                const Vec3& x = paths_[k][t];
                f << times_[t] << ',' << chosen_[k] << ',' << x.x() << ',' << x.y() << ',' << x.z() << '\n';
            }
        f.close();
    }

    /// Restart state (core/state.hpp): the sample times and the path of every chosen id. The
    /// ids are given at construction.
    template <class V>
    void visit_state(V&& v) {
        v("times", times_);
        v("paths", paths_);
    }
    /// After visit_state restored the state: checks the paths against the chosen ids and the
    /// sample times.
    void after_restore() {
        bool ok = paths_.size() == chosen_.size();
        for (const auto& path : paths_) ok = ok && path.size() == times_.size();
        if (!ok)
            grainflow::detail::fail("trajectories: the checkpoint holds {} paths for {} sample times, this run "
                                    "follows {} ids; restart with the ids of the run that wrote it",
                                    paths_.size(), times_.size(), chosen_.size());
    }

private:
    std::vector<std::uint64_t> chosen_;
    detail::IdMap map_;
    std::vector<double> times_;
    std::vector<std::vector<Vec3>> paths_;
};

static_assert(ParticleAnalyser<MeanSquareDisplacement>);
static_assert(ParticleAnalyser<Trajectories>);

}  // namespace grainflow::analysis
