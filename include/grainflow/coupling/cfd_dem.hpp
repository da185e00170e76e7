#pragma once
#include <grainflow/concepts/drag_closure.hpp>
#include <grainflow/concepts/fluid_solver.hpp>
#include <grainflow/concepts/void_fraction.hpp>
#include <grainflow/core/error.hpp>
#include <grainflow/core/execution.hpp>
#include <grainflow/core/ordered_sum.hpp>
#include <grainflow/core/state.hpp>
#include <grainflow/coupling/phase_exchange.hpp>
#include <grainflow/coupling/void_fraction/mapping.hpp>
#include <grainflow/dem/dem_solver.hpp>
#include <grainflow/fluid/coupling_sources.hpp>
#include <grainflow/fluid/step_stats.hpp>
#include <grainflow/media.hpp>
// The study's fluid solver and fluid::make_vans_piso, for the users of the model; the model
// itself needs only concepts::FluidSolver.
#include <grainflow/fluid/vans_piso.hpp>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

namespace grainflow::coupling {

/// The d af/dt of the fluid's continuity equation.
enum class VoidFractionRate {
    /// d af/dt = div((1 - af) U_s) from the mapped particle velocity U_s: the solid continuity
    /// equation, smooth in time (default).
    solid_continuity,
    /// (af - af_old) / dt of the mapped void fraction. Divided and Centre move a particle's share
    /// from cell to cell in steps (1/29 of a particle when a sub-volume point crosses a face), so
    /// a bed at rest jitters af by a few percent per coupling step and this rate drives
    /// pressure spikes of kPa: measured here, a settled 2,255-particle bed at Us = 0 in water gave
    /// +-10 kPa and a fluid Courant number of 0.2 within 2 ms.
    direct,
    /// d af/dt = 0, the default of CFDEMcoupling (`useDDTvoidfraction off`), which the reference
    /// study ran.
    off,
};

/// Where a particle reads the fluid velocity (for its drag) and grad p.
enum class FluidSampling {
    /// The mapping's own cells and weights on the cell-centred fields, the transpose of the
    /// particle-to-grid mapping (default): the drag the particles feel is then exactly the drag
    /// the fluid feels, and their pressure-gradient force the solid share of the fluid's grad p.
    mapping_weights,
    /// Trilinear interpolation of the staggered fields to the particle centre (physics.md's
    /// wording); the two phases' momentum then differ by the interpolation (measured: 1-2 % of
    /// the drag, about 5 % of the pressure-gradient force in a fluidized bed, so the pressure
    /// drop falls 2-3 % below the force balance of the particles).
    trilinear,
};

/// How the phases are coupled. Defaults are the reference study's.
struct CouplingSettings {
    double superficial_velocity = 0.0;  ///< Us at the inlet (m/s)
    int coupling_interval = 40;         ///< Nc: DEM steps per CFD step (dt_CFD = Nc dt_DEM)
    VoidFractionRate void_fraction_rate = VoidFractionRate::solid_continuity;
    FluidSampling fluid_sampling = FluidSampling::mapping_weights;
    /// A CFD step whose Courant number would exceed this is split into sub-steps.
    double max_courant = 0.5;
    int max_fluid_substeps = 16;
    /// Start-up: Us rises linearly from 0 over this time (s); 0 switches it on at once. A gas
    /// switched on at several Umf lifts a settled bed as a plug that strikes the lid; a ramp
    /// lets it bubble from the start, as an operator opens the valve.
    double inlet_ramp_time = 0.0;

    /// Us at time t: the superficial velocity, ramped over `inlet_ramp_time` from t = 0.
    double inlet_velocity_at(double t) const {
        return inlet_ramp_time > 0.0 && t < inlet_ramp_time ? superficial_velocity * (t / inlet_ramp_time)
                                                             : superficial_velocity;
    }

