// The pressure solve over MPI ranks against the one-rank solver on the same system (each rank
// also solves the whole system alone, as the reference): a cylinder of open cells cut out of a
// box, couplings varying tenfold, a fixed pressure at the outlet (the fluid solver's shape of
// system), cut into the decomposition's slabs along z. Run with 1, 2 and 3 ranks.
#include "../fluid/cut_cylinder_system.hpp"
#include <catch2/catch.hpp>
#include <grainflow/parallel/decomposition.hpp>
#include <grainflow/parallel/distributed_multigrid.hpp>
#include <algorithm>
#include <cmath>
#include <vector>

using namespace grainflow;

namespace {

struct Case {
    fluid::StencilSystem whole;
    std::vector<double> b;
    parallel::SlabSystem slab;
    int k_begin = 0;
};

/// The system of nx x ny x nz cells with a right-hand side, and this rank's slab of it as the
/// decomposition (1 x 1 x ranks, equal slabs of cell layers) cuts it.
Case make_case(const parallel::Communicator& comm, int nx, int ny, int nz) {
    Random rng(11);
    Case c;
    c.whole = testing::cut_cylinder_system(nx, ny, nz, rng);
    c.b.assign(static_cast<std::size_t>(c.whole.size()), 0.0);
    for (std::size_t i = 0; i < c.b.size(); ++i)
        if (c.whole.active[i]) c.b[i] = rng.uniform(-1.0, 1.0);
    const parallel::BlockDecomposition d({1, 1, comm.size()}, {nx, ny, nz}, Vec3::Zero(), Vec3(nx, ny, nz), comm.size(), 0.0);
    c.k_begin = d.cell_begin(comm.rank())[2];
    c.slab = parallel::SlabSystem::cut(c.whole, c.k_begin, d.cell_end(comm.rank())[2]);
    return c;
}

std::span<const double> slab_of(const Case& c, const std::vector<double>& whole) {
    const auto l = static_cast<std::size_t>(c.slab.layer());
    return std::span<const double>(whole).subspan(static_cast<std::size_t>(c.k_begin) * l, static_cast<std::size_t>(c.slab.size()));
}

/// The largest |a - b| over this slab on every rank, relative to the largest |b| anywhere.
double deviation(const parallel::Communicator& comm, std::span<const double> a, std::span<const double> b,
                 const std::vector<double>& whole_b) {
    double d = 0.0, scale = 0.0;
    for (std::size_t i = 0; i < a.size(); ++i) d = std::max(d, std::abs(a[i] - b[i]));
    for (double v : whole_b) scale = std::max(scale, std::abs(v));
    return comm.max(d) / scale;
}

}  // namespace

TEST_CASE("pressure over ranks: a V-cycle on the slabs is the one-rank V-cycle", "[mpi][pressure]") {
    const parallel::Communicator comm;
    // 36 layers: slabs of 36, 18 or 12 layers, coarsened on the ranks for one or two levels;
    // 35: an odd cut on 2 ranks, so the whole cycle is gathered on rank 0.
    for (const int nz : {36, 35}) {
        Case c = make_case(comm, 24, 20, nz);
        fluid::solvers::Multigrid one;
        one.setup(c.whole);
        std::vector<double> z_one(c.b.size());
        one.precondition(c.whole, c.b, z_one);

        parallel::DistributedMultigrid dist(comm);
        dist.setup(c.slab);
        CHECK(dist.levels() == one.levels());
        std::vector<double> r(slab_of(c, c.b).begin(), slab_of(c, c.b).end()), z(r.size());
        dist.precondition(c.slab, r, z);
        const auto ref = slab_of(c, z_one);
        // The same operations on the same values in the same order, and no sum across ranks:
        // bit for bit.
        const double dev = deviation(comm, z, ref, z_one);
        INFO("nz " << nz << ", ranks " << comm.size() << ", levels on the ranks " << dist.distributed_levels()
                   << " of " << dist.levels() << ", deviation " << dev);
        CHECK(dev == 0.0);
        if (comm.size() == 3 && nz == 36) CHECK(dist.distributed_levels() >= 2);
        if (comm.size() == 2 && nz == 35) CHECK(dist.distributed_levels() == 0);
    }
}

TEST_CASE("pressure over ranks: multigrid-PCG on the slabs gives the one-rank pressure", "[mpi][pressure]") {
    const parallel::Communicator comm;
    for (const int nz : {36, 35}) {
        Case c = make_case(comm, 24, 20, nz);
        double norm_b = 0.0;
        for (double v : c.b) norm_b += v * v;
        const fluid::SolveControl ctl{.tolerance = 1e-10, .scale = std::sqrt(norm_b), .max_iterations = 500};

        fluid::solvers::Multigrid one;
        std::vector<double> x_one(c.b.size(), 0.0);
        const fluid::SolveStats s_one = one.solve(c.whole, c.b, x_one, ctl);
        REQUIRE(s_one.converged);

        parallel::DistributedMultigrid dist(comm);
        const auto b = slab_of(c, c.b);
        std::vector<double> x(b.size(), 0.0);
        const fluid::SolveStats s = dist.solve(c.slab, b, x, ctl);
        const double dev = deviation(comm, x, slab_of(c, x_one), x_one);
        INFO("nz " << nz << ", ranks " << comm.size() << ": " << s.iterations << " iterations (one rank "
                   << s_one.iterations << "), residual " << s.final_residual << ", deviation " << dev);
        CHECK(s.converged);
        CHECK(s.iterations == s_one.iterations);
        // The dot products are summed per slab, then over the ranks: rounding differs from the
        // one-rank sums, and only rounding.
        CHECK(dev <= 1e-12);

        // A second solve at a given rank count repeats bit for bit (ordered sums).
        std::vector<double> again(b.size(), 0.0);
        dist.solve(c.slab, b, again, ctl);
        CHECK(comm.max(std::equal(again.begin(), again.end(), x.begin()) ? 0.0 : 1.0) == 0.0);
    }
}

TEST_CASE("pressure over ranks: slabs that do not tile the grid are refused", "[mpi][pressure]") {
    const parallel::Communicator comm;
    Random rng(3);
    const fluid::StencilSystem whole = testing::cut_cylinder_system(8, 8, 12, rng);
    // Every rank claims the bottom layers: the layers overlap on 2 and 3 ranks, and on one rank
    // they miss the top.
    const parallel::SlabSystem slab = parallel::SlabSystem::cut(whole, 0, 6);
    parallel::DistributedMultigrid dist(comm);
    CHECK_THROWS_WITH(dist.setup(slab), Catch::Contains("pressure slabs"));
    CHECK_THROWS_WITH(parallel::SlabSystem::cut(whole, 4, 13), Catch::Contains("does not fit a system of 12 layers"));
}
