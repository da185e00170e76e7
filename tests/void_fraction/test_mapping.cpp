#include <catch2/catch.hpp>
#include "vf_test_util.hpp"
#include <grainflow/coupling/void_fraction/mapping.hpp>
#include <grainflow/fluid/grid.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

using namespace grainflow;
using coupling::void_fraction::Centre;
using coupling::void_fraction::Divided;
using coupling::void_fraction::interpolate_cell_field;
using coupling::void_fraction::MappingSettings;
using coupling::void_fraction::ParticleMapping;
using vf_test::sum;

namespace {

// Particles at the awkward places of a grid: cell corners, face centres, edges, cell centres,
// touching the side walls (cut cells in a cylinder), the bottom, and the top.
particles::ParticleSet awkward_particles(const fluid::Grid& g, double r) {
    particles::ParticleSet p;
    const auto& col = g.column();
    const Vec3 lo = g.origin();
    const double h[3] = {g.dx(), g.dy(), g.dz()};
    auto add = [&](const Vec3& x) {
        if (col.contains(x, r)) p.add(x, r, 2500.0, 0, Vec3(1.0, -2.0, 0.5));
    };
    for (int k = 1; k < g.nz(); k += 2)
        for (int j = 1; j < g.ny(); ++j)
            for (int i = 1; i < g.nx(); ++i) {
                const Vec3 corner(lo.x() + i * h[0], lo.y() + j * h[1], lo.z() + k * h[2]);
                add(corner);                                          // corner of 8 cells
                add(corner + Vec3(0.5 * h[0], 0.5 * h[1], 0.0));      // centre of a z face
                add(corner + Vec3(0.5 * h[0], 0.0, 0.0));             // on an edge
                add(corner + Vec3(0.5 * h[0], 0.5 * h[1], 0.5 * h[2]));  // cell centre
            }
    // Touching the side wall all around, the bottom and the top.
    const double z = 0.5 * col.height();
    for (int s = 0; s < 40; ++s) {
        const double th = 2 * pi * (s + 0.25) / 40;
        if (col.is_cylinder()) {
            const double rr = col.radius() - r;
            add(Vec3(rr * std::cos(th), rr * std::sin(th), z + 1e-3 * (s % 5)));
        } else {
            const double ax = 0.5 * col.width_x() - r, ay = 0.5 * col.width_y() - r;
            add(Vec3(s % 2 ? ax : -ax, ay * std::sin(th), z + 1e-3 * (s % 5)));
            add(Vec3(ax * std::cos(th), s % 2 ? ay : -ay, z + 1e-3 * (s % 5)));
        }
    }
    add(Vec3(0.3 * r, 0.1 * r, r));
    add(Vec3(0.1 * r, 0.2 * r, col.height() - r));
    return p;
}

// Returns the number of clipped cells.
template <class S>
Index check_conservation(const fluid::Grid& g, const particles::ParticleSet& p) {
    ParticleMapping<S> m(g);
    m.map_volume(p);
    const double vp = vf_test::particle_volume(p);
    const double vs = sum(m.solid_volume());
    INFO(S::name << " on " << g.column().describe() << ": " << p.size() << " particles");
    CHECK(std::abs(vs - vp) <= 1e-12 * vp);
    CHECK(std::abs(m.stats().mapped_volume - vp) <= 1e-12 * vp);
    CHECK(m.stats().particle_volume == Approx(vp).epsilon(1e-14));
    // af = max(alpha_min, 1 - Vs / V_open) everywhere, including the cut cells.
    const double amin = m.settings().alpha_min;
    double worst = 0.0;
    Index cut_with_solid = 0;
    for (Index c = 0; c < g.size(); ++c) {
        const double vs_c = m.solid_volume()[static_cast<std::size_t>(c)];
        if (!g.is_open(c)) {
            CHECK(vs_c == 0.0);
            continue;
        }
        worst = std::max(worst, std::abs(m.void_fraction()[static_cast<std::size_t>(c)] -
                                         std::max(amin, 1.0 - vs_c / g.open_volume(c))));
        if (vs_c > 0.0 && g.open_fraction(c) < 1.0) ++cut_with_solid;
    }
    CHECK(worst < 1e-15);
    if (g.column().is_cylinder()) CHECK(cut_with_solid > 0);
    // Every particle's weights sum to 1 over open cells.
    for (std::size_t i = 0; i < p.size(); ++i) {
        double w = 0.0;
        for (const auto& sv : m.parts(i)) {
            CHECK(g.is_open(sv.cell));
            w += sv.weight;
        }
        CHECK(w == Approx(1.0).epsilon(1e-15));
    }
    return m.stats().clipped_cells;
}

}  // namespace

