#pragma once
// Bed height from a cross-section-averaged solids-fraction profile.
#include <grainflow/analysis/csv.hpp>
#include <grainflow/concepts/analyser.hpp>
#include <grainflow/core/error.hpp>
#include <grainflow/geometry/column.hpp>
#include <grainflow/particles/particle_set.hpp>
#include <algorithm>
#include <array>
#include <utility>
#include <cmath>
#include <span>
#include <vector>

namespace grainflow::analysis {

namespace detail {
/// Adds the volume of every sphere inside each horizontal slab [z_min + k dz, z_min + (k+1) dz)
/// (spherical caps, exact) to `slab_volume(i, k)`, for particle i and slab k < bins.
template <class Add>
void add_slab_volumes(std::span<const Vec3> position, std::span<const double> radius, double z_min, double z_max,
                      std::size_t bins, Add&& slab_volume) {
    if (!(z_max > z_min) || bins == 0)
        grainflow::detail::fail("solids fraction profile: range [{}, {}] m with {} bins is empty", z_min, z_max, bins);
    const double dz = (z_max - z_min) / static_cast<double>(bins);
    // Volume of the sphere (radius r, centre zc) below height z.
    auto below = [](double z, double zc, double r) {
        const double h = std::clamp(z - (zc - r), 0.0, 2.0 * r);
        return pi * h * h * (3.0 * r - h) / 3.0;
    };
    for (std::size_t i = 0; i < position.size(); ++i) {
        const double zc = position[i].z(), r = radius[i];
        const double a = std::max(zc - r, z_min), b = std::min(zc + r, z_max);
        if (!(b > a)) continue;
        const auto k0 = static_cast<std::size_t>((a - z_min) / dz);
        const auto k1 = std::min(static_cast<std::size_t>((b - z_min) / dz), bins - 1);
        for (std::size_t k = k0; k <= k1 && k < bins; ++k) {
            const double lo = z_min + static_cast<double>(k) * dz;
            slab_volume(i, k, below(lo + dz, zc, r) - below(lo, zc, r));
        }
    }
}
}  // namespace detail

/// Solids fraction of horizontal slabs [z_min + k dz, z_min + (k+1) dz) computed from the
/// particles: the exact volume of each sphere inside each slab (spherical caps), divided by
/// area * dz. Writes `bins` values into `out` (resized; reuse it to avoid allocation). The
/// cross-section average of the grid's solids fraction is the other source of a profile.
/// The spheres are given by their centres and radii (e.g. the first n of a particle set's).
inline void solids_fraction_profile(std::span<const Vec3> position, std::span<const double> radius, double area,
                                    double z_min, double z_max, std::size_t bins, std::vector<double>& out) {
    require_positive("cross-section area", area);
    out.assign(bins, 0.0);
    detail::add_slab_volumes(position, radius, z_min, z_max, bins,
                             [&](std::size_t, std::size_t k, double v) { out[k] += v; });
    const double dz = (z_max - z_min) / static_cast<double>(bins);
    for (double& v : out) v /= area * dz;
}
inline void solids_fraction_profile(const particles::ParticleSet& p, double area, double z_min, double z_max,
                                    std::size_t bins, std::vector<double>& out) {
    solids_fraction_profile(p.position, p.radius, area, z_min, z_max, bins, out);
}

/// The same per species: `out[s * bins + k]` is the solids fraction of species s in slab k, for
/// species 0 .. species - 1 (particles of other species are left out).
inline void solids_fraction_profiles_by_species(const particles::ParticleSet& p, double area, double z_min,
                                                double z_max, std::size_t bins, std::uint32_t species,
                                                std::vector<double>& out) {
    require_positive("cross-section area", area);
    out.assign(static_cast<std::size_t>(species) * bins, 0.0);
    detail::add_slab_volumes(p.position, p.radius, z_min, z_max, bins, [&](std::size_t i, std::size_t k, double v) {
        if (p.species[i] < species) out[p.species[i] * bins + k] += v;
    });
    const double dz = (z_max - z_min) / static_cast<double>(bins);
    for (double& v : out) v /= area * dz;
}

/// Bed height H_e from a solids-fraction profile alpha_s(z) given at strictly increasing heights
/// z (cell centres), with a threshold alpha_t (default 0.05):
///
/// - `Rule::highest_crossing` (default): the bed surface is the highest height where the profile
///   falls through alpha_t: take the highest sample k with alpha_s[k] >= alpha_t and interpolate
///   linearly between z[k] and z[k+1] to where alpha_s = alpha_t. Dense pockets above a void
///   (air bubbles) stay in the bed; a freeboard with a few splashed particles does not lift it
///   unless a whole cross-section layer reaches alpha_t.
/// - `Rule::lowest_crossing`: the first fall through alpha_t going up from the lowest sample at or
///   above alpha_t; an interior void then ends the bed.
/// A profile that reaches alpha_t at its top sample gives z of that sample; a profile nowhere at
/// alpha_t gives 0.
///
/// The threshold: the study writes "a threshold of alpha_s = 0.95". A solids fraction of 0.95 is
/// impossible for spheres (random close packing is ~0.64), so this is read as a fluid fraction of
/// 0.95, i.e. alpha_s = 0.05, the default here.
class BedHeight {
public:
    static constexpr std::string_view name = "bed_height";
    enum class Rule { highest_crossing, lowest_crossing };

