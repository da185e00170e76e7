#pragma once
#include <grainflow/concepts/linear_solver.hpp>
#include <grainflow/core/error.hpp>
#include <grainflow/core/execution.hpp>
#include <grainflow/core/ordered_sum.hpp>
#include <grainflow/core/types.hpp>
#include <grainflow/concepts/fluid_domain.hpp>
#include <grainflow/fluid/coupling_sources.hpp>
#include <grainflow/fluid/domain.hpp>
#include <grainflow/fluid/fields.hpp>
#include <grainflow/fluid/grid.hpp>
#include <grainflow/fluid/linear_solver/multigrid.hpp>
#include <grainflow/fluid/step_stats.hpp>
#include <grainflow/media.hpp>
#include <fmt/format.h>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <span>
#include <utility>
#include <vector>

namespace grainflow::fluid {

/// The fluid: constant density and dynamic viscosity (laminar, Newtonian).
struct FluidProperties {
    double density = 1000.0;   ///< kg/m^3
    double viscosity = 1.0e-3;  ///< Pa s
    void validate() const {
        require_positive("fluid density", density, "Give rho_f in kg/m^3 (water 1000, air 1.2)");
        require_positive("fluid viscosity", viscosity, "Give the dynamic viscosity mu in Pa s (water 1e-3, air 1.9e-5)");
    }
};

/// PISO controls. Defaults are the reference study's (2 correctors, 1e-6 pressure, 1e-5 velocity).
struct PisoSettings {
    double inlet_velocity = 0.0;  ///< superficial velocity Us through the inlet z = 0 (m/s)
    int correctors = 2;
    /// Pressure solves stop at ||r||_2 <= tol * u_ref * dx * dy: every cell's mass imbalance is then
    /// below tol times the flux of one full cell at the reference velocity.
    double pressure_tolerance = 1e-6;
    /// Correctors before the last also stop once the residual fell by this factor (OpenFOAM's
    /// relTol of `p`; the last corrector, `pFinal`, always goes to pressure_tolerance). 0: off.
    double pressure_relative_tolerance = 0.05;
    /// Momentum sweeps stop when every node's residual / a_P is below tol * u_ref.
    double velocity_tolerance = 1e-5;
    /// The last pressure solve also brings the column's global mass balance (inlet - outlet -
    /// storage) below this share of max(|inlet flux|, |sum V d af/dt|).
    double mass_balance_tolerance = 1e-9;
    int max_pressure_iterations = 1000;
    int max_velocity_sweeps = 1000;
    /// Above this a step warns once (stderr) and flags its statistics. It sits above the
    /// coupling's sub-step target (CouplingSettings::max_courant, 0.5), which is met through a
    /// prediction from the last step: its small misses (0.501) are not worth a warning.
    double courant_warning = 0.6;
    double courant_limit = 1.0;    ///< above this a step throws run_error; set to infinity to allow
    bool momentum_predictor = true;
    /// The viscous term in full, div(af tau) with tau = mu (grad u + grad u^T) - 2/3 mu div(u) I:
    /// div(af mu grad u) implicit, the rest, div(af mu ((grad u)^T - 2/3 div(u) I)), an explicit
    /// source from the velocity at the start of the step. false: div(af mu grad u) only (both parts
    /// vanish for uniform af and div(u) = 0; the switch is there to compare).
    bool full_viscous_stress = true;
    /// The threads of the solver's loops and of its pressure solver; a coupled model gives its
    /// DEM the same context (CfdDem checks).
    ExecutionContext execution{};

    void validate() const {
        require_in_range("PISO inlet velocity", inlet_velocity, -1e3, 1e3, false, "Give Us in m/s");
        if (correctors < 1 || correctors > 8)
            grainflow::detail::fail("PISO correctors = {} is out of range: it must lie in [1, 8] (the paper uses 2)", correctors);
        require_in_range("pressure tolerance", pressure_tolerance, 0.0, 0.1, true, "The paper uses 1e-6");
        require_in_range("velocity tolerance", velocity_tolerance, 0.0, 0.1, true, "The paper uses 1e-5");
        require_in_range("mass balance tolerance", mass_balance_tolerance, 0.0, 0.1, true);
        require_in_range("pressure relative tolerance", pressure_relative_tolerance, 0.0, 1.0, false,
                         "Use 0 to solve every corrector to pressure_tolerance");
        require_positive("Courant warning level", courant_warning);
        require_positive("Courant limit", courant_limit == std::numeric_limits<double>::infinity() ? 1.0 : courant_limit,
                         "Use infinity to switch the Courant error off");
        if (max_pressure_iterations < 1 || max_velocity_sweeps < 1)
            throw error("PISO iteration limits must be >= 1");
        execution.validate();
    }
};

/// Volume-averaged incompressible Navier-Stokes ("model A") on a staggered cut-cell grid, PISO.
///
///   d af/dt + div(af u) = 0
///   rho (d(af u)/dt + div(af u u)) = -af grad p + div(af tau) - K (u - v_p)
///   tau = mu (grad u + grad u^T) - 2/3 mu div(u) I
///
/// Finite volumes: pressure, af, K and the source in the cells; each velocity component on its
/// faces with its own (staggered) control volume. Implicit Euler in time, upwind convection with
/// the fluxes of the previous step, central diffusion div(af mu grad u) implicit and the rest of
/// div(af tau) explicit (PisoSettings::full_viscous_stress), no-slip on the cut wall through a wall
/// conductance. The coupling gives af, d af/dt, K, the source and the inlet velocity to
/// step(dt, sources); a solver on its own takes its fields as they are set, step(dt). See docs
/// (fluid theory) for the discretisation.
///
/// The solver holds no pointer into itself: it can be moved (a coupled model takes it by value)
/// and copied when its pressure solver can (Multigrid can; EigenCG, holding Eigen's solver by
/// pointer, cannot). A moved or copied solver steps bit for bit as the original would.
///
/// `Domain` (fluid/domain.hpp) is the part of the grid it steps: the whole grid (WholeGrid), or
/// over MPI one slab of cell layers per rank (parallel::GridSlab with parallel::SlabPressureSolver),
/// each rank updating its own layers and refreshing the one-layer halos it reads (af, d af/dt, K
/// and S as the step starts; af and pf on the faces; velocities after each colour of a
/// Gauss-Seidel sweep; fluxes after each predicted flux; the pressure after each solve). The
/// fields keep the whole grid's shape on every rank, but only the rank's own layers and its halo
/// are current there. On the whole grid every halo refresh and reduction is nothing, and the step
/// is the one this solver has always taken, bit for bit.
template <concepts::LinearSolver PressureSolver = solvers::Multigrid, concepts::FluidDomain Domain = WholeGrid>
class VansPiso {
public:
    VansPiso(Grid grid, FluidProperties fluid, PisoSettings settings = {}, PressureSolver solver = {},
             Domain domain = {})
        : grid_(std::move(grid)), fluid_(fluid), settings_(settings), solver_(std::move(solver)),
          domain_(std::move(domain)), f_(grid_) {
        domain_.attach(grid_);
        fluid_.validate();
        settings_.validate();
        settings_.execution = settings_.execution.resolved();
        threads_ = settings_.execution.threads;
        solver_.set_execution(settings_.execution);
        for (int d = 0; d < 3; ++d) init_component(d);
        psys_.resize(grid_.nx(), grid_.ny(), grid_.nz());
        for (Index c = 0; c < grid_.size(); ++c) psys_.active[c] = grid_.is_open(c);
        rhs_.assign(static_cast<std::size_t>(grid_.size()), 0.0);
        strain_.assign(static_cast<std::size_t>(grid_.size()), {0.0, 0.0, 0.0});
        par_ = grid_.size() >= 30000;
        set_inlet_velocity(settings_.inlet_velocity);
    }

    const Grid& grid() const { return grid_; }
    FluidFields& fields() { return f_; }
    const FluidFields& fields() const { return f_; }
    const FluidProperties& fluid() const { return fluid_; }
    const PisoSettings& settings() const { return settings_; }
    /// The threads its loops run on (settings().execution with 0 resolved).
    const ExecutionContext& execution() const { return settings_.execution; }
    PressureSolver& pressure_solver() { return solver_; }
    /// The cell layers this solver steps and the halo exchanges it makes (fluid/domain.hpp).
    const Domain& domain() const { return domain_; }
    const StencilSystem& pressure_system() const { return psys_; }
    const std::vector<double>& pressure_rhs() const { return rhs_; }
    double time() const { return time_; }
    long steps() const { return steps_; }
    const StepStats& last_stats() const { return stats_; }
    double inlet_velocity() const { return settings_.inlet_velocity; }

