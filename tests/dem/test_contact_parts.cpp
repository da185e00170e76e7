// The parts of the contact models, each against its formula written out here, and their
// composition and species table.
#include "dem_test_util.hpp"
#include <catch2/catch.hpp>
#include <grainflow/dem/contact/hertz_mindlin.hpp>
#include <grainflow/dem/contact/linear_spring_dashpot.hpp>
#include <grainflow/dem/species.hpp>
#include <cmath>

using namespace grainflow;

namespace {
// Two unlike materials, so that a rule that mixes the wrong way round or takes one side shows.
particles::Material glass() { return {}; }
particles::Material steel() {
    particles::Material m;
    m.density = 7800.0;
    m.youngs_modulus = 2.0e8;
    m.poisson_ratio = 0.28;
    m.restitution = 0.8;
    m.friction = 0.5;
    m.rolling_friction = 0.01;
    return m;
}
// A contact of two 1.5 mm and 2 mm beads pressed in by 10 um, approaching and sliding.
dem::ContactScalars a_contact() {
    const double r1 = 1.5e-3, r2 = 2e-3, m1 = 3.1e-5, m2 = 7.5e-5;
    dem::ContactScalars s{0.0, 0.0, 1.0, 0.01, -0.02, -0.3, 1e-5, r1 * r2 / (r1 + r2), m1 * m2 / (m1 + m2),
                          0.0, 0.0, 0.0};
    return s;
}
double beta_of(double e) { return std::log(e) / std::sqrt(std::log(e) * std::log(e) + pi * pi); }
}  // namespace

TEST_CASE("Hertz: E* of two materials and kn = 4/3 E* sqrt(R* dn)", "[dem][contact]") {
    const auto a = glass(), b = steel();
    const auto c = dem::normal::Hertz::Coefficients::mix(a, b);
    const double estar = 1.0 / ((1 - a.poisson_ratio * a.poisson_ratio) / a.youngs_modulus +
                                (1 - b.poisson_ratio * b.poisson_ratio) / b.youngs_modulus);
    CHECK(c.effective_youngs == Approx(estar).epsilon(1e-14));
    CHECK(c.sqrt_2e == Approx(std::sqrt(2 * estar)).epsilon(1e-14));
    // One material: E* = E / (2 (1 - nu^2)).
    CHECK(dem::normal::Hertz::Coefficients::mix(a, a).effective_youngs ==
          Approx(a.youngs_modulus / (2 * (1 - a.poisson_ratio * a.poisson_ratio))).epsilon(1e-14));
    const auto s = a_contact();
    dem::ContactTerms k;
    dem::normal::Hertz{}.elastic(k, s, c);
    const double radius = std::sqrt(s.effective_radius * s.overlap);
    CHECK(k.contact_radius == Approx(radius).epsilon(1e-14));
    CHECK(k.kn == Approx(4.0 / 3.0 * estar * radius).epsilon(1e-14));
    CHECK(k.fn_elastic == Approx(4.0 / 3.0 * estar * std::sqrt(s.effective_radius) * std::pow(s.overlap, 1.5)).epsilon(1e-13));
}

TEST_CASE("Mindlin: G* of two materials, kt = 8 G* a, mean friction", "[dem][contact]") {
    const auto a = glass(), b = steel();
    const auto c = dem::tangential::Mindlin::Coefficients::mix(a, b);
    // In shear moduli G = E / (2 (1 + nu)): 1/G* = (2 - nu1)/G1 + (2 - nu2)/G2.
    const double gstar = 1.0 / ((2 - a.poisson_ratio) / a.shear_modulus() + (2 - b.poisson_ratio) / b.shear_modulus());
    CHECK(c.effective_shear == Approx(gstar).epsilon(1e-14));
    CHECK(c.sqrt_8g == Approx(std::sqrt(8 * gstar)).epsilon(1e-14));
    CHECK(c.friction == Approx(0.4).epsilon(1e-15));
    CHECK(dem::tangential::Mindlin::Coefficients::mix(a, a).effective_shear ==
          Approx(a.youngs_modulus / (4 * (2 - a.poisson_ratio) * (1 + a.poisson_ratio))).epsilon(1e-14));
    dem::ContactTerms k;
    k.contact_radius = 3e-5;
    dem::tangential::Mindlin{}.stiffness(k, a_contact(), c);
    CHECK(k.kt == Approx(8 * gstar * 3e-5).epsilon(1e-14));
    // The linear one: kt = ratio kn.
    k.kn = 500.0;
    dem::tangential::Linear{.stiffness_ratio = 0.4}.stiffness(k, a_contact(), {});
    CHECK(k.kt == Approx(200.0).epsilon(1e-15));
    CHECK(dem::tangential::Linear::Coefficients::mix(a, b).friction == Approx(0.4).epsilon(1e-15));
}

