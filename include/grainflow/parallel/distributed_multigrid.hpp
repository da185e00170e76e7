#pragma once
// The pressure equation over MPI ranks: the library's multigrid-preconditioned CG
// (fluid/linear_solver/multigrid.hpp) on a 7-point system cut into slabs of cell layers along z,
// one slab per rank, with a one-layer halo exchanged with the ranks below and above.
//
// The multigrid hierarchy is the one-rank solver's, level for level: a level is coarsened on the
// ranks while every slab starts on an even layer (each coarse cell's children, layers 2k and
// 2k + 1, then sit on one rank), and the first level where that fails, or where the one-rank
// hierarchy would stop, is gathered on rank 0 and solved there by the one-rank solver from that
// level on (its remaining levels and its Cholesky). Red-black Gauss-Seidel updates a colour from
// the other colour only, so a sweep over slabs with fresh halos gives the one-rank sweep's values;
// restriction and prolongation are local. What differs from one rank is the CG's dot products:
// each rank sums its slab (core/ordered_sum.hpp) and the ranks' sums are added in rank order
// (Communicator::sum_ordered), so a solve is reproducible at a given rank and thread count and
// agrees with the one-rank solve to rounding.
//
// Blocks cut along x or y are not supported yet (the decomposition's slabs along z are its
// default; BlockDecomposition::cell_begin/cell_end give a rank's layers).
#include <grainflow/core/error.hpp>
#include <grainflow/core/ordered_sum.hpp>
#include <grainflow/fluid/linear_solver/multigrid.hpp>
#include <grainflow/fluid/linear_solver/stencil.hpp>
#include <grainflow/parallel/communicator.hpp>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

namespace grainflow::parallel {

/// Layers k0 .. k0 + nz - 1 of a 7-point system of nx x ny x nz_global cells (the notation of
/// fluid::StencilSystem), held by one rank: its cells' diagonals and couplings (cz of the top
/// layer couples it to the first layer of the rank above, 0 on the global top layer) and the
/// coupling of its first layer with the layer below (`cz_below`, nx * ny values, 0 at k0 = 0).
struct SlabSystem {
    int nx = 0, ny = 0, nz = 0;
    int k0 = 0, nz_global = 0;
    std::vector<double> diag, cx, cy, cz, cz_below;
    std::vector<std::uint8_t> active;

    Index layer() const { return static_cast<Index>(nx) * ny; }
    Index size() const { return layer() * nz; }

    /// Layers [k_begin, k_end) of the whole system `a`.
    static SlabSystem cut(const fluid::StencilSystem& a, int k_begin, int k_end) {
        SlabSystem s;
        s.cut_from(a, k_begin, k_end);
        return s;
    }
    /// cut into this slab, keeping its memory (a fluid solver cuts its system at every step).
    void cut_from(const fluid::StencilSystem& a, int k_begin, int k_end) {
        if (k_begin < 0 || k_end > a.nz || k_end <= k_begin)
            grainflow::detail::fail("a slab of layers [{}, {}) does not fit a system of {} layers: each rank needs "
                                    "at least one layer, and the slabs must lie in 0 .. {}",
                                    k_begin, k_end, a.nz, a.nz);
        SlabSystem& s = *this;
        s.nx = a.nx, s.ny = a.ny, s.nz = k_end - k_begin, s.k0 = k_begin, s.nz_global = a.nz;
        const Index l = s.layer(), from = l * k_begin, to = l * k_end;
        auto take = [&](const auto& v, auto& out) { out.assign(v.begin() + from, v.begin() + to); };
        take(a.diag, s.diag);
        take(a.cx, s.cx);
        take(a.cy, s.cy);
        take(a.cz, s.cz);
        take(a.active, s.active);
        s.cz_below.assign(static_cast<std::size_t>(l), 0.0);
        if (k_begin > 0) std::copy(a.cz.begin() + from - l, a.cz.begin() + from, s.cz_below.begin());
    }
};

/// Multigrid-preconditioned CG over the ranks of `comm` (one slab each, in rank order from the
/// bottom): the same settings and the same hierarchy as fluid::solvers::Multigrid. Every call is
/// collective. Vectors are the rank's slab, layer by layer as the slab's arrays.
class DistributedMultigrid {
public:
    fluid::solvers::MultigridSettings settings;

