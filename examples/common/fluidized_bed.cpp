// Shared implementation of water_bed and air_bed. The drag closure and the void-fraction scheme
// are compile-time choices of the model; the command line picks one of the instantiations.
#include "fluidized_bed.hpp"
#include "bed_options.hpp"
#include <grainflow/analysis/bed_height.hpp>
#include <grainflow/correlations/dimensionless_groups.hpp>
#include <grainflow/correlations/fluidization.hpp>
#include <grainflow/correlations/sauter.hpp>
#include <grainflow/coupling/cfd_dem.hpp>
#include <grainflow/coupling/drag/di_felice.hpp>
#include <grainflow/coupling/drag/ergun_wen_yu.hpp>
#include <grainflow/coupling/void_fraction/centre.hpp>
#include <grainflow/coupling/void_fraction/divided.hpp>
#include <grainflow/fluid/field_output.hpp>
#include <grainflow/io/csv_series.hpp>
#include <grainflow/io/packing_csv.hpp>
#include <grainflow/io/summary_json.hpp>
#include <grainflow/io/xdmf.hpp>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fmt/core.h>

namespace grainflow::programs {
namespace {

struct RunSpec {
    geometry::Column column = geometry::Column::cylinder(0.05, 0.2);
    media::Fluid medium;
    particles::Material material;
    std::array<int, 3> cells{13, 13, 47};
    double us = 0.0, umf = 0.0;
    double end_time = 0.5, dt_dem = 5e-6, write_every = 0.1, average_from = -1.0, progress_every = 10.0;
    int coupling_interval = 40, threads = 0;
    std::filesystem::path out;
    std::string program;
};

/// Statistics of a scalar over the averaging window.
struct RunningMean {
    double n = 0, mean = 0, m2 = 0;
    void add(double x) {
        n += 1;
        const double d = x - mean;
        mean += d / n;
        m2 += d * (x - mean);
    }
    double std() const { return n > 1 ? std::sqrt(m2 / (n - 1)) : 0.0; }
};

/// Bed height from the cross-section-averaged solids-fraction profile (slabs of half a small
/// diameter), threshold solids fraction 0.05 (analysis/bed_height.hpp explains the rule).
double bed_height_of(const particles::ParticleSet& p, const geometry::Column& column, std::vector<double>& profile,
                     std::vector<double>& z) {
    const double dz = 0.5 * 2.0 * p.min_radius();
    const auto bins = static_cast<std::size_t>(std::ceil(column.height() / dz));
    analysis::solids_fraction_profile(p, column.cross_section_area(), 0.0, column.height(), bins, profile);
    z.resize(bins);
    for (std::size_t k = 0; k < bins; ++k) z[k] = (k + 0.5) * column.height() / static_cast<double>(bins);
    return analysis::BedHeight::evaluate(z, profile, {});
}

template <class Drag, class Scheme>
int fluidize(const RunSpec& spec, particles::ParticleSet bed, Drag drag, Scheme scheme) {
    using Model = coupling::CfdDem<fluid::VansPiso<>, dem::HertzMindlin, dem::rolling::ConstantTorque, Drag, Scheme>;
    const auto wall_start = std::chrono::steady_clock::now();
    std::uint32_t nspecies = 1;
    for (auto s : bed.species) nspecies = std::max(nspecies, s + 1);
    particles::SpeciesTable species(std::vector<particles::Material>(nspecies, spec.material), spec.material);
    dem::DemSettings ds;
    ds.time_step = spec.dt_dem;
    ds.threads = spec.threads;
    const std::size_t n0 = bed.size();
    const double mass0 = bed.total_mass();
    dem::DemSolver<> dem(std::move(bed), species, spec.column, ds);
    Model model(std::move(dem), fluid::Grid(spec.column, spec.cells), spec.medium, {spec.us, spec.coupling_interval},
                {}, drag, scheme);

    const auto& p = model.particles();
    const double weight = correlations::bed_weight_per_area(spec.medium, p, spec.column);
    fmt::print("{}: {} particles, {}, grid {}x{}x{}, {} (rho {} kg/m3, mu {} Pa s)\n", spec.program, p.size(),
               spec.column.describe(), spec.cells[0], spec.cells[1], spec.cells[2], spec.medium.name,
               spec.medium.density, spec.medium.viscosity);
    fmt::print("  drag {}, void fraction {}, dt_DEM {:.3g} s ({:.3f} of Rayleigh), dt_CFD {:.3g} s\n", Drag::name,
               Scheme::name, spec.dt_dem, spec.dt_dem / model.dem().rayleigh_time_step(), model.cfd_time_step());
    fmt::print("  Us {:.4g} m/s = {:.3g} Umf (Wen-Yu, small diameter: {:.4g} m/s); bed weight {:.1f} Pa\n", spec.us,
               spec.us / spec.umf, spec.umf, weight);

    std::filesystem::create_directories(spec.out);
    io::CsvSeries timeseries(spec.out / "timeseries.csv",
                             {"time", "bed_height", "pressure_drop", "max_courant", "max_overlap_ratio",
                              "pressure_iterations"});
    io::ParticleSeries particle_out(spec.out / "particles");
    io::GridSeries fluid_out(spec.out / "fluid", fluid::grid_spec(model.fluid().grid()));
    particle_out.write(model.time(), p);
    fluid::write_fields(fluid_out, model.fluid());

    const double average_from = spec.average_from >= 0 ? spec.average_from : 0.5 * spec.end_time;
    RunningMean dp_stats, height_stats;
    std::vector<double> profile, z;
    const auto steps = static_cast<std::uint64_t>(std::llround(spec.end_time / model.cfd_time_step()));
    const auto write_stride = std::max<std::uint64_t>(1, std::llround(spec.write_every / model.cfd_time_step()));
    auto last_progress = wall_start;
    for (std::uint64_t s = 1; s <= steps; ++s) {
        model.step();
        const double t = model.time();
        const double height = bed_height_of(p, spec.column, profile, z);
        const double dp = model.fluid().mean_pressure_at(0.0) - model.fluid().mean_pressure_at(height);
        const auto& fs = model.fluid().last_stats();
        timeseries.append(std::initializer_list<double>{t, height, dp, fs.max_courant, model.dem().max_overlap_ratio(),
                           static_cast<double>(fs.pressure_iterations)});
        if (t >= average_from - 1e-12) {
            dp_stats.add(dp);
            height_stats.add(height);
        }
        if (s % write_stride == 0 || s == steps) {
            particle_out.write(t, p);
            fluid::write_fields(fluid_out, model.fluid());
        }
        const auto now = std::chrono::steady_clock::now();
        const double wall = std::chrono::duration<double>(now - wall_start).count();
        if (std::chrono::duration<double>(now - last_progress).count() >= spec.progress_every || s == steps) {
            const double rate = t / wall * 3600.0;
            fmt::print("  t = {:.4f} s of {:.4g} | wall {:.0f} s | ETA {:.0f} s | {:.3g} simulated s per wall hour | "
                       "dP {:.1f} Pa, H {:.4f} m\n",
                       t, spec.end_time, wall, (spec.end_time - t) / std::max(rate, 1e-30) * 3600.0, rate, dp, height);
            std::fflush(stdout);
            last_progress = now;
        }
    }
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
    const auto& tm = model.timings();
    io::SummaryJson summary;
    summary.set("medium", std::string(spec.medium.name));
    summary.set("umf_wen_yu", spec.umf);
    summary.set("us", spec.us);
    summary.set("us_over_umf", spec.us / spec.umf);
    summary.set("particles", p.size());
    summary.set("lost_particles", n0 - p.size());
    summary.set("particle_mass_change_kg", p.total_mass() - mass0);
    summary.set("pressure_drop_mean_pa", dp_stats.mean);
    summary.set("pressure_drop_std_pa", dp_stats.std());
    summary.set("bed_height_mean_m", height_stats.mean);
    summary.set("bed_weight_pa", weight);
    summary.set("average_from_s", average_from);
    summary.set("simulated_seconds", model.time());
    summary.set("wall_seconds", wall);
    summary.set("simulated_seconds_per_wall_hour", model.time() / wall * 3600.0);
    summary.set("seconds_dem", tm.dem);
    summary.set("seconds_mapping", tm.mapping);
    summary.set("seconds_fluid", tm.fluid);
    summary.set("seconds_forces", tm.forces);
    summary.write(spec.out / "summary.json");
    fmt::print("{}: dP {:.1f} +- {:.1f} Pa (bed weight {:.1f} Pa), bed height {:.4f} m, {} particles, {} lost\n",
               spec.program, dp_stats.mean, dp_stats.std(), weight, height_stats.mean, p.size(), n0 - p.size());
    fmt::print("time split: DEM {:.1f} s, mapping {:.1f} s, fluid {:.1f} s, forces {:.1f} s\n", tm.dem, tm.mapping,
               tm.fluid, tm.forces);
    fmt::print("results in {}: timeseries.csv, summary.json, particles.h5/.xdmf, fluid.h5/.xdmf\n", spec.out.string());
    return 0;
}

/// The default grid: the paper's medium-grid spacing (0.14/37, 0.14/39, 0.45/105 m).
std::array<int, 3> default_cells(const geometry::Column& c) {
    auto count = [](double length, double h) { return std::max(3, static_cast<int>(std::lround(length / h))); };
    return {count(c.width_x(), 0.14 / 37), count(c.width_y(), 0.14 / 39), count(c.height(), 0.45 / 105)};
}

}  // namespace

int run_fluidized_bed(int argc, char** argv, const char* name, const media::Fluid& default_medium) {
    return app::run_program(argc, argv, [&](int argc, char** argv) {
        app::Options opt{name, fmt::format("Fluidizes a settled layered binary bed in {}.", default_medium.name)};
        add_bed_options(opt);
        opt.add_string("packing", "", "settled packing CSV (x,y,z,radius[,species]); empty: settle the bed first");
        opt.add_double("us-over-umf", 3.0, "superficial velocity as a multiple of the Wen-Yu Umf of the small particles",
                       {.min = 0.0, .max = 1000.0});
        opt.add_double("us", 0.0, "superficial velocity [m/s]; overrides --us-over-umf when given", {.min = 0.0, .max = 100.0});
        opt.add_double("end-time", 0.5, "simulated time of the fluidization [s]", {.min = 0.0, .min_open = true, .max = 1e4});
        opt.add_double("dt-dem", 5e-6, "DEM time step [s]", {.min = 0.0, .min_open = true, .max = 1e-3});
        opt.add_int("coupling-interval", 40, "DEM steps per CFD step", {.min = 1, .max = 100000});
        opt.add_int_list("cells", {}, "fluid cells NX,NY,NZ (default: the paper's medium-grid spacing)", {.min = 3, .max = 100000}, 3);
        opt.add_choice("drag", "difelice", {"difelice", "ergun-wen-yu"}, "drag closure");
        opt.add_choice("void-fraction", "divided", {"divided", "centre"}, "void-fraction scheme");
        opt.add_double("rho-f", default_medium.density, "fluid density [kg/m3]", {.min = 0.0, .min_open = true, .max = 3e4});
        opt.add_double("mu-f", default_medium.viscosity, "fluid dynamic viscosity [Pa s]", {.min = 0.0, .min_open = true, .max = 100.0});
        opt.add_int("threads", 0, "OpenMP threads (0: all cores)", {.min = 0, .max = 1024});
        opt.add_double("write-every", 0.1, "simulated time between particle and fluid snapshots [s]", {.min = 0.0, .min_open = true});
        opt.add_double("average-from", -1.0, "start of the averaging window [s] (default: half the end time)", {.min = -1.0});
        opt.add_double("progress-every", 10.0, "wall seconds between progress lines", {.min = 0.0});
        opt.add_string("out", fmt::format("results/{}", name), "output directory");
        if (!opt.parse(argc, argv)) return 0;

        RunSpec spec;
        spec.program = name;
        spec.column = column_from(opt);
        spec.material = app::material_from(opt);
        spec.medium = media::custom(opt.real("rho-f"), opt.real("mu-f"), default_medium.name);
        if (opt.given("rho-f") || opt.given("mu-f")) spec.medium.name = "custom";
        if (spec.medium.density >= spec.material.density)
            grainflow::detail::fail("--rho-f {} kg/m3 is not below the particle density {} kg/m3: the bed would float",
                                    spec.medium.density, spec.material.density);
        const dem::LayeredBedSpec bed_spec = bed_spec_from(opt);
        spec.umf = correlations::wen_yu_umf(spec.medium, bed_spec.small.diameter, spec.material.density);
        spec.us = opt.given("us") ? opt.real("us") : opt.real("us-over-umf") * spec.umf;
        spec.end_time = opt.real("end-time");
        spec.dt_dem = opt.real("dt-dem");
        spec.coupling_interval = static_cast<int>(opt.integer("coupling-interval"));
        const auto& cells = opt.int_list("cells");
        spec.cells = cells.empty() ? default_cells(spec.column)
                                   : std::array<int, 3>{static_cast<int>(cells[0]), static_cast<int>(cells[1]),
                                                        static_cast<int>(cells[2])};
        spec.threads = static_cast<int>(opt.integer("threads"));
        programs::set_threads(opt.integer("threads"));
        spec.write_every = opt.real("write-every");
        spec.average_from = opt.real("average-from");
        spec.progress_every = opt.real("progress-every");
        spec.out = opt.text("out");
        if (spec.average_from > spec.end_time)
            grainflow::detail::fail("--average-from {} s is after --end-time {} s: nothing would be averaged",
                                    spec.average_from, spec.end_time);

        // Every input is checked before the output directory is touched or any time is spent.
        dem::check_time_step(spec.dt_dem, dem::rayleigh_time_step(spec.material, 0.5 * bed_spec.small.diameter));
        particles::ParticleSet bed;
        if (!opt.text("packing").empty()) {
            bed = io::read_packing_csv(opt.text("packing"), spec.column, spec.material.density);
        } else {
            dem::LayeredBedSpec s = bed_spec;
            s.threads = spec.threads;
            s.time_step = std::max(spec.dt_dem, 2e-5 < 0.2 * dem::rayleigh_time_step(s.material, 0.5 * s.small.diameter)
                                                     ? 2e-5
                                                     : spec.dt_dem);
            fmt::print("{}: no --packing given; settling the layered bed first (DEM step {:.3g} s)\n", name, s.time_step);
            auto [settled, report] = dem::layered_binary_bed(spec.column, s);
            fmt::print("  settled {} particles in {:.3f} s simulated, {:.1f} s wall: bed height {:.4f} m, solid "
                       "fraction {:.3f}\n",
                       report.particles, report.settle_time, report.wall_seconds, report.bed_height,
                       report.solid_fraction);
            bed = std::move(settled);
        }
        const std::string& drag = opt.text("drag");
        const bool divided = opt.text("void-fraction") == "divided";
        if (drag == "difelice") {
            return divided ? fluidize(spec, std::move(bed), coupling::drag::DiFelice{}, coupling::void_fraction::Divided{})
                           : fluidize(spec, std::move(bed), coupling::drag::DiFelice{}, coupling::void_fraction::Centre{});
        }
        return divided ? fluidize(spec, std::move(bed), coupling::drag::ErgunWenYu{}, coupling::void_fraction::Divided{})
                       : fluidize(spec, std::move(bed), coupling::drag::ErgunWenYu{}, coupling::void_fraction::Centre{});
    });
}

}  // namespace grainflow::programs
