#pragma once
#include <grainflow/concepts/contact_law.hpp>
#include <cmath>

namespace grainflow::dem {

/// Linear spring–dashpot (Cundall & Strack) with a Coulomb limit: constant stiffnesses, damping
/// gn = -2 beta sqrt(kn m*) which gives exactly the pair's restitution for a linear oscillator,
/// and the same history and sliding rule as HertzMindlin.
struct LinearSpringDashpot {
    double normal_stiffness = 1.0e4;  ///< kn [N/m]
    double tangential_ratio = 2.0 / 7.0;  ///< kt / kn
    bool limit_force = false;  ///< clamp Fn at 0, as HertzMindlin::limit_force

    GRAINFLOW_INLINE ContactResult normal_force(const ContactGeometry& g, const particles::PairCoefficients& c) const {
        const double kn = normal_stiffness;
        const double gn = -2.0 * c.damping_beta * std::sqrt(kn * g.effective_mass);
        const double vn = g.relative_velocity.dot(g.normal);
        const double fn_elastic = kn * g.overlap;
        const double fn = limit_force ? std::max(0.0, fn_elastic - gn * vn) : fn_elastic - gn * vn;
        return {fn * g.normal, fn_elastic, std::abs(fn), kn};
    }

    GRAINFLOW_INLINE ContactResult evaluate(const ContactGeometry& g, const particles::PairCoefficients& c, Vec3& shear,
                           double dt) const {
        const Vec3& n = g.normal;
        const double kn = normal_stiffness;
        const double kt = tangential_ratio * normal_stiffness;
        const double gn = -2.0 * c.damping_beta * std::sqrt(kn * g.effective_mass);
        const double gt = -2.0 * c.damping_beta * std::sqrt(kt * g.effective_mass);
        const double vn = g.relative_velocity.dot(n);
        const Vec3 vt = g.relative_velocity - vn * n;
        const double fn_elastic = kn * g.overlap;
        const double fn = limit_force ? std::max(0.0, fn_elastic - gn * vn) : fn_elastic - gn * vn;
        shear += vt * dt;
        shear -= shear.dot(n) * n;
        Vec3 ft = -kt * shear;
        const double ft_spring = ft.norm();
        const double ft_limit = c.friction * std::abs(fn);
        if (ft_spring > ft_limit) {
            if (ft_spring > 0.0) {
                ft *= ft_limit / ft_spring;
                shear = -ft / kt;
            } else {
                ft.setZero();
            }
        } else {
            ft -= gt * vt;
        }
        return {fn * n + ft, fn_elastic, std::abs(fn), kn};
    }
};

}  // namespace grainflow::dem
