#pragma once
#include <grainflow/concepts/void_fraction.hpp>
#include <grainflow/core/error.hpp>
#include <grainflow/core/types.hpp>
#include <grainflow/coupling/void_fraction/centre.hpp>
#include <grainflow/coupling/void_fraction/divided.hpp>
#include <grainflow/fluid/grid.hpp>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <string_view>

namespace grainflow::coupling::void_fraction {

/// For particles larger than the fluid cells: the particle's volume spread over the cells around
/// it by a smooth kernel several cells wide; particles of up to `large_diameter_over_cell` cells
/// keep the Divided scheme, bit for bit.
///
/// Why. A sphere several cells wide fills the cells it covers: a 3 mm cell inside an 8 mm bead
/// is solid throughout, so even the exact overlap volume gives af = 0 there, and Divided's 29
/// points put 1/29 of the bead (0.36 of such a cell) wherever one lands, up to 3 points in a
/// cell: both give cells with more solid than any packing holds, which the alpha_min clamp then
/// hides (the fluid loses that volume). Spreading the volume wider than the particle is what
/// CFDEMcoupling's big-particle void fraction (an enlarged, porous particle) and Lethe's smoothed
/// projections do: a bed keeps its mean solids fraction, and a packed layer of large beads maps
/// to about its holdup instead of alternating solid and empty cells.
///
/// The kernel. Separable, with half-width R_s = spread_factor * R: along each axis the profile
/// k(s) = 3 / (4 R_s) (1 - s^2 / R_s^2), |s| <= R_s, the one-dimensional marginal of a uniform
/// ball of radius R_s (so its variance is R_s^2 / 5, the ball's). Its integral over a cell's extent
/// along the axis is exact, F(u) = 1/2 + 3/4 (u - u^3 / 3) at u = s / R_s: no sampling, so the
/// weights vary smoothly as the particle moves. One particle alone makes a whole cell at most
/// about V_p (3 / (4 R_s))^3 solid: 0.27 for the default 1.8.
///
/// Walls. At the plane walls of the grid's box (floor and lid; the sides of a box column) the
/// kernel is reflected: its part behind the wall is folded back onto the cells in front of it.
/// Then a cell's share is its kernel weight times its open fraction, normalised over the cells:
/// what still falls in closed cells (behind the curved wall of a cylinder) drops out and the rest
/// carries the whole volume (weights sum to 1 to rounding: the mapped volume equals the particle
/// volume to about 1e-15), so nothing goes behind a wall, and a cut cell gets the solid fraction a
/// whole cell would have there.
///
/// R_s is capped at 2.45 of the smallest cell spacing, so that the kernel spans at most 6 cells
/// along each axis (`max_parts` = 216); a particle wider than 2.7 cells is then spread less than
/// spread_factor asks (and one wider than 4.9 cells into less than its own size; the mapping's
/// clamp statistics show what that does).
class Spread {
public:
    static constexpr std::string_view name = "spread";
    static constexpr int span = 6;  ///< cells along one axis that the kernel can reach
    static constexpr std::size_t max_parts = static_cast<std::size_t>(span) * span * span;
    static constexpr double reach_cap = 2.45;  ///< R_s <= reach_cap * the smallest cell spacing

    Spread() : Spread(1.8, 1.5) {}
    /// `spread_factor` = R_s / R >= 1; particles with d > `large_diameter_over_cell` * the smallest
    /// cell spacing are spread, the others go through Divided.
    Spread(double spread_factor, double large_diameter_over_cell)
        : spread_factor_(spread_factor), large_over_cell_(large_diameter_over_cell) {
        require_in_range("kernel half-width over particle radius", spread_factor, 1.0, 10.0, false,
                         "Give R_s / R in [1, 10]; the default is 1.8");
        require_in_range("diameter over cell size above which particles are spread", large_diameter_over_cell, 0.0,
                         100.0, false, "Give d / h in [0, 100]; the default is 1.5 (0 spreads every particle)");
    }

    double spread_factor() const noexcept { return spread_factor_; }
    double large_diameter_over_cell() const noexcept { return large_over_cell_; }