    void validate() const {
        require_in_range("superficial velocity", superficial_velocity, 0.0, 100.0, false,
                         "Give Us >= 0 in m/s (the inlet blows upwards)");
        require_in_range("inlet ramp time", inlet_ramp_time, 0.0, 1e4, false, "Give the start-up time in s (0: no ramp)");
        require_in_range("Courant number for fluid sub-steps", max_courant, 0.0, 10.0, true);
        if (max_fluid_substeps < 1 || max_fluid_substeps > 1000)
            grainflow::detail::fail("max_fluid_substeps = {} is out of range: it must lie in [1, 1000]", max_fluid_substeps);
        if (coupling_interval < 1 || coupling_interval > 100000)
            grainflow::detail::fail("coupling interval = {} is out of range: it must lie in [1, 100000] DEM steps per "
                                    "CFD step (the paper uses 40)",
                                    coupling_interval);
    }
};

/// Wall-clock seconds in each part of the coupled step since the model was built (or
/// reset_timings()), and the fluid's share of them by part.
struct CouplingTimings {
    double dem = 0.0, mapping = 0.0, fluid = 0.0, forces = 0.0;
    double fluid_assembly = 0.0, fluid_predictor = 0.0, fluid_pressure = 0.0;  ///< parts of `fluid`
    std::uint64_t fluid_substeps = 0, pressure_iterations = 0;
    double total() const { return dem + mapping + fluid + forces; }
    /// The parts of one fluid (sub-)step.
    void add_fluid_step(const fluid::StepStats& st) {
        fluid_assembly += st.assemble_seconds;
        fluid_predictor += st.predictor_seconds;
        fluid_pressure += st.pressure_seconds;
        pressure_iterations += static_cast<std::uint64_t>(st.pressure_iterations);
    }
};

/// d af/dt of the chosen form per cell, into `rate` (1/s): from the mapped af and the fluid's af
/// of its last step (`last_af`, the baseline before the first) over dt, zero, or the solid
/// continuity from the mapped particle velocity `us` (right on layers [k_begin, k_end)).
inline void void_fraction_rate(VoidFractionRate form, const fluid::Grid& grid, std::span<const double> af,
                               std::span<const double> last_af, std::span<const Vec3> us, double dt,
                               std::vector<double>& rate, int k_begin, int k_end) {
    const std::size_t nc = af.size();
    switch (form) {
        case VoidFractionRate::direct:
            rate.resize(nc);
            for (std::size_t c = 0; c < nc; ++c) rate[c] = (af[c] - last_af[c]) / dt;
            break;
        case VoidFractionRate::off:
            rate.assign(nc, 0.0);
            break;
        case VoidFractionRate::solid_continuity:
            solid_continuity_rate(grid, af, us, rate, k_begin, k_end);
            break;
    }
}

/// The momentum the two phases exchanged in the last coupling step, for the balance checks.
struct ExchangeBalance {
    Vec3 drag_on_particles = Vec3::Zero();   ///< sum_i beta_i (u(x_i) - v_i) (N)
    Vec3 drag_on_fluid = Vec3::Zero();       ///< -sum_c V_c (K_c u_c - S_c) with the cell velocities (N)
    double beta_particles = 0.0;             ///< sum_i beta_i (kg/s)
    double beta_cells = 0.0;                 ///< sum_c K_c V_c (kg/s)
    Vec3 source_particles = Vec3::Zero();    ///< sum_i beta_i v_i (N)
    Vec3 source_cells = Vec3::Zero();        ///< sum_c S_c V_c (N)
};

/// The CFD–DEM model of the reference study ("model A", drag-only exchange), composed of a fluid
/// solver, a contact law, rolling resistance, a drag closure and a void-fraction scheme, chosen
/// at compile time:
///
///     using Model = coupling::CfdDem<fluid::VansPiso<>, dem::HertzMindlin, dem::rolling::ConstantTorque,
///                                    coupling::drag::DiFelice, coupling::void_fraction::Divided>;
///
/// The DEM and the fluid solver are built outside and moved in; any type that meets
/// concepts::FluidSolver can be the fluid. Both run on one execution context (DemSettings::
/// execution, PisoSettings::execution), which the mapping and the model's own loops share.
///
/// One coupling step (`step()`), as the paper's algorithm:
///  1. map the particles onto the grid: af per cell (bounded below by alpha_min);
///  2. drag coefficients beta_i from the closure at the particle's af (the mapping's own weights)
///     and slip to the current fluid velocity (trilinear) — for a closure of size mixtures
///     (MixtureDragClosure) also at the Sauter mean diameter of its cells, same weights —
///     mapped with the same weights into
///     K = sum beta_i / V and the explicit source S = sum beta_i v_i / V;
///  3. one PISO step of dt_CFD = Nc dt_DEM with -K (u - v_p) semi-implicit, given af, d af/dt, K,
///     S and the inlet velocity as one value (fluid::CouplingSources);
///  4. fluid forces on every particle from the new fluid fields: drag beta_i (u(x_i) - v_i),
///     pressure gradient -V_i grad p(x_i), buoyancy -rho_f V_i g (p excludes the hydrostatic part), with u and
///     grad p read at the particle through the mapping's own weights (FluidSampling);
///  5. Nc DEM steps with those forces held.
template <concepts::FluidSolver FluidSolver, dem::ContactLaw Law, dem::RollingResistance Rolling, DragClosure Drag,
          VoidFractionScheme Scheme>
class CfdDem {
public:
    using Dem = dem::DemSolver<Law, Rolling>;
    using Mapping = void_fraction::ParticleMapping<Scheme>;
    using Closure = Drag;         ///< the drag closure
    using VoidFraction = Scheme;  ///< the void-fraction scheme

