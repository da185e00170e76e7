// bench_cfd_dem: the reference study's water bed at 3 Umf (Di Felice, Divided, medium grid) from
// a settled packing, for --end-time of simulated time; prints the time split of the coupled
// step. Last line: simulated_seconds_per_wall_hour=<number>.
#include "common/bed_options.hpp"
#include <grainflow/correlations/fluidization.hpp>
#include <grainflow/coupling/cfd_dem.hpp>
#include <grainflow/coupling/health.hpp>
#include <grainflow/coupling/drag/di_felice.hpp>
#include <grainflow/coupling/void_fraction/divided.hpp>
#include <grainflow/io/packing_csv.hpp>
#include <chrono>
#include <cmath>
#include <fmt/core.h>

using namespace grainflow;

int main(int argc, char** argv) {
    return app::run_program(argc, argv, [](int argc, char** argv) {
        app::Options opt{"bench_cfd_dem", "Times the coupled CFD-DEM step on the reference study's water bed at 3 Umf."};
        programs::add_column_options(opt, {.column_diameter = 0.14, .column_height = 0.45});
        app::add_material_options(opt);
        opt.add_string("packing", "", "settled packing CSV (x,y,z,radius[,species]) as settle_bed writes it; required");
        opt.add_double("end-time", 0.02, "simulated time [s]", {.min = 0.0, .min_open = true, .max = 1e4});
        opt.add_double("us-over-umf", 3.0, "superficial velocity as a multiple of the Wen-Yu Umf of the small particles",
                       {.min = 0.0, .max = 1000.0});
        opt.add_double("d-small", 3e-3, "diameter of the small particles, for Umf [m]", {.min = 0.0, .min_open = true, .max = 0.1});
        opt.add_double("dt-dem", 5e-6, "DEM time step [s]", {.min = 0.0, .min_open = true, .max = 1e-3});
        opt.add_int("coupling-interval", 40, "DEM steps per CFD step", {.min = 1, .max = 100000});
        opt.add_int_list("cells", {37, 39, 105}, "fluid cells NX,NY,NZ (default: the paper's medium grid)", {.min = 3, .max = 100000}, 3);
        opt.add_int("threads", 1, "OpenMP threads", {.min = 1, .max = 1024});
        if (!opt.parse(argc, argv)) return 0;
        if (opt.text("packing").empty()) throw error("--packing FILE.csv is required (settle_bed writes one)");

        const geometry::Column column = programs::column_from(opt);
        const particles::Material material = app::material_from(opt);
        const media::Fluid water = media::water();
        const double umf = correlations::wen_yu_umf(water, opt.real("d-small"), material.density);
        const double us = opt.real("us-over-umf") * umf;
        const auto& cells = opt.int_list("cells");
        const std::array<int, 3> n{static_cast<int>(cells[0]), static_cast<int>(cells[1]), static_cast<int>(cells[2])};
        const int threads = static_cast<int>(opt.integer("threads"));
        programs::set_threads(threads);

        auto packing = io::read_packing_csv(opt.text("packing"), column, material.density);
        std::uint32_t nspecies = 1;
        for (auto s : packing.species) nspecies = std::max(nspecies, s + 1);
        particles::SpeciesTable species(std::vector<particles::Material>(nspecies, material), material);
        dem::DemSettings ds;
        ds.time_step = opt.real("dt-dem");
        ds.threads = threads;
        dem::DemSolver<> dem(std::move(packing), species, column, ds);
        using Model = coupling::CfdDem<fluid::VansPiso<>, dem::HertzMindlin, dem::rolling::ConstantTorque,
                                       coupling::drag::DiFelice, coupling::void_fraction::Divided>;
        const double dt_ratio = ds.time_step / dem.rayleigh_time_step();
        Model model(std::move(dem), fluid::Grid(column, n), water,
                    {us, static_cast<int>(opt.integer("coupling-interval"))});
        const std::size_t np = model.particles().size();
        fmt::print("bench_cfd_dem: {} particles, {}, grid {}x{}x{}, water; Us {:.4g} m/s = {:.3g} Umf; dt_DEM {:.3g} s "
                   "({:.3f} of Rayleigh), dt_CFD {:.3g} s; {} thread(s)\n",
                   np, column.describe(), n[0], n[1], n[2], us, us / umf, ds.time_step, dt_ratio,
                   model.cfd_time_step(), threads);

        const auto steps = std::max<std::uint64_t>(1, std::llround(opt.real("end-time") / model.cfd_time_step()));
        double max_courant = 0.0, health_seconds = 0.0;
        coupling::RunHealth health;  // the programs' check after every coupling step, timed on its own
        const auto t0 = std::chrono::steady_clock::now();
        for (std::uint64_t s = 0; s < steps; ++s) {
            model.step();
            const auto th = std::chrono::steady_clock::now();
            health.check(model);
            health_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - th).count();
            max_courant = std::max(max_courant, model.fluid().last_stats().max_courant);
        }
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        const auto& tm = model.timings();
        const double total = tm.total();
        auto share = [&](double x) { return total > 0 ? 100.0 * x / total : 0.0; };
        fmt::print("{} coupling steps ({} DEM steps), {:.4g} s simulated in {:.2f} s wall; max Courant {:.3f}\n", steps,
                   steps * static_cast<std::uint64_t>(opt.integer("coupling-interval")), model.time(), wall,
                   max_courant);
        fmt::print("time split: DEM {:.2f} s ({:.1f} %), mapping {:.2f} s ({:.1f} %), fluid {:.2f} s ({:.1f} %), forces "
                   "{:.2f} s ({:.1f} %)\n",
                   tm.dem, share(tm.dem), tm.mapping, share(tm.mapping), tm.fluid, share(tm.fluid), tm.forces,
                   share(tm.forces));
        fmt::print("run health check: {:.3f} ms per coupling step ({:.2f} % of the step); max overlap {:.2f} % of a radius\n",
                   1e3 * health_seconds / static_cast<double>(steps), 100.0 * health_seconds / std::max(wall - health_seconds, 1e-12),
                   100.0 * health.last().overlap.ratio);
        fmt::print("simulated_seconds_per_wall_hour={:.4g}\n", model.time() / wall * 3600.0);
        return 0;
    });
}
