#include <catch2/catch.hpp>
#include <grainflow/concepts/fluid_solver.hpp>
#include <grainflow/concepts/linear_solver.hpp>
#include <grainflow/fluid/linear_solver/eigen_cg.hpp>
#include <grainflow/fluid/vans_piso.hpp>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <span>
#include <type_traits>
#include <vector>

using namespace grainflow;

static_assert(concepts::LinearSolver<fluid::solvers::Multigrid>);
static_assert(concepts::LinearSolver<fluid::solvers::EigenCG>);
static_assert(!concepts::LinearSolver<int>);
static_assert(concepts::FluidSolver<fluid::VansPiso<fluid::solvers::Multigrid>>);
static_assert(concepts::FluidSolver<fluid::VansPiso<fluid::solvers::EigenCG>>);
static_assert(!concepts::FluidSolver<fluid::Grid>);

namespace {
// The smallest fluid solver the coupling accepts: every call CfdDem makes, and no more. Each
// variant below lacks one of them and must be refused, so the concept names all of them.
template <bool Sources, bool Stats, bool Cells>
struct StubFluid {
    fluid::Grid g{geometry::Column::box(0.01, 0.01, 0.01), {3, 3, 3}};
    fluid::FluidFields f;
    fluid::StepStats s;
    fluid::FluidProperties props;
    const fluid::Grid& grid() const { return g; }
    const fluid::FluidProperties& fluid() const { return props; }
    ExecutionContext execution() const { return {1}; }
    void set_void_fraction_baseline(std::span<const double>) {}
    const fluid::StepStats& step(double, const fluid::CouplingSources&) requires Sources { return s; }
    const fluid::StepStats& step(double) requires(!Sources) { return s; }  // sources written into its fields
    const fluid::StepStats& last_stats() const requires Stats { return s; }
    const fluid::FluidFields& fields() const { return f; }
    void cell_velocities(std::vector<Vec3>&) const requires Cells {}
    void cell_pressure_gradients(std::vector<Vec3>&) const requires Cells {}
    Vec3 velocity_at(const Vec3&) const { return Vec3::Zero(); }
    Vec3 pressure_gradient_at(const Vec3&) const { return Vec3::Zero(); }
    template <class V>
    void visit_state(V&&) {}
    void after_restore() {}
};
}  // namespace
static_assert(concepts::FluidSolver<StubFluid<true, true, true>>);
static_assert(!concepts::FluidSolver<StubFluid<false, true, true>>);  // no step that takes the coupling sources
static_assert(!concepts::FluidSolver<StubFluid<true, false, true>>);  // no Courant number for the sub-steps
static_assert(!concepts::FluidSolver<StubFluid<true, true, false>>);  // no cell fields for the particles
// A coupled model takes its solver by value: the solver moves (and, with the multigrid, copies).
static_assert(std::is_nothrow_move_constructible_v<fluid::VansPiso<>>);
static_assert(std::is_copy_constructible_v<fluid::VansPiso<>>);
static_assert(std::is_move_constructible_v<fluid::VansPiso<fluid::solvers::EigenCG>>);
static_assert(!std::is_copy_constructible_v<fluid::VansPiso<fluid::solvers::EigenCG>>);

