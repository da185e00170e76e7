#pragma once
// Coordination-number distribution per species.
#include <grainflow/analysis/csv.hpp>
#include <grainflow/concepts/analyser.hpp>
#include <grainflow/particles/particle_set.hpp>
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <iterator>
#include <vector>

namespace grainflow::analysis {

/// Distribution of `particles.coordination_number` (particle-particle contacts of the last force
/// evaluation, walls not counted) per species and over all particles, at each sample.
/// Bins are the integers 0, 1, 2, ... (width 1), so the PDF is the probability of each count and
/// sums to 1 over the bins: pdf(c) = (particles with c contacts) / (particles).
class CoordinationNumber {
public:
    static constexpr std::string_view name = "coordination_number";
    static constexpr std::uint32_t all = static_cast<std::uint32_t>(-1);  ///< "every species"

    struct Sample {
        double time = 0.0;
        /// counts[s][c]: particles of species s with c contacts; the last row is all species.
        std::vector<std::vector<std::uint64_t>> counts;
    };

    void sample(double time, const particles::ParticleSet& p) {
        std::uint32_t species = 0, max_cn = 0;
        for (std::size_t i = 0; i < p.size(); ++i) {
            species = std::max(species, p.species[i] + 1);
            max_cn = std::max(max_cn, p.coordination_number[i]);
        }
        Sample s{time, std::vector<std::vector<std::uint64_t>>(species + 1, std::vector<std::uint64_t>(max_cn + 1, 0))};
        for (std::size_t i = 0; i < p.size(); ++i) {
            ++s.counts[p.species[i]][p.coordination_number[i]];
            ++s.counts[species][p.coordination_number[i]];
        }
        species_ = std::max<std::size_t>(species_, species);
        samples_.push_back(std::move(s));
    }

    const std::vector<Sample>& samples() const { return samples_; }
    std::size_t species_count() const { return species_; }

    /// PDF over c = 0..max of sample k for species s (or `all`).
    std::vector<double> pdf(std::size_t k, std::uint32_t s = all) const {
        const auto& row = this->row(k, s);
        std::uint64_t n = 0;
        for (auto c : row) n += c;
        std::vector<double> out(row.size(), 0.0);
        if (n)
            for (std::size_t c = 0; c < row.size(); ++c) out[c] = static_cast<double>(row[c]) / static_cast<double>(n);
        return out;
    }
    /// Mean coordination number of sample k for species s (or `all`); 0 for no particle.
    double mean(std::size_t k, std::uint32_t s = all) const {
        const auto& row = this->row(k, s);
        double sum = 0.0;
        std::uint64_t n = 0;
        for (std::size_t c = 0; c < row.size(); ++c) {
            sum += static_cast<double>(c) * static_cast<double>(row[c]);
            n += row[c];
        }
        return n ? sum / static_cast<double>(n) : 0.0;
    }

    /// Long format: time_s,species,coordination_number,count,pdf; species "all" for every species.
    void write_csv(const std::filesystem::path& path) const {
        detail::CsvFile f(path, "time_s,species,coordination_number,count,pdf");
        for (std::size_t k = 0; k < samples_.size(); ++k) {
            const auto& s = samples_[k];
            for (std::size_t sp = 0; sp < s.counts.size(); ++sp) {
                const bool is_all = sp + 1 == s.counts.size();
                const auto p = pdf(k, is_all ? all : static_cast<std::uint32_t>(sp));
                for (std::size_t c = 0; c < s.counts[sp].size(); ++c) {
                    f << s.time << ',';
                    if (is_all) f << "all"; else f << sp;
                    f << ',' << c << ',' << s.counts[sp][c] << ',' << p[c] << '\n';
                }
            }
        }
        f.close();
    }

    /// Restart state (core/state.hpp): every sample and the species count. A sample's rows are
    /// stored one after the other (species rows, then all), with the sample's time and row count.
    template <class V>
    void visit_state(V&& v) {
        std::vector<double> times;
        std::vector<std::uint64_t> rows;
        std::vector<std::vector<std::uint64_t>> counts;
        for (const auto& s : samples_) {
            times.push_back(s.time);
            rows.push_back(s.counts.size());
            counts.insert(counts.end(), s.counts.begin(), s.counts.end());
        }
        v("species", species_);
        v("sample_times", times);
        v("sample_rows", rows);
        v("counts", counts);
        // Re-join the samples (a writer gets back what it wrote).
        std::uint64_t total = 0;
        bool ok = rows.size() == times.size();
        for (auto r : rows) {
            total += r;
            ok = ok && r > 0;
        }
        if (!ok || total != counts.size())
            grainflow::detail::fail("coordination number: the checkpoint holds {} sample times, {} row counts and {} "
                                    "rows that do not fit together: it is damaged",
                                    times.size(), rows.size(), counts.size());
        samples_.resize(times.size());
        auto next = counts.begin();
        for (std::size_t k = 0; k < times.size(); ++k) {
            const auto end = next + static_cast<std::ptrdiff_t>(rows[k]);
            samples_[k].time = times[k];
            samples_[k].counts.assign(std::make_move_iterator(next), std::make_move_iterator(end));
            next = end;
        }
    }

private:
    const std::vector<std::uint64_t>& row(std::size_t k, std::uint32_t s) const {
        const auto& c = samples_.at(k).counts;
        if (s == all) return c.back();
        if (s + 1 >= c.size())
            grainflow::detail::fail("coordination number: species {} is not present (species 0..{})", s,
                                    c.size() >= 2 ? c.size() - 2 : 0);
        return c[s];
    }

    std::size_t species_ = 0;
    std::vector<Sample> samples_;
};

static_assert(ParticleAnalyser<CoordinationNumber>);

}  // namespace grainflow::analysis