    void set_inlet_velocity(double us) {
        require_in_range("PISO inlet velocity", us, -1e3, 1e3, false, "Give Us in m/s");
        settings_.inlet_velocity = us;
    }
    /// d af/dt is zero across the next step: af_old = af (call after the first mapping of the bed).
    void mark_void_fraction_baseline() {
        f_.void_fraction_old = f_.void_fraction;
        history_ = true;
    }
    /// The bed as it stands before the first coupled step: af becomes the fields' af and its own
    /// baseline (mark_void_fraction_baseline), so that output at the start shows it.
    void set_void_fraction_baseline(std::span<const double> af) {
        check_cell_values("baseline void fraction", af.size());
        std::copy(af.begin(), af.end(), f_.void_fraction.begin());
        mark_void_fraction_baseline();
    }

    /// Plug flow af w = Us on every open z face and zero lateral velocity: a divergence-free start
    /// when af is uniform in each layer.
    void set_plug_flow() {
        const int nx = grid_.nx(), ny = grid_.ny(), nz = grid_.nz();
        const double az = grid_.face_area(2), us = settings_.inlet_velocity;
        std::fill(f_.u.begin(), f_.u.end(), 0.0);
        std::fill(f_.v.begin(), f_.v.end(), 0.0);
        std::fill(f_.flux_x.begin(), f_.flux_x.end(), 0.0);
        std::fill(f_.flux_y.begin(), f_.flux_y.end(), 0.0);
        for (int k = 0; k <= nz; ++k)
            for (int j = 0; j < ny; ++j)
                for (int i = 0; i < nx; ++i) {
                    const Index n = grid_.face_index(2, i, j, k);
                    const double th = grid_.open_fraction(i, j);
                    const double af = f_.void_fraction[grid_.index(i, j, std::min(k, nz - 1))];
                    f_.w[n] = th > 0.0 ? us / af : 0.0;
                    f_.flux_z[n] = us * th * az;
                }
    }

    /// One PISO step of length dt with the coupling's sources (fluid/coupling_sources.hpp): af, K
    /// and S become the fields' (output and analysers read them there), the inlet takes Us, and
    /// d af/dt enters as af_old = af - dt * rate. The solver keeps af_old, not the rate, because
    /// its momentum equation needs af_old itself, in d(af u)/dt; its continuity equation then takes
    /// (af - af_old) / dt, which is the given rate up to rounding. This is the arithmetic the
    /// coupling has had from the start (it wrote af_old into the fields), kept bit for bit.
    const StepStats& step(double dt, const CouplingSources& s) {
        require_positive("fluid time step", dt, "Give the CFD time step in s (the paper uses 2e-4)");
        check_cell_values("void fraction", s.void_fraction.size());
        check_cell_values("d af/dt", s.void_fraction_rate.size());
        check_cell_values("exchange coefficient K", s.exchange_coefficient.size());
        check_cell_values("exchange source", s.exchange_source.size());
        set_inlet_velocity(s.inlet_velocity);
        const Index n = grid_.size();
#pragma omp parallel for schedule(static) if (par_) num_threads(threads_)
        for (Index c = 0; c < n; ++c) {
            const auto sc = static_cast<std::size_t>(c);
            f_.void_fraction[sc] = s.void_fraction[sc];
            f_.void_fraction_old[sc] = s.void_fraction[sc] - dt * s.void_fraction_rate[sc];
            f_.exchange_coefficient[sc] = s.exchange_coefficient[sc];
            f_.exchange_source[sc] = s.exchange_source[sc];
        }
        // The sources need only be right on this domain's own layers: its halo comes from its
        // neighbours' (nothing to do on the whole grid).
        refresh_cells(f_.void_fraction);
        refresh_cells(f_.void_fraction_old);
        refresh_cells(f_.exchange_coefficient);
        static_assert(sizeof(Vec3) == 3 * sizeof(double));
        domain_.refresh_halo(std::span<double>(f_.exchange_source.data()->data(), 3 * f_.exchange_source.size()),
                             3 * grid_.layer_size());
        history_ = true;
        return step(dt);
    }

    /// One PISO step of length dt with the fields as they are set; af_old is the last step's af
    /// (or the baseline), so d af/dt = (af - af_old) / dt.
    const StepStats& step(double dt) {
        const auto t0 = std::chrono::steady_clock::now();
        require_positive("fluid time step", dt, "Give the CFD time step in s (the paper uses 2e-4)");
        check_fields();
        if (steps_ == 0 && !history_) f_.void_fraction_old = f_.void_fraction;
        history_ = true;
        stats_ = StepStats{};
        stats_.dt = dt;
        uref_ = reference_velocity();
        stats_.reference_velocity = uref_;
        // The inlet plane's w nodes: on the domain that holds it, and on the one whose halo it is.
        if (domain_.layer_begin() <= 1) set_inlet();
        auto lap = [t = std::chrono::steady_clock::now()]() mutable {
            const auto now = std::chrono::steady_clock::now();
            const double s = std::chrono::duration<double>(now - t).count();
            t = now;
            return s;
        };
        for (int d = 0; d < 3; ++d) {
            node_coefficients(d);
            refresh_nodes(d, comp_[d].afn);
        }
        refresh_nodes(2, comp_[2].pf);
        if (settings_.full_viscous_stress) {
            cell_strain();
            for (int d = 0; d < 3; ++d) explicit_stress(d);
        }
        for (int d = 0; d < 3; ++d) assemble(d, dt);
        refresh_nodes(2, comp_[2].ap);  // the pressure couplings of the top layer need the w node above it
        stats_.assemble_seconds = lap();
        if (settings_.momentum_predictor) predictor();
        stats_.predictor_seconds = lap();
        build_pressure_system();
        solver_.setup(psys_);
        double psec = lap();
        const double scale = uref_ * grid_.face_area(2);
        const double qref = mass_reference(dt);
        for (int c = 0; c < settings_.correctors; ++c) {
            for (int d = 0; d < 3; ++d) predicted_flux(d);
            refresh_nodes(2, f_.flux_z);  // the top layer's continuity needs the flux through its lid
            pressure_rhs(dt);
            SolveControl ctl{settings_.pressure_tolerance, scale, settings_.max_pressure_iterations};
            if (c + 1 == settings_.correctors)
                ctl.sum_target = settings_.mass_balance_tolerance * qref;
            else
                ctl.relative_tolerance = settings_.pressure_relative_tolerance;
            lap();
            auto st = solver_.solve(psys_, rhs_, f_.pressure, ctl);
            psec += lap();
            stats_.pressure[c] = st;
            stats_.pressure_iterations += st.iterations;
            ++stats_.pressure_solves;
            for (int d = 0; d < 3; ++d) {
                correct(d);
                refresh_nodes(d, f_.velocity(d));  // the next corrector's HbyA reads the neighbours
            }
        }
        for (int d = 0; d < 3; ++d) refresh_nodes(d, f_.flux(d));  // the next step's convection
        stats_.pressure_seconds = psec;
        time_ += dt;
        ++steps_;
        stats_.time = time_;
        finish_statistics(dt);
        f_.void_fraction_old = f_.void_fraction;
        stats_.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if (stats_.max_courant > settings_.courant_warning) {
            stats_.courant_warning = true;
            if (!warned_ && domain_.lead()) {
                std::fprintf(stderr,
                             "grainflow warning: fluid Courant number %.3g exceeds %.3g at t = %.6g s; reduce the "
                             "CFD time step\n",
                             stats_.max_courant, settings_.courant_warning, time_);
            }
            warned_ = true;
        }
        if (stats_.max_courant > settings_.courant_limit)
            throw run_error(fmt::format("fluid Courant number {:.4g} exceeds the limit {} at t = {} s: reduce the CFD "
                                        "time step below {:.3g} s, or raise PisoSettings::courant_limit",
                                        stats_.max_courant, settings_.courant_limit, time_,
                                        dt * settings_.courant_warning / stats_.max_courant));
        return stats_;
    }

