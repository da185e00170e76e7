#pragma once
// The CFD-DEM model over MPI ranks: the study's coupling step (coupling/cfd_dem.hpp) with the
// particles of parallel::DistributedDem and the fluid of fluid::VansPiso on parallel::GridSlab,
// each cut into slabs along z on the fluid grid's layers. The two cuts may differ: a low bed in a
// tall column balances its particles with cuts through the bed and its fluid with equal slabs of
// cells, and one cut for both leaves one phase's work mostly on one rank. The mapping and the
// fluid forces run on the particles' slabs; the mapping's fields go to the fluid's slabs and the
// fluid's cell values back (parallel/layer_transfer.hpp), which with one cut is the halo refresh.
//
// One coupling step on every rank:
//  1. the ghosts take their owners' state (the owners' last half-kick included);
//  2. the rank's particles, owned and ghosts, are mapped onto the grid: on the particles' slab
//     that is every particle that reaches it (a share reaches at most one layer beyond its
//     owner's slab, checked, and the ghosts reach further); af and the mean particle velocity of
//     the slab's halo and of the fluid's slab then come from the ranks owning those layers;
//  3. d af/dt of the fluid's layers; af and the fluid velocity (cell values, from the fluid's
//     slabs) at the owned particles; their drag coefficients, which the ghosts take from their
//     owners; K and S mapped from owned particles and ghosts, then to the fluid's slab;
//  4. one PISO step over the ranks (sub-stepped as the one-rank model);
//  5. the fluid forces on the owned particles, held by the DEM, which carries them when a
//     particle migrates; the exchange balance summed per rank (the fluid's side on the
//     fluid's slab), then in rank order;
//  6. Nc DEM steps over the ranks.
// Between coupling steps a caller may rebalance(): the particles' cuts move to their counts, the
// fluid's stay, and the layer transfers follow.
// Against the one-rank model the step differs only in the order of sums (contacts, mapping,
// pressure dot products): to rounding (tests/mpi/test_distributed_cfd_dem.cpp).
#include <grainflow/concepts/drag_closure.hpp>
#include <grainflow/concepts/void_fraction.hpp>
#include <grainflow/core/error.hpp>
#include <grainflow/core/state.hpp>
#include <grainflow/coupling/cfd_dem.hpp>
#include <grainflow/coupling/phase_exchange.hpp>
#include <grainflow/coupling/void_fraction/mapping.hpp>
#include <grainflow/fluid/vans_piso.hpp>
#include <grainflow/media.hpp>
#include <grainflow/parallel/distributed_dem.hpp>
#include <grainflow/parallel/grid_slab.hpp>
#include <grainflow/parallel/layer_transfer.hpp>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <span>
#include <utility>
#include <vector>

namespace grainflow::parallel {

template <dem::ContactLaw Law, dem::RollingResistance Rolling, coupling::DragClosure Drag,
          coupling::VoidFractionScheme Scheme>
class DistributedCfdDem {
public:
    using Dem = DistributedDem<Law, Rolling>;
    using Fluid = fluid::VansPiso<SlabPressureSolver, GridSlab>;
    using Mapping = coupling::void_fraction::ParticleMapping<Scheme>;
    static_assert(!coupling::MixtureDragClosure<Drag>,
                  "a drag closure of size mixtures (it reads the cells' Sauter mean diameter) is not supported over "
                  "ranks yet: use the one-rank model");

