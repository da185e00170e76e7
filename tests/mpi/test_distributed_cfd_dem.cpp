// The coupled model over MPI ranks against the one-rank model on the same bed (each rank also
// runs the whole model alone, as the reference): a loose bed of two sizes falling into an upward
// water flow, its particles migrating between the slabs, stepped for 60 coupling steps (2.4 ms). The
// particles (by id), the fluid's pressure and velocities on every rank's own layers and the
// exchange balance follow the one-rank run to rounding, also from a skewed cut rebalanced as it
// runs; a run restored from its checkpoint continues bit for bit. Run with 1, 2 and 3 ranks.
#include "../dem/dem_test_util.hpp"
#include "slab_deviation.hpp"
#include <catch2/catch.hpp>
#include <grainflow/core/random.hpp>
#include <grainflow/coupling/cfd_dem.hpp>
#include <grainflow/coupling/drag/di_felice.hpp>
#include <grainflow/coupling/void_fraction/divided.hpp>
#include <grainflow/parallel/checkpoint.hpp>
#include <grainflow/parallel/distributed_cfd_dem.hpp>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <vector>

using namespace grainflow;

namespace {

using Drag = coupling::drag::DiFelice;
using Scheme = coupling::void_fraction::Divided;
using OneRank = coupling::CfdDem<fluid::VansPiso<>, dem::HertzMindlin, dem::rolling::ConstantTorque, Drag, Scheme>;
using OverRanks = parallel::DistributedCfdDem<dem::HertzMindlin, dem::rolling::ConstantTorque, Drag, Scheme>;

/// Spheres of 2 and 2.8 mm on a jittered lattice over the column's lower half, moving at random.
particles::ParticleSet loose_bed(const geometry::Column& column, int n) {
    particles::ParticleSet p;
    Random rng(5);
    const auto box = column.bounding_box();
    const double spacing = 3.2e-3;
    const int nx = static_cast<int>((box.hi.x() - box.lo.x()) / spacing);
    const int ny = static_cast<int>((box.hi.y() - box.lo.y()) / spacing);
    for (int k = 0; static_cast<int>(p.size()) < n; ++k)
        for (int j = 0; j < ny && static_cast<int>(p.size()) < n; ++j)
            for (int i = 0; i < nx && static_cast<int>(p.size()) < n; ++i) {
                const Vec3 x(box.lo.x() + spacing * (i + 0.5) + rng.uniform(-2e-4, 2e-4),
                             box.lo.y() + spacing * (j + 0.5) + rng.uniform(-2e-4, 2e-4), 2e-3 + spacing * (k + 0.5));
                if (!column.contains(x, 1.5e-3)) continue;
                const double r = (i + j + k) % 2 ? 1.0e-3 : 1.4e-3;
                p.add(x, r, 2500.0, 0, {rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(-0.4, 0.1)},
                      {rng.uniform(-50, 50), rng.uniform(-50, 50), rng.uniform(-50, 50)});
            }
    return p;
}


/// A value rank 0 computed, on every rank (so that every rank's checks agree).
double from_root(const parallel::Communicator& comm, double v) {
    MPI_Bcast(&v, 1, MPI_DOUBLE, 0, comm.handle());
    return v;
}

struct Setup {
    geometry::Column column = geometry::Column::cylinder(0.03, 0.08);
    std::array<int, 3> cells{9, 9, 24};
    particles::ParticleSet bed = loose_bed(column, 500);
    /// The same bed in a box column 0.03 x 0.024 m (its cells as near cubic).
    static Setup box() {
        Setup s;
        s.column = geometry::Column::box(0.03, 0.024, 0.08);
        s.cells = {9, 7, 24};
        s.bed = loose_bed(s.column, 500);
        s.grid = fluid::Grid(s.column, s.cells);
        return s;
    }
    /// The particles' cuts at equal shares of the lowest `cut_layers` layers: the cylinder's
    /// through the bed's lattice planes (layer 4 on 2 ranks, 3 and 5 on 3), which its falling
    /// beads cross; the box's skewed (its 8 layers of beads: 2 ranks 1.45, 3 ranks 1.57 load
    /// imbalance), with `rebalance`: the model rebalances above 1.05 before every coupling step.
    int cut_layers = 8;
    bool rebalance = false;
    static Setup box_rebalanced() {
        Setup s = box();
        s.cut_layers = comm_size() == 2 ? 12 : 6;
        s.rebalance = true;
        return s;
    }
    static int comm_size() { return parallel::Communicator().size(); }
    media::Fluid water = media::water();
    dem::DemSettings dem = testing::settings(2e-6, gravity_vector());
    coupling::CouplingSettings coupling{.superficial_velocity = 0.04, .coupling_interval = 20};
    fluid::PisoSettings piso{.execution = dem.execution};
    fluid::Grid grid{column, cells};
};

/// The particles' blocks of a setup (Setup::cut_layers).
parallel::BlockDecomposition particle_blocks(const parallel::Communicator& comm, const Setup& s) {
    const double cutoff_and_skin = 2.0 * s.bed.max_radius() + 0.4 * s.bed.min_radius();
    const auto box = s.column.bounding_box();
    parallel::BlockDecomposition blocks({1, 1, comm.size()}, s.cells, box.lo, box.hi, comm.size(), cutoff_and_skin);
    std::vector<double> lowest(static_cast<std::size_t>(s.cells[2]), 0.0);
    std::fill(lowest.begin(), lowest.begin() + s.cut_layers, 1.0);
    return blocks.balance_layers(2, lowest);
}

/// The coupled model over ranks against the one-rank model, 60 coupling steps. The particles'
/// cuts run through the bed (Setup::cut_layers; 2 ranks: one, 3 ranks: two); the fluid's are those (`fluid_by_cells` false) or equal slabs of cells, which put the
/// cuts above the bed and most of it on the lowest rank's fluid.
void follows_one_rank(bool fluid_by_cells, const Setup& s = {}) {
    const parallel::Communicator comm;
    const auto species = testing::glass_species(0.9, 0.3, 0.05);
    OneRank one(dem::DemSolver<>(s.bed, species, s.column, s.dem), fluid::make_vans_piso(s.grid, s.water, s.piso),
                s.water, s.coupling);

    const parallel::BlockDecomposition blocks = particle_blocks(comm, s);
    const auto box = s.column.bounding_box();
    const parallel::BlockDecomposition fluid_blocks =
        fluid_by_cells ? parallel::BlockDecomposition({1, 1, comm.size()}, s.cells, box.lo, box.hi, comm.size(), 0.0)
                       : blocks;
    const auto slab = parallel::GridSlab::of(comm, fluid_blocks);
    if (fluid_by_cells && comm.size() > 1)  // the two cuts differ
        CHECK(comm.any(slab.layer_begin() != blocks.cell_begin(comm.rank())[2]));
    OverRanks dist(parallel::DistributedDem<>(comm, blocks, s.bed, species, s.column, s.dem),
                   OverRanks::Fluid(s.grid, {s.water.density, s.water.viscosity}, s.piso,
                                    parallel::SlabPressureSolver(slab), slab),
                   s.water, s.coupling);

    const int k0 = slab.layer_begin(), k1 = slab.layer_end();
    const Index cells = s.grid.layer_size();
    const double start_imbalance = dist.dem().load_imbalance();
    for (int step = 1; step <= 60; ++step) {
        one.step();
        if (s.rebalance) dist.rebalance(1.05);
        dist.step();
        if (step % 20 != 0) continue;
        // The particles, gathered by id on rank 0.
        const auto got = dist.dem().gather();
        double position = 0.0, velocity = 0.0, mass = 0.0, count = 0.0;
        if (comm.rank() == 0) {
            const auto& p = one.particles();
            std::vector<std::size_t> by_id(p.size());
            for (std::size_t i = 0; i < p.size(); ++i) by_id[p.id[i]] = i;
            double vmax = 0.0;
            for (const Vec3& v : p.velocity) vmax = std::max(vmax, v.norm());
            for (const auto& r : got) {
                const std::size_t i = by_id.at(r.id);
                position = std::max(position, (Vec3(r.x[0], r.x[1], r.x[2]) - p.position[i]).norm() / s.column.height());
                velocity = std::max(velocity, (Vec3(r.v[0], r.v[1], r.v[2]) - p.velocity[i]).norm() / vmax);
                mass += r.mass;
            }
            count = static_cast<double>(got.size());
        }
        position = from_root(comm, position), velocity = from_root(comm, velocity);
        mass = from_root(comm, mass), count = from_root(comm, count);
        const auto& a = dist.fluid().fields();
        const auto& b = one.fluid().fields();
        const double pressure = testing::slab_deviation(comm, a.pressure, b.pressure, cells, k0, k1);
        const double w = testing::slab_deviation(comm, a.w, b.w, cells, k0, k1);
        const auto& xa = dist.exchange();
        const auto& xb = one.exchange();
        const double drag = (xa.drag_on_particles - xb.drag_on_particles).norm() / xb.drag_on_particles.norm();
        const double on_fluid = (xa.drag_on_fluid - xb.drag_on_fluid).norm() / xb.drag_on_fluid.norm();
        INFO("ranks " << comm.size() << (fluid_by_cells ? ", fluid cut by cells" : ", one cut") << ", particles' layers here ["
                      << dist.dem().decomposition().cell_begin(comm.rank())[2] << ", "
                      << dist.dem().decomposition().cell_end(comm.rank())[2] << ")"
                      << ", coupling step " << step << ", redistributions "
                      << dist.dem().redistributions() << ", owned here " << dist.dem().owned_count() << ", ghosts "
                      << dist.dem().ghost_count());
        INFO("relative deviation: positions " << position << ", velocities " << velocity << ", pressure " << pressure
                                              << ", w " << w << ", drag on particles " << drag << ", on fluid "
                                              << on_fluid);
        CHECK(count == static_cast<double>(s.bed.size()));
        CHECK(mass == Approx(s.bed.total_mass()).epsilon(1e-14));
        // Rounding only: the contact forces, the mapping's and the pressure solver's sums are
        // added in another order than on one rank, and a colliding bed grows the difference
        // about tenfold per thousand DEM steps.
        CHECK(position < 1e-11);
        CHECK(velocity < 1e-10);
        CHECK(pressure < 1e-10);
        CHECK(w < 1e-10);
        CHECK(drag < 1e-10);
        CHECK(on_fluid < 1e-10);
        // The drag the fluid feels is the drag the particles feel (the mapping's own weights).
        CHECK((xa.drag_on_fluid + xa.drag_on_particles).norm() <= 1e-9 * xa.drag_on_particles.norm());
    }
    // The fluid pushed the bed (the drag is of the bed's weight's order, not zero) and particles
    // crossed the cuts.
    CHECK(dist.exchange().drag_on_particles.z() > 0.1 * s.bed.total_mass() * 9.81);
    CHECK(dist.dem().redistributions() >= 2);
    if (comm.size() > 1) CHECK(comm.sum_ordered(dist.dem().migrations()) > 0);
    if (s.rebalance && comm.size() > 1) {
        // The skewed start was rebalanced: the cuts moved and the counts are nearer equal.
        INFO("load imbalance at the start " << start_imbalance << ", at the end " << dist.dem().load_imbalance());
        CHECK(start_imbalance > 1.15);
        CHECK(dist.dem().rebalances() >= 1);
        CHECK(dist.dem().load_imbalance() < 1.0 + 0.5 * (start_imbalance - 1.0));
    }
}

}  // namespace

