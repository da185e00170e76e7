#pragma once
#include <grainflow/concepts/contact_law.hpp>
#include <grainflow/dem/damping/restitution.hpp>
#include <grainflow/particles/material.hpp>
#include <cmath>

namespace grainflow::dem::damping {

/// A part whose stiffness is proportional to the contact radius a (Hertz, Mindlin) and tells
/// sqrt(S / a) from its coefficients.
template <class P>
concept ScalesWithContactRadius = requires(const typename P::Coefficients& c) {
    { P::stiffness_root(c) } -> std::same_as<double>;
};

/// Viscoelastic damping of a Hertzian contact, as LIGGGHTS `hertz`:
///   gn = -2 sqrt(5/6) beta sqrt(Sn m*), gt = -2 sqrt(5/6) beta sqrt(St m*),
/// with Sn = 2 E* a and St = 8 G* a, beta = beta(e) of the mean restitution. Off the force limit
/// a binary impact restores exactly the pair's e. Both stiffnesses scale with a, so
/// sqrt(S m*) = sqrt(S / a) sqrt(a m*): one root for both dampings.
struct Viscoelastic {
    static constexpr bool needs_contact_radius = true;

    struct Coefficients {
        double restitution = 1.0;   ///< e, the mean of the two materials'
        double damping_beta = 0.0;  ///< beta(e), <= 0
        double damping = 0.0;       ///< -2 sqrt(5/6) beta, >= 0

        bool operator==(const Coefficients&) const = default;

        static Coefficients mix(const particles::Material& a, const particles::Material& b) {
            Coefficients c;
            // Dissipation coefficients of unlike materials: the mean, as a pair value is all LIGGGHTS has.
            c.restitution = 0.5 * (a.restitution + b.restitution);
            c.damping_beta = restitution_beta(c.restitution);
            c.damping = -2.0 * 0.91287092917527685576 * c.damping_beta;
            return c;
        }
    };

    template <class Normal, class Tangential>
        requires ScalesWithContactRadius<Normal> && ScalesWithContactRadius<Tangential>
    GRAINFLOW_INLINE void damp(ContactTerms& k, const ContactScalars& s, const Coefficients& c,
                               const typename Normal::Coefficients& cn,
                               const typename Tangential::Coefficients& ct) const {
        const double root = c.damping * std::sqrt(k.contact_radius * s.effective_mass);
        k.gn = Normal::stiffness_root(cn) * root;
        k.gt = Tangential::stiffness_root(ct) * root;
    }
};

}  // namespace grainflow::dem::damping