TEST_CASE("mapped solid volume equals particle volume (corners, faces, walls; box and cylinder)") {
    const double r = 1e-3;  // four per cell: a solid fraction near 0.3, below the clamp
    SECTION("box column") {
        const fluid::Grid g(geometry::Column::box(0.03, 0.02, 0.05), {8, 5, 12});
        const auto p = awkward_particles(g, r);
        REQUIRE(p.size() > 300);
        CHECK(check_conservation<Centre>(g, p) == 0);
        CHECK(check_conservation<Divided>(g, p) == 0);
    }
    SECTION("cylinder column (cut cells at the wall)") {
        const fluid::Grid g(geometry::Column::cylinder(0.05, 0.05), {12, 12, 12});
        const auto p = awkward_particles(g, r);
        REQUIRE(p.size() > 300);
        // Small cut cells can be over-filled (and clipped) while the volume is still all mapped.
        const Index clipped_centre = check_conservation<Centre>(g, p);
        const Index clipped_divided = check_conservation<Divided>(g, p);
        CHECK(clipped_divided <= clipped_centre);
        UNSCOPED_INFO("clipped cells: centre " << clipped_centre << ", divided " << clipped_divided);
    }
    SECTION("cylinder, a random bed of 20,000 particles of two sizes") {
        const auto col = geometry::Column::cylinder(0.1, 0.2);
        const fluid::Grid g(col, {22, 22, 44});  // 4.5 mm cells, 1.1 to 1.5 diameters
        const auto p = vf_test::random_bed(col, 20000, 1.5e-3, 2e-3, 0.15);
        check_conservation<Centre>(g, p);
        check_conservation<Divided>(g, p);
    }
}

TEST_CASE("a cut cell's void fraction is over its open volume") {
    const auto col = geometry::Column::cylinder(0.05, 0.05);
    const fluid::Grid g(col, {9, 9, 9});
    const auto& lat = g.cell_lattice();
    // A cut cell about half open, and a small particle at its open centroid, wholly inside it.
    int ic = -1, jc = -1;
    for (int j = 0; j < g.ny() && ic < 0; ++j)
        for (int i = 0; i < g.nx(); ++i)
            if (g.open_fraction(i, j) > 0.3 && g.open_fraction(i, j) < 0.7) {
                ic = i, jc = j;
                break;
            }
    REQUIRE(ic >= 0);
    const auto node = static_cast<std::size_t>(lat.node(ic, jc));
    const Index c = g.index(ic, jc, 4);
    const Vec3 x(lat.centroid_x[node], lat.centroid_y[node], g.cell_centre(c).z());
    const double r = 0.3e-3;
    particles::ParticleSet p;
    p.add(x, r, 2500.0, 0);
    for (int scheme = 0; scheme < 2; ++scheme) {
        std::vector<double> af;
        if (scheme == 0) {
            ParticleMapping<Divided> m(g);
            m.map_volume(p);
            REQUIRE(m.parts(0).size() == 1);
            REQUIRE(m.parts(0)[0].cell == c);
            af.assign(m.void_fraction().begin(), m.void_fraction().end());
        } else {
            ParticleMapping<Centre> m(g);
            m.map_volume(p);
            af.assign(m.void_fraction().begin(), m.void_fraction().end());
        }
        const double vp = sphere_volume(r);
        CHECK(af[static_cast<std::size_t>(c)] == Approx(1.0 - vp / (g.open_fraction(ic, jc) * g.cell_volume())).epsilon(1e-14));
        CHECK(af[static_cast<std::size_t>(c)] < 1.0 - 1.4 * vp / g.cell_volume());  // not over the whole cell
    }
}

