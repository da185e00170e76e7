// The fluid over MPI ranks against the same fluid on one rank (each rank also steps the whole grid
// alone, as the reference): PISO steps of a bed-like column (af varying in space and time, a drag
// coefficient and an explicit drag source, an inlet flow), its slabs of cell layers along z one
// per rank. Velocities, fluxes and pressure on every rank's own layers, the pressure gradient the
// particles read near the slab faces, and the step's statistics. Run with 1, 2 and 3 ranks.
#include <catch2/catch.hpp>
#include "slab_deviation.hpp"
#include <grainflow/fluid/vans_piso.hpp>
#include <grainflow/geometry/column.hpp>
#include <grainflow/parallel/decomposition.hpp>
#include <grainflow/parallel/grid_slab.hpp>
#include <algorithm>
#include <cmath>
#include <vector>

using namespace grainflow;

namespace {

using SlabFluid = fluid::VansPiso<parallel::SlabPressureSolver, parallel::GridSlab>;

/// The coupling's sources at time t: a bed whose af varies along and across the column and
/// pulses in time, K from af, S = K v_p with a particle velocity varying with height.
struct Sources {
    std::vector<double> af, rate, k;
    std::vector<Vec3> s;
    fluid::CouplingSources view(double us) const { return {af, rate, k, s, us}; }
};
Sources sources_at(const fluid::Grid& g, double t, double dt) {
    const double h = g.nz() * g.dz(), d = g.nx() * g.dx();
    auto af_at = [&](const Vec3& x, double time) {
        return 0.62 + 0.18 * std::sin(2 * pi * x.z() / h + 40.0 * time) * std::cos(pi * x.x() / d) +
               0.08 * std::sin(pi * x.y() / d) + 0.01 * std::sin(30.0 * time);
    };
    Sources out;
    const auto n = static_cast<std::size_t>(g.size());
    out.af.resize(n), out.rate.resize(n), out.k.resize(n), out.s.resize(n);
    for (Index c = 0; c < g.size(); ++c) {
        const Vec3 x = g.cell_centre(c);
        const auto i = static_cast<std::size_t>(c);
        out.af[i] = af_at(x, t);
        out.rate[i] = (af_at(x, t) - af_at(x, t - dt)) / dt;
        out.k[i] = 4e4 * (1.0 - out.af[i]);
        out.s[i] = out.k[i] * Vec3(0.002 * std::sin(pi * x.x() / d), 0.0, 0.01 * std::cos(2 * pi * x.z() / h));
    }
    return out;
}


}  // namespace

