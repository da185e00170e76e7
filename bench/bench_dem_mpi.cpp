// bench_dem_mpi: the DEM over MPI ranks (parallel::DistributedDem), run with mpirun: DEM steps
// of a packing, or of the particles of a water_bed or air_bed checkpoint (positions and
// velocities; its fluid forces are not held: the DEM over ranks holds none yet, so such a bed
// falls back under gravity, in motion, with rebuilds and migrations), one thread per rank.
// Prints, per rank, its particles, ghosts and time split; last line:
// particle_steps_per_second=<number> (the bed's particles times steps over the slowest rank's
// wall time). Built with -DGRAINFLOW_MPI=ON.
#include "common/bed_options.hpp"
#include "common/fluidized_bed.hpp"
#include <grainflow/parallel/distributed_dem.hpp>
#include <chrono>
#include <fmt/core.h>

using namespace grainflow;

int main(int argc, char** argv) {
    parallel::MpiSession mpi(argc, argv);
    const parallel::Communicator world;
    // Every rank parses the same options and meets the same errors; rank 0 alone prints, and
    // every rank exits with the same code.
    return parallel::run_on_ranks(world, [&] {
        app::Options opt{"bench_dem_mpi", "Times DEM steps of a packing over MPI ranks."};
        programs::add_column_options(opt, {.column_diameter = 0.14, .column_height = 0.45});
        app::add_material_options(opt);
        opt.add_string("packing", "", "packing CSV (x,y,z,radius[,species]) to start from");
        opt.add_string("restart", "", "checkpoint of water_bed or air_bed whose particles to start from");
        opt.add_string("decomposition", "", "ranks along x, y and z as NX,NY,NZ (default 1,1,<ranks>: slabs along z)");
        opt.add_string("cells", "37,39,105", "the cell grid the blocks are cut from, NX,NY,NZ (the study's medium grid)");
        opt.add_string("cuts", "particles", "where the blocks are cut: particles (each block about as many particles) "
                                            "or cells (each block as many cells)");
        opt.add_int("steps", 2000, "timed DEM steps", {.min = 1});
        opt.add_int("warmup", 200, "untimed DEM steps first", {.min = 0});
        opt.add_double("dt", 5e-6, "DEM time step [s]", {.min = 0.0, .min_open = true, .max = 1e-3});
        opt.add_double("skin", 0.0, "Verlet skin [m] (0: 0.2 of the smallest diameter)", {.min = 0.0});
        if (!opt.parse(argc, argv)) return 0;
        programs::BenchmarkBed start = programs::benchmark_bed(opt);
        const geometry::Column column = start.column;
        const particles::ParticleSet bed = std::move(start.particles);
        const auto species = programs::species_of(bed, start.material);
        dem::DemSettings s;
        s.time_step = opt.real("dt");
        s.execution.threads = 1;
        s.skin = opt.real("skin") > 0.0 ? opt.real("skin") : parallel::default_skin(bed);
        const parallel::RankGrid ranks = opt.text("decomposition").empty()
                                             ? parallel::RankGrid{1, 1, world.size()}
                                             : parallel::parse_decomposition(opt.text("decomposition"));
        const parallel::RankGrid cells = parallel::parse_decomposition(opt.text("cells"));
        const auto box = column.bounding_box();
        parallel::BlockDecomposition blocks(ranks, cells, box.lo, box.hi, world.size(),
                                            parallel::min_block_thickness(bed, s.skin));
        if (opt.text("cuts") == "particles")
            blocks.balance(bed.position);
        else if (opt.text("cuts") != "cells")
            throw error(fmt::format("--cuts {} is not particles or cells", opt.text("cuts")));
        parallel::DistributedDem<> dem(world, blocks, bed, species, column, s);
        if (world.rank() == 0)
            fmt::print("bench_dem_mpi: {} particles, {} ; {} ranks ({},{},{}, cut by {}; the lowest block's z cells {}-{}), "
                       "dt {:.3g} s, skin {:.3g} m\n",
                       bed.size(), column.describe(), world.size(), ranks[0], ranks[1], ranks[2], opt.text("cuts"),
                       blocks.cell_begin(0)[2], blocks.cell_end(0)[2] - 1, s.time_step, dem.skin());
        dem.run(static_cast<std::uint64_t>(opt.integer("warmup")));
        dem.reset_timings();
        const std::uint64_t redistributions_before = dem.redistributions(), migrations_before = dem.migrations();
        const auto steps = static_cast<std::uint64_t>(opt.integer("steps"));
        world.barrier();
        const auto t0 = std::chrono::steady_clock::now();
        dem.run(steps);
        const double wall = world.max(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
        const double imbalance = dem.load_imbalance();
        struct Row {
            double owned, ghosts, migrations, local, refresh, reduce, redistribute;
        };
        const auto& t = dem.timings();
        const auto rows = world.all_gather(Row{static_cast<double>(dem.owned_count()), static_cast<double>(dem.ghost_count()),
                                               static_cast<double>(dem.migrations() - migrations_before), t.local_step,
                                               t.ghost_refresh, t.reduction, t.redistribution});
        if (world.rank() == 0) {
            for (int r = 0; r < world.size(); ++r) {
                const Row& w = rows[static_cast<std::size_t>(r)];
                fmt::print("rank {}: {:.0f} owned, {:.0f} ghosts, {:.0f} sent away; local steps {:.3f} s, ghost refresh "
                           "{:.3f} s, reduction {:.3f} s, redistribution {:.3f} s\n",
                           r, w.owned, w.ghosts, w.migrations, w.local, w.refresh, w.reduce, w.redistribute);
            }
            fmt::print("redistributions {} in {} steps; load imbalance (most owned over mean) {:.3f}; wall {:.3f} s\n",
                       dem.redistributions() - redistributions_before, steps, imbalance, wall);
            fmt::print("particle_steps_per_second={:.4g}\n",
                       static_cast<double>(bed.size()) * static_cast<double>(steps) / wall);
        }
        return 0;
    });
}
