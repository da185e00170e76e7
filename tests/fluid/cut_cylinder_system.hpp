#pragma once
// The pressure solvers' test system, shared by the one-rank and the MPI tests.
#include <grainflow/core/random.hpp>
#include <grainflow/fluid/linear_solver/stencil.hpp>

namespace grainflow::testing {

/// A 7-point SPD system on nx x ny x nz cells: active cells inside the inscribed cylinder, face
/// couplings drawn from [0.1, 1] (zero to an inactive cell or past the block), the outlet (top
/// layer) tied to p = 0 through one more coupling on its diagonal, as a Dirichlet face.
inline fluid::StencilSystem cut_cylinder_system(int nx, int ny, int nz, Random& rng) {
    fluid::StencilSystem a;
    a.resize(nx, ny, nz);
    auto index = [&](int i, int j, int k) { return static_cast<Index>(i) + static_cast<Index>(nx) * (j + static_cast<Index>(ny) * k); };
    auto inside = [&](int i, int j) {
        const double x = (i + 0.5) / nx - 0.5, y = (j + 0.5) / ny - 0.5;
        return x * x + y * y < 0.25;
    };
    for (int k = 0; k < nz; ++k)
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) a.active[index(i, j, k)] = inside(i, j);
    for (int k = 0; k < nz; ++k)
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
                const Index c = index(i, j, k);
                if (!a.active[c]) continue;
                if (i + 1 < nx && a.active[index(i + 1, j, k)]) a.cx[c] = rng.uniform(0.1, 1.0);
                if (j + 1 < ny && a.active[index(i, j + 1, k)]) a.cy[c] = rng.uniform(0.1, 1.0);
                if (k + 1 < nz) a.cz[c] = rng.uniform(0.1, 1.0);
            }
    // diag = the sum of the cell's couplings (and the outlet's on the top layer).
    for (int k = 0; k < nz; ++k)
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
                const Index c = index(i, j, k);
                if (!a.active[c]) continue;
                double d = a.cx[c] + a.cy[c] + a.cz[c];
                if (i > 0) d += a.cx[index(i - 1, j, k)];
                if (j > 0) d += a.cy[index(i, j - 1, k)];
                if (k > 0) d += a.cz[index(i, j, k - 1)];
                if (k + 1 == nz) d += 1.0;  // the outlet face, p = 0 beyond it
                a.diag[c] = d;
            }
    return a;
}

}  // namespace grainflow::testing