TEST_CASE("fluid over ranks: PISO steps on the slabs give the one-rank fields", "[mpi][fluid]") {
    const parallel::Communicator comm;
    for (const bool cylinder : {true, false}) {
        const auto col = cylinder ? geometry::Column::cylinder(0.05, 0.1) : geometry::Column::box(0.04, 0.03, 0.1);
        // 31 layers: slabs of 31, 15 + 16 or 10 + 10 + 11, so odd and even cuts.
        const fluid::Grid grid(col, {12, 10, 31});
        const parallel::BlockDecomposition d({1, 1, comm.size()}, {12, 10, 31}, Vec3::Zero(), Vec3(12, 10, 31),
                                             comm.size(), 0.0);
        const parallel::GridSlab slab = parallel::GridSlab::of(comm, d);
        const int k0 = slab.layer_begin(), k1 = slab.layer_end();
        const fluid::FluidProperties water{.density = 1000.0, .viscosity = 1e-3};
        const double us = 0.03, dt = 2e-3;
        const fluid::PisoSettings piso{.inlet_velocity = us};
        fluid::VansPiso<> one(grid, water, piso);
        SlabFluid dist(grid, water, piso, parallel::SlabPressureSolver(slab), slab);
        CHECK(dist.domain().has_bottom() == (comm.rank() == 0));
        CHECK(dist.domain().has_top() == (comm.rank() + 1 == comm.size()));
        const Sources start = sources_at(grid, 0.0, dt);
        one.set_void_fraction_baseline(start.af);
        dist.set_void_fraction_baseline(start.af);
        one.set_plug_flow();
        dist.set_plug_flow();

        const Index cells = grid.layer_size();
        const Index nodes[3] = {static_cast<Index>(grid.nx() + 1) * grid.ny(),
                                static_cast<Index>(grid.nx()) * (grid.ny() + 1), cells};
        const int node_end[3] = {k1, k1, k1 + (k1 == grid.nz() ? 1 : 0)};
        for (int step = 1; step <= 4; ++step) {
            const Sources s = sources_at(grid, step * dt, dt);
            const auto& st_one = one.step(dt, s.view(us));
            const auto& st = dist.step(dt, s.view(us));
            const auto& a = dist.fields();
            const auto& b = one.fields();
            double dev = testing::slab_deviation(comm, a.pressure, b.pressure, cells, k0, k1);
            for (int c = 0; c < 3; ++c) {
                const Index n = nodes[c];
                dev = std::max(dev, testing::slab_deviation(comm, a.velocity(c), b.velocity(c), n, k0, node_end[c]));
                dev = std::max(dev, testing::slab_deviation(comm, a.flux(c), b.flux(c), n, k0, node_end[c]));
            }
            // The particles read the pressure gradient and the velocity through trilinear
            // weights: at the slab's lower and upper faces they reach into the halo layers. A
            // gradient is a difference of pressures over a cell, so its rounding is measured
            // against the pressure's scale over a cell.
            double p_scale = 0.0;
            for (double p : b.pressure) p_scale = std::max(p_scale, std::abs(p));
            p_scale /= grid.dz();
            double query = 0.0;
            const Vec3 axis = grid.origin() + 0.5 * Vec3(grid.nx() * grid.dx(), grid.ny() * grid.dy(), 0.0);
            for (const double z : {k0 * grid.dz(), k1 * grid.dz() - 1e-9, (k0 + 0.5) * grid.dz()})
                for (const Vec3& at : {Vec3(0.003, -0.004, z), Vec3(-0.011, 0.006, z)}) {
                    const Vec3 x = axis + at;
                    query = std::max(query, (dist.pressure_gradient_at(x) - one.pressure_gradient_at(x)).norm() / p_scale);
                    query = std::max(query, (dist.velocity_at(x) - one.velocity_at(x)).norm() / us);
                }
            query = comm.max(query);
            INFO((cylinder ? "cylinder" : "box") << ", ranks " << comm.size() << ", step " << step << ": fields "
                                                 << dev << ", queries at the slab faces " << query << "; pressure "
                                                 << st.pressure_iterations << " iterations (one rank "
                                                 << st_one.pressure_iterations << ")");
            CHECK(st.pressure_iterations == st_one.pressure_iterations);
            CHECK(st.velocity_sweeps == st_one.velocity_sweeps);
            CHECK(st.max_courant == Approx(st_one.max_courant).epsilon(1e-12));
            CHECK(st.inlet_flux == Approx(st_one.inlet_flux).epsilon(1e-12));
            CHECK(st.outlet_flux == Approx(st_one.outlet_flux).epsilon(1e-10));
            if (comm.size() == 1) {
                // One slab is the whole grid, its sums the whole grid's: bit for bit.
                CHECK(dev == 0.0);
                CHECK(query == 0.0);
            } else {
                // The pressure solver's dot products and the storage are summed per slab, then in
                // rank order: rounding differs from the one-rank sums, and only rounding.
                CHECK(dev <= 1e-12);
                CHECK(query <= 1e-12);
            }
        }
    }
}

TEST_CASE("fluid over ranks: slabs that do not tile the grid are refused", "[mpi][fluid]") {
    const parallel::Communicator comm;
    const fluid::Grid grid(geometry::Column::cylinder(0.05, 0.1), {8, 8, 12});
    const fluid::FluidProperties water{.density = 1000.0, .viscosity = 1e-3};
    // Every rank claims layers [0, 11): the second rank's slab does not start where the first
    // ends, and on one rank the top layer has no owner.
    const parallel::GridSlab wrong(comm, 0, 11);
    CHECK_THROWS_WITH(SlabFluid(grid, water, {}, parallel::SlabPressureSolver(wrong), wrong),
                      Catch::Contains("fluid slabs"));
    const parallel::BlockDecomposition across({2, 1, 1}, {8, 8, 12}, Vec3::Zero(), Vec3(8, 8, 12), 2, 0.0);
    CHECK_THROWS_WITH(parallel::GridSlab::of(comm, across), Catch::Contains("give 1,1,2"));
}
