// bench_cfd_dem_mpi: the coupled CFD-DEM step over MPI ranks (parallel::DistributedCfdDem), run
// with mpirun, from a checkpoint of water_bed or air_bed (a fluidized or bubbling bed: its
// particles with their velocities and spins, and its fluid fields; the contact histories start
// from zero, so the first steps are not timed), one thread per rank, the particles' slabs along z
// cut through the bed (--cuts), the fluid's the same or by open cells (--fluid-cuts). Prints each
// rank's particles and layers and the load imbalance; --stack N repeats the bed and fluid N times
// along z (weak scaling on N ranks). Last line:
// simulated_seconds_per_wall_hour=<number> (the slowest rank's wall time). Compare with
// bench_cfd_dem --restart on one rank. Built with -DGRAINFLOW_MPI=ON.
#include "common/bed_options.hpp"
#include "common/fluidized_bed.hpp"
#include <grainflow/coupling/drag/di_felice.hpp>
#include <grainflow/coupling/void_fraction/divided.hpp>
#include <grainflow/core/state.hpp>
#include <grainflow/io/checkpoint.hpp>
#include <grainflow/parallel/distributed_cfd_dem.hpp>
#include <algorithm>
#include <chrono>
#include <fmt/core.h>
#include <optional>
#include <string_view>
#include <type_traits>
#include <vector>

using namespace grainflow;

namespace {

using Model = parallel::DistributedCfdDem<dem::HertzMindlin, dem::rolling::ConstantTorque, coupling::drag::DiFelice,
                                          coupling::void_fraction::Divided>;

/// `copies` of the bed one above the other, each `height` above the last (ids after the last
/// copy's): the weak-scaling bed, as many copies as ranks.
particles::ParticleSet stacked(const particles::ParticleSet& bed, int copies, double height) {
    particles::ParticleSet out = bed;
    for (int c = 1; c < copies; ++c) {
        particles::ParticleSet copy = bed;
        for (Vec3& x : copy.position) x.z() += c * height;
        for (auto& id : copy.id) id += static_cast<std::decay_t<decltype(id)>>(c * bed.size());
        out.for_each_field([&](const char* name, auto& field) {
            copy.for_each_field([&](const char* other, auto& more) {
                if constexpr (std::is_same_v<decltype(field), decltype(more)>)
                    if (std::string_view(name) == other) field.insert(field.end(), more.begin(), more.end());
            });
        });
    }
    return out;
}

/// The fluid state of `from` (nz layers) in `to` (copies x nz layers), repeated layer for layer:
/// the cell and x, y face fields nz layers per copy, the z faces' top layer once at the top.
template <class From, class To>
void stack_fluid_state(From& from, To& to, int nz, int copies) {
    std::vector<void*> fields;
    from.visit_state([&](const auto&, auto& f) { fields.push_back(&f); });
    std::size_t next = 0;
    to.visit_state([&](const auto& name, auto& f) {
        using T = std::remove_reference_t<decltype(f)>;
        const T& src = *static_cast<T*>(fields.at(next++));
        if constexpr (requires { src.size(); src.begin(); typename T::value_type; } && !std::is_same_v<T, std::string>) {
            const std::string n(name);
            const int layers = n == "w" || n == "flux_z" || n == "gradp_z" ? nz + 1 : nz;
            if (src.size() % static_cast<std::size_t>(layers) != 0)
                throw error(fmt::format("fluid field {} of {} values is not {} layers", n, src.size(), layers));
            const std::size_t per_layer = src.size() / static_cast<std::size_t>(layers);
            f.clear();
            for (int c = 0; c < copies; ++c)
                f.insert(f.end(), src.begin(), src.begin() + static_cast<std::ptrdiff_t>(per_layer * nz));
            if (layers == nz + 1) f.insert(f.end(), src.end() - static_cast<std::ptrdiff_t>(per_layer), src.end());
        } else {
            f = src;
        }
    });
}

}  // namespace