TEST_CASE("coupled model over ranks: a bed in a water flow follows the one-rank run", "[mpi][coupled]") {
    follows_one_rank(false);
}

TEST_CASE("coupled model over ranks: the fluid cut by cells, the particles by their count, follows the one-rank run",
          "[mpi][coupled]") {
    follows_one_rank(true);
}

// The box column's run also starts from skewed cuts (the box bed is taller than the cylinder's:
// room for them) and rebalances.
TEST_CASE("coupled model over ranks: a box column, two cuts from a skewed start rebalanced every step, follows the "
          "one-rank run",
          "[mpi][coupled]") {
    follows_one_rank(true, Setup::box_rebalanced());
}

namespace {

/// Checkpointed after 25 coupling steps, then 25 more, straight and from the checkpoint: the
/// particles, every fluid field a rank holds and the exchange bit for bit.
void continues_bit_for_bit(const Setup& s) {
    const parallel::Communicator comm;
    const auto species = testing::glass_species(0.9, 0.3, 0.05);
    const parallel::BlockDecomposition blocks = particle_blocks(comm, s);
    const auto slab = parallel::GridSlab::of(comm, blocks);
    auto start = [&] {
        return OverRanks(parallel::DistributedDem<>(comm, blocks, s.bed, species, s.column, s.dem),
                         OverRanks::Fluid(s.grid, {s.water.density, s.water.viscosity}, s.piso,
                                          parallel::SlabPressureSolver(slab), slab),
                         s.water, s.coupling);
    };
    const auto dir = std::filesystem::temp_directory_path() /
                     fmt::format("grainflow_mpi_coupled_restart_{}_{}", comm.size(), s.rebalance);
    auto step = [&](OverRanks& m) {
        if (s.rebalance) m.rebalance(1.05);
        m.step();
    };
    if (comm.rank() == 0) std::filesystem::remove_all(dir);
    comm.barrier();

    // Checkpointed after 25 coupling steps (500 DEM steps, two redistributions behind it), then
    // 25 more, straight and from the checkpoint.
    OverRanks straight = start();
    for (int k = 0; k < 25; ++k) step(straight);
    parallel::write_checkpoint(dir, straight);
    for (int k = 0; k < 25; ++k) step(straight);
    OverRanks continued = start();
    parallel::read_checkpoint(dir, continued);
    CHECK(continued.step_count() == 25u * static_cast<unsigned>(s.coupling.coupling_interval));
    CHECK(continued.dem().decomposition().same_cuts(straight.dem().decomposition()));
    for (int k = 0; k < 25; ++k) step(continued);

    const auto a = straight.dem().gather(), b = continued.dem().gather();
    double same_particles = 1.0;
    if (comm.rank() == 0) {
        same_particles = a.size() == b.size() && a.size() == s.bed.size();
        for (std::size_t k = 0; same_particles != 0.0 && k < a.size(); ++k)
            same_particles = a[k].id == b[k].id && std::memcmp(a[k].x, b[k].x, sizeof a[k].x) == 0 &&
                             std::memcmp(a[k].v, b[k].v, sizeof a[k].v) == 0 &&
                             std::memcmp(a[k].w, b[k].w, sizeof a[k].w) == 0 &&
                             std::memcmp(a[k].f, b[k].f, sizeof a[k].f) == 0;
    }
    // Every field this rank holds, bit for bit (its halos and the layers it does not step too).
    auto bitwise = [](const std::vector<double>& x, const std::vector<double>& y) {
        return x.size() == y.size() && std::memcmp(x.data(), y.data(), x.size() * sizeof(double)) == 0;
    };
    const auto& fa = straight.fluid().fields();
    const auto& fb = continued.fluid().fields();
    const double differing_fields =
        comm.sum_ordered(static_cast<double>(!bitwise(fa.pressure, fb.pressure) + !bitwise(fa.u, fb.u) +
                                             !bitwise(fa.v, fb.v) + !bitwise(fa.w, fb.w) +
                                             !bitwise(fa.void_fraction, fb.void_fraction) +
                                             !bitwise(fa.exchange_coefficient, fb.exchange_coefficient)));
    const auto& xa = straight.exchange();
    const auto& xb = continued.exchange();
    INFO("ranks " << comm.size() << ", redistributions " << straight.dem().redistributions() << " and "
                  << continued.dem().redistributions() << ", migrations here " << straight.dem().migrations());
    CHECK(from_root(comm, same_particles) == 1.0);
    CHECK(differing_fields == 0.0);
    CHECK(xa.drag_on_particles == xb.drag_on_particles);
    CHECK(xa.drag_on_fluid == xb.drag_on_fluid);
    CHECK(straight.time() == continued.time());
    CHECK(straight.fluid().time() == continued.fluid().time());
    CHECK(straight.dem().redistributions() == continued.dem().redistributions());
    // The 25 steps after the checkpoint moved the bed (the comparison is not of a bed at rest).
    CHECK(straight.dem().redistributions() >= 2);
    if (s.rebalance && comm.size() > 1) CHECK(straight.dem().rebalances() >= 1);
    comm.barrier();
    if (comm.rank() == 0) std::filesystem::remove_all(dir);
}

}  // namespace

