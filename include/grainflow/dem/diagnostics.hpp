#pragma once
// Diagnostics of a DEM state, as free functions of its parts (the particles, the Verlet list, the
// walls and their mask): every touching pair with its normal force, the coordination numbers, and
// the worst overlap. They read the state and advance nothing.
#include <grainflow/concepts/contact_law.hpp>
#include <grainflow/dem/neighbor_list.hpp>
#include <grainflow/geometry/walls.hpp>
#include <grainflow/particles/material.hpp>
#include <grainflow/particles/particle_set.hpp>
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>
#ifdef _OPENMP
#include <omp.h>
#endif

namespace grainflow::dem {

/// The deepest contact: overlap / smaller radius, between particles `id_i` and `id_j` or, when
/// `wall` >= 0, between particle `id_i` and that wall (planes first, then cylinders).
struct OverlapReport {
    double ratio = 0.0;
    std::uint64_t id_i = 0, id_j = 0;
    int wall = -1;
};

/// The contact of particles i and j in vector form (the contact point halfway through the
/// overlap), or false when they do not touch.
inline bool pair_geometry(const particles::ParticleSet& p, std::size_t i, std::size_t j, ContactGeometry& g) {
    const Vec3 d = p.position[i] - p.position[j];
    const double rsum = p.radius[i] + p.radius[j];
    const double dist2 = d.squaredNorm();
    if (dist2 >= rsum * rsum) return false;
    const double dist = std::sqrt(dist2);
    g.normal = d / dist;
    g.overlap = rsum - dist;
    const double cri = p.radius[i] - 0.5 * g.overlap, crj = p.radius[j] - 0.5 * g.overlap;
    g.relative_velocity =
        p.velocity[i] - p.velocity[j] - (cri * p.angular_velocity[i] + crj * p.angular_velocity[j]).cross(g.normal);
    g.effective_radius = p.radius[i] * p.radius[j] / rsum;
    g.effective_mass = p.mass[i] * p.mass[j] / (p.mass[i] + p.mass[j]);
    return true;
}

/// Calls f(i, j, result) for every touching pair of the list with its normal force under `law`
/// (no history is advanced); serial, for analysis.
template <ContactLaw Law, class Species, class History, class F>
void for_each_contact(const particles::ParticleSet& p, const Species& species,
                      const VerletList<History>& list, const Law& law, F&& f) {
    for (std::size_t i = 0; i < p.size(); ++i) {
        for (std::uint32_t k = list.offsets[i]; k < list.offsets[i + 1]; ++k) {
            const std::uint32_t j = list.partners[k];
            ContactGeometry g;
            if (!pair_geometry(p, i, j, g)) continue;
            f(i, static_cast<std::size_t>(j), normal_force(law, g, species.pair(p.species[i], p.species[j]).contact));
        }
    }
}

/// Number of particle–particle contacts (overlap > 0) of each particle, into
/// p.coordination_number; returns the mean, 2 contacts / particles.
template <class History>
double update_coordination_numbers(particles::ParticleSet& p, const VerletList<History>& list) {
    auto& cn = p.coordination_number;
    std::fill(cn.begin(), cn.end(), 0u);
    std::size_t contacts = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
        for (std::uint32_t k = list.offsets[i]; k < list.offsets[i + 1]; ++k) {
            const std::uint32_t j = list.partners[k];
            const double rsum = p.radius[i] + p.radius[j];
            if ((p.position[i] - p.position[j]).squaredNorm() >= rsum * rsum) continue;
            ++cn[i];
            ++cn[j];
            ++contacts;
        }
    }
    return p.empty() ? 0.0 : 2.0 * static_cast<double>(contacts) / static_cast<double>(p.size());
}

/// Largest overlap relative to the smaller radius, over the list's pairs and the walls each
/// particle's `wall_mask` marks (those within reach at the last list build), with the particles
/// it is between (ids; `wall` names the wall when the other side is one). Parallel over
/// `threads`; the result does not depend on their number.
template <class History>
OverlapReport worst_overlap(const particles::ParticleSet& p, const VerletList<History>& list,
                            const geometry::Walls& walls, std::span<const std::uint32_t> wall_mask, int threads) {
    const std::size_t n = p.size(), nplanes = walls.planes.size();
    std::vector<OverlapReport> per_thread(static_cast<std::size_t>(threads));
#pragma omp parallel num_threads(threads)
    {
#ifdef _OPENMP
        OverlapReport& worst = per_thread[static_cast<std::size_t>(omp_get_thread_num())];
#else
        OverlapReport& worst = per_thread[0];
#endif
#pragma omp for schedule(static)
        for (std::size_t i = 0; i < n; ++i) {
            const Vec3 xi = p.position[i];
            const double ri = p.radius[i];
            for (std::uint32_t k = list.offsets[i]; k < list.offsets[i + 1]; ++k) {
                const std::uint32_t j = list.partners[k];
                const double rsum = ri + p.radius[j];
                const double d2 = (xi - p.position[j]).squaredNorm();
                if (d2 >= rsum * rsum) continue;
                const double ratio = (rsum - std::sqrt(d2)) / std::min(ri, p.radius[j]);
                if (ratio > worst.ratio) worst = {ratio, p.id[i], p.id[j], -1};
            }
            for (std::uint32_t m = wall_mask.empty() ? 0u : wall_mask[i]; m != 0; m &= m - 1) {
                const auto w = static_cast<std::size_t>(std::countr_zero(m));
                double gap;
                if (w < nplanes) {
                    gap = walls.planes[w].distance(xi);
                } else {
                    const auto& c = walls.cylinders[w - nplanes];
                    gap = c.radius - std::hypot(xi.x() - c.centre_x, xi.y() - c.centre_y);
                }
                const double ratio = (ri - gap) / ri;
                if (ratio > worst.ratio) worst = {ratio, p.id[i], p.id[i], static_cast<int>(w)};
            }
        }
    }
    OverlapReport worst;
    for (const auto& r : per_thread)
        if (r.ratio > worst.ratio) worst = r;
    return worst;
}

}  // namespace grainflow::dem
