#pragma once
#include <grainflow/concepts/rolling_resistance.hpp>
#include <grainflow/particles/material.hpp>
#include <cmath>

namespace grainflow::dem::rolling {

/// History of a rolling model that keeps none.
struct NoHistory {
    GRAINFLOW_INLINE void load(RollingScalars&) const {}
    GRAINFLOW_INLINE void store(const RollingScalars&) {}
    void flip() {}
    void reset() {}
};

/// Coefficients of a rolling model that has none.
struct NoCoefficients {
    bool operator==(const NoCoefficients&) const = default;
    static NoCoefficients mix(const particles::Material&, const particles::Material&) { return {}; }
};

/// The rolling friction coefficient mu_r of a pair: the mean of the two materials'.
struct Friction {
    double rolling_friction = 0.0;  ///< mu_r

    bool operator==(const Friction&) const = default;
    static Friction mix(const particles::Material& a, const particles::Material& b) {
        return {0.5 * (a.rolling_friction + b.rolling_friction)};
    }
};

/// No rolling resistance.
struct None {
    using Coefficients = NoCoefficients;
    using history_type = NoHistory;
    static constexpr bool active = false;
    GRAINFLOW_INLINE void compute(RollingScalars& s, const Coefficients&, double) const { s.tx = s.ty = s.tz = 0.0; }
};

/// Constant directional torque, as LIGGGHTS `rolling_friction cdt`:
///   T_r = -mu_r R* (kn dn) w_t / |w_t|, w_t = w_rel without its component along the normal.
/// LIGGGHTS uses the elastic part kn dn of the normal force, not the damped total.
struct ConstantTorque {
    using Coefficients = Friction;
    using history_type = NoHistory;
    static constexpr bool active = true;
    GRAINFLOW_INLINE void compute(RollingScalars& s, const Coefficients& c, double) const {
        const double wn = s.wx * s.nx + s.wy * s.ny + s.wz * s.nz;
        const double tx = s.wx - wn * s.nx, ty = s.wy - wn * s.ny, tz = s.wz - wn * s.nz;
        const double norm2 = tx * tx + ty * ty + tz * tz;
        // No rolling (w_t = 0) gives zero torque: the tiny term keeps 0 / 0 away without a branch,
        // which keeps the contact loop vectorizable.
        const double scale = -c.rolling_friction * s.effective_radius * s.normal_elastic / (std::sqrt(norm2) + 1e-300);
        s.tx = scale * tx;
        s.ty = scale * ty;
        s.tz = scale * tz;
    }
};

/// Rolling-spring history of the EPSD model: the spring torque on i.
struct SpringTorque {
    Vec3 torque = Vec3::Zero();
    GRAINFLOW_INLINE void load(RollingScalars& s) const {
        s.hx = torque.x();
        s.hy = torque.y();
        s.hz = torque.z();
    }
    GRAINFLOW_INLINE void store(const RollingScalars& s) { torque = {s.hx, s.hy, s.hz}; }
    void flip() { torque = -torque; }
    void reset() { torque.setZero(); }
};

/// Elastic–plastic spring–dashpot rolling resistance (Ai et al. 2011, without its viscous part,
/// as LIGGGHTS `epsd2`): the torque grows as a spring kr = 2.25 kn mu_r^2 R*^2 over the relative
/// rolling angle and is capped at mu_r R* |Fn|.
struct ElasticPlasticSpringDashpot {
    using Coefficients = Friction;
    using history_type = SpringTorque;
    static constexpr bool active = true;
    GRAINFLOW_INLINE void compute(RollingScalars& s, const Coefficients& c, double dt) const {
        const double wn = s.wx * s.nx + s.wy * s.ny + s.wz * s.nz;
        const double tx = s.wx - wn * s.nx, ty = s.wy - wn * s.ny, tz = s.wz - wn * s.nz;
        const double kr = 2.25 * s.normal_stiffness * c.rolling_friction * c.rolling_friction * s.effective_radius *
                          s.effective_radius;
        // Keep the spring in the tangent plane as the normal turns, then load it.
        const double hn = s.hx * s.nx + s.hy * s.ny + s.hz * s.nz;
        double hx = s.hx - hn * s.nx - kr * dt * tx;
        double hy = s.hy - hn * s.ny - kr * dt * ty;
        double hz = s.hz - hn * s.nz - kr * dt * tz;
        const double limit = c.rolling_friction * s.effective_radius * s.normal_total;
        const double m2 = hx * hx + hy * hy + hz * hz;
        const double scale = m2 > limit * limit ? limit / std::sqrt(m2 > 0.0 ? m2 : 1.0) : 1.0;
        hx *= scale;
        hy *= scale;
        hz *= scale;
        s.hx = s.tx = hx;
        s.hy = s.ty = hy;
        s.hz = s.tz = hz;
    }
};

}  // namespace grainflow::dem::rolling
