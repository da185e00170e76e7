#pragma once
// Sauter mean (surface-volume) diameter d32 = sum n d^3 / sum n d^2 of a size mixture.
#include <grainflow/core/error.hpp>
#include <grainflow/particles/particle_set.hpp>
#include <cmath>
#include <span>

namespace grainflow::correlations {

namespace detail {
inline void check_classes(std::span<const double> d, std::span<const double> w, const char* what) {
    if (d.empty() || d.size() != w.size())
        grainflow::detail::fail("Sauter mean diameter: {} diameters and {} {} given; give one {} per size class "
                                "(at least one class)", d.size(), w.size(), what, what);
    double total = 0.0;
    for (std::size_t k = 0; k < d.size(); ++k) {
        require_positive(fmt::format("diameter of size class {}", k), d[k]);
        require_in_range(fmt::format("{} of size class {}", what, k), w[k], 0.0, INFINITY);
        total += w[k];
    }
    if (!(total > 0.0)) grainflow::detail::fail("Sauter mean diameter: all {} are zero", what);
}
}  // namespace detail

/// d32 from particle counts n_k per diameter d_k: sum n d^3 / sum n d^2.
inline double sauter_mean_diameter_by_counts(std::span<const double> d, std::span<const double> counts) {
    detail::check_classes(d, counts, "counts");
    double num = 0.0, den = 0.0;
    for (std::size_t k = 0; k < d.size(); ++k) {
        num += counts[k] * d[k] * d[k] * d[k];
        den += counts[k] * d[k] * d[k];
    }
    return num / den;
}

/// d32 from the mass (or volume) of each size class: 1 / sum (x_k / d_k), x_k the volume fraction.
/// Masses stand for volumes when all classes have the same density (the reference study's bed);
/// for unequal densities pass volumes (mass / density). The weights need not sum to 1.
inline double sauter_mean_diameter_by_mass(std::span<const double> d, std::span<const double> masses) {
    detail::check_classes(d, masses, "masses");
    double total = 0.0, s = 0.0;
    for (std::size_t k = 0; k < d.size(); ++k) {
        total += masses[k];
        s += masses[k] / d[k];
    }
    return total / s;
}

/// d32 of the spheres of a particle set: 2 sum r^3 / sum r^2.
inline double sauter_mean_diameter(const particles::ParticleSet& p) {
    if (p.empty()) grainflow::detail::fail("Sauter mean diameter of an empty particle set is undefined");
    double num = 0.0, den = 0.0;
    for (double r : p.radius) {
        num += r * r * r;
        den += r * r;
    }
    return 2.0 * num / den;
}

}  // namespace grainflow::correlations
