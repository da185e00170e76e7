// The run loop (coupling/run.hpp): which steps each observer sees, in which order, where a run
// stops, and that a run through it is the same as stepping the model by hand.
#include "coupling_test_util.hpp"
#include <grainflow/coupling/run.hpp>
#include <catch2/catch.hpp>
#include <string>
#include <vector>

using namespace grainflow;

namespace {

/// A model with nothing but the clock the run loop reads: dt_CFD = 0.01 s.
struct ClockModel {
    std::uint64_t steps = 0;
    int throw_at = -1;  // step() throws run_error when it reaches this step
    void step() {
        ++steps;
        if (static_cast<int>(steps) == throw_at) throw run_error("step " + std::to_string(steps) + " failed");
    }
    std::uint64_t coupling_steps() const { return steps; }
    double time() const { return 0.01 * static_cast<double>(steps); }
    double cfd_time_step() const { return 0.01; }
};

/// Records what it saw, into a log shared by several observers (so their order shows).
struct Recorder {
    std::string name;
    std::uint64_t interval;
    std::vector<std::string>* log;
    bool due(const coupling::RunPoint& at) const { return at.step % interval == 0 || at.at_end(); }
    void observe(const ClockModel& m, const coupling::RunPoint& at) {
        CHECK(at.step == m.coupling_steps());
        log->push_back(name + std::to_string(at.step));
    }
    void start(const ClockModel&, const coupling::RunPoint& at) { log->push_back(name + "start" + std::to_string(at.step)); }
    void finish(const ClockModel&, const coupling::RunPoint& at) { log->push_back(name + "end" + std::to_string(at.step)); }
};

}  // namespace

TEST_CASE("run: observers see their steps in the order given, counted from t = 0", "[run]") {
    ClockModel m;
    std::vector<std::string> log;
    Recorder a{"a", 2, &log}, b{"b", 3, &log};
    const auto last = coupling::run(m, {.end_time = 0.07}, a, b);
    CHECK(last.step == 7);
    CHECK(m.steps == 7);
    // Every 2 and every 3 steps, and both at the end (step 7), a before b at each step.
    const std::vector<std::string> expected{"astart0", "bstart0", "a2", "b3", "a4", "a6", "b6", "a7", "b7", "aend7", "bend7"};
    CHECK(log == expected);

    // Continued to 0.1 s: the intervals still count from t = 0 (a at 8 and 10, b at 9 and 10).
    log.clear();
    coupling::run(m, {.end_time = 0.1}, a, b);
    const std::vector<std::string> continued{"astart7", "bstart7", "a8", "b9", "a10", "b10", "aend10", "bend10"};
    CHECK(log == continued);
}

TEST_CASE("run: stop_at ends the call early, and checkpoints are written there and at the intervals", "[run]") {
    ClockModel m;
    std::vector<double> checkpoint_times;
    coupling::CheckpointObserver checkpoints(4, [&](const ClockModel&, const coupling::RunPoint& at) {
        checkpoint_times.push_back(at.time);
    });
    std::vector<std::uint64_t> series;
    auto every3 = coupling::every(3, [&](const ClockModel&, const coupling::RunPoint& at) { series.push_back(at.step); });
    const auto last = coupling::run(m, {.end_time = 0.2, .stop_at = 0.1}, every3, checkpoints);
    CHECK(last.step == 10);
    CHECK_FALSE(last.at_end());
    CHECK(last.at_last());
    CHECK(series == std::vector<std::uint64_t>{3, 6, 9});  // the end (step 20) is not reached
    REQUIRE(checkpoint_times.size() == 3);                 // at 4, 8 and the stop at 10
    CHECK(checkpoint_times.back() == Approx(0.1));
    CHECK(checkpoints.last_time() == Approx(0.1));
    // Interval 0: none at all, not even at the end.
    ClockModel m2;
    int calls = 0;
    coupling::CheckpointObserver none(0, [&](const ClockModel&, const coupling::RunPoint&) { ++calls; });
    coupling::run(m2, {.end_time = 0.05}, none);
    CHECK(calls == 0);
    CHECK(coupling::steps_per(m2, 0.0) == 0);
    CHECK(coupling::steps_per(m2, 0.001) == 1);  // at least one step
    CHECK(coupling::steps_per(m2, 0.025) == 3);  // the nearest step count (llround of 2.5)
}