TEST_CASE("damping from restitution: beta(e) of the mean e, viscoelastic and viscous", "[dem][contact]") {
    const auto a = glass(), b = steel();
    // beta(e) = ln e / sqrt(ln^2 e + pi^2); e = 0.6 gives -0.160493
    CHECK(dem::damping::restitution_beta(0.6) == Approx(-0.1604930).epsilon(1e-6));
    CHECK(dem::damping::restitution_beta(1.0) == 0.0);
    const auto ve = dem::damping::Viscoelastic::Coefficients::mix(a, b);
    CHECK(ve.restitution == Approx(0.7).epsilon(1e-15));
    CHECK(ve.damping_beta == Approx(beta_of(0.7)).epsilon(1e-14));
    CHECK(ve.damping == Approx(-2 * std::sqrt(5.0 / 6.0) * beta_of(0.7)).epsilon(1e-14));
    const auto s = a_contact();
    const auto hertz = dem::normal::Hertz::Coefficients::mix(a, b);
    const auto mindlin = dem::tangential::Mindlin::Coefficients::mix(a, b);
    dem::ContactTerms k;
    dem::normal::Hertz{}.elastic(k, s, hertz);
    dem::tangential::Mindlin{}.stiffness(k, s, mindlin);
    dem::damping::Viscoelastic{}.damp<dem::normal::Hertz, dem::tangential::Mindlin>(k, s, ve, hertz, mindlin);
    // gn = -2 sqrt(5/6) beta sqrt(Sn m*), Sn = 2 E* a; gt with St = 8 G* a = kt.
    const double a_r = std::sqrt(s.effective_radius * s.overlap);
    const double sn = 2 * hertz.effective_youngs * a_r, st = 8 * mindlin.effective_shear * a_r;
    CHECK(k.gn == Approx(-2 * std::sqrt(5.0 / 6.0) * beta_of(0.7) * std::sqrt(sn * s.effective_mass)).epsilon(1e-13));
    CHECK(k.gt == Approx(-2 * std::sqrt(5.0 / 6.0) * beta_of(0.7) * std::sqrt(st * s.effective_mass)).epsilon(1e-13));

    const auto vc = dem::damping::Viscous::Coefficients::mix(a, b);
    CHECK(vc.damping_beta == Approx(beta_of(0.7)).epsilon(1e-14));
    dem::ContactTerms lin;
    lin.kn = 500.0;
    lin.kt = 200.0;
    dem::damping::Viscous{}.damp<dem::normal::Hooke, dem::tangential::Linear>(lin, s, vc, {}, {});
    CHECK(lin.gn == Approx(-2 * beta_of(0.7) * std::sqrt(500.0 * s.effective_mass)).epsilon(1e-14));
    CHECK(lin.gt == Approx(-2 * beta_of(0.7) * std::sqrt(200.0 * s.effective_mass)).epsilon(1e-14));
}

TEST_CASE("rolling friction: the mean of the materials', and none for rolling::None", "[dem][contact]") {
    CHECK(dem::rolling::Friction::mix(glass(), steel()).rolling_friction == Approx(0.006).epsilon(1e-15));
    static_assert(std::is_empty_v<dem::rolling::None::Coefficients>);
}

