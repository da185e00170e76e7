#pragma once
// The arithmetic of one coupling step that does not depend on where the particles and cells live:
// the drag coefficients of the particles, the solid-continuity d af/dt of the cells, and the fluid
// forces on the particles with the sums of the exchange balance. The model on one process
// (coupling/cfd_dem.hpp) and the model over MPI ranks (parallel/distributed_cfd_dem.hpp) both
// call these, on all of their particles or on the owned ones, on all layers or on a slab.
#include <grainflow/concepts/drag_closure.hpp>
#include <grainflow/core/ordered_sum.hpp>
#include <grainflow/core/types.hpp>
#include <grainflow/fluid/grid.hpp>
#include <grainflow/media.hpp>
#include <grainflow/particles/particle_set.hpp>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <span>
#include <vector>

namespace grainflow::coupling {

/// The equal sub-steps of a CFD step of dt: one, or as many as keep the Courant number, predicted
/// from the last step's (`last_courant` over `last_dt`; none before the first step), at
/// `max_courant`, at most `max_substeps` (as CFDEMcoupling's allowCFDsubTimeStep).
inline int fluid_substeps(double dt, double last_courant, double last_dt, double max_courant, int max_substeps) {
    const double predicted = last_dt > 0.0 ? last_courant * dt / last_dt : 0.0;
    if (!(predicted > max_courant)) return 1;
    return std::min(max_substeps, static_cast<int>(std::ceil(predicted / max_courant)));
}

/// beta_i of particles [0, n) from the closure at the af the particle reads (bounded to
/// [alpha_min, 1]) and its slip to the fluid velocity it reads; for a closure of size mixtures
/// also at the Sauter mean diameter it reads (`d32`, one per particle; empty otherwise).
template <DragClosure Drag>
void drag_coefficients(const Drag& drag, const media::Fluid& medium, const particles::ParticleSet& p, std::size_t n,
                       std::span<const double> af_at, std::span<const Vec3> fluid_at, std::span<const double> d32,
                       double alpha_min, std::span<double> beta, int threads) {
    if constexpr (MixtureDragClosure<Drag>) {
#pragma omp parallel for schedule(static) num_threads(threads)
        for (std::size_t i = 0; i < n; ++i) {
            const double af = std::clamp(af_at[i], alpha_min, 1.0);
            const Vec3 slip = fluid_at[i] - p.velocity[i];
            beta[i] = drag.beta(medium, 2.0 * p.radius[i], af, slip.norm(), d32[i]);
        }
    } else {
        // Monodisperse closures (the study's Di Felice) never read d32.
        (void)d32;
#pragma omp parallel for schedule(static) num_threads(threads)
        for (std::size_t i = 0; i < n; ++i) {
            const double af = std::clamp(af_at[i], alpha_min, 1.0);
            const Vec3 slip = fluid_at[i] - p.velocity[i];
            beta[i] = drag.beta(medium, 2.0 * p.radius[i], af, slip.norm());
        }
    }
}

/// d af/dt = div((1 - af) U_s) per open cell of layers [k_begin, k_end) (1/s): the outward solid
/// flux through each open face, with face values the mean of the two cells, over the cell's open
/// volume. Walls, inlet and outlet pass no solid, so over the whole grid the rates sum to zero.
/// `af` and `us` must be right on layers k_begin - 1 .. k_end; `rate` is written on layers
/// k_begin - 1 .. k_end, and right on [k_begin, k_end) (every cell's contributions arrive in the
/// order of the whole grid's loop, so a slab's rates are the whole grid's bit for bit).
inline void solid_continuity_rate(const fluid::Grid& grid, std::span<const double> af, std::span<const Vec3> us,
                                  std::vector<double>& rate, int k_begin, int k_end) {
    const int nx = grid.nx(), ny = grid.ny(), nz = grid.nz();
    rate.assign(static_cast<std::size_t>(grid.size()), 0.0);
    const double area[3] = {grid.face_area(0), grid.face_area(1), grid.face_area(2)};
    for (int k = std::max(0, k_begin - 1); k < k_end; ++k)
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
                const Index c = grid.index(i, j, k);
                if (!grid.is_open(c)) continue;
                const auto sc = static_cast<std::size_t>(c);
                const int next[3][3] = {{i + 1, j, k}, {i, j + 1, k}, {i, j, k + 1}};
                for (int a = 0; a < 3; ++a) {
                    const int ni = next[a][0], nj = next[a][1], nk = next[a][2];
                    if (ni >= nx || nj >= ny || nk >= nz) continue;
                    const Index n = grid.index(ni, nj, nk);
                    if (!grid.is_open(n)) continue;
                    const double open = a == 2 ? std::min(grid.open_fraction(i, j), grid.open_fraction(ni, nj))
                                               : grid.face_fraction(a, a == 0 ? i + 1 : i, a == 1 ? j + 1 : j);
                    if (open <= 0.0) continue;
                    const auto sn = static_cast<std::size_t>(n);
                    const double flux = 0.5 * ((1.0 - af[sc]) * us[sc][a] + (1.0 - af[sn]) * us[sn][a]) * open * area[a];
                    rate[sc] += flux;
                    rate[sn] -= flux;
                }
            }
    const Index layer = grid.layer_size();
    for (Index c = layer * k_begin; c < layer * k_end; ++c)
        if (grid.is_open(c)) rate[static_cast<std::size_t>(c)] /= grid.open_volume(c);
}

