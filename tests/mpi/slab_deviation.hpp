#pragma once
// A field over MPI ranks against the one-rank field, on each rank's own slab of layers.
#include <grainflow/core/types.hpp>
#include <grainflow/parallel/communicator.hpp>
#include <algorithm>
#include <cmath>
#include <vector>

namespace grainflow::testing {

/// The largest |a - b| over layers [k0, k1) of `layer` values each (on every rank, the maximum
/// over the ranks), relative to the largest |b| anywhere.
inline double slab_deviation(const parallel::Communicator& comm, const std::vector<double>& a,
                             const std::vector<double>& b, Index layer, int k0, int k1) {
    double d = 0.0, scale = 0.0;
    for (Index q = layer * k0; q < layer * k1; ++q) d = std::max(d, std::abs(a[q] - b[q]));
    for (double v : b) scale = std::max(scale, std::abs(v));
    return comm.max(d) / std::max(scale, 1e-300);
}

}  // namespace grainflow::testing