    /// The DEM and the fluid over the ranks, built outside, each cut along z on the fluid grid's
    /// layers: the DEM's blocks by a decomposition 1,1,N whose cells along z are the grid's
    /// layers, the fluid's slabs by GridSlab (the same cut, GridSlab::of(comm,
    /// dem.decomposition()), or another, e.g. equal cells). The fluid's density and viscosity are
    /// the medium's. Collective.
    DistributedCfdDem(Dem dem, Fluid fluid, media::Fluid medium, coupling::CouplingSettings settings, Drag drag = {},
                      Scheme scheme = {}, coupling::void_fraction::MappingSettings mapping = {})
        : dem_(std::move(dem)), fluid_(std::move(fluid)), medium_(medium), settings_(settings), drag_(drag),
          mapping_(fluid_.grid(), scheme, mapping, ExecutionContext{dem_.settings().execution.thread_count()}),
          particle_slab_(checked_particle_slab(dem_, fluid_)),
          to_fluid_(transfer_to_fluid(particle_slab_)),
          to_particles_(transfer_to_particles(particle_slab_)),
          one_cut_(same_as_fluid(particle_slab_)) {
        const Communicator& comm = dem_.communicator();
        on_every_rank(comm, "the coupled model over ranks", [&] {
            medium_.validate();
            settings_.validate();
            if (fluid_.fluid().density != medium_.density || fluid_.fluid().viscosity != medium_.viscosity)
                grainflow::detail::fail("the fluid solver's density {} kg/m^3 and viscosity {} Pa s are not those of "
                                        "the medium {}: build the solver from the medium",
                                        fluid_.fluid().density, fluid_.fluid().viscosity, medium_.name);
            if (!one_cut_ && settings_.fluid_sampling != coupling::FluidSampling::mapping_weights)
                grainflow::detail::fail("the fluid interpolated to the particle centres (FluidSampling::trilinear) "
                                        "reads the fluid's faces, which over ranks only the fluid's slab holds: with the "
                                        "fluid cut otherwise than the particles, sample with the mapping's weights "
                                        "(the default), or cut both alike");
        });
        dem_.refresh_ghost_state();
        map_volume();
        fluid_.set_void_fraction_baseline(mapping_.void_fraction());
    }

    const Dem& dem() const { return dem_; }
    const Fluid& fluid() const { return fluid_; }
    const Communicator& communicator() const { return dem_.communicator(); }
    /// DEM steps taken (checkpoint files are named by it).
    std::uint64_t step_count() const { return dem_.step_count(); }
    const Mapping& mapping() const { return mapping_; }
    const coupling::CouplingSettings& settings() const { return settings_; }
    /// The momentum the phases exchanged in the last step, over the whole bed and grid (the same
    /// on every rank).
    const coupling::ExchangeBalance& exchange() const { return balance_; }
    /// The drag force on each owned particle at the last coupling (in local_particles() order of
    /// that time).
    std::span<const Vec3> drag_forces() const { return std::span<const Vec3>(drag_force_).first(owned_at_coupling_); }
    double time() const { return dem_.time(); }
    double cfd_time_step() const { return settings_.coupling_interval * dem_.time_step(); }
    double inlet_velocity_at(double t) const { return settings_.inlet_velocity_at(t); }

    /// Wall-clock seconds of this rank in each part of its steps (the ghost refresh before the
    /// mapping counts as mapping; waiting for another rank shows in the part that waits).
    const coupling::CouplingTimings& timings() const { return timings_; }
    /// Both these and the DEM's (dem().timings()).
    void reset_timings() {
        timings_ = {};
        dem_.reset_timings();
    }

    /// Restart state of this rank (parallel/checkpoint.hpp writes it one file per rank): the
    /// DEM's under dem/ (its particles with the held fluid forces, ghosts, lists and histories),
    /// the fluid's under fluid/ (its fields whole, as the rank holds them), Us, the last exchange
    /// and drag forces. The mapping, the drag coefficients and the samples at the particles are
    /// recomputed at the start of every step, so they are not state. Restored on the rank count
    /// that wrote it, a run continues bit for bit.
    template <class V>
    void visit_state(V&& v) {
        state::visit_nested(v, "dem", dem_);
        state::visit_nested(v, "fluid", fluid_);
        v("coupling/superficial_velocity", settings_.superficial_velocity);
        v("coupling/exchange", balance_);
        v("coupling/drag_force", drag_force_);
        std::uint64_t owned = owned_at_coupling_;
        v("coupling/owned_at_coupling", owned);
        owned_at_coupling_ = static_cast<std::size_t>(owned);
    }
    /// After visit_state restored the state: the DEM's checks (the rank count among them), the
    /// fluid's fields against the grid, and Us (collective).
    void after_restore() {
        dem_.after_restore();
        derive_cuts();  // a run that rebalanced has other cuts than at its start
        on_every_rank(dem_.communicator(), "restoring the checkpoint", [&] {
            fluid_.after_restore();
            settings_.validate();
            if (drag_force_.size() < owned_at_coupling_)
                throw error("the restored drag forces do not cover the particles this rank owned at its last "
                            "coupling step: the checkpoint is damaged");
        });
    }

