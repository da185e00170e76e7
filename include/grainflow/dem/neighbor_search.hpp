#pragma once
// Neighbour search of the DEM: the cell grid over the column, the particles binned into its
// cells, the spatial sort, and the candidate contacts between list builds with their histories:
// pairs in the Verlet list (neighbor_list.hpp), walls in a per-particle mask with a history slot
// per wall. It decides when the next build is due (a particle moved more than half the skin).
#include <grainflow/core/error.hpp>
#include <grainflow/dem/neighbor_list.hpp>
#include <grainflow/geometry/walls.hpp>
#include <grainflow/particles/particle_set.hpp>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

namespace grainflow::dem {

/// Particles binned into the cells of a CellGrid: the members of cell c are
/// members[cell_start[c] .. cell_start[c + 1]), in index order within a cell.
struct CellBinning {
    std::vector<std::uint32_t> cell_of, cell_start, members;

    void bin(std::span<const Vec3> x, const CellGrid& grid) {
        const std::size_t n = x.size();
        cell_of.resize(n);
        cell_start.assign(grid.size() + 1, 0);
        for (std::size_t i = 0; i < n; ++i) {
            cell_of[i] = grid.cell_of(x[i]);
            ++cell_start[cell_of[i] + 1];
        }
        for (std::size_t c = 0; c < grid.size(); ++c) cell_start[c + 1] += cell_start[c];
        members.resize(n);
        fill_.assign(cell_start.begin(), cell_start.end() - 1);
        for (std::size_t i = 0; i < n; ++i) members[fill_[cell_of[i]]++] = static_cast<std::uint32_t>(i);
    }

private:
    std::vector<std::uint32_t> fill_;
};

/// The candidate contacts of every particle between two list builds, and how they are rebuilt.
/// A build: plan_rebuild() bins the particles and, when a spatial sort is due, says the order to
/// put them in; the caller re-orders its own per-particle arrays; rebuild() then re-orders the
/// wall histories, rebuilds the list carrying the pair histories over, and marks the walls in
/// reach.
template <class History>
class NeighborSearch {
public:
    NeighborSearch() = default;
    /// `skin` as the Verlet list's; a spatial sort at every `sort_every`-th build (0: never);
    /// `particles` and `walls` size the wall histories.
    NeighborSearch(double skin, int sort_every, std::size_t particles, std::size_t walls)
        : skin_(skin), sort_every_(sort_every) {
        require_positive("Verlet skin", skin_);
        if (walls > 32) grainflow::detail::fail("the column has {} walls; at most 32 are supported", walls);
        wall_history_.assign(particles * walls, History{});
    }

    /// Cells over `lo`..`hi` at least 2 r_max + skin wide: every pair within the cut-off is then
    /// in the 27 cells around a particle.
    void set_cells(const Vec3& lo, const Vec3& hi, double max_radius) { grid_ = CellGrid(lo, hi, 2.0 * max_radius + skin_); }

    double skin() const { return skin_; }
    const CellGrid& grid() const { return grid_; }
    const CellBinning& binning() const { return bins_; }
    std::uint64_t rebuilds() const { return rebuilds_; }
    const VerletList<History>& list() const { return list_; }
    VerletList<History>& list() { return list_; }
    /// The contact histories of particle i with each wall are wall_history()[i * walls + w].
    const LargePageVector<History>& wall_history() const { return wall_history_; }
    LargePageVector<History>& wall_history() { return wall_history_; }
    /// Bit w of wall_mask()[i]: wall w was within r_i + skin of particle i at the last build.
    const std::vector<std::uint32_t>& wall_mask() const { return wall_mask_; }
    const std::vector<Vec3>& reference_positions() const { return reference_position_; }

    /// A build is due once a particle has moved more than half the skin since the last: two
    /// particles approaching each other then may have closed the whole skin.
    bool rebuild_due(double max_move2) const { return max_move2 > 0.25 * skin_ * skin_; }

