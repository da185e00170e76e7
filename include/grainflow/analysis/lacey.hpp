#pragma once
// Lacey (1954) mixing index of a binary bed over cubic sampling cells.
#include <grainflow/analysis/csv.hpp>
#include <grainflow/concepts/analyser.hpp>
#include <grainflow/core/error.hpp>
#include <grainflow/geometry/column.hpp>
#include <grainflow/particles/particle_set.hpp>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace grainflow::analysis {

/// One evaluation of the Lacey index.
struct LaceyResult {
    double time = 0.0;
    double index = std::numeric_limits<double>::quiet_NaN();  ///< M = (S0^2 - S^2) / (S0^2 - Sr^2)
    double variance = 0.0;         ///< S^2 = sum over valid cells (phi_i - phi_m)^2 / (N - 1)
    double segregated_variance = 0.0;  ///< S0^2 = phi_m (1 - phi_m)
    double random_variance = 0.0;  ///< Sr^2 = phi_m (1 - phi_m) / n_mean
    double reference_fraction = 0.0;  ///< phi_m: number (or volume) fraction of the reference species
    double mean_occupancy = 0.0;   ///< n_mean: mean particle count of the valid cells
    double rejected_share = 0.0;   ///< rejected / occupied cells
    std::size_t valid_cells = 0;   ///< N: cells with n >= min_particles
    std::size_t occupied_cells = 0;  ///< cells with n >= 1
    std::size_t rejected_cells = 0;  ///< cells with 1 <= n < min_particles
    std::size_t particles = 0;     ///< particles whose centre lies in the sampling grid
    std::size_t particles_outside = 0;  ///< particles outside it (not counted)
};

/// Lacey mixing index over a grid of cubic sampling cells of edge `cell`, as the reference study
/// defines it:
///
///     phi_i = n_ref,i / n_i   (composition of valid cell i by particle count, the study's form;
///                              `Composition::volume` weighs each particle by its volume instead,
///                              i.e. by mass for one density)
///     S^2   = 1/(N - 1) sum_{valid i} (phi_i - phi_m)^2
///     S0^2  = phi_m (1 - phi_m)            (fully segregated)
///     Sr^2  = phi_m (1 - phi_m) / n_mean   (random mixture, n_mean = mean occupancy of valid cells)
///     M     = (S0^2 - S^2) / (S0^2 - Sr^2)
///
/// - Cells: a regular grid of cubes anchored at the lower corner of the domain's bounding box,
///   covering it (the last layer may stick out). A particle belongs to the cell holding its centre.
///   Cells cut by the cylinder wall are kept as they are (their occupancy is simply lower).
/// - Valid cells have n >= min_particles (default 3); occupied cells below that are rejected and
///   reported as a share of the occupied cells. Empty cells are ignored.
/// - phi_m is the fraction of the reference species over all particles in the grid (the
///   "domain-averaged composition"), not over the valid cells only.
/// - By number against by volume: the study's bed holds equal masses of 3 and 4 mm beads, so the
///   large ones are 30 % of the particles but half the solid. In the layered start half the cells
///   are all-large; by number, phi_m = 0.30 and those cells give S^2 = 0.29 > S0^2 = 0.21, a
///   negative index for the fully segregated bed; by volume, phi_m = 0.5 and it gives M = 0. Both
///   reach 1 for a random mixture. Tables say which form they show.
/// - The reference species is given, or else the species of the largest particle at the first
///   evaluation (the large particles, as in the study), then kept.
/// - M is NaN when fewer than 2 cells are valid or only one species is present.
/// Cost per evaluation O(N + occupied cells); the grid counters are allocated once.
class LaceyMixingIndex {
public:
    static constexpr std::string_view name = "lacey";

    enum class Composition { number, volume };
    static constexpr std::string_view composition_name(Composition c) {
        return c == Composition::number ? "number" : "volume";
    }

    struct Params {
        double cell = 7.5e-3;  ///< edge of the cubic sampling cell
        std::size_t min_particles = 3;
        std::optional<std::uint32_t> reference_species{};
        Composition composition = Composition::number;  ///< the study's form
    };

