#pragma once
#include <grainflow/dem/dem_solver.hpp>
#include <grainflow/dem/time_step.hpp>

namespace grainflow::testing {

inline particles::SpeciesTable glass_species(double restitution, double friction = 0.3, double rolling = 0.0) {
    particles::Material m;
    m.restitution = restitution;
    m.friction = friction;
    m.rolling_friction = rolling;
    return particles::SpeciesTable(std::vector<particles::Material>{m}, m);
}

inline dem::DemSettings settings(double dt, Vec3 gravity = Vec3::Zero()) {
    dem::DemSettings s;
    s.time_step = dt;
    s.gravity = gravity;
    s.execution.threads = 1;
    return s;
}

}  // namespace grainflow::testing