TEST_CASE("cut cells: the open volume of the cylinder grid is pi D^2/4 H, box grids are all open") {
    auto col = geometry::Column::cylinder(0.14, 0.45);
    fluid::Grid g(col, {37, 39, 105});
    const double exact = pi * 0.14 * 0.14 / 4 * 0.45;
    INFO("open volume " << g.total_open_volume() << " vs " << exact << ", relative error "
                        << g.total_open_volume() / exact - 1);
    // Exact cut areas (slivers below 1e-9 of a cell closed): achieved -7e-10 relative on the medium
    // grid; the requirement is 1 %.
    CHECK(g.total_open_volume() == Approx(exact).epsilon(1e-6));
    fluid::Grid coarse(col, {5, 5, 3});
    CHECK(coarse.total_open_volume() == Approx(pi * 0.14 * 0.14 / 4 * 0.45).epsilon(1e-6));
    // every face fraction in [0, 1], closed next to a closed cell
    for (int j = 0; j < 39; ++j)
        for (int i = 1; i < 37; ++i) {
            const double f = g.face_fraction(0, i, j);
            CHECK((f >= 0.0 && f <= 1.0));
            if (g.open_fraction(i - 1, j) == 0.0 || g.open_fraction(i, j) == 0.0) CHECK(f == 0.0);
        }
    auto box = geometry::Column::box(0.02, 0.005, 0.05);
    fluid::Grid b(box, {20, 5, 50});
    CHECK(b.open_cell_count() == b.size());
    CHECK(b.total_open_volume() == Approx(0.02 * 0.005 * 0.05).epsilon(1e-12));
    // index round trip and point location
    const Index c = g.index(3, 7, 11);
    CHECK(g.ijk(c) == std::array<int, 3>{3, 7, 11});
    CHECK(g.linear_cell_of(g.cell_centre(c)) == c);
}

TEST_CASE("laminar flow in a square duct matches the series solution") {
    const double a = 0.1, h = 0.3, us = 0.01, mu = 1.0, rho = 1000.0;  // Re = 1
    auto col = geometry::Column::box(a, a, h);
    fluid::VansPiso<> s(fluid::Grid(col, {24, 24, 24}), {.density = rho, .viscosity = mu}, {.inlet_velocity = us});
    s.set_plug_flow();
    for (int n = 0; n < 100; ++n) s.step(0.05);
    // Series for the duct |x|, |y| < b = a/2 (White, Viscous Fluid Flow, eq. 3-48):
    //   Q = 4 b^4 G / (3 mu) [1 - 192/pi^5 sum_odd tanh(i pi / 2) / i^5]
    //   w(0, 0) = 16 b^2 G / (mu pi^3) sum_odd (-1)^((i-1)/2) (1 - 1/cosh(i pi / 2)) / i^3
    const double b = 0.5 * a;
    double sq = 0.0, sc = 0.0;
    for (int i = 1; i < 200; i += 2) {
        sq += std::tanh(i * pi / 2) / std::pow(i, 5);
        sc += (((i - 1) / 2) % 2 ? -1.0 : 1.0) * (1.0 - 1.0 / std::cosh(i * pi / 2)) / std::pow(i, 3);
    }
    const double q_per_g = 4 * std::pow(b, 4) / (3 * mu) * (1 - 192 / std::pow(pi, 5) * sq);
    const double g_expect = us * a * a / q_per_g;
    const double wc_expect = 16 * b * b * g_expect / (mu * std::pow(pi, 3)) * sc;
    const double z1 = 0.1, z2 = 0.25;
    const double grad = (s.mean_pressure_at(z1) - s.mean_pressure_at(z2)) / (z2 - z1);
    INFO("dp/dz " << grad << " series " << g_expect << " (= " << g_expect * a * a / (mu * us)
                  << " mu U / a^2); centreline " << s.velocity_at({0, 0, 0.2}).z() << " series " << wc_expect);
    CHECK(grad == Approx(g_expect).epsilon(0.01));
    CHECK(s.velocity_at({0, 0, 0.2}).z() == Approx(wc_expect).epsilon(0.01));
    CHECK(s.last_stats().outlet_flux == Approx(us * a * a).epsilon(1e-8));
}

