// Checkpoint and restart of the coupled model: a run continued from a checkpoint by a freshly
// built model is bitwise the run that went straight through (same thread count), and a
// checkpoint that fails while being written leaves the previous one usable.
#include "coupling_test_util.hpp"
#include <grainflow/io/checkpoint.hpp>
#include <grainflow/core/random.hpp>
#include <catch2/catch.hpp>
#include <fstream>
#include <cstring>
#include <filesystem>
#include <map>
#include <span>

using namespace grainflow;
using cpl_test::Model;

namespace {

using RestartModel = Model<coupling::drag::DiFelice>;

std::filesystem::path scratch(const std::string& name) {
    auto d = std::filesystem::path(GRAINFLOW_BINARY_DIR) / "test_coupling_scratch" / name;
    std::filesystem::remove_all(d);
    std::filesystem::create_directories(d);
    return d;
}

/// The settled box bed, stirred (random velocities up to 0.1 m/s) so that the Verlet list is
/// rebuilt and the particles re-sorted within a few coupling steps, with a thin skin.
RestartModel make_model(coupling::FluidSampling sampling = coupling::FluidSampling::mapping_weights) {
    particles::ParticleSet bed = cpl_test::settled_box_bed();
    Random rng(7);
    for (auto& v : bed.velocity) v = Vec3(rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1));
    const auto column = geometry::Column::box(0.03, 0.03, 0.12);
    dem::DemSettings ds;
    ds.time_step = 5e-6;
    ds.skin = 5e-5;
    ds.execution.threads = 2;
    auto species = cpl_test::one_species(bed);
    dem::DemSolver<> dem(std::move(bed), std::move(species), column, ds);
    const fluid::PisoSettings piso{.execution = ds.execution};
    return RestartModel(std::move(dem), fluid::make_vans_piso(fluid::Grid(column, {8, 8, 32}), media::water(), piso),
                        media::water(), {.superficial_velocity = 0.08, .fluid_sampling = sampling});
}

template <class T, class A>
bool bitwise_equal(const std::vector<T, A>& a, const std::vector<T, A>& b) {
    return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}
bool bitwise_equal(std::span<const Vec3> a, std::span<const Vec3> b) {
    return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(Vec3)) == 0);
}

void require_same_state(RestartModel& a, RestartModel& b) {
    REQUIRE(a.time() == b.time());
    REQUIRE(a.coupling_steps() == b.coupling_steps());
    REQUIRE(a.dem().step_count() == b.dem().step_count());
    auto& pa = a.dem().particles();
    auto& pb = b.dem().particles();
    pa.for_each_field([&](const char* name, const auto& field) {
        bool same = false;
        pb.for_each_field([&](const char* other, const auto& f2) {
            if constexpr (std::is_same_v<std::decay_t<decltype(field)>, std::decay_t<decltype(f2)>>)
                if (std::strcmp(name, other) == 0) same = bitwise_equal(field, f2);
        });
        INFO("particle field " << name);
        CHECK(same);
    });
    // The fluid's forces, held outside the particle set: the DEM's and the coupling's.
    CHECK(bitwise_equal(a.dem().external_forces(), b.dem().external_forces()));
    CHECK(bitwise_equal(a.drag_forces(), b.drag_forces()));
    const auto& fa = a.fluid().fields();
    const auto& fb = b.fluid().fields();
    CHECK(bitwise_equal(fa.pressure, fb.pressure));
    CHECK(bitwise_equal(fa.u, fb.u));
    CHECK(bitwise_equal(fa.v, fb.v));
    CHECK(bitwise_equal(fa.w, fb.w));
    CHECK(bitwise_equal(fa.void_fraction, fb.void_fraction));
    CHECK(bitwise_equal(fa.void_fraction_old, fb.void_fraction_old));
    CHECK(bitwise_equal(fa.flux_z, fb.flux_z));
    CHECK(bitwise_equal(a.dem().neighbor_list().partners, b.dem().neighbor_list().partners));
    CHECK(a.fluid().last_stats().pressure_iterations == b.fluid().last_stats().pressure_iterations);
}

void save(RestartModel& m, const std::filesystem::path& path) {
    io::write_checkpoint(path, [&](io::StateWriter& w) { m.visit_state(w); });
}
void load(RestartModel& m, const std::filesystem::path& path) {
    io::read_checkpoint(path, [&](io::StateReader& r) { m.visit_state(r); });
    m.after_restore();
}

}  // namespace