TEST_CASE("Hertz-Mindlin composed: the force of one contact step written out", "[dem][contact]") {
    const auto a = glass(), b = steel();
    const auto c = dem::HertzMindlin::Coefficients::mix(a, b);
    CHECK(c.normal == dem::normal::Hertz::Coefficients::mix(a, b));
    CHECK(c.damping == dem::damping::Viscoelastic::Coefficients::mix(a, b));
    CHECK(c.tangential == dem::tangential::Mindlin::Coefficients::mix(a, b));
    auto s = a_contact();
    const double dt = 1e-6;
    dem::HertzMindlin{}.compute(s, c, dt);
    const double estar = c.normal.effective_youngs, gstar = c.tangential.effective_shear;
    const double a_r = std::sqrt(s.effective_radius * s.overlap);
    const double kn = 4.0 / 3.0 * estar * a_r, kt = 8 * gstar * a_r;
    const double g = -2 * std::sqrt(5.0 / 6.0) * beta_of(0.7);
    const double gn = g * std::sqrt(2 * estar * a_r * s.effective_mass);
    const double gt = g * std::sqrt(kt * s.effective_mass);
    const double fn = kn * s.overlap - gn * s.vz;  // n = z: vn = vz
    CHECK(s.normal_elastic == Approx(kn * s.overlap).epsilon(1e-13));
    CHECK(s.normal_stiffness == Approx(kn).epsilon(1e-13));
    CHECK(s.normal_total == Approx(fn).epsilon(1e-13));
    CHECK(s.fz == Approx(fn).epsilon(1e-13));
    // From no history, a first step sticks: Ft = -kt vt dt - gt vt, xi = vt dt.
    REQUIRE(std::hypot(kt * s.sx, kt * s.sy) < 0.4 * fn);
    CHECK(s.fx == Approx(-kt * 0.01 * dt - gt * 0.01).epsilon(1e-12));
    CHECK(s.fy == Approx(kt * 0.02 * dt + gt * 0.02).epsilon(1e-12));
    CHECK(s.sx == Approx(0.01 * dt).epsilon(1e-14));
    // Clamped: an opening contact whose damping outweighs the spring has no normal force.
    auto opening = a_contact();
    opening.vz = 50.0;
    dem::HertzMindlin{.limit_force = true}.compute(opening, c, dt);
    CHECK(opening.normal_total_signed == 0.0);
}

TEST_CASE("linear spring-dashpot composed: constant kn, kt = ratio kn, viscous damping", "[dem][contact]") {
    const auto c = dem::LinearSpringDashpot::Coefficients::mix(glass(), steel());
    auto s = a_contact();
    const dem::LinearSpringDashpot law{.normal = {.stiffness = 800.0}, .tangential = {.stiffness_ratio = 0.25}};
    law.compute(s, c, 0.0);
    const double gn = -2 * beta_of(0.7) * std::sqrt(800.0 * s.effective_mass);
    const double gt = -2 * beta_of(0.7) * std::sqrt(200.0 * s.effective_mass);
    CHECK(s.normal_stiffness == 800.0);
    CHECK(s.fz == Approx(800.0 * s.overlap - gn * s.vz).epsilon(1e-13));
    CHECK(s.fx == Approx(-gt * 0.01).epsilon(1e-13));
}

TEST_CASE("species table: mixed per pair and wall, overrides, validation", "[dem][contact]") {
    dem::SpeciesTable<> table({glass(), steel()}, steel());
    CHECK(table.pair(0, 1) == dem::PairCoefficientsOf<dem::HertzMindlin, dem::rolling::ConstantTorque>::mix(glass(), steel()));
    CHECK(table.pair(1, 0) == table.pair(0, 1));
    CHECK(table.wall(0) == table.pair(0, 1));
    CHECK(table.pair(0, 1).rolling.rolling_friction == Approx(0.006).epsilon(1e-15));
    CHECK_FALSE(table.uniform_pairs());
    CHECK_FALSE(table.uniform_walls());
    table.set_pair(0, 1, 0.3, 0.1, 0.02);
    for (const auto& c : {table.pair(0, 1), table.pair(1, 0)}) {
        CHECK(c.contact.damping.restitution == 0.3);
        CHECK(c.contact.damping.damping_beta == dem::damping::restitution_beta(0.3));
        CHECK(c.contact.tangential.friction == 0.1);
        CHECK(c.rolling.rolling_friction == 0.02);
        // The elastic part is the two materials' still.
        CHECK(c.contact.normal == dem::normal::Hertz::Coefficients::mix(glass(), steel()));
    }
    CHECK(table.pair(0, 0).contact.damping.restitution == 0.6);
    CHECK_THROWS_WITH(table.set_pair(0, 1, 0.0, 0.1, 0.0), Catch::Contains("pair coefficient of restitution"));
    dem::SpeciesTable<> one({glass(), glass()}, glass());
    CHECK(one.uniform_pairs());
    CHECK(one.uniform_walls());
    auto bad = glass();
    bad.restitution = 1.5;
    CHECK_THROWS_WITH(dem::SpeciesTable<>(std::vector<particles::Material>{bad}),
                      Catch::Contains("coefficient of restitution = 1.5"));
    // A model without rolling coefficients has a table of its own, with the same contact part.
    dem::SpeciesTable<dem::HertzMindlin, dem::rolling::None> plain({glass(), steel()}, steel());
    CHECK(plain.pair(0, 1).contact == table.wall(0).contact);
}
