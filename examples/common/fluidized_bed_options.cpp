// The options of water_bed and air_bed: their declaration, their checks, the run they describe,
// and what a continued run (--restart) takes from its checkpoint.
#include "fluidized_bed.hpp"
#include "bed_options.hpp"
#include "run_spec.hpp"
#include <grainflow/app/case_file.hpp>
#include <grainflow/correlations/fluidization.hpp>
#include <grainflow/dem/packing.hpp>
#include <grainflow/io/checkpoint.hpp>
#include <grainflow/io/hdf5.hpp>
#include <grainflow/io/packing_csv.hpp>
#include <fmt/core.h>
#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace grainflow::programs {
namespace {

/// The study's three grids for its 0.14 m x 0.45 m column (its mesh study): coarse 31 x 31 x 84,
/// medium 37 x 39 x 105 (the default), fine 45 x 47 x 126 cells; another column gets the same
/// spacing.
std::array<int, 3> preset_cells(const geometry::Column& c, const std::string& grid) {
    const std::array<int, 3> n = grid == "coarse" ? std::array<int, 3>{31, 31, 84}
                                 : grid == "fine" ? std::array<int, 3>{45, 47, 126}
                                                  : std::array<int, 3>{37, 39, 105};
    auto count = [](double length, double h) { return std::max(3, static_cast<int>(std::lround(length / h))); };
    return {count(c.width_x(), 0.14 / n[0]), count(c.width_y(), 0.14 / n[1]), count(c.height(), 0.45 / n[2])};
}

}  // namespace

