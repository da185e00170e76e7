// Velocity Verlet of the DEM (dem/integrator.hpp) against analytic motion: a free particle under
// gravity and a held force (constant acceleration, which velocity Verlet integrates exactly, so
// only rounding separates it from the parabola), and a mass on a linear spring (energy kept to
// the scheme's second order, the period of the scheme's analytic dispersion). Then the same free
// flight through DemSolver, with the force held by set_external_force.
#include "dem_test_util.hpp"
#include <catch2/catch.hpp>
#include <grainflow/core/random.hpp>
#include <grainflow/dem/integrator.hpp>
#include <algorithm>
#include <cmath>
#include <fmt/core.h>
#include <span>
#include <string>
#include <string_view>
#include <vector>
#include <cstdint>

using namespace grainflow;
using grainflow::testing::glass_species;
using grainflow::testing::settings;

namespace {

/// The arrays of a few particles, as the DEM holds them.
struct Kinematics {
    std::vector<Vec3> x, v, w, held, x0;
    std::vector<double> m, inv_m, inv_i, r;
    std::vector<dem::ParticleLoad> load;

    void add(const Vec3& position, const Vec3& velocity, double mass, double radius, const Vec3& held_force = Vec3::Zero()) {
        x.push_back(position);
        v.push_back(velocity);
        w.push_back(Vec3(3.0, -2.0, 1.0));  // spins freely: no torque acts
        held.push_back(held_force);
        x0.push_back(position);
        m.push_back(mass);
        inv_m.push_back(1.0 / mass);
        inv_i.push_back(1.0 / (0.4 * mass * radius * radius));
        r.push_back(radius);
        load.push_back(dem::ParticleLoad::of(Vec3::Zero(), Vec3::Zero()));
    }
    dem::VerletArrays arrays() { return {x, v, w, load, held, x0, m, inv_m, inv_i, r}; }
};

}  // namespace

TEST_CASE("velocity Verlet puts a free particle under gravity and a held force on the parabola to rounding",
          "[dem][integrator]") {
    // a = g + F/m is constant, and velocity Verlet is exact for constant acceleration:
    // x(t) = x0 + v0 t + a t^2 / 2, v(t) = v0 + a t. 10^4 steps of 1e-4 s at |x| ~ 50 m round
    // at most 10^4 * 1.1e-16 * 50 m = 6e-11 m; a first-order scheme (the drift before the kick,
    // say) would be off by a t dt / 2 = 5e-4 m.
    const double dt = 1e-4, mass = 2e-3, radius = 1e-3;
    const int steps = 10000;
    const Vec3 g(0.0, 0.0, -9.81), force(1e-3, -2e-3, 4e-3);
    const auto column = geometry::Column::box(100.0, 100.0, 100.0);
    for (int threads : {1, 2}) {
        Kinematics k;
        const Vec3 x_start(0.1, -0.2, 50.0), v_start(0.3, -0.1, 2.0);
        k.add(x_start, v_start, mass, radius, force);
        k.add(Vec3(-1.0, 1.0, 20.0), Vec3::Zero(), 2.0 * mass, radius);  // a second one, gravity only
        for (std::size_t i = 0; i < 2; ++i) k.load[i] = dem::ParticleLoad::of(k.m[i] * g + k.held[i], Vec3::Zero());
        const Vec3 w_start = k.w[0];
        dem::DriftOutcome d = dem::kick_drift<false>(k.arrays(), dt, g, column, threads);
        for (int s = 1; s < steps; ++s) d = dem::kick_drift<true>(k.arrays(), dt, g, column, threads);
        dem::closing_kick(k.arrays(), dt, threads);
        const double t = steps * dt;
        const Vec3 a = g + force / mass;
        const Vec3 x_exact = x_start + v_start * t + 0.5 * a * t * t, v_exact = v_start + a * t;
        INFO("threads " << threads << ": position error " << (k.x[0] - x_exact).norm() << " m, velocity error "
                        << (k.v[0] - v_exact).norm() << " m/s");
        CHECK((k.x[0] - x_exact).norm() < 1e-10);
        CHECK((k.v[0] - v_exact).norm() < 1e-11);  // 10^4 roundings of ~20 m/s
        const Vec3 x1_exact = Vec3(-1.0, 1.0, 20.0) + 0.5 * g * t * t;
        CHECK((k.x[1] - x1_exact).norm() < 1e-10);
        CHECK(k.w[0] == w_start);  // no torque: the spin is untouched
        // The loads are left as the start of the next force: m g + F, no torque.
        CHECK((k.load[0].force_vector() - (mass * g + force)).norm() < 1e-18);
        CHECK(k.load[0].torque_vector() == Vec3::Zero());
        // The largest move since the reference positions: particle 1's, 4.9 m down.
        CHECK(d.max_move2 == Approx((k.x[1] - k.x0[1]).squaredNorm()).epsilon(1e-14));
        CHECK(d.max_move2 > (k.x[0] - k.x0[0]).squaredNorm());
        CHECK_FALSE(d.lost);
    }
}

