// water_bed_mpi and air_bed_mpi (fluidized_bed_mpi.hpp), compiled once for both.
#include "fluidized_bed_mpi.hpp"
#include "bed_model.hpp"
#include "bed_options.hpp"
#include "fluidized_bed.hpp"
#include "run_spec.hpp"
#include <grainflow/app/case_file.hpp>
#include <grainflow/correlations/fluidization.hpp>
#include <grainflow/coupling/drag/di_felice.hpp>
#include <grainflow/coupling/void_fraction/divided.hpp>
#include <grainflow/io/atomic_file.hpp>
#include <grainflow/io/csv_series.hpp>
#include <grainflow/io/packing_csv.hpp>
#include <grainflow/io/summary_json.hpp>
#include <grainflow/parallel/bed_measures.hpp>
#include <grainflow/parallel/checkpoint.hpp>
#include <grainflow/parallel/distributed_cfd_dem.hpp>
#include <grainflow/parallel/distributed_packing.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fmt/core.h>
#include <algorithm>
#include <fstream>
#include <iterator>
#include <sstream>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace grainflow::programs {

namespace mpi_run {

using Model = parallel::DistributedCfdDem<dem::HertzMindlin, dem::rolling::ConstantTorque, coupling::drag::DiFelice,
                                          coupling::void_fraction::Divided>;

/// The one-rank programs' options that the run over ranks does not have (yet), by name.
inline void refuse_one_rank_options(const app::Options& opt, const char* name) {
    for (const char* o : {"lacey-min-particles", "lacey-composition", "pdf-bins", "lacey-from", "radial-profile-from",
                          "axial-profile-from", "write-every", "stop-at", "dry-run"})
        if (opt.chosen(o))
            grainflow::detail::fail("--{} is not supported by {} yet (its analysers and snapshots read the whole bed, "
                                    "which is not gathered over ranks): leave it out, or run the one-rank program",
                                    o, name);
    const std::pair<const char*, const char*> study[] = {{"contact", "hertz-mindlin"},
                                                         {"rolling", "constant-torque"},
                                                         {"drag", "difelice"},
                                                         {"void-fraction", "divided"},
                                                         {"pressure-solver", "multigrid"},
                                                         {"difelice-reynolds", ""}};
    for (const auto& [o, value] : study)
        if (opt.chosen(o) && opt.text(o) != value)
            grainflow::detail::fail("--{} {}: {} runs the study's model over ranks (--contact hertz-mindlin --rolling "
                                    "constant-torque --drag difelice --void-fraction divided --pressure-solver "
                                    "multigrid); run the one-rank program for another",
                                    o, opt.text(o), name);
    if (opt.chosen("normal-force-clamp"))
        grainflow::detail::fail("--normal-force-clamp is not supported by {} yet: leave it out", name);
}

/// The particles' blocks (slabs along z balanced by the particles) and the fluid's (by open
/// cells at multiples of 4 layers, or the particles'), checked on every rank alike.
struct Cuts {
    parallel::BlockDecomposition particles, fluid;
};
inline Cuts cuts_for(const parallel::Communicator& world, const app::Options& opt, const RunSpec& spec,
                     const particles::ParticleSet& bed, double skin) {
    const parallel::RankGrid ranks = opt.text("decomposition").empty()
                                         ? parallel::RankGrid{1, 1, world.size()}
                                         : parallel::parse_decomposition(opt.text("decomposition"));
    if (ranks[0] != 1 || ranks[1] != 1)
        grainflow::detail::fail("--decomposition {},{},{}: the coupled model over ranks cuts along z only: give "
                                "1,1,{} (slabs along the column axis)",
                                ranks[0], ranks[1], ranks[2], world.size());
    const auto box = spec.column.bounding_box();
    parallel::BlockDecomposition particles(ranks, spec.cells, box.lo, box.hi, world.size(),
                                           parallel::min_block_thickness(bed, skin));
    particles.balance(bed.position);
    if (opt.text("fluid-cuts") == "particles") return {particles, particles};
    return {particles, parallel::slabs_by_open_cells(fluid::Grid(spec.column, spec.cells), world.size())};
}

/// A continued run's options against those its run was started with (`started`: one
/// `--name=value` per line, as RunSpec::arguments), the continuable ones aside: a restart with
/// other physics would continue a run that never was.
inline void check_same_run(const std::string& started, const std::string& given, const std::filesystem::path& file) {
    auto lines = [](const std::string& text) {
        std::vector<std::string> out;
        std::stringstream in(text);
        std::string line;
        while (std::getline(in, line))
            if (line.size() > 2 && !continuable(line.substr(2, line.find('=') - 2))) out.push_back(line);
        std::sort(out.begin(), out.end());
        return out;
    };
    const std::vector<std::string> a = lines(started), b = lines(given);
    if (a == b) return;
    std::vector<std::string> only_started, only_given;
    std::set_difference(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(only_started));
    std::set_difference(b.begin(), b.end(), a.begin(), a.end(), std::back_inserter(only_given));
    grainflow::detail::fail("--restart: the run was started with {} and this one gives {}: give the run's own options "
                            "again (listed in {}), changing only the end time, output, threads, progress or checkpoint "
                            "interval",
                            only_started.empty() ? std::string("no other option") : only_started.front(),
                            only_given.empty() ? std::string("no such option") : only_given.front(), file.string());
}

/// The rows of a timeseries.csv (after its header), as numbers.
inline std::vector<std::vector<double>> read_series(const std::filesystem::path& path) {
    std::ifstream in(path);
    std::string line;
    std::getline(in, line);  // the header
    std::vector<std::vector<double>> rows;
    while (std::getline(in, line)) {
        std::vector<double> row;
        std::stringstream fields(line);
        std::string v;
        while (std::getline(fields, v, ',')) row.push_back(std::stod(v));
        if (row.size() >= 3) rows.push_back(std::move(row));
    }
    return rows;
}

}  // namespace mpi_run

