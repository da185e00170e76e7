#pragma once
#include <grainflow/concepts/contact_law.hpp>
#include <grainflow/concepts/rolling_resistance.hpp>
#include <grainflow/core/error.hpp>
#include <grainflow/core/execution.hpp>
#include <grainflow/dem/contact/hertz_mindlin.hpp>
#include <grainflow/dem/neighbor_list.hpp>
#include <grainflow/dem/rolling/rolling.hpp>
#include <grainflow/dem/time_step.hpp>
#include <grainflow/geometry/column.hpp>
#include <grainflow/particles/material.hpp>
#include <grainflow/particles/particle_set.hpp>
#include <bit>
#include <chrono>
#include <memory>
#include <type_traits>
#include <cmath>
#include <vector>
#ifdef _OPENMP
#include <omp.h>
#endif

namespace grainflow::dem {

struct DemSettings {
    double time_step = 5.0e-6;
    Vec3 gravity = gravity_vector();
    /// Verlet skin; 0 means 0.2 of the smallest diameter. The list is rebuilt when a particle has
    /// moved more than half the skin since the last build.
    double skin = 0.0;
    /// Spatially re-sort the particle arrays (by neighbour cell) at every `sort_every`-th rebuild;
    /// 0 never.
    int sort_every = 1;
    /// The threads of its loops (0: omp_get_max_threads()); a coupled model gives its fluid the same.
    ExecutionContext execution{};
    /// Stop with run_error when a particle leaves the column or becomes non-finite.
    bool check_particles = true;
};

/// Contact history of one pair: tangential displacement and the rolling model's own history.
template <class Rolling>
struct PairHistory {
    Vec3 shear = Vec3::Zero();
    [[no_unique_address]] typename Rolling::history_type rolling{};
    void flip() {
        shear = -shear;
        rolling.flip();
    }
    void reset() {
        shear.setZero();
        rolling.reset();
    }
};

/// The deepest contact: overlap / smaller radius, between particles `id_i` and `id_j` or, when
/// `wall` >= 0, between particle `id_i` and that wall (planes first, then cylinders).
struct OverlapReport {
    double ratio = 0.0;
    std::uint64_t id_i = 0, id_j = 0;
    int wall = -1;
};

#if defined(__GNUC__)
/// Four doubles as one vector register (a GCC/Clang extension): a contact adds to a particle's
/// force in one aligned read-modify-write.
using Double4 = double __attribute__((vector_size(32)));
#else
struct Double4 {
    double v[4];
    double& operator[](int k) { return v[k]; }
    double operator[](int k) const { return v[k]; }
    Double4& operator+=(const Double4& o) {
        for (int k = 0; k < 4; ++k) v[k] += o.v[k];
        return *this;
    }
    Double4& operator-=(const Double4& o) {
        for (int k = 0; k < 4; ++k) v[k] -= o.v[k];
        return *this;
    }
};
#endif

/// The force and torque summed on one particle while a run evaluates contacts: one cache line,
/// each padded to four doubles. Measured against two Vec3 arrays: 6 % faster (the partner's
/// force and torque were six scalar read-modify-writes over two lines, and a 16-byte load of
/// what two 8-byte stores had just written stalls on store forwarding).
struct alignas(64) ParticleLoad {
    Double4 force;   // x, y, z, 0
    Double4 torque;  // x, y, z, 0

    static ParticleLoad of(const Vec3& f, const Vec3& t) {
        ParticleLoad l;
        l.force = Double4{f.x(), f.y(), f.z(), 0.0};
        l.torque = Double4{t.x(), t.y(), t.z(), 0.0};
        return l;
    }
    Vec3 force_vector() const { return {force[0], force[1], force[2]}; }
    Vec3 torque_vector() const { return {torque[0], torque[1], torque[2]}; }
};

/// Wall-clock seconds spent in each part of the DEM step.
struct DemTimings {
    double neighbor = 0.0, contact = 0.0, integrate = 0.0;
    std::uint64_t rebuilds = 0;
};

/// Soft-sphere DEM of spheres in a column: velocity Verlet for translation and rotation, contact
/// law and rolling resistance chosen at compile time, Verlet lists with a skin whose contact
/// history survives rebuilds and spatial re-sorting. Forces on particles from outside the DEM
/// (the fluid) are read from `particles().fluid_force` at every step.
template <ContactLaw Law = HertzMindlin, RollingResistance Rolling = rolling::ConstantTorque>
class DemSolver {
public:
    using History = PairHistory<Rolling>;
    static constexpr bool rolling_has_history =
        !std::is_same_v<typename Rolling::history_type, rolling::NoHistory>;

    DemSolver(particles::ParticleSet particles, particles::SpeciesTable species, geometry::Column column,
              DemSettings settings = {}, Law law = {}, Rolling rolling = {})
        : p_(std::move(particles)), species_(std::move(species)), column_(column), walls_(column.walls()),
          settings_(settings), law_(law), rolling_(rolling) {
        if (p_.empty()) throw error("the DEM needs at least one particle");
        for (std::size_t i = 0; i < p_.size(); ++i) {
            if (p_.species[i] >= species_.size())
                grainflow::detail::fail("particle {} has species {}, but the species table has {} species", p_.id[i],
                             p_.species[i], species_.size());
            if (!column_.contains(p_.position[i], 0.0))
                grainflow::detail::fail("particle {} at ({}, {}, {}) lies outside the column ({}); move it inside", p_.id[i],
                             p_.position[i].x(), p_.position[i].y(), p_.position[i].z(), column_.describe());
        }
        if (settings_.skin <= 0.0) settings_.skin = 0.4 * p_.min_radius();
        require_positive("Verlet skin", settings_.skin);
#ifdef _OPENMP
        threads_ = settings_.execution.thread_count();
#else
        threads_ = 1;
#endif
        derive_from_particles();
        wall_history_.assign(p_.size() * walls_.size(), History{});
        rebuild();
        compute_forces();
    }

