#pragma once
#include <grainflow/core/error.hpp>
#include <grainflow/core/types.hpp>
#include <grainflow/geometry/walls.hpp>
#include <array>
#include <cmath>
#include <string>

namespace grainflow::geometry {

/// Axis-aligned bounding box.
struct Box3 {
    Vec3 lo{0.0, 0.0, 0.0};
    Vec3 hi{0.0, 0.0, 0.0};
    Vec3 extent() const { return hi - lo; }
};

/// A vertical column: the z axis is its axis, the inlet (bottom) at z = 0, the outlet at z = height.
/// A cylinder is centred on x = y = 0; a box spans [-lx/2, lx/2] x [-ly/2, ly/2] x [0, lz].
/// The column chooses at run time (cylinder or box); hot loops see only its flat `Walls`.
class Column {
public:
    enum class Kind { cylinder, box };

    static Column cylinder(double diameter, double height) {
        require_positive("column diameter", diameter, "Give the inner diameter of the column in metres");
        require_positive("column height", height, "Give the height of the column in metres");
        Column c;
        c.kind_ = Kind::cylinder;
        c.size_ = {diameter, diameter, height};
        return c;
    }
    static Column box(double lx, double ly, double lz) {
        require_positive("box column width (x)", lx);
        require_positive("box column depth (y)", ly);
        require_positive("box column height (z)", lz);
        Column c;
        c.kind_ = Kind::box;
        c.size_ = {lx, ly, lz};
        return c;
    }

    Kind kind() const { return kind_; }
    bool is_cylinder() const { return kind_ == Kind::cylinder; }
    double diameter() const { return size_[0]; }
    double radius() const { return 0.5 * size_[0]; }
    double width_x() const { return size_[0]; }
    double width_y() const { return size_[1]; }
    double height() const { return size_[2]; }

    double cross_section_area() const {
        return is_cylinder() ? pi * radius() * radius() : size_[0] * size_[1];
    }
    double volume() const { return cross_section_area() * height(); }

    Box3 bounding_box() const {
        return {{-0.5 * size_[0], -0.5 * size_[1], 0.0}, {0.5 * size_[0], 0.5 * size_[1], size_[2]}};
    }

    /// True when the point (x, y) lies inside the cross-section, shrunk by `margin`. Written
    /// without branches (both shapes tested, one chosen), so that a loop over particles that
    /// calls it vectorizes; a non-finite point is never inside.
    bool contains_xy(double x, double y, double margin = 0.0) const {
        const double r = radius() - margin;
        const bool in_circle = (r > 0.0) & (x * x + y * y <= r * r);
        const bool in_rectangle = (std::abs(x) <= 0.5 * size_[0] - margin) & (std::abs(y) <= 0.5 * size_[1] - margin);
        const bool cylinder = is_cylinder();
        return (cylinder & in_circle) | (!cylinder & in_rectangle);
    }
    /// True when a sphere of radius `margin` at (x, y, z) lies wholly inside the column (a
    /// negative margin: when any part of a sphere of radius -margin is inside).
    bool contains(double x, double y, double z, double margin) const {
        return contains_xy(x, y, margin) & (z >= margin) & (z <= height() - margin);
    }
    bool contains(const Vec3& p, double margin = 0.0) const { return contains(p.x(), p.y(), p.z(), margin); }

    /// The DEM walls: bottom and top planes, and the cylinder or the four side planes.
    Walls walls() const {
        Walls w;
        w.planes.push_back({{0.0, 0.0, 0.0}, {0.0, 0.0, 1.0}});
        w.planes.push_back({{0.0, 0.0, height()}, {0.0, 0.0, -1.0}});
        if (is_cylinder()) {
            w.cylinders.push_back({0.0, 0.0, radius()});
        } else {
            const double hx = 0.5 * size_[0], hy = 0.5 * size_[1];
            w.planes.push_back({{-hx, 0.0, 0.0}, {1.0, 0.0, 0.0}});
            w.planes.push_back({{hx, 0.0, 0.0}, {-1.0, 0.0, 0.0}});
            w.planes.push_back({{0.0, -hy, 0.0}, {0.0, 1.0, 0.0}});
            w.planes.push_back({{0.0, hy, 0.0}, {0.0, -1.0, 0.0}});
        }
        return w;
    }

    std::string describe() const {
        return is_cylinder() ? fmt::format("cylinder D {} m x H {} m", diameter(), height())
                             : fmt::format("box {} x {} x {} m", size_[0], size_[1], size_[2]);
    }

private:
    Column() = default;
    Kind kind_ = Kind::cylinder;
    std::array<double, 3> size_{0.14, 0.14, 0.45};
};

}  // namespace grainflow::geometry
