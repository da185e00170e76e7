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
#include <cmath>
#include <vector>

namespace grainflow::parallel {

/// analysis::bed_height_of_particles of the whole bed of a DistributedDem (`slab` the profile's
/// slab thickness, the whole bed's smallest radius in the programs); `scratch`, `profile` and
/// `z` are reused from call to call.
template <class Dem>
double bed_height_over_ranks(const Dem& dem, const geometry::Column& column, double slab, double threshold,
                             particles::ParticleSet& scratch, std::vector<double>& profile, std::vector<double>& z) {
    const auto& p = dem.local_particles();
    const auto owned = static_cast<std::ptrdiff_t>(dem.owned_count());
    // The profile reads positions and radii only.
    scratch.position.assign(p.position.begin(), p.position.begin() + owned);
    scratch.radius.assign(p.radius.begin(), p.radius.begin() + owned);
    const auto bins = static_cast<std::size_t>(std::ceil(column.height() / slab));
    analysis::solids_fraction_profile(scratch, column.cross_section_area(), 0.0, column.height(), bins, profile);
    dem.communicator().sum_ordered_in_place(profile);
    z.resize(bins);
    for (std::size_t k = 0; k < bins; ++k) z[k] = (k + 0.5) * column.height() / static_cast<double>(bins);
    return analysis::BedHeight::evaluate(z, profile, {.threshold = threshold});
}

/// fluid.mean_pressure_at(z) of a VansPiso on GridSlab, the same on every rank.
template <class Fluid>
double mean_pressure_over_ranks(const Fluid& fluid, double z) {
    const auto& g = fluid.grid();
    const double s = (z - g.origin().z()) / g.dz() - 0.5;
    const int k = std::clamp(static_cast<int>(std::floor(s)), 0, g.nz() - 1);  // the lower layer it reads
    const auto& d = fluid.domain();
    const bool mine = k >= d.layer_begin() && k < d.layer_end();
    return d.communicator().sum_ordered(mine ? fluid.mean_pressure_at(z) : 0.0);
}

}  // namespace grainflow::parallel