    // --- state -----------------------------------------------------------------------------
    particles::ParticleSet& particles() { return p_; }
    const particles::ParticleSet& particles() const { return p_; }
    const particles::SpeciesTable& species() const { return species_; }
    const geometry::Column& column() const { return column_; }
    const DemSettings& settings() const { return settings_; }
    double time() const { return time_; }
    std::uint64_t step_count() const { return steps_; }
    /// Vertical contact force [N] that wall w (column().walls() order: floor, lid, then the side
    /// walls) exerted on the particles at the last force evaluation; summed in thread order.
    double wall_force_z(std::size_t w) const {
        double f = 0.0;
        for (std::size_t t = 0; t < wall_batches_.size() && t < static_cast<std::size_t>(threads_); ++t)
            f += wall_batches_[t]->force_z[w];
        return f;
    }
    double time_step() const { return settings_.time_step; }
    double rayleigh_time_step() const { return rayleigh_; }
    int threads() const { return threads_; }
    const DemTimings& timings() const { return timings_; }
    void reset_timings() { timings_ = {}; }
    const VerletList<History>& neighbor_list() const { return list_; }
    const LargePageVector<History>& wall_history() const { return wall_history_; }

    /// Restart state (core/state.hpp): the particles in their current (spatially sorted) order,
    /// the Verlet list with its contact histories, the wall histories, the positions of the last
    /// list build, the clock and the counters. Restored, the solver continues bit for bit: the
    /// next rebuild happens at the same step and re-sorts the same way.
    template <class V>
    void visit_state(V&& v) {
        p_.for_each_field([&](const char* name, auto& field) { v(std::string("particles/") + name, field); });
        v("time", time_);
        v("steps", steps_);
        v("rebuilds", rebuilds_);
        v("list/offsets", list_.offsets);
        v("list/partners", list_.partners);
        v("list/history", list_.history);
        v("wall_history", wall_history_);
        v("reference_position", reference_position_);
        v("wall_mask", wall_mask_);
    }
    /// After visit_state restored the state: checks that it fits together and re-derives what
    /// depends on it (time-step limit, neighbour cells, per-thread force buffers).
    void after_restore() {
        const std::size_t n = p_.size();
        bool ok = n > 0 && list_.offsets.size() == n + 1 && list_.offsets.back() == list_.partners.size() &&
                  list_.history.size() == list_.partners.size() && wall_history_.size() == n * walls_.size() &&
                  reference_position_.size() == n && wall_mask_.size() == n;
        p_.for_each_field([&](const char*, const auto& field) { ok = ok && field.size() == n; });
        for (std::size_t k = 0; ok && k < list_.partners.size(); ++k) ok = list_.partners[k] < n;
        for (std::size_t i = 0; ok && i < n; ++i) ok = p_.species[i] < species_.size();
        if (!ok)
            throw error("the restored DEM state is inconsistent (particle arrays, neighbour list and histories do "
                        "not fit together): the checkpoint is damaged or of another bed");
        derive_from_particles();
        prepare_force_buffers();
    }

    /// Advances one velocity-Verlet step.
    void step() { run(1); }

    /// Advances `steps` velocity-Verlet steps. Inside the run the closing half-kick of a step
    /// and the opening half-kick of the next share one pass over the particles (the same two
    /// additions in the same order, so the result is bitwise that of `steps` single steps).
    /// The run sums forces in its own padded loads: it reads the particle set's force and torque
    /// first (the caller may have changed them, as the fluid coupling does) and writes them back
    /// at the end.
    void run(std::uint64_t steps) {
        if (steps == 0) return;
        fetch_loads();
        kick_drift<false>();
        finish_step();
        for (std::uint64_t s = 1; s < steps; ++s) {
            kick_drift<true>();
            finish_step();
        }
        closing_kick();
        publish_loads();
    }

    /// Recomputes forces and torques at the current state (after the caller changed velocities,
    /// fluid forces or positions). Rebuilds the list first when positions changed.
    void refresh(bool positions_changed = false) {
        if (positions_changed) rebuild();
        compute_forces();
    }

    /// Number of particle–particle contacts (overlap > 0) of each particle, into
    /// particles().coordination_number; returns the mean.
    double update_coordination_numbers() {
        auto& cn = p_.coordination_number;
        std::fill(cn.begin(), cn.end(), 0u);
        std::size_t contacts = 0;
        for_each_contact([&](std::size_t i, std::size_t j, const ContactResult&) {
            ++cn[i];
            ++cn[j];
            ++contacts;
        });
        return p_.empty() ? 0.0 : 2.0 * static_cast<double>(contacts) / static_cast<double>(p_.size());
    }

    /// Calls f(i, j, result) for every touching particle pair with its normal force (history is
    /// not advanced); serial, for analysis.
    template <class F>
    void for_each_contact(F&& f) const {
        for (std::size_t i = 0; i < p_.size(); ++i) {
            for (std::uint32_t k = list_.offsets[i]; k < list_.offsets[i + 1]; ++k) {
                const std::uint32_t j = list_.partners[k];
                ContactGeometry g;
                if (!pair_geometry(i, j, g)) continue;
                f(i, static_cast<std::size_t>(j), normal_force(law_, g, species_.pair(p_.species[i], p_.species[j])));
            }
        }
    }

