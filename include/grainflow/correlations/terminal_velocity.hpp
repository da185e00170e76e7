#pragma once
// Single-particle terminal (settling) velocity for a drag closure: the speed at which drag
// balances buoyant weight, found by a bracketing root finder.
#include <grainflow/concepts/drag_closure.hpp>
#include <grainflow/core/error.hpp>
#include <grainflow/core/types.hpp>
#include <grainflow/media.hpp>
#include <algorithm>
#include <cmath>
#include <utility>

namespace grainflow::correlations {

namespace detail {
/// Brent's method (Brent 1973) on [lo, hi] with f(lo) f(hi) <= 0: inverse quadratic interpolation
/// and secant steps, falling back to bisection whenever they would leave the bracket or converge
/// slowly. Converges to |hi - lo| <= 2 (4 eps |x| + tol).
template <class F>
double brent_root(F&& f, double lo, double hi, double tol, int max_iterations = 200) {
    double a = lo, b = hi, fa = f(a), fb = f(b);
    if (fa == 0.0) return a;
    if (fb == 0.0) return b;
    if ((fa > 0.0) == (fb > 0.0))
        grainflow::detail::fail("root finder: f({}) = {} and f({}) = {} have the same sign; the bracket holds no root",
                                a, fa, b, fb);
    double c = a, fc = fa, d = b - a, e = d;
    for (int it = 0; it < max_iterations; ++it) {
        if ((fb > 0.0) == (fc > 0.0)) {
            c = a;
            fc = fa;
            d = e = b - a;
        }
        if (std::abs(fc) < std::abs(fb)) {
            a = b; b = c; c = a;
            fa = fb; fb = fc; fc = fa;
        }
        const double t = 2.0 * 2.2e-16 * std::abs(b) + 0.5 * tol;
        const double m = 0.5 * (c - b);
        if (std::abs(m) <= t || fb == 0.0) return b;
        if (std::abs(e) >= t && std::abs(fa) > std::abs(fb)) {
            double p, q;
            const double s = fb / fa;
            if (a == c) {
                p = 2.0 * m * s;
                q = 1.0 - s;
            } else {
                const double qq = fa / fc, r = fb / fc;
                p = s * (2.0 * m * qq * (qq - r) - (b - a) * (r - 1.0));
                q = (qq - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if (p > 0.0) q = -q; else p = -p;
            if (2.0 * p < std::min(3.0 * m * q - std::abs(t * q), std::abs(e * q))) {
                e = d;
                d = p / q;
            } else {
                d = e = m;
            }
        } else {
            d = e = m;
        }
        a = b;
        fa = fb;
        b += std::abs(d) > t ? d : (m > 0.0 ? t : -t);
        fb = f(b);
    }
    grainflow::detail::fail("root finder did not converge in {} iterations (last bracket [{}, {}])", max_iterations,
                            b, c);
}
}  // namespace detail

/// Terminal velocity (m/s, the settling speed, > 0) of one sphere of diameter d and density
/// rho_p in a quiescent fluid at fluid fraction af (1 = unbounded fluid) under the drag closure
/// `closure`: the root of
///     beta(|v|) |v| = (rho_p - rho_f) (pi d^3 / 6) g,
/// drag against buoyant weight; this is the balance the coupled solver reaches for one particle
/// in a large still domain (where the fluid velocity and the modified pressure gradient vanish).
/// Solved to a relative tolerance `rel_tol` of the speed by Brent's method on a bracket that starts
/// at [0, Stokes speed] and doubles its upper end until the drag exceeds the weight.
template <coupling::DragClosure C>
double terminal_velocity(const C& closure, const media::Fluid& fluid, double d, double particle_density,
                         double af = 1.0, double g = standard_gravity, double rel_tol = 1e-12) {
    fluid.validate();
    require_positive("particle diameter", d, "Diameters are in metres");
    require_in_range("fluid fraction af", af, 0.0, 1.0, true);
    require_positive("gravity", g);
    if (!(particle_density > fluid.density))
        grainflow::detail::fail("terminal velocity: particle density {} kg/m^3 must exceed the fluid density {} kg/m^3 "
                                "for the particle to settle", particle_density, fluid.density);
    const double weight = (particle_density - fluid.density) * (pi * d * d * d / 6.0) * g;
    auto excess = [&](double v) { return closure.beta(fluid, d, af, v) * v - weight; };
    const double stokes = (particle_density - fluid.density) * g * d * d / (18.0 * fluid.viscosity);
    double hi = stokes;
    int doublings = 0;
    while (!(excess(hi) > 0.0)) {
        hi *= 2.0;
        if (++doublings > 200 || !std::isfinite(hi))
            grainflow::detail::fail("terminal velocity: no speed up to {} m/s balances the weight; the closure's drag "
                                    "does not grow with the slip", hi);
    }
    const double lo = doublings == 0 ? 0.0 : 0.5 * hi;
    // Speeds are bounded away from 0 at the root (weight > 0), so a relative tolerance is safe.
    return detail::brent_root(excess, lo, hi, rel_tol * 0.5 * hi);
}

}  // namespace grainflow::correlations