    /// True when a particle of radius r is spread on grid g (false: it goes through Divided).
    bool spreads(const fluid::Grid& g, double radius) const noexcept {
        return 2.0 * radius > large_over_cell_ * min_spacing(g);
    }
    /// The kernel's half-width R_s for a spread particle of radius r on grid g.
    double half_width(const fluid::Grid& g, double radius) const noexcept {
        return std::min(spread_factor_ * radius, reach_cap * min_spacing(g));
    }
    /// The kernel's integral from -R_s to u R_s (u clamped to [-1, 1]).
    static double cumulative(double u) noexcept {
        u = std::clamp(u, -1.0, 1.0);
        return 0.5 + 0.75 * (u - u * u * u / 3.0);
    }

    int split(const fluid::Grid& g, const Vec3& x, double radius,
              std::array<SubVolume, max_parts>& out) const noexcept {
        if (!spreads(g, radius)) {
            std::array<SubVolume, Divided::max_parts> parts;
            const int n = divided_.split(g, x, radius, parts);
            std::copy_n(parts.begin(), n, out.begin());
            return n;
        }
        const double rs = half_width(g, radius);
        const Vec3 lo = g.origin();
        const auto cells = g.cells();
        // Per axis: the first cell the kernel reaches (within the grid) and the kernel's integral
        // over each of the next `span` cells (0 beyond the grid, which the normalisation drops).
        // Across a plane wall of the grid's box (the floor and the lid; the side walls of a box
        // column) the kernel is reflected, so what would fall behind the wall lands in the cells
        // in front of it, as in front of a wall the bed's own particles lie.
        std::array<int, 3> first;
        std::array<std::array<double, span>, 3> w{};
        const bool plane_sides = !g.column().is_cylinder();
        for (int a = 0; a < 3; ++a) {
            const double h = g.spacing(a);
            const int n = cells[static_cast<std::size_t>(a)];
            const double wall_lo = lo[a], wall_hi = lo[a] + n * h;
            const bool reflect = a == 2 || plane_sides;
            first[a] = std::clamp(static_cast<int>(std::floor((x[a] - rs - lo[a]) / h)), 0, n - 1);
            for (int q = 0; q < span && first[a] + q < n; ++q) {
                const double c0 = lo[a] + (first[a] + q) * h, c1 = c0 + h;
                double v = cumulative((c1 - x[a]) / rs) - cumulative((c0 - x[a]) / rs);
                if (reflect) {
                    const double below = 2.0 * wall_lo - x[a], above = 2.0 * wall_hi - x[a];
                    v += cumulative((c1 - below) / rs) - cumulative((c0 - below) / rs);
                    v += cumulative((c1 - above) / rs) - cumulative((c0 - above) / rs);
                }
                w[a][q] = v;
            }
        }
        // A cell's share: kernel weight times open fraction, over the sum of these.
        std::array<double, max_parts> share{};
        std::array<Index, max_parts> cell_of{};
        double total = 0.0;
        for (int k = 0; k < span; ++k) {
            if (!(w[2][k] > 0.0)) continue;
            for (int j = 0; j < span; ++j) {
                const double wjk = w[1][j] * w[2][k];
                if (!(wjk > 0.0)) continue;
                for (int i = 0; i < span; ++i) {
                    if (!(w[0][i] > 0.0)) continue;
                    const Index c = g.index(first[0] + i, first[1] + j, first[2] + k);
                    const double open = g.open_fraction(c);
                    if (!(open > 0.0)) continue;  // a closed cell
                    const auto key = static_cast<std::size_t>(i + span * (j + span * k));
                    share[key] = w[0][i] * wjk * open;
                    cell_of[key] = c;
                    total += share[key];
                }
            }
        }
        if (!(total > 0.0)) {  // the kernel reaches no open cell: the centre's rule decides
            const Index c = CellLocator(g).centre_cell(x);
            if (c < 0) return 0;
            out[0] = {c, 1.0};
            return 1;
        }
        int n = 0;
        for (std::size_t key = 0; key < max_parts; ++key)
            if (share[key] > 0.0) out[static_cast<std::size_t>(n++)] = {cell_of[key], share[key] / total};
        return n;
    }

private:
    static double min_spacing(const fluid::Grid& g) noexcept { return std::min({g.dx(), g.dy(), g.dz()}); }

    double spread_factor_ = 1.8;
    double large_over_cell_ = 1.5;
    Divided divided_;
};

static_assert(VoidFractionScheme<Spread>);

}  // namespace grainflow::coupling::void_fraction
