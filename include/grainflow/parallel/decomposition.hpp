#pragma once
// The Cartesian block decomposition that an MPI run shares between its fluid grid and its
// particles: each rank owns a block of cells (cut on cell faces) and the particles whose centres
// lie in it. Pure arithmetic, without MPI, so that a program can check a decomposition (and say
// what is wrong with it) before any rank starts to work.
#include <grainflow/core/error.hpp>
#include <grainflow/core/types.hpp>
#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <span>
#include <vector>
#include <string>
#include <string_view>

namespace grainflow::parallel {

/// Ranks along x, y and z.
using RankGrid = std::array<int, 3>;

/// Parses "NX,NY,NZ" (the --decomposition option) into ranks per axis, each >= 1.
inline RankGrid parse_decomposition(std::string_view text) {
    RankGrid r{};
    std::size_t axis = 0, start = 0;
    for (std::size_t k = 0; k <= text.size(); ++k) {
        if (k < text.size() && text[k] != ',') continue;
        const std::string_view part = text.substr(start, k - start);
        int value = 0;
        const auto [end, ec] = std::from_chars(part.data(), part.data() + part.size(), value);
        if (axis >= 3 || part.empty() || ec != std::errc{} || end != part.data() + part.size() || value < 1)
            grainflow::detail::fail("--decomposition {} is not three whole numbers >= 1: give the ranks along x, y and "
                                    "z as NX,NY,NZ, e.g. 1,1,2 for two slabs along the column axis",
                                    std::string(text));
        r[axis++] = value;
        start = k + 1;
    }
    if (axis != 3)
        grainflow::detail::fail("--decomposition {} names {} axes: give the ranks along x, y and z as NX,NY,NZ, e.g. 1,1,2",
                                std::string(text), axis);
    return r;
}

/// A box of cells `cells` (NX, NY, NZ) over [lo, hi] cut into ranks[0] x ranks[1] x ranks[2] blocks
/// on cell faces, as evenly as whole cells allow (block c of P along an axis of N cells holds
/// cells N c / P .. N (c + 1) / P - 1). Rank r sits at (cx, cy, cz) with r = (cz PY + cy) PX + cx.
///
/// A particle belongs to the block of the cell its centre is in; a centre outside the box (a
/// sphere pressed into a wall) counts as in the nearest cell, so every particle has one owner.
class BlockDecomposition {
public:
    BlockDecomposition() = default;

    /// Checks the decomposition for `rank_count` ranks: the ranks multiply to it, and every block
    /// is at least two cells and `min_thickness` metres thick along each cut axis (the contact
    /// cut-off plus the Verlet skin, so that a particle's contacts reach only the neighbouring
    /// blocks). The messages name the values and the fix.
    BlockDecomposition(RankGrid ranks, std::array<int, 3> cells, const Vec3& lo, const Vec3& hi, int rank_count,
                       double min_thickness)
        : ranks_(ranks), cells_(cells), lo_(lo), hi_(hi) {
        for (int a = 0; a < 3; ++a) {
            if (cells_[a] < 1) grainflow::detail::fail("the grid has {} cells along axis {}: it needs at least 1", cells_[a], a);
            if (ranks_[a] < 1)
                grainflow::detail::fail("the decomposition has {} ranks along axis {}: give at least 1", ranks_[a], a);
            if (!(hi_[a] > lo_[a]))
                grainflow::detail::fail("the decomposed box spans [{}, {}] m along axis {}: it must have a positive extent",
                                        lo_[a], hi_[a], a);
        }
        const long product = static_cast<long>(ranks_[0]) * ranks_[1] * ranks_[2];
        if (product != rank_count)
            grainflow::detail::fail("--decomposition {},{},{} makes {} blocks, but the run has {} ranks: give three "
                                    "numbers whose product is {} (e.g. 1,1,{} for slabs along the column axis)",
                                    ranks_[0], ranks_[1], ranks_[2], product, rank_count, rank_count, rank_count);
        static constexpr const char* axis_name[3] = {"x", "y", "z"};
        for (int a = 0; a < 3; ++a) {
            starts_[a].resize(static_cast<std::size_t>(ranks_[a]) + 1);
            for (int c = 0; c <= ranks_[a]; ++c)
                starts_[a][c] = static_cast<int>(static_cast<long>(cells_[a]) * c / ranks_[a]);
            min_cells_[a] = std::max(2, static_cast<int>(std::ceil(min_thickness / cell_size(a) - 1e-9)));
            if (ranks_[a] == 1) continue;
            const int thinnest = cells_[a] / ranks_[a];  // the smallest block holds floor(N / P) cells
            const double h = cell_size(a), thickness = thinnest * h;
            if (thinnest < 2 || thickness < min_thickness)
                grainflow::detail::fail(
                    "--decomposition {},{},{} cuts the {} cells along {} into blocks of {} cells ({} m): a block "
                    "must be at least 2 cells and {} m (the contact cut-off plus the skin) thick; use at most {} "
                    "ranks along {}",
                    ranks_[0], ranks_[1], ranks_[2], cells_[a], axis_name[a], thinnest, thickness, min_thickness,
                    max_ranks_along(a, min_thickness), axis_name[a]);
        }
    }