    /// Restart state (core/state.hpp): every field, the face pressure gradients the particles
    /// read, the last step's statistics (the coupling sizes its sub-steps from its Courant
    /// number), the clock.
    /// The momentum and pressure coefficients are rebuilt from these at every step.
    template <class V>
    void visit_state(V&& v) {
        v("void_fraction", f_.void_fraction);
        v("void_fraction_old", f_.void_fraction_old);
        v("pressure", f_.pressure);
        v("exchange_coefficient", f_.exchange_coefficient);
        v("exchange_source", f_.exchange_source);
        v("u", f_.u);
        v("v", f_.v);
        v("w", f_.w);
        v("flux_x", f_.flux_x);
        v("flux_y", f_.flux_y);
        v("flux_z", f_.flux_z);
        v("gradp_x", comp_[0].gradp);
        v("gradp_y", comp_[1].gradp);
        v("gradp_z", comp_[2].gradp);
        // The last step's statistics without its wall-clock timings (not state, and never the
        // same twice); the per-corrector solve records are not kept either.
        v("last_stats/time", stats_.time);
        v("last_stats/dt", stats_.dt);
        v("last_stats/pressure_solves", stats_.pressure_solves);
        v("last_stats/pressure_iterations", stats_.pressure_iterations);
        v("last_stats/velocity_sweeps", stats_.velocity_sweeps);
        v("last_stats/velocity_residual", stats_.velocity_residual);
        v("last_stats/max_courant", stats_.max_courant);
        v("last_stats/max_divergence", stats_.max_divergence);
        v("last_stats/inlet_flux", stats_.inlet_flux);
        v("last_stats/outlet_flux", stats_.outlet_flux);
        v("last_stats/storage_rate", stats_.storage_rate);
        v("last_stats/reference_velocity", stats_.reference_velocity);
        v("last_stats/courant_warning", stats_.courant_warning);
        v("time", time_);
        v("steps", steps_);
        v("void_fraction_history", history_);
        v("courant_warned", warned_);
        v("inlet_velocity", settings_.inlet_velocity);
    }
    /// After visit_state restored the state: checks the field sizes against the grid.
    void after_restore() {
        const auto nc = static_cast<std::size_t>(grid_.size());
        bool ok = f_.void_fraction.size() == nc && f_.void_fraction_old.size() == nc && f_.pressure.size() == nc &&
                  f_.exchange_coefficient.size() == nc && f_.exchange_source.size() == nc;
        for (int d = 0; d < 3; ++d)
            ok = ok && f_.velocity(d).size() == static_cast<std::size_t>(grid_.face_count(d)) &&
                 f_.flux(d).size() == f_.velocity(d).size() && comp_[d].gradp.size() == comp_[d].ap.size();
        if (!ok)
            throw error("the restored fluid fields do not fit the grid: the checkpoint is of another grid (give the "
                        "--cells of the run that wrote it)");
        set_inlet_velocity(settings_.inlet_velocity);
    }

    // ---- queries -------------------------------------------------------------------------------

    /// Interstitial fluid velocity at x, trilinear in each staggered component (walls give 0).
    Vec3 velocity_at(const Vec3& x) const {
        Vec3 r;
        for (int d = 0; d < 3; ++d) r[d] = sample(d, f_.velocity(d), x, false);
        return r;
    }
    /// grad p at x, trilinear in the face gradients; closed faces and the inlet face are left out
    /// of the stencil and the weights renormalised (so a particle at the wall sees the bed's dp/dz).
    Vec3 pressure_gradient_at(const Vec3& x) const {
        Vec3 r;
        for (int d = 0; d < 3; ++d) r[d] = sample(d, comp_[d].gradp, x, true);
        return r;
    }
    /// Open-area weighted mean pressure of the cross-section at height z, linear between layer
    /// centres; zero gradient below the first centre (dp/dn = 0 at the inlet), 0 at the outlet.
    double mean_pressure_at(double z) const {
        const int nz = grid_.nz();
        const double s = (z - grid_.origin().z()) / grid_.dz() - 0.5;
        if (s <= 0.0) return layer_mean_pressure(0);
        if (s >= nz - 1) {
            const double t = std::min(1.0, (s - (nz - 1)) / 0.5);
            return (1.0 - t) * layer_mean_pressure(nz - 1);
        }
        const int k = static_cast<int>(std::floor(s));
        const double t = s - k;
        return (1.0 - t) * layer_mean_pressure(k) + t * layer_mean_pressure(k + 1);
    }
    double layer_mean_pressure(int k) const {
        double a = 0.0, p = 0.0;
        for (int j = 0; j < grid_.ny(); ++j)
            for (int i = 0; i < grid_.nx(); ++i) {
                const double th = grid_.open_fraction(i, j);
                a += th;
                p += th * f_.pressure[grid_.index(i, j, k)];
            }
        return a > 0.0 ? p / a : 0.0;
    }
    /// Cell-centred interstitial velocity (mean of the two faces of each component).
    Vec3 cell_velocity(int i, int j, int k) const {
        return {0.5 * (f_.u[grid_.face_index(0, i, j, k)] + f_.u[grid_.face_index(0, i + 1, j, k)]),
                0.5 * (f_.v[grid_.face_index(1, i, j, k)] + f_.v[grid_.face_index(1, i, j + 1, k)]),
                0.5 * (f_.w[grid_.face_index(2, i, j, k)] + f_.w[grid_.face_index(2, i, j, k + 1)])};
    }
    /// Only the cell layers [k_begin, k_end) (default: all) are written, the others left as
    /// they are (a slab over MPI ranks computes its own layers).
    void cell_velocities(std::vector<Vec3>& out, int k_begin = 0, int k_end = -1) const {
        out.resize(static_cast<std::size_t>(grid_.size()));
        if (k_end < 0) k_end = grid_.nz();
        for (int k = k_begin; k < k_end; ++k)
            for (int j = 0; j < grid_.ny(); ++j)
                for (int i = 0; i < grid_.nx(); ++i) out[grid_.index(i, j, k)] = cell_velocity(i, j, k);
    }
    /// Cell-centred grad p: per component the mean of the gradients on the cell's two faces of
    /// that direction, leaving out closed, wall and inlet faces (one open face: its value; none: 0).
    /// Layers [k_begin, k_end) only, as cell_velocities.
    void cell_pressure_gradients(std::vector<Vec3>& out, int k_begin = 0, int k_end = -1) const {
        out.resize(static_cast<std::size_t>(grid_.size()));
        const int nx = grid_.nx(), ny = grid_.ny();
        if (k_end < 0) k_end = grid_.nz();
#pragma omp parallel for schedule(static) if (par_) num_threads(threads_)
        for (int k = k_begin; k < k_end; ++k)
            for (int j = 0; j < ny; ++j)
                for (int i = 0; i < nx; ++i) {
                    Vec3 g = Vec3::Zero();
                    for (int d = 0; d < 3; ++d) {
                        const auto& c = comp_[d];
                        const Index lo = c.node(i, j, k);
                        const Index hi = c.node(i + (d == 0), j + (d == 1), k + (d == 2));
                        const bool a = c.state[lo] == unknown, b = c.state[hi] == unknown;
                        const int n = a + b;
                        g[d] = n ? ((a ? c.gradp[lo] : 0.0) + (b ? c.gradp[hi] : 0.0)) / n : 0.0;
                    }
                    out[static_cast<std::size_t>(grid_.index(i, j, k))] = g;
                }
    }
    /// The explicit part of the viscous term on the nodes of component `axis` (0 x, 1 y, 2 z; node
    /// (i, j, k) at grid().face_index(axis, i, j, k)) per unit open control volume (N/m^3): row
    /// `axis` of div(af mu ((grad u)^T - 2/3 div(u) I)), from the velocity at the start of the
    /// last step. Zero off the unknown nodes, on the outlet nodes, and with full_viscous_stress off.
    void explicit_viscous_source(int axis, std::vector<double>& out) const {
        const auto& c = comp_[axis];
        const CutLattice& L = lattice(axis);
        const double vol = grid_.cell_volume();
        out.assign(c.stress.size(), 0.0);
        for (int k = 0; k < c.nz; ++k)
            for (int j = 0; j < c.ny; ++j)
                for (int i = 0; i < c.nx; ++i) {
                    const Index n = c.node(i, j, k);
                    const double vn = L.area[L.node(i, j)] * vol;
                    if (c.stress[n] != 0.0 && vn > 0.0) out[static_cast<std::size_t>(n)] = c.stress[n] / vn;
                }
    }
    /// Net outflow + V d af/dt of every cell (m^3/s) with the current fluxes, for checks.
    double cell_imbalance(Index c, double dt) const {
        const auto [i, j, k] = grid_.ijk(c);
        return f_.flux_x[grid_.face_index(0, i + 1, j, k)] - f_.flux_x[grid_.face_index(0, i, j, k)] +
               f_.flux_y[grid_.face_index(1, i, j + 1, k)] - f_.flux_y[grid_.face_index(1, i, j, k)] +
               f_.flux_z[grid_.face_index(2, i, j, k + 1)] - f_.flux_z[grid_.face_index(2, i, j, k)] +
               grid_.open_volume(c) * (f_.void_fraction[c] - f_.void_fraction_old[c]) / dt;
    }

private:
    enum : std::uint8_t { inactive = 0, unknown = 1, fixed = 2 };

