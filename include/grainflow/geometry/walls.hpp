#pragma once
#include <grainflow/core/types.hpp>
#include <vector>

namespace grainflow::geometry {

/// An infinite plane wall; particles live on the side the unit `normal` points to.
struct PlaneWall {
    Vec3 point{0.0, 0.0, 0.0};
    Vec3 normal{0.0, 0.0, 1.0};
    /// Signed distance of x from the plane (positive on the particle side).
    double distance(const Vec3& x) const { return (x - point).dot(normal); }
};

/// A cylinder wall with its axis along z through (centre_x, centre_y); particles live inside.
struct CylinderWall {
    double centre_x = 0.0;
    double centre_y = 0.0;
    double radius = 0.07;
};

/// The walls of a column, in two flat arrays so the per-particle wall loop has no virtual call.
/// A wall's index (planes first, then cylinders) names its slot in the per-particle wall history.
struct Walls {
    std::vector<PlaneWall> planes;
    std::vector<CylinderWall> cylinders;
    std::size_t size() const { return planes.size() + cylinders.size(); }
};

}  // namespace grainflow::geometry