    const RankGrid& ranks() const { return ranks_; }
    const std::array<int, 3>& cells() const { return cells_; }
    int rank_count() const { return ranks_[0] * ranks_[1] * ranks_[2]; }
    double cell_size(int axis) const { return (hi_[axis] - lo_[axis]) / cells_[axis]; }

    /// The block coordinates of rank r, and back.
    std::array<int, 3> coordinates(int rank) const {
        return {rank % ranks_[0], (rank / ranks_[0]) % ranks_[1], rank / (ranks_[0] * ranks_[1])};
    }
    int rank_at(const std::array<int, 3>& c) const { return (c[2] * ranks_[1] + c[1]) * ranks_[0] + c[0]; }

    /// Moves the cuts so that each block holds about as many of the particles at `positions` as
    /// the others (along each cut axis by the particles' count per cell layer: slabs balance
    /// exactly to a layer), keeping every block at least as thick as the checks asked. A bed in a
    /// tall column then gets slabs through the bed instead of most ranks over empty fluid.
    BlockDecomposition& balance(std::span<const Vec3> positions) {
        for (int a = 0; a < 3; ++a)
            if (ranks_[a] > 1) balance_layers(a, particles_per_layer(a, positions));
        return *this;
    }

    /// The count of the particles at `positions` in each cell layer along `axis`: the work
    /// balance() balances (a rank's own share of it, for the MPI DEM's rebalance, which sums
    /// them over the ranks).
    std::vector<double> particles_per_layer(int axis, std::span<const Vec3> positions) const {
        std::vector<double> per_layer(static_cast<std::size_t>(cells_[axis]), 0.0);
        for (const Vec3& x : positions) per_layer[static_cast<std::size_t>(cell_along(axis, x[axis]))] += 1.0;
        return per_layer;
    }

    /// Moves the cuts along `axis` so that each block holds about an equal share of the work
    /// `cost[k]` of cell layer k (any unit, >= 0; e.g. a coupled model's particles and cells per
    /// layer, each at its cost), keeping every block at least as thick as the checks asked.
    /// With `align` > 1 each cut moves to the nearest multiple of `align` layers the checks
    /// allow: the pressure solve over ranks coarsens a slab on its rank only while the slab
    /// starts on an even layer (parallel/distributed_multigrid.hpp), so a fluid cut at a
    /// multiple of 4 keeps two levels on the ranks.
    BlockDecomposition& balance_layers(int axis, std::span<const double> cost, int align = 1) {
        if (align < 1)
            grainflow::detail::fail("a balance's cut alignment of {} layers is out of range: give 1 or more", align);
        const int p = ranks_[axis], n = cells_[axis], m = min_cells_[axis];
        if (cost.size() != static_cast<std::size_t>(n))
            grainflow::detail::fail("a balance along axis {} got the work of {} cell layers; the grid has {}", axis,
                                    cost.size(), n);
        if (p == 1) return *this;
        double total = 0.0;
        for (double c : cost) total += c;
        std::vector<int>& st = starts_[axis];
        double seen = 0.0;
        int k = 0;
        for (int c = 1; c < p; ++c) {
            const double share = total * c / p;
            // The last layer boundary at or below this block's share, within the room the
            // blocks before and after it need.
            while (k < n && seen + cost[static_cast<std::size_t>(k)] <= share) seen += cost[static_cast<std::size_t>(k++)];
            // Or the boundary after it when that is nearer the share: a dense layer (a packed bed's
            // holds 4-5 % of its particles) would otherwise always go to the block above.
            if (k < n && seen + cost[static_cast<std::size_t>(k)] - share < share - seen)
                seen += cost[static_cast<std::size_t>(k++)];
            const int lo = st[c - 1] + m, hi = n - (p - c) * m;
            int cut = std::clamp(k, lo, hi);
            if (align > 1) {
                const int down = cut / align * align, up = down + align;
                const int nearest = cut - down <= up - cut ? down : up;
                if (nearest >= lo && nearest <= hi) cut = nearest;
                else if (down >= lo && down <= hi) cut = down;
                else if (up >= lo && up <= hi) cut = up;
            }
            while (k < cut) seen += cost[static_cast<std::size_t>(k++)];
            while (k > cut) seen -= cost[static_cast<std::size_t>(--k)];
            st[c] = cut;
        }
        return *this;
    }