    explicit DistributedMultigrid(Communicator comm, fluid::solvers::MultigridSettings s = {})
        : settings(s), comm_(comm), root_solver_(s) {}

    static constexpr std::string_view name() { return "multigrid-pcg over ranks"; }
    void set_execution(const ExecutionContext& e) {
        threads_ = e.thread_count();
        root_solver_.set_execution(e);
    }
    /// Levels of the hierarchy (the one-rank solver's count), and how many of them are coarsened
    /// on the ranks before the rest is gathered on rank 0.
    int levels() const { return distributed_levels_ + root_levels_; }
    int distributed_levels() const { return distributed_levels_; }

    void setup(const SlabSystem& a) {
        if (settings.pre_smooth < 1 || settings.post_smooth != settings.pre_smooth)
            grainflow::detail::fail("multigrid smoothing sweeps = {}/{} is out of range: pre and post must be equal and "
                                    ">= 1 (a symmetric cycle is needed by CG)",
                                    settings.pre_smooth, settings.post_smooth);
        check_slabs(a);
        fine_ = &a;
        levels_.clear();
        levels_.reserve(64);  // a level's system is its own or the caller's: no reallocation
        levels_.emplace_back();
        levels_[0].a = &a;
        size_level(levels_[0]);
        const SlabSystem* f = &a;
        for (;;) {
            const bool one_rank_coarsens = static_cast<Index>(f->nx) * f->ny * f->nz_global > settings.coarsest_cells &&
                                           std::min({f->nx, f->ny, f->nz_global}) >= 2;
            if (!one_rank_coarsens || comm_.any(f->k0 % 2 != 0)) break;
            Level& next = levels_.emplace_back();
            coarsen(*f, next.coarse);
            next.a = &next.coarse;
            size_level(next);
            f = next.a;
        }
        distributed_levels_ = static_cast<int>(levels_.size()) - 1;
        gather_root_system(*f);
        root_levels_ = comm_.rank() == 0 ? root_solver_.levels() : 0;
        root_levels_ = static_cast<int>(comm_.max(static_cast<double>(root_levels_)));
        const auto n = static_cast<std::size_t>(a.size()), padded = n + 2 * static_cast<std::size_t>(a.layer());
        r_.assign(n, 0.0), z_.assign(n, 0.0), q_.assign(n, 0.0);
        p_.assign(padded, 0.0), xp_.assign(padded, 0.0);
    }

    fluid::SolveStats solve(const SlabSystem& a, std::span<const double> b, std::span<double> x,
                            const fluid::SolveControl& c) {
        if (fine_ != &a) setup(a);
        const Index n = a.size(), l = a.layer();
        if (static_cast<Index>(b.size()) != n || static_cast<Index>(x.size()) != n)
            grainflow::detail::fail("the pressure vectors hold {} and {} values, the rank's slab {} cells", b.size(),
                                    x.size(), n);
        fluid::SolveStats st;
        std::copy(x.begin(), x.end(), xp_.begin() + l);
        apply(a, xp_, q_);
        const auto r0 = sum(n, [&](Index i, std::array<double, 2>& s) {
            r_[i] = a.active[i] ? b[i] - q_[i] : 0.0;
            s[0] += r_[i] * r_[i];
            s[1] += r_[i];
        });
        double rr = r0[0], rs = r0[1];
        const double target = std::max(c.tolerance * c.scale, c.relative_tolerance * std::sqrt(rr));
        st.initial_residual = std::sqrt(rr) / c.scale;
        st.final_residual = st.initial_residual;
        if (std::sqrt(rr) <= target && std::abs(rs) <= c.sum_target) {
            st.converged = true;
            return st;
        }
        precondition(a, r_, z_);
        double rz = dot(r_, z_);
        std::copy(z_.begin(), z_.end(), p_.begin() + l);
        for (int it = 1; it <= c.max_iterations; ++it) {
            apply(a, p_, q_);
            const double alpha = rz / dot(std::span<const double>(p_).subspan(static_cast<std::size_t>(l), n), q_);
            const auto ri = sum(n, [&](Index i, std::array<double, 2>& s) {
                x[i] += alpha * p_[i + l];
                r_[i] -= alpha * q_[i];
                s[0] += r_[i] * r_[i];
                s[1] += r_[i];
            });
            rr = ri[0];
            rs = ri[1];
            st.iterations = it;
            st.final_residual = std::sqrt(rr) / c.scale;
            if (std::sqrt(rr) <= target && std::abs(rs) <= c.sum_target) {
                st.converged = true;
                break;
            }
            precondition(a, r_, z_);
            const double rz_new = dot(r_, z_);
            const double beta = rz_new / rz;
            rz = rz_new;
#pragma omp parallel for schedule(static) if (n > 20000) num_threads(threads_)
            for (Index i = 0; i < n; ++i) p_[i + l] = z_[i] + beta * p_[i + l];
        }
        return st;
    }

