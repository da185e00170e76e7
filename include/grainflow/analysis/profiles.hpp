#pragma once
// Time-averaged particle-velocity profiles: radial (annular bins) and axial (height bins).
#include <grainflow/analysis/csv.hpp>
#include <grainflow/concepts/analyser.hpp>
#include <grainflow/core/error.hpp>
#include <grainflow/particles/particle_set.hpp>
#include <cmath>
#include <limits>
#include <optional>
#include <string_view>
#include <vector>

namespace grainflow::analysis {

namespace detail {
/// Running mean and variance (Welford 1962): accurate for large counts and small fluctuations.
struct RunningMoments {
    std::uint64_t n = 0;
    double mean = 0.0, m2 = 0.0;
    void add(double x) {
        ++n;
        const double d = x - mean;
        mean += d / static_cast<double>(n);
        m2 += d * (x - mean);
    }
    /// Population variance <x^2> - <x>^2 (0 for n < 1).
    double variance() const { return n ? m2 / static_cast<double>(n) : 0.0; }
};

inline void check_window(double t_start, double t_end) {
    if (!(t_end >= t_start))
        grainflow::detail::fail("averaging window [{}, {}] s is empty; give t_start <= t_end", t_start, t_end);
}

/// Running moments per bin plus the sample count: the accumulator and the restart state shared
/// by the profiles. `what` names the profile in the restore check's message.
class BinnedMoments {
public:
    BinnedMoments(std::string_view what, std::size_t bins) : what_(what), bins_(bins) {}

    void begin_sample() { ++samples_; }
    void add(std::size_t bin, double x) { bins_[bin].add(x); }
    const RunningMoments& operator[](std::size_t bin) const { return bins_[bin]; }
    std::size_t samples() const { return samples_; }

    /// Restart state (core/state.hpp): the running moments of every bin and the sample count.
    template <class V>
    void visit_state(V&& v) {
        v("bins", bins_);
        v("samples", samples_);
    }
    /// After visit_state restored the state: checks the bin count against the run's.
    void after_restore(std::size_t expected_bins) const {
        if (bins_.size() != expected_bins)
            grainflow::detail::fail("{}: the checkpoint holds {} bins, this run has {}; restart with the "
                                    "options of the run that wrote it",
                                    what_, bins_.size(), expected_bins);
    }

private:
    std::string_view what_;
    std::vector<RunningMoments> bins_;
    std::size_t samples_ = 0;
};
}  // namespace detail

/// Radial profile of the time-averaged axial particle velocity: annular bins of equal width in
/// r = sqrt(x^2 + y^2) on [0, r_max], particles with z in [z_min, z_max] (default: all heights,
/// the study's "full bed height"), samples with t_start <= t <= t_end. The mean of a bin is the
/// average of v_z over every particle and sample that fell into it (particle-weighted).
class RadialProfile {
public:
    static constexpr std::string_view name = "radial_profile";

    struct Params {
        double r_max = 0.07;  ///< outer radius (the column radius)
        std::size_t bins = 14;
        double t_start = 0.0;
        double t_end = INFINITY;
        double z_min = -INFINITY;
        double z_max = INFINITY;
        std::optional<std::uint32_t> species{};  ///< only this species (default: all)
    };

    explicit RadialProfile(Params p) : p_(p), moments_("radial profile", p.bins) {
        require_positive("radial profile r_max", p.r_max, "Give the column radius in metres");
        if (p.bins == 0) grainflow::detail::fail("radial profile needs at least 1 bin, got 0");
        detail::check_window(p.t_start, p.t_end);
    }

    void sample(double time, const particles::ParticleSet& p) {
        if (time < p_.t_start || time > p_.t_end) return;
        moments_.begin_sample();
        const double inv = static_cast<double>(p_.bins) / p_.r_max;
        for (std::size_t i = 0; i < p.size(); ++i) {
            const Vec3& x = p.position[i];
            if (x.z() < p_.z_min || x.z() > p_.z_max) continue;
            if (p_.species && p.species[i] != *p_.species) continue;
            const double r = std::hypot(x.x(), x.y());
            if (r > p_.r_max) continue;
            moments_.add(std::min(static_cast<std::size_t>(r * inv), p_.bins - 1), p.velocity[i].z());
        }
    }

    std::size_t bins() const { return p_.bins; }
    double bin_centre(std::size_t k) const { return (static_cast<double>(k) + 0.5) * p_.r_max / p_.bins; }
    double mean_axial_velocity(std::size_t k) const {
        return moments_[k].n ? moments_[k].mean : std::numeric_limits<double>::quiet_NaN();
    }
    std::uint64_t count(std::size_t k) const { return moments_[k].n; }
    std::size_t samples() const { return moments_.samples(); }