    /// The DEM and the fluid solver, both built outside; for the study's fluid,
    /// fluid::make_vans_piso(grid, medium, piso). The solver's density and viscosity must be the
    /// medium's (the drag closure and the buoyancy read the medium), and it must run on the DEM's
    /// execution context, which the mapping then shares.
    CfdDem(Dem dem, FluidSolver fluid, media::Fluid medium, CouplingSettings settings, Drag drag = {},
           Scheme scheme = {}, void_fraction::MappingSettings mapping = {})
        : dem_(std::move(dem)), fluid_(std::move(fluid)), medium_(medium), settings_(settings), drag_(drag),
          mapping_(fluid_.grid(), scheme, mapping, ExecutionContext{dem_.threads()}) {
        medium_.validate();
        settings_.validate();
        check_fluid();
        const auto& p = dem_.particles();
        for (std::size_t i = 0; i < p.size(); ++i)
            if (!fluid_.grid().in_box(p.position[i]))
                grainflow::detail::fail("particle {} at ({}, {}, {}) is outside the fluid grid", p.id[i],
                                        p.position[i].x(), p.position[i].y(), p.position[i].z());
        // The first mapping is the baseline of d af/dt: the fluid starts at rest with the bed as it is.
        mapping_.map_volume(p);
        fluid_.set_void_fraction_baseline(mapping_.void_fraction());
        beta_.assign(p.size(), 0.0);
        af_at_particle_.assign(p.size(), 1.0);
        drag_force_.assign(p.size(), Vec3::Zero());
        drag_order_ = dem_.reorder_count();
    }