    /// One velocity component with its staggered lattice of nodes (faces of the cells).
    struct Component {
        int nx = 0, ny = 0, nz = 0;
        std::vector<std::uint8_t> state;
        std::vector<double> face_open;  ///< open fraction of the pressure face the node sits on (2-D)
        std::vector<double> ap, b, aw, ae, as, an, ab, at;
        std::vector<double> pf;  ///< af_face * open face area: flux = pf * velocity, force = pf * dp
        std::vector<double> afn, afo, old, hbya, gradp;
        /// Per 2-D node and control-volume face (-x, +x, -y, +y, -z, +z): open area / node distance
        /// (m); times mu af it is the diffusion coefficient. The column is z-invariant, so 2-D.
        std::vector<double> geo;
        std::vector<double> cv_area;  ///< per 2-D node and control-volume face as geo: open area (m^2)
        std::vector<double> stress;   ///< explicit viscous force on the control volume (N), scratch of the step
        /// 1 where the node is an interior one: unknown, not on the outlet, with its six neighbours
        /// unknown and every control-volume face open, so that its assembly needs no boundary test.
        std::vector<std::uint8_t> plain;
        Index node(int i, int j, int k) const { return i + static_cast<Index>(nx) * (j + static_cast<Index>(ny) * k); }
    };

    Grid grid_;
    FluidProperties fluid_;
    PisoSettings settings_;
    PressureSolver solver_;
    Domain domain_;
    FluidFields f_;
    std::array<Component, 3> comp_;
    StencilSystem psys_;
    std::vector<double> rhs_;
    /// Cell-centred (du/dx, dv/dy, dw/dz) at the start of the step, scratch of the explicit stress.
    std::vector<std::array<double, 3>> strain_;
    StepStats stats_;
    double time_ = 0.0;
    long steps_ = 0;
    double uref_ = 1.0;
    bool history_ = false;
    /// Loops run under OpenMP only on grids big enough to pay for the fork (small test grids do not),
    /// on the threads of the execution context.
    bool par_ = false;
    int threads_ = 1;
    bool warned_ = false;

    const std::vector<double>& flux_of(int d) const { return f_.flux(d); }
    /// The 2-D lattice of component d's nodes: looked up in the grid, not kept as a pointer into
    /// it, so that the solver can be moved and copied.
    const CutLattice& lattice(int d) const {
        return d == 0 ? grid_.x_volumes() : d == 1 ? grid_.y_volumes() : grid_.cell_lattice();
    }

    // The domain's own layers: cells [k_begin(), k_end()); the nodes of component d on
    // [k_begin(), node_end(d)), which adds the outlet plane of w to the domain holding the top.
    int k_begin() const { return domain_.layer_begin(); }
    int k_end() const { return domain_.layer_end(); }
    int node_end(int d) const { return domain_.layer_end() + (d == 2 && domain_.has_top() ? 1 : 0); }
    void refresh_cells(std::vector<double>& v) { domain_.refresh_halo(std::span<double>(v), grid_.layer_size()); }
    void refresh_nodes(int d, std::vector<double>& v) {
        domain_.refresh_halo(std::span<double>(v), static_cast<Index>(comp_[d].nx) * comp_[d].ny);
    }

    void init_component(int d) {
        auto& c = comp_[d];
        c.nx = grid_.nx() + (d == 0);
        c.ny = grid_.ny() + (d == 1);
        c.nz = grid_.nz() + (d == 2);
        const auto n = static_cast<std::size_t>(c.nx) * c.ny * c.nz;
        c.state.assign(n, inactive);
        c.face_open.assign(static_cast<std::size_t>(c.nx) * c.ny, 0.0);
        for (auto* v : {&c.ap, &c.b, &c.aw, &c.ae, &c.as, &c.an, &c.ab, &c.at, &c.pf, &c.afn, &c.afo, &c.old, &c.hbya,
                        &c.gradp, &c.stress})
            v->assign(n, 0.0);
        for (int j = 0; j < c.ny; ++j)
            for (int i = 0; i < c.nx; ++i) c.face_open[i + static_cast<std::size_t>(c.nx) * j] = grid_.face_fraction(d, i, j);
        // Diffusion geometry. Nodes sit at the centroids of their open areas, so a lateral distance
        // is the centroid separation along the axis (a cut cell is shorter than h).
        const CutLattice& L = lattice(d);
        const double h[3] = {grid_.dx(), grid_.dy(), grid_.dz()};
        const double area[3] = {h[1] * h[2], h[0] * h[2], h[0] * h[1]};
        c.geo.assign(static_cast<std::size_t>(6) * c.nx * c.ny, 0.0);
        c.cv_area.assign(c.geo.size(), 0.0);
        for (int j = 0; j < c.ny; ++j)
            for (int i = 0; i < c.nx; ++i) {
                const Index l2 = L.node(i, j);
                for (int a = 0; a < 3; ++a)
                    for (int side = 0; side < 2; ++side) {
                        const double fr = a == 0   ? L.face_x[L.fx(i + side, j)]
                                          : a == 1 ? L.face_y[L.fy(i, j + side)]
                                                   : L.area[l2];
                        if (fr <= 0.0) continue;
                        double dist = h[a];
                        const int ni = i + (a == 0 ? 2 * side - 1 : 0), nj = j + (a == 1 ? 2 * side - 1 : 0);
                        if (a < 2 && ni >= 0 && ni < c.nx && nj >= 0 && nj < c.ny) {
                            const auto& cen = a == 0 ? L.centroid_x : L.centroid_y;
                            dist = std::max(0.25 * h[a], std::abs(cen[L.node(ni, nj)] - cen[l2]));
                        }
                        c.geo[6 * l2 + 2 * a + side] = fr * area[a] / dist;
                        c.cv_area[6 * l2 + 2 * a + side] = fr * area[a];
                    }
            }
        for (int k = 0; k < c.nz; ++k)
            for (int j = 0; j < c.ny; ++j)
                for (int i = 0; i < c.nx; ++i) {
                    if (c.face_open[i + static_cast<std::size_t>(c.nx) * j] <= 0.0) continue;
                    c.state[c.node(i, j, k)] = (d == 2 && k == 0) ? fixed : unknown;
                }
        c.plain.assign(n, 0);
        const Index stride[3] = {1, c.nx, static_cast<Index>(c.nx) * c.ny};
        const int dims[3] = {c.nx, c.ny, c.nz};
        for (int k = 0; k < c.nz; ++k)
            for (int j = 0; j < c.ny; ++j)
                for (int i = 0; i < c.nx; ++i) {
                    const Index m = c.node(i, j, k);
                    if (c.state[m] != unknown || (d == 2 && k == grid_.nz())) continue;
                    const int idx[3] = {i, j, k};
                    bool plain = true;
                    for (int a = 0; a < 3 && plain; ++a)
                        for (int side = 0; side < 2 && plain; ++side) {
                            const bool in_range = side ? idx[a] + 1 < dims[a] : idx[a] > 0;
                            plain = in_range && c.geo[6 * L.node(i, j) + 2 * a + side] > 0.0 &&
                                    c.state[m + (side ? stride[a] : -stride[a])] == unknown;
                        }
                    c.plain[m] = plain;
                }
    }

    void check_cell_values(const char* what, std::size_t n) const {
        if (n != static_cast<std::size_t>(grid_.size()))
            grainflow::detail::fail("the coupling's {} has {} values for a fluid grid of {} cells: give one per cell, "
                                    "in Grid::index order",
                                    what, n, grid_.size());
    }