    /// Largest overlap relative to the smaller radius, over pairs and walls, with the particles
    /// it is between (ids; `wall` names the wall when the other side is one).
    OverlapReport worst_overlap() const {
        const std::size_t n = p_.size(), nplanes = walls_.planes.size();
        std::vector<OverlapReport> per_thread(static_cast<std::size_t>(threads_));
#pragma omp parallel num_threads(threads_)
        {
#ifdef _OPENMP
            OverlapReport& worst = per_thread[static_cast<std::size_t>(omp_get_thread_num())];
#else
            OverlapReport& worst = per_thread[0];
#endif
#pragma omp for schedule(static)
            for (std::size_t i = 0; i < n; ++i) {
                const Vec3 xi = p_.position[i];
                const double ri = p_.radius[i];
                for (std::uint32_t k = list_.offsets[i]; k < list_.offsets[i + 1]; ++k) {
                    const std::uint32_t j = list_.partners[k];
                    const double rsum = ri + p_.radius[j];
                    const double d2 = (xi - p_.position[j]).squaredNorm();
                    if (d2 >= rsum * rsum) continue;
                    const double ratio = (rsum - std::sqrt(d2)) / std::min(ri, p_.radius[j]);
                    if (ratio > worst.ratio) worst = {ratio, p_.id[i], p_.id[j], -1};
                }
                // Only the walls marked at the last list build can touch the particle.
                for (std::uint32_t m = wall_mask_.empty() ? 0u : wall_mask_[i]; m != 0; m &= m - 1) {
                    const auto w = static_cast<std::size_t>(std::countr_zero(m));
                    double gap;
                    if (w < nplanes) {
                        gap = walls_.planes[w].distance(xi);
                    } else {
                        const auto& c = walls_.cylinders[w - nplanes];
                        gap = c.radius - std::hypot(xi.x() - c.centre_x, xi.y() - c.centre_y);
                    }
                    const double ratio = (ri - gap) / ri;
                    if (ratio > worst.ratio) worst = {ratio, p_.id[i], p_.id[i], static_cast<int>(w)};
                }
            }
        }
        OverlapReport worst;
        for (const auto& r : per_thread)
            if (r.ratio > worst.ratio) worst = r;
        return worst;
    }
    double max_overlap_ratio() const { return worst_overlap().ratio; }

    /// Test hooks: re-order the particles by `old_of_new` (as a spatial sort does) and rebuild;
    /// wipe every contact history and recompute the forces.
    void reorder_for_test(const std::vector<std::uint32_t>& old_of_new) {
        reorder(old_of_new);
        rebuild_list(old_of_new);
        recompute_forces();
    }
    void clear_history_for_test() {
        for (auto& h : list_.history) h.reset();
        for (auto& h : wall_history_) h.reset();
        recompute_forces();
    }

    /// Forces and torques at the current positions and velocities with the contact histories as
    /// they are: nothing is advanced.
    void recompute_forces() {
        auto pair_hist = list_.history;
        auto wall_hist = wall_history_;
        const double dt = settings_.time_step;
        settings_.time_step = 0.0;  // xi += vt * 0: the history is read, not advanced
        compute_forces();
        settings_.time_step = dt;
        list_.history = std::move(pair_hist);
        wall_history_ = std::move(wall_hist);
    }

private:
    /// What the particles' sizes and materials fix: the Rayleigh limit (the step is checked
    /// against it) and the neighbour cells. Shared by the constructor and after_restore().
    void derive_from_particles() {
        rayleigh_ = INFINITY;
        for (std::size_t i = 0; i < p_.size(); ++i)
            rayleigh_ = std::min(rayleigh_, dem::rayleigh_time_step(species_.material(p_.species[i]), p_.radius[i]));
        check_time_step(settings_.time_step, rayleigh_);
        const geometry::Box3 box = column_.bounding_box();
        grid_ = CellGrid(box.lo, box.hi, 2.0 * p_.max_radius() + settings_.skin);
    }

    bool pair_geometry(std::size_t i, std::size_t j, ContactGeometry& g) const {
        const Vec3 d = p_.position[i] - p_.position[j];
        const double rsum = p_.radius[i] + p_.radius[j];
        const double dist2 = d.squaredNorm();
        if (dist2 >= rsum * rsum) return false;
        const double dist = std::sqrt(dist2);
        g.normal = d / dist;
        g.overlap = rsum - dist;
        const double cri = p_.radius[i] - 0.5 * g.overlap, crj = p_.radius[j] - 0.5 * g.overlap;
        g.relative_velocity = p_.velocity[i] - p_.velocity[j] -
                              (cri * p_.angular_velocity[i] + crj * p_.angular_velocity[j]).cross(g.normal);
        g.effective_radius = p_.radius[i] * p_.radius[j] / rsum;
        g.effective_mass = p_.mass[i] * p_.mass[j] / (p_.mass[i] + p_.mass[j]);
        return true;
    }

    void report_bad_particle() const {
        for (std::size_t i = 0; i < p_.size(); ++i) {
            const Vec3& x = p_.position[i];
            if (!(x.allFinite() && p_.velocity[i].allFinite()))
                throw run_error(fmt::format("particle {} became non-finite at step {} (t = {} s): position ({}, {}, {}), "
                                            "velocity ({}, {}, {}); reduce the time step or check the forces",
                                            p_.id[i], steps_, time_, x.x(), x.y(), x.z(), p_.velocity[i].x(),
                                            p_.velocity[i].y(), p_.velocity[i].z()));
            if (!column_.contains(x, -p_.radius[i]))
                throw run_error(fmt::format("particle {} left the column ({}) at step {} (t = {} s): position ({}, {}, {}); "
                                            "a particle passing a wall means the time step is too large or the "
                                            "walls too soft",
                                            p_.id[i], column_.describe(), steps_, time_, x.x(), x.y(), x.z()));
        }
    }

    /// Bins particles into cells, re-sorts them spatially when due, and rebuilds the Verlet list
    /// carrying the contact history over.
    void rebuild() {
        auto t0 = std::chrono::steady_clock::now();
        const bool sort = settings_.sort_every > 0 && (rebuilds_ % settings_.sort_every == 0);
        bin_particles();
        std::vector<std::uint32_t>& old_of_new = order_scratch_;
        old_of_new.clear();
        if (sort) {
            old_of_new.assign(members_.begin(), members_.end());
            reorder(old_of_new);
        }
        rebuild_list(old_of_new);
        ++rebuilds_;
        ++timings_.rebuilds;
        timings_.neighbor += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    }

    /// Puts the particles (and their wall histories) in the order `old_of_new` and re-bins them.
    void reorder(const std::vector<std::uint32_t>& old_of_new) {
        p_.permute(old_of_new);
        particles::permute_rows(wall_history_, old_of_new, walls_.size());
        if (!load_.empty()) particles::permute_rows(load_, old_of_new);  // mid-run, they hold the base forces
        bin_particles();  // members are now 0..n-1 in cell order
    }