    /// One V-cycle from zero: z ~ A^-1 r, the one-rank solver's cycle.
    void precondition(const SlabSystem& a, std::span<const double> r, std::span<double> z) {
        if (fine_ != &a) setup(a);
        Level& top = levels_[0];
        std::copy(r.begin(), r.end(), top.b.begin());
        vcycle(0);
        std::copy(top.x.begin() + a.layer(), top.x.end() - a.layer(), z.begin());
    }

private:
    /// A level on this rank: its slab system (the caller's at level 0, `coarse` below),
    /// right-hand side, solution with one halo layer below and above, and A x.
    struct Level {
        const SlabSystem* a = nullptr;
        SlabSystem coarse;
        std::vector<double> b, x, res;
    };

    void check_slabs(const SlabSystem& a) const {
        struct Slab {
            int k0, nz, nx, ny, nz_global;
        };
        const std::vector<Slab> all = comm_.all_gather(Slab{a.k0, a.nz, a.nx, a.ny, a.nz_global});
        int next = 0;
        for (std::size_t q = 0; q < all.size(); ++q) {
            if (all[q].k0 != next || all[q].nx != a.nx || all[q].ny != a.ny || all[q].nz_global != a.nz_global)
                grainflow::detail::fail("the ranks' pressure slabs do not tile the grid in rank order: rank {} holds "
                                        "layers [{}, {}) of {} x {} x {}, where layers from {} of {} x {} x {} were "
                                        "expected (cut the grid along z only, one slab per rank from the bottom)",
                                        q, all[q].k0, all[q].k0 + all[q].nz, all[q].nx, all[q].ny, all[q].nz_global,
                                        next, a.nx, a.ny, a.nz_global);
            next += all[q].nz;
        }
        if (next != a.nz_global)
            grainflow::detail::fail("the ranks' pressure slabs cover {} of the grid's {} layers", next, a.nz_global);
    }

    static void size_level(Level& lv) {
        const auto n = static_cast<std::size_t>(lv.a->size()), l = static_cast<std::size_t>(lv.a->layer());
        lv.b.assign(n, 0.0);
        lv.res.assign(n, 0.0);
        lv.x.assign(n + 2 * l, 0.0);
    }

