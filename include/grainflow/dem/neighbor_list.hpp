#pragma once
#include <grainflow/core/large_pages.hpp>
#include <grainflow/core/types.hpp>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>
#ifdef _OPENMP
#include <omp.h>
#endif

namespace grainflow::dem {

/// Uniform cell grid for neighbour search. Points outside the box are clamped into the edge
/// cells, so a particle pressed into a wall is still found.
struct CellGrid {
    Vec3 origin = Vec3::Zero();
    double cell_size = 1.0;
    int nx = 1, ny = 1, nz = 1;

    CellGrid() = default;
    CellGrid(const Vec3& lo, const Vec3& hi, double min_cell_size) : origin(lo) {
        const Vec3 extent = hi - lo;
        auto count = [&](double e) { return std::max(1, static_cast<int>(std::floor(e / min_cell_size))); };
        nx = count(extent.x());
        ny = count(extent.y());
        nz = count(extent.z());
        // Cells at least min_cell_size wide in every direction: the 27-cell stencil then holds
        // every pair within the cut-off.
        cell_size = std::max({extent.x() / nx, extent.y() / ny, extent.z() / nz, min_cell_size});
    }
    std::size_t size() const { return static_cast<std::size_t>(nx) * ny * nz; }
    int clamp_coordinate(double v, double o, int n) const {
        const int c = static_cast<int>(std::floor((v - o) / cell_size));
        return std::clamp(c, 0, n - 1);
    }
    std::uint32_t cell_of(const Vec3& x) const {
        const int i = clamp_coordinate(x.x(), origin.x(), nx);
        const int j = clamp_coordinate(x.y(), origin.y(), ny);
        const int k = clamp_coordinate(x.z(), origin.z(), nz);
        return static_cast<std::uint32_t>((k * ny + j) * nx + i);
    }
};

/// Half Verlet list in compressed rows: partners of i are partners[offsets[i] .. offsets[i+1]),
/// all with index > i, sorted, within r_i + r_j + skin. Every entry carries the contact history
/// of its pair, and the history survives a rebuild and a re-ordering of the particles.
template <class History>
class VerletList {
public:
    std::vector<std::uint32_t> offsets{0};
    LargePageVector<std::uint32_t> partners;
    LargePageVector<History> history;

    std::size_t size() const { return partners.size(); }
    std::size_t particles() const { return offsets.size() - 1; }
    /// The cell-ordered runs the last build searched (1: all in cell order; 0: more than
    /// max_runs, searched through the members).
    std::size_t cell_ordered_runs() const { return run_begin_.empty() ? 0 : run_begin_.size() - 1; }

