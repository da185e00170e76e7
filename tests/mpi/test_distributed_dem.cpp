// The DEM over MPI ranks against the same bed on one rank (each rank also steps the whole bed
// alone, as the reference): positions, velocities and angular velocities after many steps with
// migrations, the particle count and mass through them, and contacts that lie across a rank
// boundary or slide across one, with their tangential histories. Run with 1, 2 and 3 ranks.
#include "../dem/dem_test_util.hpp"
#define CATCH_CONFIG_EXTERNAL_INTERFACES
#include <catch2/catch.hpp>
#include <grainflow/core/random.hpp>
#include <grainflow/parallel/checkpoint.hpp>
#include <grainflow/parallel/distributed_dem.hpp>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <algorithm>
#include <cmath>

using namespace grainflow;
using grainflow::testing::glass_species;
using grainflow::testing::settings;

namespace {
/// MPI around the test run, on the suite's shared Catch2 main (one main compiled for every test
/// program): every rank runs every test case in the same order, so the collective calls inside
/// them match, and a test's checks use values every rank holds (broadcast from rank 0 where
/// rank 0 computed them), so all ranks pass or fail together.
struct MpiAroundTheRun : Catch::TestEventListenerBase {
    using TestEventListenerBase::TestEventListenerBase;
    void testRunStarting(Catch::TestRunInfo const&) override {
        int provided = 0;
        MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
    }
    void testRunEnded(Catch::TestRunStats const&) override { MPI_Finalize(); }
};
CATCH_REGISTER_LISTENER(MpiAroundTheRun)

/// MPI_COMM_WORLD (made on first use, inside the run).
const parallel::Communicator& world_communicator() {
    static const parallel::Communicator c;
    return c;
}
#define world world_communicator()

/// A value rank 0 computed, on every rank (so that every rank's checks agree).
double from_root(double v) {
    MPI_Bcast(&v, 1, MPI_DOUBLE, 0, world.handle());
    return v;
}

/// The largest difference between the distributed run's particles (gathered, by id) and the
/// reference's, relative to the reference's scale: the box for positions, the largest speed for
/// velocities and spins.
struct Deviation {
    double position = 0, velocity = 0, angular_velocity = 0;
    std::size_t count = 0;
    double mass = 0;
};
template <class Dist, class Ref>
Deviation deviation(const Dist& dist, const Ref& ref, double length) {
    const auto got = dist.gather();
    Deviation d;
    if (world.rank() == 0) {
        const auto& p = ref.particles();
        std::vector<std::size_t> by_id(p.size());
        for (std::size_t i = 0; i < p.size(); ++i) by_id[p.id[i]] = i;
        double vmax = 0, wmax = 0;
        for (std::size_t i = 0; i < p.size(); ++i) {
            vmax = std::max(vmax, p.velocity[i].norm());
            wmax = std::max(wmax, p.angular_velocity[i].norm());
        }
        d.count = got.size();
        for (const auto& r : got) {
            const std::size_t i = by_id.at(r.id);
            d.mass += r.mass;
            d.position = std::max(d.position, (Vec3(r.x[0], r.x[1], r.x[2]) - p.position[i]).norm() / length);
            d.velocity = std::max(d.velocity, (Vec3(r.v[0], r.v[1], r.v[2]) - p.velocity[i]).norm() / vmax);
            d.angular_velocity =
                std::max(d.angular_velocity, (Vec3(r.w[0], r.w[1], r.w[2]) - p.angular_velocity[i]).norm() / wmax);
        }
    }
    d.position = from_root(d.position);
    d.velocity = from_root(d.velocity);
    d.angular_velocity = from_root(d.angular_velocity);
    d.count = static_cast<std::size_t>(from_root(static_cast<double>(d.count)));
    d.mass = from_root(d.mass);
    return d;
}

/// Loose spheres of two sizes over a column's lower part, moving at random: they fall, collide and
/// settle, and cross the slab cuts on the way.
particles::ParticleSet loose_bed(const geometry::Column& column, int n, std::uint64_t seed) {
    particles::ParticleSet p;
    Random rng(seed);
    const auto box = column.bounding_box();
    const double r_small = 1.0e-3, r_large = 1.4e-3, spacing = 3.2e-3;
    const int nx = static_cast<int>((box.hi.x() - box.lo.x()) / spacing), ny = static_cast<int>((box.hi.y() - box.lo.y()) / spacing);
    for (int k = 0; static_cast<int>(p.size()) < n; ++k)
        for (int j = 0; j < ny && static_cast<int>(p.size()) < n; ++j)
            for (int i = 0; i < nx && static_cast<int>(p.size()) < n; ++i) {
                const Vec3 x(box.lo.x() + spacing * (i + 0.5) + rng.uniform(-2e-4, 2e-4),
                             box.lo.y() + spacing * (j + 0.5) + rng.uniform(-2e-4, 2e-4), spacing * (k + 0.5));
                if (!column.contains(x, r_large + 1e-5)) continue;
                const double r = (i + j + k) % 2 ? r_small : r_large;
                p.add(x, r, 2500.0, 0, {rng.uniform(-0.4, 0.4), rng.uniform(-0.4, 0.4), rng.uniform(-0.6, 0.2)},
                      {rng.uniform(-50, 50), rng.uniform(-50, 50), rng.uniform(-50, 50)});
            }
    return p;
}

parallel::BlockDecomposition slabs_for(const geometry::Column& column, parallel::RankGrid ranks, std::array<int, 3> cells,
                                       double min_thickness) {
    const auto box = column.bounding_box();
    return {ranks, cells, box.lo, box.hi, world.size(), min_thickness};
}

/// The history of the contact of particle `id` with `partner` in the one-rank solver, in `id`'s
/// orientation (zero when the pair is not listed).
template <class Dem>
Vec3 reference_shear(const Dem& dem, std::uint64_t id, std::uint64_t partner) {
    const auto& p = dem.particles();
    const auto& list = dem.neighbor_list();
    for (std::size_t i = 0; i < p.size(); ++i)
        for (std::uint32_t k = list.offsets[i]; k < list.offsets[i + 1]; ++k) {
            const std::size_t j = list.partners[k];
            if (p.id[i] == id && p.id[j] == partner) return list.history[k].shear;
            if (p.id[j] == id && p.id[i] == partner) return -list.history[k].shear;
        }
    return Vec3::Zero();
}

/// The tangential history of `id`'s contact with `partner` on the rank that owns `id`, on every
/// rank (zero when no rank holds it).
template <class Dist>
Vec3 owner_shear(const Dist& dist, std::uint64_t id, std::uint64_t partner) {
    const auto h = dist.contact_history(id, partner);
    const int mine = h ? world.rank() : world.size();
    int holder = mine;
    MPI_Allreduce(&mine, &holder, 1, MPI_INT, MPI_MIN, world.handle());
    double s[3] = {0, 0, 0};
    if (h)
        for (int a = 0; a < 3; ++a) s[a] = h->shear[a];
    if (holder < world.size()) MPI_Bcast(s, 3, MPI_DOUBLE, holder, world.handle());
    return {s[0], s[1], s[2]};
}

/// Steps a bed on one rank and over the ranks side by side and checks, every 500 steps, that the
/// ranks' particles follow the one-rank run to 1e-12 of the box and of the largest speed and spin:
/// to rounding, which in a colliding bed grows by about ten times per thousand steps here, so
/// 2500 steps (about 20 redistributions) keep it below 1e-12.
template <class Column>
void check_bed_follows_one_rank(const Column& column, parallel::RankGrid ranks, std::array<int, 3> cells) {
    const auto all = loose_bed(column, 600, 11);
    const auto species = glass_species(0.9, 0.3, 0.05);
    const auto s = settings(2e-6, gravity_vector());
    dem::DemSolver<> ref(all, species, column, s);
    const double cutoff_and_skin = 2.0 * all.max_radius() + 0.4 * all.min_radius();
    parallel::DistributedDem<> dist(world, slabs_for(column, ranks, cells, cutoff_and_skin), all, species, column, s);
    const double length = column.height();
    for (int k = 1; k <= 2500; ++k) {
        ref.step();  // single steps, as the distributed run takes them (a run's fused kicks round otherwise)
        dist.step();
        if (k % 500 != 0) continue;
        const Deviation d = deviation(dist, ref, length);
        INFO("ranks " << world.size() << ", step " << k << ", redistributions " << dist.redistributions()
                      << ", owned here " << dist.owned_count() << ", ghosts here " << dist.ghost_count());
        INFO("relative deviation: position " << d.position << ", velocity " << d.velocity << ", spin "
                                             << d.angular_velocity);
        CHECK(d.count == all.size());
        CHECK(d.mass == Approx(all.total_mass()).epsilon(1e-14));
        CHECK(d.position < 1e-12);
        CHECK(d.velocity < 1e-12);
        CHECK(d.angular_velocity < 1e-12);
    }
    CHECK(dist.redistributions() >= 10);
    CHECK(world.sum_ordered(dist.stranded_histories()) == 0);
    // Particles did cross the cuts (the bed's lower layers fall through the cut at 30 mm, or
    // spread sideways through the x cuts).
    if (world.size() > 1) CHECK(world.sum_ordered(dist.migrations()) > 0);
}
}  // namespace