/// The options of water_bed and air_bed.
app::Options make_options(const char* name, const media::Fluid& default_medium) {
    app::Options opt{name, fmt::format("Fluidizes a settled layered binary bed in {}.", default_medium.name)};
    app::add_case_option(opt);
    add_bed_options(opt);
    opt.add_string("packing", "", "settled packing CSV (x,y,z,radius[,species]); empty: settle the bed first");
    opt.add_double("us-over-umf", 3.0, "superficial velocity as a multiple of the Wen-Yu Umf of the small particles",
                   {.min = 0.0, .max = 1000.0});
    opt.add_double("us", -1.0, "superficial velocity [m/s]; overrides --us-over-umf (-1: from --us-over-umf)",
                   {.min = -1.0, .max = 100.0});
    opt.add_double("ramp-time", 0.0,
                   "start-up: Us rises linearly from 0 over this time [s] (0: switched on at once; a gas at "
                   "several Umf otherwise lifts the settled bed as a plug against the lid)",
                   {.min = 0.0, .max = 1e4});
    opt.add_double("max-courant", 0.5,
                   "fluid Courant number above which a CFD step is split into equal sub-steps (the coupling "
                   "interval stays as chosen)",
                   {.min = 0.0, .min_open = true, .max = 2.0});
    opt.add_double("end-time", 0.5, "simulated time of the fluidization [s]", {.min = 0.0, .min_open = true, .max = 1e4});
    opt.add_double("dt-dem", 5e-6, "DEM time step [s]", {.min = 0.0, .min_open = true, .max = 1e-3});
    opt.add_int("coupling-interval", 40, "DEM steps per CFD step", {.min = 1, .max = 100000});
    opt.add_choice("grid", "medium", {"coarse", "medium", "fine"},
                   "the study's grid spacing: coarse 31x31x84, medium 37x39x105, fine 45x47x126 cells in its 0.14 m x "
                   "0.45 m column (the same spacing in another column)");
    opt.add_int_list("cells", {}, "fluid cells NX,NY,NZ (default: from --grid)", {.min = 3, .max = 100000}, 3);
    opt.add_choice("drag", "difelice",
                   {"difelice", "ergun-wen-yu", "huilin-gidaspow", "beetstra", "koch-hill", "rong", "syamlal-obrien"},
                   "drag closure (theory.md: the study's is difelice; beetstra reads the cells' Sauter mean diameter)");
    opt.add_choice("void-fraction", "divided", {"divided", "centre", "spread"},
                   "void-fraction scheme (spread: particles wider than 1.5 cells spread over the cells around them, "
                   "for beads larger than the cells)");
    opt.add_double("spread-above", 1.5,
                   "with --void-fraction spread: particles wider than this many cells are spread, the others go "
                   "through Divided (0: spread every particle)",
                   {.min = 0.0, .max = 100.0});
    opt.add_double("spread-factor", 1.8,
                   "with --void-fraction spread: the kernel's half-width over the particle radius (capped at 2.45 cells)",
                   {.min = 1.0, .max = 10.0});
    opt.add_choice("contact", "hertz-mindlin", {"hertz-mindlin", "linear-spring-dashpot"},
                   "contact law: Hertz-Mindlin with viscoelastic damping (the study's) or a linear spring-dashpot "
                   "(--lsd-stiffness); theory.md");
    opt.add_double("lsd-stiffness", 1.0e4, "with --contact linear-spring-dashpot: the normal stiffness kn [N/m]",
                   {.min = 0.0, .min_open = true, .max = 1e12});
    opt.add_choice("rolling", "constant-torque", {"constant-torque", "none", "epsd"},
                   "rolling resistance: constant directional torque (the study's), none, or the elastic-plastic "
                   "spring-dashpot (EPSD); --contact other than hertz-mindlin or --rolling other than constant-torque "
                   "runs with --drag difelice");
    opt.add_flag("normal-force-clamp", "clamp the normal contact force at 0 (no attraction at the end of a damped "
                                       "contact; off in the study and by default in LIGGGHTS)");
    opt.add_choice("void-fraction-rate", std::string(void_fraction_rate_words[0].word), words_of(void_fraction_rate_words),
                   "d af/dt of the fluid's continuity equation: from the solid continuity equation (smooth), the "
                   "mapped af's change over a step, or none (CFDEMcoupling's default); theory.md");
    opt.add_choice("fluid-sampling", std::string(fluid_sampling_words[0].word), words_of(fluid_sampling_words),
                   "where a particle reads the fluid velocity and grad p: through the mapping's own weights (the "
                   "drag the fluid feels is then the particles'), or trilinear at its centre");
    opt.add_choice("difelice-reynolds", std::string(difelice_reynolds_words[0].word), words_of(difelice_reynolds_words),
                   "with --drag difelice: the particle Reynolds number from the superficial slip af |u - v| (the "
                   "study's) or the interstitial |u - v|");
    opt.add_choice("pressure-solver", "multigrid", {"multigrid", "eigen-cg"},
                   "the fluid's pressure solver: the library's multigrid-preconditioned CG, or Eigen's "
                   "Jacobi-preconditioned CG (the reference it is measured against; slower), built with the study's "
                   "laws, difelice and divided only");
    opt.add_double("rho-f", default_medium.density, "fluid density [kg/m3]", {.min = 0.0, .min_open = true, .max = 3e4});
    opt.add_double("mu-f", default_medium.viscosity, "fluid dynamic viscosity [Pa s]", {.min = 0.0, .min_open = true, .max = 100.0});
    opt.add_int("threads", 0, "OpenMP threads (0: all cores)", {.min = 0, .max = 1024});
    opt.add_double("write-every", 0.1, "simulated time between particle and fluid snapshots [s]", {.min = 0.0, .min_open = true});
    opt.add_double("average-from", -1.0, "start of the averaging window [s] (default: half the end time)", {.min = -1.0});
    opt.add_double("progress-every", 10.0, "wall seconds between progress lines", {.min = 0.0});
    opt.add_string("out", fmt::format("results/{}", name), "output directory");
    opt.add_flag("no-analyse", "switch every analyser off (bed height and pressure drop are still measured)");
    opt.add_double("analyse-every", 0.01, "simulated time between analyser samples and timeseries.csv rows [s]",
                   {.min = 0.0, .min_open = true, .max = 1e4});
    opt.add_double_list("lacey-cells", {0.005, 0.0075, 0.01}, "Lacey sampling cell edges [m], one lacey_<size>.csv each",
                        {.min = 1e-4, .max = 1.0});
    opt.add_int("lacey-min-particles", 3, "Lacey: cells with fewer particles are rejected", {.min = 1, .max = 100000});
    opt.add_choice("lacey-composition", "number", {"number", "volume"},
                   "Lacey: a cell's composition by particle count (the study's definition) or by particle volume");
    opt.add_int_list("trajectory-ids", {}, "particle ids to follow (default: two per species, at the quartiles of height)",
                     {.min = 0});
    opt.add_double_list("mid-plane-times", {}, "times of the mid-plane snapshots [s] (default: --average-from and --end-time)",
                        {.min = 0.0});
    opt.add_int("pdf-bins", 50, "bins of the contact-force and drag-force PDFs", {.min = 1, .max = 100000});
    opt.add_double_list("pdf-times", {},
                        "instants of single-sample contact- and drag-force PDFs, one CSV each (the study: 0,2,2.2,16.8) [s]",
                        {.min = 0.0});
    opt.add_double("lacey-from", -1, "start of the Lacey averaging window [s] (default: --average-from)", {.min = -1});
    opt.add_double("radial-profile-from", -1,
                   "start of the radial particle-velocity profile's window [s] (default: --average-from)", {.min = -1});
    opt.add_double("axial-profile-from", -1,
                   "start of the axial RMS particle-velocity profile's window [s] (default: --average-from)", {.min = -1});
    opt.add_double("bed-threshold", 0.05, "solids fraction at the bed surface (bed height rule)",
                   {.min = 0.0, .min_open = true, .max = 1.0});
    opt.add_double("checkpoint-every", 1.0,
                   "simulated time between checkpoints DIR/checkpoint.h5 (also written at the end) [s]; 0: none",
                   {.min = 0.0, .max = 1e4});
    opt.add_double("stop-at", 0.0,
                   "stop at this simulated time as if interrupted, the outputs written up to it (0: run to --end-time) [s]",
                   {.min = 0.0, .max = 1e4});
    opt.add_string("restart", "", "continue the run of this checkpoint to --end-time (the other options are the run's own)");
    opt.add_flag("dry-run", "check every option and the packing, print the setup and exit (nothing is run or written)");
    return opt;
}

