#pragma once
#include <grainflow/concepts/rolling_resistance.hpp>
#include <cmath>

namespace grainflow::dem::rolling {

/// History of a rolling model that keeps none.
struct NoHistory {
    void flip() {}
    void reset() {}
};

/// No rolling resistance.
struct None {
    using history_type = NoHistory;
    GRAINFLOW_INLINE Vec3 torque(const RollingGeometry&, history_type&, double) const { return Vec3::Zero(); }
};

/// Constant directional torque, as LIGGGHTS `rolling_friction cdt`:
///   T_r = -mu_r R* (kn dn) w_t / |w_t|, w_t = w_rel without its component along the normal.
/// LIGGGHTS uses the elastic part kn dn of the normal force, not the damped total.
struct ConstantTorque {
    using history_type = NoHistory;
    GRAINFLOW_INLINE Vec3 torque(const RollingGeometry& g, history_type&, double) const {
        const Vec3 wt = g.relative_angular_velocity - g.relative_angular_velocity.dot(g.normal) * g.normal;
        const double wt_norm = wt.norm();
        if (!(wt_norm > 0.0)) return Vec3::Zero();
        return (-g.rolling_friction * g.effective_radius * g.normal_elastic / wt_norm) * wt;
    }
};

/// Rolling-spring history of the EPSD model: the spring torque on i.
struct SpringTorque {
    Vec3 torque = Vec3::Zero();
    void flip() { torque = -torque; }
    void reset() { torque.setZero(); }
};

/// Elastic–plastic spring–dashpot rolling resistance (Ai et al. 2011, without its viscous part,
/// as LIGGGHTS `epsd2`): the torque grows as a spring kr = 2.25 kn mu_r^2 R*^2 over the relative
/// rolling angle and is capped at mu_r R* |Fn|.
struct ElasticPlasticSpringDashpot {
    using history_type = SpringTorque;
    GRAINFLOW_INLINE Vec3 torque(const RollingGeometry& g, history_type& h, double dt) const {
        const Vec3 wt = g.relative_angular_velocity - g.relative_angular_velocity.dot(g.normal) * g.normal;
        const double kr =
            2.25 * g.normal_stiffness * g.rolling_friction * g.rolling_friction * g.effective_radius * g.effective_radius;
        h.torque -= h.torque.dot(g.normal) * g.normal;  // stay in the tangent plane as the normal turns
        h.torque -= kr * dt * wt;
        const double limit = g.rolling_friction * g.effective_radius * g.normal_total;
        const double magnitude = h.torque.norm();
        if (magnitude > limit) h.torque *= limit / magnitude;
        return h.torque;
    }
};

}  // namespace grainflow::dem::rolling