    /// The coarse slab of `f`: the one-rank solver's coarsening (Multigrid::coarsen), each coarse
    /// cell from its children on this rank, the coupling below the slab from the fine one's.
    void coarsen(const SlabSystem& f, SlabSystem& c) const {
        c.nx = (f.nx + 1) / 2, c.ny = (f.ny + 1) / 2, c.nz_global = (f.nz_global + 1) / 2;
        c.k0 = f.k0 / 2;
        c.nz = (f.k0 + f.nz + 1) / 2 - c.k0;
        const auto n = static_cast<std::size_t>(c.size());
        c.diag.assign(n, 1.0), c.cx.assign(n, 0.0), c.cy.assign(n, 0.0), c.cz.assign(n, 0.0);
        c.active.assign(n, 0);
        c.cz_below.assign(static_cast<std::size_t>(c.layer()), 0.0);
        const double s = settings.coarse_scale;
        const Index fsy = f.nx, fsz = f.layer(), csy = c.nx, csz = c.layer();
        // The fine coupling of local layer k with the layer below (cz_below for the first).
        auto below = [&](Index id, int k) { return k > 0 ? f.cz[id - fsz] : f.cz_below[id]; };
        for (int kc = 0; kc < c.nz; ++kc)
            for (int jc = 0; jc < c.ny; ++jc)
                for (int ic = 0; ic < c.nx; ++ic) {
                    const Index C = ic + csy * jc + csz * kc;
                    double bnd = 0.0, cx = 0.0, cy = 0.0, cz = 0.0;
                    bool act = false;
                    const int kg0 = 2 * (c.k0 + kc);  // global fine layer of the first children
                    for (int kg = kg0; kg < std::min(kg0 + 2, f.nz_global); ++kg)
                        for (int j = 2 * jc; j < std::min(2 * jc + 2, f.ny); ++j)
                            for (int i = 2 * ic; i < std::min(2 * ic + 2, f.nx); ++i) {
                                const int k = kg - f.k0;
                                const Index id = i + fsy * j + fsz * k;
                                if (!f.active[id]) continue;
                                act = true;
                                double b = f.diag[id];
                                if (i + 1 < f.nx) b -= f.cx[id];
                                if (i > 0) b -= f.cx[id - 1];
                                if (j + 1 < f.ny) b -= f.cy[id];
                                if (j > 0) b -= f.cy[id - fsy];
                                if (kg + 1 < f.nz_global) b -= f.cz[id];
                                if (kg > 0) b -= below(id, k);
                                bnd += b;
                                if (i + 1 < f.nx && (i & 1)) cx += f.cx[id];
                                if (j + 1 < f.ny && (j & 1)) cy += f.cy[id];
                                if (kg + 1 < f.nz_global && (kg & 1)) cz += f.cz[id];
                            }
                    c.active[C] = act;
                    c.diag[C] = act ? s * bnd : 1.0;
                    c.cx[C] = s * cx;
                    c.cy[C] = s * cy;
                    c.cz[C] = s * cz;
                }
        // The coupling across the slab's lower face is the top layer's cz of the rank below,
        // which that rank has just summed as the one-rank coarsening does.
        const auto l = static_cast<std::size_t>(csz), top = static_cast<std::size_t>(c.nz - 1) * l;
        comm_.shift_halo(std::span<const double>{}, std::span<const double>(c.cz).subspan(top, l),
                         std::span<double>(c.cz_below), std::span<double>{}, neighbour_below(), neighbour_above());
        for (int k = 0; k < c.nz; ++k)
            for (int j = 0; j < c.ny; ++j)
                for (int i = 0; i < c.nx; ++i) {
                    const Index id = i + csy * j + csz * k;
                    if (!c.active[id]) continue;
                    const int kg = c.k0 + k;
                    double d = c.diag[id];
                    if (i + 1 < c.nx) d += c.cx[id];
                    if (i > 0) d += c.cx[id - 1];
                    if (j + 1 < c.ny) d += c.cy[id];
                    if (j > 0) d += c.cy[id - csy];
                    if (kg + 1 < c.nz_global) d += c.cz[id];
                    if (kg > 0) d += k > 0 ? c.cz[id - csz] : c.cz_below[id];
                    c.diag[id] = d;
                }
    }

    /// The level's slabs gathered on rank 0 as one system, for the one-rank solver there.
    void gather_root_system(const SlabSystem& s) {
        root_counts_ = comm_.all_gather(static_cast<int>(s.size()));
        const std::vector<double> diag = comm_.gather_to_root(s.diag), cx = comm_.gather_to_root(s.cx),
                                  cy = comm_.gather_to_root(s.cy), cz = comm_.gather_to_root(s.cz);
        const std::vector<std::uint8_t> active = comm_.gather_to_root(s.active);
        if (comm_.rank() == 0) {
            root_system_.resize(s.nx, s.ny, s.nz_global);
            root_system_.diag = diag, root_system_.cx = cx, root_system_.cy = cy, root_system_.cz = cz;
            root_system_.active = active;
            root_solver_.setup(root_system_);
            root_b_.assign(diag.size(), 0.0), root_x_.assign(diag.size(), 0.0);
        }
    }