    /// Bins the particles at `x` for a scheduled build, and counts it. Returns the order
    /// (old_of_new: the index each particle had) of the spatial sort when one is due at this
    /// build, else an empty list: the caller puts its arrays in that order before rebuild().
    std::span<const std::uint32_t> plan_rebuild(std::span<const Vec3> x) {
        const bool sort = sort_every_ > 0 && (rebuilds_ % static_cast<std::uint64_t>(sort_every_) == 0);
        ++rebuilds_;
        bins_.bin(x, grid_);
        order_.clear();
        if (sort) order_.assign(bins_.members.begin(), bins_.members.end());
        return order_;
    }

    /// Rebuilds the list for the particles at `x` (radii `r`), which were put in the order
    /// `old_of_new` since the last build (empty: the order is unchanged and plan_rebuild() binned
    /// them): the wall histories follow the particles, the pair histories are carried over, and
    /// the walls within reach are marked.
    void rebuild(std::span<const Vec3> x, std::span<const double> r, std::span<const std::uint32_t> old_of_new,
                 const geometry::Walls& walls, int threads) {
        if (!old_of_new.empty()) {
            particles::permute_rows(wall_history_, old_of_new, walls.size());
            bins_.bin(x, grid_);  // members are now 0..n-1 in cell order after a sort
        }
        list_.rebuild(x, r, skin_, grid_, bins_.cell_of, bins_.cell_start, bins_.members, old_of_new, threads);
        reference_position_.assign(x.begin(), x.end());
        mark_walls(x, r, walls);
    }

    /// Forgets every contact history, of pairs and walls.
    void clear_histories() {
        for (auto& h : list_.history) h.reset();
        for (auto& h : wall_history_) h.reset();
    }

    /// Restart state: the build count (it schedules the sorts), the list with its histories, the
    /// wall histories, the positions of the last build and the wall mask.
    template <class V>
    void visit_state(V&& v) {
        v("rebuilds", rebuilds_);
        v("list/offsets", list_.offsets);
        v("list/partners", list_.partners);
        v("list/history", list_.history);
        v("wall_history", wall_history_);
        v("reference_position", reference_position_);
        v("wall_mask", wall_mask_);
    }
    /// Whether restored state fits `n` particles among `walls` walls.
    bool fits(std::size_t n, std::size_t walls) const {
        bool ok = list_.offsets.size() == n + 1 && list_.offsets.back() == list_.partners.size() &&
                  list_.history.size() == list_.partners.size() && wall_history_.size() == n * walls &&
                  reference_position_.size() == n && wall_mask_.size() == n;
        for (std::size_t k = 0; ok && k < list_.partners.size(); ++k) ok = list_.partners[k] < n;
        return ok;
    }

private:
    /// Marks, per particle, the walls within its radius plus the skin: only those can touch it
    /// before the next build (no particle moves more than half the skin in between). A contact
    /// that separates while marked has its history reset, so dropping a wall from the mask never
    /// strands a history.
    void mark_walls(std::span<const Vec3> x, std::span<const double> r, const geometry::Walls& walls) {
        const std::size_t n = x.size(), nplanes = walls.planes.size();
        wall_mask_.assign(n, 0u);
        for (std::size_t i = 0; i < n; ++i) {
            const double reach = r[i] + skin_;
            std::uint32_t mask = 0;
            for (std::size_t w = 0; w < nplanes; ++w)
                if (walls.planes[w].distance(x[i]) < reach) mask |= 1u << w;
            for (std::size_t c = 0; c < walls.cylinders.size(); ++c) {
                const auto& cyl = walls.cylinders[c];
                const double rho = std::hypot(x[i].x() - cyl.centre_x, x[i].y() - cyl.centre_y);
                if (cyl.radius - rho < reach) mask |= 1u << (nplanes + c);
            }
            wall_mask_[i] = mask;
        }
    }

    double skin_ = 0.0;
    int sort_every_ = 1;
    std::uint64_t rebuilds_ = 0;
    CellGrid grid_;
    CellBinning bins_;
    std::vector<std::uint32_t> order_;  // old_of_new of the sort planned for this build
    VerletList<History> list_;
    LargePageVector<History> wall_history_;
    std::vector<Vec3> reference_position_;
    std::vector<std::uint32_t> wall_mask_;
};

}  // namespace grainflow::dem
