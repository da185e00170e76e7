#pragma once
#include <grainflow/dem/dem_solver.hpp>
#include <grainflow/dem/time_step.hpp>
#include <algorithm>
#include <cstdint>
#include <vector>

namespace grainflow::dem {

/// The tests' one way into the DEM's internals (DemSolver's friend).
struct DemTestAccess {
    /// Re-orders the particles by `old_of_new` (as a spatial sort does), rebuilds the list and
    /// recomputes the forces without advancing the histories.
    template <class Dem>
    static void reorder(Dem& dem, const std::vector<std::uint32_t>& old_of_new) {
        dem.rebuild_in_order(old_of_new);
        dem.recompute_forces();
    }
    /// Wipes every contact history (pairs and walls) and recomputes the forces.
    template <class Dem>
    static void clear_history(Dem& dem) {
        dem.search_.clear_histories();
        dem.recompute_forces();
    }
};

}  // namespace grainflow::dem

namespace grainflow::testing {

template <class Law = dem::HertzMindlin, class Rolling = dem::rolling::ConstantTorque>
dem::SpeciesTable<Law, Rolling> glass_species(double restitution, double friction = 0.3, double rolling = 0.0) {
    particles::Material m;
    m.restitution = restitution;
    m.friction = friction;
    m.rolling_friction = rolling;
    return dem::SpeciesTable<Law, Rolling>(std::vector<particles::Material>{m}, m);
}

inline dem::DemSettings settings(double dt, Vec3 gravity = Vec3::Zero()) {
    dem::DemSettings s;
    s.time_step = dt;
    s.gravity = gravity;
    s.execution.threads = 1;
    return s;
}

/// A sphere's impact on the floor: its rebound speed over v0, the contact's duration (s) and its
/// deepest overlap (m).
struct FloorImpact {
    double restitution, duration, peak_overlap;
};

/// Steps `dem` (particle 0 of radius r moving down at v0 onto the floor) until the contact has
/// ended, at most `max_steps`.
template <class Dem>
FloorImpact floor_impact(Dem& dem, double r, double v0, int max_steps) {
    double t_start = -1, t_end = -1, peak = 0;
    for (int s = 0; s < max_steps && t_end < 0; ++s) {
        dem.step();
        const double overlap = r - dem.particles().position[0].z();
        if (overlap > 0 && t_start < 0) t_start = dem.time();
        if (overlap <= 0 && t_start >= 0) t_end = dem.time();
        peak = std::max(peak, overlap);
    }
    return {dem.particles().velocity[0].z() / v0, t_end - t_start, peak};
}

}  // namespace grainflow::testing
