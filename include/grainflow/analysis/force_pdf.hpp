#pragma once
// PDFs of the per-particle contact force and drag force, per species, aggregated over samples.
#include <grainflow/analysis/csv.hpp>
#include <grainflow/analysis/histogram.hpp>
#include <grainflow/concepts/analyser.hpp>
#include <grainflow/core/error.hpp>
#include <grainflow/core/state.hpp>
#include <grainflow/particles/particle_set.hpp>
#include <algorithm>
#include <cmath>
#include <limits>
#include <span>
#include <string>
#include <vector>

namespace grainflow::analysis {

namespace detail {

/// The total contact force on particle i, sum_j F_ij (normal and tangential, particle-particle and
/// particle-wall): what is left of the DEM's force after gravity and the held fluid force,
///     F_c,i = force_i - m_i g - fluid_i  (FluidForces::fluid).
struct ContactForceSource {
    static constexpr std::string_view name = "contact_force_pdf";
    /// The one force per particle it reads besides the particle set's.
    static std::span<const Vec3> forces(const FluidForces& f, std::size_t n) { return f.fluid_of(n, name); }
    static double value(const particles::ParticleSet& p, std::span<const Vec3> fluid, std::size_t i, const Vec3& g) {
        return (p.force[i] - p.mass[i] * g - fluid[i]).norm();
    }
};
/// The drag force on particle i, |beta_i (u(x_i) - v_i)| (FluidForces::drag, the coupling's).
struct DragForceSource {
    static constexpr std::string_view name = "drag_force_pdf";
    static std::span<const Vec3> forces(const FluidForces& f, std::size_t n) { return f.drag_of(n, name); }
    static double value(const particles::ParticleSet&, std::span<const Vec3> drag, std::size_t i, const Vec3&) {
        return drag[i].norm();
    }
};

}  // namespace detail

/// A PDF of a per-particle force magnitude (N), per species and over all particles, aggregated
/// over every sample with t_start <= t <= t_end (the study aggregates "over multiple timesteps").
///
/// Bins: `bins` equal bins on [0, f_max] (Histogram's rules: pdf_k = count_k / (total w), values
/// above f_max are overflow and counted in the total, so sum_k pdf_k w = in-range share, 1 when
/// nothing overflowed). f_max is given, or (f_max <= 0, default) set at the first sample holding
/// a non-zero force to `range_margin` times that sample's largest value; the overflow share is
/// reported so a range set too low shows.
///
/// Cost per sample: one pass over the particles, no allocation.
template <class Source>
class ForcePdf {
public:
    static constexpr std::string_view name = Source::name;
    static constexpr std::uint32_t all = static_cast<std::uint32_t>(-1);

    struct Params {
        std::size_t bins = 50;
        double f_max = 0.0;         ///< upper end of the range (N); <= 0: from the first sample
        double range_margin = 2.0;  ///< f_max = margin * largest value of the first sample
        double t_start = 0.0;
        double t_end = INFINITY;
        Vec3 gravity = Vec3(0.0, 0.0, -9.81);  ///< what the DEM applies (contact force only)
    };

    ForcePdf() : ForcePdf(Params{}) {}
    explicit ForcePdf(Params p) : p_(p) {
        if (p.bins == 0) grainflow::detail::fail("{}: needs at least 1 bin, got 0", name);
        require_in_range("force PDF range margin", p.range_margin, 1.0, 1e6, false, "Give a factor >= 1, e.g. 2");
        if (!(p.t_end >= p.t_start))
            grainflow::detail::fail("{}: window [{}, {}] s is empty; give t_start <= t_end", name, p.t_start, p.t_end);
        if (p.f_max > 0.0) f_max_ = p.f_max;
    }

    /// Adds the particles' forces at `time` (within the window); `forces` are the fluid's forces on
    /// them, which the particle set does not hold.
    void sample(double time, const particles::ParticleSet& p, const FluidForces& forces) {
        if (time < p_.t_start - 1e-12 || time > p_.t_end + 1e-12) return;
        const std::span<const Vec3> f = Source::forces(forces, p.size());
        std::uint32_t species = 0;
        for (auto s : p.species) species = std::max(species, s + 1);
        if (!(f_max_ > 0.0)) {
            double m = 0.0;
            for (std::size_t i = 0; i < p.size(); ++i) m = std::max(m, Source::value(p, f, i, p_.gravity));
            if (!(m > 0.0) || !std::isfinite(m)) {  // nothing to set a range from yet: keep the zeros
                zeros_.resize(std::max<std::size_t>(zeros_.size(), species), 0);
                for (auto s : p.species) ++zeros_[s];
                ++samples_;
                return;
            }
            f_max_ = p_.range_margin * m;
        }
        if (hist_.size() < species + 1u) grow(species);
        for (std::size_t i = 0; i < p.size(); ++i) {
            const double v = Source::value(p, f, i, p_.gravity);
            hist_[p.species[i]].add(v);
            hist_.back().add(v);
        }
        ++samples_;
    }