TEST_CASE("a particle that leaves the column is reported by the drift", "[dem][integrator]") {
    // A sphere of 1 mm at z = 1 mm falling at 30 m/s, 0.3 mm a step: wholly below the floor
    // (z < -1 mm) after step 7, not after step 6.
    Kinematics k;
    k.add(Vec3(0.0, 0.0, 1e-3), Vec3(0.0, 0.0, -30.0), 1e-3, 1e-3);
    const auto column = geometry::Column::box(0.1, 0.1, 0.1);
    int lost_at = dem::kick_drift<false>(k.arrays(), 1e-5, Vec3::Zero(), column, 1).lost ? 1 : 0;
    for (int s = 2; s <= 10 && lost_at == 0; ++s)
        if (dem::kick_drift<true>(k.arrays(), 1e-5, Vec3::Zero(), column, 1).lost) lost_at = s;
    CHECK(lost_at == 7);
}

TEST_CASE("velocity Verlet on a linear spring keeps its energy to second order and has the scheme's period",
          "[dem][integrator]") {
    // m x'' = -k (x - c), w = sqrt(k/m), h w = 0.01. Velocity Verlet conserves exactly
    // v^2/2 + w^2 x^2/2 (1 - (h w)^2/4), so from rest at amplitude A the energy dips by
    // (h w)^2/4 of E0 where the spring is relaxed, and never exceeds E0: the largest relative
    // error is (h w)^2/4 = 2.5e-5 (to within 1e-4 of it over 20 periods). A first-order scheme
    // errs by h w / 2 = 5e-3. The period is 2 pi h / acos(1 - (h w)^2/2), (h w)^2/24 = 4.2e-6
    // below 2 pi / w; zero crossings, linearly interpolated, give it to 1e-10 (the position is
    // linear at a crossing, its curvature zero), 1e-9 checked.
    const double mass = 2e-3, stiffness = 50.0, amplitude = 1e-3;
    const double omega = std::sqrt(stiffness / mass), h = 0.01 / omega;
    const Vec3 centre(0.01, 0.02, 0.05);
    const auto column = geometry::Column::box(0.1, 0.1, 0.1);
    const int steps = static_cast<int>(std::lround(20.0 * 2.0 * pi / omega / h));
    auto spring = [&](Kinematics& k) {
        const Vec3 f = -stiffness * (k.x[0] - centre);
        k.load[0].force += dem::Double4{f.x(), f.y(), f.z(), 0.0};  // added to the load, as contacts are
    };
    auto energy = [&](const Kinematics& k) {
        return 0.5 * mass * k.v[0].squaredNorm() + 0.5 * stiffness * (k.x[0] - centre).squaredNorm();
    };
    Kinematics k;
    k.add(centre + Vec3(amplitude, 0.0, 0.0), Vec3::Zero(), mass, 1e-3);
    spring(k);
    const double e0 = energy(k);
    double worst = 0.0, highest = 0.0, first_crossing = -1.0, last_crossing = 0.0;
    int crossings = 0;
    for (int s = 0; s < steps; ++s) {  // step by step, x and v synchronised after each
        const double before = k.x[0].x() - centre.x();
        dem::kick_drift<false>(k.arrays(), h, Vec3::Zero(), column, 1);
        spring(k);
        dem::closing_kick(k.arrays(), h, 1);
        const double after = k.x[0].x() - centre.x();
        worst = std::max(worst, std::abs(energy(k) - e0) / e0);
        highest = std::max(highest, (energy(k) - e0) / e0);
        if ((before > 0.0) != (after > 0.0)) {
            const double t = (s + before / (before - after)) * h;
            if (first_crossing < 0.0) first_crossing = t;
            last_crossing = t;
            ++crossings;
        }
    }
    const double order = 0.25 * (h * omega) * (h * omega);
    INFO("largest energy error " << worst << " of E0, (h w)^2/4 = " << order);
    CHECK(worst < order * (1.0 + 1e-6));
    CHECK(worst > order * (1.0 - 1e-4));
    CHECK(highest < 1e-12);  // below E0 throughout, but for rounding
    REQUIRE(crossings == 40);
    const double period = 2.0 * (last_crossing - first_crossing) / (crossings - 1);
    const double exact = 2.0 * pi / omega, scheme = 2.0 * pi * h / std::acos(1.0 - 0.5 * (h * omega) * (h * omega));
    INFO("period " << period << " s, 2 pi / w " << exact << " s, the scheme's " << scheme << " s");
    CHECK(std::abs(period / scheme - 1.0) < 1e-9);
    CHECK(period / exact - 1.0 == Approx(-(h * omega) * (h * omega) / 24.0).epsilon(1e-3));
    CHECK(k.x[0].y() == centre.y());  // no force across the spring
    CHECK(k.x[0].z() == centre.z());

    // A run fuses each step's closing half-kick with the next step's opening one: one kick of dt
    // with the same force. It differs from the steps above by rounding only.
    Kinematics fused;
    fused.add(centre + Vec3(amplitude, 0.0, 0.0), Vec3::Zero(), mass, 1e-3);
    spring(fused);
    dem::kick_drift<false>(fused.arrays(), h, Vec3::Zero(), column, 1);
    spring(fused);
    for (int s = 1; s < steps; ++s) {
        dem::kick_drift<true>(fused.arrays(), h, Vec3::Zero(), column, 1);
        spring(fused);
    }
    dem::closing_kick(fused.arrays(), h, 1);
    CHECK((fused.x[0] - k.x[0]).norm() < 1e-12 * amplitude);
    CHECK((fused.v[0] - k.v[0]).norm() < 1e-12 * amplitude * omega);
}