    void check_fields() const {
        const Index first = grid_.layer_size() * k_begin(), n = grid_.layer_size() * k_end();
        bool bad = false;
#pragma omp parallel for schedule(static) reduction(|| : bad) if (par_) num_threads(threads_)
        for (Index c = first; c < n; ++c) {
            if (!grid_.is_open(c)) continue;
            const double af = f_.void_fraction[c], kc = f_.exchange_coefficient[c];
            bad = bad || !(af > 0.0 && af <= 1.0) || !(std::isfinite(kc) && kc >= 0.0) ||
                  !f_.exchange_source[c].allFinite();
        }
        if (!domain_.any(bad)) return;
        if (!bad) throw error("the fluid fields of another rank are out of range (its message names the cell)");
        for (Index c = first; c < n; ++c) {
            if (!grid_.is_open(c)) continue;
            const double af = f_.void_fraction[c];
            if (!(af > 0.0 && af <= 1.0)) {
                const auto [i, j, k] = grid_.ijk(c);
                grainflow::detail::fail("void_fraction at cell ({}, {}, {}) = {} is out of range: it must lie in (0, 1]. Bound "
                             "the mapped fluid fraction from below (alpha_min) and above (1)",
                             i, j, k, af);
            }
            const double kc = f_.exchange_coefficient[c];
            if (!(std::isfinite(kc) && kc >= 0.0)) {
                const auto [i, j, k] = grid_.ijk(c);
                grainflow::detail::fail("exchange coefficient K at cell ({}, {}, {}) = {} is out of range: it must be finite "
                             "and >= 0 (kg/m^3/s)",
                             i, j, k, kc);
            }
            if (!f_.exchange_source[c].allFinite()) {
                const auto [i, j, k] = grid_.ijk(c);
                grainflow::detail::fail("exchange source at cell ({}, {}, {}) is not finite", i, j, k);
            }
        }
    }

    double reference_velocity() const {
        double m = std::abs(settings_.inlet_velocity);
        for (int d = 0; d < 3; ++d) {
            const auto& v = f_.velocity(d);
            const Index layer = static_cast<Index>(comp_[d].nx) * comp_[d].ny;
            const Index first = layer * k_begin(), n = layer * node_end(d);
#pragma omp parallel for schedule(static) reduction(max : m) if (par_) num_threads(threads_)
            for (Index q = first; q < n; ++q) m = std::max(m, std::abs(v[q]));
        }
        return std::max(domain_.max(m), 1e-9);
    }

    /// The flux the global mass balance is measured against: max(|inlet flux|, |sum V d af/dt|).
    double mass_reference(double dt) const {
        double qin = 0.0, store = 0.0;
        if (domain_.has_bottom())
            for (int j = 0; j < grid_.ny(); ++j)
                for (int i = 0; i < grid_.nx(); ++i) qin += f_.flux_z[grid_.face_index(2, i, j, 0)];
        qin = domain_.sum(qin);
        const Index layer = grid_.layer_size(), k0 = k_begin();
        const auto& th = grid_.cell_lattice().area;  // open fraction per (i, j), the same on every layer
        const double vol = grid_.cell_volume() / dt;
        store = ordered_sum<1>(k_end() - k0, par_, [&](Index k, std::array<double, 1>& s) {
            for (Index q = 0; q < layer; ++q) {
                const Index c = q + layer * (k0 + k);
                s[0] += th[q] * vol * (f_.void_fraction[c] - f_.void_fraction_old[c]);
            }
        }, threads_)[0];
        store = domain_.sum(store);
        const double q = std::max(std::abs(qin), std::abs(store));
        return q > 0.0 ? q : uref_ * grid_.open_cross_section();
    }

    void set_inlet() {
        const double az = grid_.face_area(2), us = settings_.inlet_velocity;
        for (int j = 0; j < grid_.ny(); ++j)
            for (int i = 0; i < grid_.nx(); ++i) {
                const Index n = grid_.face_index(2, i, j, 0);
                const double th = grid_.open_fraction(i, j);
                f_.flux_z[n] = us * th * az;
                f_.w[n] = th > 0.0 ? us / f_.void_fraction[grid_.index(i, j, 0)] : 0.0;
            }
    }

    // Cells on the low and high side of node (i, j, k) of component d (-1 where there is none).
    std::array<Index, 2> node_cells(int d, int i, int j, int k) const {
        const int n[3] = {grid_.nx(), grid_.ny(), grid_.nz()};
        int lo[3] = {i, j, k};
        lo[d] -= 1;
        const Index cm = lo[d] >= 0 ? grid_.index(lo[0], lo[1], lo[2]) : -1;
        int hi[3] = {i, j, k};
        const Index cp = hi[d] < n[d] ? grid_.index(hi[0], hi[1], hi[2]) : -1;
        return {cm, cp};
    }

    /// af at the nodes (new and old), pf = af * open face area, and the old velocity.
    void node_coefficients(int d) {
        auto& c = comp_[d];
        const double area = grid_.face_area(d);
        const auto& vel = f_.velocity(d);
        const int kb = k_begin(), ke = node_end(d);
#pragma omp parallel for schedule(static) if (par_) num_threads(threads_)
        for (int k = kb; k < ke; ++k)
            for (int j = 0; j < c.ny; ++j)
                for (int i = 0; i < c.nx; ++i) {
                    const Index n = c.node(i, j, k);
                    if (c.state[n] == inactive) {
                        c.pf[n] = 0.0;
                        continue;
                    }
                    const auto [cm, cp] = node_cells(d, i, j, k);
                    double an, ao;
                    if (cm >= 0 && cp >= 0) {
                        an = 0.5 * (f_.void_fraction[cm] + f_.void_fraction[cp]);
                        ao = 0.5 * (f_.void_fraction_old[cm] + f_.void_fraction_old[cp]);
                    } else {
                        const Index cc = cm >= 0 ? cm : cp;
                        an = f_.void_fraction[cc];
                        ao = f_.void_fraction_old[cc];
                    }
                    c.afn[n] = an;
                    c.afo[n] = ao;
                    c.pf[n] = an * c.face_open[i + static_cast<Index>(c.nx) * j] * area;
                    c.old[n] = vel[n];
                }
    }

    /// Cell-centred (du/dx, dv/dy, dw/dz) of the current velocity, the Gauss averages over the open
    /// cell: (open area x u) on the high face minus the low face, over the open volume. The wall
    /// part of the surface integral is zero (no-slip), so in a cut cell this is still the exact
    /// mean derivative of the face values, and the sum is the divergence the pressure equation sees
    /// (for uniform af).
    void cell_strain() {
        const int nx = grid_.nx(), ny = grid_.ny();
        const CutLattice& L = grid_.cell_lattice();
        const double hx = grid_.dx(), hy = grid_.dy(), hz = grid_.dz();
        const int kb = std::max(0, k_begin() - 1), ke = k_end();
#pragma omp parallel for schedule(static) if (par_) num_threads(threads_)
        for (int k = kb; k < ke; ++k)
            for (int j = 0; j < ny; ++j)
                for (int i = 0; i < nx; ++i) {
                    const Index id = grid_.index(i, j, k);
                    const Index l2 = L.node(i, j);
                    const double th = L.area[l2];
                    auto& s = strain_[static_cast<std::size_t>(id)];
                    if (th <= 0.0) {
                        s = {0.0, 0.0, 0.0};
                        continue;
                    }
                    s[0] = (L.face_x[L.fx(i + 1, j)] * f_.u[grid_.face_index(0, i + 1, j, k)] -
                            L.face_x[L.fx(i, j)] * f_.u[grid_.face_index(0, i, j, k)]) /
                           (th * hx);
                    s[1] = (L.face_y[L.fy(i, j + 1)] * f_.v[grid_.face_index(1, i, j + 1, k)] -
                            L.face_y[L.fy(i, j)] * f_.v[grid_.face_index(1, i, j, k)]) /
                           (th * hy);
                    s[2] = (f_.w[grid_.face_index(2, i, j, k + 1)] - f_.w[grid_.face_index(2, i, j, k)]) / hz;
                }
    }