TEST_CASE("af is bounded below by alpha_min, and the clamp is reported") {
    const fluid::Grid g(geometry::Column::box(0.03, 0.03, 0.03), {3, 3, 3});  // 10 mm cells
    particles::ParticleSet p;
    // 40 overlapping spheres of 2.5 mm in the centre cell: 40 * 65.4 mm^3 = 2.6 cm^3 > 1 cm^3 of cell.
    for (int n = 0; n < 40; ++n) p.add(Vec3(1e-4 * (n % 5), 1e-4 * (n % 3), 0.015), 2.5e-3, 2500.0, 0);
    MappingSettings s;
    REQUIRE(s.alpha_min == 0.2);
    ParticleMapping<Centre> m(g, {}, s);
    m.map_volume(p);
    const Index c = g.index(1, 1, 1);
    const double vp = p.total_volume(), vc = g.cell_volume();
    CHECK(m.void_fraction()[static_cast<std::size_t>(c)] == 0.2);
    CHECK(m.stats().clipped_cells == 1);
    CHECK(m.stats().clipped_volume == Approx(vp - 0.8 * vc).epsilon(1e-12));
    CHECK(m.stats().min_raw_void_fraction == Approx(1.0 - vp / vc));
    CHECK(sum(m.solid_volume()) == Approx(vp).epsilon(1e-14));  // Vs itself is not clipped
    m.map_volume(p);
    CHECK(m.stats().steps == 2);
    CHECK(m.stats().steps_with_clipping == 2);
    CHECK(m.stats().total_clipped_cells == 2);
    CHECK(m.stats().total_clipped_volume == Approx(2 * (vp - 0.8 * vc)));
    // Divided shares the load with the neighbours but the centre cell is still over-full.
    ParticleMapping<Divided> d(g, {}, {.alpha_min = 0.3});
    d.map_volume(p);
    CHECK(d.void_fraction()[static_cast<std::size_t>(c)] == 0.3);
    CHECK(d.stats().clipped_cells >= 1);
    double lost = 0.0;
    for (Index q = 0; q < g.size(); ++q) {
        const double vs = d.solid_volume()[static_cast<std::size_t>(q)];
        lost += std::max(0.0, vs - 0.7 * vc);
    }
    CHECK(d.stats().clipped_volume == Approx(lost).epsilon(1e-12));
    for (double af : d.void_fraction()) {
        CHECK(af >= 0.3);
        CHECK(af <= 1.0);
    }
}

TEST_CASE("K and the explicit source use the same weights as the volume") {
    const auto col = geometry::Column::cylinder(0.05, 0.05);
    const fluid::Grid g(col, {9, 9, 9});
    particles::ParticleSet p;
    const Vec3 x = g.cell_centre(4, 4, 4) + 0.5 * Vec3(g.dx(), g.dy(), g.dz());  // a corner: 8 cells
    p.add(x, 2e-3, 2500.0, 0, Vec3(1.0, 2.0, 3.0));
    const std::vector<double> beta = {1.0};
    ParticleMapping<Divided> m(g);
    m.map_volume(p);
    REQUIRE(m.parts(0).size() == 8);
    m.map_exchange(p, beta);
    CHECK(sum(m.exchange_coefficient_volume()) == Approx(1.0).epsilon(1e-15));
    const Vec3 s = sum(m.exchange_source_volume());
    CHECK(s.x() == Approx(1.0).epsilon(1e-15));
    CHECK(s.y() == Approx(2.0).epsilon(1e-15));
    CHECK(s.z() == Approx(3.0).epsilon(1e-15));
    const double vp = sphere_volume(2e-3);
    for (Index c = 0; c < g.size(); ++c) {
        const auto sc = static_cast<std::size_t>(c);
        CHECK(m.exchange_coefficient_volume()[sc] == Approx(m.solid_volume()[sc] / vp).margin(1e-15));
        if (m.solid_volume()[sc] > 0.0) CHECK((m.particle_velocity()[sc] - Vec3(1, 2, 3)).norm() < 1e-14);
    }
    // The fluid's sources: per unit open volume, so sum K V_open is again beta.
    double kv = 0.0;
    Vec3 sv = Vec3::Zero();
    for (Index c = 0; c < g.size(); ++c) {
        kv += m.exchange_coefficient()[static_cast<std::size_t>(c)] * g.open_volume(c);
        sv += m.exchange_source()[static_cast<std::size_t>(c)] * g.open_volume(c);
    }
    CHECK(kv == Approx(1.0).epsilon(1e-14));
    CHECK((sv - Vec3(1, 2, 3)).norm() < 1e-14);
}

