#pragma once
#include <grainflow/concepts/fluid_domain.hpp>
#include <grainflow/concepts/void_fraction.hpp>
#include <grainflow/core/error.hpp>
#include <grainflow/core/execution.hpp>
#include <grainflow/core/types.hpp>
#include <grainflow/coupling/void_fraction/centre.hpp>
#include <grainflow/coupling/void_fraction/divided.hpp>
#include <grainflow/fluid/grid.hpp>
#include <grainflow/particles/particle_set.hpp>
#include <fmt/format.h>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <type_traits>
#include <utility>
#include <vector>
#ifdef _OPENMP
#include <omp.h>
#endif

namespace grainflow::coupling::void_fraction {

/// Controls of the particle-to-grid mapping.
struct MappingSettings {
    /// Lower bound of the fluid fraction af of a cell. Default 0.2, because:
    /// - no packing of spheres is denser than 0.74 (FCC/HCP), i.e. af >= 0.26, and random
    ///   packings of the reference study's beads settle at af = 0.37 (solid holdup 0.626). A
    ///   value below 0.26 is an artefact of the mapping (a few sub-volume points crowding a
    ///   small cell, most often a small cut cell at the cylinder wall), not a state of the bed;
    ///   0.2 never touches a physically possible cell average.
    /// - the closures blow up as af -> 0 (Ergun's 1/af^3, Di Felice's af^-2.7 at low Re), and the
    ///   pressure equation divides by af; 0.2 keeps them within about two orders of magnitude of
    ///   their packed-bed values.
    /// CFDEMcoupling leaves its alphaMin to the user; the mapping needs some bound because a cut
    /// cell with a small open volume can receive more solid than it holds.
    double alpha_min = 0.2;

    void validate() const {
        require_in_range("void fraction lower bound alpha_min", alpha_min, 0.0, 1.0, true,
                         "Give a fluid fraction in (0, 1); the default 0.2 lies below the densest "
                         "sphere packing's 0.26");
        if (alpha_min >= 1.0)
            grainflow::detail::fail("void fraction lower bound alpha_min = {} is out of range: it must be < 1 "
                         "(af = 1 is a cell without particles). The default is 0.2",
                         alpha_min);
    }
};

/// What one `map_volume` did, and run totals of the clamp.
struct MappingStats {
    Index particles = 0;
    Index entries = 0;              ///< (particle, cell) shares of this step
    double particle_volume = 0.0;   ///< sum of 4/3 pi r^3 (m^3), compensated summation
    double mapped_volume = 0.0;     ///< sum over cells of the solid volume before the clamp (m^3), compensated
    double min_raw_void_fraction = 1.0;  ///< smallest 1 - Vs / V_open before the clamp
    Index clipped_cells = 0;        ///< cells whose af was raised to alpha_min
    /// Solid volume the clipped cells could not hold: sum of Vs - (1 - alpha_min) V_open (m^3). The
    /// fluid sees this much less solid; K and the source are not clipped (the drag is conserved).
    double clipped_volume = 0.0;
    Index relocated_centres = 0;    ///< centres not in an open cell, given to the nearest open one
    // Run totals (since construction):
    Index steps = 0;
    Index steps_with_clipping = 0;
    Index total_clipped_cells = 0;
    double total_clipped_volume = 0.0;
};

namespace detail {
/// Neumaier's compensated sum: the totals below add 10^4 to 10^5 terms, and the plain sum's
/// rounding (up to n * eps relative) would hide the mapping's own error (about 1e-16).
struct CompensatedSum {
    double sum = 0.0, carry = 0.0;
    void add(double x) noexcept {
        const double t = sum + x;
        carry += std::abs(sum) >= std::abs(x) ? (sum - t) + x : (x - t) + sum;
        sum = t;
    }
    double value() const noexcept { return sum + carry; }
};

template <class T>
T zero_value() {
    if constexpr (std::is_arithmetic_v<T>)
        return T(0);
    else
        return T::Zero();
}
}  // namespace detail

/// Maps the particles onto the fluid grid once per coupling step, with one void-fraction scheme.
///
/// Per step, in this order (no re-sorting of the particles in between):
/// 1. `map_volume(particles)`: splits every particle with the scheme, stores its parts, and
///    computes per cell the solid volume Vs, the fluid fraction
///        af = clamp(1 - Vs / V_open, alpha_min, 1)     (V_open: the cell's open volume, so a cut
///                                                       cell's af is over its fluid part only)
///    and the solid-volume-weighted mean particle velocity sum(w V_i v_i) / sum(w V_i).
/// 2. `map_exchange(particles, beta)`: with the same stored parts, sums per cell
///        K V_open = sum_i w_ic beta_i          (kg/s)
///        S V_open = sum_i w_ic beta_i v_i      (N)
///    so that with F_drag,i = beta_i (u - v_i), the force on the fluid, -(K u - S) integrated over
///    the cells, equals minus the sum of the particle drags when u is uniform over each particle's
///    cells (the weights of a particle sum to 1).
///    and from them K and S per unit open volume, as the momentum equation integrates them over
///    it (`exchange_coefficient()`, `exchange_source()`: the fluid's coupling sources).
///
/// Parallel and deterministic: particles are split in parallel (static schedule, on the threads
/// of the execution context), their shares counting-sorted by cell in particle order, and every
/// cell then sums its own shares in particle order. The result is bitwise the same for every
/// thread count. Storage grows with the particle count and is kept; in steady state a step
/// allocates nothing.
///
/// The mapping keeps its own copy of the grid (a few hundred kB for the study's grid), so that an
/// owner holding both a fluid solver and a mapping can be moved without a dangling reference.
template <VoidFractionScheme Scheme>
class ParticleMapping {
public:
    using scheme_type = Scheme;
    static constexpr std::size_t max_parts = Scheme::max_parts;

