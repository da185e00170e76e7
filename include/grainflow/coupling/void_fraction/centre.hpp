#pragma once
#include <grainflow/concepts/void_fraction.hpp>
#include <grainflow/core/types.hpp>
#include <grainflow/fluid/grid.hpp>
#include <algorithm>
#include <array>
#include <cstddef>
#include <limits>
#include <string_view>

namespace grainflow::coupling::void_fraction {

/// Where a point lies in the fluid, as the void-fraction schemes see it.
///
/// Built from a `fluid::Grid` in a few operations (three divisions), then answers per point with
/// multiplications only: the schemes locate up to 29 points per particle, and a division per
/// coordinate would cost more than the rest of the mapping.
///
/// "In the fluid" means: inside the grid's box, inside the column's cross-section (the cylinder
/// or the box), and in a cell the grid keeps open (the grid closes cut slivers below 1e-9 of a
/// cell). A point on a face between two cells goes to the upper one, as floor() assigns it; a
/// point on the box's outer face goes to the last cell.
class CellLocator {
public:
    explicit CellLocator(const fluid::Grid& g) noexcept : grid_(&g), lo_(g.origin()), n_(g.cells()) {
        for (int a = 0; a < 3; ++a) {
            inv_h_[a] = 1.0 / g.spacing(a);
            hmin_ = a == 0 ? g.spacing(a) : std::min(hmin_, g.spacing(a));
            hi_[a] = lo_[a] + n_[a] * g.spacing(a);  // the same bound as Grid::in_box
        }
    }

    /// The open cell holding p, or -1 when p lies outside the fluid (see the class comment).
    Index fluid_cell(const Vec3& p) const noexcept {
        for (int a = 0; a < 3; ++a)
            if (!(p[a] >= lo_[a] && p[a] <= hi_[a])) return -1;
        if (!grid_->column().contains_xy(p.x(), p.y())) return -1;
        int c[3];
        for (int a = 0; a < 3; ++a)  // p >= lo, so truncation is floor
            c[a] = std::min(static_cast<int>((p[a] - lo_[a]) * inv_h_[a]), n_[a] - 1);
        if (!(grid_->open_fraction(c[0], c[1]) > 0.0)) return -1;
        return grid_->index(c[0], c[1], c[2]);
    }

    /// The cell that receives (the centre part of) a particle centred at x: `fluid_cell(x)`, or,
    /// when x is in the box but not in an open cell, the open cell of the same layer whose centre
    /// is nearest to x among the 5 x 5 cells around it. That happens to a centre pushed a little
    /// past the curved wall by a contact overlap, or lying in a sliver the grid closed; mapping it
    /// to its neighbour keeps its volume in the fluid. -1 when x is outside the box or no open
    /// cell is near: the particle has left the column, and the caller must say so.
    Index centre_cell(const Vec3& x) const noexcept {
        const Index c = fluid_cell(x);
        if (c >= 0) return c;
        return nearest_open_cell(x);
    }

    /// The open cell of x's layer whose centre is nearest to x among the 5 x 5 cells around x's
    /// cell; -1 when x is outside the box or none is open. Ties go to the first in (j, i) order.
    Index nearest_open_cell(const Vec3& x) const noexcept {
        for (int a = 0; a < 3; ++a)
            if (!(x[a] >= lo_[a] && x[a] <= hi_[a])) return -1;
        int c[3];
        for (int a = 0; a < 3; ++a) c[a] = std::min(static_cast<int>((x[a] - lo_[a]) * inv_h_[a]), n_[a] - 1);
        Index best = -1;
        double best_d2 = std::numeric_limits<double>::infinity();
        for (int j = std::max(0, c[1] - 2); j <= std::min(n_[1] - 1, c[1] + 2); ++j)
            for (int i = std::max(0, c[0] - 2); i <= std::min(n_[0] - 1, c[0] + 2); ++i) {
                if (!(grid_->open_fraction(i, j) > 0.0)) continue;
                const double dx = lo_[0] + (i + 0.5) / inv_h_[0] - x[0];
                const double dy = lo_[1] + (j + 0.5) / inv_h_[1] - x[1];
                const double d2 = dx * dx + dy * dy;
                if (d2 < best_d2) {
                    best_d2 = d2;
                    best = grid_->index(i, j, c[2]);
                }
            }
        return best;
    }

    /// True when every point within `reach` of x is in the fluid, and no such point is more than
    /// one cell from x's cell along any axis; then `cell` holds x's cell indices (i, j, k). The
    /// check is conservative (a margin of 1e-3 of a cell from every wall: a point that far inside
    /// the cylinder lies in a cell with an open fraction of at least 7e-7, above the grid's 1e-9
    /// closing threshold), so a false answer only means "check each point".
    bool ball_in_fluid(const Vec3& x, double reach, std::array<int, 3>& cell) const noexcept {
        // 0.999: a point exactly one cell away could round into the second cell.
        if (!(reach <= 0.999 * hmin_)) return false;
        const double hmin = hmin_;
        const double margin = 1e-3 * hmin;
        for (int a = 0; a < 3; ++a)
            if (!(x[a] - reach >= lo_[a] + margin && x[a] + reach <= hi_[a] - margin)) return false;
        const auto& col = grid_->column();
        if (col.is_cylinder()) {
            const double lim = col.radius() - margin - reach;
            if (!(lim > 0.0 && x.x() * x.x() + x.y() * x.y() <= lim * lim)) return false;
        } else if (!col.contains_xy(x.x(), x.y(), reach + margin)) {
            return false;
        }
        for (int a = 0; a < 3; ++a) cell[a] = std::min(static_cast<int>((x[a] - lo_[a]) * inv_h_[a]), n_[a] - 1);
        return true;
    }
    /// The cell index along axis a of the coordinate v (which must lie in the box).
    int axis_cell(int a, double v) const noexcept {
        return std::min(static_cast<int>((v - lo_[a]) * inv_h_[a]), n_[a] - 1);
    }

    const fluid::Grid& grid() const noexcept { return *grid_; }

private:
    const fluid::Grid* grid_;
    Vec3 lo_;
    std::array<int, 3> n_;
    std::array<double, 3> inv_h_{};
    std::array<double, 3> hi_{};
    double hmin_ = 0.0;
};

/// The whole particle volume goes to the cell holding its centre (CFDEMcoupling's "centre").
/// Cheap, but a particle crossing a face moves its whole volume at once, so af jumps by
/// V_p / V_cell: about 0.2 for the reference study's cells of 1.1 to 1.4 particle diameters.
struct Centre {
    static constexpr std::string_view name = "centre";
    static constexpr std::size_t max_parts = 1;

    int split(const fluid::Grid& g, const Vec3& x, double /*radius*/,
              std::array<SubVolume, max_parts>& out) const noexcept {
        const Index c = CellLocator(g).centre_cell(x);
        if (c < 0) return 0;
        out[0] = {c, 1.0};
        return 1;
    }
};

static_assert(VoidFractionScheme<Centre>);

}  // namespace grainflow::coupling::void_fraction
