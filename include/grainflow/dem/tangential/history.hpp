#pragma once
#include <grainflow/concepts/contact_law.hpp>
#include <grainflow/particles/material.hpp>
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

/// Coulomb friction of a pair: the mean of the two materials' mu_s.
inline double mean_friction(const particles::Material& a, const particles::Material& b) {
    return 0.5 * (a.friction + b.friction);
}
}  // namespace detail

namespace tangential {

/// Mindlin's tangential stiffness of two elastic spheres, kt = 8 G* a (a = sqrt(R* dn), from the
/// normal part), with 1/G* = 2(2 - nu1)(1 + nu1)/E1 + 2(2 - nu2)(1 + nu2)/E2, and the history
/// and Coulomb rule of detail::tangential_history (mu the mean of the materials').
struct Mindlin {
    static constexpr bool needs_contact_radius = true;

    struct Coefficients {
        double effective_shear = 0.0;  ///< G*
        double sqrt_8g = 0.0;          ///< sqrt(8 G*), derived: the root of kt / a
        double friction = 0.0;         ///< mu_s

        bool operator==(const Coefficients&) const = default;

        static Coefficients mix(const particles::Material& a, const particles::Material& b) {
            Coefficients c;
            c.effective_shear = 1.0 / (2.0 * (2.0 - a.poisson_ratio) * (1.0 + a.poisson_ratio) / a.youngs_modulus +
                                       2.0 * (2.0 - b.poisson_ratio) * (1.0 + b.poisson_ratio) / b.youngs_modulus);
            c.sqrt_8g = std::sqrt(8.0 * c.effective_shear);
            c.friction = detail::mean_friction(a, b);
            return c;
        }
    };

    /// sqrt(kt / a), for a damping that scales with the contact radius (damping::Viscoelastic).
    static double stiffness_root(const Coefficients& c) { return c.sqrt_8g; }

    GRAINFLOW_INLINE void stiffness(ContactTerms& k, const ContactScalars&, const Coefficients& c) const {
        k.kt = 8.0 * c.effective_shear * k.contact_radius;
    }
    GRAINFLOW_INLINE void force(ContactScalars& s, const ContactTerms& k, double vn, const Coefficients& c,
                                double dt) const {
        detail::tangential_history(s, vn, k.kt, k.gt, c.friction, dt);
    }
};

/// A tangential spring in a fixed ratio to the normal stiffness, kt = ratio kn, with the history
/// and Coulomb rule of detail::tangential_history (mu the mean of the materials').
struct Linear {
    double stiffness_ratio = 2.0 / 7.0;  ///< kt / kn

    struct Coefficients {
        double friction = 0.0;  ///< mu_s

        bool operator==(const Coefficients&) const = default;

        static Coefficients mix(const particles::Material& a, const particles::Material& b) {
            return {detail::mean_friction(a, b)};
        }
    };

    GRAINFLOW_INLINE void stiffness(ContactTerms& k, const ContactScalars&, const Coefficients&) const {
        k.kt = stiffness_ratio * k.kn;
    }
    GRAINFLOW_INLINE void force(ContactScalars& s, const ContactTerms& k, double vn, const Coefficients& c,
                                double dt) const {
        detail::tangential_history(s, vn, k.kt, k.gt, c.friction, dt);
    }
};

}  // namespace tangential
}  // namespace grainflow::dem
