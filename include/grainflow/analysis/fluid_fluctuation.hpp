#pragma once
// RMS axial fluid velocity fluctuation on the vertical mid-plane (the reference study's measure
// of flow unsteadiness).
#include <grainflow/analysis/csv.hpp>
#include <grainflow/analysis/mid_plane.hpp>
#include <grainflow/analysis/profiles.hpp>
#include <grainflow/concepts/analyser.hpp>
#include <grainflow/core/error.hpp>
#include <cmath>
#include <limits>
#include <vector>

namespace grainflow::analysis {

/// The study's
///     u'_fz = 1/N_c sum_{c=1}^{N_c} sqrt( 1/N_t sum_{t=t_bs}^{t_es} [u_fz(c, t) - mean_t u_fz(c)]^2 ),
/// the per-cell RMS of the axial interstitial fluid velocity over the sampled instants (population
/// variance, 1/N_t), averaged over the N_c cells of the vertical mid-plane (`PlaneSpec`; the
/// study: 5-20 s at 1 s intervals). u_fz(c, t) is the cell-centred axial velocity (mean of the
/// cell's two z faces).
///
/// Sampling: an instant is taken at the first `sample` call with time >= t_start, then at the
/// first call at or after each further `interval` (0: every call) until t_end. Cost per instant:
/// one pass over the plane's cells (O(nx nz)); the running moments are Welford's.
class FluidVelocityFluctuation {
public:
    static constexpr std::string_view name = "fluid_velocity_fluctuation";

    struct Params {
        double t_start = 0.0;
        double t_end = INFINITY;
        double interval = 0.0;  ///< seconds between sampled instants; 0: every call
        PlaneSpec plane{};
    };

    FluidVelocityFluctuation(const fluid::Grid& grid, Params p) : p_(p), cells_(detail::plane_cells(grid, p.plane)) {
        if (!(p.t_end >= p.t_start))
            grainflow::detail::fail("fluid velocity fluctuation window [{}, {}] s is empty; give t_start <= t_end",
                                    p.t_start, p.t_end);
        require_in_range("fluid velocity fluctuation sampling interval", p.interval, 0.0, INFINITY, false,
                         "Give the seconds between sampled instants (0: every call)");
        moments_.resize(cells_.size());
        next_ = p.t_start;
    }

    bool due(double time) const { return time >= next_ - 1e-12 && time <= p_.t_end + 1e-12; }

    /// Samples the axial velocity of every plane cell when an instant is due. The fluid solver
    /// must give `cell_velocity(i, j, k)`.
    template <class Fluid>
    void sample(double time, const Fluid& fluid) {
        if (!due(time)) return;
        for (std::size_t c = 0; c < cells_.size(); ++c)
            moments_[c].add(fluid.cell_velocity(cells_[c].i, cells_[c].j, cells_[c].k).z());
        times_.push_back(time);
        // The next instant: the first multiple of the interval after this one (a late call does
        // not shift the schedule).
        if (p_.interval > 0.0) {
            while (next_ <= time + 1e-12) next_ += p_.interval;
        } else {
            next_ = time;
        }
    }

    /// u'_fz (m/s); NaN before any instant.
    double value() const {
        if (times_.empty()) return std::numeric_limits<double>::quiet_NaN();
        double s = 0.0;
        for (const auto& m : moments_) s += std::sqrt(m.variance());
        return s / static_cast<double>(moments_.size());
    }
    std::size_t instants() const { return times_.size(); }
    std::size_t cells() const { return cells_.size(); }
    const std::vector<double>& times() const { return times_; }
    double cell_rms(std::size_t c) const { return std::sqrt(moments_.at(c).variance()); }
    double cell_mean(std::size_t c) const { return moments_.at(c).mean; }

    /// One row per plane cell: s_m (in-plane coordinate), z_m, open_fraction, instants,
    /// mean_axial_velocity_m_s, rms_axial_velocity_fluctuation_m_s. The plane average u'_fz is
    /// `value()` (the programs put it into summary.json).
    void write_csv(const std::filesystem::path& path) const {
        detail::CsvFile f(path, "s_m,z_m,open_fraction,instants,mean_axial_velocity_m_s,rms_axial_velocity_fluctuation_m_s");
        for (std::size_t c = 0; c < cells_.size(); ++c)
            f << cells_[c].s << ',' << cells_[c].z << ',' << cells_[c].open_fraction << ',' << moments_[c].n << ','
              << moments_[c].mean << ',' << cell_rms(c) << '\n';
        f.close();
    }

    /// Restart state (core/state.hpp): the running moments of every plane cell, the sampled
    /// instants and the time of the next one. The plane's cells come from the grid and Params.
    template <class V>
    void visit_state(V&& v) {
        v("moments", moments_);
        v("times", times_);
        v("next_time", next_);
    }
    /// After visit_state restored the state: checks the cell count against the plane.
    void after_restore() {
        if (moments_.size() != cells_.size())
            grainflow::detail::fail("fluid velocity fluctuation: the checkpoint holds {} plane cells, this grid and "
                                    "plane have {}; restart with the grid and plane of the run that wrote it",
                                    moments_.size(), cells_.size());
    }

private:
    Params p_;
    std::vector<detail::PlaneCell> cells_;
    std::vector<detail::RunningMoments> moments_;
    std::vector<double> times_;
    double next_ = 0.0;
};

static_assert(Analyser<FluidVelocityFluctuation>);

}  // namespace grainflow::analysis