    explicit ParticleMapping(const fluid::Grid& grid, Scheme scheme = {}, MappingSettings settings = {},
                             ExecutionContext execution = {})
        : grid_(grid), scheme_(scheme), settings_(settings), threads_(execution.thread_count()) {
        settings_.validate();
        const auto nc = static_cast<std::size_t>(grid.size());
        if (grid.size() >= static_cast<Index>(std::numeric_limits<std::uint32_t>::max()))
            grainflow::detail::fail("fluid grid of {} cells is too large for the particle mapping: it must have "
                                    "fewer than 2^32 - 1 cells",
                                    grid.size());
        start_.assign(nc + 1, 0);
        cursor_.assign(nc, 0);
        solid_.assign(nc, 0.0);
        af_.assign(nc, 1.0);
        mean_velocity_.assign(nc, Vec3::Zero());
        kv_.assign(nc, 0.0);
        source_.assign(nc, Vec3::Zero());
        k_.assign(nc, 0.0);
        s_.assign(nc, Vec3::Zero());
        open_volume_.resize(nc);
        for (std::size_t c = 0; c < nc; ++c) open_volume_[c] = grid.open_volume(static_cast<Index>(c));
    }

    const fluid::Grid& grid() const { return grid_; }
    const Scheme& scheme() const { return scheme_; }
    const MappingSettings& settings() const { return settings_; }
    const MappingStats& stats() const { return stats_; }
    /// The threads of its parallel loops.
    int threads() const { return threads_; }

    // ---- step 1: volume ------------------------------------------------------------------------

