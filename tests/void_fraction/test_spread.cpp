// The large-particle void fraction (Spread): beads wider than the fluid cells, as the
// reference study's 3 + 8 mm validation bed puts 8 mm beads in 3 mm cells.
#include <catch2/catch.hpp>
#include "vf_test_util.hpp"
#include <grainflow/coupling/void_fraction/mapping.hpp>
#include <grainflow/coupling/void_fraction/spread.hpp>
#include <grainflow/fluid/grid.hpp>
#include <algorithm>
#include <utility>
#include <cmath>
#include <map>
#include <random>
#include <vector>

using namespace grainflow;
using coupling::SubVolume;
using coupling::void_fraction::CellLocator;
using coupling::void_fraction::Divided;
using coupling::void_fraction::ParticleMapping;
using coupling::void_fraction::Spread;

namespace {

constexpr double r_large = 4e-3;  // the 8 mm beads
constexpr double r_small = 1.5e-3;

// The validation bed's column, D 0.05 m, with cells of about 3 mm (17 across, 2.94 mm), 0.1 m of it.
fluid::Grid khan_grid() { return fluid::Grid(geometry::Column::cylinder(0.05, 0.1), {17, 17, 34}); }

// The parts of one particle, from the scheme.
std::vector<SubVolume> parts_of(const Spread& s, const fluid::Grid& g, const Vec3& x, double r) {
    std::array<SubVolume, Spread::max_parts> out;
    const int n = s.split(g, x, r, out);
    return {out.begin(), out.begin() + n};
}

// The kernel written out: 3 / (4 R) (1 - s^2 / R^2) on |s| <= R.
double kernel(double s, double rs) { return std::abs(s) < rs ? 0.75 / rs * (1.0 - s * s / (rs * rs)) : 0.0; }

// Its integral over [a, b] by composite Simpson (exact for the parabola on each piece where it
// is smooth: the pieces are split at +-R).
double kernel_integral(double a, double b, double rs) {
    double total = 0.0;
    double cuts[4] = {a, std::clamp(-rs, a, b), std::clamp(rs, a, b), b};
    for (int p = 0; p < 3; ++p) {
        const double u = cuts[p], v = cuts[p + 1];
        if (v <= u) continue;
        const double m = 0.5 * (u + v);
        total += (v - u) / 6.0 * (kernel(u + 1e-300, rs) + 4.0 * kernel(m, rs) + kernel(v - 1e-300, rs));
    }
    return total;
}

// What the scheme's definition says, computed cell by cell over the whole grid: each open cell's
// kernel integral (reflected at the floor and the lid, and at the sides of a box column) times its
// open fraction, over the sum of these.
std::map<Index, double> by_definition(const Spread& s, const fluid::Grid& g, const Vec3& x, double r) {
    const double rs = s.half_width(g, r);
    const Vec3 lo = g.origin();
    const double h[3] = {g.dx(), g.dy(), g.dz()};
    const int n[3] = {g.nx(), g.ny(), g.nz()};
    auto axis_weight = [&](int a, int q) {
        const double c0 = lo[a] + q * h[a], c1 = c0 + h[a];
        double v = kernel_integral(c0 - x[a], c1 - x[a], rs);
        if (a == 2 || !g.column().is_cylinder()) {
            const double below = 2.0 * lo[a] - x[a], above = 2.0 * (lo[a] + n[a] * h[a]) - x[a];
            v += kernel_integral(c0 - below, c1 - below, rs) + kernel_integral(c0 - above, c1 - above, rs);
        }
        return v;
    };
    std::map<Index, double> w;
    double total = 0.0;
    for (int k = 0; k < g.nz(); ++k)
        for (int j = 0; j < g.ny(); ++j)
            for (int i = 0; i < g.nx(); ++i) {
                const Index c = g.index(i, j, k);
                const double v = axis_weight(0, i) * axis_weight(1, j) * axis_weight(2, k) * g.open_fraction(c);
                if (v > 0.0) {
                    w[c] = v;
                    total += v;
                }
            }
    for (auto& [c, v] : w) v /= total;
    return w;
}

}  // namespace

TEST_CASE("Spread: the kernel is the marginal of a uniform ball, integrated exactly") {
    CHECK(Spread::cumulative(-1.0) == 0.0);
    CHECK(Spread::cumulative(1.0) == 1.0);
    CHECK(Spread::cumulative(-3.0) == 0.0);
    CHECK(Spread::cumulative(0.0) == 0.5);
    for (double u = -1.0; u <= 1.0; u += 0.125) {
        CHECK(Spread::cumulative(u) + Spread::cumulative(-u) == Approx(1.0).epsilon(1e-15));
        // F(u) = integral of 3/4 (1 - t^2) from -1 to u
        CHECK(Spread::cumulative(u) == Approx(kernel_integral(-1.0, u, 1.0)).margin(1e-14));
    }
    // A uniform ball of radius 1 has the marginal density 3/4 (1 - s^2): its variance is 1/5.
    double var = 0.0;
    for (int q = 0; q < 2000; ++q) {
        const double s0 = -1.0 + q / 1000.0, s1 = s0 + 1e-3;
        var += kernel_integral(s0, s1, 1.0) * (0.5 * (s0 + s1)) * (0.5 * (s0 + s1));
    }
    CHECK(var == Approx(0.2).epsilon(1e-5));
}

