#pragma once
#include <grainflow/concepts/contact_law.hpp>
#include <grainflow/dem/contact/hertz_mindlin.hpp>
#include <cmath>

namespace grainflow::dem {

/// Linear spring–dashpot (Cundall & Strack) with a Coulomb limit: constant stiffnesses, damping
/// gn = -2 beta sqrt(kn m*), which gives exactly the pair's restitution for a linear oscillator,
/// and the same tangential history and sliding rule as HertzMindlin.
struct LinearSpringDashpot {
    double normal_stiffness = 1.0e4;      ///< kn [N/m]
    double tangential_ratio = 2.0 / 7.0;  ///< kt / kn
    bool limit_force = false;             ///< clamp Fn at 0, as HertzMindlin::limit_force

    GRAINFLOW_INLINE void compute(ContactScalars& s, const particles::PairCoefficients& c, double dt) const {
        const double kn = normal_stiffness;
        const double kt = tangential_ratio * normal_stiffness;
        const double gn = -2.0 * c.damping_beta * std::sqrt(kn * s.effective_mass);
        const double gt = -2.0 * c.damping_beta * std::sqrt(kt * s.effective_mass);
        const double vn = s.vx * s.nx + s.vy * s.ny + s.vz * s.nz;
        const double fn_elastic = kn * s.overlap;
        double fn = fn_elastic - gn * vn;
        if (limit_force) fn = fn > 0.0 ? fn : 0.0;
        s.normal_elastic = fn_elastic;
        s.normal_stiffness = kn;
        s.normal_total_signed = fn;
        s.normal_total = std::abs(fn);
        detail::tangential_history(s, vn, kt, gt, c.friction, dt);
    }
};

}  // namespace grainflow::dem