    Dem& dem() { return dem_; }
    const Dem& dem() const { return dem_; }
    FluidSolver& fluid() { return fluid_; }
    const FluidSolver& fluid() const { return fluid_; }
    const Mapping& mapping() const { return mapping_; }
    const media::Fluid& medium() const { return medium_; }
    const CouplingSettings& settings() const { return settings_; }
    const Drag& drag() const { return drag_; }
    const particles::ParticleSet& particles() const { return dem_.particles(); }
    double time() const { return dem_.time(); }
    double cfd_time_step() const { return settings_.coupling_interval * dem_.time_step(); }
    std::uint64_t coupling_steps() const { return coupling_steps_; }
    /// CFD (sub-)steps taken; more than coupling_steps() when the Courant bound split steps.
    std::uint64_t fluid_steps() const { return fluid_substeps_; }
    const CouplingTimings& timings() const { return timings_; }
    /// Starts the timings (the model's and the DEM's) from zero, for a benchmark's timed part.
    void reset_timings() {
        timings_ = {};
        dem_.reset_timings();
    }
    const ExchangeBalance& exchange() const { return balance_; }
    /// Drag coefficient beta_i of each particle at the last coupling (particle order of that time).
    const std::vector<double>& drag_coefficients() const { return beta_; }
    /// For a MixtureDragClosure: the Sauter mean diameter each particle's closure read at the last
    /// coupling (m, particle order of that time); empty for monodisperse closures.
    const std::vector<double>& sauter_diameter_at_particles() const { return d32_at_particle_; }
    /// The drag force beta_i (u(x_i) - v_i) on each particle at the last coupling (N; zero before
    /// the first), the drag part of the external force the DEM holds (dem().external_forces()),
    /// in the particles' current order: it follows the DEM's re-sorts within step(). After a
    /// re-sort outside step() (dem().refresh(true) may re-sort) it is out of order until the next
    /// step, and asking for it throws.
    std::span<const Vec3> drag_forces() const {
        if (drag_order_ != dem_.reorder_count())
            throw error("the DEM re-sorted its particles since the last coupling step (outside step(), as "
                        "dem().refresh(true) may): the drag forces are in the order of that step until the next one");
        return drag_force_;
    }

    /// Restart state (core/state.hpp): the DEM under dem/, the fluid under fluid/, the coupling's
    /// counters, Us, the last exchange and the last drag forces (in the DEM's particle order, as
    /// "dem/particles/drag_force" beside the DEM's particle arrays, the name checkpoints have
    /// always given them). The mapping and the per-particle samples are recomputed at the start
    /// of every step, so they are not state.
    template <class V>
    void visit_state(V&& v) {
        state::visit_nested(v, "dem", dem_);
        v("dem/particles/drag_force", drag_force_);
        state::visit_nested(v, "fluid", fluid_);
        v("coupling/steps", coupling_steps_);
        v("coupling/fluid_steps", fluid_substeps_);
        v("coupling/superficial_velocity", settings_.superficial_velocity);
        v("coupling/drag_coefficients", beta_);
        v("coupling/exchange", balance_);
    }
    void after_restore() {
        dem_.after_restore();
        fluid_.after_restore();
        set_superficial_velocity(settings_.superficial_velocity);
        if (beta_.size() != dem_.particles().size() || drag_force_.size() != dem_.particles().size())
            throw error("the restored drag coefficients or drag forces do not match the particles: the checkpoint is "
                        "damaged");
        drag_order_ = dem_.reorder_count();
    }

    /// Changes Us (a sweep may step it up in one run); the fluid's inlet takes it at the next step.
    void set_superficial_velocity(double us) {
        settings_.superficial_velocity = us;
        settings_.validate();
    }

    /// Us at time t: the superficial velocity, ramped over `inlet_ramp_time` from t = 0.
    double inlet_velocity_at(double t) const { return settings_.inlet_velocity_at(t); }

