#pragma once
#include <grainflow/concepts/void_fraction.hpp>
#include <grainflow/core/types.hpp>
#include <grainflow/coupling/void_fraction/centre.hpp>
#include <grainflow/fluid/grid.hpp>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>

namespace grainflow::coupling::void_fraction {

/// The sphere split into 29 sub-volumes of equal volume V_p / 29, each represented by one point
/// and given to the cell holding that point (the "divided" scheme of CFDEMcoupling, which the
/// reference study used because its cells are only 1.1 to 1.4 particle diameters wide: a
/// particle crossing a face then hands its volume over in steps of 1/29 instead of all at once).
///
/// Layout (R the particle radius): the centre point stands for the core sphere r < r0,
/// r0 = (1/29)^(1/3) R. The inner shell r0 < r < r1, r1 = (15/29)^(1/3) R, and the outer shell
/// r1 < r < R each hold 14/29 of the volume and are cut into 14 equal parts, each represented by
/// a point at the shell's volume-centroid radius
///
///     r_c(a, b) = (integral of r dV) / (integral of dV) over a < r < b = 3/4 (b^4 - a^4) / (b^3 - a^3)
///
/// (0.6276 R inner, 0.9085 R outer), in 14 directions: the 6 coordinate axes, and the 8
/// directions at polar angle 45 or 135 degrees and azimuth 45, 135, 225 or 315 degrees.
/// A point outside the fluid (outside the box, outside the column's cross-section, or in a
/// closed cell) gives its 1/29 to the centre's cell, so the whole volume always stays on the
/// grid. Parts landing in the same cell are merged: typically 2 to 8 parts per particle.
class Divided {
public:
    static constexpr std::string_view name = "divided";
    static constexpr int points = 29;
    static constexpr std::size_t max_parts = points;

    struct ShellRadii {
        double inner = 0.0;  ///< / R
        double outer = 0.0;  ///< / R
    };

    /// Mean radius over the volume of the spherical shell a < r < b.
    static double shell_centroid_radius(double a, double b) noexcept {
        return 0.75 * (b * b * b * b - a * a * a * a) / (b * b * b - a * a * a);
    }
    /// The two representative radii relative to R (about 0.6276 and 0.9085).
    static ShellRadii shell_radii() noexcept {
        const double r0 = std::cbrt(1.0 / points), r1 = std::cbrt(15.0 / points);
        return {shell_centroid_radius(r0, r1), shell_centroid_radius(r1, 1.0)};
    }

    Divided() noexcept {
        const ShellRadii s = shell_radii();
        const double h = 0.5, q = std::sqrt(0.5);  // sin 45 * cos 45, cos 45
        const std::array<Vec3, 14> dirs = {{{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1},
                                            {h, h, q}, {-h, h, q}, {-h, -h, q}, {h, -h, q},
                                            {h, h, -q}, {-h, h, -q}, {-h, -h, -q}, {h, -h, -q}}};
        offsets_[0] = Vec3::Zero();
        for (std::size_t k = 0; k < dirs.size(); ++k) {
            offsets_[1 + k] = s.inner * dirs[k];
            offsets_[15 + k] = s.outer * dirs[k];
        }
        outer_ = s.outer;
        for (int m = 0; m <= points; ++m) share_[static_cast<std::size_t>(m)] = m / static_cast<double>(points);
        // The distinct offsets per axis, and each point's index among them.
        for (int a = 0; a < 3; ++a) {
            int n = 0;
            for (int k = 0; k < points; ++k) {
                const double v = offsets_[static_cast<std::size_t>(k)][a];
                int l = 0;
                while (l < n && level_[a][l] != v) ++l;
                if (l == n) level_[a][n++] = v;  // n never exceeds 9 (see `levels`)
                level_of_[static_cast<std::size_t>(k)][a] = static_cast<std::uint8_t>(l);
            }
            for (int l = n; l < levels; ++l) level_[a][l] = 0.0;
        }
    }

    /// The 29 representative points for R = 1 (index 0 the centre, 1..14 inner, 15..28 outer).
    const std::array<Vec3, points>& offsets() const noexcept { return offsets_; }

