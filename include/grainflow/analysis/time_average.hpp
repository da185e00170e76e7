#pragma once
// Time-averaged fields on the fluid grid over an averaging window: the mean void fraction, the
// mean fluid and solids velocities and their RMS fluctuations per cell, as the study's
// time-averaged maps show them. The HDF5/XDMF writer is analysis/time_average_output.hpp.
#include <grainflow/analysis/csv.hpp>
#include <grainflow/concepts/analyser.hpp>
#include <grainflow/core/error.hpp>
#include <grainflow/core/types.hpp>
#include <grainflow/fluid/grid.hpp>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

namespace grainflow::analysis {

/// Per cell c over the N sampled instants t of the window:
///   void fraction       <af>_c = 1/N sum_t af(c, t)
///   fluid velocity      <u>_c = 1/N sum_t u(c, t), u'_c,a = sqrt(<u_a^2>_c - <u_a>_c^2) per component a
///   solids velocity     weighted by the solids fraction (1 - af), so that instants without solid
///                       in the cell do not pull the mean to zero:
///                       <v>_c = sum_t (1 - af) v / sum_t (1 - af),
///                       v'_c,a = sqrt(sum_t (1 - af) v_a^2 / sum_t (1 - af) - <v_a>_c^2)
/// with u the cell-centred interstitial fluid velocity and v the mapped mean particle velocity of
/// the cell (the mapping's, void_fraction::ParticleMapping::particle_velocity). A cell that
/// never held solid has <v> = v' = 0 (its mean solids fraction, 1 - <af>, says so).
///
/// Sampling as FluidVelocityFluctuation: the first call with time >= t_start, then the first at or
/// after each further `interval` (0: every call), until t_end. Sums per cell in one fixed order
/// (restart bit for bit); cost per instant O(cells).
class TimeAveragedFields {
public:
    static constexpr std::string_view name = "time_average";

    struct Params {
        double t_start = 0.0;
        double t_end = INFINITY;
        double interval = 0.0;  ///< seconds between sampled instants; 0: every call
    };

    /// The means of one cell.
    struct CellMeans {
        double void_fraction = 1.0;
        Vec3 fluid_velocity = Vec3::Zero(), fluid_rms = Vec3::Zero();
        Vec3 solids_velocity = Vec3::Zero(), solids_rms = Vec3::Zero();
    };

    TimeAveragedFields(const fluid::Grid& grid, Params p) : p_(p), grid_(grid) {
        if (!(p.t_end >= p.t_start))
            grainflow::detail::fail("time-averaged fields: window [{}, {}] s is empty; give t_start <= t_end", p.t_start,
                                    p.t_end);
        require_in_range("time-averaged fields sampling interval", p.interval, 0.0, INFINITY, false,
                         "Give the seconds between sampled instants (0: every call)");
        sums_.assign(static_cast<std::size_t>(grid.size()) * per_cell, 0.0);
        next_ = p.t_start;
    }

    const Params& params() const { return p_; }
    const fluid::Grid& grid() const { return grid_; }
    bool due(double time) const { return time >= next_ - 1e-12 && time <= p_.t_end + 1e-12; }

    /// Adds an instant when one is due: `fluid` gives the fields and `cell_velocities(out)`,
    /// `solids_velocity` is the mapped particle velocity per cell.
    template <class Fluid>
    void sample(double time, const Fluid& fluid, std::span<const Vec3> solids_velocity) {
        if (!due(time)) return;
        fluid.cell_velocities(u_);
        const auto& af = fluid.fields().void_fraction;
        const auto n = static_cast<std::size_t>(grid_.size());
        if (af.size() != n || u_.size() != n || solids_velocity.size() != n)
            grainflow::detail::fail("time-averaged fields: {} void fractions, {} fluid and {} solids velocities for {} "
                                    "cells; sample the model of the grid given at construction",
                                    af.size(), u_.size(), solids_velocity.size(), n);
        for (std::size_t c = 0; c < n; ++c) {
            double* s = &sums_[c * per_cell];
            const Vec3& u = u_[c];
            const Vec3& v = solids_velocity[c];
            const double w = 1.0 - af[c];
            s[0] += af[c];
            s[1] += w;
            for (int a = 0; a < 3; ++a) {
                s[2 + a] += u[a];
                s[5 + a] += u[a] * u[a];
                s[8 + a] += w * v[a];
                s[11 + a] += w * v[a] * v[a];
            }
        }
        times_.push_back(time);
        if (p_.interval > 0.0) {
            while (next_ <= time + 1e-12) next_ += p_.interval;
        } else {
            next_ = time;
        }
    }

    std::size_t instants() const { return times_.size(); }
    const std::vector<double>& times() const { return times_; }