TEST_CASE("restart: N coupling steps, checkpoint, a fresh model restored runs N more bitwise as 2N straight") {
    const int n = 4;
    const auto dir = scratch("restart_round_trip");
    RestartModel straight = make_model();
    for (int s = 0; s < 2 * n; ++s) straight.step();

    RestartModel first = make_model();
    for (int s = 0; s < n; ++s) first.step();
    const auto rebuilds_at_checkpoint = first.dem().timings().rebuilds;
    save(first, dir / "checkpoint.h5");

    RestartModel resumed = make_model();  // built from the initial bed, then overwritten
    load(resumed, dir / "checkpoint.h5");
    REQUIRE(resumed.time() == first.time());
    REQUIRE(resumed.coupling_steps() == static_cast<std::uint64_t>(n));
    const auto rebuilds_before = resumed.dem().timings().rebuilds;
    for (int s = 0; s < n; ++s) resumed.step();
    // The restarted half rebuilt and re-sorted the list: the histories' carry-over is covered.
    INFO("rebuilds in the first half " << rebuilds_at_checkpoint << ", after the restart "
                                       << resumed.dem().timings().rebuilds - rebuilds_before);
    REQUIRE(resumed.dem().timings().rebuilds - rebuilds_before > 0);
    require_same_state(straight, resumed);
    // And the tangential histories are in use (some contacts slid or stuck with a history).
    std::size_t with_history = 0;
    for (const auto& h : resumed.dem().neighbor_list().history) with_history += h.shear.squaredNorm() > 0.0;
    CHECK(with_history > 0);
}

TEST_CASE("the held fluid force (the DEM's) and the drag (the coupling's) stay with their particles through the "
          "DEM's re-sorts and a checkpoint") {
    // With trilinear sampling the fluid force is drag - V grad p(x) - rho_f V g with grad p read
    // at the particle's position at the coupling, from the fluid as the step left it: so the
    // force the DEM holds and the coupling's drag of one particle, matched by index after the
    // step's re-sorts, must differ by exactly that, at the position that particle (by id) had.
    RestartModel m = make_model(coupling::FluidSampling::trilinear);
    const double rho_f = m.medium().density;
    const Vec3 g = m.dem().settings().gravity;
    int resorted_steps = 0;
    for (int s = 0; s < 6; ++s) {
        std::map<std::uint64_t, Vec3> at_coupling;  // positions by id as the step's forces see them
        for (std::size_t i = 0; i < m.particles().size(); ++i) at_coupling[m.particles().id[i]] = m.particles().position[i];
        const auto sorts = m.dem().reorder_count();
        m.step();
        resorted_steps += m.dem().reorder_count() > sorts;
        const auto& p = m.particles();
        const auto fluid = m.dem().external_forces();
        const auto drag = m.drag_forces();
        REQUIRE(fluid.size() == p.size());
        REQUIRE(drag.size() == p.size());
        double worst = 0.0, scale = 0.0;
        for (std::size_t i = 0; i < p.size(); ++i) {
            const double v = sphere_volume(p.radius[i]);
            const Vec3 rest = -v * m.fluid().pressure_gradient_at(at_coupling.at(p.id[i])) - rho_f * v * g;
            worst = std::max(worst, (fluid[i] - drag[i] - rest).norm());
            scale = std::max(scale, drag[i].norm());
        }
        INFO("step " << s << ": largest drag " << scale << " N, largest mismatch " << worst << " N");
        CHECK(scale > 0.0);
        CHECK(worst <= 1e-12 * scale);
    }
    INFO("coupling steps whose DEM run re-sorted the particles: " << resorted_steps);
    REQUIRE(resorted_steps >= 2);

    // A checkpoint holds both, in the particles' order, under the names checkpoints always had.
    const auto dir = scratch("forces_round_trip");
    save(m, dir / "checkpoint.h5");
    {
        io::read_checkpoint(dir / "checkpoint.h5", [&](io::StateReader& r) {
            CHECK(r.has("dem/particles/fluid_force"));
            CHECK(r.has("dem/particles/drag_force"));
        });
    }
    RestartModel resumed = make_model(coupling::FluidSampling::trilinear);
    load(resumed, dir / "checkpoint.h5");
    CHECK(bitwise_equal(resumed.particles().id, m.particles().id));
    CHECK(bitwise_equal(resumed.dem().external_forces(), m.dem().external_forces()));
    CHECK(bitwise_equal(resumed.drag_forces(), m.drag_forces()));
    // A re-sort outside step() leaves the drag behind: asking for it then is refused, until the
    // next step computes it afresh in the new order.
    resumed.dem().refresh(true);
    REQUIRE(resumed.dem().reorder_count() > 0);
    CHECK_THROWS_WITH(resumed.drag_forces(), Catch::Contains("re-sorted its particles"));
    resumed.step();
    CHECK(resumed.drag_forces().size() == resumed.particles().size());
}