TEST_CASE("mass is conserved cell by cell when af varies in space and in time") {
    auto col = geometry::Column::cylinder(0.06, 0.12);
    fluid::Grid g(col, {16, 16, 24});
    const double us = 0.02, dt = 2e-3;
    fluid::VansPiso<> s(g, {.density = 1000.0, .viscosity = 1e-3}, {.inlet_velocity = us});
    auto& f = s.fields();
    auto af_at = [&](const Vec3& x, double t) {
        return 0.65 + 0.2 * std::sin(2 * pi * x.z() / 0.12 + 40.0 * t) * std::cos(pi * x.x() / 0.06) +
               0.1 * std::sin(pi * x.y() / 0.06) + 0.01 * std::sin(10.0 * t);
    };
    for (Index c = 0; c < g.size(); ++c) {
        f.void_fraction[c] = af_at(g.cell_centre(c), 0.0);
        f.exchange_coefficient[c] = 5e4 * (1 - f.void_fraction[c]);
    }
    s.mark_void_fraction_baseline();
    s.set_plug_flow();
    SECTION("af fixed in time: inlet flux equals outlet flux") {
        for (int n = 0; n < 20; ++n) {
            const auto& st = s.step(dt);
            CHECK(st.max_divergence <= s.settings().pressure_tolerance);
            CHECK(std::abs(st.inlet_flux - st.outlet_flux) <= 1e-8 * st.inlet_flux);
        }
    }
    SECTION("af changing every step: inlet - outlet = sum V d af/dt, every cell balanced") {
        std::vector<double> prev;
        double worst = 0.0;
        for (int n = 0; n < 20; ++n) {
            prev = f.void_fraction;
            for (Index c = 0; c < g.size(); ++c) f.void_fraction[c] = af_at(g.cell_centre(c), (n + 1) * dt);
            const auto& st = s.step(dt);
            // Independent recount of every cell's balance from the public fluxes.
            double maxdiv = 0.0, store = 0.0;
            for (Index c = 0; c < g.size(); ++c) {
                if (!g.is_open(c)) continue;
                const auto [i, j, k] = g.ijk(c);
                const double st_c = g.open_volume(c) * (f.void_fraction[c] - prev[c]) / dt;
                const double div = f.flux_x[g.face_index(0, i + 1, j, k)] - f.flux_x[g.face_index(0, i, j, k)] +
                                   f.flux_y[g.face_index(1, i, j + 1, k)] - f.flux_y[g.face_index(1, i, j, k)] +
                                   f.flux_z[g.face_index(2, i, j, k + 1)] - f.flux_z[g.face_index(2, i, j, k)];
                maxdiv = std::max(maxdiv, std::abs(div + st_c));
                store += st_c;
            }
            maxdiv /= st.reference_velocity * g.dx() * g.dy();
            worst = std::max(worst, maxdiv);
            CHECK(maxdiv <= s.settings().pressure_tolerance);
            CHECK(st.max_divergence == Approx(maxdiv).margin(1e-12));
            CHECK(std::abs(st.storage_rate) > 1e-3 * st.inlet_flux);  // the storage term is really exercised
            const double global = std::abs(st.inlet_flux - st.outlet_flux - store) / st.inlet_flux;
            INFO("global imbalance " << global << " storage " << store / st.inlet_flux << " of the inlet flux");
            CHECK(global <= 1e-8);
        }
        INFO("worst cell imbalance " << worst);
        CHECK(worst > 0.0);
    }
}