    /// One coupling step: mapping, one CFD step, fluid forces, Nc DEM steps.
    void step() {
        using clock = std::chrono::steady_clock;
        auto t0 = clock::now();
        map_particles();
        auto t1 = clock::now();
        advance_fluid();
        auto t2 = clock::now();
        apply_fluid_forces();
        auto t3 = clock::now();
        // The drag forces are the coupling's, not the particle set's: they follow the DEM's
        // re-sorts through the run's follower, called with each re-sort's order, rather than
        // being registered with the DEM (which would hold a pointer into this object, and the
        // model is moved) or matched by id afterwards (a map and a pass per step).
        dem_.run(static_cast<std::uint64_t>(settings_.coupling_interval),
                 [this](std::span<const std::uint32_t> old_of_new) { particles::permute_rows(drag_force_, old_of_new); });
        drag_order_ = dem_.reorder_count();
        auto t4 = clock::now();
        timings_.mapping += std::chrono::duration<double>(t1 - t0).count();
        timings_.fluid += std::chrono::duration<double>(t2 - t1).count();
        timings_.forces += std::chrono::duration<double>(t3 - t2).count();
        timings_.dem += std::chrono::duration<double>(t4 - t3).count();
        ++coupling_steps_;
    }

private:
    /// The fluid solver's medium and threads are the model's.
    void check_fluid() const {
        const auto& props = fluid_.fluid();
        if (props.density != medium_.density || props.viscosity != medium_.viscosity)
            grainflow::detail::fail("the fluid solver's density {} kg/m^3 and viscosity {} Pa s are not those of the "
                                    "medium {} ({} kg/m^3, {} Pa s), which the drag closure and the buoyancy use: "
                                    "build the solver from the medium (fluid::make_vans_piso(grid, medium, piso))",
                                    props.density, props.viscosity, medium_.name, medium_.density, medium_.viscosity);
        const int fluid_threads = ExecutionContext(fluid_.execution()).thread_count();
        if (fluid_threads != dem_.threads())
            grainflow::detail::fail("the fluid solver runs on {} threads and the DEM on {}: give both the same "
                                    "execution context (PisoSettings::execution and DemSettings::execution), which "
                                    "the mapping then shares",
                                    fluid_threads, dem_.threads());
    }

    /// Steps 1 and 2: void fraction, drag coefficients, exchange fields.
    void map_particles() {
        auto& p = dem_.particles();
        const std::size_t n = p.size();
        mapping_.map_volume(p);
        set_void_fraction_rate();
        beta_.resize(n);
        af_at_particle_.resize(n);
        mapping_.template sample_at_particles<double>(mapping_.void_fraction(), af_at_particle_);
        const double alpha_min = mapping_.settings().alpha_min;
        sample_fluid_velocity();
        if constexpr (MixtureDragClosure<Drag>) {
            // A closure for size mixtures also reads the Sauter mean diameter of the particle's
            // cells, through the same weights as af.
            mapping_.map_sauter_diameter(p);
            d32_at_particle_.resize(n);
            mapping_.template sample_at_particles<double>(mapping_.sauter_diameter(), d32_at_particle_);
        }
        coupling::drag_coefficients(drag_, medium_, p, n, af_at_particle_, fluid_at_particle_, d32_at_particle_,
                                    alpha_min, beta_, dem_.threads());
        mapping_.map_exchange(p, beta_);
    }

    /// Fluid velocity at every particle, into fluid_at_particle_.
    void sample_fluid_velocity() {
        sample_at_particles([this](std::vector<Vec3>& c) { fluid_.cell_velocities(c); },
                            [this](const Vec3& x) { return fluid_.velocity_at(x); }, cell_velocity_, fluid_at_particle_);
    }

    /// grad p at every particle, into gradp_at_particle_.
    void sample_pressure_gradient() {
        sample_at_particles([this](std::vector<Vec3>& c) { fluid_.cell_pressure_gradients(c); },
                            [this](const Vec3& x) { return fluid_.pressure_gradient_at(x); }, cell_gradp_,
                            gradp_at_particle_);
    }

    /// A fluid vector field at every particle: from its cell values (`fill_cells`) through the
    /// mapping's own weights, or at the particle's centre (`at_point`), as the settings say.
    template <class FillCells, class AtPoint>
    void sample_at_particles(FillCells fill_cells, AtPoint at_point, std::vector<Vec3>& cells, std::vector<Vec3>& out) {
        const auto& p = dem_.particles();
        const std::size_t n = p.size();
        out.resize(n);
        if (settings_.fluid_sampling == FluidSampling::mapping_weights) {
            fill_cells(cells);
            mapping_.template sample_at_particles<Vec3>(cells, out);
        } else {
#pragma omp parallel for schedule(static) num_threads(dem_.threads())
            for (std::size_t i = 0; i < n; ++i) out[i] = at_point(p.position[i]);
        }
    }

