// settle_bed_mpi: settle_bed over MPI ranks (built with -DGRAINFLOW_MPI=ON). The same layered
// binary bed, poured and settled under gravity with no flow, by the DEM over ranks
// (parallel::DistributedDem): each pour's particles cut into blocks by --decomposition (default
// slabs along z), balanced by particles. Its progress line gives each rank's particles and the
// load imbalance; rank 0 writes the packing and summary.json.
//
//   mpirun -np 2 build/examples/settle_bed_mpi --out results/settle_bed_mpi
#include "common/bed_options.hpp"
#include "common/settled_bed_output.hpp"
#include <grainflow/app/case_file.hpp>
#include <grainflow/io/atomic_file.hpp>
#include <grainflow/io/packing_csv.hpp>
#include <grainflow/io/summary_json.hpp>
#include <grainflow/parallel/distributed_packing.hpp>
#include <chrono>
#include <filesystem>
#include <fmt/core.h>

using namespace grainflow;

int main(int argc, char** argv) {
    app::limit_openmp_spinning(argv);
    parallel::MpiSession mpi(argc, argv);
    const parallel::Communicator world;
    // Every rank parses the same options and meets the same errors; rank 0 alone prints, and
    // every rank exits with the same code.
    return parallel::run_on_ranks(world, [&] {
        app::Options opt{"settle_bed_mpi", "Builds the layered binary bed and settles it under gravity over MPI ranks."};
        programs::add_settling_options(opt);
        opt.add_int("threads", 1, "OpenMP threads per rank", {.min = 1, .max = 1024});
        opt.add_string("decomposition", "", "ranks along x, y and z as NX,NY,NZ (default 1,1,<ranks>: slabs along z)");
        opt.add_string("out", "results/settle_bed_mpi", "output directory");
        if (world.rank() != 0 && !std::freopen("/dev/null", "w", stdout))  // --help from rank 0 only
            throw error("cannot silence the output of the ranks above 0 (/dev/null)");
        if (!app::parse_with_case(opt, argc, argv)) return 0;

        const geometry::Column column = programs::column_from(opt);
        const dem::LayeredBedSpec spec = programs::settling_spec(opt);
        const std::filesystem::path out = opt.text("out");
        const parallel::SettlingDecomposition cut = parallel::SettlingDecomposition::of(
            opt.text("decomposition").empty() ? parallel::RankGrid{1, 1, world.size()}
                                              : parallel::parse_decomposition(opt.text("decomposition")),
            column, spec);
        if (world.rank() == 0)
            fmt::print("settle_bed_mpi: {} ; {} kg of {} mm above {} kg of {} mm, density {} kg/m3; {} ranks ({},{},{})\n",
                       column.describe(), spec.small.mass, spec.small.diameter * 1e3, spec.large.mass,
                       spec.large.diameter * 1e3, spec.material.density, world.size(), cut.ranks[0], cut.ranks[1],
                       cut.ranks[2]);

        const auto t0 = std::chrono::steady_clock::now();
        auto last_print = t0 - std::chrono::seconds(10);
        auto [bed, report] = parallel::layered_binary_bed(world, cut, column, spec, [&](double t, double ke, const auto& dem) {
            const auto owned = world.all_gather(static_cast<unsigned long long>(dem.owned_count()));
            const double imbalance = dem.load_imbalance();
            const auto now = std::chrono::steady_clock::now();
            if (world.rank() == 0 && std::chrono::duration<double>(now - last_print).count() > 5.0) {
                std::string per_rank;
                for (auto n : owned) per_rank += fmt::format("{}{}", per_rank.empty() ? "" : " ", n);
                fmt::print("  t = {:.3f} s, kinetic energy per particle {:.3g} J | particles per rank {} (load imbalance "
                           "{:.3f}) | wall {:.0f} s\n",
                           t, ke, per_rank, imbalance, std::chrono::duration<double>(now - t0).count());
                std::fflush(stdout);
                last_print = now;
            }
        });
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

        const programs::ThresholdRuleBed rule = programs::threshold_rule_bed(bed, column);
        if (world.rank() == 0) {
            std::filesystem::create_directories(out);
            io::write_text_atomically(out / "case.toml", [&](std::ostream& os) { os << app::case_toml(opt); });
            io::write_packing_csv(out / "packing.csv", bed);
            io::SummaryJson summary = programs::settled_bed_summary(report, rule, opt, wall);
            summary.set("ranks", static_cast<std::size_t>(world.size()));
            summary.write(out / "summary.json");
            fmt::print("settled {} particles on {} ranks in {:.3f} s simulated ({} steps, {:.1f} s wall): bed height "
                       "{:.4f} m, solid fraction {:.3f} (mean surface); by the study's rule (solids fraction 0.05) "
                       "{:.4f} m, holdup {:.3f}\n",
                       report.particles, world.size(), report.settle_time, report.steps, wall, report.bed_height,
                       report.solid_fraction, rule.height, rule.holdup);
            fmt::print("results in {}: case.toml, packing.csv, summary.json\n", out.string());
        }
        return 0;
    });
}