TEST_CASE("the DEM flies a free particle on the parabola of gravity and its held external force",
          "[dem][integrator]") {
    // One particle, no contacts, in runs of several lengths with list rebuilds on the way; its
    // external force is set between the runs, as the coupling sets the fluid's.
    const double dt = 1e-5, radius = 1e-3;
    particles::ParticleSet p;
    const Vec3 x_start(0.01, -0.005, 0.15), v_start(0.05, -0.02, 0.3);
    p.add(x_start, radius, 2500.0, 0, v_start);
    dem::DemSolver<> dem(p, glass_species(0.6), geometry::Column::box(0.1, 0.1, 0.2), settings(dt, gravity_vector()));
    const double mass = dem.particles().mass[0];
    const Vec3 force(2e-5, 1e-5, 3e-5);
    dem.set_external_force(0, force);
    CHECK(dem.external_force(0) == force);
    int steps = 0;
    for (int n : {1, 999, 3000, 6000}) {
        dem.run(static_cast<std::uint64_t>(n));
        steps += n;
        dem.set_external_force(0, force);  // unchanged: the current force stays as it is
    }
    const double t = steps * dt;
    const Vec3 a = gravity_vector() + force / mass;
    const Vec3 x_exact = x_start + v_start * t + 0.5 * a * t * t, v_exact = v_start + a * t;
    const auto& q = dem.particles();
    INFO("rebuilds " << dem.timings().rebuilds << ", position error " << (q.position[0] - x_exact).norm()
                     << " m, velocity error " << (q.velocity[0] - v_exact).norm() << " m/s");
    CHECK(dem.timings().rebuilds > 10);
    CHECK(dem.time() == Approx(t).epsilon(1e-12));
    CHECK((q.position[0] - x_exact).norm() < 1e-12);  // 10^4 roundings of 0.15 m: 2e-13 m
    CHECK((q.velocity[0] - v_exact).norm() < 1e-12);
    CHECK((q.force[0] - (mass * gravity_vector() + force)).norm() < 1e-18);
}