    int split(const fluid::Grid& g, const Vec3& x, double radius,
              std::array<SubVolume, max_parts>& out) const noexcept {
        const CellLocator loc(g);
        std::array<int, 3> c;
        if (loc.ball_in_fluid(x, outer_ * radius, c)) return split_inside(g, loc, c, x, radius, out);
        const Index centre = loc.centre_cell(x);
        if (centre < 0) return 0;
        std::array<Index, max_parts> cells;
        std::array<int, max_parts> count;
        int n = 1;
        cells[0] = centre;
        count[0] = 1;
        for (int k = 1; k < points; ++k) {
            Index c = loc.fluid_cell(x + radius * offsets_[static_cast<std::size_t>(k)]);
            if (c < 0) c = centre;
            int m = 0;
            while (m < n && cells[static_cast<std::size_t>(m)] != c) ++m;
            if (m == n) {
                cells[static_cast<std::size_t>(n)] = c;
                count[static_cast<std::size_t>(n)] = 0;
                ++n;
            }
            ++count[static_cast<std::size_t>(m)];
        }
        for (int m = 0; m < n; ++m)
            out[static_cast<std::size_t>(m)] = {cells[static_cast<std::size_t>(m)],
                                                share_[static_cast<std::size_t>(count[static_cast<std::size_t>(m)])]};
        return n;
    }

private:
    // The common case, a particle away from the walls on cells at least 0.9085 R wide: every
    // point is in the fluid and within one cell of the centre's along each axis, so a point's cell
    // is one of the 27 around the centre's. Count the points per neighbour without searching (a
    // search by comparison mispredicts its branches on nearly every point).
    int split_inside(const fluid::Grid& g, const CellLocator& loc, const std::array<int, 3>& c, const Vec3& x,
                     double radius, std::array<SubVolume, max_parts>& out) const noexcept {
        // Along each axis the 29 points take only 9 distinct offsets: locate those 27 coordinates
        // rather than 87, and give each point the sum of its three axes' parts of the key.
        std::array<std::array<int, levels>, 3> part;
        for (int a = 0, stride = 1; a < 3; ++a, stride *= 3)
            for (int l = 0; l < levels; ++l)
                part[a][l] = stride * (loc.axis_cell(a, x[a] + radius * level_[a][l]) - c[a] + 1);
        // Four interleaved tallies: consecutive points mostly share a cell, and a single tally
        // would make each increment wait for the previous one to reach memory.
        std::array<std::array<int, 27>, 4> tally{};
        for (int k = 0; k < points; ++k) {
            const auto& lk = level_of_[static_cast<std::size_t>(k)];
            ++tally[static_cast<std::size_t>(k & 3)][static_cast<std::size_t>(part[0][lk[0]] + part[1][lk[1]] + part[2][lk[2]])];
        }
        std::array<int, 27> count;
        for (std::size_t q = 0; q < 27; ++q) count[q] = tally[0][q] + tally[1][q] + tally[2][q] + tally[3][q];
        int n = 0;
        const Index sy = g.nx(), sz = g.layer_size();
        std::size_t key = 0;
        for (int dz = -1; dz <= 1; ++dz)
            for (int dy = -1; dy <= 1; ++dy) {
                // The key's neighbours along z and y are outside the grid only when their counts are 0.
                const Index row = g.index(c[0], c[1], c[2]) + dy * sy + dz * sz;
                for (int dx = -1; dx <= 1; ++dx, ++key) {
                    const int cnt = count[key];
                    if (cnt == 0) continue;
                    out[static_cast<std::size_t>(n++)] = {row + dx, share_[static_cast<std::size_t>(cnt)]};
                }
            }
        return n;
    }

    static constexpr int levels = 9;  // distinct offsets along one axis: 0, +-r/2 or +-r/sqrt2, +-r per shell
    std::array<Vec3, points> offsets_;
    std::array<double, points + 1> share_{};  // share_[m] = m / 29, the weight of m points
    std::array<std::array<double, levels>, 3> level_{};
    std::array<std::array<std::uint8_t, 3>, points> level_of_{};
    double outer_ = 0.0;  // the outer shell radius / R: the farthest point
};

static_assert(VoidFractionScheme<Divided>);

}  // namespace grainflow::coupling::void_fraction
