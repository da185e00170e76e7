#pragma once
// The DEM solver: the orchestration of its parts. The integrator (integrator.hpp) kicks and
// drifts, the neighbour search (neighbor_search.hpp) bins, sorts and rebuilds the Verlet list,
// the contact batches (contact_batches.hpp) evaluate the contacts into the load accumulation
// (load_accumulation.hpp), and the diagnostics (diagnostics.hpp) read the state. DemSolver owns
// the state, the clock and the order of these steps.
#include <grainflow/concepts/contact_law.hpp>
#include <grainflow/concepts/rolling_resistance.hpp>
#include <grainflow/core/error.hpp>
#include <grainflow/core/execution.hpp>
#include <grainflow/dem/contact/hertz_mindlin.hpp>
#include <grainflow/dem/contact_batches.hpp>
#include <grainflow/dem/diagnostics.hpp>
#include <grainflow/dem/integrator.hpp>
#include <grainflow/dem/load_accumulation.hpp>
#include <grainflow/dem/neighbor_search.hpp>
#include <grainflow/dem/rolling/rolling.hpp>
#include <grainflow/dem/species.hpp>
#include <grainflow/dem/time_step.hpp>
#include <grainflow/geometry/column.hpp>
#include <grainflow/particles/material.hpp>
#include <grainflow/particles/particle_set.hpp>
#include <chrono>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <span>
#include <string>
#include <type_traits>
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
    /// The neighbour cells are sized for particles of at least this radius, m (0: the largest
    /// particle's). The MPI decomposition gives its ranks the bed's largest, so every rank's
    /// cells are those its particles were sorted by.
    double min_cell_radius = 0.0;
};

/// Wall-clock seconds spent in each part of the DEM step.
struct DemTimings {
    double neighbor = 0.0, contact = 0.0, integrate = 0.0;
    std::uint64_t rebuilds = 0;
};

/// The tests' access to the solver's internals (defined in tests/dem/dem_test_util.hpp).
struct DemTestAccess;

/// What a caller's per-particle arrays do when the DEM re-sorts its particles: f(old_of_new) puts
/// them in the new order (new index k holds old index old_of_new[k], particles::permute_rows).
template <class F>
concept ReorderFollower = std::invocable<F&, std::span<const std::uint32_t>>;

/// The follower of a caller that keeps no per-particle arrays.
struct NoFollower {
    void operator()(std::span<const std::uint32_t>) const {}
};

/// Soft-sphere DEM of spheres in a column: velocity Verlet for translation and rotation, contact
/// law and rolling resistance chosen at compile time, Verlet lists with a skin whose contact
/// history survives rebuilds and spatial re-sorting. A force on the particles from outside the
/// DEM (the fluid's) is held per particle by the solver (set_external_force, external_forces())
/// and added at every step.
///
/// Per-particle arrays of another owner (the coupling's drag) follow the re-sorts through the
/// follower given to run() and refresh(), which the DEM calls with each re-sort's order; the
/// count of re-sorts (reorder_count()) lets an owner see that one happened without it.
template <ContactLaw Law = HertzMindlin, RollingResistance Rolling = rolling::ConstantTorque>
class DemSolver {
public:
    using Contacts = ContactBatches<Law, Rolling>;
    using History = typename Contacts::History;
    using Coefficients = typename Contacts::Coefficients;
    /// The species table this model's coefficients are mixed in (dem::SpeciesTable<Law, Rolling>).
    using Species = typename Contacts::Species;
    static constexpr bool rolling_has_history = Contacts::rolling_has_history;

    DemSolver(particles::ParticleSet particles, Species species, geometry::Column column,
              DemSettings settings = {}, Law law = {}, Rolling rolling = {})
        : p_(std::move(particles)), species_(std::move(species)), column_(column), walls_(column.walls()),
          settings_(settings), contacts_(law, rolling) {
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
        if (!(settings_.min_cell_radius >= 0.0))
            grainflow::detail::fail("min_cell_radius is {} m; it must be 0 (the largest particle's) or a radius, m",
                                    settings_.min_cell_radius);
#ifdef _OPENMP
        threads_ = settings_.execution.thread_count();
#else
        threads_ = 1;
#endif
        search_ = NeighborSearch<History>(settings_.skin, settings_.sort_every, p_.size(), walls_.size());
        external_force_.assign(p_.size(), Vec3::Zero());
        derive_from_particles();
        rebuild();
        compute_forces();
    }