    /// d af/dt of the chosen form, per cell, for the fluid's coupling sources.
    void set_void_fraction_rate() {
        // The fluid's af is still that of its last step (the baseline before the first).
        coupling::void_fraction_rate(settings_.void_fraction_rate, fluid_.grid(), mapping_.void_fraction(),
                                     std::as_const(fluid_).fields().void_fraction, mapping_.particle_velocity(),
                                     cfd_time_step(), rate_, 0, fluid_.grid().nz());
    }

    /// One CFD step of dt_CFD, split into equal sub-steps when the last step's Courant number
    /// says this one would exceed `max_courant` (as CFDEMcoupling's allowCFDsubTimeStep): the
    /// coupling interval stays as chosen, the fluid stays within its Courant bound. af, d af/dt,
    /// K, the exchange source and the inlet velocity are held over the sub-steps.
    void advance_fluid() {
        const double dt = cfd_time_step();
        const auto& last = fluid_.last_stats();
        const int sub =
            coupling::fluid_substeps(dt, last.max_courant, last.dt, settings_.max_courant, settings_.max_fluid_substeps);
        // The inlet during this step: Us at its end (the ramp reaches Us at ramp time).
        const fluid::CouplingSources sources{mapping_.void_fraction(), rate_, mapping_.exchange_coefficient(),
                                             mapping_.exchange_source(), inlet_velocity_at(dem_.time() + dt)};
        for (int s = 0; s < sub; ++s) timings_.add_fluid_step(fluid_.step(dt / sub, sources));
        fluid_substeps_ += static_cast<std::uint64_t>(sub);
        timings_.fluid_substeps += static_cast<std::uint64_t>(sub);
    }

    /// Step 4: forces on the particles from the new fluid fields, held for the next Nc DEM steps.
    void apply_fluid_forces() {
        const auto& p = dem_.particles();
        const std::size_t n = p.size();
        drag_force_.resize(n);
        const Vec3 g = dem_.settings().gravity;
        const double rho_f = medium_.density;
        sample_fluid_velocity();
        sample_pressure_gradient();
        // Each total is held by the DEM over the next Nc steps; its change goes into the DEM's
        // current force at once, so the next half-kick of velocity Verlet already sees it.
        const auto sums = coupling::fluid_forces(
            p, n, beta_, fluid_at_particle_, gradp_at_particle_, rho_f, g, drag_force_,
            [this](std::size_t i, const Vec3& total) { dem_.set_external_force(i, total); }, dem_.threads());
        balance_.drag_on_particles = {sums[0], sums[1], sums[2]};
        balance_.beta_particles = sums[3];
        balance_.source_particles = {sums[4], sums[5], sums[6]};
        // What the fluid felt, with its cell-centred velocities: -sum_c V_c (K_c u_c - S_c).
        const auto& grid = fluid_.grid();
        const auto& f = fluid_.fields();
        if (settings_.fluid_sampling != FluidSampling::mapping_weights) fluid_.cell_velocities(cell_velocity_);
        const CellExchange cells =
            coupling::cell_exchange(grid, f.exchange_coefficient, f.exchange_source, cell_velocity_, 0, grid.size());
        balance_.drag_on_fluid = cells.drag_on_fluid;
        balance_.beta_cells = cells.beta;
        balance_.source_cells = cells.source;
    }

    Dem dem_;
    FluidSolver fluid_;
    media::Fluid medium_;
    CouplingSettings settings_;
    Drag drag_;
    Mapping mapping_;
    std::vector<double> beta_, af_at_particle_, rate_;
    std::vector<double> d32_at_particle_;  // only for a MixtureDragClosure
    std::vector<Vec3> cell_velocity_, cell_gradp_, fluid_at_particle_, gradp_at_particle_;
    std::vector<Vec3> drag_force_;    // beta_i (u(x_i) - v_i) of the last coupling, in the DEM's particle order
    std::uint64_t drag_order_ = 0;    // the DEM's reorder_count() that drag_force_ is in the order of
    std::uint64_t coupling_steps_ = 0, fluid_substeps_ = 0;
    CouplingTimings timings_;
    ExchangeBalance balance_;
};

}  // namespace grainflow::coupling