    /// Explicit viscous force of component d on each node's control volume (N): row d of
    /// div(af mu ((grad u)^T - 2/3 div(u) I)) integrated over the open volume, i.e. the flux of
    ///   R = af mu (du/dx_d, dv/dx_d, dw/dx_d) - 2/3 af mu div(u) e_d,
    /// through the control volume's faces with their open areas and the face af of the
    /// diffusion term (so tau stays symmetric face by face). On the two faces normal to d (cell
    /// centres) R_d uses the cell's strain and divergence (cell_strain); on the other faces (cell
    /// edges) R_a = af mu du_a/dx_d is the central difference along d of the two a-nodes of that
    /// edge. The velocity is the start-of-step one (deferred, as OpenFOAM's CFDEM solvers do).
    ///
    /// Boundaries. A closed face carries nothing: on a no-slip wall grad u = n (du/dn)^T, so the
    /// wall flux of R is (1/3) af mu n_d div(u): zero on the box walls and, for the z row, on the
    /// cylinder, neglected for the x and y rows on the cut wall. A closed node counts as the wall's
    /// zero velocity at the node (first order at the cut wall, like the wall shear). The inlet and
    /// outlet planes hold w nodes, so dw/dx_d there comes from the boundary values; the outlet
    /// nodes (half volumes, zero-gradient outflow) get no explicit source.
    void explicit_stress(int d) {
        auto& c = comp_[d];
        const CutLattice& L = lattice(d);
        const double inv_hd = 1.0 / grid_.spacing(d);
        const double mu = fluid_.viscosity;
        const int gnz = grid_.nz();
        const Index stride[3] = {1, c.nx, static_cast<Index>(c.nx) * c.ny};
        const Index cell_step = d == 0 ? 1 : d == 1 ? grid_.nx() : grid_.layer_size();  // cell cm = cp - cell_step
        // The two other components, the edge terms: their velocity (closed nodes hold zero, as
        // velocity_at relies on), their node strides along a and along d.
        const int other[2] = {(d + 1) % 3, (d + 2) % 3};
        const double* va[2];
        Index sa[2], sd[2];
        for (int e = 0; e < 2; ++e) {
            const auto& ca = comp_[other[e]];
            const Index st[3] = {1, ca.nx, static_cast<Index>(ca.nx) * ca.ny};
            va[e] = f_.velocity(other[e]).data();
            sa[e] = st[other[e]];
            sd[e] = st[d];
        }
        const int kb = k_begin(), ke = node_end(d);
#pragma omp parallel for schedule(static) if (par_) num_threads(threads_)
        for (int k = kb; k < ke; ++k)
            for (int j = 0; j < c.ny; ++j)
                for (int i = 0; i < c.nx; ++i) {
                    const Index n = c.node(i, j, k);
                    if (c.state[n] != unknown || (d == 2 && k == gnz)) {
                        c.stress[n] = 0.0;
                        continue;
                    }
                    const Index l2 = L.node(i, j);
                    const double afn = c.afn[n];
                    const double* area = &c.cv_area[6 * l2];
                    // af on the control-volume face (a, side), as the diffusion term takes it. An open
                    // lateral face always has its neighbour; in z the inlet and outlet planes have none.
                    auto face_af = [&](int a, int side) {
                        const bool in_range = a != 2 || (side ? k + 1 < c.nz : k > 0);
                        const Index nb = n + (side ? stride[a] : -stride[a]);
                        return in_range && c.state[nb] != inactive ? 0.5 * (afn + c.afn[nb]) : afn;
                    };
                    double sum = 0.0, edges = 0.0;
                    // Faces normal to d, at the centres of the node's two cells (both open).
                    const Index cp = grid_.index(i, j, k), cm = cp - cell_step;
                    for (int side = 0; side < 2; ++side) {
                        const double open = area[2 * d + side];
                        if (open <= 0.0) continue;
                        const auto& s = strain_[static_cast<std::size_t>(side ? cp : cm)];
                        const double r = s[d] - (2.0 / 3.0) * (s[0] + s[1] + s[2]);
                        sum += (side ? open : -open) * face_af(d, side) * r;
                    }
                    // Faces normal to a != d, on the cell edges: du_a/dx_d from the two a-nodes of
                    // the edge (the low one is the a-node of index (i, j, k)).
                    for (int e = 0; e < 2; ++e) {
                        const int a = other[e];
                        const auto& ca = comp_[a];
                        const Index m = ca.node(i, j, k);
                        const double* u = va[e];
                        for (int side = 0; side < 2; ++side) {
                            const double open = area[2 * a + side];
                            if (open <= 0.0) continue;
                            const Index q = side ? m + sa[e] : m;
                            edges += (side ? open : -open) * face_af(a, side) * (u[q] - u[q - sd[e]]);
                        }
                    }
                    c.stress[n] = mu * (sum + edges * inv_hd);
                }
    }

    /// Momentum coefficients of component d (without the pressure force).
    void assemble(int d, double dt) {
        auto& c = comp_[d];
        const CutLattice& L = lattice(d);
        const double h[3] = {grid_.dx(), grid_.dy(), grid_.dz()};
        const double vol = h[0] * h[1] * h[2];
        const double rho = fluid_.density, mu = fluid_.viscosity;
        const int gnz = grid_.nz();
        const Index stride[3] = {1, c.nx, static_cast<Index>(c.nx) * c.ny};
        const int dims[3] = {c.nx, c.ny, c.nz};
        const auto& vel = f_.velocity(d);
        // Faces of each axis per layer of the grid (the stride of a face index in k).
        const Index face_layer[3] = {static_cast<Index>(grid_.nx() + 1) * grid_.ny(),
                                     static_cast<Index>(grid_.nx()) * (grid_.ny() + 1), grid_.layer_size()};
        const int kb = k_begin(), ke = node_end(d);
#pragma omp parallel for schedule(static) if (par_) num_threads(threads_)
        for (int k = kb; k < ke; ++k)
            for (int j = 0; j < c.ny; ++j)
                for (int i = 0; i < c.nx; ++i) {
                    const Index n = c.node(i, j, k);
                    double* coef[6] = {&c.aw[n], &c.ae[n], &c.as[n], &c.an[n], &c.ab[n], &c.at[n]};
                    for (auto* p : coef) *p = 0.0;
                    if (c.state[n] != unknown) {
                        c.ap[n] = 1.0;
                        c.b[n] = c.state[n] == fixed ? f_.velocity(d)[n] : 0.0;
                        continue;
                    }
                    const Index l2 = L.node(i, j);
                    const bool outlet = d == 2 && k == gnz;
                    const double vf = outlet ? 0.5 : 1.0;
                    const double theta = L.area[l2];
                    const auto [cm, cp] = node_cells(d, i, j, k);
                    const int idx[3] = {i, j, k};
                    const double afn = c.afn[n];
                    double ap = 0.0, bb = 0.0;
                    const double* geo = &c.geo[6 * l2];
                    if (c.plain[n]) {
                        // The loop below without its boundary cases, in the same order of operations
                        // (bitwise the same coefficients); most nodes of a column are interior.
                        for (int a = 0; a < 3; ++a) {
                            const Index sa = stride[a];
                            const auto& fa = flux_of(a);
                            // The a-faces of cell cp at this node's (i, j, k), and of cell cm.
                            const Index fp = grid_.face_index(a, i, j, k);
                            const Index fm = fp - (d == 0 ? 1 : d == 1 ? grid_.nx() + (a == 0) : face_layer[a]);
                            const Index fs = a == 0 ? 1 : a == 1 ? grid_.nx() + (a == 0) : face_layer[a];
                            for (int side = 0; side < 2; ++side) {
                                const double sgn = side ? 1.0 : -1.0;
                                double flux;
                                if (a == d) {
                                    const auto& fd = flux_of(d);
                                    flux = sgn * 0.5 * (fd[n] + fd[n + (side ? stride[d] : -stride[d])]);
                                } else {
                                    double sum = 0.0;
                                    sum += fa[fp + side * fs];
                                    sum += fa[fm + side * fs];
                                    flux = sgn * 0.5 * sum;
                                }
                                flux *= rho;
                                const Index nb = n + (side ? sa : -sa);
                                const double coef_f = mu * (0.5 * (afn + c.afn[nb])) * geo[2 * a + side] + std::max(-flux, 0.0);
                                ap += coef_f;
                                *coef[2 * a + side] = coef_f;
                            }
                        }
                    } else
                    for (int a = 0; a < 3; ++a)
                        for (int side = 0; side < 2; ++side) {
                            double gf = geo[2 * a + side];
                            if (gf <= 0.0) continue;
                            if (a != 2 && outlet) gf *= 0.5;  // the outlet volume is half a cell high
                            const double sgn = side ? 1.0 : -1.0;
                            // Mass flux through this control-volume face, outward positive.
                            double flux;
                            if (a == d) {
                                const auto& fd = flux_of(d);
                                const bool has = side ? idx[d] + 1 < dims[d] : idx[d] > 0;
                                flux = sgn * 0.5 * (fd[n] + (has ? fd[n + (side ? stride[d] : -stride[d])] : fd[n]));
                            } else {
                                // the a-faces on this side of the two cells the node separates
                                int q[3] = {i, j, k};
                                q[a] += side;
                                const auto& fa = flux_of(a);
                                double s = 0.0;
                                if (cp >= 0) s += fa[grid_.face_index(a, q[0], q[1], q[2])];
                                if (cm >= 0) {
                                    q[d] -= 1;
                                    s += fa[grid_.face_index(a, q[0], q[1], q[2])];
                                }
                                flux = sgn * 0.5 * s;
                            }
                            flux *= rho;
                            // Neighbour or boundary on this side.
                            const bool in_range = side ? idx[a] + 1 < dims[a] : idx[a] > 0;
                            if (a == 2 && d != 2 && !in_range) {
                                if (side == 1) continue;  // outlet: zero gradient, no contribution
                                ap += 2.0 * mu * afn * gf + std::max(-flux, 0.0);  // inlet u = v = 0 at h/2
                                continue;
                            }
                            if (a == 2 && d == 2 && outlet && side == 1) continue;  // zero gradient
                            if (!in_range) {
                                ap += mu * afn * gf;  // closed by construction; defensive
                                continue;
                            }
                            const Index nb = n + (side ? stride[a] : -stride[a]);
                            const double afb = c.state[nb] == inactive ? afn : 0.5 * (afn + c.afn[nb]);
                            const double coef_f = mu * afb * gf + std::max(-flux, 0.0);
                            ap += coef_f;
                            if (c.state[nb] == unknown)
                                *coef[2 * a + side] = coef_f;
                            else if (c.state[nb] == fixed)
                                bb += coef_f * vel[nb];
                        }
                    ap += mu * afn * L.wall[l2] * h[2] * vf;
                    const double vn = theta * vol * vf;
                    const double tcoef = rho * vn * c.afo[n] / dt;
                    ap += tcoef;
                    bb += tcoef * c.old[n];
                    double kn, sn;
                    if (cm >= 0 && cp >= 0) {
                        kn = 0.5 * (f_.exchange_coefficient[cm] + f_.exchange_coefficient[cp]);
                        sn = 0.5 * (f_.exchange_source[cm][d] + f_.exchange_source[cp][d]);
                    } else {
                        const Index cc = cm >= 0 ? cm : cp;
                        kn = f_.exchange_coefficient[cc];
                        sn = f_.exchange_source[cc][d];
                    }
                    ap += kn * vn;
                    bb += sn * vn + c.stress[n];
                    c.ap[n] = ap;
                    c.b[n] = bb;
                }
    }