    // --- state -----------------------------------------------------------------------------
    particles::ParticleSet& particles() { return p_; }
    const particles::ParticleSet& particles() const { return p_; }
    const Species& species() const { return species_; }
    const geometry::Column& column() const { return column_; }
    const DemSettings& settings() const { return settings_; }
    double time() const { return time_; }
    std::uint64_t step_count() const { return steps_; }
    /// Vertical contact force [N] that wall w (column().walls() order: floor, lid, then the side
    /// walls) exerted on the particles at the last force evaluation; summed in thread order.
    double wall_force_z(std::size_t w) const { return contacts_.wall_force_z(w, threads_); }
    double time_step() const { return settings_.time_step; }
    double rayleigh_time_step() const { return rayleigh_; }
    int threads() const { return threads_; }
    const DemTimings& timings() const { return timings_; }
    void reset_timings() { timings_ = {}; }
    const NeighborSearch<History>& neighbor_search() const { return search_; }
    const VerletList<History>& neighbor_list() const { return search_.list(); }
    const LargePageVector<History>& wall_history() const { return search_.wall_history(); }

    /// The external force on particle i (the fluid's, in the coupling), held over the following
    /// steps until it is set again: every step's force starts from m g plus this one. Its change
    /// is added to the current force (particles().force) at once, so that the next run's first
    /// half-kick sees it, as if it had been held at the last force evaluation. Safe to call for
    /// distinct particles from several threads. The only way to change it: the force and the
    /// held force cannot disagree.
    void set_external_force(std::size_t i, const Vec3& f) {
        p_.force[i] += f - external_force_[i];
        external_force_[i] = f;
    }
    const Vec3& external_force(std::size_t i) const { return external_force_[i]; }
    /// The held external forces of all particles, in the particle set's order (zero until set).
    std::span<const Vec3> external_forces() const { return external_force_; }

    /// The spatial re-sorts of the particle arrays since this solver was built (a count, not
    /// restart state): an owner of per-particle arrays outside the DEM compares it with the count
    /// it saw last to know whether the particles were re-sorted without its follower.
    std::uint64_t reorder_count() const { return reorders_; }

    /// Restart state (core/state.hpp): the particles in their current (spatially sorted) order
    /// with their held external forces (as "particles/fluid_force", the name checkpoints have
    /// always given them), the clock, and the neighbour search's state (the Verlet list with its
    /// contact histories, the wall histories, the positions of the last list build, the build
    /// count). Restored, the solver continues bit for bit: the next rebuild happens at the same
    /// step and re-sorts the same way.
    template <class V>
    void visit_state(V&& v) {
        p_.for_each_field([&](const char* name, auto& field) { v(std::string("particles/") + name, field); });
        v("particles/fluid_force", external_force_);
        v("time", time_);
        v("steps", steps_);
        search_.visit_state(v);
    }
    /// After visit_state restored the state: checks that it fits together and re-derives what
    /// depends on it (time-step limit, neighbour cells, per-thread force buffers).
    void after_restore() {
        time_ = clock_time();  // a checkpoint of a summed clock gets t = n dt too
        const std::size_t n = p_.size();
        bool ok = n > 0 && search_.fits(n, walls_.size());
        p_.for_each_field([&](const char*, const auto& field) { ok = ok && field.size() == n; });
        ok = ok && external_force_.size() == n;
        for (std::size_t i = 0; ok && i < n; ++i) ok = p_.species[i] < species_.size();
        if (!ok)
            throw error("the restored DEM state is inconsistent (particle arrays, neighbour list and histories do "
                        "not fit together): the checkpoint is damaged or of another bed");
        derive_from_particles();
        prepare_loads();
    }

    /// Advances one velocity-Verlet step.
    template <ReorderFollower Follow = NoFollower>
    void step(Follow follow = {}) {
        run(1, follow);
    }

    /// Advances `steps` velocity-Verlet steps. Inside the run the closing half-kick of a step
    /// and the opening half-kick of the next use the same force and are one kick of dt in one
    /// pass over the particles (the result differs from `steps` single steps by rounding only).
    /// The run sums forces in its own padded loads: it reads the particle set's force and torque
    /// first (the caller may have changed them, as set_external_force does) and writes them back
    /// at the end. `follow` is called with the order of every re-sort in the run.
    template <ReorderFollower Follow = NoFollower>
    void run(std::uint64_t steps, Follow follow = {}) {
        run_with(steps, follow, [](const DriftOutcome&) { return false; });
    }

    /// run() with `after_drift(outcome)` called in every step after the drift with what the
    /// drift found (the largest move since the last list build, whether a particle was lost;
    /// with `check_particles` off the run does not stop for a lost one), before the list check
    /// and the force evaluation: it may change the particles' positions and velocities, as the
    /// MPI decomposition sets its ghosts to their owners'. When it returns true, the run ends
    /// after that step. Returns the steps taken.
    template <ReorderFollower Follow, class AfterDrift>
        requires std::is_invocable_r_v<bool, AfterDrift&, const DriftOutcome&>
    std::uint64_t run_with(std::uint64_t steps, Follow follow, AfterDrift after_drift) {
        if (steps == 0) return 0;
        loads_.fetch(p_.force, p_.torque, threads_);
        bool stop = kick_drift<false>(follow, after_drift);
        finish_step();
        std::uint64_t done = 1;
        for (; done < steps && !stop; ++done) {
            stop = kick_drift<true>(follow, after_drift);
            finish_step();
        }
        closing_kick();
        loads_.publish(p_.force, p_.torque, threads_);
        return done;
    }

