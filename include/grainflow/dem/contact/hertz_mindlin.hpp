#pragma once
#include <grainflow/concepts/contact_law.hpp>
#include <cmath>

namespace grainflow::dem {

namespace detail {
/// Tangential force with history and a Coulomb limit, as LIGGGHTS `tangential history`:
/// xi += vt dt projected on the tangent plane; Ft = -kt xi - gt vt; when |kt xi| > mu |Fn|,
/// Ft = -kt xi scaled to mu |Fn|, xi = -Ft / kt, and no tangential damping while sliding.
/// Written without branches so that a loop over contacts vectorizes.
GRAINFLOW_INLINE void tangential_history(ContactScalars& s, double vn, double kt, double gt, double friction,
                                         double dt) {
    const double tx = s.vx - vn * s.nx, ty = s.vy - vn * s.ny, tz = s.vz - vn * s.nz;
    double sx = s.sx + tx * dt, sy = s.sy + ty * dt, sz = s.sz + tz * dt;
    const double sn = sx * s.nx + sy * s.ny + sz * s.nz;  // keep the history in the tangent plane
    sx -= sn * s.nx;
    sy -= sn * s.ny;
    sz -= sn * s.nz;
    const double spring2 = kt * kt * (sx * sx + sy * sy + sz * sz);
    const double limit = friction * s.normal_total;
    const bool sliding = spring2 > limit * limit;
    const double scale = sliding ? limit / std::sqrt(spring2 > 0.0 ? spring2 : 1.0) : 1.0;
    const double damping = sliding ? 0.0 : gt;
    // Sliding: Ft = -kt xi * scale, and xi = -Ft / kt = xi * scale.
    sx *= scale;
    sy *= scale;
    sz *= scale;
    s.sx = sx;
    s.sy = sy;
    s.sz = sz;
    const double fn = s.normal_total_signed;
    s.fx = fn * s.nx - kt * sx - damping * tx;
    s.fy = fn * s.ny - kt * sy - damping * ty;
    s.fz = fn * s.nz - kt * sz - damping * tz;
}
}  // namespace detail

/// Hertz–Mindlin with tangential history and a Coulomb limit, as LIGGGHTS
/// `pair gran model hertz tangential history`:
///   kn = 4/3 E* sqrt(R* dn), kt = 8 G* sqrt(R* dn),
///   gn = -2 sqrt(5/6) beta sqrt(2 E* sqrt(R* dn) m*), gt = -2 sqrt(5/6) beta sqrt(kt m*),
///   Fn = kn dn - gn vn, and the tangential rule of detail::tangential_history.
///
/// `limit_force` clamps Fn at 0 (no attraction at the end of a damped contact). LIGGGHTS has the
/// same switch, off by default, and the reference study ran the default. Off, a binary impact
/// restores exactly the pair's e (this damping is Tsuji's, exact for Hertz); on, the lost
/// attraction raises the effective restitution (e = 0.6 gives 0.632, e = 0.3 gives 0.397).
struct HertzMindlin {
    bool limit_force = false;

    GRAINFLOW_INLINE void compute(ContactScalars& s, const particles::PairCoefficients& c, double dt) const {
        const double sqrt_rd = std::sqrt(s.effective_radius * s.overlap);
        const double kn = 4.0 / 3.0 * c.effective_youngs * sqrt_rd;
        const double kt = 8.0 * c.effective_shear * sqrt_rd;
        // sqrt(Sn m*) and sqrt(St m*) share sqrt(sqrt(R* dn) m*): one root for both dampings.
        const double root = c.damping * std::sqrt(sqrt_rd * s.effective_mass);
        const double vn = s.vx * s.nx + s.vy * s.ny + s.vz * s.nz;
        const double fn_elastic = kn * s.overlap;
        double fn = fn_elastic - c.sqrt_2e * root * vn;
        if (limit_force) fn = fn > 0.0 ? fn : 0.0;
        s.normal_elastic = fn_elastic;
        s.normal_stiffness = kn;
        s.normal_total_signed = fn;
        s.normal_total = std::abs(fn);
        detail::tangential_history(s, vn, kt, c.sqrt_8g * root, c.friction, dt);
    }
};

}  // namespace grainflow::dem