    /// Columns: r_lo_m,r_hi_m,r_centre_m,count,mean_axial_velocity_m_s.
    void write_csv(const std::filesystem::path& path) const {
        detail::CsvFile f(path, "r_lo_m,r_hi_m,r_centre_m,count,mean_axial_velocity_m_s");
        const double w = p_.r_max / p_.bins;
        for (std::size_t k = 0; k < p_.bins; ++k)
            f << k * w << ',' << (k + 1) * w << ',' << bin_centre(k) << ',' << count(k) << ','
              << mean_axial_velocity(k) << '\n';
        f.close();
    }

    /// Restart state (core/state.hpp): the running moments of every bin and the sample count.
    template <class V>
    void visit_state(V&& v) {
        moments_.visit_state(v);
    }
    /// After visit_state restored the state: checks the bin count against the Params.
    void after_restore() { moments_.after_restore(p_.bins); }

    const Params& params() const { return p_; }

private:
    Params p_;
    detail::BinnedMoments moments_;
};

/// Axial profile of the RMS axial particle velocity fluctuation, the study's
///     u'_pz,RMS = sqrt(<u_pz^2> - <u_pz>^2),
/// the averages taken over every particle and sample in a height bin (equal bins on
/// [z_min, z_max], samples with t_start <= t <= t_end).
class AxialProfile {
public:
    static constexpr std::string_view name = "axial_profile";

    struct Params {
        double z_min = 0.0;
        double z_max = 0.45;
        std::size_t bins = 45;
        double t_start = 0.0;
        double t_end = INFINITY;
        std::optional<std::uint32_t> species{};
    };

    explicit AxialProfile(Params p) : p_(p), moments_("axial profile", p.bins) {
        if (!(std::isfinite(p.z_min) && std::isfinite(p.z_max) && p.z_max > p.z_min))
            grainflow::detail::fail("axial profile range [{}, {}] m is empty; give z_min < z_max", p.z_min, p.z_max);
        if (p.bins == 0) grainflow::detail::fail("axial profile needs at least 1 bin, got 0");
        detail::check_window(p.t_start, p.t_end);
    }

    void sample(double time, const particles::ParticleSet& p) {
        if (time < p_.t_start || time > p_.t_end) return;
        moments_.begin_sample();
        const double inv = static_cast<double>(p_.bins) / (p_.z_max - p_.z_min);
        for (std::size_t i = 0; i < p.size(); ++i) {
            const double z = p.position[i].z();
            if (!(z >= p_.z_min && z <= p_.z_max)) continue;
            if (p_.species && p.species[i] != *p_.species) continue;
            moments_.add(std::min(static_cast<std::size_t>((z - p_.z_min) * inv), p_.bins - 1), p.velocity[i].z());
        }
    }

    std::size_t bins() const { return p_.bins; }
    double bin_centre(std::size_t k) const {
        return p_.z_min + (static_cast<double>(k) + 0.5) * (p_.z_max - p_.z_min) / p_.bins;
    }
    double rms_fluctuation(std::size_t k) const {
        return moments_[k].n ? std::sqrt(moments_[k].variance()) : std::numeric_limits<double>::quiet_NaN();
    }
    double mean_axial_velocity(std::size_t k) const {
        return moments_[k].n ? moments_[k].mean : std::numeric_limits<double>::quiet_NaN();
    }
    std::uint64_t count(std::size_t k) const { return moments_[k].n; }
    std::size_t samples() const { return moments_.samples(); }

    /// Columns: z_lo_m,z_hi_m,z_centre_m,count,mean_axial_velocity_m_s,rms_axial_velocity_fluctuation_m_s.
    void write_csv(const std::filesystem::path& path) const {
        detail::CsvFile f(path, "z_lo_m,z_hi_m,z_centre_m,count,mean_axial_velocity_m_s,rms_axial_velocity_fluctuation_m_s");
        const double w = (p_.z_max - p_.z_min) / p_.bins;
        for (std::size_t k = 0; k < p_.bins; ++k)
            f << p_.z_min + k * w << ',' << p_.z_min + (k + 1) * w << ',' << bin_centre(k) << ',' << count(k) << ','
              << mean_axial_velocity(k) << ',' << rms_fluctuation(k) << '\n';
        f.close();
    }

    /// Restart state (core/state.hpp): the running moments of every bin and the sample count.
    template <class V>
    void visit_state(V&& v) {
        moments_.visit_state(v);
    }
    /// After visit_state restored the state: checks the bin count against the Params.
    void after_restore() { moments_.after_restore(p_.bins); }

    const Params& params() const { return p_; }

private:
    Params p_;
    detail::BinnedMoments moments_;
};

static_assert(ParticleAnalyser<RadialProfile>);
static_assert(ParticleAnalyser<AxialProfile>);

}  // namespace grainflow::analysis