    /// Moves the particles' cuts to balance their counts again when the load imbalance is above
    /// `max_imbalance` (DistributedDem::rebalance), and the layer transfers with them; the
    /// fluid's cuts stay (its cells do not move). Returns whether the cuts moved (collective;
    /// between coupling steps). Needs the fluid sampled with the mapping's weights: the moved
    /// cuts are no longer the fluid's.
    bool rebalance(double max_imbalance) {
        on_every_rank(dem_.communicator(), "rebalancing the particles' cuts", [&] {
            if (settings_.fluid_sampling != coupling::FluidSampling::mapping_weights)
                grainflow::detail::fail("rebalancing moves the particles' cuts off the fluid's, and the fluid "
                                        "interpolated to the particle centres (FluidSampling::trilinear) needs them "
                                        "alike: sample with the mapping's weights (the default), or do not rebalance");
        });
        if (!dem_.rebalance(max_imbalance)) return false;
        derive_cuts();
        return true;
    }

    /// One coupling step (collective).
    void step() {
        using clock = std::chrono::steady_clock;
        const auto t0 = clock::now();
        dem_.refresh_ghost_state();
        map_particles();
        const auto t1 = clock::now();
        advance_fluid();
        const auto t2 = clock::now();
        apply_fluid_forces();
        const auto t3 = clock::now();
        dem_.run(static_cast<std::uint64_t>(settings_.coupling_interval));
        const auto t4 = clock::now();
        auto seconds = [](clock::time_point a, clock::time_point b) { return std::chrono::duration<double>(b - a).count(); };
        timings_.mapping += seconds(t0, t1);
        timings_.fluid += seconds(t1, t2);
        timings_.forces += seconds(t2, t3);
        timings_.dem += seconds(t3, t4);
    }

private:
    /// The particles' slab and the layer transfers between it and the fluid's, from the DEM's
    /// cuts as they are now (collective).
    void derive_cuts() {
        particle_slab_ = checked_particle_slab(dem_, fluid_);
        to_fluid_ = transfer_to_fluid(particle_slab_);
        to_particles_ = transfer_to_particles(particle_slab_);
        one_cut_ = same_as_fluid(particle_slab_);
    }
    /// The mapping's fields from the particles' slab to the fluid's and its halo.
    LayerTransfer transfer_to_fluid(const GridSlab& particles) const {
        return LayerTransfer(dem_.communicator(), fluid_.grid().nz(), {particles.layer_begin(), particles.layer_end()},
                             {fluid_.domain().layer_begin() - 1, fluid_.domain().layer_end() + 1});
    }
    /// The fluid's cell values from its slab to the particles' slab and its halo.
    LayerTransfer transfer_to_particles(const GridSlab& particles) const {
        return LayerTransfer(dem_.communicator(), fluid_.grid().nz(), {fluid_.domain().layer_begin(), fluid_.domain().layer_end()},
                             {particles.layer_begin() - 1, particles.layer_end() + 1});
    }
    /// Whether the fluid's slabs are the particles' on every rank.
    bool same_as_fluid(const GridSlab& particles) const {
        return !dem_.communicator().any(particles.layer_begin() != fluid_.domain().layer_begin() ||
                                        particles.layer_end() != fluid_.domain().layer_end());
    }

    /// The DEM's slab of cell layers, checked against the fluid's grid (collective).
    static GridSlab checked_particle_slab(const Dem& dem, const Fluid& fluid) {
        const Communicator& comm = dem.communicator();
        const auto& d = dem.decomposition();
        const fluid::Grid& g = fluid.grid();
        on_every_rank(comm, "the coupled model over ranks", [&] {
            if (d.ranks()[0] != 1 || d.ranks()[1] != 1 || d.cells()[2] != g.nz() ||
                std::abs(d.cell_size(2) - g.dz()) > 1e-12 * g.dz())
                grainflow::detail::fail("the DEM's blocks (decomposition {},{},{} of {} layers {} m thick) are not "
                                        "cut along z on the fluid grid's {} layers ({} m thick): build the DEM's "
                                        "decomposition as 1,1,<ranks> on the grid's cells and box",
                                        d.ranks()[0], d.ranks()[1], d.ranks()[2], d.cells()[2], d.cell_size(2),
                                        g.nz(), g.dz());
        });
        GridSlab slab(comm, d.cell_begin(comm.rank())[2], d.cell_end(comm.rank())[2]);
        slab.attach(g);
        return slab;
    }

