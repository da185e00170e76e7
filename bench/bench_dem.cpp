// bench_dem: DEM steps of a packing (gravity, the column's walls, no fluid), or of the particles
// of a water_bed or air_bed checkpoint (a fluidized bed, its fluid forces held as the coupling
// holds them between CFD steps), and their rate. Last line: particle_steps_per_second=<number>.
#include "common/bed_options.hpp"
#include "common/fluidized_bed.hpp"
#include <grainflow/core/state.hpp>
#include <grainflow/io/checkpoint.hpp>
#include <grainflow/dem/dem_solver.hpp>
#include <grainflow/io/packing_csv.hpp>
#include <chrono>
#include <fmt/core.h>

using namespace grainflow;

int main(int argc, char** argv) {
    app::limit_openmp_spinning(argv);  // waiting threads soon sleep: a shared machine
    return app::run_program(argc, argv, [](int argc, char** argv) {
        app::Options opt{"bench_dem", "Times DEM steps of a settled packing."};
        programs::add_column_options(opt, {.column_diameter = 0.14, .column_height = 0.45});
        app::add_material_options(opt);
        opt.add_string("packing", "", "packing CSV (x,y,z,radius[,species]) to start from");
        opt.add_string("restart", "",
                       "checkpoint of water_bed or air_bed to start from: its particles, contact histories and held "
                       "fluid forces, column and material (the list is rebuilt with --skin)");
        opt.add_string("write-packing", "",
                       "write the starting particles as a packing CSV to FILE first (for a side-by-side run of "
                       "another DEM code on the same particles, as bench/liggghts/csv_to_data.py converts it)");
        opt.add_int("steps", 2000, "timed DEM steps", {.min = 1});
        opt.add_int("warmup", 200, "untimed DEM steps first", {.min = 0});
        opt.add_int("threads", 1, "OpenMP threads", {.min = 1, .max = 1024});
        opt.add_double("dt", 5e-6, "DEM time step [s]", {.min = 0.0, .min_open = true, .max = 1e-3});
        opt.add_double("skin", 0.0, "Verlet skin [m] (0: 0.2 of the smallest diameter)", {.min = 0.0});
        if (!opt.parse(argc, argv)) return 0;
        const std::string restart = opt.text("restart");
        programs::BenchmarkBed bed = programs::benchmark_bed(opt);
        const geometry::Column column = bed.column;
        particles::ParticleSet packing = std::move(bed.particles);
        const dem::SpeciesTable<> species = programs::species_of(packing, bed.material);
        dem::DemSettings s;
        s.time_step = opt.real("dt");
        s.execution.threads = static_cast<int>(opt.integer("threads"));
        s.skin = opt.real("skin");
        dem::DemSolver<> dem(std::move(packing), species, column, s);
        if (!restart.empty()) {
            // The run's DEM state: its list, contact histories and forces; rebuilt for another --skin.
            io::read_checkpoint(restart, [&](io::StateReader& r) { state::visit_nested(r, "model/dem", dem); });
            dem.after_restore();
            if (opt.given("skin")) dem.refresh(/*positions_changed=*/true);
        }
        if (!opt.text("write-packing").empty()) io::write_packing_csv(opt.text("write-packing"), dem.particles());
        const std::size_t n = dem.particles().size();
        fmt::print("bench_dem: {} particles, {} ; dt {:.3g} s ({:.3f} of Rayleigh), skin {:.3g} m, {} thread(s)\n", n,
                   column.describe(), s.time_step, s.time_step / dem.rayleigh_time_step(), dem.settings().skin,
                   dem.threads());
        dem.run(static_cast<std::uint64_t>(opt.integer("warmup")));
        dem.reset_timings();
        const auto steps = static_cast<std::uint64_t>(opt.integer("steps"));
        const auto t0 = std::chrono::steady_clock::now();
        dem.run(steps);
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        const dem::DemTimings& after = dem.timings();
        const double list_per_particle = static_cast<double>(dem.neighbor_list().size()) / static_cast<double>(n);
        const double coordination = dem.update_coordination_numbers();
        fmt::print("half-list neighbours per particle {:.2f}; contacts per particle (coordination number) {:.2f}\n",
                   list_per_particle, coordination);
        fmt::print("list rebuilds {} in {} steps\n", after.rebuilds, steps);
        fmt::print("time split: neighbour build {:.3f} s, contact forces {:.3f} s, integration {:.3f} s, total {:.3f} s\n",
                   after.neighbor, after.contact, after.integrate, wall);
        fmt::print("particle_steps_per_second={:.4g}\n", static_cast<double>(n) * static_cast<double>(steps) / wall);
        return 0;
    });
}
