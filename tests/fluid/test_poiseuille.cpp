#include <catch2/catch.hpp>
#include <grainflow/fluid/vans_piso.hpp>
#include <cmath>

using namespace grainflow;

namespace {

// Runs to steady state: until the centreline velocity changes by less than 1e-7 relative per step.
template <class Solver>
int run_steady(Solver& s, double dt, int max_steps) {
    double last = 0.0;
    for (int n = 1; n <= max_steps; ++n) {
        s.step(dt);
        const double c = s.velocity_at({0.0, 0.0, 0.6 * s.grid().column().height()}).z();
        if (n > 5 && std::abs(c - last) < 1e-7 * std::abs(c)) return n;
        last = c;
    }
    return max_steps;
}

}  // namespace

TEST_CASE("Hagen-Poiseuille flow in the cylinder column: dp/dz = 32 mu U / D^2, centreline 2 U") {
    const double d = 0.1, h = 0.3, us = 0.01, mu = 1.0, rho = 1000.0;  // Re = rho U D / mu = 1
    auto col = geometry::Column::cylinder(d, h);
    fluid::Grid g(col, {24, 24, 24});
    fluid::VansPiso<> s(g, {.density = rho, .viscosity = mu}, {.inlet_velocity = us});
    s.set_plug_flow();
    const int steps = run_steady(s, 0.05, 400);
    INFO("steps " << steps);
    const double z1 = 0.1, z2 = 0.25;
    const double grad = (s.mean_pressure_at(z1) - s.mean_pressure_at(z2)) / (z2 - z1);
    const double expect = 32.0 * mu * us / (d * d);
    const double centre = s.velocity_at({0.0, 0.0, 0.2}).z();
    INFO("dp/dz " << grad << " expected " << expect << " centreline " << centre / us << " U");
    CHECK(grad == Approx(expect).epsilon(0.03));
    CHECK(centre == Approx(2.0 * us).epsilon(0.03));
    CHECK(s.last_stats().outlet_flux == Approx(s.last_stats().inlet_flux).epsilon(1e-8));
}