    /// Step 2: the rank's particles onto the grid, the halo layers' af from their owners, and
    /// the fluid's slab's from theirs.
    void map_volume() {
        const auto& p = dem_.local_particles();
        // A particle that left the grid throws on its rank: every rank then throws. A rank that
        // owns no particle drops its ghosts (parallel/distributed_dem.hpp), whose shares of
        // volume in its layers the mapping would miss.
        on_every_rank(dem_.communicator(), "the mapping over ranks", [&] {
            if (dem_.owned_count() == 0 && dem_.ghosts_sent_here() > 0)
                grainflow::detail::fail("rank {} owns no particle at t = {} s but is sent {} ghosts of its "
                                        "neighbours' particles, whose shares of volume in its layers [{}, {}) the "
                                        "mapping over ranks would miss: the coupled model over ranks needs every "
                                        "rank to own particles (use fewer ranks for this bed)",
                                        dem_.communicator().rank(), dem_.time(), dem_.ghosts_sent_here(),
                                        particle_slab_.layer_begin(), particle_slab_.layer_end());
            mapping_.map_volume(p);
        });
        // A share beyond the halo would be missing from its owner's sums and read wrong here.
        const int k0 = particle_slab_.layer_begin(), k1 = particle_slab_.layer_end();
        const Index layer = fluid_.grid().layer_size();
        std::size_t far = p.size();
        int far_layer = 0;
        for (std::size_t i = 0; i < dem_.owned_count() && far == p.size(); ++i)
            for (const auto& s : mapping_.parts(i)) {
                const int k = static_cast<int>(s.cell / layer);
                if (k < k0 - 1 || k > k1) {
                    far = i;
                    far_layer = k;
                    break;
                }
            }
        on_every_rank(dem_.communicator(), "the mapping over ranks", [&] {
            if (far < p.size())
                grainflow::detail::fail("particle {} (radius {} m) puts a share of its volume in cell layer {}, more "
                                        "than one layer beyond its rank's layers [{}, {}): the fluid over ranks "
                                        "exchanges one halo layer. Use cells at least as tall as the void-fraction "
                                        "scheme's reach, or the one-rank model",
                                        p.id[far], p.radius[far], far_layer, k0, k1);
        });
        mapping_.refresh_halo(particle_slab_);
        if (!one_cut_) mapping_.refresh_halo(to_fluid_);
    }

    /// Steps 2 and 3.
    void map_particles() {
        map_volume();
        const auto& p = dem_.local_particles();
        const std::size_t n = p.size(), owned = dem_.owned_count();
        set_void_fraction_rate();
        af_at_particle_.resize(n);
        mapping_.template sample_at_particles<double>(mapping_.void_fraction(), af_at_particle_);
        sample_fluid_velocity();
        beta_.assign(n, 0.0);
        coupling::drag_coefficients(drag_, medium_, p, owned, af_at_particle_, fluid_at_particle_, {},
                                    mapping_.settings().alpha_min, beta_, threads());
        dem_.share_with_ghosts(beta_);
        mapping_.map_exchange(p, beta_);
        // With one cut the fluid refreshes the halos of its sources itself.
        if (!one_cut_) mapping_.refresh_exchange_halo(to_fluid_);
    }

    void set_void_fraction_rate() {
        coupling::void_fraction_rate(settings_.void_fraction_rate, fluid_.grid(), mapping_.void_fraction(),
                                     fluid_.fields().void_fraction, mapping_.particle_velocity(), cfd_time_step(),
                                     rate_, fluid_.domain().layer_begin(), fluid_.domain().layer_end());
    }

    /// A cell field of the fluid, computed on the fluid's slab, its layers on and around the
    /// particles' slab from the fluid's slabs holding them (a cell value of a halo layer reads
    /// faces two layers beyond the slab), at every particle of the rank through the mapping's
    /// weights; or the staggered fields at the centre (one cut only).
    template <class FillCells, class AtPoint>
    void sample(FillCells fill_cells, AtPoint at_point, std::vector<Vec3>& cells, std::vector<Vec3>& out) {
        const auto& p = dem_.local_particles();
        out.resize(p.size());
        if (settings_.fluid_sampling == coupling::FluidSampling::mapping_weights) {
            fill_cells(cells);
            refresh_cells(cells);
            mapping_.template sample_at_particles<Vec3>(cells, out);
        } else {
            for (std::size_t i = 0; i < dem_.owned_count(); ++i) out[i] = at_point(p.position[i]);
        }
    }
    void refresh_cells(std::vector<Vec3>& cells) const {
        to_particles_.refresh_halo(std::span<double>(cells.data()->data(), 3 * cells.size()),
                                   3 * fluid_.grid().layer_size());
    }
    void sample_fluid_velocity() {
        // The cells of the fluid's own layers: the others come from their slabs.
        const int k0 = fluid_.domain().layer_begin(), k1 = fluid_.domain().layer_end();
        sample([this, k0, k1](std::vector<Vec3>& c) { fluid_.cell_velocities(c, k0, k1); },
               [this](const Vec3& x) { return fluid_.velocity_at(x); }, cell_velocity_, fluid_at_particle_);
    }
    void sample_pressure_gradient() {
        const int k0 = fluid_.domain().layer_begin(), k1 = fluid_.domain().layer_end();
        sample([this, k0, k1](std::vector<Vec3>& c) { fluid_.cell_pressure_gradients(c, k0, k1); },
               [this](const Vec3& x) { return fluid_.pressure_gradient_at(x); }, cell_gradp_, gradp_at_particle_);
    }