    void map_volume(const particles::ParticleSet& p) {
        const Index n = static_cast<Index>(p.size());
        if (p.radius.size() != p.size() || p.velocity.size() != p.size())
            grainflow::detail::fail("particle set is inconsistent: {} positions, {} radii, {} velocities; every "
                                    "per-particle array must have the same length",
                                    p.size(), p.radius.size(), p.velocity.size());
        if (static_cast<std::size_t>(n) * max_parts >= std::numeric_limits<std::uint32_t>::max())
            grainflow::detail::fail("{} particles are too many for the particle mapping with {} parts each: the "
                                    "shares must number fewer than 2^32",
                                    n, max_parts);
        ensure_capacity(static_cast<std::size_t>(n));
        n_ = 0;  // until this step's parts are complete
        exchange_ready_ = false;

        // Pass 1 (parallel, one contiguous block of particles per thread): split each particle into
        // the thread's scratch, then copy the blocks in thread order into one compact array, so the
        // parts lie in particle order and the passes below read them sequentially.
        const CellLocator loc(grid_);
        const auto nthreads = static_cast<std::size_t>(threads_);
        if (scratch_.size() < nthreads) scratch_.resize(nthreads);
        if (thread_used_.size() < nthreads + 1) {
            thread_used_.resize(nthreads + 1);
            thread_lost_.resize(nthreads);
            thread_relocated_.resize(nthreads);
        }
        std::size_t team = 1;
#pragma omp parallel num_threads(threads_)
        {
            const auto [t, nt] = thread_id();
            const Index b = n * static_cast<Index>(t) / static_cast<Index>(nt);
            const Index e = n * static_cast<Index>(t + 1) / static_cast<Index>(nt);
            auto& buf = scratch_[t];
            const auto need = static_cast<std::size_t>(e - b) * max_parts;
            if (buf.size() < need) buf.resize(need + need / 2);  // first steps only
            std::size_t used = 0;
            Index lost = n, relocated = 0;
            for (Index i = b; i < e; ++i) {
                const auto si = static_cast<std::size_t>(i);
                volume_[si] = sphere_volume(p.radius[si]);
                std::array<SubVolume, max_parts> out;
                const int k = scheme_.split(grid_, p.position[si], p.radius[si], out);
                std::copy_n(out.begin(), k, buf.begin() + static_cast<std::ptrdiff_t>(used));
                count_[si] = static_cast<std::uint8_t>(k);
                used += static_cast<std::size_t>(k);
                if (k == 0) lost = std::min(lost, i);
                else relocated += loc.fluid_cell(p.position[si]) < 0;
            }
            thread_used_[t] = used;
            thread_lost_[t] = lost;
            thread_relocated_[t] = relocated;
#pragma omp barrier
#pragma omp single
            {
                team = nt;
                std::size_t total = 0;
                for (std::size_t q = 0; q < nt; ++q) {
                    const std::size_t u = thread_used_[q];
                    thread_used_[q] = total;  // now the block's start
                    total += u;
                }
                thread_used_[nt] = total;
                if (parts_.size() < total) parts_.resize(total + total / 2);  // first steps only
            }
            std::size_t o = thread_used_[t];
            std::copy_n(buf.begin(), thread_used_[t + 1] - o, parts_.begin() + static_cast<std::ptrdiff_t>(o));
            for (Index i = b; i < e; ++i) {
                offset_[static_cast<std::size_t>(i)] = static_cast<std::uint32_t>(o);
                o += count_[static_cast<std::size_t>(i)];
            }
        }
        const std::size_t entries = thread_used_[team];
        offset_[static_cast<std::size_t>(n)] = static_cast<std::uint32_t>(entries);
        Index first_lost = n, relocated = 0;
        for (std::size_t q = 0; q < team; ++q) {
            first_lost = std::min(first_lost, thread_lost_[q]);
            relocated += thread_relocated_[q];
        }
        if (first_lost < n) {
            const auto s = static_cast<std::size_t>(first_lost);
            const Vec3& x = p.position[s];
            throw run_error(fmt::format(
                "particle {} (id {}) at ({}, {}, {}) m has no open fluid cell: it lies outside the fluid grid's box or "
                "more than two cells outside the column ({}). It has left the column: check the DEM walls and time "
                "step",
                first_lost, s < p.id.size() ? p.id[s] : 0, x.x(), x.y(), x.z(), grid_.column().describe()));
        }

        // Pass 2 (serial, O(shares + cells)): counting sort of the shares by cell, in particle
        // order, so that each cell's sum below has a fixed order whatever the thread count.
        // Track the range of cells touched: the cells outside it and outside the previous step's
        // keep their empty values and are not visited again.
        const auto nc = static_cast<std::size_t>(grid_.size());
        std::fill(start_.begin(), start_.end(), 0u);
        std::size_t cmin = nc, cmax = 0;
        for (std::size_t e = 0; e < entries; ++e) {
            const auto c = static_cast<std::size_t>(parts_[e].cell);
            ++start_[c + 1];
            cmin = std::min(cmin, c);
            cmax = std::max(cmax, c);
        }
        for (std::size_t c = 0; c < nc; ++c) start_[c + 1] += start_[c];
        entry_particle_.resize(entries);
        entry_weight_.resize(entries);
        std::copy(start_.begin(), start_.end() - 1, cursor_.begin());
        for (std::size_t i = 0; i < static_cast<std::size_t>(n); ++i)
            for (std::uint32_t e = offset_[i]; e < offset_[i + 1]; ++e) {
                const SubVolume& s = parts_[e];
                const std::uint32_t slot = cursor_[static_cast<std::size_t>(s.cell)]++;
                entry_particle_[slot] = static_cast<std::uint32_t>(i);
                entry_weight_[slot] = s.weight;
            }
        const std::size_t lo = std::min(cmin, active_lo_), hi = std::max(cmax + 1, active_hi_);
        active_lo_ = entries ? cmin : nc;
        active_hi_ = entries ? cmax + 1 : 0;
        range_lo_ = lo;
        range_hi_ = std::max(lo, hi);

        // Pass 3 (parallel over cells): solid volume, af, mean particle velocity.
        const double amin = settings_.alpha_min;
        const auto clo = static_cast<Index>(range_lo_), chi = static_cast<Index>(range_hi_);
#pragma omp parallel for schedule(static) num_threads(threads_)
        for (Index c = clo; c < chi; ++c) {
            const auto sc = static_cast<std::size_t>(c);
            double vs = 0.0;
            Vec3 mv = Vec3::Zero();
            for (std::uint32_t e = start_[sc]; e < start_[sc + 1]; ++e) {
                const std::uint32_t i = entry_particle_[e];
                const double dv = entry_weight_[e] * volume_[i];
                vs += dv;
                mv += dv * p.velocity[i];
            }
            solid_[sc] = vs;
            mean_velocity_[sc] = vs > 0.0 ? Vec3(mv / vs) : Vec3(Vec3::Zero());
            const double vo = open_volume_[sc];
            af_[sc] = vo > 0.0 ? std::clamp(1.0 - vs / vo, amin, 1.0) : 1.0;
        }

        // Pass 4 (serial, cheap): statistics in a fixed order.
        MappingStats& st = stats_;
        st.particles = n;
        st.entries = static_cast<Index>(entries);
        st.relocated_centres = relocated;
        detail::CompensatedSum particle_volume, mapped_volume, clipped_volume;
        for (Index i = 0; i < n; ++i) particle_volume.add(volume_[static_cast<std::size_t>(i)]);
        st.min_raw_void_fraction = 1.0;
        st.clipped_cells = 0;
        for (std::size_t c = range_lo_; c < range_hi_; ++c) {
            const double vs = solid_[c];
            if (vs == 0.0) continue;
            mapped_volume.add(vs);
            const double vo = open_volume_[c];
            const double raw = 1.0 - vs / vo;
            st.min_raw_void_fraction = std::min(st.min_raw_void_fraction, raw);
            if (raw < amin) {
                ++st.clipped_cells;
                clipped_volume.add(vs - (1.0 - amin) * vo);
            }
        }
        st.particle_volume = particle_volume.value();
        st.mapped_volume = mapped_volume.value();
        st.clipped_volume = clipped_volume.value();
        ++st.steps;
        if (st.clipped_cells > 0) ++st.steps_with_clipping;
        st.total_clipped_cells += st.clipped_cells;
        st.total_clipped_volume += st.clipped_volume;
        n_ = n;
    }