    void vcycle(std::size_t level) {
        Level& lv = levels_[level];
        const SlabSystem& a = *lv.a;
        const Index l = a.layer();
        if (level + 1 == levels_.size()) {  // the rest of the cycle on rank 0
            comm_.gather_to_root(std::span<const double>(lv.b), root_counts_, std::span<double>(root_b_));
            if (comm_.rank() == 0) root_solver_.precondition(root_system_, root_b_, root_x_);
            comm_.scatter_from_root(std::span<const double>(root_x_), root_counts_,
                                    std::span<double>(lv.x).subspan(static_cast<std::size_t>(l), lv.b.size()));
            return;
        }
        std::fill(lv.x.begin(), lv.x.end(), 0.0);
        for (int s = 0; s < settings.pre_smooth; ++s) {
            gauss_seidel(a, lv.b, lv.x, 0);
            gauss_seidel(a, lv.b, lv.x, 1);
        }
        apply(a, lv.x, lv.res);
        Level& cl = levels_[level + 1];
        const SlabSystem& c = *cl.a;
        const int nx = a.nx, ny = a.ny;
        // Restriction: each coarse cell sums the residuals of its children.
#pragma omp parallel for schedule(static) if (a.size() > 20000) num_threads(threads_)
        for (int kc = 0; kc < c.nz; ++kc)
            for (int jc = 0; jc < c.ny; ++jc)
                for (int ic = 0; ic < c.nx; ++ic) {
                    double r = 0.0;
                    const int kg0 = 2 * (c.k0 + kc);
                    for (int kg = kg0; kg < std::min(kg0 + 2, a.nz_global); ++kg)
                        for (int j = 2 * jc; j < std::min(2 * jc + 2, ny); ++j)
                            for (int i = 2 * ic; i < std::min(2 * ic + 2, nx); ++i) {
                                const Index id = i + static_cast<Index>(nx) * (j + static_cast<Index>(ny) * (kg - a.k0));
                                if (a.active[id]) r += lv.b[id] - lv.res[id];
                            }
                    cl.b[ic + c.nx * (jc + static_cast<Index>(c.ny) * kc)] = r;
                }
        vcycle(level + 1);
        const Index cl_l = c.layer();
#pragma omp parallel for schedule(static) if (a.size() > 20000) num_threads(threads_)
        for (int k = 0; k < a.nz; ++k)
            for (int j = 0; j < ny; ++j)
                for (int i = 0; i < nx; ++i) {
                    const Index id = i + static_cast<Index>(nx) * (j + static_cast<Index>(ny) * k);
                    const int kc = (a.k0 + k) / 2 - c.k0;
                    if (a.active[id]) lv.x[id + l] += cl.x[i / 2 + c.nx * (j / 2 + static_cast<Index>(c.ny) * kc) + cl_l];
                }
        for (int s = 0; s < settings.post_smooth; ++s) {
            gauss_seidel(a, lv.b, lv.x, 1);
            gauss_seidel(a, lv.b, lv.x, 0);
        }
    }

    /// The halo layers of `x` (padded: one layer below the slab, its layers, one above) from the
    /// ranks below and above; at the column's bottom and top they stay as they are (their
    /// couplings are zero).
    void exchange_halo(const SlabSystem& a, std::vector<double>& x) const {
        const auto l = static_cast<std::size_t>(a.layer()), nz = static_cast<std::size_t>(a.nz);
        comm_.shift_halo(std::span<const double>(x).subspan(l, l), std::span<const double>(x).subspan(nz * l, l),
                         std::span<double>(x).subspan(0, l), std::span<double>(x).subspan((nz + 1) * l, l),
                         neighbour_below(), neighbour_above());
    }
    int neighbour_below() const { return comm_.rank() > 0 ? comm_.rank() - 1 : -1; }
    int neighbour_above() const { return comm_.rank() + 1 < comm_.size() ? comm_.rank() + 1 : -1; }

    /// Row (j, k) of the slab as the one-rank solver's loops read it: x's row (x padded) and its
    /// four neighbour rows, a missing one (past the column's wall, floor or lid) standing in as
    /// the row itself, whose coupling is then zero; and the row's diagonal and couplings.
    struct Row {
        double* xc;
        const double *xs, *xn, *xb, *xt, *d, *ax, *ays, *ayn, *azb, *azt;
        Index at;  ///< the row's first cell in the slab's arrays
    };
    Row row_of(const SlabSystem& a, std::vector<double>& x, int j, int k, const double* zero) const {
        const Index sy = a.nx, sz = a.layer(), at = sy * j + sz * k;
        const int kg = a.k0 + k;
        double* xc = &x[at + sz];
        return {xc,
                j > 0 ? xc - sy : xc,
                j + 1 < a.ny ? xc + sy : xc,
                kg > 0 ? xc - sz : xc,
                kg + 1 < a.nz_global ? xc + sz : xc,
                &a.diag[at],
                &a.cx[at],
                j > 0 ? &a.cy[at - sy] : zero,
                &a.cy[at],
                kg > 0 ? (k > 0 ? &a.cz[at - sz] : &a.cz_below[at]) : zero,
                &a.cz[at],
                at};
    }