TEST_CASE("a porous zone with prescribed af and K gives the Darcy-type pressure drop K Us L / af^2") {
    // Steady, no particles (v_p = 0): af u = Us in every layer, and -af dp/dz = K u, so
    //   -dp/dz = K Us / af^2  and  dp = integral of K(z) Us / af(z)^2 dz over the zone.
    const double d = 0.05, h = 0.3, us = 0.01;
    auto col = geometry::Column::cylinder(d, h);
    fluid::Grid g(col, {12, 12, 60});
    const double dz = g.dz();
    SECTION("uniform af, sharp K zone") {
        fluid::VansPiso<> s(g, {.density = 1000.0, .viscosity = 1e-3}, {.inlet_velocity = us});
        const double af = 0.6, k0 = 2e5;
        const int k1 = 20, k2 = 40;  // zone layers [k1, k2): L = 0.1 m
        for (Index c = 0; c < g.size(); ++c) {
            s.fields().void_fraction[c] = af;
            const int k = g.ijk(c)[2];
            s.fields().exchange_coefficient[c] = (k >= k1 && k < k2) ? k0 : 0.0;
        }
        s.set_plug_flow();
        for (int n = 0; n < 40; ++n) s.step(2e-3);
        const double dp = s.layer_mean_pressure(k1 - 1) - s.layer_mean_pressure(k2);
        const double expect = k0 * us * (k2 - k1) * dz / (af * af);
        INFO("dp " << dp << " Pa, analytic " << expect << " Pa");
        CHECK(dp == Approx(expect).epsilon(0.01));
        // The point queries the coupling uses: grad p inside the zone, also next to the wall (where
        // the trilinear stencil reaches closed faces), and the interstitial velocity Us / af.
        const double gz = -k0 * us / (af * af);
        for (const Vec3& x : {Vec3{0.0, 0.0, 0.15}, Vec3{0.9 * 0.025, 0.0, 0.13}, Vec3{0.0, -0.92 * 0.025, 0.17}}) {
            INFO("x = " << x.transpose() << " grad p " << s.pressure_gradient_at(x).transpose());
            CHECK(s.pressure_gradient_at(x).z() == Approx(gz).epsilon(0.01));
            CHECK(std::abs(s.pressure_gradient_at(x).x()) < 1e-3 * std::abs(gz));
        }
        CHECK(s.velocity_at({0.0, 0.0, 0.15}).z() == Approx(us / af).epsilon(0.01));
    }
    SECTION("af and K varying smoothly through the zone") {
        fluid::VansPiso<> s(g, {.density = 1000.0, .viscosity = 1e-3}, {.inlet_velocity = us});
        // af = 1 - 0.55 * bump(z), K = 3e5 * bump(z), bump a raised-cosine hump on [0.08, 0.22] m.
        auto bump = [](double z) {
            const double a = 0.08, b = 0.22;
            return (z <= a || z >= b) ? 0.0 : 0.5 * (1 - std::cos(2 * pi * (z - a) / (b - a)));
        };
        for (Index c = 0; c < g.size(); ++c) {
            const double z = g.cell_centre(c).z();
            s.fields().void_fraction[c] = 1.0 - 0.55 * bump(z);
            s.fields().exchange_coefficient[c] = 3e5 * bump(z);
        }
        s.set_plug_flow();
        for (int n = 0; n < 40; ++n) s.step(2e-3);
        double expect = 0.0;
        const int m = 20000;
        for (int q = 0; q < m; ++q) {
            const double z = 0.05 + (q + 0.5) * 0.2 / m;
            const double af = 1.0 - 0.55 * bump(z);
            expect += 3e5 * bump(z) * us / (af * af) * 0.2 / m;
        }
        const double dp = s.mean_pressure_at(0.05) - s.mean_pressure_at(0.25);
        INFO("dp " << dp << " Pa, analytic " << expect << " Pa");
        CHECK(dp == Approx(expect).epsilon(0.01));
    }
}

