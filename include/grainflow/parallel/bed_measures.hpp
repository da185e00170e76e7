#pragma once
// The measures a fluidized-bed run takes at every coupling step, over MPI ranks: the bed height by
// the study's rule (analysis/bed_height.hpp) from the whole bed's solids-fraction profile, each
// rank's owned particles' slab volumes summed in rank order; and the cross-section mean pressure
// at a height (fluid::VansPiso::mean_pressure_at), from the rank whose fluid slab holds the layer
// it reads (the one above it is that slab's halo). Collective calls.
#include <grainflow/analysis/bed_height.hpp>
#include <grainflow/geometry/column.hpp>
#include <grainflow/parallel/communicator.hpp>
#include <grainflow/particles/particle_set.hpp>
#include <algorithm>
#include <array>
#include <cmath>
#include <span>
#include <vector>

namespace grainflow::parallel {

/// analysis::bed_height_of_particles of the whole bed of a DistributedDem (`slab` the profile's
/// slab thickness, the whole bed's smallest radius in the programs); `profile` and `z` are
/// reused from call to call.
template <class Dem>
double bed_height_over_ranks(const Dem& dem, const geometry::Column& column, double slab, double threshold,
                             std::vector<double>& profile, std::vector<double>& z) {
    const auto& p = dem.local_particles();
    const std::size_t owned = dem.owned_count();
    const auto bins = static_cast<std::size_t>(std::ceil(column.height() / slab));
    analysis::solids_fraction_profile(std::span<const Vec3>(p.position).first(owned),
                                      std::span<const double>(p.radius).first(owned), column.cross_section_area(),
                                      0.0, column.height(), bins, profile);
    dem.communicator().sum_ordered_in_place(profile);
    z.resize(bins);
    for (std::size_t k = 0; k < bins; ++k) z[k] = (k + 0.5) * column.height() / static_cast<double>(bins);
    return analysis::BedHeight::evaluate(z, profile, {.threshold = threshold});
}

/// fluid.mean_pressure_at(z[i]) of a VansPiso on GridSlab at each height, the same on every
/// rank (one reduction for all).
template <class Fluid, std::size_t N>
std::array<double, N> mean_pressures_over_ranks(const Fluid& fluid, const std::array<double, N>& z) {
    const auto& g = fluid.grid();
    const auto& d = fluid.domain();
    std::array<double, N> mine{};
    for (std::size_t i = 0; i < N; ++i) {
        const double s = (z[i] - g.origin().z()) / g.dz() - 0.5;
        const int k = std::clamp(static_cast<int>(std::floor(s)), 0, g.nz() - 1);  // the lower layer it reads
        if (k >= d.layer_begin() && k < d.layer_end()) mine[i] = fluid.mean_pressure_at(z[i]);
    }
    return d.communicator().sum_ordered(mine);
}

}  // namespace grainflow::parallel
