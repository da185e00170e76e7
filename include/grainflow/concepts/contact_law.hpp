#pragma once
#include <grainflow/core/types.hpp>
#include <grainflow/particles/material.hpp>
#include <concepts>
#include <utility>

namespace grainflow::dem {

/// One contact in plain scalars, in the pair frame, so that a loop over many contacts can be
/// vectorized. `n` points from j to i (from the wall to the particle); `v` is v_i - v_j at the
/// contact point, rotation included; `s` is the tangential displacement history (in and out);
/// `f` is the force on i (j gets the opposite).
struct ContactScalars {
    double nx, ny, nz;
    double vx, vy, vz;
    double overlap;           ///< > 0
    double effective_radius;  ///< R* = R1 R2 / (R1 + R2); R1 for a wall
    double effective_mass;    ///< m* = m1 m2 / (m1 + m2); m1 for a wall
    double sx, sy, sz;
    double fx = 0, fy = 0, fz = 0;
    double normal_elastic = 0;    ///< kn * overlap
    double normal_total = 0;      ///< |Fn|, elastic + damping
    double normal_total_signed = 0;  ///< Fn (negative: attraction at the end of a damped contact)
    double normal_stiffness = 0;  ///< kn at this overlap
};

/// The same contact with vectors, for code outside the hot loops (walls, analysis, tests).
struct ContactGeometry {
    Vec3 normal;
    Vec3 relative_velocity;
    double overlap;
    double effective_radius;
    double effective_mass;
};

struct ContactResult {
    Vec3 force;
    double normal_elastic;
    double normal_total;
    double normal_stiffness;
};

/// What the parts of a composed contact model (dem/contact/contact_model.hpp) hand each other
/// for one contact: the normal force gives its stiffness and elastic force, the tangential force
/// its stiffness, the damping both damping coefficients.
struct ContactTerms {
    double contact_radius = 0;  ///< a = sqrt(R* dn), for the parts that scale with it
    double kn = 0;              ///< normal stiffness at this overlap (Fn elastic = kn dn for a spring)
    double fn_elastic = 0;      ///< elastic normal force
    double kt = 0;              ///< tangential stiffness
    double gn = 0, gt = 0;      ///< normal and tangential damping: F = ... - g v
};

/// A normal-force part: its pair coefficients (mixed from the two materials) and `elastic`,
/// which sets kn and the elastic force (and the contact radius when it uses one).
template <class N>
concept NormalForce = particles::MixedCoefficients<typename N::Coefficients> &&
    requires(const N& n, ContactTerms& k, const ContactScalars& s, const typename N::Coefficients& c) {
        { n.elastic(k, s, c) } -> std::same_as<void>;
    };

/// A tangential-force part: its coefficients, `stiffness` (kt, from the normal part's terms) and
/// `force`, which advances the tangential history over dt and sets the total force on i from
/// the normal force s.normal_total_signed and its own.
template <class T>
concept TangentialForce = particles::MixedCoefficients<typename T::Coefficients> &&
    requires(const T& t, ContactTerms& k, ContactScalars& s, const typename T::Coefficients& c, double vn, double dt) {
        { t.stiffness(k, std::as_const(s), c) } -> std::same_as<void>;
        { t.force(s, std::as_const(k), vn, c, dt) } -> std::same_as<void>;
    };

/// A damping part: its coefficients and `damp<Normal, Tangential>`, which sets gn and gt from the
/// stiffnesses (and, for a damping written for a family of normal forces, from what those parts
/// expose of their coefficients: it constrains them with a requires clause).
template <class D, class N, class T>
concept DampingFor = particles::MixedCoefficients<typename D::Coefficients> &&
    requires(const D& d, ContactTerms& k, const ContactScalars& s, const typename D::Coefficients& c,
             const typename N::Coefficients& cn, const typename T::Coefficients& ct) {
        { d.template damp<N, T>(k, s, c, cn, ct) } -> std::same_as<void>;
    };

/// A contact law: its pair coefficients, mixed from two materials, and `compute`, which evaluates
/// one contact from its scalars and advances its tangential history over a step dt; it must
/// inline into a loop over contacts (no calls, no allocation).
template <class L>
concept ContactLaw = particles::MixedCoefficients<typename L::Coefficients> &&
    requires(const L& law, ContactScalars& s, const typename L::Coefficients& c, double dt) {
        { law.compute(s, c, dt) } -> std::same_as<void>;
    };

/// Evaluates a law on a vector-form contact, updating `shear`.
template <ContactLaw L>
GRAINFLOW_INLINE ContactResult evaluate(const L& law, const ContactGeometry& g, const typename L::Coefficients& c,
                                        Vec3& shear, double dt) {
    ContactScalars s{g.normal.x(), g.normal.y(), g.normal.z(),
                     g.relative_velocity.x(), g.relative_velocity.y(), g.relative_velocity.z(),
                     g.overlap, g.effective_radius, g.effective_mass,
                     shear.x(), shear.y(), shear.z()};
    law.compute(s, c, dt);
    shear = {s.sx, s.sy, s.sz};
    return {{s.fx, s.fy, s.fz}, s.normal_elastic, s.normal_total, s.normal_stiffness};
}

/// The normal force of a contact without touching its history (dt = 0 leaves it unchanged).
template <ContactLaw L>
ContactResult normal_force(const L& law, const ContactGeometry& g, const typename L::Coefficients& c) {
    Vec3 shear = Vec3::Zero();
    ContactResult r = evaluate(law, g, c, shear, 0.0);
    r.force = (r.force.dot(g.normal)) * g.normal;
    return r;
}

}  // namespace grainflow::dem