    /// Recomputes forces and torques at the current state (after the caller changed velocities,
    /// external forces or positions), advancing the contact histories over a step as a step's
    /// force evaluation does. Rebuilds the list first when positions changed (which may re-sort
    /// the particles: `follow` is then called with the order).
    template <ReorderFollower Follow = NoFollower>
    void refresh(bool positions_changed = false, Follow follow = {}) {
        if (positions_changed) rebuild(follow);
        compute_forces();
    }

    /// Rebuilds the neighbour list at the current positions (re-sorting when a sort is due),
    /// carrying the contact histories over, without evaluating forces: the force and torque of
    /// the current state stay as they are. For an owner that put the particles and histories in
    /// place through visit_state (the MPI decomposition's redistribution).
    template <ReorderFollower Follow = NoFollower>
    void rebuild_list(Follow follow = {}) {
        rebuild(follow);
    }

    /// Forces and torques at the current positions and velocities with the contact histories as
    /// they are: nothing is advanced (the histories are read with a step of 0 and not written).
    void recompute_forces() {
        evaluate_loads<HistoryMode::hold>();
        publish_loads();
    }

    /// What is wrong with the first of particles 0 .. count-1 that is non-finite or wholly
    /// outside the column (empty when none is): the message a run stops with.
    std::string bad_particle(std::size_t count) const {
        for (std::size_t i = 0; i < count && i < p_.size(); ++i) {
            const Vec3& x = p_.position[i];
            if (!(x.allFinite() && p_.velocity[i].allFinite()))
                return fmt::format("particle {} became non-finite at step {} (t = {} s): position ({}, {}, {}), "
                                   "velocity ({}, {}, {}); reduce the time step or check the forces",
                                   p_.id[i], steps_, time_, x.x(), x.y(), x.z(), p_.velocity[i].x(), p_.velocity[i].y(),
                                   p_.velocity[i].z());
            if (!column_.contains(x, -p_.radius[i]))
                return fmt::format("particle {} left the column ({}) at step {} (t = {} s): position ({}, {}, {}); "
                                   "a particle passing a wall means the time step is too large or the walls too soft",
                                   p_.id[i], column_.describe(), steps_, time_, x.x(), x.y(), x.z());
        }
        return {};
    }

    // --- diagnostics (diagnostics.hpp) --------------------------------------------------------
    /// Number of particle–particle contacts (overlap > 0) of each particle, into
    /// particles().coordination_number; returns the mean.
    double update_coordination_numbers() { return dem::update_coordination_numbers(p_, search_.list()); }

    /// Calls f(i, j, result) for every touching particle pair with its normal force (history is
    /// not advanced); serial, for analysis.
    template <class F>
    void for_each_contact(F&& f) const {
        dem::for_each_contact(p_, species_, search_.list(), contacts_.law(), f);
    }

    /// Largest overlap relative to the smaller radius, over pairs and walls, with the particles
    /// it is between (ids; `wall` names the wall when the other side is one).
    OverlapReport worst_overlap() const {
        return dem::worst_overlap(p_, search_.list(), walls_, search_.wall_mask(), threads_);
    }
    double max_overlap_ratio() const { return worst_overlap().ratio; }

private:
    friend struct DemTestAccess;

    /// What the particles' sizes and materials fix: the Rayleigh limit (the step is checked
    /// against it) and the neighbour cells. Shared by the constructor and after_restore().
    void derive_from_particles() {
        rayleigh_ = INFINITY;
        for (std::size_t i = 0; i < p_.size(); ++i)
            rayleigh_ = std::min(rayleigh_, dem::rayleigh_time_step(species_.material(p_.species[i]), p_.radius[i]));
        check_time_step(settings_.time_step, rayleigh_);
        const geometry::Box3 box = column_.bounding_box();
        search_.set_cells(box.lo, box.hi, std::max(p_.max_radius(), settings_.min_cell_radius));
    }

    void report_bad_particle() const {
        const std::string problem = bad_particle(p_.size());
        if (!problem.empty()) throw run_error(problem);
    }

    /// Bins particles into cells, re-sorts them spatially when due, and rebuilds the Verlet list
    /// carrying the contact history over.
    template <ReorderFollower Follow>
    void rebuild(Follow& follow) {
        auto t0 = std::chrono::steady_clock::now();
        rebuild_in_order(search_.plan_rebuild(p_.position), follow);
        ++timings_.rebuilds;
        timings_.neighbor += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    }

