// The secant-Hooke normal force composed with the existing viscous damping and linear tangential
// parts: a sphere dropped on a wall is a damped linear oscillator, m x'' + gn x' + kn x = 0, with
//   kn = 4/3 E* R* sqrt(eps),  gn = -2 beta(e) sqrt(kn m),  gamma = gn / 2m,
//   contact time t_c = pi / sqrt(kn/m - gamma^2),  rebound speed e v0,  elastic peak v0 sqrt(m/kn).
#include "dem_test_util.hpp"
#include <catch2/catch.hpp>
#include <grainflow/dem/damping/viscous.hpp>
#include <grainflow/dem/normal/secant_hooke.hpp>
#include <grainflow/dem/tangential/history.hpp>
#include <cmath>

using namespace grainflow;
using grainflow::testing::settings;

namespace {
using SecantHookeModel = dem::ContactModel<dem::normal::SecantHooke, dem::damping::Viscous, dem::tangential::Linear>;

struct Rebound {
    double restitution, duration, peak_overlap;
};

// A glass bead (r = 1.5 mm) onto the floor at v0, no gravity: the floor is glass too.
Rebound drop(double e, double v0, double eps, double dt) {
    const double r = 1.5e-3;
    particles::ParticleSet p;
    p.add({0, 0, r + 0.5 * v0 * dt}, r, 2230.0, 0, {0, 0, -v0});
    particles::Material glass;
    glass.restitution = e;
    glass.friction = 0.0;
    dem::SpeciesTable<SecantHookeModel, dem::rolling::None> species(std::vector<particles::Material>{glass}, glass);
    dem::DemSolver<SecantHookeModel, dem::rolling::None> dem(p, species, geometry::Column::box(0.02, 0.02, 0.02),
                                                             settings(dt), {.normal = {.design_overlap = eps}});
    const auto i = grainflow::testing::floor_impact(dem, r, v0, 200000);
    return {i.restitution, i.duration, i.peak_overlap};
}
}  // namespace

TEST_CASE("secant Hooke: a damped linear oscillator, restitution e and t_c = pi / sqrt(kn/m - gamma^2) within 1 %",
          "[dem][contact][physics]") {
    const particles::Material glass;
    const double r = 1.5e-3, m = 2230.0 * sphere_volume(r), eps = 0.01;
    const double estar = 1.0 / (2 * (1 - glass.poisson_ratio * glass.poisson_ratio) / glass.youngs_modulus);
    const double kn = 4.0 / 3.0 * estar * r * std::sqrt(eps);  // wall: R* = r, m* = m
    // Steps of a two-thousandth of the elastic contact time: the integration error stays well
    // inside the tolerances, a wrong kn (a factor 2 is 41 % in t_c) or damping far outside.
    const double dt = pi / std::sqrt(kn / m) / 2000.0;
    for (double e : {1.0, 0.9, 0.3}) {
        INFO("e = " << e);
        const double beta = std::log(e) / std::sqrt(std::log(e) * std::log(e) + pi * pi);
        const double gamma = -2 * beta * std::sqrt(kn * m) / (2 * m);
        const double t_c = pi / std::sqrt(kn / m - gamma * gamma);
        for (double v0 : {0.1, 1.0}) {  // linear: the same duration at any speed (Hertz: v0^-1/5)
            INFO("v0 = " << v0);
            const Rebound b = drop(e, v0, eps, dt);
            CHECK(b.restitution == Approx(e).epsilon(0.01));
            CHECK(b.duration == Approx(t_c).epsilon(0.01));
            if (e == 1.0) CHECK(b.peak_overlap == Approx(v0 * std::sqrt(m / kn)).epsilon(0.01));
        }
    }
    // kn equals Hertz's secant stiffness at the design overlap dn = eps R*.
    dem::ContactScalars s{0, 0, 1, 0, 0, 0, eps * r, r, m, 0, 0, 0};
    dem::ContactTerms k;
    dem::normal::SecantHooke{.design_overlap = eps}.elastic(k, s, dem::normal::SecantHooke::Coefficients::mix(glass, glass));
    CHECK(k.fn_elastic == Approx(4.0 / 3.0 * estar * std::sqrt(r) * std::pow(eps * r, 1.5)).epsilon(1e-13));
}
