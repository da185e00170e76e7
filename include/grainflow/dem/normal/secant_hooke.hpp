#pragma once
#include <grainflow/concepts/contact_law.hpp>
#include <grainflow/dem/normal/hertz.hpp>
#include <grainflow/particles/material.hpp>
#include <cmath>

namespace grainflow::dem::normal {

/// A linear spring with the stiffness of the Hertz contact of the two materials at a design
/// overlap: Hertz's secant stiffness Fn/dn = 4/3 E* sqrt(R* dn) taken at dn = eps R*,
///   kn = 4/3 E* R* sqrt(eps),  Fn = kn dn,
/// constant over a contact (a damped linear oscillator: its duration does not depend on the
/// impact speed) and scaled to the materials and the pair's size. It equals the Hertz force at
/// dn = eps R*, and is stiffer below that overlap and softer above. E* mixes as Hertz's.
struct SecantHooke {
    double design_overlap = 0.01;  ///< eps = dn / R* at which kn equals Hertz's secant stiffness

    struct Coefficients {
        double effective_youngs = 0.0;  ///< E*

        bool operator==(const Coefficients&) const = default;

        static Coefficients mix(const particles::Material& a, const particles::Material& b) {
            return {Hertz::Coefficients::mix(a, b).effective_youngs};
        }
    };

    GRAINFLOW_INLINE void elastic(ContactTerms& k, const ContactScalars& s, const Coefficients& c) const {
        k.kn = 4.0 / 3.0 * std::sqrt(design_overlap) * c.effective_youngs * s.effective_radius;
        k.fn_elastic = k.kn * s.overlap;
    }
};

}  // namespace grainflow::dem::normal