    /// Rebuilds the Verlet list from the current binning (carrying histories over through
    /// `old_of_new`, empty when the order did not change) and everything derived from it.
    void rebuild_list(const std::vector<std::uint32_t>& old_of_new) {
        list_.rebuild(p_.position, p_.radius, settings_.skin, grid_, cell_of_, cell_start_, members_, old_of_new,
                      threads_);
        reference_position_.assign(p_.position.begin(), p_.position.end());
        update_wall_mask();
        prepare_force_buffers();
    }

    /// Marks, per particle, the walls within its radius plus the skin: only those can touch it
    /// before the next rebuild (no particle moves more than half the skin in between). A pair
    /// that separates while marked has its history reset, so dropping a wall from the mask
    /// never strands a history.
    void update_wall_mask() {
        const std::size_t n = p_.size(), nplanes = walls_.planes.size();
        if (walls_.size() > 32) throw error("at most 32 walls are supported");
        wall_mask_.assign(n, 0u);
        for (std::size_t i = 0; i < n; ++i) {
            const Vec3& x = p_.position[i];
            const double reach = p_.radius[i] + settings_.skin;
            std::uint32_t mask = 0;
            for (std::size_t w = 0; w < nplanes; ++w)
                if (walls_.planes[w].distance(x) < reach) mask |= 1u << w;
            for (std::size_t c = 0; c < walls_.cylinders.size(); ++c) {
                const auto& cyl = walls_.cylinders[c];
                const double rho = std::hypot(x.x() - cyl.centre_x, x.y() - cyl.centre_y);
                if (cyl.radius - rho < reach) mask |= 1u << (nplanes + c);
            }
            wall_mask_[i] = mask;
        }
    }

    void bin_particles() {
        const std::size_t n = p_.size();
        cell_of_.resize(n);
        cell_start_.assign(grid_.size() + 1, 0);
        for (std::size_t i = 0; i < n; ++i) {
            cell_of_[i] = grid_.cell_of(p_.position[i]);
            ++cell_start_[cell_of_[i] + 1];
        }
        for (std::size_t c = 0; c < grid_.size(); ++c) cell_start_[c + 1] += cell_start_[c];
        members_.resize(n);
        fill_scratch_.assign(cell_start_.begin(), cell_start_.end() - 1);
        for (std::size_t i = 0; i < n; ++i) members_[fill_scratch_[cell_of_[i]]++] = static_cast<std::uint32_t>(i);
    }

    /// The opening half-kick and the drift of a step, with the previous step's closing
    /// half-kick first when `ClosePrevious` (both use the force at the current positions, so
    /// they are one kick of dt); then the rebuild test on the largest move.
    ///
    /// On flat arrays through restrict-qualified locals, so that the loop vectorizes: through
    /// the particle set's vectors the compiler reloads every array's address for each particle.
    template <bool ClosePrevious>
    void kick_drift() {
        const auto t0 = std::chrono::steady_clock::now();
        const double dt = settings_.time_step;
        const double kick = ClosePrevious ? dt : 0.5 * dt;
        const std::size_t n = p_.size();
        const double half_skin2 = 0.25 * settings_.skin * settings_.skin;
        const double gx = settings_.gravity.x(), gy = settings_.gravity.y(), gz = settings_.gravity.z();
        double* __restrict x = p_.position.data()->data();
        double* __restrict v = p_.velocity.data()->data();
        double* __restrict w = p_.angular_velocity.data()->data();
        double* __restrict load = &load_.data()->force[0];  // force at 8 i, torque at 8 i + 4
        const double* __restrict held = p_.fluid_force.data()->data();
        const double* __restrict x0 = reference_position_.data()->data();
        const double* __restrict inv_m = p_.inverse_mass.data();
        const double* __restrict inv_i = p_.inverse_inertia.data();
        const double* __restrict m = p_.mass.data();
        const double* __restrict rad = p_.radius.data();
        // A sphere is lost once wholly outside; a non-finite position is never inside, so it
        // is caught too. A copy, so that the compiler sees the column cannot change in the loop.
        const geometry::Column column = column_;
        double max_move2 = 0.0;
        int lost = 0;
#pragma omp parallel for simd num_threads(threads_) schedule(static) reduction(max : max_move2) reduction(| : lost)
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
            // The force is spent: start the next one (gravity and the held fluid force), saving
            // evaluate_loads a pass.
            f[0] = m[i] * gx + held[3 * i];
            f[1] = m[i] * gy + held[3 * i + 1];
            f[2] = m[i] * gz + held[3 * i + 2];
            tq[0] = tq[1] = tq[2] = 0.0;
            const double mx = px - x0[3 * i], my = py - x0[3 * i + 1], mz = pz - x0[3 * i + 2];
            max_move2 = std::max(max_move2, mx * mx + my * my + mz * mz);
            lost |= !column.contains(px, py, pz, -rad[i]);
        }
        if (lost && settings_.check_particles) report_bad_particle();
        timings_.integrate += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if (max_move2 > half_skin2) rebuild();
    }

    /// The forces at the new positions; the step's clock advances.
    void finish_step() {
        evaluate_loads(/*base_forces_set=*/true);
        time_ += settings_.time_step;
        ++steps_;
    }

    /// v += dt/2 F/m and omega += dt/2 T/I of particle i (velocity Verlet's half-kick).
    void half_kick(std::size_t i, double half) {
        p_.velocity[i] += half * p_.inverse_mass[i] * load_[i].force_vector();
        p_.angular_velocity[i] += half * p_.inverse_inertia[i] * load_[i].torque_vector();
    }
    /// The part of particle i's force that is not contacts: gravity and the held fluid force.
    void set_base_force(std::size_t i, const Vec3& g) {
        load_[i] = ParticleLoad::of(p_.mass[i] * g + p_.fluid_force[i], Vec3::Zero());
    }

