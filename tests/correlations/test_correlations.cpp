#include <catch2/catch.hpp>
#include <grainflow/correlations/dimensionless_groups.hpp>
#include <grainflow/correlations/fluidization.hpp>
#include <grainflow/correlations/sauter.hpp>
#include <grainflow/correlations/terminal_velocity.hpp>
#include <grainflow/coupling/drag/di_felice.hpp>
#include <grainflow/coupling/drag/ergun_wen_yu.hpp>
#include <grainflow/media.hpp>
#include <array>
#include <cmath>

using namespace grainflow;
using namespace grainflow::correlations;

namespace {
constexpr double rho_p = 2230.0, d_small = 3e-3, d_large = 4e-3;
}

TEST_CASE("media presets are the study's and custom media are validated") {
    CHECK(media::water().density == 1000.0);
    CHECK(media::water().viscosity == 1e-3);
    CHECK(media::air().density == 1.2);
    CHECK(media::air().viscosity == 1.9e-5);
    CHECK(media::custom(850.0, 0.02, "oil").kinematic_viscosity() == Approx(0.02 / 850.0));
    CHECK_THROWS_WITH(media::custom(-1.0, 1e-3), Catch::Contains("fluid density = -1") && Catch::Contains("kg/m^3"));
    CHECK_THROWS_WITH(media::custom(1000.0, 0.0), Catch::Contains("fluid viscosity = 0") && Catch::Contains("Pa s"));
    CHECK_THROWS_WITH(media::custom(1.0e6, 1e-3), Catch::Contains("fluid density = 1000000"));
}

TEST_CASE("Wen-Yu minimum fluidization with the small diameter matches the study (water)") {
    const auto w = media::water();
    const double ar = archimedes(w, d_small, rho_p);
    CHECK(ar == Approx(9.81 * 27e-9 * 1000.0 * 1230.0 / 1e-6).epsilon(1e-12));  // 3.258e5
    const double re = wen_yu_reynolds_mf(ar);
    CHECK(re == Approx(86.0).margin(0.5));  // paper: "approximately 86"
    CHECK(re == Approx(std::sqrt(33.7 * 33.7 + 0.0408 * ar) - 33.7).epsilon(1e-14));
    const double umf = wen_yu_umf(w, d_small, rho_p);
    CHECK(umf == Approx(0.0288).epsilon(2e-3));  // physics.md 0.0288 m/s (paper text 0.029)
    CHECK(umf == Approx(w.viscosity * re / (w.density * d_small)).epsilon(1e-14));
}

TEST_CASE("Wen-Yu minimum fluidization with the small diameter matches the study (air)") {
    const auto a = media::air();
    const double re = wen_yu_reynolds_mf(archimedes(a, d_small, rho_p));
    CHECK(re == Approx(251.0).margin(1.0));  // paper: "approximately 251"
    CHECK(wen_yu_umf(a, d_small, rho_p) == Approx(1.325).epsilon(1e-3));  // paper 1.325 m/s (we get 1.3256)
    CHECK_THROWS_WITH(wen_yu_umf(a, -3e-3, rho_p), Catch::Contains("particle diameter = -0.003"));
    CHECK_THROWS_WITH(wen_yu_umf(media::water(), 3e-3, 900.0), Catch::Contains("Archimedes number"));
}

TEST_CASE("Sauter mean diameter of the study's mixture is 3.4 mm by mass and by counts") {
    const std::array<double, 2> d{d_small, d_large};
    const std::array<double, 2> mass{1.0, 1.0};
    const double by_mass = sauter_mean_diameter_by_mass(d, mass);
    CHECK(by_mass == Approx(24.0 / 7.0 * 1e-3).epsilon(1e-14));  // 1 / (0.5/3 + 0.5/4) mm
    CHECK(by_mass == Approx(3.4e-3).margin(0.05e-3));            // paper: 3.4 mm (2 digits)
    const std::array<double, 2> counts{31720.0, 13382.0};  // the study's particle counts
    CHECK(sauter_mean_diameter_by_counts(d, counts) == Approx(by_mass).epsilon(2e-4));
    // Counts of equal masses 1 kg each reproduce the mass form exactly.
    const std::array<double, 2> exact{1.0 / (rho_p * M_PI / 6 * 27e-9), 1.0 / (rho_p * M_PI / 6 * 64e-9)};
    CHECK(sauter_mean_diameter_by_counts(d, exact) == Approx(by_mass).epsilon(1e-13));
    // From particles.
    particles::ParticleSet p;
    p.add({0, 0, 0}, 1.5e-3, rho_p, 0);
    p.add({0, 0, 1}, 2.0e-3, rho_p, 1);
    CHECK(sauter_mean_diameter(p) == Approx((27.0 + 64.0) / (9.0 + 16.0) * 1e-3).epsilon(1e-14));
    const std::array<double, 1> one{1.0};
    CHECK_THROWS_WITH(sauter_mean_diameter_by_mass(d, one), Catch::Contains("2 diameters and 1 masses"));
}

