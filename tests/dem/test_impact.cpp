// Normal and oblique impacts against Hertz theory and rigid-body kinematics.
#include "dem_test_util.hpp"
#include <catch2/catch.hpp>
#include <cmath>

using namespace grainflow;
using grainflow::testing::glass_species;
using grainflow::testing::settings;

namespace {
constexpr double r = 1.5e-3, rho = 2230.0, v0 = 0.5, dt = 2e-7;

struct Impact {
    double restitution, duration, peak_overlap;
};

// Two equal spheres approaching head-on, each at v0, in free space (a tall box, no gravity).
Impact pair_impact(double e) {
    particles::ParticleSet p;
    p.add({-1.2 * r, 0, 0.05}, r, rho, 0, {v0, 0, 0});
    p.add({1.2 * r, 0, 0.05}, r, rho, 0, {-v0, 0, 0});
    dem::DemSolver<> dem(p, glass_species(e, 0.0), geometry::Column::box(0.04, 0.04, 0.1), settings(dt));
    double t_start = -1, t_end = -1, peak = 0;
    for (int s = 0; s < 20000 && t_end < 0; ++s) {
        dem.step();
        const auto& q = dem.particles();
        const double overlap = 2 * r - (q.position[0] - q.position[1]).norm();
        if (overlap > 0 && t_start < 0) t_start = dem.time();
        if (overlap <= 0 && t_start >= 0) t_end = dem.time();
        peak = std::max(peak, overlap);
    }
    const auto& q = dem.particles();
    const double v_rel_after = (q.velocity[1] - q.velocity[0]).x();
    return {v_rel_after / (2 * v0), t_end - t_start, peak};
}

// A sphere falling onto the bottom wall at v0 (no gravity: the wall law alone).
Impact wall_impact(double e) {
    particles::ParticleSet p;
    p.add({0, 0, 1.2 * r}, r, rho, 0, {0, 0, -v0});
    dem::DemSolver<> dem(p, glass_species(e, 0.0), geometry::Column::box(0.04, 0.04, 0.1), settings(dt));
    const auto i = grainflow::testing::floor_impact(dem, r, v0, 20000);
    return {i.restitution, i.duration, i.peak_overlap};
}

// A sphere thrown radially outward at v0 onto the side wall of a cylinder, at azimuth `angle`
// (no gravity): the wall is taken as flat at the contact (R* = r), as in LIGGGHTS.
Impact cylinder_impact(double e, double angle) {
    constexpr double column_radius = 0.02;
    const Vec3 radial(std::cos(angle), std::sin(angle), 0.0);
    particles::ParticleSet p;
    p.add((column_radius - 1.2 * r) * radial + Vec3(0, 0, 0.05), r, rho, 0, v0 * radial);
    dem::DemSolver<> dem(p, glass_species(e, 0.0), geometry::Column::cylinder(2 * column_radius, 0.1), settings(dt));
    double t_start = -1, t_end = -1, peak = 0;
    for (int s = 0; s < 20000 && t_end < 0; ++s) {
        dem.step();
        const Vec3 x = dem.particles().position[0];
        const double overlap = r - (column_radius - std::hypot(x.x(), x.y()));
        if (overlap > 0 && t_start < 0) t_start = dem.time();
        if (overlap <= 0 && t_start >= 0) t_end = dem.time();
        peak = std::max(peak, overlap);
    }
    return {-dem.particles().velocity[0].dot(radial) / v0, t_end - t_start, peak};
}
}  // namespace

TEST_CASE("impact on a cylinder's side wall: restitution e within 1 %, Hertz duration within 2 %", "[dem][physics]") {
    const particles::Material glass;
    const double estar = dem::HertzMindlin::Coefficients::mix(glass, glass).normal.effective_youngs;
    const double m = rho * sphere_volume(r);
    for (double angle : {0.0, 0.7, 2.5}) {  // radians: the normal along x and at two slants
        INFO("azimuth " << angle);
        CHECK(cylinder_impact(0.3, angle).restitution == Approx(0.3).epsilon(0.01));
        CHECK(cylinder_impact(0.9, angle).restitution == Approx(0.9).epsilon(0.01));
        const Impact elastic = cylinder_impact(1.0, angle);
        CHECK(elastic.restitution == Approx(1.0).epsilon(1e-3));
        CHECK(elastic.duration == Approx(dem::hertz_contact_time(estar, r, m, v0)).epsilon(0.02));
        CHECK(elastic.peak_overlap == Approx(dem::hertz_peak_overlap(estar, r, m, v0)).epsilon(0.01));
    }
}

TEST_CASE("normal impact: measured restitution equals e within 1 %", "[dem][physics]") {
    for (double e : {0.3, 0.6, 0.9}) {
        INFO("e = " << e);
        CHECK(pair_impact(e).restitution == Approx(e).epsilon(0.01));
        CHECK(wall_impact(e).restitution == Approx(e).epsilon(0.01));
    }
}