/// The fluid forces on particles [0, n): drag beta_i (u(x_i) - v_i) (into `drag_force`), the
/// pressure-gradient force -V_i grad p(x_i) and buoyancy -rho_f V_i g (p excludes the hydrostatic
/// part); `hold(i, total)` gives each particle's total to the DEM. Returns the exchange balance's
/// particle sums in thread order (reproducible): sum of the drag (x, y, z), of beta_i, and of
/// beta_i v_i (x, y, z).
template <class Hold>
std::array<double, 7> fluid_forces(const particles::ParticleSet& p, std::size_t n, std::span<const double> beta,
                                   std::span<const Vec3> fluid_at, std::span<const Vec3> gradp_at, double rho_f,
                                   const Vec3& g, std::span<Vec3> drag_force, Hold&& hold, int threads) {
    return ordered_sum<7>(
        static_cast<Index>(n), true,
        [&](Index ii, std::array<double, 7>& s) {
            const auto i = static_cast<std::size_t>(ii);
            const double volume = sphere_volume(p.radius[i]);
            const Vec3 drag = beta[i] * (fluid_at[i] - p.velocity[i]);
            drag_force[i] = drag;
            const Vec3 total = drag - volume * gradp_at[i] - rho_f * volume * g;
            hold(i, total);
            s[0] += drag.x();
            s[1] += drag.y();
            s[2] += drag.z();
            s[3] += beta[i];
            s[4] += beta[i] * p.velocity[i].x();
            s[5] += beta[i] * p.velocity[i].y();
            s[6] += beta[i] * p.velocity[i].z();
        },
        threads);
}

/// What the fluid felt in cells [first, last) with its cell-centred velocities, -sum_c V_c
/// (K_c u_c - S_c), and the sums sum_c K_c V_c and sum_c S_c V_c, in cell order.
struct CellExchange {
    Vec3 drag_on_fluid = Vec3::Zero(), source = Vec3::Zero();
    double beta = 0.0;
};
inline CellExchange cell_exchange(const fluid::Grid& grid, std::span<const double> k, std::span<const Vec3> s,
                                  std::span<const Vec3> u, Index first, Index last) {
    CellExchange x;
    for (Index c = first; c < last; ++c) {
        const double v = grid.open_volume(c);
        if (v <= 0.0) continue;
        const auto sc = static_cast<std::size_t>(c);
        x.drag_on_fluid -= v * (k[sc] * u[sc] - s[sc]);
        x.beta += v * k[sc];
        x.source += v * s[sc];
    }
    return x;
}

}  // namespace grainflow::coupling
