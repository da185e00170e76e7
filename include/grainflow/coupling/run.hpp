#pragma once
// The run loop of a coupled model: coupling steps up to an end, and after each step the
// observers that are due, in the order given (the health check first, so that nothing is
// written from a state that failed it). An observer says when it looks and what it does:
//
//   struct Printer {
//       bool due(const coupling::RunPoint& at) const { return at.step % 100 == 0; }
//       void observe(const Model& m, const coupling::RunPoint& at) { fmt::print("{}\n", at.time); }
//   };
//   coupling::HealthObserver health;                       // RunHealth after every step
//   coupling::ProgressReport progress(10.0);               // a line every 10 s of wall time
//   coupling::run_to(model, 0.5, health, progress, Printer{},
//                    coupling::every(20, [&](const Model& m, const coupling::RunPoint& at) { ... }));
//
// Steps are counted from t = 0 (the model's coupling_steps()), so a run continued from a
// checkpoint observes at the same steps as one that went straight through; the time of a step
// is the model's, and the run ends at the step nearest its end time from the model's time.
#include <grainflow/core/error.hpp>
#include <grainflow/coupling/health.hpp>
#include <fmt/core.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <cstdio>
#include <string>
#include <type_traits>
#include <utility>

namespace grainflow::coupling {

/// Where a run stands when its observers are called.
struct RunPoint {
    std::uint64_t step = 0;       ///< coupling steps taken since t = 0
    double time = 0.0;            ///< simulated time after them (s)
    std::uint64_t end_step = 0;   ///< the step at the run's end time
    std::uint64_t last_step = 0;  ///< the last step this call takes: end_step unless stopped earlier
    double end_time = 0.0;        ///< s
    /// The run's end: the step its end-of-run outputs belong to.
    bool at_end() const { return step == end_step; }
    /// The last step of this call (the end, or where the run is stopped to be continued).
    bool at_last() const { return step == last_step; }
};

/// What `run` needs of an observer: when it is due and what it does then. It may also have
/// `start(model, point)` (before the first step; point is the state the run starts from) and
/// `finish(model, point)` (after the last step).
template <class O, class Model>
concept RunObserver = requires(O& o, Model& model, const RunPoint& at) {
    { std::as_const(o).due(at) } -> std::convertible_to<bool>;
    o.observe(model, at);
};

/// Every `interval` coupling steps (counted from t = 0) and at the run's end; interval 0: never.
struct Interval {
    std::uint64_t interval = 1;
    bool due(const RunPoint& at) const { return interval > 0 && (at.step % interval == 0 || at.at_end()); }
};

/// The number of coupling steps nearest to `seconds` of simulated time, at least 1 (0 stays 0:
/// an observer that never runs by interval).
template <class Model>
std::uint64_t steps_per(const Model& model, double seconds) {
    if (seconds <= 0.0) return 0;
    return std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::llround(seconds / model.cfd_time_step())));
}

/// A callable observed at an Interval: f(model, point).
template <class F>
struct Periodic : Interval {
    F f;
    template <class Model>
    void observe(Model& model, const RunPoint& at) {
        f(model, at);
    }
};

/// `f(model, point)` every `interval` coupling steps and at the run's end.
template <class F>
Periodic<F> every(std::uint64_t interval, F f) {
    return Periodic<F>{{interval}, std::move(f)};
}

/// The run health check (health.hpp) after every coupling step: throws run_error naming the
/// culprit when a check fails. Its wall time is kept for the run's time split.
class HealthObserver {
public:
    explicit HealthObserver(HealthLimits limits = {}) : health_(limits) {}
    bool due(const RunPoint&) const { return true; }
    template <class Model>
    void observe(const Model& model, const RunPoint&) {
        const auto t0 = std::chrono::steady_clock::now();
        health_.check(model);
        wall_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    }
    const RunHealth& health() const { return health_; }
    const HealthReport& last() const { return health_.last(); }
    double wall_seconds() const { return wall_seconds_; }

private:
    RunHealth health_;
    double wall_seconds_ = 0.0;
};

/// Checkpoints: `write(model, point)` every `interval` coupling steps, at the run's end, and at
/// the last step of a call stopped before it (so that the run can be continued from there);
/// interval 0: none. `write` should write to a temporary and rename it (io/checkpoint.hpp does),
/// so that a run killed while writing keeps its previous checkpoint.
template <class Write>
class CheckpointObserver {
public:
    CheckpointObserver(std::uint64_t interval, Write write, double last_time = -1.0)
        : interval_(interval), write_(std::move(write)), last_time_(last_time) {}
    bool due(const RunPoint& at) const {
        return interval_ > 0 && (at.step % interval_ == 0 || at.at_end() || at.at_last());
    }
    template <class Model>
    void observe(Model& model, const RunPoint& at) {
        write_(model, at);
        last_time_ = at.time;
    }
    /// Simulated time of the last checkpoint written (or given at construction); < 0: none.
    double last_time() const { return last_time_; }

private:
    std::uint64_t interval_;
    Write write_;
    double last_time_;
};

/// No addition to the progress line.
struct NoProgressDetail {
    template <class Model>
    std::string operator()(const Model&) const {
        return {};
    }
};