    /// Rebuilds the list for positions `x` (radii `r`) with cells listed in `cell_start`/`members`
    /// (members of cell c are members[cell_start[c] .. cell_start[c+1])). `old_of_new[i]` is the
    /// index particle i had at the previous build (empty: unchanged order). Histories of pairs
    /// that stay in the list are carried over; new pairs start from zero.
    void rebuild(std::span<const Vec3> x, std::span<const double> r, double skin, const CellGrid& grid,
                 std::span<const std::uint32_t> cell_of, std::span<const std::uint32_t> cell_start,
                 std::span<const std::uint32_t> members, std::span<const std::uint32_t> old_of_new, int threads) {
        const std::size_t n = x.size();
        old_offsets_.swap(offsets);
        old_partners_.swap(partners);
        old_history_.swap(history);
        const bool had_list = old_offsets_.size() == n + 1;
        offsets.assign(n + 1, 0);
        // Particles in cell order (the DEM re-sorts them so at each rebuild): every partner j > i
        // then lies in i's own cell after it or in a cell of higher index, 13 of the 26 around,
        // so half the stencil is searched. Particles in a few cell-ordered runs (the MPI
        // decomposition's owned particles, then its ghosts) search their own run so and every
        // later run over the whole stencil: a later run's particles all have higher indices. Any
        // other order takes the whole stencil through the members. The list is the same each way.
        plan_runs(cell_of, grid.size());
        const bool in_runs = !run_begin_.empty();
        const std::size_t runs = in_runs ? run_begin_.size() - 1 : 0, stride = grid.size() + 1;
        // Index range of cells c..d of run q: [start(q)[c], start(q)[d + 1]).
        auto start = [&](std::size_t q) -> const std::uint32_t* {
            return runs == 1 ? cell_start.data() : run_start_.data() + q * stride;
        };
        const int nthreads = std::max(1, threads);
        thread_partners_.resize(nthreads);
        thread_begin_.assign(nthreads + 1, 0);

#pragma omp parallel num_threads(nthreads)
        {
#ifdef _OPENMP
            const int t = omp_get_thread_num();
            const int nt = omp_get_num_threads();
#else
            const int t = 0, nt = 1;
#endif
            const std::size_t begin = n * t / nt, end = n * (t + 1) / nt;
            auto& local = thread_partners_[t];
            local.clear();
            std::size_t run = 0;
            for (std::size_t i = begin; i < end; ++i) {
                const std::size_t first = local.size();
                const std::uint32_t c = cell_of[i];
                const int ci = static_cast<int>(c % grid.nx);
                const int cj = static_cast<int>((c / grid.nx) % grid.ny);
                const int ck = static_cast<int>(c / (static_cast<std::uint32_t>(grid.nx) * grid.ny));
                const Vec3 xi = x[i];
                const double ri = r[i] + skin;
                auto search = [&](std::uint32_t from, std::uint32_t to) {
                    for (std::uint32_t j = from; j < to; ++j) {
                        const double cut = ri + r[j];
                        if ((xi - x[j]).squaredNorm() < cut * cut) local.push_back(j);
                    }
                };
                if (in_runs) {
                    while (i >= run_begin_[run + 1]) ++run;
                    const std::uint32_t* own = start(run);
                    search(static_cast<std::uint32_t>(i) + 1, own[c + 1]);
                    for (int dk = 0; dk <= 1; ++dk) {
                        const int kk = ck + dk;
                        if (kk >= grid.nz) continue;
                        for (int dj = dk ? -1 : 0; dj <= 1; ++dj) {
                            const int jj = cj + dj;
                            if (jj < 0 || jj >= grid.ny) continue;
                            // Cells of row (jj, kk) after c: the whole row in a higher layer or row.
                            const int i_lo = std::max(0, (dk || dj) ? ci - 1 : ci + 1), i_hi = std::min(grid.nx - 1, ci + 1);
                            if (i_lo > i_hi) continue;
                            const std::size_t row = (static_cast<std::size_t>(kk) * grid.ny + jj) * grid.nx;
                            // Cells i_lo..i_hi of a row are contiguous, and so are their particles.
                            search(own[row + i_lo], own[row + i_hi + 1]);
                        }
                    }
                    // Later runs in increasing cell order: their indices then increase too.
                    const int i_lo = std::max(0, ci - 1), i_hi = std::min(grid.nx - 1, ci + 1);
                    for (std::size_t q = run + 1; q < runs; ++q) {
                        const std::uint32_t* later = start(q);
                        for (int kk = std::max(0, ck - 1); kk <= std::min(grid.nz - 1, ck + 1); ++kk)
                            for (int jj = std::max(0, cj - 1); jj <= std::min(grid.ny - 1, cj + 1); ++jj) {
                                const std::size_t row = (static_cast<std::size_t>(kk) * grid.ny + jj) * grid.nx;
                                search(later[row + i_lo], later[row + i_hi + 1]);
                            }
                    }
                    offsets[i + 1] = static_cast<std::uint32_t>(local.size() - first);
                    continue;
                }
                for (int dk = -1; dk <= 1; ++dk) {
                    const int kk = ck + dk;
                    if (kk < 0 || kk >= grid.nz) continue;
                    for (int dj = -1; dj <= 1; ++dj) {
                        const int jj = cj + dj;
                        if (jj < 0 || jj >= grid.ny) continue;
                        for (int di = -1; di <= 1; ++di) {
                            const int ii = ci + di;
                            if (ii < 0 || ii >= grid.nx) continue;
                            const std::size_t cell = (static_cast<std::size_t>(kk) * grid.ny + jj) * grid.nx + ii;
                            for (std::uint32_t m = cell_start[cell]; m < cell_start[cell + 1]; ++m) {
                                const std::uint32_t j = members[m];
                                if (j <= i) continue;
                                const double cut = ri + r[j];
                                if ((xi - x[j]).squaredNorm() < cut * cut) local.push_back(j);
                            }
                        }
                    }
                }
                std::sort(local.begin() + first, local.end());
                offsets[i + 1] = static_cast<std::uint32_t>(local.size() - first);
            }
            thread_begin_[t + 1] = local.size();
#pragma omp barrier
#pragma omp single
            {
                for (std::size_t i = 0; i < n; ++i) offsets[i + 1] += offsets[i];
                partners.resize(offsets[n]);
                history.resize(offsets[n]);
            }
            std::copy(local.begin(), local.end(), partners.begin() + offsets[begin]);
            for (std::size_t i = begin; i < end; ++i) {
                for (std::uint32_t k = offsets[i]; k < offsets[i + 1]; ++k) {
                    history[k] = had_list ? carried_history(i, partners[k], old_of_new) : History{};
                }
            }
        }
    }

