#pragma once
#include <grainflow/core/error.hpp>
#include <grainflow/core/execution.hpp>
#include <grainflow/fluid/linear_solver/stencil.hpp>
#include <algorithm>
#include <cmath>
#include <span>
#include <string_view>
#include <vector>

namespace grainflow::fluid::solvers {

struct MultigridSettings {
    int pre_smooth = 2;        ///< red-black Gauss-Seidel sweeps before the coarse correction
    int post_smooth = 2;       ///< and after (in reverse colour order, so the cycle is symmetric)
    int coarsest_cells = 100;  ///< stop coarsening at or below this many cells (solved by Cholesky)
    /// Coarse operators are `coarse_scale` times the Galerkin product with piecewise-constant
    /// transfer; 0.5 makes them equal to a rediscretisation on the coarse cells.
    double coarse_scale = 0.5;
};

/// Conjugate gradients preconditioned by one geometric multigrid V-cycle on the masked grid.
///
/// Levels coarsen 2 x 2 x 2 (odd sizes round up); a coarse cell is open when any child is. The
/// coarse operator sums the fine face couplings that cross a coarse face and scales by 0.5. The
/// smoother is red-black Gauss-Seidel (OpenMP over k planes), pre-smoothing red then black and
/// post-smoothing black then red, and the coarsest level is solved exactly, so the V-cycle is a
/// symmetric positive definite preconditioner as CG requires.
class Multigrid {
public:
    MultigridSettings settings;

    Multigrid() = default;
    explicit Multigrid(MultigridSettings s) : settings(s) {}

    static constexpr std::string_view name() { return "multigrid-pcg"; }
    /// The threads of its loops (the fluid solver gives it its own context).
    void set_execution(const ExecutionContext& e) { threads_ = e.thread_count(); }
    int levels() const { return 1 + static_cast<int>(coarse_.size()); }

    void setup(const StencilSystem& a) {
        fine_ = &a;
        if (settings.pre_smooth < 1 || settings.post_smooth != settings.pre_smooth)
            grainflow::detail::fail("multigrid smoothing sweeps = {}/{} is out of range: pre and post must be equal and >= 1 "
                         "(a symmetric cycle is needed by CG)",
                         settings.pre_smooth, settings.post_smooth);
        int nlev = 0;
        coarse_.reserve(64);  // levels hold pointers to their predecessors: no reallocation
        const StencilSystem* f = &a;
        while (f->size() > settings.coarsest_cells && std::min({f->nx, f->ny, f->nz}) >= 2) {
            if (static_cast<int>(coarse_.size()) <= nlev) coarse_.emplace_back();
            coarsen(*f, coarse_[nlev].a);
            auto& lv = coarse_[nlev];
            const auto n = static_cast<std::size_t>(lv.a.size());
            lv.x.resize(n);
            lv.r.resize(n);
            lv.res.resize(n);
            f = &lv.a;
            ++nlev;
        }
        coarse_.resize(nlev);
        // Dense Cholesky of the coarsest operator (a few hundred cells at most).
        const StencilSystem& c = *f;
        const Index n = c.size();
        chol_.assign(static_cast<std::size_t>(n * n), 0.0);
        auto m = [&](Index r, Index q) -> double& { return chol_[static_cast<std::size_t>(r * n + q)]; };
        for (int k = 0; k < c.nz; ++k)
            for (int j = 0; j < c.ny; ++j)
                for (int i = 0; i < c.nx; ++i) {
                    const Index id = i + c.nx * (j + static_cast<Index>(c.ny) * k);
                    m(id, id) = c.diag[id];
                    if (i + 1 < c.nx) m(id + 1, id) = -c.cx[id];
                    if (j + 1 < c.ny) m(id + c.nx, id) = -c.cy[id];
                    if (k + 1 < c.nz) m(id + static_cast<Index>(c.nx) * c.ny, id) = -c.cz[id];
                }
        for (Index q = 0; q < n; ++q) {  // lower triangle in place: A = L L^T
            double dq = m(q, q);
            for (Index t = 0; t < q; ++t) dq -= m(q, t) * m(q, t);
            if (!(dq > 0.0))
                throw error("multigrid: the coarsest pressure operator is not positive definite. The pressure "
                            "system needs a fixed-pressure (outlet) boundary");
            m(q, q) = std::sqrt(dq);
            for (Index r = q + 1; r < n; ++r) {
                double v = m(r, q);
                for (Index t = 0; t < q; ++t) v -= m(r, t) * m(q, t);
                m(r, q) = v / m(q, q);
            }
        }
        cb_.resize(n);
        const auto nf = static_cast<std::size_t>(a.size());
        r_.resize(nf), z_.resize(nf), p_.resize(nf), q_.resize(nf), res_.resize(nf);
    }

