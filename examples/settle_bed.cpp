// settle_bed: builds the layered binary bed (large particles below small ones) and settles it
// under gravity with no flow; the settled packing starts every fluidization run.
#include "common/bed_options.hpp"
#include "common/settled_bed_output.hpp"
#include <grainflow/app/case_file.hpp>
#include <grainflow/analysis/bed_height.hpp>
#include <grainflow/dem/packing.hpp>
#include <grainflow/io/atomic_file.hpp>
#include <grainflow/io/packing_csv.hpp>
#include <grainflow/io/summary_json.hpp>
#include <grainflow/io/xdmf.hpp>
#include <chrono>
#include <filesystem>
#include <fmt/core.h>

using namespace grainflow;

int main(int argc, char** argv) {
    app::limit_openmp_spinning(argv);  // waiting threads soon sleep: a shared machine
    return app::run_program(argc, argv, [](int argc, char** argv) {
        app::Options opt{"settle_bed", "Builds the layered binary bed and settles it under gravity."};
        programs::add_settling_options(opt);
        opt.add_int("threads", 0, "OpenMP threads (0: all cores)", {.min = 0, .max = 1024});
        opt.add_string("out", "results/settle_bed", "output directory");
        if (!app::parse_with_case(opt, argc, argv)) return 0;

        const geometry::Column column = programs::column_from(opt);
        const dem::LayeredBedSpec spec = programs::settling_spec(opt);
        const std::filesystem::path out = opt.text("out");

        const particles::Material& m = spec.material;
        const double dt_r = dem::rayleigh_time_step(m, 0.5 * spec.small.diameter);
        const auto pc = dem::HertzMindlin::Coefficients::mix(m, m).normal;
        const double r_small = 0.5 * spec.small.diameter;
        const double m_small = m.density * sphere_volume(r_small);
        fmt::print("settle_bed: {} ; {} kg of {} mm above {} kg of {} mm, density {} kg/m3\n", column.describe(),
                   spec.small.mass, spec.small.diameter * 1e3, spec.large.mass, spec.large.diameter * 1e3, m.density);
        fmt::print("  DEM step {:.3g} s = {:.3f} of the Rayleigh limit {:.3g} s; Hertz contact time at 0.1 m/s "
                   "(small pair) {:.3g} s = {:.0f} steps\n",
                   spec.time_step, spec.time_step / dt_r, dt_r,
                   dem::hertz_contact_time(pc.effective_youngs, 0.5 * r_small, 0.5 * m_small, 0.1),
                   dem::hertz_contact_time(pc.effective_youngs, 0.5 * r_small, 0.5 * m_small, 0.1) / spec.time_step);

        const auto t0 = std::chrono::steady_clock::now();
        auto last_print = t0;
        auto [bed, report] = dem::layered_binary_bed(column, spec, [&](double t, double ke) {
            const auto now = std::chrono::steady_clock::now();
            if (std::chrono::duration<double>(now - last_print).count() > 5.0) {
                fmt::print("  t = {:.3f} s, kinetic energy per particle {:.3g} J, wall {:.0f} s\n", t, ke,
                           std::chrono::duration<double>(now - t0).count());
                std::fflush(stdout);
                last_print = now;
            }
        });
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

        const programs::ThresholdRuleBed rule = programs::threshold_rule_bed(bed, column);

        std::filesystem::create_directories(out);
        io::write_text_atomically(out / "case.toml", [&](std::ostream& os) { os << app::case_toml(opt); });
        io::write_packing_csv(out / "packing.csv", bed);
        io::ParticleSeries series(out / "particles");
        series.write(report.settle_time, bed);
        programs::settled_bed_summary(report, rule, opt, wall).write(out / "summary.json");
        fmt::print("settled {} particles in {:.3f} s simulated ({} steps, {:.1f} s wall): bed height {:.4f} m, "
                   "solid fraction {:.3f} (mean surface); by the study's rule (solids fraction 0.05) {:.4f} m, "
                   "holdup {:.3f}\n",
                   report.particles, report.settle_time, report.steps, wall, report.bed_height, report.solid_fraction,
                   rule.height, rule.holdup);
        fmt::print("results in {}: case.toml, packing.csv, particles.h5, particles.xdmf, summary.json\n", out.string());
        return 0;
    });
}