TEST_CASE("Spread: an 8 mm bead in 3 mm cells keeps its volume (axis, corners, wall, floor)") {
    const fluid::Grid g = khan_grid();
    const Spread s;
    const double h = g.dx();
    REQUIRE(s.half_width(g, r_large) == Approx(1.8 * r_large).epsilon(1e-15));
    REQUIRE(s.spreads(g, r_large));
    REQUIRE(!s.spreads(g, r_small));  // 3 mm beads keep Divided (d/h = 1.02)
    const Vec3 lo = g.origin();
    std::vector<Vec3> places = {
        {0.0, 0.0, 0.05},                                                   // on the axis, a cell centre (17 cells)
        {lo.x() + 8 * h, lo.y() + 8 * h, lo.z() + 17 * g.dz()},             // a corner of 8 cells
        {lo.x() + 8 * h, 0.0, 0.05},                                        // a face between 2 cells
        {0.0, 0.0, r_large},                                                // on the floor
        {0.0, 0.0, 0.1 - r_large},                                          // under the lid
    };
    for (int q = 0; q < 12; ++q) {  // touching the curved wall all around
        const double th = 2 * pi * (q + 0.3) / 12, rr = 0.025 - r_large;
        places.emplace_back(rr * std::cos(th), rr * std::sin(th), 0.03 + 1e-3 * q);
    }
    places.emplace_back((0.025 - r_large) * std::sqrt(0.5), (0.025 - r_large) * std::sqrt(0.5), r_large);  // wall and floor
    ParticleMapping<Spread> m(g, s);
    for (const Vec3& x : places) {
        INFO("bead at (" << x.x() << ", " << x.y() << ", " << x.z() << ")");
        particles::ParticleSet p;
        p.add(x, r_large, 2230.0, 0, Vec3::Zero());
        m.map_volume(p);
        const double vp = sphere_volume(r_large);
        CHECK(std::abs(vf_test::sum(m.solid_volume()) - vp) <= 1e-12 * vp);
        CHECK(std::abs(m.stats().mapped_volume - vp) <= 1e-12 * vp);
        double w = 0.0;
        for (const auto& sv : m.parts(0)) {
            CHECK(g.is_open(sv.cell));
            CHECK(sv.weight > 0.0);
            w += sv.weight;
        }
        CHECK(std::abs(w - 1.0) <= 1e-14);
        // One bead alone never fills a whole (uncut) cell beyond V_p (3 / (4 R_s))^3 = 0.27 of
        // it, nor beyond 0.45 where the wall or the floor takes part of its kernel; no cell is
        // clamped, cut cells included.
        double worst_full = 0.0;
        for (Index c = 0; c < g.size(); ++c)
            if (g.open_fraction(c) == 1.0)
                worst_full = std::max(worst_full, m.solid_volume()[static_cast<std::size_t>(c)] / g.open_volume(c));
        CHECK(worst_full <= 0.45);
        CHECK(m.stats().clipped_cells == 0);
        CHECK(m.stats().min_raw_void_fraction >= m.settings().alpha_min);
    }
}

TEST_CASE("Spread: the cells and weights are the kernel's integrals over the open cells") {
    const fluid::Grid g = khan_grid();
    const Spread s;
    std::mt19937_64 rng(11);
    const auto& col = g.column();
    int checked = 0;
    while (checked < 60) {
        const double r = checked % 5 == 0 ? 6e-3 : r_large;  // also R_s at its cap (2.45 h < 1.8 x 6 mm)
        const Vec3 x(vf_test::uniform(rng, -0.025, 0.025), vf_test::uniform(rng, -0.025, 0.025),
                     vf_test::uniform(rng, r, 0.1 - r));
        if (!col.contains(x, r)) continue;
        const auto parts = parts_of(s, g, x, r);
        const auto expected = by_definition(s, g, x, r);
        REQUIRE(parts.size() == expected.size());
        for (const auto& sv : parts) {
            REQUIRE(expected.count(sv.cell) == 1);
            CHECK(sv.weight == Approx(expected.at(sv.cell)).epsilon(1e-12).margin(1e-14));
        }
        ++checked;
    }
    CHECK(s.half_width(g, 6e-3) == Approx(Spread::reach_cap * g.dx()).epsilon(1e-15));
}