    LaceyMixingIndex(const geometry::Box3& domain, Params p) : params_(p), lo_(domain.lo) {
        require_positive("Lacey sampling cell size", p.cell, "Give the edge of the cubic cell in metres, e.g. 7.5e-3");
        if (p.min_particles < 1)
            grainflow::detail::fail("Lacey min_particles = 0 is out of range: it must be >= 1 (the study uses 3)");
        const Vec3 ext = domain.extent();
        for (int a = 0; a < 3; ++a) {
            if (!(ext[a] > 0.0))
                grainflow::detail::fail("Lacey sampling domain has extent {} m along axis {}; it must be > 0", ext[a], a);
            const double n = std::ceil(ext[a] / p.cell - 1e-9);
            if (n > 1e4)
                grainflow::detail::fail("Lacey sampling cell {} m gives {} cells along axis {}; use a larger cell", p.cell,
                                        n, a);
            n_[a] = static_cast<std::size_t>(std::max(1.0, n));
        }
        const std::size_t cells = n_[0] * n_[1] * n_[2];
        if (cells > (std::size_t{1} << 28))
            grainflow::detail::fail("Lacey sampling grid of {} cells is too large; use a larger cell than {} m", cells,
                                    p.cell);
        total_.assign(cells, 0);
        weight_.assign(cells, 0.0);
        weight_ref_.assign(cells, 0.0);
        if (p.reference_species) ref_species_ = *p.reference_species;
    }
    LaceyMixingIndex(const geometry::Column& column, Params p) : LaceyMixingIndex(column.bounding_box(), p) {}

    /// Evaluates the index of the current state (does not record it).
    LaceyResult evaluate(const particles::ParticleSet& p) {
        LaceyResult r;
        if (!ref_species_) choose_reference(p);
        const std::uint32_t ref = ref_species_.value_or(0);
        touched_.clear();
        double w_all = 0.0, w_ref_all = 0.0;
        const double inv = 1.0 / params_.cell;
        for (std::size_t i = 0; i < p.size(); ++i) {
            const Vec3 q = (p.position[i] - lo_) * inv;
            std::size_t c[3];
            bool inside = true;
            for (int a = 0; a < 3; ++a) {
                // 0 <= q <= n: a centre exactly on the far face belongs to the last cell.
                inside = inside && q[a] >= 0.0 && q[a] <= static_cast<double>(n_[a]);
                c[a] = inside ? std::min(static_cast<std::size_t>(q[a]), n_[a] - 1) : 0;
            }
            if (!inside) {
                ++r.particles_outside;
                continue;
            }
            const std::size_t k = (c[2] * n_[1] + c[1]) * n_[0] + c[0];
            if (total_[k] == 0) touched_.push_back(k);
            ++total_[k];
            const bool is_ref = p.species[i] == ref;
            // Composition weight: particle volume (r^3; the constant 4/3 pi cancels) or 1.
            const double r_i = p.radius[i];
            const double w = params_.composition == Composition::volume ? r_i * r_i * r_i : 1.0;
            weight_[k] += w;
            weight_ref_[k] += is_ref ? w : 0.0;
            w_all += w;
            w_ref_all += is_ref ? w : 0.0;
            ++r.particles;
        }
        r.reference_fraction = w_all > 0.0 ? w_ref_all / w_all : 0.0;
        const double pm = r.reference_fraction;
        double sum_sq = 0.0;
        std::size_t sum_n = 0;
        for (std::size_t k : touched_) {
            const std::uint32_t n = total_[k];
            ++r.occupied_cells;
            if (n >= params_.min_particles) {
                ++r.valid_cells;
                sum_n += n;
                const double d = weight_ref_[k] / weight_[k] - pm;
                sum_sq += d * d;
            } else {
                ++r.rejected_cells;
            }
            total_[k] = 0;
            weight_[k] = 0.0;
            weight_ref_[k] = 0.0;
        }
        r.rejected_share = r.occupied_cells ? static_cast<double>(r.rejected_cells) / r.occupied_cells : 0.0;
        r.segregated_variance = pm * (1.0 - pm);
        if (r.valid_cells > 0) r.mean_occupancy = static_cast<double>(sum_n) / r.valid_cells;
        if (r.valid_cells >= 2 && r.segregated_variance > 0.0) {
            r.variance = sum_sq / static_cast<double>(r.valid_cells - 1);
            r.random_variance = r.segregated_variance / r.mean_occupancy;
            r.index = (r.segregated_variance - r.variance) / (r.segregated_variance - r.random_variance);
        }
        return r;
    }

