#pragma once
#include <grainflow/core/error.hpp>
#include <grainflow/core/random.hpp>
#include <grainflow/geometry/column.hpp>
#include <grainflow/particles/particle_set.hpp>
#include <algorithm>
#include <cmath>
#include <vector>

namespace grainflow::particles {

/// Number of spheres of diameter d and density rho that make up `mass`.
inline std::size_t particle_count_for_mass(double mass, double diameter, double density) {
    require_in_range("species mass", mass, 0.0, 1e6, false, "Give the mass of each species in kg");
    require_positive("particle diameter", diameter, "Give diameters in metres, e.g. 3e-3");
    require_positive("particle density", density);
    return static_cast<std::size_t>(std::llround(mass / (density * pi / 6.0 * diameter * diameter * diameter)));
}

/// Inserts `count` spheres of one size without overlap on a jittered cubic lattice filling the
/// column cross-section layer by layer upwards from `z_start`. The last, partial layer takes a
/// random subset of its sites, so it is spread over the cross-section. Each sphere stays inside
/// its own lattice cube, which is what guarantees no overlap. Returns the height above the top
/// of the inserted particles.
inline double insert_lattice_layers(ParticleSet& p, const geometry::Column& column, std::size_t count,
                                    double radius, double density, std::uint32_t species, double z_start,
                                    Random& rng, double spacing_factor = 1.1) {
    if (count == 0) return z_start;
    const double a = 2.0 * radius * spacing_factor;  // lattice spacing
    const double jitter = 0.45 * (a - 2.0 * radius);
    const double margin = radius + jitter + 1e-9;
    const geometry::Box3 box = column.bounding_box();
    std::vector<std::pair<double, double>> sites;
    for (double y = box.lo.y() + 0.5 * a; y < box.hi.y(); y += a)
        for (double x = box.lo.x() + 0.5 * a; x < box.hi.x(); x += a)
            if (column.contains_xy(x, y, margin)) sites.emplace_back(x, y);
    if (sites.empty())
        grainflow::detail::fail("particles of diameter {} m do not fit in the cross-section of the column ({})", 2 * radius,
                     column.describe());
    double z = z_start + 0.5 * a;
    std::size_t left = count;
    while (left > 0) {
        if (z + radius > column.height())
            grainflow::detail::fail("{} particles of diameter {} m do not fit in the column ({}) on an insertion lattice; "
                         "{} are left over: use a taller column or less mass",
                         count, 2 * radius, column.describe(), left);
        std::vector<std::size_t> idx(sites.size());
        for (std::size_t k = 0; k < idx.size(); ++k) idx[k] = k;
        const std::size_t take = std::min(left, sites.size());
        if (take < sites.size()) {  // partial layer: a random subset (Fisher–Yates prefix)
            for (std::size_t k = 0; k < take; ++k) std::swap(idx[k], idx[k + static_cast<std::size_t>(rng.uniform() * (idx.size() - k))]);
            std::sort(idx.begin(), idx.begin() + static_cast<std::ptrdiff_t>(take));
        }
        for (std::size_t k = 0; k < take; ++k) {
            const auto [x, y] = sites[idx[k]];
            const Vec3 pos(x + rng.uniform(-jitter, jitter), y + rng.uniform(-jitter, jitter),
                           z + rng.uniform(-jitter, jitter));
            p.add(pos, radius, density, species);
        }
        left -= take;
        z += a;
    }
    return z - 0.5 * a;
}

}  // namespace grainflow::particles