    // ---- step 2: exchange ----------------------------------------------------------------------

    /// beta[i] >= 0 (kg/s) is particle i's drag coefficient, F_drag,i = beta_i (u - v_i), in the
    /// particle order of the last `map_volume`.
    void map_exchange(const particles::ParticleSet& p, std::span<const double> beta) {
        if (static_cast<Index>(p.size()) != n_ || static_cast<Index>(beta.size()) != n_)
            grainflow::detail::fail("map_exchange got {} particles and {} drag coefficients, but the last map_volume "
                                    "mapped {} particles: call map_volume on the same particle set first, with one "
                                    "beta per particle, and do not re-sort the particles in between",
                                    p.size(), beta.size(), n_);
        // Serial: 10^5 comparisons cost less than waking the thread team once more.
        Index first_bad = n_;
        for (Index i = 0; i < n_; ++i) {
            const double b = beta[static_cast<std::size_t>(i)];
            if (!(std::isfinite(b) && b >= 0.0)) {
                first_bad = i;
                break;
            }
        }
        if (first_bad < n_)
            grainflow::detail::fail("drag coefficient beta of particle {} = {} is out of range: it must be finite and "
                                    ">= 0 (kg/s). Check the drag closure's inputs (af, diameter, slip)",
                                    first_bad, beta[static_cast<std::size_t>(first_bad)]);
        // Cells outside this step's shares and the last exchange's hold zeros already.
        const auto clo = static_cast<Index>(std::min(active_lo_, exchange_lo_));
        const auto chi = static_cast<Index>(std::max(active_hi_, exchange_hi_));
        exchange_lo_ = active_lo_;
        exchange_hi_ = active_hi_;
#pragma omp parallel for schedule(static) num_threads(threads_)
        for (Index c = clo; c < chi; ++c) {
            const auto sc = static_cast<std::size_t>(c);
            double k = 0.0;
            Vec3 s = Vec3::Zero();
            for (std::uint32_t e = start_[sc]; e < start_[sc + 1]; ++e) {
                const std::uint32_t i = entry_particle_[e];
                const double wb = entry_weight_[e] * beta[i];
                k += wb;
                s += wb * p.velocity[i];
            }
            kv_[sc] = k;
            source_[sc] = s;
            const double vo = open_volume_[sc];
            k_[sc] = vo > 0.0 ? k / vo : 0.0;
            s_[sc] = vo > 0.0 ? Vec3(s / vo) : Vec3(Vec3::Zero());
        }
        exchange_ready_ = true;
    }