/// Options a continued run may change; every other option is the run's own, from its checkpoint.
bool continuable(std::string_view option) {
    for (std::string_view c :
         {"end-time", "stop-at", "out", "threads", "progress-every", "checkpoint-every", "restart", "dry-run"})
        if (option == c) return true;
    return false;
}

/// The options of a run continued with --restart: those of the run in the checkpoint, with the
/// continuable ones as given now. Any other option given now must equal the run's own.
app::Options continued_options(const app::Options& given, const char* name, const media::Fluid& medium) {
    const std::filesystem::path path = given.text("restart");
    ProgramState ps;
    io::read_checkpoint(path, [&](io::StateReader& r) { state::visit_nested(r, "program", ps); });
    // water_bed and air_bed differ in their default medium: a run continues with its own program.
    if (const std::string writer = program_of_checkpoint(path); writer != name)
        grainflow::detail::fail("--restart {}: the checkpoint was written by {}; continue it with {}", path.string(),
                                writer, writer);
    std::vector<std::string> stored;
    for (std::size_t pos = 0; pos < ps.arguments.size();) {
        const std::size_t end = std::min(ps.arguments.find('\n', pos), ps.arguments.size());
        if (end > pos) stored.push_back(ps.arguments.substr(pos, end - pos));
        pos = end + 1;
    }
    app::Options original = make_options(name, medium);
    original.parse(std::vector<std::string_view>(stored.begin(), stored.end()));
    const auto original_values = original.values();
    const auto given_values = given.values();
    for (std::size_t k = 0; k < given_values.size(); ++k) {
        const auto& [option, value] = given_values[k];
        if (given.given(option) && !continuable(option) && value != original_values[k].second)
            grainflow::detail::fail("--{} {} differs from the run being continued (--{} {} in {}); a restart continues "
                                    "the same run: leave --{} out, or start a new run without --restart",
                                    option, value, option, original_values[k].second, path.string(), option);
    }
    std::vector<std::string> merged;
    for (const auto& a : stored) {
        const std::string option = a.substr(2, a.find('=') - 2);
        if (!given.given(option)) merged.push_back(a);
    }
    for (const auto& a : given.given_arguments()) merged.push_back(a);
    app::Options opt = make_options(name, medium);
    opt.parse(std::vector<std::string_view>(merged.begin(), merged.end()));
    return opt;
}

