#pragma once
#include <grainflow/core/types.hpp>
#include <grainflow/media.hpp>
#include <concepts>
#include <string_view>

namespace grainflow::coupling {

/// A drag closure: the drag on one particle of diameter `d` at the local fluid fraction `af`,
/// written as F_drag,i = beta_i (u - v_i) with a scalar coefficient beta_i (kg/s) that depends on
/// the slip only through its magnitude. The coupling uses beta_i twice: in the particle force and,
/// summed per cell, in the semi-implicit exchange coefficient K = sum_i beta_i / V_cell.
///
/// Requirements on a model of the concept:
/// - `beta(fluid, d, af, slip_speed)` returns beta_i >= 0, finite for every slip_speed >= 0
///   (including 0: the Stokes-like limit), for 0 < af <= 1 and d > 0; noexcept, no allocation.
/// - `force(fluid, d, af, slip)` returns beta_i(|slip|) * slip, slip = u - v_i.
/// - `name` is a short identifier used in output and on the command line.
template <class C>
concept DragClosure = requires(const C& c, const media::Fluid& fluid, double d, double af, double slip_speed,
                               const Vec3& slip) {
    { c.beta(fluid, d, af, slip_speed) } noexcept -> std::same_as<double>;
    { c.force(fluid, d, af, slip) } noexcept -> std::same_as<Vec3>;
    { C::name } -> std::convertible_to<std::string_view>;
};

/// A drag closure for size mixtures: besides the particle's own diameter it reads the local
/// Sauter mean diameter d32 = sum d^3 / sum d^2 of the particles in its cells (m), through
/// `beta(fluid, d, af, slip_speed, d32)` (same requirements as `beta` above, for d32 > 0).
/// The coupling detects this at compile time and computes the cells' d32, with the same mapping
/// weights as af, only for closures that model it; monodisperse closures never see it.
template <class C>
concept MixtureDragClosure = DragClosure<C> && requires(const C& c, const media::Fluid& fluid, double d, double af,
                                                        double slip_speed, double d32) {
    { c.beta(fluid, d, af, slip_speed, d32) } noexcept -> std::same_as<double>;
};

}  // namespace grainflow::coupling