/// A progress line on stdout every `wall_interval` seconds of wall time and at the last step:
/// simulated time, wall time, the estimated time to the end and the rate in simulated seconds
/// per wall hour (of this process's steps), then what `detail(model)` adds (if anything).
template <class Detail = NoProgressDetail>
class ProgressReport {
public:
    using clock = std::chrono::steady_clock;
    /// `wall_start`: where the wall time and the rate count from (default: the start of the run).
    explicit ProgressReport(double wall_interval = 10.0, Detail detail = {}, clock::time_point wall_start = clock::now())
        : wall_interval_(wall_interval), detail_(std::move(detail)), wall_start_(wall_start), last_(wall_start) {
        require_in_range("progress interval", wall_interval, 0.0, 1e9, false, "Give the wall seconds between lines");
    }
    template <class Model>
    void start(const Model& model, const RunPoint&) {
        start_time_ = model.time();
    }
    bool due(const RunPoint& at) const {
        return at.at_last() || std::chrono::duration<double>(clock::now() - last_).count() >= wall_interval_;
    }
    template <class Model>
    void observe(const Model& model, const RunPoint& at) {
        const auto now = clock::now();
        const double wall = std::chrono::duration<double>(now - wall_start_).count();
        const double rate = (at.time - start_time_) / wall * 3600.0;
        std::string line = fmt::format("  t = {:.4f} s of {:.4g} | wall {:.0f} s | ETA {:.0f} s | {:.3g} simulated s per "
                                       "wall hour",
                                       at.time, at.end_time, wall, (at.end_time - at.time) / std::max(rate, 1e-30) * 3600.0, rate);
        const std::string extra = detail_(model);
        if (!extra.empty()) line += " | " + extra;
        fmt::print("{}\n", line);
        std::fflush(stdout);
        last_ = now;
    }

private:
    double wall_interval_;
    Detail detail_;
    clock::time_point wall_start_, last_;
    double start_time_ = 0.0;
};

/// Where a run stops: the step of its end time, and optionally an earlier step at which this
/// call returns as if interrupted (the run is then continued from a checkpoint).
struct RunEnd {
    double end_time = 0.0;  ///< s
    double stop_at = 0.0;   ///< s; 0: run to the end
};

namespace detail {
template <class O, class Model>
void start_observer(O& o, Model& model, const RunPoint& at) {
    if constexpr (requires { o.start(model, at); }) o.start(model, at);
}
template <class O, class Model>
void finish_observer(O& o, Model& model, const RunPoint& at) {
    if constexpr (requires { o.finish(model, at); }) o.finish(model, at);
}
template <class O, class Model>
void observe_if_due(O& o, Model& model, const RunPoint& at) {
    if (std::as_const(o).due(at)) o.observe(model, at);
}
}  // namespace detail

/// The run's steps as `run` will take them: from the model's next step to the end (or stop).
/// Refuses an end that is not after the model's time, naming both.
template <class Model>
RunPoint plan_run(const Model& model, RunEnd end) {
    require_in_range("end time", end.end_time, 0.0, 1e9, true, "Give the simulated time to run to in s");
    RunPoint at;
    at.step = model.coupling_steps();
    at.time = model.time();
    at.end_time = end.end_time;
    // The steps left are counted from the model's time, not from t = 0: a model whose clock did
    // not start at 0 (a bed settled by the DEM before the coupling) still ends at end_time.
    auto step_at = [&](double t) -> std::uint64_t {
        const long long left = std::llround((t - at.time) / model.cfd_time_step());
        return left > 0 ? at.step + static_cast<std::uint64_t>(left) : at.step;
    };
    at.end_step = step_at(end.end_time);
    if (at.end_step <= at.step)
        grainflow::detail::fail("the end time {} s is not after the model's time {:.6g} s (coupling step {}): give a "
                                "later end time",
                                end.end_time, model.time(), at.step);
    at.last_step = at.end_step;
    if (end.stop_at > 0.0) {
        at.last_step = std::min(at.end_step, step_at(end.stop_at));
        if (at.last_step <= at.step)
            grainflow::detail::fail("the stop time {} s is not after the model's time {:.6g} s: give a later time, at "
                                    "most the end time {} s",
                                    end.stop_at, model.time(), end.end_time);
    }
    return at;
}

/// Steps `model` from its time to `end` (coupling steps of dt_CFD; the time left rounds to the
/// nearest step), calling after each step every observer that is due, in the order given.
/// An exception from the model or an observer (the health check's run_error) leaves the model
/// in the state it was thrown from. Returns the point of the last step taken.
template <class Model, class... Observers>
    requires(RunObserver<Observers, Model> && ...)
RunPoint run(Model& model, RunEnd end, Observers&... observers) {
    RunPoint at = plan_run(model, end);
    (detail::start_observer(observers, model, at), ...);
    while (at.step < at.last_step) {
        model.step();
        at.step = model.coupling_steps();
        at.time = model.time();
        (detail::observe_if_due(observers, model, at), ...);
    }
    (detail::finish_observer(observers, model, at), ...);
    return at;
}

/// `run` to `end_time` s with observers that may be temporaries.
template <class Model, class... Observers>
    requires(RunObserver<std::remove_cvref_t<Observers>, Model> && ...)
RunPoint run_to(Model& model, double end_time, Observers&&... observers) {
    return run(model, RunEnd{end_time}, observers...);
}

}  // namespace grainflow::coupling