int main(int argc, char** argv) {
    parallel::MpiSession mpi(argc, argv);
    const parallel::Communicator world;
    return parallel::run_on_ranks(world, [&] {
        app::Options opt{"bench_cfd_dem_mpi", "Times coupled CFD-DEM steps of a checkpointed bed over MPI ranks."};
        opt.add_string("restart", "", "checkpoint of water_bed or air_bed to start from (its bed, fluid, grid and Us)");
        opt.add_int("steps", 50, "timed coupling steps", {.min = 1});
        opt.add_int("warmup", 5, "untimed coupling steps first (the contact histories build up again)", {.min = 0});
        opt.add_choice("cuts", "work", {"work", "particles", "cells"},
                       "where the slabs are cut: work (each slab about as much of the coupled step's work, its "
                       "particles and open cells at their costs), particles, or cells");
        opt.add_choice("fluid-cuts", "same", {"same", "cells"},
                       "the fluid's slabs: the same as the particles' (--cuts), or cut by open cells whatever the "
                       "particles' cut, at multiples of 4 layers (the mapping's fields and the fluid's cell values "
                       "then go between the two cuts every step)");
        opt.add_int("stack", 1,
                    "weak scaling: this many copies of the checkpoint's bed and fluid one above the other in a column "
                    "as many times as tall (give as many as ranks, the particles' and fluid's cuts then fall between "
                    "the copies)",
                    {.min = 1, .max = 64});
        opt.add_double("particle-over-cell", 4.3,
                       "with --cuts work: a particle's work in a coupling step over an open cell's (4.3: the DEM, "
                       "mapping and forces at 2.7 us per particle against the fluid's 0.63 us per cell, measured on "
                       "the water bed, docs/performance.md section 4)",
                       {.min = 0.0});
        if (!opt.parse(argc, argv)) return 0;
        const std::string restart = opt.text("restart");
        if (restart.empty()) throw error("give --restart FILE.h5 (water_bed or air_bed write checkpoint.h5)");
        const app::Options run = programs::options_of_checkpoint(restart);
        const std::string program = programs::program_of_checkpoint(restart);
        if (run.text("drag") != "difelice" || run.text("void-fraction") != "divided" ||
            run.text("contact") != "hertz-mindlin" || run.text("rolling") != "constant-torque")
            grainflow::detail::fail("--restart {}: the run used --contact {} --rolling {} --drag {} --void-fraction {}; "
                                    "bench_cfd_dem_mpi times the study's model (hertz-mindlin, constant-torque, "
                                    "difelice, divided)",
                                    restart, run.text("contact"), run.text("rolling"), run.text("drag"),
                                    run.text("void-fraction"));
        programs::BedModelSpec spec = programs::model_spec_from(run, programs::default_medium_of(program));
        spec.threads = 1;

        // The one-rank model restored from the checkpoint, on every rank: the bed and the fluid
        // the model over ranks starts from.
        std::optional<Model> model;
        double start = 0.0;  // the checkpoint's time (the model over ranks counts its own from 0)
        {
            auto one = programs::make_bed_model(spec, programs::particles_of_checkpoint(restart),
                                                coupling::drag::DiFelice{}, coupling::void_fraction::Divided{});
            io::read_checkpoint(restart, [&](io::StateReader& r) { state::visit_nested(r, "model", one); });
            one.after_restore();
            start = one.time();
            const int copies = static_cast<int>(opt.integer("stack"));
            const particles::ParticleSet bed = stacked(one.particles(), copies, spec.column.height());
            if (copies > 1) {
                spec.column = spec.column.is_cylinder()
                                  ? geometry::Column::cylinder(spec.column.diameter(), copies * spec.column.height())
                                  : geometry::Column::box(spec.column.width_x(), spec.column.width_y(),
                                                          copies * spec.column.height());
                spec.cells[2] *= copies;
            }
            dem::DemSettings ds = one.dem().settings();
            ds.execution = ExecutionContext{1};
            ds.skin = parallel::default_skin(bed);
            const auto box = spec.column.bounding_box();
            parallel::BlockDecomposition blocks({1, 1, world.size()}, spec.cells, box.lo, box.hi, world.size(),
                                                parallel::min_block_thickness(bed, ds.skin));
            const fluid::Grid grid(spec.column, spec.cells);
            if (opt.text("cuts") == "particles") {
                blocks.balance(bed.position);
            } else if (opt.text("cuts") == "work") {
                std::vector<double> work(static_cast<std::size_t>(grid.nz()), 0.0);
                for (const Vec3& x : bed.position) {
                    const int k = std::clamp(static_cast<int>((x.z() - grid.origin().z()) / grid.dz()), 0, grid.nz() - 1);
                    work[static_cast<std::size_t>(k)] += opt.real("particle-over-cell");
                }
                const std::vector<double> open = parallel::open_cells_per_layer(grid);
                for (std::size_t k = 0; k < work.size(); ++k) work[k] += open[k];
                blocks.balance_layers(2, work);
            }
            const parallel::BlockDecomposition fluid_blocks = opt.text("fluid-cuts") == "cells"
                                                                  ? parallel::slabs_by_open_cells(grid, world.size())
                                                                  : blocks;
            const auto slab = parallel::GridSlab::of(world, fluid_blocks);
            fluid::PisoSettings piso = one.fluid().settings();
            piso.execution = ExecutionContext{1};
            Model::Fluid fluid(grid, one.fluid().fluid(), piso, parallel::SlabPressureSolver(slab), slab);
            // The fluid's fields are the whole grid's on every rank, as the checkpoint holds them.
            if (copies == 1) {
                io::read_checkpoint(restart, [&](io::StateReader& r) { state::visit_nested(r, "model/fluid", fluid); });
            } else {
                auto base = fluid::make_vans_piso(one.fluid().grid(), spec.medium, piso);
                io::read_checkpoint(restart, [&](io::StateReader& r) { state::visit_nested(r, "model/fluid", base); });
                stack_fluid_state(base, fluid, one.fluid().grid().nz(), copies);
            }
            fluid.after_restore();
            // The model over ranks counts its time from 0: past the inlet ramp the inlet stays at Us.
            coupling::CouplingSettings cs = one.settings();
            if (cs.inlet_ramp_time > 0.0 && start < cs.inlet_ramp_time)
                grainflow::detail::fail("--restart {}: the checkpoint at t = {} s lies within the run's inlet ramp "
                                        "({} s): give a checkpoint after it",
                                        restart, start, cs.inlet_ramp_time);
            cs.inlet_ramp_time = 0.0;
            model.emplace(parallel::DistributedDem<>(world, blocks, bed, programs::species_of(bed, spec.material),
                                                     spec.column, ds),
                          std::move(fluid), spec.medium, cs);
        }
        Model& m = *model;
        for (long s = 0; s < opt.integer("warmup"); ++s) m.step();
        const auto steps = static_cast<std::uint64_t>(opt.integer("steps"));
        const double t_begin = m.time();
        m.reset_timings();
        world.barrier();
        const auto t0 = std::chrono::steady_clock::now();
        for (std::uint64_t s = 0; s < steps; ++s) m.step();
        const double wall = world.max(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
        const double simulated = m.time() - t_begin;
        const double imbalance = m.dem().load_imbalance();
        struct Row {
            double owned, ghosts, particle_layers, layers, mapping, fluid, pressure, forces, dem, dem_local, ghost_refresh,
                redistribution;
        };
        const auto& t = m.timings();
        const auto& td = m.dem().timings();
        const auto rows = world.all_gather(Row{static_cast<double>(m.dem().owned_count()),
                                               static_cast<double>(m.dem().ghost_count()),
                                               static_cast<double>(m.dem().decomposition().cell_end(world.rank())[2] -
                                                                   m.dem().decomposition().cell_begin(world.rank())[2]),
                                               static_cast<double>(m.fluid().domain().layer_end() -
                                                                   m.fluid().domain().layer_begin()),
                                               t.mapping, t.fluid, t.fluid_pressure, t.forces, t.dem, td.local_step,
                                               td.ghost_refresh + td.reduction, td.redistribution});
        if (world.rank() == 0) {
            fmt::print("bench_cfd_dem_mpi: {} particles from {} checkpoint {} at t = {:.4g} s, {}, grid {}x{}x{}, {}; "
                       "{} ranks x 1 thread, particles' slabs cut by {}, the fluid's {}\n",
                       m.dem().total_count(), program, restart, start, spec.column.describe(), spec.cells[0],
                       spec.cells[1], spec.cells[2], spec.medium.name, world.size(), opt.text("cuts"),
                       opt.text("fluid-cuts") == "same" ? "the same" : "by open cells");
            for (int r = 0; r < world.size(); ++r) {
                const Row& w = rows[static_cast<std::size_t>(r)];
                fmt::print("rank {}: {:.0f} owned particles, {:.0f} ghosts, {:.0f} particle layers, {:.0f} fluid layers; "
                           "mapping {:.2f} s, fluid "
                           "{:.2f} s (pressure {:.2f}), forces {:.2f} s, DEM {:.2f} s (local steps {:.2f}, ghost "
                           "refresh and reductions {:.2f}, redistributions {:.2f})\n",
                           r, w.owned, w.ghosts, w.particle_layers, w.layers, w.mapping, w.fluid, w.pressure, w.forces, w.dem,
                           w.dem_local, w.ghost_refresh, w.redistribution);
            }
            fmt::print("{} coupling steps ({} warm-up first), {:.4g} s simulated in {:.2f} s wall; load imbalance "
                       "{:.3f}; {} redistributions\n",
                       steps, opt.integer("warmup"), simulated, wall, imbalance, m.dem().redistributions());
            fmt::print("simulated_seconds_per_wall_hour={:.4g}\n", simulated / wall * 3600.0);
        }
        return 0;
    });
}