    /// The particle set's force and torque into the loads a run sums on (the caller, as the
    /// fluid coupling, may have changed them since), and back when the run ends.
    void fetch_loads() {
        const std::size_t n = p_.size();
#pragma omp parallel for num_threads(threads_) schedule(static)
        for (std::size_t i = 0; i < n; ++i) load_[i] = ParticleLoad::of(p_.force[i], p_.torque[i]);
    }
    void publish_loads() {
        const std::size_t n = p_.size();
#pragma omp parallel for num_threads(threads_) schedule(static)
        for (std::size_t i = 0; i < n; ++i) {
            p_.force[i] = load_[i].force_vector();
            p_.torque[i] = load_[i].torque_vector();
        }
    }

    /// The closing half-kick of the last step of a run.
    void closing_kick() {
        const auto t0 = std::chrono::steady_clock::now();
        const double half = 0.5 * settings_.time_step;
        const std::size_t n = p_.size();
#pragma omp parallel for num_threads(threads_) schedule(static)
        for (std::size_t i = 0; i < n; ++i) half_kick(i, half);
        timings_.integrate += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    }

    /// Each thread owns a contiguous range of particles and writes their forces directly; forces
    /// on partners beyond its range (j > i always) go to a small buffer of that thread, added in
    /// thread order afterwards, so the result does not depend on scheduling.
    ///
    /// The ranges share the work, not the particles: a particle costs about as much as one of its
    /// candidate pairs (the per-particle loads, walls and kicks against the pair gather), so
    /// range t starts where particles plus list entries before it reach t / threads of the total.
    /// In a fluidized bed, sorted by height, the dense bottom otherwise keeps one thread busy while
    /// the other, holding the dilute top, waits at the barrier.
    void prepare_force_buffers() {
        const std::size_t n = p_.size();
        load_.resize(n);
        range_begin_.resize(threads_ + 1);
        const auto* offsets = list_.offsets.data();
        const std::uint64_t total = n + static_cast<std::uint64_t>(offsets[n]);
        for (int t = 0; t <= threads_; ++t) {
            const std::uint64_t target = total * static_cast<std::uint64_t>(t) / static_cast<std::uint64_t>(threads_);
            std::size_t lo = 0, hi = n;  // the first i with i + offsets[i] >= target
            while (lo < hi) {
                const std::size_t mid = lo + (hi - lo) / 2;
                if (mid + offsets[mid] < target)
                    lo = mid + 1;
                else
                    hi = mid;
            }
            range_begin_[t] = lo;
        }
        range_begin_[threads_] = n;
        spill_.resize(threads_);
        for (int t = 0; t < threads_; ++t) {
            std::size_t end = range_begin_[t + 1];
            for (std::size_t i = range_begin_[t]; i < range_begin_[t + 1]; ++i)
                if (list_.offsets[i + 1] > list_.offsets[i]) end = std::max<std::size_t>(end, list_.partners[list_.offsets[i + 1] - 1] + 1);
            spill_[t].resize(end - range_begin_[t + 1]);
        }
    }

    /// The histories of a batch's contacts as columns, in and out: tangential (s) and rolling (h).
    template <std::size_t N>
    struct HistoryColumns {
        double sx[N], sy[N], sz[N];
        double hx[N], hy[N], hz[N];
        /// Contact c's history into the columns; a contact that is not touching forgets it (in
        /// `h` as well). Without a branch on `touching` for the tangential part: in a dense bed
        /// it is a coin toss (measured: faster than a branch that writes only on separation, and
        /// than listing the pairs that separated to reset them afterwards).
        GRAINFLOW_INLINE void put(std::size_t c, History& h, bool touching) {
            const double keep = touching ? 1.0 : 0.0;
            const double x = keep * h.shear.x(), y = keep * h.shear.y(), z = keep * h.shear.z();
            h.shear = Vec3(x, y, z);
            sx[c] = x;
            sy[c] = y;
            sz[c] = z;
            if constexpr (rolling_has_history) {
                if (!touching) h.rolling.reset();
                RollingScalars rs{};
                h.rolling.load(rs);
                hx[c] = rs.hx;
                hy[c] = rs.hy;
                hz[c] = rs.hz;
            }
        }
        /// Writes contact c's history back.
        GRAINFLOW_INLINE void take(std::size_t c, History& h) const {
            h.shear = Vec3(sx[c], sy[c], sz[c]);
            if constexpr (rolling_has_history) {
                RollingScalars rs{};
                load_rolling(c, rs);
                h.rolling.store(rs);
            }
        }
        GRAINFLOW_INLINE void load_rolling(std::size_t c, RollingScalars& rs) const {
            if constexpr (rolling_has_history) {
                rs.hx = hx[c];
                rs.hy = hy[c];
                rs.hz = hz[c];
            }
        }
        GRAINFLOW_INLINE void store_rolling(std::size_t c, const RollingScalars& rs) {
            if constexpr (rolling_has_history) {
                hx[c] = rs.hx;
                hy[c] = rs.hy;
                hz[c] = rs.hz;
            }
        }
    };

    /// The contact law and the rolling resistance of contact c of a batch (pair or wall), with
    /// the relative angular velocity w: both histories advance in the batch's columns. Returns
    /// the rolling torque; the force is in `cs`.
    template <class Batch>
    GRAINFLOW_INLINE RollingScalars contact_law_and_rolling(Batch& b, int c, ContactScalars& cs,
                                                            const particles::PairCoefficients& coeff, double wx,
                                                            double wy, double wz, double dt) const {
        law_.compute(cs, coeff, dt);
        b.sx[c] = cs.sx;
        b.sy[c] = cs.sy;
        b.sz[c] = cs.sz;
        RollingScalars rs{cs.nx, cs.ny, cs.nz, wx, wy, wz, cs.effective_radius,
                          cs.normal_elastic, cs.normal_total, cs.normal_stiffness, coeff.rolling_friction};
        b.load_rolling(c, rs);
        rolling_.compute(rs, dt);
        b.store_rolling(c, rs);
        return rs;
    }

