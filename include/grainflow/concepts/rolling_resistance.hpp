#pragma once
#include <grainflow/core/types.hpp>
#include <concepts>

namespace grainflow::dem {

/// What rolling resistance sees of one contact.
struct RollingGeometry {
    Vec3 normal;                  ///< from j to i
    Vec3 relative_angular_velocity;  ///< w_i - w_j (w_i for a wall)
    double effective_radius;      ///< R*; R_i for a wall
    double normal_elastic;        ///< kn dn
    double normal_total;          ///< |Fn|
    double normal_stiffness;      ///< kn
    double rolling_friction;      ///< mu_r of the pair
};

/// Rolling resistance: a torque on i (j gets the opposite) from the relative rolling of the pair,
/// with a per-contact history of its own type (an empty type when it has none). The history
/// type's `flip()` is called when the pair's roles i/j swap after a re-sort.
template <class R>
concept RollingResistance = requires(const R& r, const RollingGeometry& g, typename R::history_type& h,
                                     double dt) {
    { r.torque(g, h, dt) } -> std::same_as<Vec3>;
    { h.flip() };
    { h.reset() };
};

}  // namespace grainflow::dem
