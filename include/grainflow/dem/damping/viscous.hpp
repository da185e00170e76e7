#pragma once
#include <grainflow/concepts/contact_law.hpp>
#include <grainflow/dem/damping/restitution.hpp>
#include <grainflow/particles/material.hpp>
#include <cmath>

namespace grainflow::dem::damping {

/// Viscous damping of a linear spring: gn = -2 beta sqrt(kn m*), gt = -2 beta sqrt(kt m*), with
/// beta = beta(e) of the mean restitution. For a constant kn it gives exactly the pair's
/// restitution (a damped linear oscillator); it composes with any stiffness.
struct Viscous {
    struct Coefficients {
        double restitution = 1.0;   ///< e, the mean of the two materials'
        double damping_beta = 0.0;  ///< beta(e), <= 0

        bool operator==(const Coefficients&) const = default;

        static Coefficients mix(const particles::Material& a, const particles::Material& b) {
            Coefficients c;
            c.restitution = 0.5 * (a.restitution + b.restitution);
            c.damping_beta = restitution_beta(c.restitution);
            return c;
        }
    };

    template <class Normal, class Tangential>
    GRAINFLOW_INLINE void damp(ContactTerms& k, const ContactScalars& s, const Coefficients& c,
                               const typename Normal::Coefficients&, const typename Tangential::Coefficients&) const {
        k.gn = -2.0 * c.damping_beta * std::sqrt(k.kn * s.effective_mass);
        k.gt = -2.0 * c.damping_beta * std::sqrt(k.kt * s.effective_mass);
    }
};

}  // namespace grainflow::dem::damping