    /// The means of cell c (CellMeans{} with af 1 before any instant).
    CellMeans cell(std::size_t c) const {
        CellMeans m;
        if (times_.empty()) return m;
        const double* s = &sums_.at(c * per_cell);
        const double inv_n = 1.0 / static_cast<double>(times_.size());
        m.void_fraction = s[0] * inv_n;
        const double w = s[1];
        for (int a = 0; a < 3; ++a) {
            m.fluid_velocity[a] = s[2 + a] * inv_n;
            m.fluid_rms[a] = std::sqrt(std::max(0.0, s[5 + a] * inv_n - m.fluid_velocity[a] * m.fluid_velocity[a]));
            if (w > 0.0) {
                m.solids_velocity[a] = s[8 + a] / w;
                m.solids_rms[a] = std::sqrt(std::max(0.0, s[11 + a] / w - m.solids_velocity[a] * m.solids_velocity[a]));
            }
        }
        return m;
    }

    /// Every cell's means as arrays (x fastest), the layout of the grid output.
    struct Arrays {
        std::vector<double> void_fraction;
        std::vector<Vec3> fluid_velocity, solids_velocity, fluid_rms, solids_rms;
    };
    Arrays arrays() const {
        const auto n = static_cast<std::size_t>(grid_.size());
        Arrays out;
        out.void_fraction.resize(n);
        out.fluid_velocity.resize(n);
        out.solids_velocity.resize(n);
        out.fluid_rms.resize(n);
        out.solids_rms.resize(n);
        for (std::size_t c = 0; c < n; ++c) {
            const CellMeans m = cell(c);
            out.void_fraction[c] = m.void_fraction;
            out.fluid_velocity[c] = m.fluid_velocity;
            out.solids_velocity[c] = m.solids_velocity;
            out.fluid_rms[c] = m.fluid_rms;
            out.solids_rms[c] = m.solids_rms;
        }
        return out;
    }

    /// The axial profile of the means, averaged over the open cells of each layer (weighted by
    /// their open volume): z_m, instants, void_fraction_mean, fluid_velocity_mean_z_m_s,
    /// solids_velocity_mean_z_m_s (weighted by the mean solids fraction), fluid_velocity_rms_z_m_s,
    /// solids_velocity_rms_z_m_s. The full fields are in time_average.h5
    /// (analysis/time_average_output.hpp).
    void write_csv(const std::filesystem::path& path) const {
        detail::CsvFile f(path, "z_m,instants,void_fraction_mean,fluid_velocity_mean_z_m_s,solids_velocity_mean_z_m_s,"
                                "fluid_velocity_rms_z_m_s,solids_velocity_rms_z_m_s");
        for (int k = 0; k < grid_.nz(); ++k) {
            double vol = 0.0, af = 0.0, uz = 0.0, urms = 0.0, ws = 0.0, vz = 0.0, vrms = 0.0;
            for (int j = 0; j < grid_.ny(); ++j)
                for (int i = 0; i < grid_.nx(); ++i) {
                    const Index c = grid_.index(i, j, k);
                    const double v = grid_.open_volume(c);
                    if (v <= 0.0) continue;
                    const CellMeans m = cell(static_cast<std::size_t>(c));
                    vol += v;
                    af += v * m.void_fraction;
                    uz += v * m.fluid_velocity.z();
                    urms += v * m.fluid_rms.z();
                    const double w = v * (1.0 - m.void_fraction);
                    ws += w;
                    vz += w * m.solids_velocity.z();
                    vrms += w * m.solids_rms.z();
                }
            if (vol <= 0.0) continue;
            f << grid_.origin()[2] + (k + 0.5) * grid_.dz() << ',' << times_.size() << ',' << af / vol << ',' << uz / vol << ','
              << (ws > 0.0 ? vz / ws : 0.0) << ',' << urms / vol << ',' << (ws > 0.0 ? vrms / ws : 0.0) << '\n';
        }
        f.close();
    }

    /// Restart state (core/state.hpp): the per-cell sums, the sampled instants, the next instant.
    template <class V>
    void visit_state(V&& v) {
        v("sums", sums_);
        v("instants", times_);
        v("next_time", next_);
    }
    void after_restore() {
        if (sums_.size() != static_cast<std::size_t>(grid_.size()) * per_cell)
            grainflow::detail::fail("time-averaged fields: the checkpoint holds sums for {} cells, this grid has {}; "
                                    "restart with the grid of the run that wrote it",
                                    sums_.size() / per_cell, grid_.size());
    }

private:
    // Per cell: sum af, sum (1 - af), sum u (3), sum u^2 (3), sum (1 - af) v (3), sum (1 - af) v^2 (3).
    static constexpr std::size_t per_cell = 14;
    Params p_;
    fluid::Grid grid_;
    std::vector<double> sums_;
    std::vector<double> times_;
    double next_ = 0.0;
    std::vector<Vec3> u_;  // scratch: the cell velocities of an instant
};

static_assert(Analyser<TimeAveragedFields>);

}  // namespace grainflow::analysis
