#pragma once
#include <grainflow/concepts/contact_law.hpp>
#include <grainflow/particles/material.hpp>
#include <cmath>

namespace grainflow::dem::normal {

/// Hertz's normal force of two elastic spheres, with the effective modulus of the two materials:
///   1/E* = (1 - nu1^2)/E1 + (1 - nu2^2)/E2,  a = sqrt(R* dn),  kn = 4/3 E* a,  Fn = kn dn.
/// It sets the contact radius a, which Mindlin's tangential stiffness and the viscoelastic
/// damping scale with.
struct Hertz {
    static constexpr bool sets_contact_radius = true;

    struct Coefficients {
        double effective_youngs = 0.0;  ///< E*
        double sqrt_2e = 0.0;           ///< sqrt(2 E*), derived: the root of Sn / a (below)

        bool operator==(const Coefficients&) const = default;

        static Coefficients mix(const particles::Material& a, const particles::Material& b) {
            Coefficients c;
            c.effective_youngs = 1.0 / ((1.0 - a.poisson_ratio * a.poisson_ratio) / a.youngs_modulus +
                                        (1.0 - b.poisson_ratio * b.poisson_ratio) / b.youngs_modulus);
            c.sqrt_2e = std::sqrt(2.0 * c.effective_youngs);
            return c;
        }
    };

    /// sqrt(Sn / a) of the tangent stiffness Sn = dFn/ddn = 2 E* a, for a damping that scales
    /// with the contact radius (damping::Viscoelastic).
    static double stiffness_root(const Coefficients& c) { return c.sqrt_2e; }

    GRAINFLOW_INLINE void elastic(ContactTerms& k, const ContactScalars& s, const Coefficients& c) const {
        k.contact_radius = std::sqrt(s.effective_radius * s.overlap);
        k.kn = 4.0 / 3.0 * c.effective_youngs * k.contact_radius;
        k.fn_elastic = k.kn * s.overlap;
    }
};

}  // namespace grainflow::dem::normal
