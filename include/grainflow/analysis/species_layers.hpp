#pragma once
// Where each species sits in a layered bed: the bottom and the top of each species' layer and the
// mixed zone between a lower and an upper species, from the cross-section-averaged
// solids-fraction profile of each species (the rule of BedHeight applied per species).
#include <grainflow/analysis/bed_height.hpp>
#include <grainflow/analysis/csv.hpp>
#include <grainflow/concepts/analyser.hpp>
#include <grainflow/core/error.hpp>
#include <grainflow/geometry/column.hpp>
#include <grainflow/particles/particle_set.hpp>
#include <fmt/core.h>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

namespace grainflow::analysis {

/// Per sample, over slabs of the column's height: the total bed height (BedHeight's
/// highest-crossing rule on the total profile), and for each species s its layer's top (the same
/// rule on that species' own profile phi_s) and bottom (the mirror rule from below: the lowest
/// height where phi_s rises through the threshold, 0 when it starts at the floor). The mixed zone
/// is where the lower species' layer reaches above the upper species' bottom: its thickness is
/// max(0, top(lower) - bottom(upper)). The reference study's bed: species 1 (4 mm, large) below
/// species 0 (3 mm, small); the Khan et al. case: 8 mm below 3 mm.
class SpeciesLayers {
public:
    static constexpr std::string_view name = "species_layers";
    struct Params {
        std::uint32_t species = 2;        ///< species 0 .. species - 1 are profiled
        std::uint32_t lower_species = 1;  ///< the species settled below (the large beads)
        std::uint32_t upper_species = 0;  ///< the species above it
        double slab = 1.5e-3;             ///< slab thickness (m), rounded to divide the column height
        double threshold = 0.05;          ///< solids fraction at a layer's edge
        double t_start = 0.0;             ///< averaging window start (s)
    };
    struct Sample {
        double time = 0.0;
        double total_height = 0.0;
        std::vector<double> bottom, top;  ///< per species (m)
        double mixed_zone = 0.0;          ///< m
    };

    SpeciesLayers(const geometry::Column& column, Params p) : area_(column.cross_section_area()), height_(column.height()), p_(p) {
        if (p.species < 1 || p.species > 64)
            grainflow::detail::fail("species layers: {} species given; give 1 to 64", p.species);
        if (p.lower_species >= p.species || p.upper_species >= p.species)
            grainflow::detail::fail("species layers: lower species {} and upper species {} must be below the species "
                                    "count {}",
                                    p.lower_species, p.upper_species, p.species);
        require_in_range("species layer slab", p.slab, 1e-6, height_, false, "Give the slab thickness in m, e.g. half the smallest diameter");
        require_in_range("species layer threshold", p.threshold, 0.0, 1.0, true, "Give a solids fraction, e.g. 0.05");
        bins_ = static_cast<std::size_t>(std::ceil(height_ / p.slab));
        z_.resize(bins_);
        for (std::size_t k = 0; k < bins_; ++k) z_[k] = (static_cast<double>(k) + 0.5) * height_ / static_cast<double>(bins_);
    }

    const Params& params() const { return p_; }

    /// The layers of one profile per species (`profiles[s * bins + k]`, the layout of
    /// solids_fraction_profiles_by_species) at heights z (slab centres).
    static Sample evaluate(std::span<const double> z, std::span<const double> profiles, const Params& p) {
        const std::size_t bins = z.size();
        if (profiles.size() != bins * p.species)
            grainflow::detail::fail("species layers: {} profile values for {} heights and {} species", profiles.size(),
                                    bins, p.species);
        Sample s;
        std::vector<double> total(bins, 0.0);
        s.bottom.resize(p.species);
        s.top.resize(p.species);
        const BedHeight::Params rule{.threshold = p.threshold};
        for (std::uint32_t sp = 0; sp < p.species; ++sp) {
            const auto phi = profiles.subspan(sp * bins, bins);
            for (std::size_t k = 0; k < bins; ++k) total[k] += phi[k];
            s.top[sp] = BedHeight::evaluate(z, phi, rule);
            s.bottom[sp] = bottom_of(z, phi, p.threshold);
        }
        s.total_height = BedHeight::evaluate(z, total, rule);
        // One species (lower = upper, as a program sets for a monodisperse bed): nothing to mix.
        s.mixed_zone = p.lower_species == p.upper_species
                           ? 0.0
                           : std::max(0.0, s.top[p.lower_species] - s.bottom[p.upper_species]);
        return s;
    }