int run_fluidized_bed_mpi(int argc, char** argv, const char* name, const media::Fluid& default_medium) {
    using namespace mpi_run;
    using clock = std::chrono::steady_clock;
    parallel::MpiSession mpi(argc, argv);
    const parallel::Communicator world;
    // Every rank parses the same options and meets the same errors; rank 0 alone prints, and
    // every rank exits with the same code.
    return parallel::run_on_ranks(world, [&] {
        app::Options opt = make_options(name, default_medium);
        opt.add_string("decomposition", "", "ranks along x, y and z as NX,NY,NZ (default and only 1,1,<ranks>: slabs "
                                            "along z)");
        opt.add_choice("fluid-cuts", "cells", {"cells", "particles"},
                       "the fluid's slabs: by open cells at multiples of 4 layers (each phase balanced on its own; "
                       "the fields go between the two cuts each step), or the particles' slabs");
        opt.add_double("rebalance-above", 1.05,
                       "move the particles' cuts to balance their counts again whenever the load imbalance (largest "
                       "owned count over the mean) is above this",
                       {.min = 1.0});
        opt.add_flag("keep-cuts", "keep the particles' cuts of the start all run (no rebalancing)");
        if (world.rank() != 0 && !std::freopen("/dev/null", "w", stdout))  // --help from rank 0 only
            throw error("cannot silence the output of the ranks above 0 (/dev/null)");
        if (!app::parse_with_case(opt, argc, argv)) return 0;
        refuse_one_rank_options(opt, name);
        std::filesystem::path restart = std::filesystem::path(opt.text("restart")).lexically_normal();
        if (!restart.empty() && !restart.has_filename()) restart = restart.parent_path();  // "dir/" -> "dir"
        if (!restart.empty() && !std::filesystem::exists(restart / "checkpoint_index.txt"))
            grainflow::detail::fail("--restart {}: no checkpoint_index.txt there; give the checkpoint folder of a run "
                                    "of {} (<out>/checkpoint)",
                                    restart.string(), name);
        RunSpec spec = run_spec_from(opt, name, default_medium);
        const dem::LayeredBedSpec bed_spec = bed_spec_from(opt);
        dem::check_time_step(spec.dt_dem, dem::rayleigh_time_step(spec.material, 0.5 * bed_spec.small.diameter));

        // The bed: the given packing, the packing this run wrote at its start (a restart), or
        // poured and settled over the ranks.
        const auto wall_start = clock::now();
        particles::ParticleSet bed;
        // A continued run is the run it continues: the same options but the continuable ones.
        const std::filesystem::path run_options = restart / "run_options.txt";
        if (!restart.empty()) {
            std::ifstream in(run_options);
            if (!in)
                grainflow::detail::fail("--restart {}: {} is missing; give the checkpoint folder of a run of {}",
                                        restart.string(), run_options.string(), name);
            const std::string started((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
            check_same_run(started, spec.arguments, run_options);
        }
        // Without --packing a continued run rebuilds its model on the packing its start settled,
        // beside its checkpoint folder.
        const std::filesystem::path packing =
            !opt.text("packing").empty()
                ? std::filesystem::path(opt.text("packing"))
                : (!restart.empty() ? restart.parent_path() / "packing.csv" : std::filesystem::path());
        if (!packing.empty()) {
            bed = io::read_packing_csv(packing, spec.column, spec.material.density);
        } else {
            dem::LayeredBedSpec s = bed_spec;
            s.threads = spec.threads;
            s.time_step = spec.dt_dem;  // the run's own step (fluidized_bed.cpp says why)
            const auto cut = parallel::SettlingDecomposition::of({1, 1, world.size()}, spec.column, s);
            fmt::print("{}: no --packing given; settling the layered bed over {} ranks first\n", name, world.size());
            auto last = clock::now();
            auto [settled, report] = parallel::layered_binary_bed(world, cut, spec.column, s, [&](double t, double ke, const auto&) {
                if (spec.progress_every > 0.0 &&
                    std::chrono::duration<double>(clock::now() - last).count() >= spec.progress_every) {
                    fmt::print("  settling: t = {:.4f} s, kinetic energy per particle {:.3g} J\n", t, ke);
                    std::fflush(stdout);
                    last = clock::now();
                }
            });
            fmt::print("  settled {} particles in {:.3f} s simulated: bed height {:.4f} m\n", report.particles,
                       report.settle_time, report.bed_height);
            bed = std::move(settled);
            if (world.rank() == 0) {
                std::filesystem::create_directories(spec.out);
                io::write_packing_csv(spec.out / "packing.csv", bed);
            }
        }

        // The model over the ranks, with the one-rank model's settings.
        const ModelSettings ms = model_settings(spec);
        dem::DemSettings ds = ms.dem;
        ds.skin = parallel::default_skin(bed);
        const Cuts cuts = cuts_for(world, opt, spec, bed, ds.skin);
        const auto slab = parallel::GridSlab::of(world, cuts.fluid);
        const double slab_thickness = bed.min_radius();  // the bed height's profile slabs, as water_bed's
        const std::size_t particles_initial = bed.size();
        const double weight = correlations::bed_weight_per_area(spec.medium, bed, spec.column);
        Model model(parallel::DistributedDem<>(world, cuts.particles, bed, species_of(bed, spec.material), spec.column, ds),
                    Model::Fluid(fluid::Grid(spec.column, spec.cells), {spec.medium.density, spec.medium.viscosity},
                                 ms.piso, parallel::SlabPressureSolver(slab), slab),
                    spec.medium, ms.coupling);
        bed = {};  // each rank holds its own particles from here
        if (!restart.empty()) parallel::read_checkpoint(restart, model);
        const double cfd_dt = model.cfd_time_step();
        const auto interval = static_cast<std::uint64_t>(spec.coupling_interval);
        auto coupling_step = [&] { return static_cast<long long>(model.step_count() / interval); };
        const long long end_step = std::llround(spec.end_time / cfd_dt);
        if (end_step <= coupling_step())
            grainflow::detail::fail("--end-time {} s is not after the run's time {:.6g} s: give a later end time",
                                    spec.end_time, model.time());
        fmt::print("{}: {} particles on {} ranks (particles' slabs cut by their count, the fluid's {}); {}, grid "
                   "{}x{}x{}, {}; Us {:.4g} m/s = {:.3g} Umf; bed weight {:.1f} Pa; to t = {} s\n",
                   name, particles_initial, world.size(), opt.text("fluid-cuts") == "cells" ? "by cells" : "the same",
                   spec.column.describe(), spec.cells[0], spec.cells[1], spec.cells[2], spec.medium.name, spec.us,
                   spec.us / spec.umf, weight, spec.end_time);

        std::filesystem::create_directories(spec.out / "checkpoint");
        if (world.rank() == 0) {
            io::write_text_atomically(spec.out / "case.toml", [&](std::ostream& os) { os << spec.resolved_case; });
            // What a --restart of this run must give again.
            if (restart.empty() || std::filesystem::absolute(restart) != std::filesystem::absolute(spec.out / "checkpoint"))
                io::write_text_atomically(spec.out / "checkpoint" / "run_options.txt",
                                          [&](std::ostream& os) { os << spec.arguments; });
        }
        // Rank 0 writes the series; a continued run drops what the run wrote after its checkpoint.
        std::optional<io::CsvSeries> series;
        if (world.rank() == 0)
            series.emplace(spec.out / "timeseries.csv",
                           std::vector<std::string>{"time", "bed_height", "pressure_drop", "max_courant",
                                                    "pressure_iterations", "load_imbalance"},
                           restart.empty() ? io::SeriesMode::create : io::SeriesMode::append,
                           restart.empty() ? std::numeric_limits<double>::infinity() : model.time());
        const auto steps_per = [&](double seconds) {
            return std::max<long long>(1, std::llround(seconds / cfd_dt));
        };
        const long long series_every = steps_per(spec.analysis.every);
        const long long checkpoint_every = spec.checkpoint_every > 0 ? steps_per(spec.checkpoint_every) : 0;
        const double average_from = spec.average_from >= 0 ? spec.average_from : 0.5 * spec.end_time;
        std::vector<double> profile, z;
        double height = 0.0, dp = 0.0;
        const auto loop_start = clock::now();
        const long long first_step = coupling_step();
        auto last_line = loop_start;
        const double rebalance_above = opt.flag("keep-cuts") ? INFINITY : opt.real("rebalance-above");
        for (long long s = first_step + 1; s <= end_step; ++s) {
            // A lifting or bubbling bed leaves the start's cuts behind within a few hundredths of
            // a second; the counts decide, so a repeated run rebalances alike.
            if (std::isfinite(rebalance_above)) model.rebalance(rebalance_above);
            model.step();
            const double t = static_cast<double>(s) * cfd_dt;
            height = parallel::bed_height_over_ranks(model.dem(), spec.column, slab_thickness,
                                                     spec.analysis.bed_threshold, profile, z);
            const auto p = parallel::mean_pressures_over_ranks(model.fluid(), std::array<double, 2>{0.0, height});
            dp = p[0] - p[1];
            if (!std::isfinite(dp) || !std::isfinite(height))
                grainflow::detail::fail("the run over ranks went non-finite at t = {:.6g} s (pressure drop {} Pa, bed "
                                        "height {} m): check the time step and the Courant number",
                                        t, dp, height);
            if (s % series_every == 0) {
                const double imbalance = model.dem().load_imbalance();
                const auto& fs = model.fluid().last_stats();
                if (series)
                    series->append(std::vector<double>{t, height, dp, fs.max_courant,
                                                       static_cast<double>(fs.pressure_iterations), imbalance});
            }
            // The series holds this step's row before the checkpoint names it.
            if (checkpoint_every > 0 && s % checkpoint_every == 0)
                parallel::write_checkpoint(spec.out / "checkpoint", model);
            // A progress line when any rank's clock says so: the counts are collective.
            const auto now = clock::now();
            if (world.any(spec.progress_every > 0.0 &&
                          std::chrono::duration<double>(now - last_line).count() >= spec.progress_every)) {
                last_line = now;
                const auto owned = world.all_gather(static_cast<unsigned long long>(model.dem().owned_count()));
                const double imbalance = model.dem().load_imbalance();
                const double wall = std::chrono::duration<double>(now - loop_start).count();
                const double rate = (t - static_cast<double>(first_step) * cfd_dt) / wall * 3600.0;
                std::string per_rank;
                for (auto n : owned) per_rank += fmt::format("{}{}", per_rank.empty() ? "" : " ", n);
                fmt::print("  t = {:.4f} s of {} | wall {:.0f} s | {:.3g} simulated s per wall hour | dP {:.1f} Pa, "
                           "H {:.4f} m | particles per rank {} (load imbalance {:.3f}, {} rebalances)\n",
                           t, spec.end_time, wall, rate, dp, height, per_rank, imbalance, model.dem().rebalances());
                std::fflush(stdout);
            }
        }
        // The whole bed at the end: as many particles as at the start, and the same mass.
        const std::size_t particles_end = model.dem().total_count();
        if (particles_end != particles_initial)
            grainflow::detail::fail("the run over ranks ends with {} particles, it started with {}", particles_end,
                                    particles_initial);
        const double wall = std::chrono::duration<double>(clock::now() - wall_start).count();
        const double loop_wall = std::chrono::duration<double>(clock::now() - loop_start).count();
        const double simulated = static_cast<double>(end_step - first_step) * cfd_dt;
        if (world.rank() == 0) {
            // The means over the window from the whole series (a continued run's too).
            double dp_sum = 0.0, h_sum = 0.0;
            long long averaged = 0;
            for (const auto& row : read_series(spec.out / "timeseries.csv"))
                if (row[0] >= average_from - 1e-9 * cfd_dt) {
                    h_sum += row[1];
                    dp_sum += row[2];
                    ++averaged;
                }
            io::SummaryJson summary;
            summary.set("program", std::string(name));
            summary.set("ranks", static_cast<std::size_t>(world.size()));
            summary.set("fluid_cuts", opt.text("fluid-cuts"));
            summary.set("rebalances", static_cast<std::size_t>(model.dem().rebalances()));
            summary.set("particles", particles_end);
            summary.set("superficial_velocity_m_s", spec.us);
            summary.set("us_over_umf", spec.us / spec.umf);
            summary.set("simulated_seconds", static_cast<double>(end_step) * cfd_dt);
            summary.set("average_from_s", average_from);
            summary.set("pressure_drop_mean_pa", averaged ? dp_sum / static_cast<double>(averaged) : -1.0);
            summary.set("bed_height_mean_m", averaged ? h_sum / static_cast<double>(averaged) : -1.0);
            summary.set("bed_weight_pa", weight);
            summary.set("wall_seconds", wall);
            summary.set("simulated_seconds_per_wall_hour", simulated / loop_wall * 3600.0);
            summary.write(spec.out / "summary.json");
            fmt::print("{}: t = {:.6g} s on {} ranks, {} particles; dP {:.1f} Pa ({:.3f} of the bed weight), bed height "
                       "{:.4f} m (means from {} s); {:.3g} simulated s per wall hour\n",
                       name, model.time(), world.size(), particles_end,
                       averaged ? dp_sum / static_cast<double>(averaged) : -1.0,
                       averaged ? dp_sum / static_cast<double>(averaged) / weight : -1.0,
                       averaged ? h_sum / static_cast<double>(averaged) : -1.0, average_from,
                       simulated / loop_wall * 3600.0);
            fmt::print("results in {}: case.toml, timeseries.csv, summary.json{}\n", spec.out.string(),
                       checkpoint_every > 0 ? ", checkpoint/" : "");
        }
        return 0;
    });
}

}  // namespace grainflow::programs