    /// Touching pairs gathered for one batch of the force loop (one per thread, reused).
    struct ContactBatch : HistoryColumns<128> {
        static constexpr std::size_t capacity = 128;
        std::uint32_t i[capacity], j[capacity], k[capacity];  // k: the pair's list entry (history)
        double dx[capacity], dy[capacity], dz[capacity];
        double fx[capacity], fy[capacity], fz[capacity];
        double tix[capacity], tiy[capacity], tiz[capacity];
        double tjx[capacity], tjy[capacity], tjz[capacity];
        std::size_t size = 0;
    };

    /// Evaluates the `count` contacts gathered in a batch, adds their forces and stores their
    /// histories, and empties the batch.
    void flush_batch(ContactBatch& b, std::size_t count, std::size_t end, ParticleLoad* spill) {
        b.size = count;
        if (species_.uniform_pairs())
            evaluate_batch_with<true>(b);
        else
            evaluate_batch_with<false>(b);
        accumulate_batch(b, end, spill);
        b.size = 0;
    }

    /// Evaluates the contacts of a batch: a loop over independent contacts on plain arrays, so
    /// the compiler can vectorize it and the processor overlap the square roots of many contacts.
    /// `UniformPairs`: every pair has the coefficients of pair (0, 0), held in registers; the
    /// per-contact lookup otherwise costs an eighth of the kernel's instructions (measured).
    template <bool UniformPairs>
    void evaluate_batch_with(ContactBatch& b) {
        const double dt = settings_.time_step;
        const double* v = p_.velocity.data()->data();
        const double* w = p_.angular_velocity.data()->data();
        const double* rad = p_.radius.data();
        const double* mass = p_.mass.data();
        const std::uint32_t* sp = p_.species.data();
        const particles::PairCoefficients* pairs = &species_.pair(0, 0);
        const std::size_t ns = species_.size();
        const int count = static_cast<int>(b.size);
        const particles::PairCoefficients uniform = pairs[0];  // a copy: the batch's stores cannot alias it
#pragma omp simd
        for (int c = 0; c < count; ++c) {
            const std::uint32_t i = b.i[c], j = b.j[c];
            const double dist = std::sqrt(b.dx[c] * b.dx[c] + b.dy[c] * b.dy[c] + b.dz[c] * b.dz[c]);
            const double ri = rad[i], rj = rad[j], rsum = ri + rj;
            const double mi = mass[i], mj = mass[j], msum = mi + mj;
            // 1 / dist, R* = ri rj / (ri + rj) and m* = mi mj / (mi + mj) from one division: the
            // divider is the kernel's narrowest unit.
            const double q = 1.0 / (dist * rsum * msum);
            const double inv = rsum * msum * q;
            const double nx = b.dx[c] * inv, ny = b.dy[c] * inv, nz = b.dz[c] * inv;
            const double overlap = rsum - dist;
            const double cri = ri - 0.5 * overlap, crj = rj - 0.5 * overlap;
            const double wix = w[3 * i], wiy = w[3 * i + 1], wiz = w[3 * i + 2];
            const double wjx = w[3 * j], wjy = w[3 * j + 1], wjz = w[3 * j + 2];
            const double ax = cri * wix + crj * wjx, ay = cri * wiy + crj * wjy, az = cri * wiz + crj * wjz;
            const particles::PairCoefficients& coeff = UniformPairs ? uniform : pairs[sp[i] * ns + sp[j]];
            ContactScalars cs{nx, ny, nz,
                              v[3 * i] - v[3 * j] - (ay * nz - az * ny),
                              v[3 * i + 1] - v[3 * j + 1] - (az * nx - ax * nz),
                              v[3 * i + 2] - v[3 * j + 2] - (ax * ny - ay * nx),
                              overlap, ri * rj * (dist * msum * q), mi * mj * (dist * rsum * q),
                              b.sx[c], b.sy[c], b.sz[c]};
            const RollingScalars rs = contact_law_and_rolling(b, c, cs, coeff, wix - wjx, wiy - wjy, wiz - wjz, dt);
            // Torque of the contact force about each centre: -c n x F.
            const double qx = ny * cs.fz - nz * cs.fy, qy = nz * cs.fx - nx * cs.fz, qz = nx * cs.fy - ny * cs.fx;
            b.fx[c] = cs.fx;
            b.fy[c] = cs.fy;
            b.fz[c] = cs.fz;
            b.tix[c] = rs.tx - cri * qx;
            b.tiy[c] = rs.ty - cri * qy;
            b.tiz[c] = rs.tz - cri * qz;
            b.tjx[c] = -rs.tx - crj * qx;
            b.tjy[c] = -rs.ty - crj * qy;
            b.tjz[c] = -rs.tz - crj * qz;
        }
    }

    /// Adds a batch's forces and stores its histories: to partners inside the thread's range
    /// directly, beyond it to the thread's spill buffer (`spill` stands for particle `end`).
    void accumulate_batch(const ContactBatch& b, std::size_t end, ParticleLoad* spill) {
        History* hist = list_.history.data();
        ParticleLoad* load = load_.data();
        for (std::size_t c = 0; c < b.size; ++c) {
            const std::uint32_t i = b.i[c], j = b.j[c];
            b.take(c, hist[b.k[c]]);
            const Double4 f{b.fx[c], b.fy[c], b.fz[c], 0.0};
            load[i].force += f;
            load[i].torque += Double4{b.tix[c], b.tiy[c], b.tiz[c], 0.0};
            ParticleLoad& lj = j < end ? load[j] : spill[j - end];
            lj.force -= f;
            lj.torque += Double4{b.tjx[c], b.tjy[c], b.tjz[c], 0.0};
        }
    }

    /// The contact histories of particle i with each wall (wall_history_ holds them particle by particle).
    History* wall_histories_of(std::size_t i) { return wall_history_.data() + i * walls_.size(); }