    /// Most cell-ordered runs the list searches run by run; more take the whole stencil through
    /// the members (each later run costs a whole stencil per particle).
    static constexpr std::size_t max_runs = 4;

private:
    /// Splits 0..n-1 into the runs in which the cells do not decrease (run_begin_, with n last;
    /// empty when there are more than max_runs) and, for two or more, each run's first index
    /// in every cell (run_start_, grid.size() + 1 per run).
    void plan_runs(std::span<const std::uint32_t> cell_of, std::size_t cells) {
        const std::size_t n = cell_of.size();
        run_begin_.assign(1, 0);
        for (std::size_t i = 1; i < n; ++i) {
            if (cell_of[i] >= cell_of[i - 1]) continue;
            if (run_begin_.size() == max_runs) {
                run_begin_.clear();
                return;
            }
            run_begin_.push_back(static_cast<std::uint32_t>(i));
        }
        run_begin_.push_back(static_cast<std::uint32_t>(n));
        const std::size_t runs = run_begin_.size() - 1;
        if (runs == 1) return;  // cell_start is the one run's
        run_start_.assign(runs * (cells + 1), 0);
        for (std::size_t q = 0; q < runs; ++q) {
            std::uint32_t* s = run_start_.data() + q * (cells + 1);
            for (std::size_t i = run_begin_[q]; i < run_begin_[q + 1]; ++i) ++s[cell_of[i] + 1];
            s[0] = run_begin_[q];
            for (std::size_t c = 0; c < cells; ++c) s[c + 1] += s[c];
        }
    }

    /// The history the pair (i, j) had at the previous build, in the current orientation.
    History carried_history(std::size_t i, std::uint32_t j, std::span<const std::uint32_t> old_of_new) const {
        const std::uint32_t oi = old_of_new.empty() ? static_cast<std::uint32_t>(i) : old_of_new[i];
        const std::uint32_t oj = old_of_new.empty() ? j : old_of_new[j];
        const std::uint32_t owner = std::min(oi, oj), other = std::max(oi, oj);
        for (std::uint32_t k = old_offsets_[owner]; k < old_offsets_[owner + 1]; ++k) {
            if (old_partners_[k] == other) {
                History h = old_history_[k];
                if (owner != oi) h.flip();  // the pair's normal now points the other way
                return h;
            }
            if (old_partners_[k] > other) break;
        }
        return History{};
    }

    std::vector<std::uint32_t> old_offsets_;
    LargePageVector<std::uint32_t> old_partners_;
    LargePageVector<History> old_history_;
    std::vector<std::vector<std::uint32_t>> thread_partners_;
    std::vector<std::size_t> thread_begin_;
    std::vector<std::uint32_t> run_begin_, run_start_;
};

}  // namespace grainflow::dem
