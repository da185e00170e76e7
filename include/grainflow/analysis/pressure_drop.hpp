#pragma once
// Pressure drop from the inlet to the bed surface, cross-section averaged, with its time
// statistics over a window.
#include <grainflow/analysis/csv.hpp>
#include <grainflow/concepts/analyser.hpp>
#include <grainflow/core/error.hpp>
#include <cmath>
#include <limits>
#include <vector>

namespace grainflow::analysis {

/// dP(t) = <p>(z_inlet) - <p>(z_surface), <p>(z) the open-area weighted mean pressure of the
/// cross-section at height z (the fluid solver's `mean_pressure_at`, linear between layer
/// centres), z_surface the bed height of the same instant. The pressure excludes the hydrostatic
/// part, so dP is the frictional drop the bed's weight balances (bed weight per area minus
/// buoyancy at full fluidization).
///
/// Statistics over the window t_start <= t <= t_end (the study: t = 8-20 s at 3 Umf):
///     mean   = 1/n sum dP_i
///     std    = sqrt(1/(n - 1) sum (dP_i - mean)^2)   (sample standard deviation)
///     relative fluctuation = std / |mean|            (the study's 1.10 % in water, 31.88 % in air)
/// Every call of `sample` is kept (two doubles per sample), so the CSV is the whole series.
class PressureDrop {
public:
    static constexpr std::string_view name = "pressure_drop";

    struct Params {
        double t_start = 0.0;
        double t_end = INFINITY;
    };

    PressureDrop() : PressureDrop(Params{}) {}
    explicit PressureDrop(Params p) : p_(p) {
        if (!(p.t_end >= p.t_start))
            grainflow::detail::fail("pressure drop window [{}, {}] s is empty; give t_start <= t_end", p.t_start,
                                    p.t_end);
    }

    /// dP between the inlet (z_inlet) and the bed surface z_surface of a fluid solver that has
    /// `mean_pressure_at(z)` (Pa).
    template <class Fluid>
    static double measure(const Fluid& fluid, double z_inlet, double z_surface) {
        return fluid.mean_pressure_at(z_inlet) - fluid.mean_pressure_at(z_surface);
    }

    /// Records dP (Pa) and the bed surface height (m) at `time` (s).
    void sample(double time, double pressure_drop, double bed_height) {
        if (!std::isfinite(pressure_drop))
            grainflow::detail::fail("pressure drop {} Pa at t = {} s is not finite", pressure_drop, time);
        times_.push_back(time);
        dp_.push_back(pressure_drop);
        height_.push_back(bed_height);
    }
    /// Measures and records in one call.
    template <class Fluid>
    double sample(double time, const Fluid& fluid, double z_inlet, double z_surface) {
        const double dp = measure(fluid, z_inlet, z_surface);
        sample(time, dp, z_surface);
        return dp;
    }

    const Params& params() const { return p_; }
    const std::vector<double>& times() const { return times_; }
    const std::vector<double>& values() const { return dp_; }

    /// Samples in the window.
    std::size_t count() const {
        std::size_t n = 0;
        for (double t : times_) n += in_window(t);
        return n;
    }
    /// Mean dP over the window (Pa); NaN without a sample.
    double mean() const {
        double s = 0.0;
        std::size_t n = 0;
        for (std::size_t i = 0; i < times_.size(); ++i)
            if (in_window(times_[i])) {
                s += dp_[i];
                ++n;
            }
        return n ? s / static_cast<double>(n) : std::numeric_limits<double>::quiet_NaN();
    }
    /// Sample standard deviation over the window (Pa); 0 for one sample, NaN for none.
    double std_dev() const {
        const double m = mean();
        if (!std::isfinite(m)) return m;
        double s = 0.0;
        std::size_t n = 0;
        for (std::size_t i = 0; i < times_.size(); ++i)
            if (in_window(times_[i])) {
                s += (dp_[i] - m) * (dp_[i] - m);
                ++n;
            }
        return n > 1 ? std::sqrt(s / static_cast<double>(n - 1)) : 0.0;
    }
    /// std / |mean| (dimensionless); NaN when the mean is 0 or undefined.
    double relative_fluctuation() const {
        const double m = mean();
        return std::isfinite(m) && m != 0.0 ? std_dev() / std::abs(m) : std::numeric_limits<double>::quiet_NaN();
    }

    /// Columns: time_s,pressure_drop_pa,bed_height_m,in_window (1 inside the averaging window).
    void write_csv(const std::filesystem::path& path) const {
        detail::CsvFile f(path, "time_s,pressure_drop_pa,bed_height_m,in_window");
        for (std::size_t i = 0; i < times_.size(); ++i)
            f << times_[i] << ',' << dp_[i] << ',' << height_[i] << ',' << (in_window(times_[i]) ? 1 : 0) << '\n';
        f.close();
    }

    /// Restart state (core/state.hpp): the recorded series (times, dP, bed heights); the window
    /// statistics are computed from it.
    template <class V>
    void visit_state(V&& v) {
        v("times", times_);
        v("pressure_drop", dp_);
        v("bed_height", height_);
    }
    /// After visit_state restored the state: checks that the series pair up.
    void after_restore() {
        if (dp_.size() != times_.size() || height_.size() != times_.size())
            grainflow::detail::fail("pressure drop: the checkpoint holds {} times, {} pressure drops and {} bed "
                                    "heights: it is damaged",
                                    times_.size(), dp_.size(), height_.size());
    }

private:
    bool in_window(double t) const { return t >= p_.t_start - 1e-12 && t <= p_.t_end + 1e-12; }

    Params p_;
    std::vector<double> times_, dp_, height_;
};

static_assert(Analyser<PressureDrop>);

}  // namespace grainflow::analysis