    /// Touching particle–wall contacts gathered for one batch (one per thread, reused), evaluated
    /// in a vectorized loop as the pairs are: scalar, the square roots of one wall contact after
    /// another made the walls cost several times a pair contact.
    struct WallBatch : HistoryColumns<64> {
        static constexpr std::size_t capacity = 64;
        std::uint32_t i[capacity], slot[capacity];  // slot: the contact's entry in wall_history_
        double nx[capacity], ny[capacity], nz[capacity], gap[capacity];
        double fx[capacity], fy[capacity], fz[capacity];
        double tx[capacity], ty[capacity], tz[capacity];
        std::size_t size = 0;
        std::array<double, 32> force_z{};  ///< vertical force of each wall on this thread's particles
    };

    /// Adds particle i's touching wall contacts to the batch (evaluating the batch first when it
    /// could not hold them all); the history of a wall it does not touch is reset. Without
    /// branches on touching or not, as the pair gather: for a particle near a wall it is a coin
    /// toss.
    void gather_wall_contacts(std::size_t i, WallBatch& b) {
        const std::size_t nplanes = walls_.planes.size(), nwalls = walls_.size();
        if (b.size + nwalls > WallBatch::capacity) flush_wall_batch(b);
        const Vec3 xi = p_.position[i];
        const double ri = p_.radius[i];
        History* wh = wall_histories_of(i);
        std::size_t count = b.size;
        // The walls within the skin at the last rebuild.
        for (std::uint32_t mask = wall_mask_[i]; mask != 0; mask &= mask - 1) {
            const auto w = static_cast<std::size_t>(std::countr_zero(mask));
            double gap;
            Vec3 normal;
            if (w < nplanes) {
                const auto& plane = walls_.planes[w];
                gap = plane.distance(xi);
                normal = plane.normal;
            } else {
                const auto& cyl = walls_.cylinders[w - nplanes];
                const double dx = xi.x() - cyl.centre_x, dy = xi.y() - cyl.centre_y;
                const double rho = std::sqrt(dx * dx + dy * dy);
                gap = cyl.radius - rho;
                const double inv = rho > 0.0 ? 1.0 / rho : 0.0;  // on the axis: any normal will do, it is far from the wall
                normal = Vec3(rho > 0.0 ? -dx * inv : 1.0, -dy * inv, 0.0);
            }
            const bool touching = gap < ri;
            b.i[count] = static_cast<std::uint32_t>(i);
            b.slot[count] = static_cast<std::uint32_t>(i * nwalls + w);
            b.nx[count] = normal.x();
            b.ny[count] = normal.y();
            b.nz[count] = normal.z();
            b.gap[count] = gap;
            b.put(count, wh[w], touching);  // a wall it left forgets its history
            count += touching;
        }
        b.size = count;
    }

    /// As flush_batch, for a wall batch.
    void flush_wall_batch(WallBatch& b) {
        if (species_.uniform_walls())
            evaluate_wall_batch_with<true>(b);
        else
            evaluate_wall_batch_with<false>(b);
        accumulate_wall_batch(b);
        b.size = 0;
    }
    /// The wall contacts of a batch: the pair kernel's law with R* = r and m* = m, the contact
    /// point at `gap` from the centre along -n (`UniformWalls` as `UniformPairs` for the pairs).
    template <bool UniformWalls>
    void evaluate_wall_batch_with(WallBatch& b) {
        const double dt = settings_.time_step;
        const double* v = p_.velocity.data()->data();
        const double* w = p_.angular_velocity.data()->data();
        const double* rad = p_.radius.data();
        const double* mass = p_.mass.data();
        const std::uint32_t* sp = p_.species.data();
        const particles::PairCoefficients* walls = &species_.wall(0);
        const particles::PairCoefficients uniform = walls[0];  // a copy: the batch's stores cannot alias it
        const int count = static_cast<int>(b.size);
#pragma omp simd
        for (int c = 0; c < count; ++c) {
            const std::uint32_t i = b.i[c];
            const double nx = b.nx[c], ny = b.ny[c], nz = b.nz[c], gap = b.gap[c];
            const double ri = rad[i];
            const double wx = w[3 * i], wy = w[3 * i + 1], wz = w[3 * i + 2];
            const particles::PairCoefficients& coeff = UniformWalls ? uniform : walls[sp[i]];
            // v_i - (gap w_i) x n: the velocity of the particle's surface at the contact.
            ContactScalars cs{nx, ny, nz,
                              v[3 * i] - gap * (wy * nz - wz * ny),
                              v[3 * i + 1] - gap * (wz * nx - wx * nz),
                              v[3 * i + 2] - gap * (wx * ny - wy * nx),
                              ri - gap, ri, mass[i],
                              b.sx[c], b.sy[c], b.sz[c]};
            const RollingScalars rs = contact_law_and_rolling(b, c, cs, coeff, wx, wy, wz, dt);  // R* = r
            b.fx[c] = cs.fx;
            b.fy[c] = cs.fy;
            b.fz[c] = cs.fz;
            // Torque: the rolling torque and -gap n x F.
            b.tx[c] = rs.tx - gap * (ny * cs.fz - nz * cs.fy);
            b.ty[c] = rs.ty - gap * (nz * cs.fx - nx * cs.fz);
            b.tz[c] = rs.tz - gap * (nx * cs.fy - ny * cs.fx);
        }
    }

    /// Adds a wall batch's forces to its particles (all in the thread's own range) and stores the
    /// histories.
    void accumulate_wall_batch(WallBatch& b) {
        ParticleLoad* load = load_.data();
        History* hist = wall_history_.data();
        const std::size_t nwalls = walls_.size();
        for (std::size_t c = 0; c < b.size; ++c) {
            ParticleLoad& l = load[b.i[c]];
            b.force_z[b.slot[c] % nwalls] += b.fz[c];
            l.force += Double4{b.fx[c], b.fy[c], b.fz[c], 0.0};
            l.torque += Double4{b.tx[c], b.ty[c], b.tz[c], 0.0};
            b.take(c, hist[b.slot[c]]);
        }
    }