    SolveStats solve(const StencilSystem& a, std::span<const double> b, std::span<double> x, const SolveControl& c) {
        if (fine_ != &a) setup(a);
        SolveStats st;
        const Index n = a.size();
        a.apply(x, q_, threads_);
        // ||r||^2 and sum r, in thread order (reproducible: core/ordered_sum.hpp).
        const auto r0 = ordered_sum<2>(n, n > 20000, [&](Index i, std::array<double, 2>& s) {
            r_[i] = a.active[i] ? b[i] - q_[i] : 0.0;
            s[0] += r_[i] * r_[i];
            s[1] += r_[i];
        }, threads_);
        double rr = r0[0], rs = r0[1];
        const double target = std::max(c.tolerance * c.scale, c.relative_tolerance * std::sqrt(rr));
        st.initial_residual = std::sqrt(rr) / c.scale;
        st.final_residual = st.initial_residual;
        if (std::sqrt(rr) <= target && std::abs(rs) <= c.sum_target) {
            st.converged = true;
            return st;
        }
        precondition(a, r_, z_);
        double rz = fluid::detail::dot(r_, z_, threads_);
        std::copy(z_.begin(), z_.end(), p_.begin());
        for (int it = 1; it <= c.max_iterations; ++it) {
            a.apply(p_, q_, threads_);
            const double alpha = rz / fluid::detail::dot(p_, q_, threads_);
            const auto ri = ordered_sum<2>(n, n > 20000, [&](Index i, std::array<double, 2>& s) {
                x[i] += alpha * p_[i];
                r_[i] -= alpha * q_[i];
                s[0] += r_[i] * r_[i];
                s[1] += r_[i];
            }, threads_);
            rr = ri[0];
            rs = ri[1];
            st.iterations = it;
            st.final_residual = std::sqrt(rr) / c.scale;
            if (std::sqrt(rr) <= target && std::abs(rs) <= c.sum_target) {
                st.converged = true;
                break;
            }
            precondition(a, r_, z_);
            const double rz_new = fluid::detail::dot(r_, z_, threads_);
            const double beta = rz_new / rz;
            rz = rz_new;
#pragma omp parallel for schedule(static) if (n > 20000) num_threads(threads_)
            for (Index i = 0; i < n; ++i) p_[i] = z_[i] + beta * p_[i];
        }
        return st;
    }

    /// One V-cycle from zero: z ~ A^-1 r.
    void precondition(const StencilSystem& a, std::span<const double> r, std::span<double> z) {
        vcycle(0, a, r, z, res_);
    }

private:
    struct Level {
        StencilSystem a;
        std::vector<double> x, r, res;
    };
    const StencilSystem* fine_ = nullptr;
    int threads_ = ExecutionContext{}.thread_count();
    std::vector<Level> coarse_;
    std::vector<double> chol_, cb_;
    std::vector<double> r_, z_, p_, q_, res_;