    void rebuild() {
        NoFollower none;
        rebuild(none);
    }

    /// Puts the particles, their held external forces and their loads (mid-run they hold the
    /// base forces) in the order `old_of_new` (empty: as they are), and the caller's arrays
    /// through `follow`; then rebuilds the list and everything derived from it.
    template <ReorderFollower Follow>
    void rebuild_in_order(std::span<const std::uint32_t> old_of_new, Follow& follow) {
        if (!old_of_new.empty()) {
            p_.permute(old_of_new);
            particles::permute_rows(external_force_, old_of_new);
            loads_.permute(old_of_new);
            follow(old_of_new);
            ++reorders_;
        }
        search_.rebuild(p_.position, p_.radius, old_of_new, walls_, threads_);
        prepare_loads();
    }

    void rebuild_in_order(std::span<const std::uint32_t> old_of_new) {
        NoFollower none;
        rebuild_in_order(old_of_new, none);
    }

    void prepare_loads() { loads_.prepare(search_.list().offsets, search_.list().partners, threads_); }

    /// The particles' arrays as velocity Verlet sees them.
    VerletArrays verlet_arrays() {
        return {p_.position, p_.velocity, p_.angular_velocity, loads_.loads(), external_force_,
                search_.reference_positions(), p_.mass, p_.inverse_mass, p_.inverse_inertia, p_.radius};
    }

    /// The opening half-kick and the drift of a step, with the previous step's closing
    /// half-kick first when `ClosePrevious`; then the rebuild test on the largest move.
    template <bool ClosePrevious, class Follow, class AfterDrift>
    bool kick_drift(Follow& follow, AfterDrift& after_drift) {
        const auto t0 = std::chrono::steady_clock::now();
        const DriftOutcome d =
            dem::kick_drift<ClosePrevious>(verlet_arrays(), settings_.time_step, settings_.gravity, column_, threads_);
        if (d.lost && settings_.check_particles) report_bad_particle();
        timings_.integrate += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        const bool stop = after_drift(d);
        if (search_.rebuild_due(d.max_move2)) rebuild(follow);
        return stop;
    }

    /// The forces at the new positions; the step's clock advances.
    void finish_step() {
        evaluate_loads(/*base_forces_set=*/true);
        ++steps_;
        time_ = clock_time();
    }

    /// The closing half-kick of the last step of a run.
    void closing_kick() {
        const auto t0 = std::chrono::steady_clock::now();
        dem::closing_kick(verlet_arrays(), settings_.time_step, threads_);
        timings_.integrate += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    }

    /// Forces and torques at the current positions (the histories advanced), into the particle set.
    void compute_forces() {
        evaluate_loads();
        publish_loads();
    }
    void publish_loads() { loads_.publish(p_.force, p_.torque, threads_); }

    /// Forces and torques at the current positions into the loads: gravity and the held external
    /// force (already in place when `base_forces_set`), then the contacts, each thread those of
    /// its own range of particles, then the spills in thread order.
    template <HistoryMode Mode = HistoryMode::advance>
    void evaluate_loads(bool base_forces_set = false) {
        auto t0 = std::chrono::steady_clock::now();
        const Vec3 g = settings_.gravity;
        contacts_.reserve(threads_);
        const typename Contacts::Inputs in{p_, species_, walls_, search_, loads_.data(), settings_.time_step};
#pragma omp parallel num_threads(threads_)
        {
#ifdef _OPENMP
            const int t = omp_get_thread_num();
#else
            const int t = 0;
#endif
            const std::size_t begin = loads_.begin(t), end = loads_.end(t);
            ParticleLoad* spill = loads_.clear_spill(t);
            // A thread writes only its own range's loads and its own spill buffer until the
            // barrier below, so it starts without waiting for the others.
            if (!base_forces_set)
                for (std::size_t i = begin; i < end; ++i) start_load(loads_[i], p_.mass[i], g, external_force_[i]);
            contacts_.template evaluate<Mode>(t, begin, end, spill, in);
#pragma omp barrier
            loads_.add_spills(t);
        }
        timings_.contact += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    }

    particles::ParticleSet p_;
    std::vector<Vec3> external_force_;  // held per particle, in p_'s order (set_external_force)
    std::uint64_t reorders_ = 0;        // re-sorts of p_ since construction
    Species species_;
    geometry::Column column_;
    geometry::Walls walls_;
    DemSettings settings_;
    Contacts contacts_;
    int threads_ = 1;
    double rayleigh_ = 0.0;
    /// Simulated time from the step count (dem::step_time: n dt, not a sum of dt).
    double clock_time() const { return step_time(steps_, settings_.time_step); }
    double time_ = 0.0;
    std::uint64_t steps_ = 0;
    DemTimings timings_;
    NeighborSearch<History> search_;
    LoadAccumulation loads_;
};

}  // namespace grainflow::dem