TEST_CASE("a box bed cut along x follows the one-rank run through migrations", "[mpi][dem]") {
    check_bed_follows_one_rank(geometry::Column::box(0.03, 0.02, 0.06), {world.size(), 1, 1}, {9, 6, 20});
}

TEST_CASE("a cylinder bed cut into slabs along z follows the one-rank run through migrations", "[mpi][dem]") {
    check_bed_follows_one_rank(geometry::Column::cylinder(0.03, 0.06), {1, 1, world.size()}, {9, 9, 20});
}

TEST_CASE("a contact sliding across the cuts keeps its tangential history and force", "[mpi][dem]") {
    // Two beads stacked on the floor, spinning against each other (a sliding contact), carried
    // along x through the cuts (at 0 on two ranks, +-4 mm on three).
    const double r = 1.0e-3;
    const auto column = geometry::Column::box(0.024, 0.008, 0.008);
    particles::ParticleSet p;
    p.add({-0.009, 0, r}, r, 2500.0, 0, {1.2, 0, 0}, {0, 300, 0});
    p.add({-0.009, 0, 3 * r - 2e-6}, r, 2500.0, 0, {1.2, 0, 0}, {0, -300, 0});
    const auto species = glass_species(0.9, 0.5);
    const auto s = settings(2e-6, gravity_vector());
    dem::DemSolver<> ref(p, species, column, s);
    parallel::DistributedDem<> dist(world, slabs_for(column, {world.size(), 1, 1}, {12, 4, 4}, 2.4e-3), p, species,
                                    column, s);
    double worst = 0, sheared = 0;
    int crossings = 0, last_owner = dist.decomposition().owner_of(p.position[0]);
    for (int k = 1; k <= 7500; ++k) {
        ref.step();
        dist.step();
        if (k % 125 != 0) continue;
        const Vec3 expected = reference_shear(ref, 0, 1);
        const Vec3 got = owner_shear(dist, 0, 1), got_upper = owner_shear(dist, 1, 0);
        sheared = std::max(sheared, expected.norm());
        worst = std::max({worst, (got - expected).norm(), (got_upper + expected).norm()});
        const int owner = dist.decomposition().owner_of(ref.particles().position[0]);
        crossings += owner != last_owner;
        last_owner = owner;
    }
    const Deviation d = deviation(dist, ref, 0.024);
    INFO("ranks " << world.size() << ": largest tangential history " << sheared << " m, its largest deviation " << worst
                  << " m; crossings " << crossings << "; deviation: position " << d.position << ", velocity "
                  << d.velocity << ", spin " << d.angular_velocity);
    CHECK(sheared > 1e-7);  // the contact did slide and hold a history
    CHECK(worst <= 1e-12 * sheared);
    CHECK(crossings == world.size() - 1);
    CHECK(d.position < 1e-12);
    CHECK(d.velocity < 1e-12);
    CHECK(d.angular_velocity < 1e-12);
}