TEST_CASE("coupled model over ranks: a run restored from its checkpoint continues bit for bit", "[mpi][coupled][restart]") {
    continues_bit_for_bit(Setup{});
}

TEST_CASE("coupled model over ranks: a rebalanced run restored from its checkpoint continues bit for bit, on its cuts",
          "[mpi][coupled][restart]") {
    continues_bit_for_bit(Setup::box_rebalanced());
}

TEST_CASE("coupled model over ranks: particles cut otherwise than on the fluid's layers are refused", "[mpi][coupled]") {
    const parallel::Communicator comm;
    const Setup s;
    const auto species = testing::glass_species(0.9);
    const auto box = s.column.bounding_box();
    const parallel::BlockDecomposition blocks({1, 1, comm.size()}, s.cells, box.lo, box.hi, comm.size(), 0.0);
    // The fluid's grid has twice the DEM blocks' layers.
    const fluid::Grid finer(s.column, {9, 9, 48});
    const parallel::BlockDecomposition fine_blocks({1, 1, comm.size()}, {9, 9, 48}, box.lo, box.hi, comm.size(), 0.0);
    const auto slab = parallel::GridSlab::of(comm, fine_blocks);
    CHECK_THROWS_WITH(OverRanks(parallel::DistributedDem<>(comm, blocks, s.bed, species, s.column, s.dem),
                                OverRanks::Fluid(finer, {s.water.density, s.water.viscosity}, s.piso,
                                                 parallel::SlabPressureSolver(slab), slab),
                                s.water, s.coupling),
                      Catch::Contains("are not cut along z on the fluid grid's 48 layers"));
}