    struct Params {
        double threshold = 0.05;  ///< solids fraction at the surface
        Rule rule = Rule::highest_crossing;
    };

    BedHeight() : BedHeight(Params{}) {}
    explicit BedHeight(Params p) : p_(p) {
        require_in_range("bed height solids-fraction threshold", p.threshold, 0.0, 1.0, true,
                         "Give a solids fraction, e.g. 0.05 (fluid fraction 0.95)");
    }

    /// The bed height of one profile.
    static double evaluate(std::span<const double> z, std::span<const double> alpha_s, const Params& p) {
        if (z.size() != alpha_s.size() || z.empty())
            grainflow::detail::fail("bed height: {} heights and {} solids fractions given; give one value per height",
                                    z.size(), alpha_s.size());
        for (std::size_t k = 1; k < z.size(); ++k)
            if (!(z[k] > z[k - 1]))
                grainflow::detail::fail("bed height: heights must increase strictly, but z[{}] = {} follows z[{}] = {}",
                                        k, z[k], k - 1, z[k - 1]);
        const double t = p.threshold;
        const std::size_t n = z.size();
        std::size_t k = n;  // sample at or above the threshold whose upper neighbour is below it
        if (p.rule == Rule::highest_crossing) {
            for (std::size_t j = n; j-- > 0;)
                if (alpha_s[j] >= t) {
                    k = j;
                    break;
                }
        } else {
            std::size_t j = 0;
            while (j < n && !(alpha_s[j] >= t)) ++j;
            while (j + 1 < n && alpha_s[j + 1] >= t) ++j;
            k = j < n ? j : n;
        }
        if (k == n) return 0.0;
        if (k + 1 == n) return z[k];
        const double f = (alpha_s[k] - t) / (alpha_s[k] - alpha_s[k + 1]);
        return z[k] + f * (z[k + 1] - z[k]);
    }
    double evaluate(std::span<const double> z, std::span<const double> alpha_s) const {
        return evaluate(z, alpha_s, p_);
    }

    /// Records the bed height of the profile at `time`.
    void sample(double time, std::span<const double> z, std::span<const double> alpha_s) {
        times_.push_back(time);
        heights_.push_back(evaluate(z, alpha_s));
    }

    const std::vector<double>& times() const { return times_; }
    const std::vector<double>& heights() const { return heights_; }
    /// Mean and (population) standard deviation over t_from <= t <= t_to; NaN if no sample.
    std::pair<double, double> mean_std(double t_from = -INFINITY, double t_to = INFINITY) const {
        double s = 0.0, s2 = 0.0;
        std::size_t n = 0;
        for (std::size_t i = 0; i < times_.size(); ++i)
            if (times_[i] >= t_from && times_[i] <= t_to) {
                s += heights_[i];
                ++n;
            }
        if (!n) return {NAN, NAN};
        const double m = s / n;
        for (std::size_t i = 0; i < times_.size(); ++i)
            if (times_[i] >= t_from && times_[i] <= t_to) s2 += (heights_[i] - m) * (heights_[i] - m);
        return {m, std::sqrt(s2 / n)};
    }

    void write_csv(const std::filesystem::path& path) const {
        detail::CsvFile f(path, "time_s,bed_height_m");
        for (std::size_t i = 0; i < times_.size(); ++i) f << times_[i] << ',' << heights_[i] << '\n';
        f.close();
    }

    /// Restart state (core/state.hpp): the recorded series (times and heights).
    template <class V>
    void visit_state(V&& v) {
        v("times", times_);
        v("heights", heights_);
    }
    /// After visit_state restored the state: checks that the series pair up.
    void after_restore() {
        if (times_.size() != heights_.size())
            grainflow::detail::fail("bed height: the checkpoint holds {} times and {} heights: it is damaged",
                                    times_.size(), heights_.size());
    }

private:
    Params p_;
    std::vector<double> times_, heights_;
};

static_assert(Analyser<BedHeight>);

/// The bed height of a packing or a run's particles by the study's rule: their exact
/// solids-fraction profile over the column's height in slabs about `slab` thick (the count
/// rounded up), then `BedHeight::evaluate` with `threshold`. `profile` and `z` are reused.
inline double bed_height_of_particles(const particles::ParticleSet& p, const geometry::Column& column, double slab,
                                      double threshold, std::vector<double>& profile, std::vector<double>& z) {
    const auto bins = static_cast<std::size_t>(std::ceil(column.height() / slab));
    solids_fraction_profile(p, column.cross_section_area(), 0.0, column.height(), bins, profile);
    z.resize(bins);
    for (std::size_t k = 0; k < bins; ++k) z[k] = (k + 0.5) * column.height() / static_cast<double>(bins);
    return BedHeight::evaluate(z, profile, {.threshold = threshold});
}

}  // namespace grainflow::analysis