TEST_CASE("bad fluid input gets a clear error") {
    auto col = geometry::Column::cylinder(0.14, 0.45);
    CHECK_THROWS_WITH(fluid::Grid(col, {2, 10, 10}), Catch::Contains("cells in x = 2") && Catch::Contains("[3,"));
    CHECK_THROWS_WITH(fluid::Grid(col, {10, 10, 0}), Catch::Contains("cells in z = 0"));
    CHECK_THROWS_WITH(fluid::Grid::with_cell_size(col, -1.0), Catch::Contains("fluid cell size = -1"));
    fluid::Grid g(col, {6, 6, 6});
    CHECK_THROWS_WITH(fluid::VansPiso<>(g, {.density = 1000.0, .viscosity = 0.0}),
                      Catch::Contains("fluid viscosity = 0") && Catch::Contains("> 0"));
    CHECK_THROWS_WITH(fluid::VansPiso<>(g, {.density = -1.0, .viscosity = 1e-3}),
                      Catch::Contains("fluid density = -1"));
    CHECK_THROWS_AS(fluid::VansPiso<>(g, {}, {.correctors = 0}), error);
    CHECK_THROWS_WITH(fluid::VansPiso<>(g, {}, {.pressure_tolerance = 0.0}), Catch::Contains("pressure tolerance = 0"));
    fluid::VansPiso<> s(g, {}, {.inlet_velocity = 0.01});
    CHECK_THROWS_WITH(s.step(0.0), Catch::Contains("fluid time step = 0"));
    const Index c = g.index(3, 3, 2);
    s.fields().void_fraction[c] = 1.5;
    CHECK_THROWS_WITH(s.step(1e-3), Catch::Contains("void_fraction at cell (3, 3, 2) = 1.5") &&
                                        Catch::Contains("(0, 1]"));
    s.fields().void_fraction[c] = 0.0;
    CHECK_THROWS_WITH(s.step(1e-3), Catch::Contains("void_fraction at cell (3, 3, 2) = 0"));
    s.fields().void_fraction[c] = 0.5;
    s.fields().exchange_coefficient[c] = -1.0;
    CHECK_THROWS_WITH(s.step(1e-3), Catch::Contains("exchange coefficient K at cell (3, 3, 2) = -1"));
    s.fields().exchange_coefficient[c] = 0.0;
    // A Courant number above 1 stops the run unless the limit is lifted.
    fluid::VansPiso<> fast(g, {}, {.inlet_velocity = 1.0});
    fast.set_plug_flow();
    CHECK_THROWS_AS(fast.step(0.1), run_error);
}

