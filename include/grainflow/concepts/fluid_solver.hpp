#pragma once
#include <grainflow/core/types.hpp>
#include <grainflow/fluid/fields.hpp>
#include <grainflow/fluid/grid.hpp>
#include <grainflow/fluid/step_stats.hpp>
#include <concepts>
#include <vector>

namespace grainflow::concepts {

/// What the CFD-DEM coupling (coupling/cfd_dem.hpp) needs from a fluid solver, every call it
/// makes: its grid and fields (the coupling writes void_fraction, exchange_coefficient and
/// exchange_source before each step), the inlet velocity (a start-up ramp changes it), one step
/// and the statistics of the last (its Courant number sizes the next step's sub-steps), the
/// cell-centred velocity and pressure gradient (the particles read them through the mapping's
/// weights), point queries for the fluid forces and the analysers, and the restart hooks.
template <class F>
concept FluidSolver = requires(F f, const F cf, double dt, double us, const Vec3& x, double z,
                               std::vector<Vec3>& cells) {
    { cf.grid() } -> std::same_as<const fluid::Grid&>;
    { f.fields() } -> std::same_as<fluid::FluidFields&>;
    { f.set_inlet_velocity(us) };
    { f.step(dt) } -> std::convertible_to<const fluid::StepStats&>;
    { cf.last_stats() } -> std::convertible_to<const fluid::StepStats&>;
    { f.mark_void_fraction_baseline() };
    { f.after_restore() };  // after its visit_state (core/state.hpp) restored a checkpoint
    { cf.time() } -> std::convertible_to<double>;
    { cf.cell_velocities(cells) };
    { cf.cell_pressure_gradients(cells) };
    { cf.velocity_at(x) } -> std::convertible_to<Vec3>;
    { cf.pressure_gradient_at(x) } -> std::convertible_to<Vec3>;
    { cf.mean_pressure_at(z) } -> std::convertible_to<double>;
};

}  // namespace grainflow::concepts