TEST_CASE("a changed external force enters the current force at once and is held over the next run",
          "[dem][integrator]") {
    // Velocity Verlet: v(t + dt) = v(t) + dt/2 (F(t) + F(t + dt)) / m. Setting the external
    // force from f1 to f2 between runs makes F(t) the old force plus f2 - f1, and F(t + dt) of
    // a free particle without gravity f2.
    particles::ParticleSet p;
    p.add(Vec3(-0.02, 0.0, 0.05), 1e-3, 2500, 0);
    p.add(Vec3(0.02, 0.0, 0.05), 1e-3, 2500, 0);
    for (int threads : {1, 2}) {
        auto s = settings(1e-6);
        s.execution.threads = threads;
        dem::DemSolver<> dem(p, glass_species(0.6), geometry::Column::box(0.1, 0.1, 0.1), s);
        const Vec3 f1(2e-3, -1e-3, 4e-3), f2(-1e-3, 3e-3, 1e-3);
        dem.set_external_force(1, f1);
        auto& q = dem.particles();
        CHECK((q.force[1] - f1).norm() < 1e-18);
        dem.run(1);
        CHECK((q.force[1] - f1).norm() < 1e-18);  // held
        const Vec3 v0 = q.velocity[1];
        dem.set_external_force(1, f2);
        CHECK((q.force[1] - f2).norm() < 1e-18);
        CHECK(dem.external_force(1) == f2);
        CHECK(dem.external_forces()[1] == f2);  // where the analysers read it
        dem.run(1);
        const Vec3 dv_expected = s.time_step * q.inverse_mass[1] * f2;
        CHECK((q.velocity[1] - v0 - dv_expected).norm() < 1e-12 * dv_expected.norm());
        CHECK(q.force[0].norm() == 0.0);  // the other particle felt nothing
        CHECK(q.velocity[0].norm() == 0.0);
    }
}

TEST_CASE("the DEM's clock is the step count times the step, not a sum of steps", "[dem][integrator]") {
    // Summing 5e-6 s 22000 times gives 0.11000000000003962 s, which reached every output's time
    // column. A step of 1 / 200000 s: t = n / 200000 exactly rounded, 0.11. A step that is no
    // whole number's reciprocal (3e-6 s): t = n dt.
    particles::ParticleSet p;
    p.add(Vec3(0.0, 0.0, 0.05), 1e-3, 2500, 0);
    for (const double dt : {5e-6, 3e-6}) {
        const std::uint64_t steps = 22000;
        double summed = 0.0;
        for (std::uint64_t k = 0; k < steps; ++k) summed += dt;
        const double product = static_cast<double>(steps) * dt;
        REQUIRE(summed != product);  // the case tells the two clocks apart
        dem::DemSolver<> dem(p, glass_species(0.6), geometry::Column::box(0.1, 0.1, 0.1), settings(dt));
        dem.run(steps / 2);
        dem.run(steps - steps / 2);
        CHECK(dem.step_count() == steps);
        CHECK(std::abs(dem.time() - product) <= 1e-16);  // n dt to its last bit
        if (dt == 5e-6) CHECK(fmt::format("{}", dem.time()) == "0.11");
        else CHECK(dem.time() == product);
    }
}