    /// Whether the two cut the same cells at the same layers.
    bool same_cuts(const BlockDecomposition& other) const {
        return ranks_ == other.ranks_ && cells_ == other.cells_ && starts_ == other.starts_;
    }

    /// The cuts as restart state (the first layer of each block along each axis, then the
    /// layer count): a run that rebalanced restores its blocks as they were.
    template <class V>
    void visit_cuts(V&& v) {
        v("mpi/cuts_x", starts_[0]);
        v("mpi/cuts_y", starts_[1]);
        v("mpi/cuts_z", starts_[2]);
    }
    /// After visit_cuts: whether the restored cuts fit this decomposition (its ranks and cells,
    /// every block as thick as the checks asked).
    bool cuts_fit() const {
        for (int a = 0; a < 3; ++a) {
            const auto& st = starts_[a];
            if (st.size() != static_cast<std::size_t>(ranks_[a]) + 1 || st.front() != 0 || st.back() != cells_[a]) return false;
            for (std::size_t c = 0; c + 1 < st.size(); ++c)
                if (ranks_[a] > 1 && st[c + 1] - st[c] < min_cells_[a]) return false;
        }
        return true;
    }

    /// The first cell of block c along `axis`, and one past its last (c = P gives N).
    int first_cell(int axis, int c) const { return starts_[axis][static_cast<std::size_t>(c)]; }
    /// Rank r's cells along each axis: [begin, end).
    std::array<int, 3> cell_begin(int rank) const {
        const auto c = coordinates(rank);
        return {first_cell(0, c[0]), first_cell(1, c[1]), first_cell(2, c[2])};
    }
    std::array<int, 3> cell_end(int rank) const {
        const auto c = coordinates(rank);
        return {first_cell(0, c[0] + 1), first_cell(1, c[1] + 1), first_cell(2, c[2] + 1)};
    }

    /// The rank owning a particle centred at x.
    int owner_of(const Vec3& x) const {
        std::array<int, 3> c{};
        for (int a = 0; a < 3; ++a) c[a] = block_along(a, cell_along(a, x[a]));
        return rank_at(c);
    }

    /// The distance from x to rank r's block, with the blocks at the edge of the box reaching
    /// out to infinity (they own what lies beyond it): 0 inside.
    double distance_to_block(const Vec3& x, int rank) const {
        const auto c = coordinates(rank);
        double d2 = 0.0;
        for (int a = 0; a < 3; ++a) {
            const double h = cell_size(a);
            const double below = c[a] == 0 ? -INFINITY : lo_[a] + first_cell(a, c[a]) * h;
            const double above = c[a] == ranks_[a] - 1 ? INFINITY : lo_[a] + first_cell(a, c[a] + 1) * h;
            const double gap = x[a] < below ? below - x[a] : (x[a] > above ? x[a] - above : 0.0);
            d2 += gap * gap;
        }
        return std::sqrt(d2);
    }

private:
    int cell_along(int axis, double v) const {
        const int k = static_cast<int>(std::floor((v - lo_[axis]) / cell_size(axis)));
        return std::clamp(k, 0, cells_[axis] - 1);
    }
    /// The block along `axis` holding cell k: the last c with first_cell(c) <= k.
    int block_along(int axis, int k) const {
        int c = static_cast<int>(static_cast<long>(k) * ranks_[axis] / cells_[axis]);
        while (c + 1 < ranks_[axis] && first_cell(axis, c + 1) <= k) ++c;
        while (c > 0 && first_cell(axis, c) > k) --c;
        return c;
    }
    /// The most ranks along `axis` whose thinnest block passes the checks (1 when none does).
    int max_ranks_along(int axis, double min_thickness) const {
        for (int p = cells_[axis] / 2; p > 1; --p)
            if ((cells_[axis] / p) * cell_size(axis) >= min_thickness) return p;
        return 1;
    }

    RankGrid ranks_{1, 1, 1};
    std::array<std::vector<int>, 3> starts_{std::vector<int>{0, 1}, std::vector<int>{0, 1}, std::vector<int>{0, 1}};
    std::array<int, 3> min_cells_{2, 2, 2};  // the thinnest block allowed along each axis, in cells
    std::array<int, 3> cells_{1, 1, 1};
    Vec3 lo_ = Vec3::Zero(), hi_ = Vec3::Ones();
};

}  // namespace grainflow::parallel
