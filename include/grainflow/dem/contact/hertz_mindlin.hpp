#pragma once
#include <grainflow/concepts/contact_law.hpp>
#include <cmath>

namespace grainflow::dem {

/// Hertz–Mindlin with tangential history and a Coulomb limit, as LIGGGHTS
/// `pair gran model hertz tangential history`:
///   kn = 4/3 E* sqrt(R* dn), kt = 8 G* sqrt(R* dn),
///   gn = -2 sqrt(5/6) beta sqrt(2 E* sqrt(R* dn) m*), gt = -2 sqrt(5/6) beta sqrt(kt m*),
///   Fn = kn dn - gn vn, xi += vt dt projected on the tangent plane,
///   Ft = -kt xi - gt vt, and when |kt xi| > mu |Fn|: Ft = -kt xi scaled to mu |Fn|,
///   xi = -Ft / kt, with no tangential damping while sliding.
///
/// `limit_force` clamps Fn at 0 (no attraction at the end of a damped contact). LIGGGHTS has the
/// same switch, off by default, and the reference study ran the default. Off, a binary impact
/// restores exactly the pair's e (this damping is Tsuji's, exact for Hertz); on, the lost
/// attraction raises the effective restitution (e = 0.6 gives 0.632, e = 0.3 gives 0.397).
struct HertzMindlin {
    static constexpr double sqrt_five_sixths = 0.91287092917527685576;
    bool limit_force = false;

    GRAINFLOW_INLINE ContactResult normal_force(const ContactGeometry& g, const particles::PairCoefficients& c) const {
        const double sqrt_rd = std::sqrt(g.effective_radius * g.overlap);
        const double kn = 4.0 / 3.0 * c.effective_youngs * sqrt_rd;
        const double sn = 2.0 * c.effective_youngs * sqrt_rd;
        const double gn = -2.0 * sqrt_five_sixths * c.damping_beta * std::sqrt(sn * g.effective_mass);
        const double vn = g.relative_velocity.dot(g.normal);
        const double fn_elastic = kn * g.overlap;
        const double fn = limit_force ? std::max(0.0, fn_elastic - gn * vn) : fn_elastic - gn * vn;
        return {fn * g.normal, fn_elastic, std::abs(fn), kn};
    }

    GRAINFLOW_INLINE ContactResult evaluate(const ContactGeometry& g, const particles::PairCoefficients& c,
                                            Vec3& shear, double dt) const {
        const Vec3& n = g.normal;
        const double sqrt_rd = std::sqrt(g.effective_radius * g.overlap);
        const double kn = 4.0 / 3.0 * c.effective_youngs * sqrt_rd;
        const double kt = 8.0 * c.effective_shear * sqrt_rd;
        // sqrt(Sn m*) and sqrt(St m*) share sqrt(sqrt(R* dn) m*): one root for both dampings.
        const double root = c.damping * std::sqrt(sqrt_rd * g.effective_mass);
        const double gn = c.sqrt_2e * root;
        const double gt = c.sqrt_8g * root;

        const double vn = g.relative_velocity.dot(n);
        const Vec3 vt = g.relative_velocity - vn * n;
        const double fn_elastic = kn * g.overlap;
        const double fn = limit_force ? std::max(0.0, fn_elastic - gn * vn) : fn_elastic - gn * vn;

        shear += vt * dt;
        shear -= shear.dot(n) * n;  // keep the history in the current tangent plane
        Vec3 ft = -kt * shear;
        const double ft_spring2 = ft.squaredNorm();
        const double ft_limit = c.friction * std::abs(fn);
        if (ft_spring2 > ft_limit * ft_limit) {
            if (ft_spring2 > 0.0) {
                ft *= ft_limit / std::sqrt(ft_spring2);
                shear = ft * (-1.0 / kt);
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