TEST_CASE("a moved or copied solver steps bit for bit as one built in place; the coupling sources give the bits "
          "of the field writes they replace") {
    auto col = geometry::Column::cylinder(0.06, 0.12);
    const fluid::Grid g(col, {32, 32, 32});  // above the solver's 30,000 cells for its OpenMP loops
    const auto nc = static_cast<std::size_t>(g.size());
    const double us = 0.02, dt = 2e-3;
    // Sources that change every step, as a bed's do: af, its rate, K and S.
    std::vector<double> af(nc), rate(nc), k(nc);
    std::vector<Vec3> src(nc);
    auto sources_at = [&](double t) {
        for (std::size_t c = 0; c < nc; ++c) {
            const Vec3 x = g.cell_centre(static_cast<Index>(c));
            const double phase = 2 * pi * x.z() / 0.12 + 40.0 * t, lateral = std::cos(pi * x.x() / 0.06);
            af[c] = 0.65 + 0.2 * std::sin(phase) * lateral + 0.1 * std::sin(pi * x.y() / 0.06);
            rate[c] = 0.2 * 40.0 * std::cos(phase) * lateral;
            k[c] = 5e4 * (1 - af[c]);
            src[c] = k[c] * Vec3(0.0, 0.001, 0.01 * std::sin(50.0 * t));
        }
        return fluid::CouplingSources{af, rate, k, src, us};
    };
    const fluid::FluidProperties water{.density = 1000.0, .viscosity = 1e-3};
    const fluid::PisoSettings piso{.execution = {2}};
    auto start = [&](fluid::VansPiso<>& s) {
        s.set_void_fraction_baseline(sources_at(0.0).void_fraction);
        s.set_inlet_velocity(us);
        s.set_plug_flow();
    };
    auto same = [](const auto& a, const auto& b) {
        return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(a[0])) == 0;
    };
    auto same_state = [&](const fluid::VansPiso<>& a, const fluid::VansPiso<>& b) {
        const auto &fa = a.fields(), &fb = b.fields();
        return same(fa.u, fb.u) && same(fa.v, fb.v) && same(fa.w, fb.w) && same(fa.pressure, fb.pressure) &&
               same(fa.flux_z, fb.flux_z) && same(fa.void_fraction_old, fb.void_fraction_old) &&
               same(fa.exchange_source, fb.exchange_source) &&
               a.last_stats().pressure_iterations == b.last_stats().pressure_iterations &&
               a.last_stats().max_divergence == b.last_stats().max_divergence;
    };

    fluid::VansPiso<> in_place(g, water, piso);
    start(in_place);
    REQUIRE(in_place.execution().threads == 2);
    fluid::VansPiso<> early(g, water, piso);
    start(early);
    fluid::VansPiso<> moved(std::move(early));  // moved after construction
    fluid::VansPiso<> copied(in_place);         // a copy of the solver before its first step
    fluid::VansPiso<> late(g, water, piso);     // stepped, then moved mid-run by assignment
    start(late);
    fluid::VansPiso<> assigned(fluid::Grid(col, {8, 8, 8}), water, piso);
    // The field writes the sources replace: af, K and S into the fields, af_old = af - dt * rate.
    fluid::VansPiso<> by_fields(g, water, piso);
    start(by_fields);
    for (int n = 0; n < 6; ++n) {
        const auto s = sources_at((n + 1) * dt);
        in_place.step(dt, s);
        moved.step(dt, s);
        copied.step(dt, s);
        if (n < 2) late.step(dt, s);
        if (n == 2) assigned = std::move(late);
        if (n >= 2) assigned.step(dt, s);
        auto& f = by_fields.fields();
        std::copy(af.begin(), af.end(), f.void_fraction.begin());
        std::copy(k.begin(), k.end(), f.exchange_coefficient.begin());
        std::copy(src.begin(), src.end(), f.exchange_source.begin());
        for (std::size_t c = 0; c < nc; ++c) f.void_fraction_old[c] = f.void_fraction[c] - dt * rate[c];
        by_fields.step(dt);
    }
    CHECK(in_place.last_stats().pressure_iterations > 0);
    CHECK(in_place.last_stats().max_divergence <= piso.pressure_tolerance);
    CHECK(same_state(in_place, moved));
    CHECK(same_state(in_place, copied));
    CHECK(same_state(in_place, assigned));
    CHECK(same_state(in_place, by_fields));
    CHECK(same(in_place.fields().void_fraction, af));
    CHECK(same(in_place.fields().exchange_coefficient, k));
    CHECK(assigned.grid().size() == g.size());
}

TEST_CASE("coupling sources of the wrong size are refused with the sizes named") {
    const fluid::Grid g(geometry::Column::box(0.01, 0.01, 0.02), {4, 4, 8});
    fluid::VansPiso<> s(g, {}, {});
    const auto n = static_cast<std::size_t>(g.size());
    const std::vector<double> af(n, 0.6), rate(n, 0.0), k(n, 1.0), short_k(n - 1, 1.0);
    const std::vector<Vec3> src(n, Vec3::Zero());
    CHECK_THROWS_WITH(s.step(1e-3, {af, rate, short_k, src, 0.01}),
                      Catch::Contains("exchange coefficient K has 127 values for a fluid grid of 128 cells"));
    CHECK_THROWS_WITH(s.set_void_fraction_baseline(short_k), Catch::Contains("127 values"));
    CHECK_THROWS_WITH(s.step(0.0, {af, rate, k, src, 0.01}), Catch::Contains("fluid time step = 0"));
    CHECK_THROWS_WITH(fluid::VansPiso<>(g, {}, {.execution = {-2}}), Catch::Contains("threads = -2"));
    s.step(1e-3, {af, rate, k, src, 0.01});
    CHECK(s.inlet_velocity() == 0.01);
    CHECK(s.last_stats().inlet_flux == Approx(0.01 * g.open_cross_section()).epsilon(1e-12));
}