TEST_CASE("each species pair collides with its own restitution (pair coefficients looked up per contact)",
          "[dem][physics]") {
    particles::Material glass;
    glass.restitution = 0.9;
    glass.friction = 0.0;
    dem::SpeciesTable<> species(std::vector<particles::Material>{glass, glass}, glass);
    CHECK(species.uniform_pairs());
    species.set_pair(0, 1, 0.3, 0.0, 0.0);  // as a LIGGGHTS peratomtypepair matrix
    REQUIRE_FALSE(species.uniform_pairs());
    // Two head-on impacts side by side in one run: species 0 on 0 (e = 0.9), 0 on 1 (e = 0.3).
    particles::ParticleSet p;
    p.add({-1.2 * r, -0.01, 0.05}, r, rho, 0, {v0, 0, 0});
    p.add({1.2 * r, -0.01, 0.05}, r, rho, 0, {-v0, 0, 0});
    p.add({-1.2 * r, 0.01, 0.05}, r, rho, 0, {v0, 0, 0});
    p.add({1.2 * r, 0.01, 0.05}, r, rho, 1, {-v0, 0, 0});
    dem::DemSolver<> dem(p, species, geometry::Column::box(0.04, 0.04, 0.1), settings(dt));
    dem.run(20000);  // 4 ms: both contacts (about 10 us) long over
    const auto& q = dem.particles();
    std::vector<Vec3> velocity(4);  // by stable id: the solver re-sorts its arrays
    for (std::size_t i = 0; i < q.size(); ++i) velocity[q.id[i]] = q.velocity[i];
    CHECK((velocity[1] - velocity[0]).x() / (2 * v0) == Approx(0.9).epsilon(0.01));
    CHECK((velocity[3] - velocity[2]).x() / (2 * v0) == Approx(0.3).epsilon(0.01));
}

TEST_CASE("elastic impact: Hertz contact duration within 2 % and peak overlap within 1 %", "[dem][physics]") {
    const particles::Material glass;
    const double estar = dem::HertzMindlin::Coefficients::mix(glass, glass).normal.effective_youngs;
    const double m = rho * sphere_volume(r);
    {   // pair: R* = r/2, m* = m/2, normal approach speed 2 v0
        const Impact i = pair_impact(1.0);
        CHECK(i.restitution == Approx(1.0).epsilon(1e-3));
        CHECK(i.duration == Approx(dem::hertz_contact_time(estar, 0.5 * r, 0.5 * m, 2 * v0)).epsilon(0.02));
        CHECK(i.peak_overlap == Approx(dem::hertz_peak_overlap(estar, 0.5 * r, 0.5 * m, 2 * v0)).epsilon(0.01));
    }
    {   // wall: R* = r, m* = m
        const Impact i = wall_impact(1.0);
        CHECK(i.duration == Approx(dem::hertz_contact_time(estar, r, m, v0)).epsilon(0.02));
        CHECK(i.peak_overlap == Approx(dem::hertz_peak_overlap(estar, r, m, v0)).epsilon(0.01));
    }
}

TEST_CASE("a sphere launched sliding on a plane rolls without slip at 5/7 of its speed", "[dem][physics]") {
    particles::ParticleSet p;
    // Resting on the floor at its static overlap, sliding at v0 without spin.
    p.add({0, 0, r - 1.0e-6}, r, rho, 0, {v0, 0, 0});
    dem::DemSolver<> dem(p, glass_species(0.6, 0.3, 0.0), geometry::Column::box(0.2, 0.04, 0.02),
                         settings(1e-6, gravity_vector()));
    // Sliding phase lasts 2 v0 / (7 mu g) = 0.049 s; run 0.1 s.
    dem.run(100000);
    const auto& q = dem.particles();
    CHECK(q.velocity[0].x() == Approx(5.0 / 7.0 * v0).epsilon(0.005));
    // Rolling without slip: the contact point is at rest, v_x = w_y r.
    CHECK(q.angular_velocity[0].y() * r == Approx(q.velocity[0].x()).epsilon(0.005));
}

TEST_CASE("EPSD rolling resistance, once its spring saturates, decelerates a rolling sphere at 5/7 mu_r g",
          "[dem][physics]") {
    // At steady rolling the EPSD spring torque is capped at mu_r R* |Fn|, the constant torque's
    // value, so the deceleration is the same; the spring's history is carried step to step.
    const double mu_r = 0.02;
    particles::ParticleSet p;
    p.add({0, 0, r - 1.0e-6}, r, rho, 0, {v0, 0, 0}, {0, v0 / r, 0});
    dem::DemSolver<dem::HertzMindlin, dem::rolling::ElasticPlasticSpringDashpot> dem(
        p, glass_species(0.6, 0.3, mu_r), geometry::Column::box(0.2, 0.04, 0.02), settings(1e-6, gravity_vector()));
    dem.run(20000);
    const double t1 = dem.time(), v1 = dem.particles().velocity[0].x();
    dem.run(100000);
    const double t2 = dem.time(), v2 = dem.particles().velocity[0].x();
    CHECK((v1 - v2) / (t2 - t1) == Approx(5.0 / 7.0 * mu_r * standard_gravity).epsilon(0.02));
    CHECK(v2 > 0.0);
}

TEST_CASE("constant-torque rolling resistance decelerates a rolling sphere at 5/7 mu_r g", "[dem][physics]") {
    const double mu_r = 0.02;
    particles::ParticleSet p;
    p.add({0, 0, r - 1.0e-6}, r, rho, 0, {v0, 0, 0}, {0, v0 / r, 0});
    dem::DemSolver<dem::HertzMindlin, dem::rolling::ConstantTorque> dem(
        p, glass_species(0.6, 0.3, mu_r), geometry::Column::box(0.2, 0.04, 0.02), settings(1e-6, gravity_vector()));
    dem.run(20000);  // let the contact settle into rolling
    const double t1 = dem.time(), v1 = dem.particles().velocity[0].x();
    dem.run(100000);
    const double t2 = dem.time(), v2 = dem.particles().velocity[0].x();
    const double deceleration = (v1 - v2) / (t2 - t1);
    CHECK(deceleration == Approx(5.0 / 7.0 * mu_r * standard_gravity).epsilon(0.02));
    CHECK(v2 > 0.0);
}