TEST_CASE("Spread: particles up to 1.5 cells wide are mapped by Divided, bit for bit") {
    const fluid::Grid g = khan_grid();
    const Spread s;
    const Divided d;
    const auto p = vf_test::random_bed(g.column(), 2000, r_small, 2.2e-3, 0.09);  // 3 and 4.4 mm: both <= 1.5 h
    for (std::size_t i = 0; i < p.size(); ++i) {
        std::array<SubVolume, Divided::max_parts> ref;
        const int n = d.split(g, p.position[i], p.radius[i], ref);
        const auto got = parts_of(s, g, p.position[i], p.radius[i]);
        REQUIRE(static_cast<int>(got.size()) == n);
        for (int k = 0; k < n; ++k) {
            CHECK(got[static_cast<std::size_t>(k)].cell == ref[static_cast<std::size_t>(k)].cell);
            CHECK(got[static_cast<std::size_t>(k)].weight == ref[static_cast<std::size_t>(k)].weight);
        }
    }
}

TEST_CASE("Spread: a packed layer of 8 mm beads maps to its holdup, where Divided over-fills cells") {
    // A simple cubic packing (holdup pi/6 = 0.524) of 8 mm beads filling a 48 mm box, on 3 mm
    // cells: the exact local solids fraction is 0.524 averaged over any bead-sized region.
    const auto col = geometry::Column::box(0.048, 0.048, 0.048);
    const fluid::Grid g(col, {16, 16, 16});
    const Vec3 lo = col.bounding_box().lo;
    particles::ParticleSet p;
    for (int k = 0; k < 6; ++k)
        for (int j = 0; j < 6; ++j)
            for (int i = 0; i < 6; ++i)
                p.add(lo + Vec3(r_large * (2 * i + 1), r_large * (2 * j + 1), r_large * (2 * k + 1)), r_large, 2230.0,
                      0, Vec3::Zero());
    const double holdup = pi / 6.0;
    // The cells from 12 to 36 mm along each axis: three whole periods of the lattice (so their exact
    // mean solids fraction is the holdup), out of reach of the walls' reflections (7.2 mm).
    struct Range {
        double lo = 1.0, hi = 0.0, mean = 0.0, rms = 0.0;
    };
    auto interior = [&](auto& m) {
        Range r;
        int n = 0;
        for (int k = 4; k < 12; ++k)
            for (int j = 4; j < 12; ++j)
                for (int i = 4; i < 12; ++i) {
                    const Index c = g.index(i, j, k);
                    const double f = m.solid_volume()[static_cast<std::size_t>(c)] / g.open_volume(c);
                    r.lo = std::min(r.lo, f);
                    r.hi = std::max(r.hi, f);
                    r.mean += f;
                    r.rms += (f - holdup) * (f - holdup);
                    ++n;
                }
        r.mean /= n;
        r.rms = std::sqrt(r.rms / n);
        return r;
    };
    ParticleMapping<Spread> spread(g);
    spread.map_volume(p);
    ParticleMapping<Divided> divided(g);
    divided.map_volume(p);
    const Range s = interior(spread), d = interior(divided);
    UNSCOPED_INFO("interior cells' solids fraction (holdup " << holdup << "): spread " << s.lo << " to " << s.hi
                  << ", mean " << s.mean << ", rms about the holdup " << s.rms << "; divided " << d.lo << " to "
                  << d.hi << ", mean " << d.mean << ", rms " << d.rms);
    // Over whole periods both keep the mean: what leaves the window from one bead enters it from
    // the same place of another.
    CHECK(s.mean == Approx(holdup).epsilon(1e-12));
    CHECK(d.mean == Approx(holdup).epsilon(1e-12));
    // Spread: within the densest packing of spheres (0.74) everywhere, no cell clamped, walls
    // included; its cell-to-cell scatter a third of Divided's or less.
    CHECK(s.hi < 0.74);
    CHECK(spread.stats().clipped_cells == 0);
    CHECK(spread.stats().min_raw_void_fraction > 0.26);
    CHECK(s.rms < d.rms / 3.0);
    // Divided: cells with more solid than they hold, which the alpha_min clamp then hides.
    CHECK(d.hi > 1.0);
    CHECK(divided.stats().clipped_cells > 0);
    // Both keep the total.
    const double vp = vf_test::particle_volume(p);
    CHECK(std::abs(vf_test::sum(spread.solid_volume()) - vp) <= 1e-12 * vp);
    CHECK(std::abs(vf_test::sum(divided.solid_volume()) - vp) <= 1e-12 * vp);
}

TEST_CASE("Spread: bad settings get clear errors") {
    CHECK_THROWS_WITH(Spread(0.5, 1.5), Catch::Contains("kernel half-width") && Catch::Contains("0.5"));
    CHECK_THROWS_WITH(Spread(1.5, -1.0), Catch::Contains("diameter over cell size"));
}
