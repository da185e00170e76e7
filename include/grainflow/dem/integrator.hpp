#pragma once
// Velocity Verlet of the DEM, translation and rotation, on flat spans of the particles' arrays:
// the kick and drift of a step (fused with the previous step's closing half-kick inside a run),
// the closing half-kick of a run, and the start of the next force: gravity and the held
// external force, written where the spent force was (the fused force reset).
#include <grainflow/dem/load_accumulation.hpp>
#include <grainflow/geometry/column.hpp>
#include <algorithm>
#include <span>

namespace grainflow::dem {

/// What velocity Verlet advances (position, velocity, angular velocity, and the loads it starts
/// afresh) and what it reads, one entry per particle.
struct VerletArrays {
    std::span<Vec3> position, velocity, angular_velocity;
    std::span<ParticleLoad> load;             ///< F(t) and T(t) in; the base force of the next step out
    std::span<const Vec3> held_force;         ///< external force held over the step (the fluid's)
    std::span<const Vec3> reference_position;  ///< positions at the last list build
    std::span<const double> mass, inverse_mass, inverse_inertia, radius;
};

/// What a drift found: the largest squared move since the last list build, and whether a
/// particle left the column (or became non-finite).
struct DriftOutcome {
    double max_move2 = 0.0;
    bool lost = false;
};

/// The opening half-kick and the drift of a step (velocity Verlet):
///   v(t + dt/2) = v(t) + dt/2 F(t)/m,  w(t + dt/2) = w(t) + dt/2 T(t)/I,  x(t + dt) = x(t) + dt v(t + dt/2),
/// with the previous step's closing half-kick first when `ClosePrevious` (both use the force at
/// the current positions, so they are one kick of dt). The spent load is then set to the start
/// of the next force, m g plus the held force with no torque, saving the force evaluation a
/// pass. Returns the largest move since `reference_position` and whether a sphere is wholly
/// outside `column`.
///
/// On flat arrays through restrict-qualified locals, so that the loop vectorizes: through
/// the particle set's vectors the compiler reloads every array's address for each particle.
template <bool ClosePrevious>
DriftOutcome kick_drift(const VerletArrays& a, double dt, const Vec3& gravity, const geometry::Column& column_in,
                        int threads) {
    const double kick = ClosePrevious ? dt : 0.5 * dt;
    const std::size_t n = a.position.size();
    const double gx = gravity.x(), gy = gravity.y(), gz = gravity.z();
    double* __restrict x = a.position.data()->data();
    double* __restrict v = a.velocity.data()->data();
    double* __restrict w = a.angular_velocity.data()->data();
    double* __restrict load = &a.load.data()->force[0];  // force at 8 i, torque at 8 i + 4
    const double* __restrict held = a.held_force.data()->data();
    const double* __restrict x0 = a.reference_position.data()->data();
    const double* __restrict inv_m = a.inverse_mass.data();
    const double* __restrict inv_i = a.inverse_inertia.data();
    const double* __restrict m = a.mass.data();
    const double* __restrict rad = a.radius.data();
    // A sphere is lost once wholly outside; a non-finite position is never inside, so it
    // is caught too. A copy, so that the compiler sees the column cannot change in the loop.
    const geometry::Column column = column_in;
    double max_move2 = 0.0;
    int lost = 0;
#pragma omp parallel for simd num_threads(threads) schedule(static) reduction(max : max_move2) reduction(| : lost)
    for (std::size_t i = 0; i < n; ++i) {
        const double km = kick * inv_m[i], ki = kick * inv_i[i];
        double* __restrict f = load + 8 * i;
        double* __restrict tq = f + 4;
        const double vx = v[3 * i] + km * f[0], vy = v[3 * i + 1] + km * f[1], vz = v[3 * i + 2] + km * f[2];
        v[3 * i] = vx;
        v[3 * i + 1] = vy;
        v[3 * i + 2] = vz;
        w[3 * i] += ki * tq[0];
        w[3 * i + 1] += ki * tq[1];
        w[3 * i + 2] += ki * tq[2];
        const double px = x[3 * i] + dt * vx, py = x[3 * i + 1] + dt * vy, pz = x[3 * i + 2] + dt * vz;
        x[3 * i] = px;
        x[3 * i + 1] = py;
        x[3 * i + 2] = pz;
        // The force is spent: start the next one (gravity and the held force).
        f[0] = m[i] * gx + held[3 * i];
        f[1] = m[i] * gy + held[3 * i + 1];
        f[2] = m[i] * gz + held[3 * i + 2];
        tq[0] = tq[1] = tq[2] = 0.0;
        const double mx = px - x0[3 * i], my = py - x0[3 * i + 1], mz = pz - x0[3 * i + 2];
        max_move2 = std::max(max_move2, mx * mx + my * my + mz * mz);
        lost |= !column.contains(px, py, pz, -rad[i]);
    }
    return {max_move2, lost != 0};
}

/// The closing half-kick of the last step of a run: v += dt/2 F/m and w += dt/2 T/I, with the
/// force at the step's new positions.
inline void closing_kick(const VerletArrays& a, double dt, int threads) {
    const double half = 0.5 * dt;
    const std::size_t n = a.velocity.size();
#pragma omp parallel for num_threads(threads) schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
        a.velocity[i] += half * a.inverse_mass[i] * a.load[i].force_vector();
        a.angular_velocity[i] += half * a.inverse_inertia[i] * a.load[i].torque_vector();
    }
}

/// The part of a particle's load that is not contacts, when a force is evaluated outside a run
/// (kick_drift starts it itself inside one): gravity and the held force, no torque.
GRAINFLOW_INLINE void start_load(ParticleLoad& load, double mass, const Vec3& gravity, const Vec3& held) {
    load = ParticleLoad::of(mass * gravity + held, Vec3::Zero());
}

}  // namespace grainflow::dem
