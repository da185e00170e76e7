// Run health checks: each fires on a state built to trip it, and its message names the culprit.
#include "coupling_test_util.hpp"
#include <grainflow/coupling/health.hpp>
#include <catch2/catch.hpp>
#include <limits>

using namespace grainflow;

namespace {

using HealthModel = cpl_test::Model<coupling::drag::DiFelice>;
const auto box_column = geometry::Column::box(0.03, 0.03, 0.12);

HealthModel make_model(double dt = 5e-6) {
    particles::ParticleSet bed = cpl_test::settled_box_bed();
    auto species = cpl_test::one_species(bed);
    dem::DemSettings ds;
    ds.time_step = dt;
    ds.execution.threads = 1;
    dem::DemSolver<> dem(std::move(bed), std::move(species), box_column, ds);
    const fluid::PisoSettings piso{.execution = ds.execution};
    HealthModel m(std::move(dem), fluid::make_vans_piso(fluid::Grid(box_column, {8, 8, 32}), media::water(), piso),
                  media::water(), {.superficial_velocity = 0.05});
    m.step();
    return m;
}

/// Index of the particle with id `id`.
std::size_t index_of(const particles::ParticleSet& p, std::uint64_t id) {
    for (std::size_t i = 0; i < p.size(); ++i)
        if (p.id[i] == id) return i;
    FAIL("no particle " << id);
    return 0;
}

}  // namespace

TEST_CASE("health: a healthy bed passes and reports its measures") {
    HealthModel m = make_model();
    coupling::RunHealth health;
    const auto& r = health.check(m);
    CHECK(r.overlap.ratio > 0.0);
    CHECK(r.overlap.ratio < 0.05);
    CHECK(r.max_courant > 0.0);
    CHECK(r.dt_over_rayleigh == Approx(5e-6 / m.dem().rayleigh_time_step()));
    CHECK(r.mass_imbalance < 1e-6);
    CHECK(r.warnings == 0);
}

TEST_CASE("health: a NaN injected in a fluid field names the field and the cell") {
    HealthModel m = make_model();
    coupling::RunHealth health;
    auto& f = m.fluid().fields();
    const auto& g = m.fluid().grid();
    f.pressure[static_cast<std::size_t>(g.index(2, 3, 4))] = std::numeric_limits<double>::quiet_NaN();
    CHECK_THROWS_WITH(health.check(m), Catch::Contains("pressure") && Catch::Contains("cell (2, 3, 4)"));
    f.pressure[static_cast<std::size_t>(g.index(2, 3, 4))] = 0.0;
    f.w[static_cast<std::size_t>(g.face_index(2, 5, 1, 7))] = std::numeric_limits<double>::infinity();
    CHECK_THROWS_WITH(health.check(m), Catch::Contains("velocity w") && Catch::Contains("face (5, 1, 7)"));
}

TEST_CASE("health: a NaN in a particle's fluid force names the particle") {
    HealthModel m = make_model();
    coupling::RunHealth health;
    auto& p = m.dem().particles();
    const std::size_t i = index_of(p, 17);
    m.dem().set_external_force(i, Vec3(std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0));
    CHECK_THROWS_WITH(health.check(m), Catch::Contains("particle 17") && Catch::Contains("fluid force"));
}

TEST_CASE("health: a particle pushed through the wall is named by its id") {
    HealthModel m = make_model();
    coupling::RunHealth health;
    auto& p = m.dem().particles();
    const std::size_t i = index_of(p, 5);
    p.position[i].x() = 0.02;  // the box wall is at x = 0.015
    CHECK_THROWS_WITH(health.check(m), Catch::Contains("particle 5 is outside the column"));
    // The DEM's own per-step check names it as well.
    CHECK_THROWS_WITH(m.dem().step(), Catch::Contains("particle 5 left the column"));
}

TEST_CASE("health: an overlap of 30 % stops the run naming the pair, 8 % warns once") {
    HealthModel m = make_model();
    auto& p = m.dem().particles();
    // Indices are looked up by id each time: a list rebuild re-sorts the particles.
    auto put = [&](std::uint64_t id, const Vec3& x) { p.position[index_of(p, id)] = x; };
    const double r0 = p.radius[index_of(p, 0)], r1 = p.radius[index_of(p, 1)];
    auto place = [&](double overlap_ratio) {
        // Pair (0, 1) side by side in the free board above the bed.
        put(0, {0.0, 0.0, 0.1});
        put(1, {r0 + r1 - overlap_ratio * std::min(r0, r1), 0.0, 0.1});
        m.dem().refresh(true);
    };
    coupling::RunHealth health;
    place(0.08);
    const auto& rep = health.check(m);
    CHECK(rep.overlap.ratio == Approx(0.08).epsilon(1e-9));
    CHECK(std::min(rep.overlap.id_i, rep.overlap.id_j) == 0);
    CHECK(std::max(rep.overlap.id_i, rep.overlap.id_j) == 1);
    CHECK(rep.warnings == 1);
    place(0.30);
    CHECK_THROWS_WITH(health.check(m), Catch::Contains("particles 0 and 1") && Catch::Contains("30.0 %"));

    // Against a wall: particle 0 pressed 30 % of its radius into the lid (wall 1, z = 0.12 m).
    put(1, {0.0, 0.008, 0.1});
    put(0, {0.0, 0.0, 0.12 - 0.7 * r0});
    m.dem().refresh(true);
    coupling::RunHealth wall_health;
    CHECK_THROWS_WITH(wall_health.check(m), Catch::Contains("particle 0 and wall 1") && Catch::Contains("30.0 %"));
}

TEST_CASE("health: a DEM step above the Rayleigh limit is refused naming both steps") {
    particles::ParticleSet bed = cpl_test::settled_box_bed();
    auto species = cpl_test::one_species(bed);
    const double rayleigh = dem::rayleigh_time_step(particles::Material{}, bed.min_radius());
    dem::DemSettings ds;
    ds.time_step = 1.5 * rayleigh;
    CHECK_THROWS_WITH(dem::DemSolver<>(bed, species, box_column, ds), Catch::Contains("Rayleigh"));
}

TEST_CASE("health: the Courant number and the mass balance stop the run above their limits") {
    HealthModel m = make_model();
    coupling::HealthLimits courant;
    courant.courant_stop = 1e-9;
    coupling::RunHealth strict_courant(courant);
    CHECK_THROWS_WITH(strict_courant.check(m), Catch::Contains("Courant number"));

    const auto& fs = m.fluid().last_stats();
    const double imbalance = std::abs(fs.inlet_flux - fs.outlet_flux - fs.storage_rate) /
                             std::max({std::abs(fs.inlet_flux), std::abs(fs.outlet_flux), fs.reference_velocity * m.fluid().grid().open_cross_section()});
    INFO("relative imbalance of the step " << imbalance);
    REQUIRE(imbalance > 0.0);
    coupling::HealthLimits mass;
    mass.mass_balance_warning = 0.1 * imbalance;
    mass.mass_balance_stop = 0.5 * imbalance;
    coupling::RunHealth strict_mass(mass);
    CHECK_THROWS_WITH(strict_mass.check(m), Catch::Contains("mass balance"));
    const coupling::HealthLimits inverted{.overlap_warning = 0.3, .overlap_stop = 0.2};
    CHECK_THROWS_WITH(inverted.validate(), Catch::Contains("overlap stop level"));
}