TEST_CASE("bed weight per area of the study's bed: 0.703 kPa in water, 1.273 kPa in air") {
    const auto column = geometry::Column::cylinder(0.14, 0.45);
    const double area = column.cross_section_area();
    const double water = bed_weight_per_area(media::water(), rho_p, 2.0, area);
    const double air = bed_weight_per_area(media::air(), rho_p, 2.0, area);
    CHECK(water == Approx(703.0).epsilon(1e-3));
    CHECK(air == Approx(1273.0).epsilon(1e-3));  // we get 1273.9 (the paper truncates)
    CHECK(water == Approx((rho_p - 1000.0) * 9.81 * (2.0 / rho_p) / (M_PI * 0.07 * 0.07)).epsilon(1e-14));
    // Equivalent form (rho_p - rho_f)(1 - af) g H with the settled bed: H = V_s / (A (1 - af)).
    const double h = 0.093, holdup = (2.0 / rho_p) / (area * h);
    CHECK(fluidized_pressure_gradient(media::water(), rho_p, 1.0 - holdup) * h == Approx(water).epsilon(1e-12));
    // The study's settled bed: solid holdup 0.626 at H 0.093 m.
    CHECK(holdup == Approx(0.626).epsilon(0.01));
    // From particles: each contributes (m - rho_f V) g / A.
    particles::ParticleSet p;
    p.add({0, 0, 0.01}, 1.5e-3, rho_p, 0);
    p.add({0, 0, 0.02}, 2.0e-3, rho_p, 1);
    CHECK(bed_weight_per_area(media::water(), p, column) ==
          Approx(bed_weight_per_area(media::water(), rho_p, p.total_mass(), area)).epsilon(1e-13));
}

TEST_CASE("Ergun pressure gradient and the Ergun = weight minimum fluidization velocity") {
    const auto w = media::water();
    const double af = 0.374, d32 = 3.4e-3, us = 0.02;
    const double ref = 150 * std::pow(1 - af, 2) * 1e-3 * us / (std::pow(af, 3) * d32 * d32) +
                       1.75 * (1 - af) * 1000.0 * us * us / (std::pow(af, 3) * d32);
    CHECK(ergun_pressure_gradient(w, us, af, d32) == Approx(ref).epsilon(1e-14));
    for (auto fluid : {media::water(), media::air()}) {
        const double u = ergun_umf(fluid, d32, rho_p, af);
        CHECK(ergun_pressure_gradient(fluid, u, af, d32) ==
              Approx(fluidized_pressure_gradient(fluid, rho_p, af)).epsilon(1e-12));
    }
    CHECK_THROWS_WITH(ergun_pressure_gradient(w, us, 1.2, d32), Catch::Contains("fluid fraction af = 1.2"));
}

TEST_CASE("table of dimensionless groups with d32 = 3.4 mm reproduces the study's table") {
    // The study's table uses d32 = 3.4 mm (rounded) and Us = 0.5 to 3 Umf (Wen-Yu, small diameter).
    const double d32 = 3.4e-3;
    {
        const double umf = wen_yu_umf(media::water(), d_small, rho_p);
        const auto t = dimensionless_groups(media::water(), rho_p, d32, 0.5 * umf, 3.0 * umf);
        CHECK(t.density_ratio == Approx(2.23).epsilon(1e-12));
        CHECK(t.archimedes == Approx(4.74e5).epsilon(2e-3));
        CHECK(t.reynolds_min == Approx(49.0).margin(0.5));
        CHECK(t.reynolds_max == Approx(294.0).margin(0.5));
        CHECK_THAT(t.describe(), Catch::Contains("Re_s = 49-294"));
    }
    {
        const double umf = wen_yu_umf(media::air(), d_small, rho_p);
        const auto t = dimensionless_groups(media::air(), rho_p, d32, 0.5 * umf, 3.0 * umf);
        CHECK(t.density_ratio == Approx(1858.3).epsilon(1e-4));
        CHECK(t.archimedes == Approx(2.86e6).epsilon(2e-3));
        CHECK(t.reynolds_min == Approx(142.0).margin(0.5));
        CHECK(t.reynolds_max == Approx(854.0).margin(0.5));
    }
}