    // ---- for closures of size mixtures: the cells' Sauter mean diameter ------------------------

    /// Per cell, the Sauter mean diameter of the particles' shares in it, with the weights that
    /// made af: d32_c = sum_i w_ic V_i / sum_i w_ic V_i / d_i (= sum w d^3 / sum w d^2), m; 0 in
    /// a cell without solid. Only the coupling of a `MixtureDragClosure` calls this; the storage
    /// is made on the first call and kept. Needs the parts of the last `map_volume` on `p`.
    void map_sauter_diameter(const particles::ParticleSet& p) {
        if (static_cast<Index>(p.size()) != n_)
            grainflow::detail::fail("map_sauter_diameter got {} particles, but the last map_volume mapped {}: call "
                                    "map_volume on the same particle set first, and do not re-sort the particles in "
                                    "between",
                                    p.size(), n_);
        if (d32_.size() != solid_.size()) d32_.assign(solid_.size(), 0.0);  // first call only
        const auto clo = static_cast<Index>(range_lo_), chi = static_cast<Index>(range_hi_);
#pragma omp parallel for schedule(static) num_threads(threads_)
        for (Index c = clo; c < chi; ++c) {
            const auto sc = static_cast<std::size_t>(c);
            double v = 0.0, v_over_d = 0.0;
            for (std::uint32_t e = start_[sc]; e < start_[sc + 1]; ++e) {
                const std::uint32_t i = entry_particle_[e];
                const double dv = entry_weight_[e] * volume_[i];
                v += dv;
                v_over_d += dv / (2.0 * p.radius[i]);
            }
            d32_[sc] = v_over_d > 0.0 ? v / v_over_d : 0.0;
        }
    }
    /// The cells' d32 of the last `map_sauter_diameter` (m); empty before the first call.
    std::span<const double> sauter_diameter() const { return d32_; }

    // ---- results -------------------------------------------------------------------------------

    std::span<const double> solid_volume() const { return solid_; }           ///< Vs per cell (m^3), unclamped
    std::span<const double> void_fraction() const { return af_; }             ///< af per cell, clamped
    std::span<const Vec3> particle_velocity() const { return mean_velocity_; } ///< m/s, 0 without solid
    std::span<const double> exchange_coefficient_volume() const { return kv_; } ///< K V_open (kg/s)
    std::span<const Vec3> exchange_source_volume() const { return source_; }    ///< S V_open (N)
    /// K = sum(w beta) / V_open (kg/m^3/s) of the last map_exchange; 0 in closed cells.
    std::span<const double> exchange_coefficient() const {
        require_exchange("exchange_coefficient");
        return k_;
    }
    /// S = sum(w beta v) / V_open (N/m^3) of the last map_exchange; 0 in closed cells.
    std::span<const Vec3> exchange_source() const {
        require_exchange("exchange_source");
        return s_;
    }
    std::span<const double> open_volume() const { return open_volume_; }