    double neighbour_sum(const Component& c, const std::vector<double>& x, Index n) const {
        const Index sy = c.nx, sz = static_cast<Index>(c.nx) * c.ny;
        double s = 0.0;
        if (c.aw[n] != 0.0) s += c.aw[n] * x[n - 1];
        if (c.ae[n] != 0.0) s += c.ae[n] * x[n + 1];
        if (c.as[n] != 0.0) s += c.as[n] * x[n - sy];
        if (c.an[n] != 0.0) s += c.an[n] * x[n + sy];
        if (c.ab[n] != 0.0) s += c.ab[n] * x[n - sz];
        if (c.at[n] != 0.0) s += c.at[n] * x[n + sz];
        return s;
    }

    /// p_high - p_low across an unknown node (i, j, k) of component d (its pressure force is
    /// pf * (p_low - p_high)). An unknown node always has both cells, except on the outlet plane
    /// of the w nodes, where p = 0 beyond it; so no search for the cells is needed.
    double pressure_difference(int d, int i, int j, int k) const {
        const Index cp = grid_.index(i, j, k);
        const Index cm = cp - (d == 0 ? 1 : d == 1 ? grid_.nx() : grid_.layer_size());
        const double pp = d == 2 && k == grid_.nz() ? 0.0 : f_.pressure[cp];
        return pp - f_.pressure[cm];
    }

    /// Momentum predictor: red-black Gauss-Seidel on each component with the old pressure.
    void predictor() {
        double worst = 0.0;
        for (int d = 0; d < 3; ++d) {
            auto& c = comp_[d];
            auto& x = f_.velocity(d);
            // b + the old pressure force, fixed during the sweeps (kept in hbya until the correctors).
            const int kb = k_begin(), ke = node_end(d);
#pragma omp parallel for schedule(static) if (par_) num_threads(threads_)
            for (int k = kb; k < ke; ++k)
                for (int j = 0; j < c.ny; ++j)
                    for (int i = 0; i < c.nx; ++i) {
                        const Index n = c.node(i, j, k);
                        c.hbya[n] = c.state[n] == unknown ? c.b[n] - c.pf[n] * pressure_difference(d, i, j, k) : 0.0;
                    }
            int sweep = 0;
            double res = 0.0;
            for (; sweep < settings_.max_velocity_sweeps; ++sweep) {
                res = 0.0;
                for (int colour = 0; colour < 2; ++colour) {
#pragma omp parallel for schedule(static) reduction(max : res) if (par_) num_threads(threads_)
                    for (int k = kb; k < ke; ++k)
                        for (int j = 0; j < c.ny; ++j)
                            for (int i = (colour + j + k) & 1; i < c.nx; i += 2) {
                                const Index n = c.node(i, j, k);
                                if (c.state[n] != unknown) continue;
                                const double xn = (neighbour_sum(c, x, n) + c.hbya[n]) / c.ap[n];
                                res = std::max(res, std::abs(xn - x[n]));
                                x[n] = xn;
                            }
                    // A colour reads only the other colour, so with its halo refreshed between
                    // the colours a sweep over the domains is the sweep over the whole grid.
                    refresh_nodes(d, x);
                }
                res = domain_.max(res);  // every domain takes the same number of sweeps
                // |x_new - x_old| of a Gauss-Seidel update is |r| / a_P at the time of the update.
                if (res <= settings_.velocity_tolerance * uref_) {
                    ++sweep;
                    break;
                }
            }
            stats_.velocity_sweeps += sweep;
            worst = std::max(worst, res / uref_);
        }
        stats_.velocity_residual = worst;
    }

    /// HbyA = (sum a_nb u_nb + b) / a_P and the flux it carries, pf * HbyA.
    void predicted_flux(int d) {
        auto& c = comp_[d];
        const auto& x = f_.velocity(d);
        auto& phi = f_.flux(d);
        const int kb = k_begin(), ke = node_end(d);
#pragma omp parallel for schedule(static) if (par_) num_threads(threads_)
        for (int k = kb; k < ke; ++k)
            for (int j = 0; j < c.ny; ++j)
                for (int i = 0; i < c.nx; ++i) {
                    const Index n = c.node(i, j, k);
                    if (c.state[n] == unknown) {
                        c.hbya[n] = (neighbour_sum(c, x, n) + c.b[n]) / c.ap[n];
                        phi[n] = c.pf[n] * c.hbya[n];
                    } else if (c.state[n] == inactive) {
                        phi[n] = 0.0;
                    }
                }
    }

    void build_pressure_system() {
        const int nx = grid_.nx(), ny = grid_.ny(), nz = grid_.nz();
        auto coef = [&](int d, int i, int j, int k) {
            const auto& c = comp_[d];
            const Index n = c.node(i, j, k);
            return c.state[n] == unknown ? c.pf[n] * c.pf[n] / c.ap[n] : 0.0;
        };
        const int kb = k_begin(), ke = k_end();
#pragma omp parallel for schedule(static) if (par_) num_threads(threads_)
        for (int k = kb; k < ke; ++k)
            for (int j = 0; j < ny; ++j)
                for (int i = 0; i < nx; ++i) {
                    const Index id = grid_.index(i, j, k);
                    if (!psys_.active[id]) {
                        psys_.diag[id] = 1.0;
                        psys_.cx[id] = psys_.cy[id] = psys_.cz[id] = 0.0;
                        continue;
                    }
                    psys_.cx[id] = i + 1 < nx ? coef(0, i + 1, j, k) : 0.0;
                    psys_.cy[id] = j + 1 < ny ? coef(1, i, j + 1, k) : 0.0;
                    psys_.cz[id] = k + 1 < nz ? coef(2, i, j, k + 1) : 0.0;
                    psys_.diag[id] = coef(0, i, j, k) + coef(0, i + 1, j, k) + coef(1, i, j, k) + coef(1, i, j + 1, k) +
                                     coef(2, i, j, k + 1) + (k > 0 ? coef(2, i, j, k) : 0.0);
                }
        // The layer below a slab: its coupling to the slab's first layer (the w nodes there are
        // the slab's), which the pressure solve over ranks takes as the slab's lower coupling.
        if (kb > 0)
            for (int j = 0; j < ny; ++j)
                for (int i = 0; i < nx; ++i) {
                    const Index id = grid_.index(i, j, kb - 1);
                    psys_.cz[id] = psys_.active[id] ? coef(2, i, j, kb) : 0.0;
                }
    }

