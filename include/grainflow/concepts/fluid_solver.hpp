#pragma once
#include <grainflow/core/types.hpp>
#include <grainflow/fluid/fields.hpp>
#include <grainflow/fluid/grid.hpp>
#include <grainflow/fluid/step_stats.hpp>
#include <concepts>

namespace grainflow::concepts {

/// What the CFD-DEM coupling needs from a fluid solver: its grid and fields (the coupling writes
/// void_fraction, exchange_coefficient and exchange_source before each step), one step, and point
/// queries for the fluid forces on the particles and for the analysers.
template <class F>
concept FluidSolver = requires(F f, const F cf, double dt, const Vec3& x, double z) {
    { cf.grid() } -> std::same_as<const fluid::Grid&>;
    { f.fields() } -> std::same_as<fluid::FluidFields&>;
    { f.step(dt) } -> std::convertible_to<const fluid::StepStats&>;
    { f.mark_void_fraction_baseline() };
    { f.after_restore() };  // after its visit_state (core/state.hpp) restored a checkpoint
    { cf.time() } -> std::convertible_to<double>;
    { cf.velocity_at(x) } -> std::convertible_to<Vec3>;
    { cf.pressure_gradient_at(x) } -> std::convertible_to<Vec3>;
    { cf.mean_pressure_at(z) } -> std::convertible_to<double>;
};

}  // namespace grainflow::concepts