    void coarsen(const StencilSystem& f, StencilSystem& c) const {
        c.resize((f.nx + 1) / 2, (f.ny + 1) / 2, (f.nz + 1) / 2);
        const double s = settings.coarse_scale;
        const Index fsy = f.nx, fsz = static_cast<Index>(f.nx) * f.ny;
        const Index csy = c.nx, csz = static_cast<Index>(c.nx) * c.ny;
        // Each coarse cell gathers from its (up to) 8 children: the fine couplings crossing its +x,
        // +y, +z faces, and its children's boundary (Dirichlet) parts.
#pragma omp parallel for schedule(static) if (f.size() > 20000) num_threads(threads_)
        for (int kc = 0; kc < c.nz; ++kc)
            for (int jc = 0; jc < c.ny; ++jc)
                for (int ic = 0; ic < c.nx; ++ic) {
                    const Index C = ic + csy * jc + csz * kc;
                    double bnd = 0.0, cx = 0.0, cy = 0.0, cz = 0.0;
                    bool act = false;
                    for (int k = 2 * kc; k < std::min(2 * kc + 2, f.nz); ++k)
                        for (int j = 2 * jc; j < std::min(2 * jc + 2, f.ny); ++j)
                            for (int i = 2 * ic; i < std::min(2 * ic + 2, f.nx); ++i) {
                                const Index id = i + fsy * j + fsz * k;
                                if (!f.active[id]) continue;
                                act = true;
                                double b = f.diag[id];
                                if (i + 1 < f.nx) b -= f.cx[id];
                                if (i > 0) b -= f.cx[id - 1];
                                if (j + 1 < f.ny) b -= f.cy[id];
                                if (j > 0) b -= f.cy[id - fsy];
                                if (k + 1 < f.nz) b -= f.cz[id];
                                if (k > 0) b -= f.cz[id - fsz];
                                bnd += b;
                                if (i + 1 < f.nx && (i & 1)) cx += f.cx[id];
                                if (j + 1 < f.ny && (j & 1)) cy += f.cy[id];
                                if (k + 1 < f.nz && (k & 1)) cz += f.cz[id];
                            }
                    c.active[C] = act;
                    c.diag[C] = act ? s * bnd : 1.0;
                    c.cx[C] = s * cx;
                    c.cy[C] = s * cy;
                    c.cz[C] = s * cz;
                }
#pragma omp parallel for schedule(static) if (f.size() > 20000) num_threads(threads_)
        for (int k = 0; k < c.nz; ++k)
            for (int j = 0; j < c.ny; ++j)
                for (int i = 0; i < c.nx; ++i) {
                    const Index id = i + csy * j + csz * k;
                    if (!c.active[id]) continue;
                    double d = c.diag[id];
                    if (i + 1 < c.nx) d += c.cx[id];
                    if (i > 0) d += c.cx[id - 1];
                    if (j + 1 < c.ny) d += c.cy[id];
                    if (j > 0) d += c.cy[id - csy];
                    if (k + 1 < c.nz) d += c.cz[id];
                    if (k > 0) d += c.cz[id - csz];
                    c.diag[id] = d;
                }
    }

    void gauss_seidel(const StencilSystem& a, std::span<const double> b, std::span<double> x, int colour) {
        const int nx = a.nx, ny = a.ny, nz = a.nz;
        const Index sy = nx, sz = static_cast<Index>(nx) * ny;
        const double* zero = a.zero_row().data();
#pragma omp parallel for schedule(static) if (a.size() > 20000) num_threads(threads_)
        for (int k = 0; k < nz; ++k)
            for (int j = 0; j < ny; ++j) {
                const Index row = sy * j + sz * k;
                double* xc = &x[row];
                const double* xs = j > 0 ? xc - sy : xc;
                const double* xn = j + 1 < ny ? xc + sy : xc;
                const double* xb = k > 0 ? xc - sz : xc;
                const double* xt = k + 1 < nz ? xc + sz : xc;
                const double* ax = &a.cx[row];
                const double* ays = j > 0 ? &a.cy[row - sy] : zero;
                const double* ayn = &a.cy[row];
                const double* azb = k > 0 ? &a.cz[row - sz] : zero;
                const double* azt = &a.cz[row];
                const double* d = &a.diag[row];
                const double* br = &b[row];
                const std::uint8_t* act = &a.active[row];
                for (int i = (colour + j + k) & 1; i < nx; i += 2) {
                    if (!act[i]) continue;
                    double s = br[i] + ays[i] * xs[i] + ayn[i] * xn[i] + azb[i] * xb[i] + azt[i] * xt[i];
                    if (i + 1 < nx) s += ax[i] * xc[i + 1];
                    if (i > 0) s += ax[i - 1] * xc[i - 1];
                    xc[i] = s / d[i];
                }
            }
    }