TEST_CASE("mean particle velocity per cell is solid-volume weighted") {
    const fluid::Grid g(geometry::Column::box(0.03, 0.03, 0.03), {3, 3, 3});
    particles::ParticleSet p;
    p.add(Vec3(0.0, 0.0, 0.015), 1e-3, 2500.0, 0, Vec3(1.0, 0.0, 0.0));
    p.add(Vec3(0.002, 0.0, 0.015), 2e-3, 2500.0, 0, Vec3(0.0, 0.0, -1.0));
    ParticleMapping<Divided> m(g);
    m.map_volume(p);
    const Vec3 u = m.particle_velocity()[static_cast<std::size_t>(g.index(1, 1, 1))];
    CHECK(u.x() == Approx(1.0 / 9.0));
    CHECK(u.z() == Approx(-8.0 / 9.0));
    CHECK(m.particle_velocity()[0].norm() == 0.0);
    // The particle's own view of a field: the transpose of the mapping.
    std::vector<double> field(static_cast<std::size_t>(g.size()), 0.25), out(2);
    m.sample_at_particles<double>(field, out);
    CHECK(out[0] == Approx(0.25).epsilon(1e-15));
    CHECK(out[1] == Approx(0.25).epsilon(1e-15));
}

TEST_CASE("mapping is deterministic and independent of the thread count") {
    const auto col = geometry::Column::cylinder(0.06, 0.1);
    const fluid::Grid g(col, {16, 16, 28});
    const auto p = vf_test::random_bed(col, 6000, 1.5e-3, 2e-3, 0.06, 11);
    std::vector<double> beta(p.size());
    for (std::size_t i = 0; i < p.size(); ++i) beta[i] = 1e-3 * (1.0 + 0.37 * static_cast<double>(i % 7));
    auto run = [&](int threads) {
        ParticleMapping<Divided> m(g, {}, {}, {.threads = threads});
        REQUIRE(m.threads() == threads);
        m.map_volume(p);
        m.map_exchange(p, beta);
        return std::make_tuple(std::vector<double>(m.void_fraction().begin(), m.void_fraction().end()),
                               std::vector<double>(m.exchange_coefficient_volume().begin(),
                                                   m.exchange_coefficient_volume().end()),
                               std::vector<Vec3>(m.exchange_source_volume().begin(), m.exchange_source_volume().end()),
                               std::vector<Vec3>(m.particle_velocity().begin(), m.particle_velocity().end()),
                               std::vector<double>(m.exchange_coefficient().begin(), m.exchange_coefficient().end()),
                               m.stats().clipped_volume);
    };
    const auto a = run(1), b = run(2), c = run(3), d = run(2);
    CHECK(a == b);
    CHECK(a == c);
    CHECK(b == d);
}

