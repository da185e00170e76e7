// bench_dem: DEM steps of a packing (gravity, the column's walls, no fluid) and their rate.
// Last line: particle_steps_per_second=<number>.
#include "common/bed_options.hpp"
#include <grainflow/dem/dem_solver.hpp>
#include <grainflow/io/packing_csv.hpp>
#include <chrono>
#include <fmt/core.h>

using namespace grainflow;

int main(int argc, char** argv) {
    return app::run_program(argc, argv, [](int argc, char** argv) {
        app::Options opt{"bench_dem", "Times DEM steps of a settled packing."};
        programs::add_column_options(opt, {.column_diameter = 0.14, .column_height = 0.45});
        app::add_material_options(opt);
        opt.add_string("packing", "", "packing CSV (x,y,z,radius[,species]) to start from; required");
        opt.add_int("steps", 2000, "timed DEM steps", {.min = 1});
        opt.add_int("warmup", 200, "untimed DEM steps first", {.min = 0});
        opt.add_int("threads", 1, "OpenMP threads", {.min = 1, .max = 1024});
        opt.add_double("dt", 5e-6, "DEM time step [s]", {.min = 0.0, .min_open = true, .max = 1e-3});
        opt.add_double("skin", 0.0, "Verlet skin [m] (0: 0.2 of the smallest diameter)", {.min = 0.0});
        if (!opt.parse(argc, argv)) return 0;
        if (opt.text("packing").empty()) throw error("--packing FILE.csv is required (settle_bed writes one)");

        const geometry::Column column = programs::column_from(opt);
        const particles::Material material = app::material_from(opt);
        auto packing = io::read_packing_csv(opt.text("packing"), column, material.density);
        std::uint32_t nspecies = 1;
        for (auto s : packing.species) nspecies = std::max(nspecies, s + 1);
        particles::SpeciesTable species(std::vector<particles::Material>(nspecies, material), material);
        dem::DemSettings s;
        s.time_step = opt.real("dt");
        s.threads = static_cast<int>(opt.integer("threads"));
        programs::set_threads(opt.integer("threads"));
        s.skin = opt.real("skin");
        dem::DemSolver<> dem(std::move(packing), species, column, s);
        const std::size_t n = dem.particles().size();
        fmt::print("bench_dem: {} particles, {} ; dt {:.3g} s ({:.3f} of Rayleigh), skin {:.3g} m, {} thread(s)\n", n,
                   column.describe(), s.time_step, s.time_step / dem.rayleigh_time_step(), dem.settings().skin,
                   dem.threads());
        dem.run(static_cast<std::uint64_t>(opt.integer("warmup")));
        const dem::DemTimings before = dem.timings();
        const auto steps = static_cast<std::uint64_t>(opt.integer("steps"));
        const auto t0 = std::chrono::steady_clock::now();
        dem.run(steps);
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        const dem::DemTimings& after = dem.timings();
        const double list_per_particle = static_cast<double>(dem.neighbor_list().size()) / static_cast<double>(n);
        const double coordination = dem.update_coordination_numbers();
        fmt::print("half-list neighbours per particle {:.2f}; contacts per particle (coordination number) {:.2f}\n",
                   list_per_particle, coordination);
        fmt::print("list rebuilds {} in {} steps\n", after.rebuilds - before.rebuilds, steps);
        fmt::print("time split: neighbour build {:.3f} s, contact forces {:.3f} s, integration {:.3f} s, total {:.3f} s\n",
                   after.neighbor - before.neighbor, after.contact - before.contact,
                   after.integrate - before.integrate, wall);
        fmt::print("particle_steps_per_second={:.4g}\n", static_cast<double>(n) * static_cast<double>(steps) / wall);
        return 0;
    });
}
