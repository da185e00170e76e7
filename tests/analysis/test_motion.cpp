#include <catch2/catch.hpp>
#include <grainflow/analysis/msd.hpp>
#include <grainflow/analysis/profiles.hpp>
#include <grainflow/core/random.hpp>
#include <cmath>
#include <fstream>
#include <numeric>
#include <string>

using namespace grainflow;

namespace {
// n particles, species alternating 0/1, at x0_i = (i mm, 0, 10 mm).
particles::ParticleSet line_of_particles(int n) {
    particles::ParticleSet p;
    for (int i = 0; i < n; ++i) p.add({1e-3 * i, 0.0, 0.01}, i % 2 ? 2e-3 : 1.5e-3, 2230.0, i % 2);
    return p;
}
Vec3 x0(std::uint64_t id) { return {1e-3 * double(id), 0.0, 0.01}; }
// Prescribed motion: species 0 moves with speed a_i = 0.01 (1 + id/n) along x; species 1 along a
// circle of radius R about its start (|x - x0| = 2 R sin(w t / 2)).
Vec3 motion(std::uint64_t id, double t) {
    if (id % 2 == 0) return x0(id) + Vec3(0.01 * (1.0 + double(id) / 40.0) * t, 0.0, 0.0);
    const double r = 5e-3, w = 2.0;
    return x0(id) + Vec3(r * std::cos(w * t) - r, r * std::sin(w * t), 0.0);
}
void move_to(particles::ParticleSet& p, double t) {
    for (std::size_t i = 0; i < p.size(); ++i) p.position[i] = motion(p.id[i], t);
}
void shuffle(particles::ParticleSet& p, std::uint64_t seed) {
    std::vector<std::uint32_t> order(p.size());
    std::iota(order.begin(), order.end(), 0u);
    Random rng(seed);
    for (std::size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[rng.next() % i]);
    p.permute(order);
}
}  // namespace

TEST_CASE("MSD per species on prescribed motions, independent of array order") {
    const int n = 40;
    auto p = line_of_particles(n);
    analysis::MeanSquareDisplacement msd;
    msd.sample(0.0, p);
    for (double t : {0.5, 1.0, 2.5}) {
        move_to(p, t);
        shuffle(p, std::uint64_t(t * 10));  // the solver re-sorts between samples
        msd.sample(t, p);
        // Species 0: mean of (a_i t)^2; species 1: (2 R sin(w t / 2))^2 for all.
        double s0 = 0.0;
        for (int id = 0; id < n; id += 2) s0 += std::pow(0.01 * (1.0 + id / 40.0) * t, 2);
        s0 /= n / 2;
        const double s1 = std::pow(2 * 5e-3 * std::sin(t), 2);
        const auto& smp = msd.samples().back();
        CHECK(smp.time == t);
        CHECK(smp.msd[0] == Approx(s0).epsilon(1e-12));
        CHECK(smp.msd[1] == Approx(s1).epsilon(1e-10));
        CHECK(smp.count[0] == 20);
        CHECK(smp.count[1] == 20);
    }
    CHECK(msd.samples().front().msd[0] == 0.0);
    CHECK(msd.final_msd(1) == Approx(std::pow(2 * 5e-3 * std::sin(2.5), 2)).epsilon(1e-10));
    CHECK(msd.reference_time() == 0.0);
    CHECK(msd.species_count() == 2);

    // A lost particle is left out; the count says so.
    particles::ParticleSet q;
    for (std::size_t i = 0; i < p.size(); ++i)
        if (p.id[i] != 4) q.add(p.position[i], p.radius[i], 2230.0, p.species[i]);
    for (std::size_t i = 0, k = 0; i < p.size(); ++i)
        if (p.id[i] != 4) q.id[k++] = p.id[i];
    msd.sample(3.0, q);
    CHECK(msd.samples().back().count[0] == 19);

    const std::string path = std::string(GRAINFLOW_BINARY_DIR) + "/test_output/msd.csv";
    msd.write_csv(path);
    std::ifstream in(path);
    std::string header;
    std::getline(in, header);
    CHECK(header == "time_s,msd_species_0_m2,msd_species_1_m2");
    int rows = 0;
    for (std::string line; std::getline(in, line);) ++rows;
    CHECK(rows == 5);
}

