#pragma once
#include <grainflow/concepts/contact_law.hpp>
#include <grainflow/particles/material.hpp>

namespace grainflow::dem::normal {

/// Hooke's linear spring of a given stiffness, the same for every pair (Cundall & Strack):
///   Fn = kn dn. The stiffness is the part's own parameter, not a material property.
struct Hooke {
    double stiffness = 1.0e4;  ///< kn [N/m]

    struct Coefficients {
        bool operator==(const Coefficients&) const = default;
        static Coefficients mix(const particles::Material&, const particles::Material&) { return {}; }
    };

    GRAINFLOW_INLINE void elastic(ContactTerms& k, const ContactScalars& s, const Coefficients&) const {
        k.kn = stiffness;
        k.fn_elastic = k.kn * s.overlap;
    }
};

}  // namespace grainflow::dem::normal
