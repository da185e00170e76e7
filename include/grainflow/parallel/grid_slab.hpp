#pragma once
// The fluid over MPI ranks: one slab of cell layers along z per rank, in rank order from the
// bottom, as the domain of a fluid::VansPiso (fluid/domain.hpp), and the pressure solve of such a
// solver over the ranks (DistributedMultigrid on the rank's slab of the pressure system).
//
//   using Fluid = fluid::VansPiso<parallel::SlabPressureSolver, parallel::GridSlab>;
//   const parallel::GridSlab slab(comm, k_begin, k_end);  // e.g. BlockDecomposition::cell_begin/end
//   Fluid f(grid, water, piso, parallel::SlabPressureSolver(slab), slab);
//
// Every rank steps its own layers and refreshes a one-layer halo below and above from its
// neighbours; maxima are exact in any order and sums are added in rank order, so a run repeats bit
// for bit at a given rank count. Against one rank the step differs only where the pressure
// solver's dot products and the column's storage are summed per slab (to rounding: the MPI tests
// hold it to 1e-12). Needs MPI (-DGRAINFLOW_MPI=ON, link grainflow::mpi).
#include <grainflow/concepts/fluid_domain.hpp>
#include <grainflow/core/error.hpp>
#include <grainflow/fluid/grid.hpp>
#include <grainflow/fluid/linear_solver/multigrid.hpp>
#include <grainflow/fluid/linear_solver/stencil.hpp>
#include <grainflow/parallel/communicator.hpp>
#include <grainflow/parallel/decomposition.hpp>
#include <grainflow/parallel/distributed_multigrid.hpp>
#include <algorithm>
#include <span>
#include <string_view>
#include <vector>

namespace grainflow::parallel {

/// Cell layers [layer_begin, layer_end) of the grid on this rank, the rank below holding the
/// layers under them and the rank above those over them.
class GridSlab {
public:
    GridSlab(Communicator comm, int layer_begin, int layer_end)
        : comm_(comm), k0_(layer_begin), k1_(layer_end) {}

    /// This rank's slab of a decomposition cut along z only (NX = NY = 1).
    static GridSlab of(const Communicator& comm, const BlockDecomposition& d) {
        if (d.ranks()[0] != 1 || d.ranks()[1] != 1)
            grainflow::detail::fail("--decomposition {},{},{} cuts the grid along x or y, which the fluid over ranks "
                                    "does not support yet: give 1,1,{} (slabs along the column axis)",
                                    d.ranks()[0], d.ranks()[1], d.ranks()[2], d.rank_count());
        return GridSlab(comm, d.cell_begin(comm.rank())[2], d.cell_end(comm.rank())[2]);
    }

    /// Checks, on every rank alike, that the ranks' slabs tile the grid's layers in rank order.
    void attach(const fluid::Grid& g) {
        struct Slab {
            int k0, k1;
        };
        const std::vector<Slab> all = comm_.all_gather(Slab{k0_, k1_});
        int next = 0;
        for (std::size_t q = 0; q < all.size(); ++q) {
            if (all[q].k0 != next || all[q].k1 <= all[q].k0)
                grainflow::detail::fail("the ranks' fluid slabs do not tile the grid's {} cell layers in rank order: "
                                        "rank {} holds layers [{}, {}) where a slab from layer {} of at least one "
                                        "layer was expected (cut the grid along z, one slab per rank from the bottom)",
                                        g.nz(), q, all[q].k0, all[q].k1, next);
            next = all[q].k1;
        }
        if (next != g.nz())
            grainflow::detail::fail("the ranks' fluid slabs end at layer {}, the grid has {} cell layers: the top "
                                    "rank's slab must end at the grid's top",
                                    next, g.nz());
        layers_ = g.nz();
    }

    const Communicator& communicator() const { return comm_; }
    int layer_begin() const { return k0_; }
    int layer_end() const { return k1_; }
    bool has_bottom() const { return k0_ == 0; }
    bool has_top() const { return k1_ == layers_; }
    bool lead() const { return comm_.rank() == 0; }
    int below() const { return comm_.rank() > 0 ? comm_.rank() - 1 : -1; }
    int above() const { return comm_.rank() + 1 < comm_.size() ? comm_.rank() + 1 : -1; }