namespace {
// Independent bisection on the force balance with the Di Felice formula written out (af = 1).
double di_felice_terminal_ref(const media::Fluid& f, double d, double rp) {
    const double weight = (rp - f.density) * M_PI * d * d * d / 6.0 * 9.81;
    auto drag = [&](double v) {
        const double re = f.density * d * v / f.viscosity;
        const double cd = std::pow(0.63 + 4.8 / std::sqrt(re), 2);
        return M_PI / 8.0 * cd * f.density * d * d * v * v;
    };
    double lo = 1e-9, hi = 100.0;
    for (int i = 0; i < 200; ++i) {
        const double mid = 0.5 * (lo + hi);
        (drag(mid) > weight ? hi : lo) = mid;
    }
    return 0.5 * (lo + hi);
}
}  // namespace

TEST_CASE("terminal velocity balances drag and buoyant weight for each closure") {
    const coupling::drag::DiFelice df;
    const coupling::drag::ErgunWenYu ewy;
    for (auto fluid : {media::water(), media::air()}) {
        for (double d : {d_small, d_large}) {
            const double v = terminal_velocity(df, fluid, d, rho_p);
            INFO(fluid.name << " d = " << d << " v_t = " << v);
            CHECK(v == Approx(di_felice_terminal_ref(fluid, d, rho_p)).epsilon(1e-9));
            const double weight = (rho_p - fluid.density) * M_PI * d * d * d / 6.0 * 9.81;
            CHECK(df.beta(fluid, d, 1.0, v) * v == Approx(weight).epsilon(1e-10));
            const double v2 = terminal_velocity(ewy, fluid, d, rho_p);
            CHECK(ewy.beta(fluid, d, 1.0, v2) * v2 == Approx(weight).epsilon(1e-10));
            // Both are single-sphere laws at af = 1; near Re ~ 800 Di Felice's Cd (0.64) exceeds
            // Schiller-Naumann's (0.47), so they agree only to within ~20 %.
            CHECK(v2 == Approx(v).epsilon(0.25));
        }
    }
    // Known magnitudes: a 3 mm glass bead settles at ~0.3 m/s in water and ~12 m/s in air.
    CHECK(terminal_velocity(df, media::water(), d_small, rho_p) == Approx(0.30).epsilon(0.15));
    CHECK(terminal_velocity(df, media::air(), d_small, rho_p) == Approx(12.0).epsilon(0.2));
    // Stokes limit: a 10 um bead in water under Schiller-Naumann (Cd -> 24/Re) settles at the
    // Stokes speed (rho_p - rho_f) g d^2 / (18 mu).
    const double ds = 10e-6, stokes = 1230.0 * 9.81 * ds * ds / (18.0 * 1e-3);
    CHECK(terminal_velocity(ewy, media::water(), ds, rho_p) == Approx(stokes).epsilon(2e-3));
    // Hindered settling: in a suspension (af < 1) the particle settles slower.
    CHECK(terminal_velocity(df, media::water(), d_small, rho_p, 0.6) < terminal_velocity(df, media::water(), d_small, rho_p));
    CHECK_THROWS_WITH(terminal_velocity(df, media::water(), d_small, 900.0), Catch::Contains("must exceed the fluid density"));
}

TEST_CASE("Brent root finder converges on a hard bracket") {
    int calls = 0;
    auto f = [&](double x) {
        ++calls;
        return std::pow(x, 3) - 2.0 * x - 5.0;
    };
    const double x = correlations::detail::brent_root(f, 2.0, 3.0, 1e-14);
    CHECK(x == Approx(2.0945514815423265).epsilon(1e-13));
    CHECK(calls < 20);
    CHECK_THROWS_WITH(correlations::detail::brent_root(f, 3.0, 4.0, 1e-12), Catch::Contains("same sign"));
}