    /// Step 4, with the one-rank model's sub-steps (the Courant number is the whole grid's).
    void advance_fluid() {
        const double dt = cfd_time_step();
        const auto& last = fluid_.last_stats();
        const int sub = coupling::fluid_substeps(dt, last.max_courant, last.dt, settings_.max_courant,
                                                 settings_.max_fluid_substeps);
        const fluid::CouplingSources sources{mapping_.void_fraction(), rate_, mapping_.exchange_coefficient(),
                                             mapping_.exchange_source(), inlet_velocity_at(dem_.time() + dt)};
        for (int s = 0; s < sub; ++s) timings_.add_fluid_step(fluid_.step(dt / sub, sources));
        timings_.fluid_substeps += static_cast<std::uint64_t>(sub);
    }

    /// Step 5.
    void apply_fluid_forces() {
        const auto& p = dem_.local_particles();
        const std::size_t owned = dem_.owned_count();
        drag_force_.resize(p.size());
        sample_fluid_velocity();
        sample_pressure_gradient();
        const auto sums = coupling::fluid_forces(
            p, owned, beta_, fluid_at_particle_, gradp_at_particle_, medium_.density, dem_.settings().gravity,
            drag_force_, [this](std::size_t i, const Vec3& total) { dem_.set_external_force(i, total); }, threads());
        owned_at_coupling_ = owned;
        const Communicator& comm = dem_.communicator();
        const auto& grid = fluid_.grid();
        const auto& f = fluid_.fields();
        if (settings_.fluid_sampling != coupling::FluidSampling::mapping_weights)
            fluid_.cell_velocities(cell_velocity_, fluid_.domain().layer_begin(), fluid_.domain().layer_end());
        const Index layer = grid.layer_size();
        const coupling::CellExchange cells =
            coupling::cell_exchange(grid, f.exchange_coefficient, f.exchange_source, cell_velocity_,
                                    layer * fluid_.domain().layer_begin(), layer * fluid_.domain().layer_end());
        const std::array<double, 14> mine{sums[0], sums[1], sums[2], sums[3], sums[4], sums[5], sums[6],
                                          cells.drag_on_fluid.x(), cells.drag_on_fluid.y(), cells.drag_on_fluid.z(),
                                          cells.beta, cells.source.x(), cells.source.y(), cells.source.z()};
        const std::array<double, 14> all = comm.sum_ordered(mine);
        balance_.drag_on_particles = {all[0], all[1], all[2]};
        balance_.beta_particles = all[3];
        balance_.source_particles = {all[4], all[5], all[6]};
        balance_.drag_on_fluid = {all[7], all[8], all[9]};
        balance_.beta_cells = all[10];
        balance_.source_cells = {all[11], all[12], all[13]};
    }

    int threads() const { return dem_.settings().execution.thread_count(); }

    Dem dem_;
    Fluid fluid_;
    media::Fluid medium_;
    coupling::CouplingSettings settings_;
    Drag drag_;
    Mapping mapping_;
    GridSlab particle_slab_;    // the DEM's layers: the mapping's and the forces' work
    LayerTransfer to_fluid_;    // the mapping's fields to the fluid's slab and its halo
    LayerTransfer to_particles_;  // the fluid's cell values to the particles' slab and its halo
    bool one_cut_;              // the fluid's slabs are the particles' on every rank
    std::vector<double> beta_, af_at_particle_, rate_;
    std::vector<Vec3> cell_velocity_, cell_gradp_, fluid_at_particle_, gradp_at_particle_, drag_force_;
    std::size_t owned_at_coupling_ = 0;
    coupling::ExchangeBalance balance_;
    coupling::CouplingTimings timings_;
};

}  // namespace grainflow::parallel
