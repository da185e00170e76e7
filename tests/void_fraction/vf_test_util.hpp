#pragma once
// Helpers shared by the void-fraction tests.
#include <grainflow/coupling/void_fraction/mapping.hpp>
#include <grainflow/geometry/column.hpp>
#include <grainflow/particles/particle_set.hpp>
#include <cmath>
#include <cstdint>
#include <random>

namespace vf_test {

using grainflow::Vec3;

/// Uniform double in [a, b) from the raw 64-bit generator (the standard distributions are not
/// specified bit for bit, so tests that compare runs draw their numbers this way).
inline double uniform(std::mt19937_64& g, double a, double b) {
    return a + (b - a) * static_cast<double>(g() >> 11) * 0x1.0p-53;
}

/// n spheres of radius r placed at random in the column below height `top`, wholly inside it.
inline grainflow::particles::ParticleSet random_bed(const grainflow::geometry::Column& col, std::size_t n,
                                                    double r_small, double r_large, double top,
                                                    std::uint64_t seed = 7) {
    std::mt19937_64 g(seed);
    grainflow::particles::ParticleSet p;
    p.reserve(n);
    const auto box = col.bounding_box();
    while (p.size() < n) {
        const double r = (p.size() % 3 == 0) ? r_large : r_small;
        const Vec3 x(uniform(g, box.lo.x(), box.hi.x()), uniform(g, box.lo.y(), box.hi.y()), uniform(g, r, top));
        if (!col.contains(x, r)) continue;
        p.add(x, r, 2230.0, 0, Vec3(uniform(g, -0.1, 0.1), uniform(g, -0.1, 0.1), uniform(g, -0.1, 0.1)));
    }
    return p;
}

/// Compensated sum (a plain sum of 10^4 terms has a rounding error near 1e-12 relative, the
/// tolerance of the conservation checks).
inline double sum(std::span<const double> v) {
    grainflow::coupling::void_fraction::detail::CompensatedSum s;
    for (double x : v) s.add(x);
    return s.value();
}
inline double particle_volume(const grainflow::particles::ParticleSet& p) {
    grainflow::coupling::void_fraction::detail::CompensatedSum s;
    for (double r : p.radius) s.add(grainflow::sphere_volume(r));
    return s.value();
}
inline Vec3 sum(std::span<const Vec3> v) {
    Vec3 s = Vec3::Zero();
    for (const Vec3& x : v) s += x;
    return s;
}

}  // namespace vf_test
