#pragma once
#include <grainflow/core/execution.hpp>
#include <grainflow/core/types.hpp>
#include <grainflow/fluid/coupling_sources.hpp>
#include <grainflow/fluid/fields.hpp>
#include <grainflow/fluid/grid.hpp>
#include <grainflow/fluid/step_stats.hpp>
#include <concepts>
#include <span>
#include <string_view>
#include <vector>

namespace grainflow::concepts {

namespace detail {
/// Stands for the restart visitors of core/state.hpp in the requirement below.
struct StateVisitor {
    template <class T>
    void operator()(std::string_view, T&) {}
};
}  // namespace detail

/// What the CFD-DEM coupling (coupling/cfd_dem.hpp) needs from a fluid solver, every call it
/// makes and no more. The coupling takes the solver by value, built outside, so it must be
/// movable. It reads the grid (the mapping is made on it), the fluid's density and viscosity
/// (checked against the medium the drag closure sees) and the execution context (checked
/// against the DEM's); gives the first mapping of the bed as the baseline of d af/dt; takes one
/// step with the coupling sources (af, d af/dt, K, S, the inlet velocity; fluid/coupling_sources.hpp)
/// and the statistics of the last (its Courant number sizes the next step's sub-steps); reads the
/// fields (the last step's af for the direct d af/dt, K and S for the exchange balance), the
/// cell-centred velocity and pressure gradient (the particles read them through the mapping's
/// weights) or the same at points; and saves and restores its state for a restart.
template <class F>
concept FluidSolver = std::movable<F> && requires(F f, const F cf, double dt, const fluid::CouplingSources& sources,
                                                  std::span<const double> af, const Vec3& x, std::vector<Vec3>& cells,
                                                  detail::StateVisitor& v) {
    { cf.grid() } -> std::same_as<const fluid::Grid&>;
    { cf.fluid().density } -> std::convertible_to<double>;
    { cf.fluid().viscosity } -> std::convertible_to<double>;
    { cf.execution() } -> std::convertible_to<ExecutionContext>;
    { f.set_void_fraction_baseline(af) };
    { f.step(dt, sources) } -> std::convertible_to<const fluid::StepStats&>;
    { cf.last_stats() } -> std::convertible_to<const fluid::StepStats&>;
    { cf.fields() } -> std::same_as<const fluid::FluidFields&>;
    { cf.cell_velocities(cells) };
    { cf.cell_pressure_gradients(cells) };
    { cf.velocity_at(x) } -> std::convertible_to<Vec3>;
    { cf.pressure_gradient_at(x) } -> std::convertible_to<Vec3>;
    { f.visit_state(v) };   // core/state.hpp
    { f.after_restore() };  // after its visit_state restored a checkpoint
};

}  // namespace grainflow::concepts
