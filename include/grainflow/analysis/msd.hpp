#pragma once
// Mean square displacement per species from the reference time, and trajectories of chosen ids.
#include <grainflow/analysis/csv.hpp>
#include <grainflow/analysis/id_map.hpp>
#include <grainflow/concepts/analyser.hpp>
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

private:
    std::vector<std::uint64_t> chosen_;
    detail::IdMap map_;
    std::vector<double> times_;
    std::vector<std::vector<Vec3>> paths_;
};

static_assert(ParticleAnalyser<MeanSquareDisplacement>);
static_assert(ParticleAnalyser<Trajectories>);

}  // namespace grainflow::analysis