    /// Over MPI ranks (parallel/distributed_cfd_dem.hpp): af and the mean particle velocity of
    /// the last map_volume on the layers `halo` reads beyond this rank's own (a slab's halo, or
    /// the fluid's slab of another cut: parallel/layer_transfer.hpp) replaced by those of the
    /// ranks owning the layers, which mapped every particle reaching them (their own and their
    /// ghosts).
    template <class Halo>
    void refresh_halo(const Halo& halo) {
        static_assert(sizeof(Vec3) == 3 * sizeof(double));
        const Index layer = grid_.layer_size();
        halo.refresh_halo(std::span<double>(af_), layer);
        halo.refresh_halo(std::span<double>(mean_velocity_.data()->data(), 3 * mean_velocity_.size()), 3 * layer);
    }
    /// The same for K and S of the last map_exchange.
    template <class Halo>
    void refresh_exchange_halo(const Halo& halo) {
        require_exchange("refresh_exchange_halo");
        const Index layer = grid_.layer_size();
        halo.refresh_halo(std::span<double>(k_), layer);
        halo.refresh_halo(std::span<double>(s_.data()->data(), 3 * s_.size()), 3 * layer);
    }

    /// The parts of particle i from the last map_volume.
    std::span<const SubVolume> parts(std::size_t i) const { return {parts_.data() + offset_[i], count_[i]}; }

    /// The particle's own view of a cell field: out[i] = sum_c w_ic field[c] over its parts, the
    /// transpose of the mapping (e.g. af seen by particle i, the same cells and weights that put
    /// its volume there).
    template <class T>
    void sample_at_particles(std::span<const T> cell_field, std::span<T> out) const {
        if (static_cast<Index>(cell_field.size()) != grid_.size() || static_cast<Index>(out.size()) != n_)
            grainflow::detail::fail("sample_at_particles: the field has {} values for {} cells and the output {} "
                                    "slots for {} mapped particles; sizes must match",
                                    cell_field.size(), grid_.size(), out.size(), n_);
#pragma omp parallel for schedule(static) num_threads(threads_)
        for (Index i = 0; i < n_; ++i) {
            const auto si = static_cast<std::size_t>(i);
            T s = grainflow::coupling::void_fraction::detail::zero_value<T>();
            for (std::uint32_t e = offset_[si]; e < offset_[si + 1]; ++e) {
                const SubVolume& sv = parts_[e];
                s += sv.weight * cell_field[static_cast<std::size_t>(sv.cell)];
            }
            out[si] = s;
        }
    }

private:
    void ensure_capacity(std::size_t n) {
        if (volume_.size() < n || offset_.empty()) {  // offset_ has n + 1 entries, even for no particle
            // Grow by half again so that a slowly growing bed does not reallocate every step.
            const std::size_t m = std::max(n, volume_.size() + volume_.size() / 2);
            volume_.resize(m);
            count_.resize(m);
            offset_.resize(m + 1);
        }
    }
    /// (thread number, team size) inside a parallel region.
    static std::pair<std::size_t, std::size_t> thread_id() noexcept {
#ifdef _OPENMP
        return {static_cast<std::size_t>(omp_get_thread_num()), static_cast<std::size_t>(omp_get_num_threads())};
#else
        return {0, 1};
#endif
    }
    void require_exchange(const char* what) const {
        if (!exchange_ready_)
            grainflow::detail::fail("{} read before map_exchange for the current map_volume: map the drag "
                                    "coefficients first",
                                    what);
    }

    static_assert(max_parts <= 255, "the part count of a particle is stored in 8 bits");