    /// Forces and torques at the current positions, into the particle set.
    void compute_forces() {
        evaluate_loads();
        publish_loads();
    }

    /// Forces and torques at the current positions into the loads: gravity and the held fluid
    /// force (already in place when `base_forces_set`), then the contacts.
    void evaluate_loads(bool base_forces_set = false) {
        auto t0 = std::chrono::steady_clock::now();
        const Vec3 g = settings_.gravity;
        while (batches_.size() < static_cast<std::size_t>(threads_)) batches_.push_back(std::make_unique<ContactBatch>());
        while (wall_batches_.size() < static_cast<std::size_t>(threads_))
            wall_batches_.push_back(std::make_unique<WallBatch>());
#pragma omp parallel num_threads(threads_)
        {
#ifdef _OPENMP
            const int t = omp_get_thread_num();
#else
            const int t = 0;
#endif
            const std::size_t begin = range_begin_[t], end = range_begin_[t + 1];
            ParticleLoad* spill = spill_[t].data();
            std::fill(spill_[t].begin(), spill_[t].end(), ParticleLoad{});
            // A thread writes only its own range's forces and its own spill buffer until the
            // barrier below, so it starts without waiting for the others.
            if (!base_forces_set)
                for (std::size_t i = begin; i < end; ++i) set_base_force(i, g);
            ContactBatch& b = *batches_[t];
            WallBatch& wb = *wall_batches_[t];
            wb.force_z.fill(0.0);
            // Array pointers held in locals: the batch's stores could otherwise alias them, and
            // the compiler would reload them (and the history just written) for every pair.
            const double* pos = p_.position.data()->data();
            const double* rad = p_.radius.data();
            const std::uint32_t* offsets = list_.offsets.data();
            const std::uint32_t* partners = list_.partners.data();
            History* hist = list_.history.data();
            std::size_t count = 0;  // a local, not b.size: no store-to-load chain between pairs
            const std::uint32_t* wall_mask = wall_mask_.data();
            for (std::size_t i = begin; i < end; ++i) {
                // The wall histories of the few particles near a wall are scattered through a
                // large array: fetch them a few particles ahead.
                constexpr std::size_t wall_lookahead = 8;
                if (i + wall_lookahead < end && wall_mask[i + wall_lookahead])
                    GRAINFLOW_PREFETCH_FOR_WRITE(wall_histories_of(i + wall_lookahead));
                const double xi = pos[3 * i], yi = pos[3 * i + 1], zi = pos[3 * i + 2];
                const double ri = rad[i];
                // In chunks of a batch: a particle far larger than its neighbours can have more
                // candidates than a batch holds (one chunk for the beads of the study).
                for (std::uint32_t first = offsets[i], last_all = offsets[i + 1]; first < last_all;) {
                    const std::uint32_t last =
                        std::min<std::uint32_t>(last_all, first + static_cast<std::uint32_t>(ContactBatch::capacity));
                    if (count + (last - first) > ContactBatch::capacity) {
                        flush_batch(b, count, end, spill);
                        count = 0;
                    }
                    for (std::uint32_t k = first; k < last; ++k) {
                        // Branch-free: every candidate is written at the batch's end, and the end
                        // moves on only for a touching pair (touching or not is a coin toss for
                        // the branch predictor in a dense bed).
                        const std::uint32_t j = partners[k];
                        const double dx = xi - pos[3 * j], dy = yi - pos[3 * j + 1], dz = zi - pos[3 * j + 2];
                        const double rsum = ri + rad[j];
                        const double dist2 = dx * dx + dy * dy + dz * dz;
                        const bool touching = dist2 < rsum * rsum;
                        const std::size_t c = count;
                        b.i[c] = static_cast<std::uint32_t>(i);
                        b.j[c] = j;
                        b.k[c] = k;
                        b.dx[c] = dx;
                        b.dy[c] = dy;
                        b.dz[c] = dz;
                        b.put(c, hist[k], touching);  // a separated pair forgets its history
                        count += touching;
                    }
                    first = last;
                }
                if (wall_mask[i]) gather_wall_contacts(i, wb);
            }
            flush_batch(b, count, end, spill);
            flush_wall_batch(wb);
#pragma omp barrier
            // Each thread adds the spilled forces that land in its own range. A thread spills only
            // beyond its range, so the spills here come from the threads before it; they are added
            // in thread order, for every particle the order a serial sum would take.
            for (int s = 0; s < t; ++s) {
                const std::size_t base = range_begin_[s + 1];
                const std::size_t lo = std::max(base, begin), hi = std::min(base + spill_[s].size(), end);
                const ParticleLoad* from = spill_[s].data();
                for (std::size_t k = lo; k < hi; ++k) {
                    load_[k].force += from[k - base].force;
                    load_[k].torque += from[k - base].torque;
                }
            }
        }
        timings_.contact += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    }

    particles::ParticleSet p_;
    particles::SpeciesTable species_;
    geometry::Column column_;
    geometry::Walls walls_;
    DemSettings settings_;
    Law law_;
    Rolling rolling_;
    int threads_ = 1;
    double rayleigh_ = 0.0;
    double time_ = 0.0;
    std::uint64_t steps_ = 0;
    std::uint64_t rebuilds_ = 0;
    DemTimings timings_;

    CellGrid grid_;
    VerletList<History> list_;
    LargePageVector<History> wall_history_;
    std::vector<Vec3> reference_position_;
    std::vector<std::uint32_t> cell_of_, cell_start_, members_, fill_scratch_, order_scratch_;
    std::vector<std::size_t> range_begin_;
    LargePageVector<ParticleLoad> load_;  // the force and torque a run sums on (particles' while it runs)
    std::vector<std::vector<ParticleLoad>> spill_;  // per thread: loads on partners beyond its range
    std::vector<std::unique_ptr<ContactBatch>> batches_;
    std::vector<std::unique_ptr<WallBatch>> wall_batches_;
    std::vector<std::uint32_t> wall_mask_;
};

}  // namespace grainflow::dem