BedModelSpec model_spec_from(const app::Options& opt, const media::Fluid& default_medium) {
    BedModelSpec spec;
    spec.column = column_from(opt);
    spec.material = app::material_from(opt);
    spec.medium = media::custom(opt.real("rho-f"), opt.real("mu-f"), default_medium.name);
    if (opt.chosen("rho-f") || opt.chosen("mu-f")) spec.medium.name = "custom";
    if (spec.medium.density >= spec.material.density)
        grainflow::detail::fail("--rho-f {} kg/m3 is not below the particle density {} kg/m3: the bed would float",
                                spec.medium.density, spec.material.density);
    spec.umf = correlations::wen_yu_umf(spec.medium, bed_spec_from(opt).small.diameter, spec.material.density);
    if (opt.real("us") < 0.0 && opt.real("us") != -1.0)
        grainflow::detail::fail("option --us = {} is out of range: it must lie in [0, 100] m/s, or be -1 (its default: Us "
                                "from --us-over-umf)",
                                app::format_number(opt.real("us")));
    spec.us = opt.real("us") >= 0.0 ? opt.real("us") : opt.real("us-over-umf") * spec.umf;
    spec.dt_dem = opt.real("dt-dem");
    spec.coupling_interval = static_cast<int>(opt.integer("coupling-interval"));
    const auto& cells = opt.int_list("cells");
    const std::array<int, 3> preset = preset_cells(spec.column, opt.text("grid"));
    spec.cells = cells.empty() ? preset
                               : std::array<int, 3>{static_cast<int>(cells[0]), static_cast<int>(cells[1]),
                                                    static_cast<int>(cells[2])};
    if (opt.chosen("grid") && !cells.empty() && spec.cells != preset)
        grainflow::detail::fail("--cells {},{},{} disagrees with --grid {} ({},{},{} cells for this column): give one "
                                "of them",
                                spec.cells[0], spec.cells[1], spec.cells[2], opt.text("grid"), preset[0], preset[1],
                                preset[2]);
    spec.threads = static_cast<int>(opt.integer("threads"));
    spec.ramp_time = opt.real("ramp-time");
    spec.max_courant = opt.real("max-courant");
    spec.contact = opt.text("contact");
    spec.rolling = opt.text("rolling");
    spec.normal_force_clamp = opt.flag("normal-force-clamp");
    spec.lsd_stiffness = opt.real("lsd-stiffness");
    spec.pressure_solver = opt.text("pressure-solver");
    spec.void_fraction_rate = value_of(void_fraction_rate_words, opt.text("void-fraction-rate"));
    spec.fluid_sampling = value_of(fluid_sampling_words, opt.text("fluid-sampling"));
    return spec;
}

std::string program_of_checkpoint(const std::filesystem::path& path) {
    const auto file = io::h5::File::open(path, io::h5::File::Access::read_only, false);
    const auto group = file.open_group("program");
    if (!group.has_attribute("name"))
        grainflow::detail::fail("{} names no program: it was not written by water_bed or air_bed", path.string());
    return group.attribute<std::string>("name");
}

media::Fluid default_medium_of(std::string_view program) {
    if (program == "water_bed") return media::water();
    if (program == "air_bed") return media::air();
    grainflow::detail::fail("'{}' is not a fluidized-bed program: the checkpoint must be written by water_bed or air_bed",
                            program);
}

app::Options options_of_checkpoint(const std::filesystem::path& path) {
    const std::string name = program_of_checkpoint(path);
    const media::Fluid medium = default_medium_of(name);
    app::Options given = make_options(name.c_str(), medium);
    const std::string arg = "--restart=" + path.string();
    given.parse(std::vector<std::string_view>{arg});
    return continued_options(given, name.c_str(), medium);
}

void refuse_run_options(const app::Options& given, const std::filesystem::path& restart,
                        std::initializer_list<std::string_view> extra) {
    auto refuse = [&](std::string_view o) {
        if (given.given(o))
            grainflow::detail::fail("--{} cannot be given with --restart: the run in {} fixes it", o, restart.string());
    };
    for (std::string_view o : {"column", "column-diameter", "column-height", "youngs-modulus", "poisson-ratio",
                               "restitution", "friction", "rolling-friction", "density"})
        refuse(o);
    for (std::string_view o : extra) refuse(o);
}

void read_checkpoint_particles(io::StateReader& r, particles::ParticleSet& bed) {
    bed.for_each_field([&](const char* name, auto& field) { r(std::string("model/dem/particles/") + name, field); });
}

particles::ParticleSet particles_of_checkpoint(const std::filesystem::path& path) {
    particles::ParticleSet bed;
    io::read_checkpoint(path, [&](io::StateReader& r) { read_checkpoint_particles(r, bed); });
    return bed;
}

BenchmarkBed benchmark_bed(const app::Options& opt) {
    const std::string restart = opt.text("restart");
    if (opt.text("packing").empty() == restart.empty())
        throw error("give exactly one of --packing FILE.csv (settle_bed writes one) and --restart FILE.h5 (water_bed "
                    "or air_bed write checkpoint.h5)");
    if (restart.empty()) {
        BenchmarkBed bed{column_from(opt), app::material_from(opt), {}};
        bed.particles = io::read_packing_csv(opt.text("packing"), bed.column, bed.material.density);
        return bed;
    }
    refuse_run_options(opt, restart);
    const app::Options run = options_of_checkpoint(restart);
    return {column_from(run), app::material_from(run), particles_of_checkpoint(restart)};
}

