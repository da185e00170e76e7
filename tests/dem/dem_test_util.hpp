#pragma once
#include <grainflow/dem/dem_solver.hpp>
#include <grainflow/dem/time_step.hpp>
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

}  // namespace grainflow::testing