TEST_CASE("bad input to the mapping gives clear errors") {
    const auto col = geometry::Column::cylinder(0.05, 0.05);
    const fluid::Grid g(col, {9, 9, 9});
    CHECK_THROWS_WITH(ParticleMapping<Divided>(g, {}, {.alpha_min = 0.0}), Catch::Contains("alpha_min"));
    CHECK_THROWS_WITH(ParticleMapping<Divided>(g, {}, {.alpha_min = 1.0}), Catch::Contains("alpha_min"));
    CHECK_THROWS_WITH(ParticleMapping<Divided>(g, {}, {.alpha_min = std::nan("")}), Catch::Contains("alpha_min"));
    particles::ParticleSet p;
    p.add(Vec3(0.0, 0.0, 0.01), 1e-3, 2500.0, 0);
    p.add(Vec3(0.0, 0.0, 0.02), 1e-3, 2500.0, 0);
    ParticleMapping<Divided> m(g);
    m.map_volume(p);
    const std::vector<double> one = {1.0}, bad = {1.0, -2.0}, nan = {std::nan(""), 1.0};
    CHECK_THROWS_WITH(m.map_exchange(p, one), Catch::Contains("1 drag coefficients"));
    CHECK_THROWS_WITH(m.map_exchange(p, bad), Catch::Contains("particle 1 = -2"));
    CHECK_THROWS_WITH(m.map_exchange(p, nan), Catch::Contains("particle 0"));
    CHECK_THROWS_WITH(m.exchange_coefficient(), Catch::Contains("before map_exchange"));
    CHECK_THROWS_WITH(ParticleMapping<Divided>(g, {}, {}, {.threads = -1}), Catch::Contains("threads = -1"));
    // A particle that left the column.
    p.position[1] = Vec3(0.0, 0.0, 0.2);
    CHECK_THROWS_AS(m.map_volume(p), run_error);
    CHECK_THROWS_WITH(m.map_volume(p), Catch::Contains("particle 1 (id 1)") && Catch::Contains("left the column"));
}

TEST_CASE("trilinear interpolation of cell-centred fields respects cut cells") {
    const auto col = geometry::Column::cylinder(0.05, 0.05);
    const fluid::Grid g(col, {10, 10, 10});
    const auto n = static_cast<std::size_t>(g.size());
    std::vector<double> lin(n);
    std::vector<Vec3> vec(n);
    const double nan = std::numeric_limits<double>::quiet_NaN();
    for (Index c = 0; c < g.size(); ++c) {
        const Vec3 x = g.cell_centre(c);
        const auto sc = static_cast<std::size_t>(c);
        lin[sc] = g.is_open(c) ? 1.0 + 2.0 * x.x() - 3.0 * x.y() + 5.0 * x.z() : nan;  // closed cells: poison
        vec[sc] = g.is_open(c) ? Vec3(x.x(), 2 * x.y(), 3 * x.z()) : Vec3(nan, nan, nan);
    }
    // Interior: a linear field is reproduced exactly.
    for (const Vec3& x : {Vec3(0.001, -0.002, 0.02), Vec3(0.0, 0.0, 0.0251), Vec3(0.007, 0.003, 0.031)}) {
        CHECK(interpolate_cell_field<double>(g, lin, x) == Approx(1.0 + 2.0 * x.x() - 3.0 * x.y() + 5.0 * x.z()));
        CHECK((interpolate_cell_field<Vec3>(g, vec, x) - Vec3(x.x(), 2 * x.y(), 3 * x.z())).norm() < 1e-14);
    }
    // Next to the wall: closed neighbours are not read (the poison does not show) and the value
    // stays within the range of the open neighbours.
    for (int s = 0; s < 64; ++s) {
        const double th = 2 * pi * (s + 0.5) / 64, rr = 0.0245;
        const Vec3 x(rr * std::cos(th), rr * std::sin(th), 0.02);
        const double v = interpolate_cell_field<double>(g, lin, x);
        CHECK(std::isfinite(v));
        CHECK(std::abs(v - (1.0 + 2.0 * x.x() - 3.0 * x.y() + 5.0 * x.z())) < 3.0 * g.dx() * 5.0);
    }
    // Outside the fluid: the nearest open cell's value.
    const Vec3 out(0.0249, 0.0249, 0.02);
    CHECK(std::isfinite(interpolate_cell_field<double>(g, lin, out)));
    // Batch form.
    const std::vector<Vec3> xs = {Vec3(0.001, -0.002, 0.02), Vec3(0.0, 0.0245, 0.02)};
    std::vector<double> res(2);
    interpolate_cell_field<double>(g, lin, xs, res);
    CHECK(res[0] == Approx(interpolate_cell_field<double>(g, lin, xs[0])));
    CHECK(std::isfinite(res[1]));
}

