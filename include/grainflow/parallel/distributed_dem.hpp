#pragma once
// The DEM over MPI ranks: each rank owns the particles whose centres lie in its block of the
// decomposition (decomposition.hpp) and holds ghost copies of the particles of other blocks
// within reach of its own, and steps them with the library's DemSolver, unchanged.
//
// One step on every rank: the local solver kicks and drifts its owned and ghost particles; after
// the drift (DemSolver::run_with's hook) every ghost takes its owner's position, velocity and
// spin, so that a ghost stands where its owner stands at every force evaluation; the solver then
// evaluates the forces (a ghost's own, partial, force is never used). A contact between an owned particle and a ghost
// is evaluated on both ranks, each keeping the force on its own particle (the symmetric
// scheme: no force is sent back, and the pair's history is kept on both ranks).
//
// Once a particle anywhere has moved 0.45 of the skin since the last redistribution, the ranks
// redistribute: every owned particle goes to the owner of its block, carrying its state, its
// wall histories and the histories of its contacts (keyed by its partners' ids); the ghosts are
// sent afresh; each rank orders its owned particles, then its ghosts, by neighbour cell and id,
// and puts them with their histories into its solver, whose list searches the two cell-ordered
// runs (dem/neighbor_list.hpp). A rebalance (rebalance()) moves the cuts to the particles'
// counts and redistributes at once, between steps: the same bound holds, since it is counted
// from the last redistribution.
//
// Why the ghost layer is 2 r_max + 1.5 skin wide: ownership and the ghost set are fixed
// between redistributions, during which no particle moves more than 0.45 of the skin (plus the one
// step that reveals it). A pair in contact was then within r_i + r_j + skin (+ two steps' moves)
// at the redistribution, so the partner of an owned particle is always on its rank. The same
// bound makes the carried histories complete: a contact forms only between partners of the
// Verlet list built at the last redistribution, and every such partner is on the owner's rank.
#include <grainflow/core/error.hpp>
#include <grainflow/dem/dem_solver.hpp>
#include <grainflow/parallel/communicator.hpp>
#include <grainflow/parallel/decomposition.hpp>
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace grainflow::parallel {

/// One particle as it travels between ranks: its state and what the solver holds for it.
struct ParticleRecord {
    double x[3], v[3], w[3], f[3], t[3], held[3];
    double radius, mass, inverse_mass, inverse_inertia;
    std::uint64_t id;
    std::uint32_t species, coordination_number;
};
// record_of and append copy the particle set's fields one by one: a field added to
// ParticleSet must be added to the record and to both, or it would not migrate.
static_assert(particles::ParticleSet::field_count() == 12,
              "ParticleSet gained or lost a field: carry it in ParticleRecord, record_of and append");

/// The Verlet skin of a DEM over ranks whose settings give none: 0.4 of the bed's smallest radius.
inline double default_skin(const particles::ParticleSet& bed) { return 0.4 * bed.min_radius(); }
/// The thinnest block a decomposition of `bed` may have: the contact cut-off 2 r_max plus the
/// skin, so that a particle's contacts reach only the neighbouring blocks.
inline double min_block_thickness(const particles::ParticleSet& bed, double skin) {
    return 2.0 * bed.max_radius() + skin;
}

/// A contact history (tangential displacement and the rolling model's vector) as plain numbers.
struct HistoryRecord {
    double shear[3] = {0, 0, 0}, rolling[3] = {0, 0, 0};
};

/// The history of particle `owner`'s contact with particle `partner`, in `owner`'s orientation
/// (the normal pointing from the partner to the owner).
struct PairRecord {
    std::uint64_t owner, partner;
    HistoryRecord history;
};

/// Wall-clock seconds of this rank in each part of its steps.
struct DistributedTimings {
    double local_step = 0.0;      ///< the local solver's steps (owned particles and ghosts)
    double ghost_refresh = 0.0;   ///< packing, exchanging and writing the ghosts' state
    double reduction = 0.0;       ///< the per-step max (waiting for the slowest rank shows here)
    double redistribution = 0.0;  ///< migration, new ghosts and the local solver's re-install
};

/// The state a ghost takes from its owner after every drift.
struct GhostState {
    double x[3], v[3], w[3];
};

template <dem::ContactLaw Law = dem::HertzMindlin, dem::RollingResistance Rolling = dem::rolling::ConstantTorque>
class DistributedDem {
public:
    using Solver = dem::DemSolver<Law, Rolling>;
    using History = typename Solver::History;
    using Species = typename Solver::Species;

    /// The particles `all` (the same on every rank, e.g. read from a packing) distributed over
    /// the ranks of `comm` by `decomposition`. The Verlet skin is the whole bed's (settings.skin,
    /// or 0.4 of the smallest radius), the same on every rank. The local solvers keep their
    /// particles in the order the redistribution gives them (settings.sort_every is set to 0).
    DistributedDem(Communicator comm, BlockDecomposition decomposition, const particles::ParticleSet& all,
                   Species species, geometry::Column column, dem::DemSettings settings, Law law = {},
                   Rolling rolling = {})
        : comm_(comm), decomposition_(decomposition), species_(std::move(species)), column_(column),
          settings_(settings), law_(law), rolling_(rolling) {
        if (all.empty()) throw error("the DEM needs at least one particle");
        if (decomposition_.rank_count() != comm_.size())
            grainflow::detail::fail("the decomposition has {} blocks, but the run has {} ranks", decomposition_.rank_count(),
                                    comm_.size());
        if (settings_.skin <= 0.0) settings_.skin = default_skin(all);
        settings_.sort_every = 0;
        // The ranks check their owned particles together (a rank throwing alone would leave
        // the others waiting); the local solvers do not.
        check_particles_ = settings_.check_particles;
        settings_.check_particles = false;
        max_radius_ = all.max_radius();
        settings_.min_cell_radius = max_radius_;  // the local lists' cells are order_grid_'s
        ghost_reach_ = 2.0 * max_radius_ + 1.5 * settings_.skin;
        total_particles_ = all.size();
        const geometry::Box3 box = column_.bounding_box();
        order_grid_ = dem::CellGrid(box.lo, box.hi, 2.0 * max_radius_ + settings_.skin);
        walls_ = column_.walls().size();

        // Every rank picks its own particles from the whole set; the ghosts come from their
        // owners, as at every redistribution.
        std::vector<ParticleRecord> owned;
        for (std::size_t i = 0; i < all.size(); ++i)
            if (decomposition_.owner_of(all.position[i]) == comm_.rank()) owned.push_back(record_of(all, i, Vec3::Zero()));
        sort_by_cell(owned);
        owned_ = owned.size();
        const std::vector<ParticleRecord>& ghosts = exchange_ghosts(owned);
        if (owned_ > 0) {
            particles::ParticleSet local = particle_set(owned, ghosts);
            solver_.emplace(std::move(local), species_, column_, settings_, law_, rolling_);
        }
        check_count();
    }

    const Communicator& communicator() const { return comm_; }
    const BlockDecomposition& decomposition() const { return decomposition_; }
    const geometry::Column& column() const { return column_; }
    /// The settings of the local solvers (the skin as chosen for the whole bed).
    const dem::DemSettings& settings() const { return settings_; }
    double time_step() const { return settings_.time_step; }
    /// Simulated time since construction (or as restored), as a DemSolver counts it.
    double time() const { return dem::step_time(steps_, settings_.time_step); }
    /// Translational and rotational kinetic energy of the whole bed [J], the ranks' owned
    /// particles summed in rank order (collective).
    double kinetic_energy() const {
        return comm_.sum_ordered(solver_ ? solver_->particles().kinetic_energy(owned_) : 0.0);
    }
    /// The highest centre of any particle [m] (collective).
    double highest_centre() const {
        double top = -INFINITY;
        if (solver_)
            for (std::size_t i = 0; i < owned_; ++i) top = std::max(top, solver_->particles().position[i].z());
        return comm_.max(top);
    }
    /// This rank's particles: the first owned_count() of the local solver's (then its ghosts).
    std::size_t owned_count() const { return owned_; }
    std::size_t ghost_count() const { return solver_ ? solver_->particles().size() - owned_ : 0; }
    /// The ghosts the other ranks send this one, held or not: a rank that owns no particle has
    /// no local solver and drops them (the DEM needs them only for contacts with owned ones).
    std::size_t ghosts_sent_here() const { return ghost_recv_.size(); }
    std::size_t total_count() const { return total_particles_; }
    std::uint64_t step_count() const { return steps_; }
    std::uint64_t redistributions() const { return redistributions_; }
    double skin() const { return settings_.skin; }
    /// Contact histories that arrived for a partner not on the rank, since construction: the
    /// ghost reach makes this 0 (a test and a run's report check it).
    std::uint64_t stranded_histories() const { return stranded_histories_; }
    /// Particles this rank sent to another rank's block, since construction.
    std::uint64_t migrations() const { return migrations_; }
    double ghost_reach() const { return ghost_reach_; }
    /// The local solver (none on a rank that owns no particle).
    const Solver* local_solver() const { return solver_ ? &*solver_ : nullptr; }

    /// The rank's particles, its owned ones first, then its ghosts (none on a rank that owns none).
    const particles::ParticleSet& local_particles() const { return solver_ ? solver_->particles() : no_particles_; }
    /// Holds force f on owned particle i (local index < owned_count()) at every step, as
    /// DemSolver::set_external_force (a coupled model's fluid force); it migrates with the particle.
    void set_external_force(std::size_t i, const Vec3& f) {
        if (i >= owned_)
            grainflow::detail::fail("particle {} of this rank is not one it owns (it owns {}): only owned particles "
                                    "take external forces",
                                    i, owned_);
        solver_->set_external_force(i, f);
    }
    /// The ghosts take their owners' positions, velocities and spins now. A run refreshes them
    /// after each drift, before the owners' second half-kick: a coupled model, which maps the
    /// ghosts' velocities into the fluid, refreshes them once more before it does (collective).
    void refresh_ghost_state() { refresh_ghosts(); }
    /// values[i] of every ghost i (indexed as local_particles()) set to its owner's (collective):
    /// a per-particle quantity that only the owner can compute, such as the drag coefficient.
    void share_with_ghosts(std::span<double> values) {
        clear_rows(value_out_, static_cast<std::size_t>(comm_.size()));
        for (std::size_t q = 0; q < value_out_.size(); ++q)
            for (std::uint32_t i : ghost_send_[q]) value_out_[q].push_back(values[i]);
        comm_.all_to_all_known(value_out_, ghost_counts_, value_in_);
        if (solver_)  // a rank without one holds no ghosts (values is empty)
            for (std::size_t k = 0; k < value_in_.size(); ++k) values[ghost_recv_[k]] = value_in_[k];
    }

    /// The largest owned count over the mean: 1 for a balanced decomposition (collective: every
    /// rank calls it).
    double load_imbalance() const {
        const double most = comm_.max(static_cast<double>(owned_));
        return most * comm_.size() / static_cast<double>(total_particles_);
    }

    /// A redistribution is due once a particle has moved this fraction of the skin since the
    /// last (run_until_redistribution says why not half).
    static constexpr double redistribution_move = 0.45;

    /// Moves the cuts so that the ranks own about as many particles each again (as
    /// BlockDecomposition::balance at the start) when the load imbalance is above
    /// `max_imbalance`, and redistributes the particles with their histories to the new blocks.
    /// A bed that lifts or bubbles leaves the start's cuts behind (the study's water bed at 3 Umf
    /// on 2 ranks: 1.02 to 1.13 in its first 0.1 s). The decision reads the particles' counts only, so a run decides alike at every
    /// repetition. Returns whether the cuts moved (collective; between steps).
    bool rebalance(double max_imbalance) {
        if (!(max_imbalance >= 1.0))
            grainflow::detail::fail("a rebalance threshold of {} is out of range: give the load imbalance (largest "
                                    "owned count over the mean) at or above which the cuts move, 1 or more, e.g. 1.05",
                                    max_imbalance);
        if (comm_.size() == 1 || load_imbalance() <= max_imbalance) return false;
        BlockDecomposition next = decomposition_;
        const std::span<const Vec3> owned =
            solver_ ? std::span<const Vec3>(solver_->particles().position).first(owned_) : std::span<const Vec3>();
        for (int a = 0; a < 3; ++a) {
            if (decomposition_.ranks()[a] == 1) continue;
            std::vector<double> per_layer = decomposition_.particles_per_layer(a, owned);
            comm_.sum_ordered_in_place(per_layer);
            next.balance_layers(a, per_layer);
        }
        if (next.same_cuts(decomposition_)) return false;
        const auto t0 = std::chrono::steady_clock::now();
        decomposition_ = next;
        redistribute();
        timings_.redistribution += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        ++rebalances_;
        return true;
    }
    /// Times the cuts moved (rebalance), since construction.
    std::uint64_t rebalances() const { return rebalances_; }

    /// Advances `steps` steps: the local solver's runs, each until a redistribution is due.
    void run(std::uint64_t steps) {
        while (steps > 0) steps -= run_until_redistribution(steps);
    }
    void step() { run(1); }

    const DistributedTimings& timings() const { return timings_; }
    void reset_timings() { timings_ = {}; }

    /// Every particle of the bed on every rank, ordered by id, as a particle set (collective).
    particles::ParticleSet gather_everywhere() const {
        std::vector<ParticleRecord> all = gather();
        comm_.broadcast(all);
        particles::ParticleSet p;
        p.reserve(all.size());
        for (const ParticleRecord& r : all) append(p, r);
        return p;
    }

    /// Every rank's owned particles on rank 0, ordered by id (empty on the others).
    std::vector<ParticleRecord> gather() const {
        std::vector<ParticleRecord> mine;
        if (solver_) {
            const auto& p = solver_->particles();
            for (std::size_t i = 0; i < owned_; ++i) mine.push_back(record_of(p, i, solver_->external_force(i)));
        }
        std::vector<ParticleRecord> all = comm_.gather_to_root(mine);
        std::sort(all.begin(), all.end(), [](const ParticleRecord& a, const ParticleRecord& b) { return a.id < b.id; });
        return all;
    }

    /// The history of the contact of owned particle `id` with particle `partner` on this rank, in
    /// `id`'s orientation; nothing when `id` is not owned here or the pair is not in the list.
    std::optional<HistoryRecord> contact_history(std::uint64_t id, std::uint64_t partner) const {
        if (!solver_) return std::nullopt;
        const auto& p = solver_->particles();
        const auto& list = solver_->neighbor_list();
        for (std::size_t i = 0; i < p.size(); ++i) {
            for (std::uint32_t k = list.offsets[i]; k < list.offsets[i + 1]; ++k) {
                const std::size_t j = list.partners[k];
                if (p.id[i] == id && p.id[j] == partner && i < owned_) return to_record(list.history[k], false);
                if (p.id[j] == id && p.id[i] == partner && j < owned_) return to_record(list.history[k], true);
            }
        }
        return std::nullopt;
    }

    /// Restart state of this rank (written one file per rank, parallel/checkpoint.hpp): the rank
    /// count and rank, the step and the counters, the owned count, the refresh lists, and the
    /// local solver's own state (its particles in
    /// their order, with the ghosts, its list and histories). Restored on the same rank count,
    /// a run continues bit for bit: nothing is redistributed that the straight run did not.
    template <class V>
    void visit_state(V&& v) {
        std::int32_t ranks = comm_.size(), rank = comm_.rank();
        v("mpi/ranks", ranks);
        v("mpi/rank", rank);
        checkpoint_ranks_ = ranks;
        checkpoint_rank_ = rank;
        v("mpi/steps", steps_);
        v("mpi/redistributions", redistributions_);
        v("mpi/migrations", migrations_);
        v("mpi/stranded_histories", stranded_histories_);
        v("mpi/rebalances", rebalances_);
        decomposition_.visit_cuts(v);
        std::uint64_t owned = owned_;
        v("mpi/owned", owned);
        owned_ = static_cast<std::size_t>(owned);
        v("mpi/ghost_send", ghost_send_);
        v("mpi/ghost_recv", ghost_recv_);
        v("mpi/ghost_counts", ghost_counts_);
        std::uint8_t has_solver = solver_ ? 1 : 0;
        v("mpi/has_solver", has_solver);
        if (!has_solver) solver_.reset();
        if (has_solver && !solver_) {
            // A rank that owns particles at the checkpoint but not at the start: a solver of one
            // placeholder bead, whose state the visit below replaces.
            particles::ParticleSet one;
            one.add(Vec3(0.0, 0.0, 0.5 * column_.height()), max_radius_, 2500.0, 0);
            solver_.emplace(std::move(one), species_, column_, settings_, law_, rolling_);
        }
        if (solver_)
            solver_->visit_state([&](const auto& name, auto& field) { v(std::string("local/") + std::string(name), field); });
    }

    /// After visit_state restored the state: refuses a checkpoint of another rank count or rank,
    /// re-derives the local solver's state and checks the particle count (collective).
    void after_restore() {
        std::string problem;
        if (checkpoint_ranks_ != comm_.size() || checkpoint_rank_ != comm_.rank())
            problem = fmt::format("the checkpoint was written by rank {} of {} ranks and is read by rank {} of {}: "
                                  "restart it with mpirun -np {} (another rank count is not supported)",
                                  checkpoint_rank_, checkpoint_ranks_, comm_.rank(), comm_.size(), checkpoint_ranks_);
        else if (!decomposition_.cuts_fit())
            problem = "the restored cuts of the blocks do not fit the decomposition (its ranks, cells and thinnest "
                      "block): the checkpoint is damaged or of another decomposition";
        else if (ghost_send_.size() != static_cast<std::size_t>(comm_.size()) ||
                 ghost_counts_.size() != static_cast<std::size_t>(comm_.size()) ||
                 (solver_ && solver_->particles().size() < owned_ + ghost_recv_.size()))
            problem = "the restored MPI state is inconsistent (refresh lists and particles do not fit together): the "
                      "checkpoint is damaged or of another bed";
        on_every_rank(comm_, "restoring the checkpoint", [&] {
            if (!problem.empty()) throw error(problem);
            if (solver_) solver_->after_restore();
        });
        check_count();
    }

private:
    /// Steps until `steps` are taken or a redistribution is due (it is then done after that
    /// step); returns the steps taken. In every step, after the drift: the ghosts take their
    /// owners' positions, velocities and spins, and one reduction says whether a particle left
    /// the column or became non-finite on any rank (every rank then throws) and whether a
    /// redistribution is due.
    std::uint64_t run_until_redistribution(std::uint64_t steps) {
        using clock = std::chrono::steady_clock;
        auto seconds = [](clock::time_point a, clock::time_point b) { return std::chrono::duration<double>(b - a).count(); };
        bool due = false, failed = false;
        std::string failure;
        double in_hook = 0.0;
        auto after_drift = [&](const dem::DriftOutcome& drift) -> bool {
            const auto t0 = clock::now();
            ++steps_;
            refresh_ghosts();
            const auto t1 = clock::now();
            // The drift's largest move is since the last list build, which (but for a build in
            // the step that ends a run) is the last redistribution; it includes the ghosts'
            // drifts, close to their owners' moves: a redistribution is due once it is
            // redistribution_move of the skin on any rank. A little below the local solver's
            // own check (half the skin), so that the due step's forces are evaluated on the
            // redistribution's list, which is then built once, at the redistribution, in
            // cell-ordered runs; at half, the rank holding the fastest particle rebuilt its
            // list in that step too, out of cell order (34 ms against 12-24 at 24,800 beads).
            if (failure.empty() && drift.lost) failure = lost_particle();
            const double worst = comm_.max(failure.empty() ? drift.max_move2 : INFINITY);
            const auto t2 = clock::now();
            timings_.ghost_refresh += seconds(t0, t1);
            timings_.reduction += seconds(t1, t2);
            in_hook += seconds(t0, t2);
            failed = worst == INFINITY;
            due = !failed && worst > redistribution_move * redistribution_move * settings_.skin * settings_.skin;
            return failed || due;
        };
        const auto start = clock::now();
        std::uint64_t done = 0;
        if (solver_) {
            done = solver_->run_with(steps, dem::NoFollower{}, after_drift);
        } else {
            while (done < steps)
                if (++done, after_drift(dem::DriftOutcome{})) break;
        }
        timings_.local_step += seconds(start, clock::now()) - in_hook;
        if (failed)
            throw run_error(failure.empty() ? fmt::format("another rank stopped at step {}", steps_)
                                            : fmt::format("rank {}: {}", comm_.rank(), failure));
        if (due) {
            const auto t0 = clock::now();
            redistribute();
            timings_.redistribution += seconds(t0, clock::now());
        }
        return done;
    }

    /// What is wrong with the first owned particle that is non-finite or wholly outside the
    /// column (empty when none is), as DemSolver says it.
    std::string lost_particle() const {
        return solver_ && check_particles_ ? solver_->bad_particle(owned_) : std::string{};
    }

    static ParticleRecord record_of(const particles::ParticleSet& p, std::size_t i, const Vec3& held) {
        ParticleRecord r{};
        for (int a = 0; a < 3; ++a) {
            r.x[a] = p.position[i][a];
            r.v[a] = p.velocity[i][a];
            r.w[a] = p.angular_velocity[i][a];
            r.f[a] = p.force[i][a];
            r.t[a] = p.torque[i][a];
            r.held[a] = held[a];
        }
        r.radius = p.radius[i];
        r.mass = p.mass[i];
        r.inverse_mass = p.inverse_mass[i];
        r.inverse_inertia = p.inverse_inertia[i];
        r.id = p.id[i];
        r.species = p.species[i];
        r.coordination_number = p.coordination_number[i];
        return r;
    }

    /// The record's particle appended to p (record_of's inverse).
    static void append(particles::ParticleSet& p, const ParticleRecord& r) {
        p.position.emplace_back(r.x[0], r.x[1], r.x[2]);
        p.velocity.emplace_back(r.v[0], r.v[1], r.v[2]);
        p.angular_velocity.emplace_back(r.w[0], r.w[1], r.w[2]);
        p.force.emplace_back(r.f[0], r.f[1], r.f[2]);
        p.torque.emplace_back(r.t[0], r.t[1], r.t[2]);
        p.radius.push_back(r.radius);
        p.mass.push_back(r.mass);
        p.inverse_mass.push_back(r.inverse_mass);
        p.inverse_inertia.push_back(r.inverse_inertia);
        p.species.push_back(r.species);
        p.id.push_back(r.id);
        p.coordination_number.push_back(r.coordination_number);
    }

    static HistoryRecord to_record(const History& h, bool flip) {
        History c = h;
        if (flip) c.flip();
        HistoryRecord r;
        dem::RollingScalars rs{};
        c.rolling.load(rs);
        for (int a = 0; a < 3; ++a) r.shear[a] = c.shear[a];
        r.rolling[0] = rs.hx;
        r.rolling[1] = rs.hy;
        r.rolling[2] = rs.hz;
        return r;
    }
    static History from_record(const HistoryRecord& r, bool flip) {
        History h;
        h.shear = Vec3(r.shear[0], r.shear[1], r.shear[2]);
        dem::RollingScalars rs{};
        rs.hx = r.rolling[0];
        rs.hy = r.rolling[1];
        rs.hz = r.rolling[2];
        h.rolling.store(rs);
        if (flip) h.flip();
        return h;
    }
    static bool is_zero(const HistoryRecord& r) {
        for (int a = 0; a < 3; ++a)
            if (r.shear[a] != 0.0 || r.rolling[a] != 0.0) return false;
        return true;
    }

    /// Orders records by neighbour cell, then id (an order every rank count agrees on); returns
    /// the order (old index of each new position).
    std::vector<std::uint32_t> sort_by_cell(std::vector<ParticleRecord>& recs) {
        auto& key = sort_key_;
        key.resize(recs.size());
        for (std::size_t k = 0; k < recs.size(); ++k) {
            const std::uint64_t cell = order_grid_.cell_of(Vec3(recs[k].x[0], recs[k].x[1], recs[k].x[2]));
            key[k] = {cell, static_cast<std::uint32_t>(k)};
        }
        std::sort(key.begin(), key.end(), [&](const auto& a, const auto& b) {
            return a.first != b.first ? a.first < b.first : recs[a.second].id < recs[b.second].id;
        });
        std::vector<std::uint32_t> order(recs.size());
        sorted_.resize(recs.size());
        for (std::size_t k = 0; k < recs.size(); ++k) {
            order[k] = key[k].second;
            sorted_[k] = recs[key[k].second];
        }
        recs.swap(sorted_);
        return order;
    }

    /// Which owned particle goes to which rank as a ghost: every rank whose block lies within the
    /// ghost reach of its centre.
    void plan_ghosts(const std::vector<ParticleRecord>& owned, std::vector<std::vector<ParticleRecord>>& send,
                     std::vector<std::vector<std::uint32_t>>& local_index) const {
        for (std::size_t i = 0; i < owned.size(); ++i) {
            const Vec3 x(owned[i].x[0], owned[i].x[1], owned[i].x[2]);
            for (int q = 0; q < comm_.size(); ++q) {
                if (q == comm_.rank() || decomposition_.distance_to_block(x, q) >= ghost_reach_) continue;
                send[static_cast<std::size_t>(q)].push_back(owned[i]);
                local_index[static_cast<std::size_t>(q)].push_back(static_cast<std::uint32_t>(i));
            }
        }
    }

    /// Sends the ghost copies of the `owned` particles (in their final order, owned_ of them) and
    /// returns this rank's ghosts, ordered by cell and id; sets the refresh lists: what this rank
    /// sends each rank after a step (its owned particles' local indices), and where each
    /// received ghost goes (owned_ + its place after the sort).
    std::vector<ParticleRecord>& exchange_ghosts(const std::vector<ParticleRecord>& owned) {
        const std::size_t ranks = static_cast<std::size_t>(comm_.size());
        clear_rows(ghost_out_, ranks);
        clear_rows(ghost_send_, ranks);
        plan_ghosts(owned, ghost_out_, ghost_send_);
        comm_.all_to_all(ghost_out_, ghosts_, &ghost_counts_);
        const std::vector<std::uint32_t> order = sort_by_cell(ghosts_);
        ghost_recv_.assign(order.size(), 0);
        for (std::size_t k = 0; k < order.size(); ++k)
            ghost_recv_[order[k]] = static_cast<std::uint32_t>(owned_ + k);
        return ghosts_;
    }
    /// `rows` empty rows, keeping each row's memory.
    template <class T>
    static void clear_rows(std::vector<std::vector<T>>& v, std::size_t rows) {
        v.resize(rows);
        for (auto& row : v) row.clear();
    }

    particles::ParticleSet particle_set(const std::vector<ParticleRecord>& owned,
                                        const std::vector<ParticleRecord>& ghosts) {
        particles::ParticleSet p;
        p.reserve(owned.size() + ghosts.size());
        held_.clear();
        auto put = [&](const ParticleRecord& r) {
            append(p, r);
            held_.emplace_back(r.held[0], r.held[1], r.held[2]);
        };
        for (const auto& r : owned) put(r);
        for (const auto& r : ghosts) put(r);
        return p;
    }

    /// Overwrites every ghost's state with its owner's.
    void refresh_ghosts() {
        clear_rows(refresh_out_, static_cast<std::size_t>(comm_.size()));
        for (std::size_t q = 0; q < refresh_out_.size(); ++q)
            for (std::uint32_t i : ghost_send_[q]) refresh_out_[q].push_back(ghost_state(i));
        comm_.all_to_all_known(refresh_out_, ghost_counts_, refresh_in_);
        const std::vector<GhostState>& got = refresh_in_;
        if (!solver_) return;
        auto& p = solver_->particles();
        for (std::size_t k = 0; k < got.size(); ++k) {
            const std::size_t i = ghost_recv_[k];
            const GhostState& s = got[k];
            p.position[i] = Vec3(s.x[0], s.x[1], s.x[2]);
            p.velocity[i] = Vec3(s.v[0], s.v[1], s.v[2]);
            p.angular_velocity[i] = Vec3(s.w[0], s.w[1], s.w[2]);
        }
    }
    GhostState ghost_state(std::size_t i) const {
        const auto& p = solver_->particles();
        GhostState s{};
        for (int a = 0; a < 3; ++a) {
            s.x[a] = p.position[i][a];
            s.v[a] = p.velocity[i][a];
            s.w[a] = p.angular_velocity[i][a];
        }
        return s;
    }

    void check_count() {
        const std::uint64_t n = comm_.sum_ordered(static_cast<std::uint64_t>(owned_));
        if (n != total_particles_)
            throw run_error(fmt::format("the ranks own {} particles after step {}, not the {} of the bed: a particle "
                                        "was lost or doubled in migration",
                                        n, steps_, total_particles_));
    }

    /// Migration and new ghosts (see the head of this file).
    void redistribute() {
        const std::size_t ranks = static_cast<std::size_t>(comm_.size()), me = static_cast<std::size_t>(comm_.rank());
        // The particles staying on this rank are this rank's rows of the send lists (not sent).
        auto& move = move_out_;
        auto& move_walls = move_walls_out_;
        auto& move_pairs = move_pairs_out_;
        clear_rows(move, ranks);
        clear_rows(move_walls, ranks);
        clear_rows(move_pairs, ranks);
        if (solver_) {
            const auto& p = solver_->particles();
            const auto& list = solver_->neighbor_list();
            const auto& wall_history = solver_->wall_history();
            std::vector<int>& dest = destination_;
            dest.resize(owned_);
            for (std::size_t i = 0; i < owned_; ++i) {
                dest[i] = decomposition_.owner_of(p.position[i]);
                migrations_ += dest[i] != comm_.rank();
                const auto q = static_cast<std::size_t>(dest[i]);
                move[q].push_back(record_of(p, i, solver_->external_force(i)));
                for (std::size_t w = 0; w < walls_; ++w) move_walls[q].push_back(to_record(wall_history[i * walls_ + w], false));
            }
            // Each owned particle's contact histories go with it, in its orientation.
            for (std::size_t i = 0; i < p.size(); ++i) {
                for (std::uint32_t k = list.offsets[i]; k < list.offsets[i + 1]; ++k) {
                    const std::size_t j = list.partners[k];
                    if (i < owned_) {
                        const HistoryRecord h = to_record(list.history[k], false);
                        if (!is_zero(h)) move_pairs[static_cast<std::size_t>(dest[i])].push_back({p.id[i], p.id[j], h});
                    }
                    if (j < owned_) {
                        const HistoryRecord h = to_record(list.history[k], true);
                        if (!is_zero(h)) move_pairs[static_cast<std::size_t>(dest[j])].push_back({p.id[j], p.id[i], h});
                    }
                }
            }
        }
        // Those staying first, then the arrivals in the senders' rank order.
        std::vector<ParticleRecord>& owned = move[me];
        std::vector<HistoryRecord>& walls_in = move_walls[me];
        std::vector<PairRecord>& pairs_in = move_pairs[me];
        comm_.all_to_all(move, arrived_);
        owned.insert(owned.end(), arrived_.begin(), arrived_.end());
        comm_.all_to_all(move_walls, arrived_walls_);
        walls_in.insert(walls_in.end(), arrived_walls_.begin(), arrived_walls_.end());
        comm_.all_to_all(move_pairs, arrived_pairs_);
        pairs_in.insert(pairs_in.end(), arrived_pairs_.begin(), arrived_pairs_.end());
        const std::vector<std::uint32_t> owned_order = sort_by_cell(owned);

        owned_ = owned.size();
        const std::vector<ParticleRecord>& ghosts = exchange_ghosts(owned);
        ++redistributions_;
        if (owned_ == 0)
            solver_.reset();
        else
            install(owned, ghosts, owned_order, walls_in, pairs_in);
        check_count();
    }

    /// Puts the redistributed particles and their histories into the local solver (building one
    /// on a rank that owned none) and rebuilds its list, carrying the histories over.
    void install(const std::vector<ParticleRecord>& owned, const std::vector<ParticleRecord>& ghosts,
                 const std::vector<std::uint32_t>& owned_order, const std::vector<HistoryRecord>& walls_in,
                 const std::vector<PairRecord>& pairs_in) {
        particles::ParticleSet p = particle_set(owned, ghosts);
        const std::size_t n = p.size();
        // id -> local index, for the pair records.
        std::vector<std::pair<std::uint64_t, std::uint32_t>> index(n);
        for (std::size_t i = 0; i < n; ++i) index[i] = {p.id[i], static_cast<std::uint32_t>(i)};
        std::sort(index.begin(), index.end());
        auto local_of = [&](std::uint64_t id) -> std::int64_t {
            const auto it = std::lower_bound(index.begin(), index.end(), std::pair<std::uint64_t, std::uint32_t>{id, 0});
            return it != index.end() && it->first == id ? static_cast<std::int64_t>(it->second) : -1;
        };
        // The histories as a list of their own in the new order: row a, partner b > a. A pair of
        // two owned particles takes the record of the row's particle; a pair with a ghost the
        // owned particle's.
        struct Entry {
            std::uint32_t row, partner;
            History h;
        };
        std::vector<Entry> entries;
        for (const PairRecord& r : pairs_in) {
            const std::int64_t a = local_of(r.owner), b = local_of(r.partner);
            if (a < 0) throw run_error("a contact history arrived without its particle");
            if (b < 0) {
                ++stranded_histories_;  // the bound in this file's head says this cannot happen
                continue;
            }
            if (a < b)
                entries.push_back({static_cast<std::uint32_t>(a), static_cast<std::uint32_t>(b), from_record(r.history, false)});
            else if (static_cast<std::size_t>(b) >= owned_)
                entries.push_back({static_cast<std::uint32_t>(b), static_cast<std::uint32_t>(a), from_record(r.history, true)});
        }
        std::sort(entries.begin(), entries.end(),
                  [](const Entry& x, const Entry& y) { return x.row != y.row ? x.row < y.row : x.partner < y.partner; });
        std::vector<std::uint32_t> offsets(n + 1, 0);
        for (const Entry& e : entries) ++offsets[e.row + 1];
        for (std::size_t i = 0; i < n; ++i) offsets[i + 1] += offsets[i];
        LargePageVector<std::uint32_t> partners(entries.size());
        LargePageVector<History> history(entries.size());
        for (std::size_t k = 0; k < entries.size(); ++k) {
            partners[k] = entries[k].partner;
            history[k] = entries[k].h;
        }
        LargePageVector<History> wall_history(n * walls_);
        for (std::size_t k = 0; k < owned_order.size(); ++k)
            for (std::size_t w = 0; w < walls_; ++w)
                wall_history[k * walls_ + w] = from_record(walls_in[owned_order[k] * walls_ + w], false);
        std::vector<Vec3> held = held_;
        std::vector<Vec3> positions = p.position;

        if (!solver_) solver_.emplace(p, species_, column_, settings_, law_, rolling_);
        solver_->visit_state([&](const std::string& name, auto& field) {
            using F = std::decay_t<decltype(field)>;
            if (name == "particles/fluid_force") {
                if constexpr (std::is_same_v<F, std::vector<Vec3>>) field = held;
            } else if (name.rfind("particles/", 0) == 0) {
                p.for_each_field([&](const char* own, auto& src) {
                    if constexpr (std::is_same_v<std::decay_t<decltype(src)>, F>)
                        if (name.compare(10, std::string::npos, own) == 0) field = src;
                });
            } else if (name == "steps") {
                if constexpr (std::is_same_v<F, std::uint64_t>) field = steps_;
            } else if (name == "list/offsets") {
                if constexpr (std::is_same_v<F, std::vector<std::uint32_t>>) field = offsets;
            } else if (name == "list/partners") {
                if constexpr (std::is_same_v<F, LargePageVector<std::uint32_t>>) field = partners;
            } else if (name == "list/history") {
                if constexpr (std::is_same_v<F, LargePageVector<History>>) field = history;
            } else if (name == "wall_history") {
                if constexpr (std::is_same_v<F, LargePageVector<History>>) field = wall_history;
            } else if (name == "reference_position") {
                if constexpr (std::is_same_v<F, std::vector<Vec3>>) field = positions;
            } else if (name == "wall_mask") {
                if constexpr (std::is_same_v<F, std::vector<std::uint32_t>>) field.assign(n, 0u);
            }
        });
        solver_->after_restore();
        solver_->rebuild_list();
    }

    Communicator comm_;
    BlockDecomposition decomposition_;
    Species species_;
    geometry::Column column_;
    dem::DemSettings settings_;
    Law law_;
    Rolling rolling_;
    std::optional<Solver> solver_;
    std::size_t owned_ = 0, walls_ = 0;
    std::uint64_t total_particles_ = 0, steps_ = 0, redistributions_ = 0, stranded_histories_ = 0,
                  migrations_ = 0, rebalances_ = 0;
    double max_radius_ = 0.0, ghost_reach_ = 0.0;
    dem::CellGrid order_grid_;
    std::vector<Vec3> held_;
    std::vector<std::vector<std::uint32_t>> ghost_send_;
    std::vector<std::uint32_t> ghost_recv_;
    std::vector<int> ghost_counts_;  // ghosts from each rank since the last redistribution
    // Exchange buffers, kept between steps and redistributions (their memory is reused).
    std::vector<std::vector<ParticleRecord>> ghost_out_, move_out_;
    std::vector<std::vector<HistoryRecord>> move_walls_out_;
    std::vector<std::vector<PairRecord>> move_pairs_out_;
    std::vector<std::vector<GhostState>> refresh_out_;
    std::vector<GhostState> refresh_in_;
    std::vector<std::vector<double>> value_out_;
    std::vector<double> value_in_;
    particles::ParticleSet no_particles_;
    std::vector<ParticleRecord> ghosts_, arrived_;
    std::vector<HistoryRecord> arrived_walls_;
    std::vector<PairRecord> arrived_pairs_;
    std::vector<int> destination_;
    std::vector<std::pair<std::uint64_t, std::uint32_t>> sort_key_;
    std::vector<ParticleRecord> sorted_;
    std::int32_t checkpoint_ranks_ = 0, checkpoint_rank_ = 0;  // as a restored checkpoint says
    DistributedTimings timings_;
    bool check_particles_ = true;
};

}  // namespace grainflow::parallel