    /// Profiles the particles and records their layers at `time`.
    void sample(double time, const particles::ParticleSet& p) {
        solids_fraction_profiles_by_species(p, area_, 0.0, height_, bins_, p_.species, profiles_);
        Sample s = evaluate(z_, profiles_, p_);
        s.time = time;
        samples_.push_back(std::move(s));
    }

    const std::vector<Sample>& samples() const { return samples_; }

    /// Means over the window (t >= t_start): total height, per species bottom and top, mixed zone;
    /// NaN where there is no sample.
    Sample mean() const {
        Sample m;
        m.time = p_.t_start;
        m.bottom.assign(p_.species, 0.0);
        m.top.assign(p_.species, 0.0);
        std::size_t n = 0;
        for (const auto& s : samples_) {
            if (s.time < p_.t_start - 1e-12) continue;
            ++n;
            m.total_height += s.total_height;
            m.mixed_zone += s.mixed_zone;
            for (std::uint32_t sp = 0; sp < p_.species; ++sp) {
                m.bottom[sp] += s.bottom[sp];
                m.top[sp] += s.top[sp];
            }
        }
        const double scale = n ? 1.0 / static_cast<double>(n) : NAN;
        m.total_height *= scale;
        m.mixed_zone *= scale;
        for (std::uint32_t sp = 0; sp < p_.species; ++sp) {
            m.bottom[sp] *= scale;
            m.top[sp] *= scale;
        }
        return m;
    }

    void write_csv(const std::filesystem::path& path) const {
        std::string header = "time_s,total_height_m";
        for (std::uint32_t sp = 0; sp < p_.species; ++sp) header += fmt::format(",bottom_m_{0},top_m_{0}", sp);
        header += ",mixed_zone_m";
        detail::CsvFile f(path, header);
        for (const auto& s : samples_) {
            f << s.time << ',' << s.total_height;
            for (std::uint32_t sp = 0; sp < p_.species; ++sp) f << ',' << s.bottom[sp] << ',' << s.top[sp];
            f << ',' << s.mixed_zone << '\n';
        }
        f.close();
    }

    /// Restart state: the recorded series, flattened (time, total, bottoms, tops, mixed per sample).
    template <class V>
    void visit_state(V&& v) {
        std::vector<double> flat;
        const std::size_t width = 3 + 2 * static_cast<std::size_t>(p_.species);
        for (const auto& s : samples_) {
            flat.insert(flat.end(), {s.time, s.total_height, s.mixed_zone});
            flat.insert(flat.end(), s.bottom.begin(), s.bottom.end());
            flat.insert(flat.end(), s.top.begin(), s.top.end());
        }
        v("samples", flat);
        if (flat.size() % width != 0)
            grainflow::detail::fail("species layers: the checkpoint holds {} values, not a whole number of samples of {}: "
                                    "it is damaged or from another species count",
                                    flat.size(), width);
        samples_.clear();
        for (std::size_t i = 0; i < flat.size(); i += width) {
            Sample s;
            s.time = flat[i];
            s.total_height = flat[i + 1];
            s.mixed_zone = flat[i + 2];
            s.bottom.assign(flat.begin() + static_cast<std::ptrdiff_t>(i + 3), flat.begin() + static_cast<std::ptrdiff_t>(i + 3 + p_.species));
            s.top.assign(flat.begin() + static_cast<std::ptrdiff_t>(i + 3 + p_.species), flat.begin() + static_cast<std::ptrdiff_t>(i + width));
            samples_.push_back(std::move(s));
        }
    }

private:
    /// The lowest height where phi rises through the threshold going up: the first sample k at or
    /// above it, interpolated between z[k - 1] and z[k]; 0 when the first slab is at it already, and
    /// the column's top sample's height when no slab reaches it (an absent species).
    static double bottom_of(std::span<const double> z, std::span<const double> phi, double t) {
        std::size_t k = 0;
        while (k < z.size() && !(phi[k] >= t)) ++k;
        if (k == 0) return 0.0;
        if (k == z.size()) return z.back();
        const double f = (t - phi[k - 1]) / (phi[k] - phi[k - 1]);
        return z[k - 1] + f * (z[k] - z[k - 1]);
    }

    double area_, height_;
    Params p_;
    std::size_t bins_ = 0;
    std::vector<double> z_, profiles_;
    std::vector<Sample> samples_;
};

static_assert(ParticleAnalyser<SpeciesLayers>);

}  // namespace grainflow::analysis