TEST_CASE("mapping speed: the reference study's bed (45k particles, 37x39x105 cells)", "[performance]") {
    const auto col = geometry::Column::cylinder(0.14, 0.45);
    const fluid::Grid g(col, {37, 39, 105});
    // 31,720 of 3 mm and 13,382 of 4 mm at random in the bottom 0.1 m (overlaps are harmless here).
    particles::ParticleSet p;
    {
        std::mt19937_64 rng(3);
        p.reserve(45102);
        while (p.size() < 45102) {
            const double r = p.size() < 13382 ? 2e-3 : 1.5e-3;
            const Vec3 x(vf_test::uniform(rng, -0.07, 0.07), vf_test::uniform(rng, -0.07, 0.07),
                         vf_test::uniform(rng, r, 0.1));
            if (col.contains(x, r)) p.add(x, r, 2230.0, 0);
        }
    }
    std::vector<double> beta(p.size(), 1e-3);
    auto time_it = [&](auto& m, const char* name) {
        using clock = std::chrono::steady_clock;
        m.map_volume(p);  // first call sizes the storage
        m.map_exchange(p, beta);
        // The machine is shared: report the best and the median of 21 runs.
        const int reps = 21;
        std::vector<double> tv, te;
        for (int r = 0; r < reps; ++r) {
            const auto t0 = clock::now();
            m.map_volume(p);
            const auto t1 = clock::now();
            m.map_exchange(p, beta);
            const auto t2 = clock::now();
            tv.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
            te.push_back(std::chrono::duration<double, std::milli>(t2 - t1).count());
        }
        std::sort(tv.begin(), tv.end());
        std::sort(te.begin(), te.end());
        std::printf("[void_fraction] %-8s %zu particles, %ld cells, %d threads: map_volume best %.2f ms (median "
                    "%.2f), map_exchange best %.2f ms (median %.2f); %.2f shares/particle\n",
                    name, p.size(), static_cast<long>(g.size()), m.threads(), tv.front(), tv[reps / 2],
                    te.front(), te[reps / 2], static_cast<double>(m.stats().entries) / static_cast<double>(p.size()));
        const double vp = vf_test::particle_volume(p);
        CHECK(std::abs(m.stats().mapped_volume - vp) <= 1e-12 * vp);
    };
    ParticleMapping<Centre> mc(g);
    ParticleMapping<Divided> md(g);
    time_it(mc, "centre");
    time_it(md, "divided");
}

TEST_CASE("cells a bed has left are reset on the next step, also when an exchange was skipped") {
    const auto col = geometry::Column::cylinder(0.05, 0.1);
    const fluid::Grid g(col, {9, 9, 18});
    auto low = vf_test::random_bed(col, 300, 1e-3, 1.5e-3, 0.03, 5);
    auto high = low;
    for (auto& x : high.position) x.z() += 0.06;  // the same bed 6 cm higher
    const std::vector<double> beta(low.size(), 2e-3);
    ParticleMapping<Divided> m(g);
    m.map_volume(low);
    m.map_exchange(low, beta);
    m.map_volume(high);  // no exchange this step
    m.map_volume(high);
    m.map_exchange(high, beta);
    ParticleMapping<Divided> fresh(g);
    fresh.map_volume(high);
    fresh.map_exchange(high, beta);
    CHECK(std::equal(m.void_fraction().begin(), m.void_fraction().end(), fresh.void_fraction().begin()));
    CHECK(std::equal(m.solid_volume().begin(), m.solid_volume().end(), fresh.solid_volume().begin()));
    CHECK(std::equal(m.exchange_coefficient_volume().begin(), m.exchange_coefficient_volume().end(),
                     fresh.exchange_coefficient_volume().begin()));
    CHECK(std::equal(m.exchange_source_volume().begin(), m.exchange_source_volume().end(),
                     fresh.exchange_source_volume().begin()));
    CHECK(std::equal(m.particle_velocity().begin(), m.particle_velocity().end(), fresh.particle_velocity().begin()));
    CHECK(sum(m.exchange_coefficient_volume()) == Approx(2e-3 * static_cast<double>(low.size())).epsilon(1e-14));
    // The mapping owns its grid: it survives a move of its owner.
    ParticleMapping<Divided> moved = std::move(fresh);
    moved.map_volume(low);
    CHECK(sum(moved.solid_volume()) == Approx(vf_test::particle_volume(low)).epsilon(1e-13));
}
