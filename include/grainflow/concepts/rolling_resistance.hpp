#pragma once
#include <grainflow/core/types.hpp>
#include <grainflow/particles/material.hpp>
#include <concepts>

namespace grainflow::dem {

/// What rolling resistance sees of one contact, in plain scalars (vectorizable loops).
struct RollingScalars {
    double nx, ny, nz;         ///< contact normal, from j to i
    double wx, wy, wz;         ///< w_i - w_j (w_i for a wall)
    double effective_radius;   ///< R*; R_i for a wall
    double normal_elastic;     ///< kn dn
    double normal_total;       ///< |Fn|
    double normal_stiffness;   ///< kn
    double hx = 0, hy = 0, hz = 0;  ///< the model's history vector, in and out (if it has one)
    double tx = 0, ty = 0, tz = 0;  ///< torque on i (j gets the opposite)
};

/// Rolling resistance: a torque on i from the relative rolling of the pair, with pair
/// coefficients of its own type (mixed from the two materials, as a contact law's) and a
/// per-contact history of its own type. The history type moves to and from the scalars (`load`,
/// `store`), is negated by `flip()` when the pair's roles i/j swap after a re-sort, and zeroed by
/// `reset()`.
template <class R>
concept RollingResistance = particles::MixedCoefficients<typename R::Coefficients> &&
    requires(const R& r, RollingScalars& s, const typename R::Coefficients& c, typename R::history_type& h, double dt) {
    { r.compute(s, c, dt) } -> std::same_as<void>;
    { h.load(s) };
    { h.store(s) };
    { h.flip() };
    { h.reset() };
};

}  // namespace grainflow::dem