    std::size_t samples() const { return samples_; }
    std::size_t species_count() const { return hist_.empty() ? zeros_.size() : hist_.size() - 1; }
    double f_max() const { return f_max_; }
    /// The histogram of species s (or `all`); empty before the range was set.
    const Histogram& histogram(std::uint32_t s = all) const {
        if (hist_.empty()) grainflow::detail::fail("{}: no non-zero force sampled yet, so no range", name);
        if (s == all) return hist_.back();
        if (s + 1 >= hist_.size()) grainflow::detail::fail("{}: species {} was never sampled", name, s);
        return hist_[s];
    }
    /// Mean force (N) of species s (or `all`) from the bin centres; NaN before any sample.
    double mean(std::uint32_t s = all) const { return hist_.empty() ? std::numeric_limits<double>::quiet_NaN() : histogram(s).mean(); }
    /// Share of the values above f_max (should be ~0).
    double overflow_share(std::uint32_t s = all) const {
        if (hist_.empty()) return 0.0;
        const auto& h = histogram(s);
        return h.total() ? static_cast<double>(h.overflow()) / static_cast<double>(h.total()) : 0.0;
    }

    /// Long format: species (index or "all"), force_lo_n, force_hi_n, force_centre_n, count,
    /// pdf_per_n, overflow (values above the range, same for every row of a species). Only the
    /// header while no non-zero force was sampled (no range yet).
    void write_csv(const std::filesystem::path& path) const {
        detail::CsvFile f(path, "species,force_lo_n,force_hi_n,force_centre_n,count,pdf_per_n,overflow");
        for (std::size_t s = 0; s < hist_.size(); ++s) {
            const auto& h = hist_[s];
            for (std::size_t k = 0; k < h.bins(); ++k) {
                if (s + 1 == hist_.size()) f << "all"; else f << s;
                f << ',' << h.bin_lo(k) << ',' << h.bin_lo(k) + h.bin_width() << ',' << h.bin_centre(k) << ','
                  << h.count(k) << ',' << h.pdf(k) << ',' << h.overflow() << '\n';
            }
        }
        f.close();
    }

    /// Restart state (core/state.hpp): the range (set by the first non-zero sample when not
    /// given), the histograms per species and of all, the zeros met before the range was known
    /// and the sample count.
    template <class V>
    void visit_state(V&& v) {
        v("f_max", f_max_);
        std::uint64_t rows = hist_.size();
        v("histograms", rows);
        hist_.resize(rows);
        for (std::size_t s = 0; s < hist_.size(); ++s) {
            const std::string row = s + 1 == hist_.size() ? std::string("all") : std::to_string(s);
            state::visit_nested(v, "histogram/" + row, hist_[s]);
        }
        v("zeros", zeros_);
        v("samples", samples_);
    }
    /// After visit_state restored the state: checks it against the Params (bins, a given f_max)
    /// and re-derives the histograms' bin widths.
    void after_restore() {
        if (p_.f_max > 0.0 && f_max_ != p_.f_max)
            grainflow::detail::fail("{}: the checkpoint's force range is {} N, this run gives f_max = {} N; restart "
                                    "with the options of the run that wrote it",
                                    name, f_max_, p_.f_max);
        for (auto& h : hist_) {
            if (h.bins() != p_.bins || h.hi() != f_max_)
                grainflow::detail::fail("{}: the checkpoint holds a histogram of {} bins on [0, {}] N, this run "
                                        "expects {} bins on [0, {}] N; restart with the options of the run that wrote "
                                        "it",
                                        name, h.bins(), h.hi(), p_.bins, f_max_);
            h.after_restore();
        }
        if (!hist_.empty() && !zeros_.empty())
            grainflow::detail::fail("{}: the checkpoint holds both histograms and zeros waiting for a range: it is "
                                    "damaged",
                                    name);
    }

    const Params& params() const { return p_; }

private:
    void grow(std::uint32_t species) {
        // Keep what was counted: rebuild with more species rows, the old ones moved over.
        std::vector<Histogram> h(species + 1u, Histogram(0.0, f_max_, p_.bins));
        for (std::size_t s = 0; s + 1 < hist_.size(); ++s) h[s] = hist_[s];
        if (!hist_.empty()) h.back() = hist_.back();
        hist_ = std::move(h);
        for (std::size_t s = 0; s < zeros_.size(); ++s)
            for (std::uint64_t n = 0; n < zeros_[s]; ++n) {
                hist_[s].add(0.0);
                hist_.back().add(0.0);
            }
        zeros_.clear();
    }

    Params p_;
    double f_max_ = 0.0;
    std::vector<Histogram> hist_;       ///< per species, then all
    std::vector<std::uint64_t> zeros_;  ///< zero values met before the range was known
    std::size_t samples_ = 0;
};

/// PDF of |F_c,i|, the total contact force on each particle (the study's "total contact force").
using ContactForcePdf = ForcePdf<detail::ContactForceSource>;
/// PDF of |F_d,i|, the drag force on each particle.
using DragForcePdf = ForcePdf<detail::DragForceSource>;

static_assert(FluidForceAnalyser<ContactForcePdf>);
static_assert(FluidForceAnalyser<DragForcePdf>);

}  // namespace grainflow::analysis