// A model whose clock did not start at 0 (a bed the DEM settled for 0.005 s before the coupling).
struct LateClockModel : ClockModel {
    double time() const { return 0.005 + 0.01 * static_cast<double>(steps); }
};

TEST_CASE("run: a model whose clock starts after t = 0 still ends at the end time", "[run]") {
    LateClockModel m;
    std::vector<std::string> log;
    Recorder a{"a", 2, &log};
    const auto last = coupling::run(m, {.end_time = 0.035, .stop_at = 0.025}, a);
    CHECK(last.step == 2);  // stopped at 0.025 s, two steps from 0.005 s
    CHECK(last.end_step == 3);
    CHECK(last.time == Approx(0.025));
    const auto end = coupling::run(m, {.end_time = 0.035}, a);
    CHECK(end.step == 3);  // counted from t = 0 it would have run to step 4, 0.045 s
    CHECK(m.time() == Approx(0.035));
    CHECK(log == std::vector<std::string>{"astart0", "a2", "aend2", "astart2", "a3", "aend3"});
}

TEST_CASE("run: an end not after the model's time is refused, naming both", "[run]") {
    ClockModel m;
    m.steps = 5;
    std::vector<std::string> log;
    Recorder a{"a", 1, &log};
    CHECK_THROWS_WITH(coupling::run(m, {.end_time = 0.05}, a),
                      Catch::Contains("end time 0.05 s is not after the model's time 0.05 s"));
    CHECK_THROWS_WITH(coupling::run(m, {.end_time = 1.0, .stop_at = 0.02}, a),
                      Catch::Contains("stop time 0.02 s is not after the model's time 0.05 s"));
    CHECK(log.empty());
    CHECK(m.steps == 5);
}

TEST_CASE("run: an error in a step stops the run there; later observers do not see that step", "[run]") {
    ClockModel m;
    m.throw_at = 4;
    std::vector<std::string> log;
    Recorder a{"a", 1, &log};
    CHECK_THROWS_AS(coupling::run(m, {.end_time = 1.0}, a), run_error);
    CHECK(m.steps == 4);
    CHECK(log == std::vector<std::string>{"astart0", "a1", "a2", "a3"});
}

TEST_CASE("run: a coupled model run with observers is the model stepped by hand, bit for bit", "[run]") {
    using Model = cpl_test::Model<coupling::drag::DiFelice>;
    const auto column = geometry::Column::box(0.03, 0.03, 0.12);
    auto make = [&] {
        particles::ParticleSet bed = cpl_test::settled_box_bed();
        auto species = cpl_test::one_species(bed);
        dem::DemSolver<> dem(std::move(bed), std::move(species), column, {.time_step = 5e-6, .execution = {1}});
        auto fluid = fluid::make_vans_piso(fluid::Grid(column, {8, 8, 32}), media::water(), {.execution = {1}});
        return Model(std::move(dem), std::move(fluid), media::water(), {.superficial_velocity = 0.05});
    };
    Model by_hand = make(), run = make();
    for (int s = 0; s < 12; ++s) by_hand.step();
    coupling::HealthObserver health;
    std::vector<double> dp;
    auto pressure = coupling::every(5, [&](const Model& m, const coupling::RunPoint&) {
        dp.push_back(m.fluid().mean_pressure_at(0.0) - m.fluid().mean_pressure_at(0.1));
    });
    coupling::run_to(run, 12 * run.cfd_time_step(), health, pressure);
    REQUIRE(run.coupling_steps() == 12);
    CHECK(dp.size() == 3);  // steps 5, 10 and the end, 12
    CHECK(health.last().time == run.time());
    const auto &p = by_hand.particles(), &q = run.particles();
    REQUIRE(p.size() == q.size());
    for (std::size_t i = 0; i < p.size(); ++i) {
        CHECK(p.position[i] == q.position[i]);
        CHECK(p.velocity[i] == q.velocity[i]);
    }
    CHECK(by_hand.fluid().fields().pressure == run.fluid().fields().pressure);
}