    /// y = A x on the slab, x padded (its halos exchanged here): StencilSystem::apply's arithmetic.
    void apply(const SlabSystem& a, std::vector<double>& x, std::span<double> y) const {
        exchange_halo(a, x);
        const int nx = a.nx;
        const double* zero = zero_row(a);
#pragma omp parallel for schedule(static) if (a.size() > 20000) num_threads(threads_)
        for (int k = 0; k < a.nz; ++k)
            for (int j = 0; j < a.ny; ++j) {
                const Row r = row_of(a, x, j, k, zero);
                const double *xc = r.xc, *xs = r.xs, *xn = r.xn, *xb = r.xb, *xt = r.xt, *d = r.d, *ax = r.ax,
                             *ays = r.ays, *ayn = r.ayn, *azb = r.azb, *azt = r.azt;
                double* out = &y[r.at];
                for (int i = 0; i < nx; ++i) {
                    double s = d[i] * xc[i] - ays[i] * xs[i] - ayn[i] * xn[i] - azb[i] * xb[i] - azt[i] * xt[i];
                    if (i + 1 < nx) s -= ax[i] * xc[i + 1];
                    if (i > 0) s -= ax[i - 1] * xc[i - 1];
                    out[i] = s;
                }
            }
    }

    /// One red-black colour sweep on the slab (x padded, halos exchanged first): the one-rank
    /// sweep's arithmetic, the colour from the global layer.
    void gauss_seidel(const SlabSystem& a, std::span<const double> b, std::vector<double>& x, int colour) const {
        exchange_halo(a, x);
        const int nx = a.nx;
        const double* zero = zero_row(a);
#pragma omp parallel for schedule(static) if (a.size() > 20000) num_threads(threads_)
        for (int k = 0; k < a.nz; ++k)
            for (int j = 0; j < a.ny; ++j) {
                const Row r = row_of(a, x, j, k, zero);
                double* xc = r.xc;
                const double *xs = r.xs, *xn = r.xn, *xb = r.xb, *xt = r.xt, *d = r.d, *ax = r.ax, *ays = r.ays,
                             *ayn = r.ayn, *azb = r.azb, *azt = r.azt;
                const double* br = &b[r.at];
                const std::uint8_t* act = &a.active[r.at];
                for (int i = (colour + j + a.k0 + k) & 1; i < nx; i += 2) {
                    if (!act[i]) continue;
                    double s = br[i] + ays[i] * xs[i] + ayn[i] * xn[i] + azb[i] * xb[i] + azt[i] * xt[i];
                    if (i + 1 < nx) s += ax[i] * xc[i + 1];
                    if (i > 0) s += ax[i - 1] * xc[i - 1];
                    xc[i] = s / d[i];
                }
            }
    }

    const double* zero_row(const SlabSystem& a) const {
        if (zeros_.size() < static_cast<std::size_t>(a.nx)) zeros_.assign(static_cast<std::size_t>(a.nx), 0.0);
        return zeros_.data();
    }

    template <class Term>
    std::array<double, 2> sum(Index n, Term&& term) const {
        return comm_.sum_ordered(ordered_sum<2>(n, n > 20000, term, threads_));
    }
    double dot(std::span<const double> a, std::span<const double> b) const {
        const Index n = static_cast<Index>(a.size());
        return comm_.sum_ordered(
            ordered_sum<1>(n, n > 20000, [&](Index i, std::array<double, 1>& s) { s[0] += a[i] * b[i]; }, threads_))[0];
    }

    Communicator comm_;
    int threads_ = ExecutionContext{}.thread_count();
    const SlabSystem* fine_ = nullptr;
    std::vector<Level> levels_;
    int distributed_levels_ = 0, root_levels_ = 0;
    fluid::StencilSystem root_system_;            // rank 0: the gathered coarse level
    fluid::solvers::Multigrid root_solver_;       // rank 0: the one-rank solver from that level on
    std::vector<int> root_counts_;                // cells of each rank's slab at that level
    std::vector<double> root_b_, root_x_;
    std::vector<double> r_, z_, q_, p_, xp_;      // CG vectors (p_ and xp_ padded)
    mutable std::vector<double> zeros_;
};

}  // namespace grainflow::parallel