    void sample(double time, const particles::ParticleSet& p) {
        LaceyResult r = evaluate(p);
        r.time = time;
        results_.push_back(r);
    }

    const std::vector<LaceyResult>& results() const { return results_; }
    const Params& params() const { return params_; }
    std::optional<std::uint32_t> reference_species() const { return ref_species_; }
    std::array<std::size_t, 3> grid() const { return n_; }

    /// Mean of the index over the samples with t_from <= time <= t_to (NaN samples skipped).
    double mean_index(double t_from = -INFINITY, double t_to = INFINITY) const {
        double s = 0.0;
        std::size_t n = 0;
        for (const auto& r : results_)
            if (r.time >= t_from && r.time <= t_to && std::isfinite(r.index)) {
                s += r.index;
                ++n;
            }
        return n ? s / n : std::numeric_limits<double>::quiet_NaN();
    }

    void write_csv(const std::filesystem::path& path) const {
        detail::CsvFile f(path, "time_s,cell_size_m,lacey_index,variance,segregated_variance,random_variance,"
                                "reference_fraction,valid_cells,mean_occupancy,occupied_cells,rejected_cells,"
                                "rejected_share,particles,particles_outside,composition");
        for (const auto& r : results_)
            f << r.time << ',' << params_.cell << ',' << r.index << ',' << r.variance << ',' << r.segregated_variance << ','
              << r.random_variance << ',' << r.reference_fraction << ',' << r.valid_cells << ',' << r.mean_occupancy
              << ',' << r.occupied_cells << ',' << r.rejected_cells << ',' << r.rejected_share << ',' << r.particles
              << ',' << r.particles_outside << ',' << composition_name(params_.composition) << '\n';
        f.close();
    }

    /// Restart state (core/state.hpp): the recorded results and the reference species (chosen at
    /// the first evaluation when not given). The cell counters are cleared after every
    /// evaluation, so they are not state.
    template <class V>
    void visit_state(V&& v) {
        bool chosen = ref_species_.has_value();
        std::uint32_t ref = ref_species_.value_or(0);
        v("reference_species_chosen", chosen);
        v("reference_species", ref);
        ref_species_ = chosen ? std::optional<std::uint32_t>(ref) : std::nullopt;
        v("results", results_);
    }
    /// After visit_state restored the state: checks the reference species against the Params.
    void after_restore() {
        if (params_.reference_species && ref_species_ != params_.reference_species)
            grainflow::detail::fail("Lacey index: the checkpoint's reference species is {}, this run gives {}; "
                                    "restart with the options of the run that wrote it",
                                    ref_species_ ? fmt::format("{}", *ref_species_) : std::string("not chosen"),
                                    *params_.reference_species);
    }

private:
    void choose_reference(const particles::ParticleSet& p) {
        if (p.empty()) return;
        std::size_t best = 0;
        for (std::size_t i = 1; i < p.size(); ++i)
            if (p.radius[i] > p.radius[best]) best = i;
        ref_species_ = p.species[best];
    }

    Params params_;
    Vec3 lo_;
    std::array<std::size_t, 3> n_{1, 1, 1};
    std::optional<std::uint32_t> ref_species_{};
    std::vector<std::uint32_t> total_;
    std::vector<double> weight_, weight_ref_;  ///< composition weights per cell (volume or count)
    std::vector<std::size_t> touched_;
    std::vector<LaceyResult> results_;
};

static_assert(ParticleAnalyser<LaceyMixingIndex>);

}  // namespace grainflow::analysis