    /// Layer layer_begin - 1 from the rank below (its top layer), layer layer_end from the rank
    /// above (its bottom layer); `field` holds `layer` values per layer, layer 0 first.
    void refresh_halo(std::span<double> field, Index layer) const {
        const auto l = static_cast<std::size_t>(layer);
        const auto at = [&](int k) { return field.subspan(static_cast<std::size_t>(k) * l, l); };
        const bool down = below() >= 0, up = above() >= 0;
        const std::span<const double> to_below = down ? at(k0_) : std::span<double>(),
                                      to_above = up ? at(k1_ - 1) : std::span<double>();
        comm_.shift_halo<double>(to_below, to_above, down ? at(k0_ - 1) : std::span<double>(),
                                 up ? at(k1_) : std::span<double>(), below(), above());
    }
    double max(double v) const { return comm_.max(v); }
    double sum(double v) const { return comm_.sum_ordered(v); }
    bool any(bool v) const { return comm_.any(v); }

private:
    Communicator comm_;
    int k0_ = 0, k1_ = 0, layers_ = 0;
};

static_assert(concepts::FluidDomain<GridSlab>);

/// The open cells of each of the grid's layers: the fluid's work per layer, for
/// BlockDecomposition::balance_layers.
inline std::vector<double> open_cells_per_layer(const fluid::Grid& g) {
    std::vector<double> open(static_cast<std::size_t>(g.nz()), 0.0);
    for (int k = 0; k < g.nz(); ++k)
        for (Index c = g.layer_size() * k; c < g.layer_size() * (k + 1); ++c)
            open[static_cast<std::size_t>(k)] += g.is_open(c) ? 1.0 : 0.0;
    return open;
}

/// The fluid's own cut of the grid into z-slabs for `rank_count` ranks: about equal open cells
/// each, every cut on a multiple of 4 layers, so that DistributedMultigrid coarsens two levels on
/// the ranks (a slab must start on an even layer for each level).
inline BlockDecomposition slabs_by_open_cells(const fluid::Grid& g, int rank_count) {
    const auto box = g.column().bounding_box();
    BlockDecomposition d({1, 1, rank_count}, {g.nx(), g.ny(), g.nz()}, box.lo, box.hi, rank_count, 0.0);
    d.balance_layers(2, open_cells_per_layer(g), 4);
    return d;
}

/// The pressure solve of a VansPiso on GridSlab: the rank's slab of the whole-grid system (only
/// its layers, and the coupling below them, are current: VansPiso builds those) solved over the
/// ranks by DistributedMultigrid, the solution's halo layers then refreshed from the neighbours.
class SlabPressureSolver {
public:
    explicit SlabPressureSolver(GridSlab slab, fluid::solvers::MultigridSettings s = {})
        : slab_(std::move(slab)), solver_(slab_.communicator(), s) {}

    static constexpr std::string_view name() { return "multigrid-pcg over ranks"; }
    void set_execution(const ExecutionContext& e) { solver_.set_execution(e); }
    DistributedMultigrid& multigrid() { return solver_; }

    void setup(const fluid::StencilSystem& a) {
        system_.cut_from(a, slab_.layer_begin(), slab_.layer_end());
        solver_.setup(system_);
    }

    fluid::SolveStats solve(const fluid::StencilSystem& a, std::span<const double> b, std::span<double> x,
                            const fluid::SolveControl& c) {
        const auto l = static_cast<std::size_t>(a.nx) * a.ny;
        const std::size_t from = l * static_cast<std::size_t>(slab_.layer_begin()),
                          n = l * static_cast<std::size_t>(slab_.layer_end() - slab_.layer_begin());
        b_.assign(b.begin() + static_cast<std::ptrdiff_t>(from), b.begin() + static_cast<std::ptrdiff_t>(from + n));
        x_.assign(x.begin() + static_cast<std::ptrdiff_t>(from), x.begin() + static_cast<std::ptrdiff_t>(from + n));
        const fluid::SolveStats st = solver_.solve(system_, b_, x_, c);
        std::copy(x_.begin(), x_.end(), x.begin() + static_cast<std::ptrdiff_t>(from));
        slab_.refresh_halo(x, static_cast<Index>(l));
        return st;
    }

private:
    GridSlab slab_;
    DistributedMultigrid solver_;
    SlabSystem system_;
    std::vector<double> b_, x_;
};

}  // namespace grainflow::parallel
