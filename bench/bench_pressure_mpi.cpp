// bench_pressure_mpi: the pressure solve over MPI ranks (parallel/distributed_multigrid.hpp) on
// the pressure system of bench_fluid's case (the paper's medium grid, 37 x 39 x 105 cells, water
// through a prescribed dense bed, after its warm-up steps): every rank builds that fluid and takes
// its system and right-hand side, cuts its slab of layers along z (equal slabs, or --cuts), and
// the ranks solve it from zero --solves times. Prints, on rank 0, the levels coarsened on the
// ranks, the iterations, the slowest rank's milliseconds per solve (set-up apart) and the one-rank
// solver's on the same system for reference (when run on one rank), and ends with
// pressure_solves_per_second=<n>.
//
//   mpirun -np 2 build/bench/bench_pressure_mpi --threads 1
#include "prescribed_bed.hpp"
#include <grainflow/app/options.hpp>
#include <grainflow/parallel/decomposition.hpp>
#include <grainflow/parallel/distributed_multigrid.hpp>
#include <chrono>
#include <fmt/core.h>
#include <vector>

using namespace grainflow;

namespace {
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
}  // namespace

int main(int argc, char** argv) {
    app::limit_openmp_spinning(argv);
    parallel::MpiSession mpi(argc, argv);
    const parallel::Communicator comm;
    return parallel::run_on_ranks(comm, [&] {
        app::Options opt{"bench_pressure_mpi", "Times the pressure solve over MPI ranks on the medium grid's system."};
        opt.add_int("threads", 1, "OpenMP threads per rank", {.min = 1, .max = 1024});
        opt.add_int("solves", 20, "timed solves from zero", {.min = 1, .max = 100000});
        opt.add_int("warmup", 10, "fluid steps before the system is taken", {.min = 1, .max = 100000});
        opt.add_int_list("cells", {37, 39, 105}, "fluid cells NX,NY,NZ", {.min = 3, .max = 100000}, 3);
        opt.add_int_list("cuts", {}, "the first layer of each rank above rank 0 (default: equal slabs)",
                         {.min = 1, .max = 100000});
        if (!opt.parse(argc, argv)) return 0;
        const auto& c = opt.int_list("cells");
        const auto column = geometry::Column::cylinder(0.14, 0.45);
        fluid::Grid grid(column, {static_cast<int>(c[0]), static_cast<int>(c[1]), static_cast<int>(c[2])});
        const fluid::FluidProperties water{.density = 1000.0, .viscosity = 1e-3};
        const ExecutionContext execution{static_cast<int>(opt.integer("threads"))};
        const fluid::PisoSettings piso{.inlet_velocity = 0.087, .execution = execution};
        fluid::VansPiso<fluid::solvers::Multigrid> fl(grid, water, piso);
        bench::warm_up(fl, static_cast<int>(opt.integer("warmup")), 2e-4);
        const fluid::StencilSystem& whole = fl.pressure_system();
        const std::vector<double>& b_whole = fl.pressure_rhs();
        const fluid::SolveControl ctl{piso.pressure_tolerance, fl.last_stats().reference_velocity * grid.face_area(2), 5000};

        std::vector<int> starts{0};
        if (opt.int_list("cuts").empty()) {
            const parallel::BlockDecomposition d({1, 1, comm.size()}, {grid.nx(), grid.ny(), grid.nz()}, Vec3::Zero(),
                                                 Vec3(grid.nx(), grid.ny(), grid.nz()), comm.size(), 0.0);
            for (int q = 1; q < comm.size(); ++q) starts.push_back(d.cell_begin(q)[2]);
        } else {
            for (auto k : opt.int_list("cuts")) starts.push_back(static_cast<int>(k));
            if (static_cast<int>(starts.size()) != comm.size())
                grainflow::detail::fail("--cuts gives {} first layers for {} ranks above rank 0; give {}", starts.size() - 1,
                                        comm.size() - 1, comm.size() - 1);
        }
        starts.push_back(grid.nz());
        const int k0 = starts[static_cast<std::size_t>(comm.rank())], k1 = starts[static_cast<std::size_t>(comm.rank()) + 1];
        const parallel::SlabSystem slab = parallel::SlabSystem::cut(whole, k0, k1);
        const auto l = static_cast<std::size_t>(slab.layer());
        const std::span<const double> b(b_whole.data() + static_cast<std::size_t>(k0) * l, static_cast<std::size_t>(slab.size()));

        parallel::DistributedMultigrid solver(comm);
        solver.set_execution(execution);
        auto t0 = Clock::now();
        solver.setup(slab);
        const double setup = comm.max(seconds_since(t0));
        std::vector<double> x(b.size());
        fluid::SolveStats st;
        const int solves = static_cast<int>(opt.integer("solves"));
        comm.barrier();
        t0 = Clock::now();
        for (int n = 0; n < solves; ++n) {
            std::fill(x.begin(), x.end(), 0.0);
            st = solver.solve(slab, b, x, ctl);
        }
        const double per_solve = comm.max(seconds_since(t0)) / solves;
        if (comm.rank() == 0) {
            fmt::print("bench_pressure_mpi: {} x {} x {} cells ({} open), {} rank(s) x {} thread(s), slabs from layers",
                       grid.nx(), grid.ny(), grid.nz(), grid.open_cell_count(), comm.size(), opt.integer("threads"));
            for (std::size_t q = 0; q + 1 < starts.size(); ++q) fmt::print(" {}", starts[q]);
            fmt::print("\n  levels {} ({} coarsened on the ranks, the rest on rank 0); {} iterations, residual {:.2e}; "
                       "set-up {:.2f} ms; {:.3f} ms per solve\n",
                       solver.levels(), solver.distributed_levels(), st.iterations, st.final_residual, 1e3 * setup,
                       1e3 * per_solve);
        }
        if (comm.size() == 1) {
            fluid::solvers::Multigrid one;
            one.set_execution(execution);
            one.setup(whole);
            t0 = Clock::now();
            for (int n = 0; n < solves; ++n) {
                std::fill(x.begin(), x.end(), 0.0);
                st = one.solve(whole, b_whole, x, ctl);
            }
            fmt::print("  the one-rank solver (fluid::solvers::Multigrid) on the same system: {} iterations, {:.3f} ms "
                       "per solve\n",
                       st.iterations, 1e3 * seconds_since(t0) / solves);
        }
        if (comm.rank() == 0) fmt::print("pressure_solves_per_second={:.2f}\n", 1.0 / per_solve);
        return 0;
    });
}
