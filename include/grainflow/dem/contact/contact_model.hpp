#pragma once
// A contact law composed at compile time of its parts: a normal force, a damping and a tangential
// force, each a small type with its pair coefficients and their mixing rule (normal/, damping/,
// tangential/). The composition inlines into the contact kernel as one hand-written law would.
#include <grainflow/concepts/contact_law.hpp>
#include <grainflow/particles/material.hpp>
#include <cmath>

namespace grainflow::dem {

namespace detail {
template <class P>
constexpr bool needs_contact_radius = requires { requires P::needs_contact_radius; };
template <class P>
constexpr bool sets_contact_radius = requires { requires P::sets_contact_radius; };
}  // namespace detail

/// A contact law of three parts. For one contact: the normal part gives kn and the elastic force
/// (and the contact radius a when it has one), the tangential part kt, the damping gn and gt; then
///   Fn = Fn_elastic - gn vn  (clamped at 0 with `limit_force`),
/// and the tangential part advances its history and adds its force. The pair coefficients are
/// the parts' coefficients side by side, each mixed by its own rule.
///
/// `limit_force` clamps Fn at 0 (no attraction at the end of a damped contact). LIGGGHTS has the
/// same switch, off by default, and the reference study ran the default. Off, a Hertzian binary
/// impact with viscoelastic damping restores exactly the pair's e; on, the lost attraction
/// raises the effective restitution (e = 0.6 gives 0.632, e = 0.3 gives 0.397).
template <NormalForce Normal, class Damping, TangentialForce Tangential>
    requires DampingFor<Damping, Normal, Tangential>
struct ContactModel {
    static_assert(!(detail::needs_contact_radius<Damping> || detail::needs_contact_radius<Tangential>) ||
                      detail::sets_contact_radius<Normal>,
                  "this damping or tangential part scales with the contact radius a, which this normal part "
                  "does not set");

    [[no_unique_address]] Normal normal{};
    [[no_unique_address]] Damping damping{};
    [[no_unique_address]] Tangential tangential{};
    bool limit_force = false;

    struct Coefficients {
        [[no_unique_address]] typename Normal::Coefficients normal{};
        [[no_unique_address]] typename Damping::Coefficients damping{};
        [[no_unique_address]] typename Tangential::Coefficients tangential{};

        bool operator==(const Coefficients&) const = default;

        static Coefficients mix(const particles::Material& a, const particles::Material& b) {
            return {Normal::Coefficients::mix(a, b), Damping::Coefficients::mix(a, b),
                    Tangential::Coefficients::mix(a, b)};
        }
    };

    GRAINFLOW_INLINE void compute(ContactScalars& s, const Coefficients& c, double dt) const {
        ContactTerms k;
        normal.elastic(k, s, c.normal);
        tangential.stiffness(k, s, c.tangential);
        damping.template damp<Normal, Tangential>(k, s, c.damping, c.normal, c.tangential);
        const double vn = s.vx * s.nx + s.vy * s.ny + s.vz * s.nz;
        double fn = k.fn_elastic - k.gn * vn;
        if (limit_force) fn = fn > 0.0 ? fn : 0.0;
        s.normal_elastic = k.fn_elastic;
        s.normal_stiffness = k.kn;
        s.normal_total_signed = fn;
        s.normal_total = std::abs(fn);
        tangential.force(s, k, vn, c.tangential, dt);
    }
};

}  // namespace grainflow::dem