TEST_CASE("a contact between beads on two ranks is evaluated on both, each keeping its own side", "[mpi][dem]") {
    // An oblique, spinning collision across the cut at x = 0 (two ranks) or -4 mm (three): the
    // beads sit on either side of it throughout.
    const double r = 1.0e-3;
    const auto column = geometry::Column::box(0.024, 0.008, 0.008);
    const double cut = world.size() == 3 ? -0.004 : 0.0;
    particles::ParticleSet p;
    p.add({cut - 1.05 * r, 0, 0.004}, r, 2500.0, 0, {0.3, 0, 0.05}, {0, 0, 400});
    p.add({cut + 1.05 * r, 0, 0.004 + 0.3 * r}, r, 2500.0, 0, {-0.3, 0, -0.05}, {0, 0, -400});
    const auto species = glass_species(0.8, 0.5);
    const auto s = settings(5e-7, Vec3::Zero());
    dem::DemSolver<> ref(p, species, column, s);
    parallel::DistributedDem<> dist(world, slabs_for(column, {world.size(), 1, 1}, {12, 4, 4}, 2.4e-3), p, species,
                                    column, s);
    double worst = 0, sheared = 0;
    int touching = 0;
    for (int k = 1; k <= 600; ++k) {
        ref.step();
        dist.step();
        if (k % 2 != 0) continue;
        const Vec3 expected = reference_shear(ref, 0, 1);
        const Vec3 lower = owner_shear(dist, 0, 1), upper = owner_shear(dist, 1, 0);
        touching += expected.squaredNorm() > 0;
        sheared = std::max(sheared, expected.norm());
        // Each rank's copy against the one-rank history, and the two copies against each other.
        worst = std::max({worst, (lower - expected).norm(), (upper + expected).norm(), (lower + upper).norm()});
    }
    const Deviation d = deviation(dist, ref, 0.024);
    INFO("ranks " << world.size() << ": " << touching << " steps in contact, largest history " << sheared
                  << " m, largest deviation " << worst << " m; velocity deviation " << d.velocity);
    CHECK(touching > 10);
    CHECK(sheared > 1e-9);
    CHECK(worst <= 1e-12 * sheared);
    CHECK(d.position < 1e-12);
    CHECK(d.velocity < 1e-12);
    CHECK(d.angular_velocity < 1e-12);
    if (world.size() > 1) {
        // The beads stayed on their sides of the cut: the contact was between two ranks.
        CHECK(dist.decomposition().owner_of(ref.particles().position[0]) !=
              dist.decomposition().owner_of(ref.particles().position[1]));
    }
}

