#pragma once
// Which cell layers a fluid solver steps and how it sees the layers next to them: the policy that
// lets one VansPiso run on the whole grid (WholeGrid, here) or on a slab of cell layers of an MPI
// run (parallel::GridSlab, parallel/grid_slab.hpp), the same arithmetic on the same layers.
#include <grainflow/concepts/fluid_domain.hpp>
#include <grainflow/core/types.hpp>
#include <grainflow/fluid/grid.hpp>
#include <span>

namespace grainflow::fluid {

/// The whole grid in one process: every layer is the solver's, there is no halo to refresh, and
/// a value reduced over the domains is the value itself.
class WholeGrid {
public:
    void attach(const Grid& g) { layers_ = g.nz(); }
    int layer_begin() const { return 0; }
    int layer_end() const { return layers_; }
    bool has_bottom() const { return true; }
    bool has_top() const { return true; }
    /// Whether this domain prints the warnings the domains share (one line per run, not per rank).
    bool lead() const { return true; }
    void refresh_halo(std::span<double>, Index) const {}
    double max(double v) const { return v; }
    double sum(double v) const { return v; }
    bool any(bool v) const { return v; }

private:
    int layers_ = 0;
};

static_assert(concepts::FluidDomain<WholeGrid>);

}  // namespace grainflow::fluid