RunSpec run_spec_from(const app::Options& opt, const char* name, const media::Fluid& default_medium) {
    const bool restart = !opt.text("restart").empty();
    const dem::LayeredBedSpec bed_spec = bed_spec_from(opt);
    RunSpec spec;
    static_cast<BedModelSpec&>(spec) = model_spec_from(opt, default_medium);
    spec.program = name;
    spec.end_time = opt.real("end-time");
    spec.stop_at = opt.real("stop-at");
    if (spec.stop_at > spec.end_time)
        grainflow::detail::fail("--stop-at {} s is after --end-time {} s: give a time within the run, or leave "
                                "--stop-at out",
                                spec.stop_at, spec.end_time);
    spec.write_every = opt.real("write-every");
    spec.average_from = opt.real("average-from");
    spec.progress_every = opt.real("progress-every");
    spec.out = opt.text("out");
    spec.checkpoint_every = opt.real("checkpoint-every");
    if (restart) spec.restart = opt.text("restart");
    // What the run is, without what this process was asked to do with it (continue it, check it,
    // read it from a case file): the checkpoint's arguments and case.toml alike.
    const std::initializer_list<std::string_view> actions{"restart", "dry-run", "case"};
    for (const auto& a : opt.given_arguments()) {
        const std::string_view option = std::string_view(a).substr(2, a.find('=') - 2);
        if (std::find(actions.begin(), actions.end(), option) == actions.end()) spec.arguments += a + "\n";
    }
    spec.resolved_case = app::case_toml(opt, actions);
    spec.d_small = bed_spec.small.diameter;
    spec.d_large = bed_spec.large.diameter;
    auto& as = spec.analysis;
    as.enabled = !opt.flag("no-analyse");
    as.every = opt.real("analyse-every");
    as.lacey_cells = opt.real_list("lacey-cells");
    as.lacey_min_particles = static_cast<std::size_t>(opt.integer("lacey-min-particles"));
    as.lacey_composition = opt.text("lacey-composition") == "volume" ? analysis::LaceyMixingIndex::Composition::volume
                                                                     : analysis::LaceyMixingIndex::Composition::number;
    for (auto id : opt.int_list("trajectory-ids")) as.trajectory_ids.push_back(static_cast<std::uint64_t>(id));
    as.mid_plane_times = opt.real_list("mid-plane-times");
    as.pdf_bins = static_cast<std::size_t>(opt.integer("pdf-bins"));
    as.pdf_times = opt.real_list("pdf-times");
    as.lacey_from = opt.real("lacey-from");
    as.radial_from = opt.real("radial-profile-from");
    as.axial_from = opt.real("axial-profile-from");
    for (double t : as.pdf_times) {
        if (t > spec.end_time)
            grainflow::detail::fail("--pdf-times {} s is after --end-time {} s: give instants within the run",
                                    t, spec.end_time);
        const double k = t / as.every;
        if (std::abs(k - std::round(k)) > 1e-6)
            grainflow::detail::fail("--pdf-times {} s is not a sampling instant (a multiple of --analyse-every {} s): "
                                    "give e.g. {} s",
                                    t, as.every, std::round(k) * as.every);
    }
    for (std::size_t k = 1; k < as.pdf_times.size(); ++k)
        if (!(as.pdf_times[k] > as.pdf_times[k - 1]))
            grainflow::detail::fail("--pdf-times must increase: {} s follows {} s", as.pdf_times[k], as.pdf_times[k - 1]);
    for (auto [option, t] : {std::pair{"lacey-from", as.lacey_from}, std::pair{"radial-profile-from", as.radial_from},
                             std::pair{"axial-profile-from", as.axial_from}})
        if (t > spec.end_time)
            grainflow::detail::fail("--{} {} s is after --end-time {} s: the window would end before it starts",
                                    option, t, spec.end_time);
    as.bed_threshold = opt.real("bed-threshold");
    if (as.every > spec.end_time)
        grainflow::detail::fail("--analyse-every {} s is longer than --end-time {} s: no analyser sample would be "
                                "taken; give at most the end time",
                                as.every, spec.end_time);
    if (spec.average_from > spec.end_time)
        grainflow::detail::fail("--average-from {} s is after --end-time {} s: nothing would be averaged",
                                spec.average_from, spec.end_time);
    return spec;
}

}  // namespace grainflow::programs
