#pragma once
#include <grainflow/core/ordered_sum.hpp>
#include <grainflow/core/types.hpp>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <string_view>
#include <vector>

namespace grainflow::fluid {

/// A symmetric 7-point system on an nx x ny x nz block of cells (the pressure equation):
///   (A p)_c = diag_c p_c - sum over the six neighbours nb of coef(c, nb) p_nb,
/// with coef(c, c + e_x) = cx[c] (0 on the last x layer), likewise cy, cz. Inactive cells (closed
/// cut cells) carry diag 1 and no coupling, so they decouple and keep p = 0.
struct StencilSystem {
    int nx = 0, ny = 0, nz = 0;
    std::vector<double> diag, cx, cy, cz;
    std::vector<std::uint8_t> active;

    Index size() const { return static_cast<Index>(nx) * ny * nz; }
    void resize(int nx_, int ny_, int nz_) {
        nx = nx_, ny = ny_, nz = nz_;
        const auto n = static_cast<std::size_t>(size());
        diag.assign(n, 1.0);
        cx.assign(n, 0.0);
        cy.assign(n, 0.0);
        cz.assign(n, 0.0);
        active.assign(n, 0);
        zeros_.assign(static_cast<std::size_t>(nx), 0.0);
    }

    /// y = A x, on `threads` threads (>= 1) when the system is large.
    void apply(std::span<const double> x, std::span<double> y, int threads) const {
        const Index sy = nx, sz = static_cast<Index>(nx) * ny;
#pragma omp parallel for schedule(static) if (nz * sz > 20000) num_threads(threads)
        for (int k = 0; k < nz; ++k)
            for (int j = 0; j < ny; ++j) {
                const Index row = sy * j + sz * k;
                // Row pointers, hoisted: a missing neighbour row has zero couplings, so any readable
                // row stands in for it (the row itself).
                const double* xc = &x[row];
                const double* xs = j > 0 ? xc - sy : xc;
                const double* xn = j + 1 < ny ? xc + sy : xc;
                const double* xb = k > 0 ? xc - sz : xc;
                const double* xt = k + 1 < nz ? xc + sz : xc;
                const double* d = &diag[row];
                const double* ax = &cx[row];
                const double* ays = j > 0 ? &cy[row - sy] : &zero_row()[0];
                const double* ayn = &cy[row];
                const double* azb = k > 0 ? &cz[row - sz] : &zero_row()[0];
                const double* azt = &cz[row];
                double* out = &y[row];
                for (int i = 0; i < nx; ++i) {
                    double s = d[i] * xc[i] - ays[i] * xs[i] - ayn[i] * xn[i] - azb[i] * xb[i] - azt[i] * xt[i];
                    if (i + 1 < nx) s -= ax[i] * xc[i + 1];
                    if (i > 0) s -= ax[i - 1] * xc[i - 1];
                    out[i] = s;
                }
            }
    }
    /// nx zeros (the couplings of a missing neighbour row).
    const std::vector<double>& zero_row() const {
        if (static_cast<int>(zeros_.size()) < nx) zeros_.assign(static_cast<std::size_t>(nx), 0.0);
        return zeros_;
    }
    mutable std::vector<double> zeros_;
};

/// What a solve must reach: ||b - A x||_2 <= tolerance * scale (scale in the units of b; the fluid
/// solver passes the flux of one full cell at the reference velocity, so the bound holds for the
/// mass imbalance of every cell).
struct SolveControl {
    double tolerance = 1e-6;
    double scale = 1.0;
    int max_iterations = 500;
    /// Also stop once ||r|| <= relative_tolerance * ||r0|| (0: off).
    double relative_tolerance = 0.0;
    /// Also required, by solvers that can check it: |sum of the residual| <= sum_target (the sum is
    /// the global mass imbalance, which the 2-norm bounds only by sqrt(cells) times).
    double sum_target = std::numeric_limits<double>::infinity();
};

struct SolveStats {
    int iterations = 0;
    double initial_residual = 0.0;  ///< ||b - A x0||_2 / scale
    double final_residual = 0.0;    ///< ||b - A x||_2 / scale
    bool converged = false;
};

namespace detail {
/// a . b on `threads` threads, reproducible for a given thread count (core/ordered_sum.hpp).
inline double dot(std::span<const double> a, std::span<const double> b, int threads) {
    const Index n = static_cast<Index>(a.size());
    return ordered_sum<1>(n, n > 20000, [&](Index i, std::array<double, 1>& s) { s[0] += a[i] * b[i]; },
                          threads)[0];
}
}  // namespace detail

}  // namespace grainflow::fluid