TEST_CASE("trajectories follow chosen ids through permutations; absent ids are NaN") {
    auto p = line_of_particles(20);
    analysis::Trajectories traj({3, 8, 999});
    for (double t : {0.0, 0.3, 0.6, 0.9}) {
        move_to(p, t);
        shuffle(p, std::uint64_t(7 + t * 10));
        traj.sample(t, p);
    }
    REQUIRE(traj.times().size() == 4);
    for (std::size_t s = 0; s < 4; ++s) {
        const double t = traj.times()[s];
        CHECK((traj.path(0)[s] - motion(3, t)).norm() < 1e-15);
        CHECK((traj.path(1)[s] - motion(8, t)).norm() < 1e-15);
        CHECK(std::isnan(traj.path(2)[s].x()));
    }
    const std::string path = std::string(GRAINFLOW_BINARY_DIR) + "/test_output/trajectories.csv";
    traj.write_csv(path);
    std::ifstream in(path);
    std::string header;
    std::getline(in, header);
    CHECK(header == "time_s,id,x_m,y_m,z_m");
}

TEST_CASE("radial profile of time-averaged axial velocity in annular bins") {
    // v_z(r) = 0.1 (1 - 2 r^2 / R^2): up in the core, down at the wall. Particles at bin centres at
    // several angles; the velocity alternates +-0.05 about v_z(r) between samples, so the time mean
    // is v_z(r).
    const double R = 0.07;
    analysis::RadialProfile prof({.r_max = R, .bins = 7, .t_start = 1.0, .t_end = 2.25});
    particles::ParticleSet p;
    for (int k = 0; k < 7; ++k)
        for (int a = 0; a < 6; ++a) {
            const double r = (k + 0.5) * R / 7, phi = a * M_PI / 3;
            p.add({r * std::cos(phi), r * std::sin(phi), 0.05}, 1.5e-3, 2230.0, 0);
        }
    auto vz = [&](double r) { return 0.1 * (1 - 2 * r * r / (R * R)); };
    for (int s = 0; s < 10; ++s) {
        const double t = 0.25 * s;  // t = 0 ... 0.75 are outside the window [1, 2.25]
        for (std::size_t i = 0; i < p.size(); ++i)
            p.velocity[i] = Vec3(0, 0, vz(std::hypot(p.position[i].x(), p.position[i].y())) + (s % 2 ? 0.05 : -0.05));
        prof.sample(t, p);
    }
    CHECK(prof.samples() == 6);  // t = 1, 1.25, ..., 2.25
    for (std::size_t k = 0; k < 7; ++k) {
        CHECK(prof.count(k) == 36);
        CHECK(prof.bin_centre(k) == Approx((k + 0.5) * R / 7));
        CHECK(prof.mean_axial_velocity(k) == Approx(vz(prof.bin_centre(k))).margin(1e-14));
    }
    CHECK(prof.mean_axial_velocity(0) > 0.0);
    CHECK(prof.mean_axial_velocity(6) < 0.0);
}

TEST_CASE("axial profile of the RMS axial velocity fluctuation in height bins") {
    // In height bin k the particles' v_z is m_k + a_k and m_k - a_k on alternate samples (and
    // across particles), so the RMS fluctuation sqrt(<v^2> - <v>^2) is a_k exactly.
    analysis::AxialProfile prof({.z_min = 0.0, .z_max = 0.1, .bins = 5, .t_start = 0.0, .t_end = 10.0});
    particles::ParticleSet p;
    for (int k = 0; k < 5; ++k)
        for (int j = 0; j < 8; ++j) p.add({0.001 * j, 0.0, 0.02 * k + 0.01}, 1.5e-3, 2230.0, 0);
    p.add({0.0, 0.0, 0.5}, 1.5e-3, 2230.0, 0);  // above the range: ignored
    auto a = [](int k) { return 0.01 * (k + 1); };
    auto m = [](int k) { return 0.2 - 0.05 * k; };
    for (int s = 0; s < 6; ++s) {
        for (std::size_t i = 0; i + 1 < p.size(); ++i) {
            const int k = int(i / 8);
            const double sign = ((i + s) % 2) ? 1.0 : -1.0;
            p.velocity[i] = Vec3(0, 0, m(k) + sign * a(k));
        }
        prof.sample(0.1 * s, p);
    }
    for (int k = 0; k < 5; ++k) {
        CHECK(prof.count(k) == 48);
        CHECK(prof.rms_fluctuation(k) == Approx(a(k)).epsilon(1e-12));
        CHECK(prof.mean_axial_velocity(k) == Approx(m(k)).margin(1e-12));
    }
    const std::string path = std::string(GRAINFLOW_BINARY_DIR) + "/test_output/axial.csv";
    prof.write_csv(path);
    std::ifstream in(path);
    std::string header;
    std::getline(in, header);
    CHECK(header == "z_lo_m,z_hi_m,z_centre_m,count,mean_axial_velocity_m_s,rms_axial_velocity_fluctuation_m_s");
    CHECK_THROWS_WITH(analysis::AxialProfile({.z_min = 0.1, .z_max = 0.0}), Catch::Contains("[0.1, 0] m is empty"));
}