TEST_CASE("a run restored from its checkpoint continues bit for bit, on the rank count that wrote it", "[mpi][dem][restart]") {
    const auto column = geometry::Column::box(0.03, 0.02, 0.06);
    const auto all = loose_bed(column, 600, 11);
    const auto species = glass_species(0.9, 0.3, 0.05);
    const auto s = settings(2e-6, gravity_vector());
    const auto blocks = slabs_for(column, {1, 1, world.size()}, {9, 6, 20}, 3.2e-3);
    const auto dir = std::filesystem::temp_directory_path() / fmt::format("grainflow_mpi_restart_{}", world.size());
    if (world.rank() == 0) std::filesystem::remove_all(dir);
    world.barrier();

    parallel::DistributedDem<> straight(world, blocks, all, species, column, s);
    straight.run(700);
    parallel::write_checkpoint(dir, straight);
    straight.run(300);
    parallel::write_checkpoint(dir, straight);  // replaces the first: one step's files remain
    straight.run(1000);

    parallel::DistributedDem<> continued(world, blocks, all, species, column, s);
    parallel::read_checkpoint(dir, continued);
    CHECK(continued.step_count() == 1000);
    continued.run(1000);
    const auto a = straight.gather(), b = continued.gather();
    double same = 1.0;
    if (world.rank() == 0) {
        same = a.size() == b.size() && a.size() == all.size();
        for (std::size_t k = 0; same && k < a.size(); ++k)
            same = std::memcmp(a[k].x, b[k].x, sizeof a[k].x) == 0 && std::memcmp(a[k].v, b[k].v, sizeof a[k].v) == 0 &&
                   std::memcmp(a[k].w, b[k].w, sizeof a[k].w) == 0 && std::memcmp(a[k].f, b[k].f, sizeof a[k].f) == 0;
    }
    INFO("ranks " << world.size() << ", redistributions " << straight.redistributions());
    CHECK(from_root(same) == 1.0);
    CHECK(straight.redistributions() == continued.redistributions());
    int files = 0;
    for (const auto& e : std::filesystem::directory_iterator(dir)) files += e.path().extension() == ".h5";
    CHECK(files == world.size());

    // The index of another rank count is refused on every rank, naming both counts.
    world.barrier();
    if (world.rank() == 0) {
        std::ofstream index(dir / "checkpoint_index.txt");
        index << parallel::distributed_checkpoint_format << "\nranks " << world.size() + 1 << "\nstep 1000\n";
    }
    world.barrier();
    parallel::DistributedDem<> other(world, blocks, all, species, column, s);
    std::string message;
    try {
        parallel::read_checkpoint(dir, other);
    } catch (const grainflow::error& e) {
        message = e.what();
    }
    INFO(message);
    CHECK(message.find(fmt::format("written by {} ranks, and this run has {}", world.size() + 1, world.size())) !=
          std::string::npos);
    world.barrier();
    if (world.rank() == 0) std::filesystem::remove_all(dir);
}

TEST_CASE("a rebalance threshold below 1 is refused naming it; a balanced run's cuts stay", "[mpi][dem]") {
    const auto column = geometry::Column::box(0.03, 0.02, 0.06);
    const auto all = loose_bed(column, 600, 11);
    const auto blocks = slabs_for(column, {1, 1, world.size()}, {9, 6, 20}, 3.2e-3);
    parallel::DistributedDem<> dem(world, blocks, all, glass_species(0.9, 0.3, 0.05), column, settings(2e-6, gravity_vector()));
    CHECK_THROWS_WITH(dem.rebalance(0.9), Catch::Contains("a rebalance threshold of 0.9 is out of range"));
    // Above the imbalance the run has, nothing moves.
    CHECK_FALSE(dem.rebalance(dem.load_imbalance() + 0.01));
    CHECK(dem.rebalances() == 0);
}