TEST_CASE("the held external forces and a caller's arrays stay with their particles through the DEM's re-sorts",
          "[dem][integrator]") {
    // Stirred spheres in a box with a thin skin: the list is rebuilt, and the arrays re-sorted,
    // every few steps. Each particle holds an external force of its own; the caller's arrays
    // (ids, a force of its own per particle) follow through the follower given to run() and
    // refresh(). Matched by id afterwards, nothing may have moved to another particle.
    particles::ParticleSet p;
    Random rng(5);
    for (int k = 0; k < 4; ++k)
        for (int j = 0; j < 6; ++j)
            for (int i = 0; i < 6; ++i)
                p.add({-0.0125 + 5e-3 * i, -0.0125 + 5e-3 * j, 0.003 + 5e-3 * k}, 1.5e-3 + 3e-4 * rng.uniform(), 2500.0, 0,
                      Vec3(rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2)));
    auto s = settings(5e-6);
    s.skin = 1e-4;
    s.execution.threads = 2;
    dem::DemSolver<> dem(p, glass_species(0.9), geometry::Column::box(0.03, 0.03, 0.03), s);
    auto held_of = [](std::uint64_t id) { return Vec3(1e-6 * static_cast<double>(id % 7), -2e-6, 3e-7 * static_cast<double>(id)); };
    auto mine_of = [](std::uint64_t id) { return Vec3(static_cast<double>(id), 0.5, -1.0); };
    const auto& q = dem.particles();
    std::vector<std::uint64_t> ids(q.id.begin(), q.id.end());
    std::vector<Vec3> mine(q.size());
    for (std::size_t i = 0; i < q.size(); ++i) {
        dem.set_external_force(i, held_of(q.id[i]));
        mine[i] = mine_of(q.id[i]);
    }
    auto follow = [&](std::span<const std::uint32_t> old_of_new) {
        particles::permute_rows(ids, old_of_new);
        particles::permute_rows(mine, old_of_new);
    };
    auto check_matched = [&] {
        REQUIRE(dem.external_forces().size() == q.size());
        std::size_t wrong = 0;
        for (std::size_t i = 0; i < q.size(); ++i)
            wrong += dem.external_forces()[i] != held_of(q.id[i]) || dem.external_force(i) != held_of(q.id[i]) ||
                     ids[i] != q.id[i] || mine[i] != mine_of(q.id[i]);
        CHECK(wrong == 0);
    };
    const auto sorts_at_start = dem.reorder_count();
    for (int r = 0; r < 10; ++r) {
        dem.run(40, follow);
        check_matched();
    }
    INFO("rebuilds " << dem.timings().rebuilds << ", re-sorts " << dem.reorder_count() - sorts_at_start);
    CHECK(dem.reorder_count() - sorts_at_start >= 3);
    const auto sorts = dem.reorder_count();
    dem.refresh(true, follow);  // a rebuild re-sorts (sort_every = 1)
    CHECK(dem.reorder_count() == sorts + 1);
    check_matched();
    dem.step(follow);
    check_matched();

    // The held forces are the DEM's restart state, under the name checkpoints always gave them;
    // the drag (the coupling's) is not.
    std::vector<std::string> names;
    auto record = [&](std::string_view name, auto&) { names.emplace_back(name); };
    dem.visit_state(record);
    CHECK(std::count(names.begin(), names.end(), "particles/fluid_force") == 1);
    CHECK(std::count(names.begin(), names.end(), "particles/drag_force") == 0);
}