    void vcycle(std::size_t level, const StencilSystem& a, std::span<const double> b, std::span<double> x,
                std::span<double> res) {
        if (level == coarse_.size()) {
            const Index n = a.size();
            auto m = [&](Index r, Index q) { return chol_[static_cast<std::size_t>(r * n + q)]; };
            for (Index r = 0; r < n; ++r) {
                double v = b[r];
                for (Index t = 0; t < r; ++t) v -= m(r, t) * cb_[t];
                cb_[r] = v / m(r, r);
            }
            for (Index r = n - 1; r >= 0; --r) {
                double v = cb_[r];
                for (Index t = r + 1; t < n; ++t) v -= m(t, r) * cb_[t];
                cb_[r] = v / m(r, r);
            }
            for (Index i = 0; i < n; ++i) x[i] = a.active[i] ? cb_[i] : 0.0;
            return;
        }
        const Index n = a.size();
        std::fill(x.begin(), x.end(), 0.0);
        for (int s = 0; s < settings.pre_smooth; ++s) {
            gauss_seidel(a, b, x, 0);
            gauss_seidel(a, b, x, 1);
        }
        a.apply(x, res, threads_);
        auto& cl = coarse_[level];
        const int nx = a.nx, ny = a.ny, nz = a.nz;
        const int cnx = cl.a.nx, cny = cl.a.ny;
        // Restriction: each coarse cell sums the residuals of its children.
#pragma omp parallel for schedule(static) if (n > 20000) num_threads(threads_)
        for (int kc = 0; kc < cl.a.nz; ++kc)
            for (int jc = 0; jc < cny; ++jc)
                for (int ic = 0; ic < cnx; ++ic) {
                    double r = 0.0;
                    for (int k = 2 * kc; k < std::min(2 * kc + 2, nz); ++k)
                        for (int j = 2 * jc; j < std::min(2 * jc + 2, ny); ++j)
                            for (int i = 2 * ic; i < std::min(2 * ic + 2, nx); ++i) {
                                const Index id = i + static_cast<Index>(nx) * (j + static_cast<Index>(ny) * k);
                                if (a.active[id]) r += b[id] - res[id];
                            }
                    cl.r[ic + cnx * (jc + static_cast<Index>(cny) * kc)] = r;
                }
        vcycle(level + 1, cl.a, cl.r, cl.x, cl.res);
#pragma omp parallel for schedule(static) if (n > 20000) num_threads(threads_)
        for (int k = 0; k < nz; ++k)
            for (int j = 0; j < ny; ++j)
                for (int i = 0; i < nx; ++i) {
                    const Index id = i + static_cast<Index>(nx) * (j + static_cast<Index>(ny) * k);
                    if (a.active[id]) x[id] += cl.x[i / 2 + cnx * (j / 2 + static_cast<Index>(cny) * (k / 2))];
                }
        for (int s = 0; s < settings.post_smooth; ++s) {
            gauss_seidel(a, b, x, 1);
            gauss_seidel(a, b, x, 0);
        }
    }
};

}  // namespace grainflow::fluid::solvers