    fluid::Grid grid_;
    Scheme scheme_;
    MappingSettings settings_;
    MappingStats stats_;
    int threads_ = 1;
    Index n_ = 0;
    bool exchange_ready_ = false;
    // per particle: volume, part count, first part in parts_ (compact, in particle order)
    std::vector<double> volume_;
    std::vector<std::uint8_t> count_;
    std::vector<std::uint32_t> offset_;
    std::vector<SubVolume> parts_;
    // per thread: scratch parts of its block, and the block's counts
    std::vector<std::vector<SubVolume>> scratch_;
    std::vector<std::size_t> thread_used_;
    std::vector<Index> thread_lost_, thread_relocated_;
    // cells that held shares at the last map_volume / map_exchange, and the range pass 3 visited
    std::size_t active_lo_ = 0, active_hi_ = 0, exchange_lo_ = 0, exchange_hi_ = 0;
    std::size_t range_lo_ = 0, range_hi_ = 0;
    // shares sorted by cell (CSR)
    std::vector<std::uint32_t> start_, cursor_;
    std::vector<std::uint32_t> entry_particle_;
    std::vector<double> entry_weight_;
    // per cell
    std::vector<double> open_volume_, solid_, af_, kv_, k_;
    std::vector<double> d32_;  // only for closures of size mixtures (map_sauter_diameter)
    std::vector<Vec3> mean_velocity_, source_, s_;
};

// ---- the reverse direction: cell-centred fields at points -------------------------------------

/// Trilinear interpolation at x of a cell-centred field (af, a cell pressure, ...) that never
/// reads a closed cell.
///
/// The stencil is the 8 cell centres around x (clamped at the box faces: zero gradient beyond
/// the outermost centres). Closed corners are dropped and the remaining weights renormalised, so
/// next to the cylinder wall the value is a weighted mean of the open neighbours. When x lies in
/// an open cell that cell is always a corner with weight >= 1/8, so the sum is never empty; when
/// no corner is open (x outside the fluid) the value is that of the nearest open cell of x's
/// layer (`CellLocator::nearest_open_cell`, x clamped into the box), or of x's clamped cell if
/// none is near.
///
/// The fluid velocity and grad p are staggered (face) fields: the fluid solver interpolates
/// those itself (`VansPiso::velocity_at`, `pressure_gradient_at`).
template <class T>
T interpolate_cell_field(const fluid::Grid& g, std::span<const T> field, const Vec3& x) {
    const Vec3& lo = g.origin();
    const std::array<int, 3> n = g.cells();
    std::array<int, 3> i0{};
    std::array<double, 3> t{};
    for (int a = 0; a < 3; ++a) {
        const double s = std::clamp((x[a] - lo[a]) / g.spacing(a) - 0.5, 0.0, static_cast<double>(n[a] - 1));
        const int q = std::min(static_cast<int>(s), n[a] - 2);
        i0[a] = q;
        t[a] = s - q;
    }
    T sum = detail::zero_value<T>();
    double wsum = 0.0;
    for (int corner = 0; corner < 8; ++corner) {
        const int ci = i0[0] + (corner & 1), cj = i0[1] + ((corner >> 1) & 1), ck = i0[2] + ((corner >> 2) & 1);
        if (!(g.open_fraction(ci, cj) > 0.0)) continue;
        const double w = ((corner & 1) ? t[0] : 1.0 - t[0]) * (((corner >> 1) & 1) ? t[1] : 1.0 - t[1]) *
                         (((corner >> 2) & 1) ? t[2] : 1.0 - t[2]);
        sum += w * field[static_cast<std::size_t>(g.index(ci, cj, ck))];
        wsum += w;
    }
    if (wsum > 1e-12) return T(sum / wsum);
    Vec3 xc = x;
    for (int a = 0; a < 3; ++a) xc[a] = std::clamp(x[a], lo[a], lo[a] + n[a] * g.spacing(a));
    Index c = CellLocator(g).nearest_open_cell(xc);
    if (c < 0) c = g.linear_cell_of(xc);
    return field[static_cast<std::size_t>(c)];
}

/// interpolate_cell_field at every position: out[i] = field(positions[i]), in parallel.
template <class T>
void interpolate_cell_field(const fluid::Grid& g, std::span<const T> field, std::span<const Vec3> positions,
                            std::span<T> out) {
    if (static_cast<Index>(field.size()) != g.size() || out.size() != positions.size())
        grainflow::detail::fail("interpolate_cell_field: the field has {} values for {} cells and the output {} slots "
                                "for {} positions; sizes must match",
                                field.size(), g.size(), out.size(), positions.size());
    const auto n = static_cast<Index>(positions.size());
#pragma omp parallel for schedule(static)
    for (Index i = 0; i < n; ++i)
        out[static_cast<std::size_t>(i)] = interpolate_cell_field<T>(g, field, positions[static_cast<std::size_t>(i)]);
}

}  // namespace grainflow::coupling::void_fraction
