#pragma once
#include <grainflow/core/types.hpp>
#include <grainflow/particles/material.hpp>
#include <concepts>

namespace grainflow::dem {

/// What a contact law sees of one contact, in the pair frame. `normal` points from j to i (from
/// the wall to the particle); `relative_velocity` is v_i - v_j at the contact point, rotation
/// included; `overlap` > 0.
struct ContactGeometry {
    Vec3 normal;
    Vec3 relative_velocity;
    double overlap;
    double effective_radius;  ///< R* = R1 R2 / (R1 + R2); R1 for a wall
    double effective_mass;    ///< m* = m1 m2 / (m1 + m2); m1 for a wall
};

/// What a contact law returns: the force on i (j gets the opposite) and the normal parts that
/// rolling resistance and the analysers need.
struct ContactResult {
    Vec3 force;
    double normal_elastic;  ///< kn * overlap, the elastic part of the normal force
    double normal_total;    ///< elastic + damping, clamped at 0 (no attraction)
    double normal_stiffness;  ///< kn at this overlap
};

/// A contact law: normal and tangential force of one contact, updating its tangential
/// displacement history `shear` (kept in the tangent plane) over a step of length dt.
template <class L>
concept ContactLaw = requires(const L& law, const ContactGeometry& g, const particles::PairCoefficients& c,
                              Vec3& shear, double dt) {
    { law.evaluate(g, c, shear, dt) } -> std::same_as<ContactResult>;
    { law.normal_force(g, c) } -> std::same_as<ContactResult>;  // no history update (analysis)
};

}  // namespace grainflow::dem
