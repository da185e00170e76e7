#pragma once
#include <grainflow/core/execution.hpp>
#include <grainflow/fluid/linear_solver/stencil.hpp>
#include <concepts>
#include <span>
#include <string_view>

namespace grainflow::concepts {

/// A solver of the symmetric positive definite 7-point pressure system. `setup` is called once per
/// fluid step (the matrix changes with af, K and dt); `solve` once per PISO corrector, starting
/// from the x it is given (the previous pressure: a warm start). `set_execution` gives it the
/// fluid solver's threads, once, when the fluid solver is built.
template <class S>
concept LinearSolver = requires(S s, const fluid::StencilSystem& a, std::span<const double> b, std::span<double> x,
                                const fluid::SolveControl& c, const ExecutionContext& e) {
    { s.set_execution(e) };
    { s.setup(a) };
    { s.solve(a, b, x, c) } -> std::same_as<fluid::SolveStats>;
    { S::name() } -> std::convertible_to<std::string_view>;
};

}  // namespace grainflow::concepts