TEST_CASE("restart: a checkpoint that fails while being written leaves the previous one usable") {
    const auto dir = scratch("restart_interrupted");
    const auto path = dir / "checkpoint.h5";
    RestartModel m = make_model();
    m.step();
    save(m, path);
    const double t_saved = m.time();
    m.step();
    // The second checkpoint dies half way (the state of the fluid is never written).
    int written = 0;
    REQUIRE_THROWS_WITH(io::write_checkpoint(path,
                                             [&](io::StateWriter& w) {
                                                 state::visit_nested(w, "dem", m.dem());
                                                 ++written;
                                                 throw run_error("simulated crash while writing");
                                             }),
                        Catch::Contains("simulated crash"));
    REQUIRE(written == 1);
    // A process killed mid-write leaves its temporary behind: it must not be mistaken for the checkpoint.
    { std::ofstream(path.string() + ".tmp.99999") << "half a file"; }
    for (const auto& e : std::filesystem::directory_iterator(dir))
        if (e.path().filename().string().find(".tmp.") != std::string::npos) CHECK(e.path().filename() == "checkpoint.h5.tmp.99999");
    RestartModel resumed = make_model();
    load(resumed, path);
    CHECK(resumed.time() == t_saved);
    CHECK(resumed.coupling_steps() == 1);
    resumed.step();
    require_same_state(m, resumed);
}

TEST_CASE("restart: a checkpoint of another grid or a file that is not a checkpoint is refused by name") {
    const auto dir = scratch("restart_mismatch");
    RestartModel m = make_model();
    m.step();
    save(m, dir / "checkpoint.h5");

    const auto column = geometry::Column::box(0.03, 0.03, 0.12);
    particles::ParticleSet bed = cpl_test::settled_box_bed();
    dem::DemSolver<> dem(bed, cpl_test::one_species(bed), column, {});
    RestartModel other(std::move(dem), fluid::make_vans_piso(fluid::Grid(column, {6, 6, 24}), media::water()),
                       media::water(), {.superficial_velocity = 0.08});
    REQUIRE_THROWS_WITH(load(other, dir / "checkpoint.h5"), Catch::Contains("another grid"));

    { std::ofstream(dir / "not_a_checkpoint.h5") << "x,y,z\n"; }
    RestartModel fresh = make_model();
    REQUIRE_THROWS_WITH(load(fresh, dir / "not_a_checkpoint.h5"), Catch::Contains("not an HDF5 file"));
    REQUIRE_THROWS_WITH(load(fresh, dir / "missing.h5"), Catch::Contains("no such file"));
}

TEST_CASE("inlet ramp: Us rises linearly over the ramp time, then holds; the inlet flux follows") {
    particles::ParticleSet bed = cpl_test::settled_box_bed();
    auto species = cpl_test::one_species(bed);
    const auto column = geometry::Column::box(0.03, 0.03, 0.12);
    dem::DemSolver<> dem(std::move(bed), std::move(species), column, {});
    coupling::CouplingSettings cs;
    cs.superficial_velocity = 0.08;
    cs.inlet_ramp_time = 0.001;  // 5 coupling steps of 2e-4 s
    RestartModel m(std::move(dem), fluid::make_vans_piso(fluid::Grid(column, {8, 8, 32}), media::water()),
                   media::water(), cs);
    CHECK(m.inlet_velocity_at(0.0) == 0.0);
    CHECK(m.inlet_velocity_at(0.0005) == Approx(0.04));
    CHECK(m.inlet_velocity_at(0.002) == 0.08);
    const double area = 0.03 * 0.03;
    for (int s = 1; s <= 7; ++s) {
        m.step();
        const double expected = 0.08 * std::min(1.0, s * 2e-4 / 0.001);
        INFO("coupling step " << s);
        CHECK(m.fluid().last_stats().inlet_flux == Approx(expected * area).epsilon(1e-9));
    }
    coupling::CouplingSettings bad = cs;
    bad.inlet_ramp_time = -1.0;
    CHECK_THROWS_WITH(bad.validate(), Catch::Contains("inlet ramp time"));
}