    void pressure_rhs(double dt) {
        const int nx = grid_.nx(), ny = grid_.ny();
        const double vol = grid_.cell_volume();
        const int kb = k_begin(), ke = k_end();
#pragma omp parallel for schedule(static) if (par_) num_threads(threads_)
        for (int k = kb; k < ke; ++k)
            for (int j = 0; j < ny; ++j)
                for (int i = 0; i < nx; ++i) {
                    const Index id = grid_.index(i, j, k);
                    if (!psys_.active[id]) {
                        rhs_[id] = 0.0;
                        continue;
                    }
                    const double div = f_.flux_x[grid_.face_index(0, i + 1, j, k)] -
                                       f_.flux_x[grid_.face_index(0, i, j, k)] +
                                       f_.flux_y[grid_.face_index(1, i, j + 1, k)] -
                                       f_.flux_y[grid_.face_index(1, i, j, k)] +
                                       f_.flux_z[grid_.face_index(2, i, j, k + 1)] -
                                       f_.flux_z[grid_.face_index(2, i, j, k)];
                    const double store = grid_.open_fraction(i, j) * vol *
                                         (f_.void_fraction[id] - f_.void_fraction_old[id]) / dt;
                    rhs_[id] = -(div + store);
                }
    }

    /// phi = phi* - pf^2/a_P dp and u = HbyA - pf/a_P dp.
    void correct(int d) {
        auto& c = comp_[d];
        auto& x = f_.velocity(d);
        auto& phi = f_.flux(d);
        const int kb = k_begin(), ke = node_end(d);
#pragma omp parallel for schedule(static) if (par_) num_threads(threads_)
        for (int k = kb; k < ke; ++k)
            for (int j = 0; j < c.ny; ++j)
                for (int i = 0; i < c.nx; ++i) {
                    const Index n = c.node(i, j, k);
                    if (c.state[n] != unknown) continue;
                    const double dp = pressure_difference(d, i, j, k);
                    const double g = c.pf[n] / c.ap[n];
                    x[n] = c.hbya[n] - g * dp;
                    phi[n] -= c.pf[n] * g * dp;
                }
    }

    void finish_statistics(double dt) {
        const int nx = grid_.nx(), ny = grid_.ny(), nz = grid_.nz();
        double inlet = 0.0, outlet = 0.0;
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
                if (domain_.has_bottom()) inlet += f_.flux_z[grid_.face_index(2, i, j, 0)];
                if (domain_.has_top()) outlet += f_.flux_z[grid_.face_index(2, i, j, nz)];
            }
        stats_.inlet_flux = domain_.sum(inlet);
        stats_.outlet_flux = domain_.sum(outlet);
        const double vol = grid_.cell_volume();
        auto storage = [&](int i, int j, Index c) {
            return grid_.open_fraction(i, j) * vol * (f_.void_fraction[c] - f_.void_fraction_old[c]) / dt;
        };
        // The storage summed in thread order (reproducible: core/ordered_sum.hpp), then in domain order.
        const int cb = k_begin(), ce = k_end();
        const double store = domain_.sum(ordered_sum<1>(ce - cb, par_, [&](Index k, std::array<double, 1>& s) {
            for (int j = 0; j < ny; ++j)
                for (int i = 0; i < nx; ++i) {
                    const Index c = grid_.index(i, j, cb + static_cast<int>(k));
                    if (psys_.active[c]) s[0] += storage(i, j, c);
                }
        }, threads_)[0]);
        double maxdiv = 0.0;
#pragma omp parallel for schedule(static) reduction(max : maxdiv) if (par_) num_threads(threads_)
        for (int k = cb; k < ce; ++k)
            for (int j = 0; j < ny; ++j)
                for (int i = 0; i < nx; ++i) {
                    const Index c = grid_.index(i, j, k);
                    if (!psys_.active[c]) continue;
                    const double div = f_.flux_x[grid_.face_index(0, i + 1, j, k)] - f_.flux_x[grid_.face_index(0, i, j, k)] +
                                       f_.flux_y[grid_.face_index(1, i, j + 1, k)] - f_.flux_y[grid_.face_index(1, i, j, k)] +
                                       f_.flux_z[grid_.face_index(2, i, j, k + 1)] - f_.flux_z[grid_.face_index(2, i, j, k)];
                    maxdiv = std::max(maxdiv, std::abs(div + storage(i, j, c)));
                }
        stats_.storage_rate = store;
        stats_.max_divergence = domain_.max(maxdiv) / (uref_ * grid_.face_area(2));
        double co = 0.0;
        for (int d = 0; d < 3; ++d) {
            auto& c = comp_[d];
            const auto& x = f_.velocity(d);
            const double h = grid_.spacing(d);
            const int gnz = grid_.nz();
            const int kb = k_begin(), ke = node_end(d);
#pragma omp parallel for schedule(static) reduction(max : co) if (par_) num_threads(threads_)
            for (int k = kb; k < ke; ++k)
                for (int j = 0; j < c.ny; ++j)
                    for (int i = 0; i < c.nx; ++i) {
                        const Index m = c.node(i, j, k);
                        if (c.state[m] == inactive) {
                            c.gradp[m] = 0.0;
                            continue;
                        }
                        co = std::max(co, std::abs(x[m]) * dt / h);
                        if (c.state[m] != unknown) {
                            c.gradp[m] = 0.0;
                            continue;
                        }
                        const bool outlet = d == 2 && k == gnz;
                        c.gradp[m] = pressure_difference(d, i, j, k) / (outlet ? 0.5 * h : h);
                    }
            refresh_nodes(d, c.gradp);  // the particles near the slab's faces read them
        }
        stats_.max_courant = domain_.max(co);
    }

    /// Trilinear interpolation of a staggered nodal array of component d at x.
    double sample(int d, const std::vector<double>& val, const Vec3& x, bool masked) const {
        const auto& c = comp_[d];
        const Vec3& lo = grid_.origin();
        const int dims[3] = {c.nx, c.ny, c.nz};
        int i0[3];
        double t[3];
        for (int a = 0; a < 3; ++a) {
            double s = (x[a] - lo[a]) / grid_.spacing(a) - (a == d ? 0.0 : 0.5);
            s = std::clamp(s, 0.0, static_cast<double>(dims[a] - 1));
            int q = std::min(static_cast<int>(s), dims[a] - 2);
            i0[a] = q;
            t[a] = s - q;
        }
        double sum = 0.0, wsum = 0.0;
        for (int corner = 0; corner < 8; ++corner) {
            const int ci = i0[0] + (corner & 1), cj = i0[1] + ((corner >> 1) & 1), ck = i0[2] + ((corner >> 2) & 1);
            const double wgt = ((corner & 1) ? t[0] : 1.0 - t[0]) * (((corner >> 1) & 1) ? t[1] : 1.0 - t[1]) *
                               (((corner >> 2) & 1) ? t[2] : 1.0 - t[2]);
            const Index m = c.node(ci, cj, ck);
            if (masked && c.state[m] != unknown) continue;
            sum += wgt * val[m];
            wsum += wgt;
        }
        if (!masked) return sum;
        return wsum > 1e-12 ? sum / wsum : 0.0;
    }
};

/// The study's fluid solver for a coupled model (coupling/cfd_dem.hpp): on `grid`, with the
/// medium's density and viscosity, the PISO controls and their execution context (give the
/// DEM the same).
template <concepts::LinearSolver PressureSolver = solvers::Multigrid>
VansPiso<PressureSolver> make_vans_piso(Grid grid, const media::Fluid& medium, PisoSettings piso = {},
                                        PressureSolver solver = {}) {
    medium.validate();
    return VansPiso<PressureSolver>(std::move(grid), FluidProperties{medium.density, medium.viscosity}, piso,
                                    std::move(solver));
}

}  // namespace grainflow::fluid
