// Shared implementation of water_bed and air_bed. The drag closure and the void-fraction scheme
// are compile-time choices of the model; the command line picks one of the instantiations.
#include "fluidized_bed.hpp"
#include "bed_model.hpp"
#include "bed_options.hpp"
#include <grainflow/analysis/bed_height.hpp>
#include <grainflow/analysis/coordination.hpp>
#include <grainflow/analysis/fluid_fluctuation.hpp>
#include <grainflow/analysis/force_balance.hpp>
#include <grainflow/analysis/force_pdf.hpp>
#include <grainflow/analysis/lacey.hpp>
#include <grainflow/analysis/mid_plane.hpp>
#include <grainflow/analysis/msd.hpp>
#include <grainflow/analysis/pressure_drop.hpp>
#include <grainflow/analysis/profiles.hpp>
#include <grainflow/analysis/species_layers.hpp>
#include <grainflow/correlations/dimensionless_groups.hpp>
#include <grainflow/correlations/fluidization.hpp>
#include <grainflow/correlations/sauter.hpp>
#include <grainflow/coupling/cfd_dem.hpp>
#include <grainflow/coupling/health.hpp>
#include <grainflow/coupling/run.hpp>
#include <grainflow/core/state.hpp>
#include <grainflow/io/checkpoint.hpp>
#include <grainflow/dem/packing.hpp>
#include <grainflow/coupling/drag/di_felice.hpp>
#include <grainflow/coupling/drag/beetstra.hpp>
#include <grainflow/coupling/drag/ergun_wen_yu.hpp>
#include <grainflow/coupling/drag/huilin_gidaspow.hpp>
#include <grainflow/coupling/drag/koch_hill.hpp>
#include <grainflow/coupling/drag/rong.hpp>
#include <grainflow/coupling/drag/syamlal_obrien.hpp>
#include <grainflow/coupling/void_fraction/centre.hpp>
#include <grainflow/coupling/void_fraction/divided.hpp>
#include <grainflow/coupling/void_fraction/spread.hpp>
#include <grainflow/fluid/field_output.hpp>
#include <grainflow/io/csv_series.hpp>
#include <grainflow/io/packing_csv.hpp>
#include <grainflow/io/summary_json.hpp>
#include <grainflow/io/xdmf.hpp>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fmt/core.h>
#include <algorithm>
#include <memory>
#include <numeric>
#include <optional>
#include <type_traits>

namespace grainflow::programs {
namespace {

/// What the analysers measure and how often (the --analyse options).
struct AnalysisSpec {
    bool enabled = true;
    double every = 0.01;  ///< simulated seconds between analyser samples (and timeseries rows)
    std::vector<double> lacey_cells{0.005, 0.0075, 0.01};
    std::size_t lacey_min_particles = 3;
    analysis::LaceyMixingIndex::Composition lacey_composition = analysis::LaceyMixingIndex::Composition::number;
    std::vector<std::uint64_t> trajectory_ids;  ///< empty: two per species, chosen from the bed
    std::vector<double> mid_plane_times;        ///< empty: the start of the averaging window and the end
    std::size_t pdf_bins = 50;
    std::vector<double> pdf_times;  ///< instants of the single-sample PDFs (the study: 0, 2, 2.2, 16.8 s)
    double lacey_from = -1.0, radial_from = -1.0, axial_from = -1.0;  ///< window starts; < 0: --average-from
    double bed_threshold = 0.05;
};

/// A run: its model (bed_model.hpp) and what the program does around it.
struct RunSpec : BedModelSpec {
    double end_time = 0.5, write_every = 0.1, average_from = -1.0, progress_every = 10.0;
    double stop_at = 0.0;  ///< > 0: stop at this simulated time as if interrupted (--stop-at)
    std::filesystem::path out;
    std::string program;
    double d_small = 3e-3, d_large = 4e-3;
    double checkpoint_every = 1.0;  ///< simulated seconds between checkpoints; 0: none
    std::filesystem::path restart;  ///< the checkpoint to continue from (empty: a new run)
    std::string arguments;          ///< the given options, one `--name=value` per line
    AnalysisSpec analysis;
};

/// Bed height from the cross-section-averaged solids-fraction profile (slabs of half a small
/// diameter), threshold solids fraction --bed-threshold (default 0.05; analysis/bed_height.hpp explains the rule).
double bed_height_of(const particles::ParticleSet& p, const geometry::Column& column, double threshold,
                     std::vector<double>& profile, std::vector<double>& z) {
    return analysis::bed_height_of_particles(p, column, p.min_radius(), threshold, profile, z);
}

/// Text of a cell size for file and key names: 0.0075 -> "7p5mm".
std::string cell_tag(double cell) {
    std::string t = fmt::format("{:g}", cell * 1e3);
    std::replace(t.begin(), t.end(), '.', 'p');
    return t + "mm";
}

/// "t2p2s" for 2.2 s: an instant in a file or checkpoint name.
std::string time_tag(double t) {
    std::string s = fmt::format("t{:g}s", t);
    std::replace(s.begin(), s.end(), '.', 'p');
    return s;
}

/// Every analyser of a run, sampled together every `AnalysisSpec::every` seconds.
struct RunAnalysers {
    std::vector<analysis::LaceyMixingIndex> lacey;
    std::size_t lacey_headline = 0;  ///< the cell size reported as `lacey_mean` (7.5 mm if given)
    analysis::MeanSquareDisplacement msd;
    std::optional<analysis::Trajectories> trajectories;
    analysis::CoordinationNumber coordination;
    std::optional<analysis::RadialProfile> radial;
    std::optional<analysis::AxialProfile> axial;
    std::optional<analysis::ContactForcePdf> contact_pdf;
    std::optional<analysis::DragForcePdf> drag_pdf;
    std::optional<analysis::FluidVelocityFluctuation> fluctuation;
    std::optional<analysis::MidPlane> mid_plane;
    std::optional<analysis::VerticalForceBalance> force_balance;
    /// Off in a run continued from a checkpoint written before it existed (it has no history).
    std::optional<analysis::SpeciesLayers> species_layers;
    std::vector<analysis::ContactForcePdf> contact_pdf_at;  ///< one per --pdf-times instant
    std::vector<analysis::DragForcePdf> drag_pdf_at;
    std::vector<double> coordination_times;
    double wall_seconds = 0.0;

    /// Calls f(name, csv, analyser) for every analyser in use, in the order they are sampled:
    /// `name` is its group in the checkpoint, `csv` its file in the run's folder (without .csv).
    /// The one list of the analysers: their state, their sampling and their CSVs all go through it.
    template <class F>
    void for_each_analyser(F&& f) {
        each(*this, f);
    }
    template <class F>
    void for_each_analyser(F&& f) const {
        each(*this, f);
    }
    template <class Self, class F>
    static void each(Self& self, F& f) {  // for the const and the non-const list alike
        for (auto& l : self.lacey) {
            const std::string tag = "lacey_" + cell_tag(l.params().cell);
            f(tag, tag, l);
        }
        f("msd", "msd", self.msd);
        auto optional = [&](const char* name, auto& a) {
            if (a) f(name, name, *a);
        };
        optional("trajectories", self.trajectories);
        f("coordination", "coordination_number", self.coordination);
        optional("radial_profile", self.radial);
        optional("axial_profile", self.axial);
        optional("contact_force_pdf", self.contact_pdf);  // its CSV is a header only while every force is 0
        optional("drag_force_pdf", self.drag_pdf);
        optional("fluid_velocity_fluctuation", self.fluctuation);
        optional("mid_plane", self.mid_plane);
        optional("force_balance", self.force_balance);
        optional("species_layers", self.species_layers);
        for (auto& a : self.contact_pdf_at) {
            const std::string tag = "contact_force_pdf_" + time_tag(a.params().t_start);
            f(tag, tag, a);
        }
        for (auto& a : self.drag_pdf_at) {
            const std::string tag = "drag_force_pdf_" + time_tag(a.params().t_start);
            f(tag, tag, a);
        }
    }

    /// Every analyser samples the model at `t` (one coupling step has just ended, or t = 0).
    template <class Model>
    void sample(double t, Model& model) {
        const auto& p = model.particles();
        const analysis::FluidForces forces{model.dem().external_forces(), model.drag_forces()};
        for_each_analyser([&](const std::string&, const std::string&, auto& a) {
            using A = std::remove_cvref_t<decltype(a)>;
            if constexpr (std::is_same_v<A, analysis::CoordinationNumber>) {
                model.dem().update_coordination_numbers();
                a.sample(t, p);
            } else if constexpr (std::is_same_v<A, analysis::FluidVelocityFluctuation>) {
                a.sample(t, model.fluid());
            } else if constexpr (std::is_same_v<A, analysis::MidPlane>) {
                a.sample(t, model.fluid(), p);
            } else if constexpr (std::is_same_v<A, analysis::VerticalForceBalance>) {
                const auto& dem = model.dem();
                double side = 0.0;  // walls: floor, lid, then the sides
                for (std::size_t w = 2; w < dem.column().walls().size(); ++w) side += dem.wall_force_z(w);
                a.sample(t, p, forces, dem.wall_force_z(0), dem.wall_force_z(1), side);
            } else if constexpr (analysis::FluidForceAnalyser<A>) {
                a.sample(t, p, forces);
            } else {
                a.sample(t, p);
            }
        });
        coordination_times.push_back(t);
    }

    /// Restart state: every analyser's accumulators (their parameters come from the options).
    template <class V>
    void visit_state(V&& v) {
        for_each_analyser([&](const std::string& name, const std::string&, auto& a) { state::visit_nested(v, name, a); });
        v("coordination_times", coordination_times);
    }
    void after_restore() {
        for_each_analyser([](const std::string&, const std::string&, auto& a) {
            if constexpr (requires { a.after_restore(); }) a.after_restore();
        });
    }

    void write(const std::filesystem::path& dir) const {
        for_each_analyser([&](const std::string&, const std::string& csv, const auto& a) { a.write_csv(dir / (csv + ".csv")); });
    }
};

/// Two ids per species: the particles at the first and third quartile of the species' heights.
std::vector<std::uint64_t> default_trajectory_ids(const particles::ParticleSet& p) {
    std::uint32_t ns = 0;
    for (auto s : p.species) ns = std::max(ns, s + 1);
    std::vector<std::uint64_t> ids;
    for (std::uint32_t s = 0; s < ns; ++s) {
        std::vector<std::size_t> idx;
        for (std::size_t i = 0; i < p.size(); ++i)
            if (p.species[i] == s) idx.push_back(i);
        if (idx.empty()) continue;
        std::sort(idx.begin(), idx.end(), [&](auto a, auto b) { return p.position[a].z() < p.position[b].z(); });
        ids.push_back(p.id[idx[idx.size() / 4]]);
        if (idx.size() > 1) ids.push_back(p.id[idx[(3 * idx.size()) / 4]]);
    }
    return ids;
}

/// Mean of finite values; NaN when none.
double finite_mean(const std::vector<double>& v) {
    double s = 0.0;
    std::size_t n = 0;
    for (double x : v)
        if (std::isfinite(x)) {
            s += x;
            ++n;
        }
    return n ? s / static_cast<double>(n) : std::numeric_limits<double>::quiet_NaN();
}

/// summary.set for a value that may be undefined (NaN): written as -1 with a note in the docs.
void set_or_undefined(io::SummaryJson& summary, std::string_view key, double v) { summary.set(key, std::isfinite(v) ? v : -1.0); }

/// What a run carries beyond the model and its analysers, for checkpoints: the values resolved
/// at its start (so a continued run keeps its averaging window, its followed particles and its
/// reference for lost particles) and the arguments it was started with.
struct ProgramState {
    std::string arguments;  ///< the run's given options, one `--name=value` per line
    double average_from = 0.0;
    double bed_height_initial = 0.0;
    std::uint64_t particles_initial = 0;
    double mass_initial = 0.0;
    std::vector<std::uint64_t> trajectory_ids;
    std::vector<double> mid_plane_times;

    template <class V>
    void visit_state(V&& v) {
        v("arguments", arguments);
        v("average_from", average_from);
        v("bed_height_initial", bed_height_initial);
        v("particles_initial", particles_initial);
        v("mass_initial", mass_initial);
        v("trajectory_ids", trajectory_ids);
        v("mid_plane_times", mid_plane_times);
    }
};

/// The particles and the program state of a checkpoint, read before the model is built from them.
std::pair<particles::ParticleSet, ProgramState> read_checkpoint_start(const std::filesystem::path& path) {
    ProgramState ps;
    io::read_checkpoint(path, [&](io::StateReader& r) { state::visit_nested(r, "program", ps); });
    return {particles_of_checkpoint(path), std::move(ps)};
}

template <class Drag, class Scheme>
int fluidize(const RunSpec& spec, particles::ParticleSet bed, Drag drag, Scheme scheme) {
    using clock = std::chrono::steady_clock;
    const auto wall_start = clock::now();
    const bool restart = !spec.restart.empty();
    ProgramState ps;
    if (restart) {
        std::tie(bed, ps) = read_checkpoint_start(spec.restart);
    } else {
        ps.arguments = spec.arguments;
        ps.particles_initial = bed.size();
        ps.mass_initial = bed.total_mass();
    }
    // The small and the large species: those of the smallest and the largest particle.
    std::uint32_t small_species = 0, large_species = 0;
    if (!bed.empty()) {
        const auto [lo, hi] = std::minmax_element(bed.radius.begin(), bed.radius.end());
        small_species = bed.species[static_cast<std::size_t>(lo - bed.radius.begin())];
        large_species = bed.species[static_cast<std::size_t>(hi - bed.radius.begin())];
    }
    if (!restart)
        ps.trajectory_ids = spec.analysis.trajectory_ids.empty() ? default_trajectory_ids(bed) : spec.analysis.trajectory_ids;
    auto model = make_bed_model(spec, std::move(bed), drag, scheme);

    const auto& p = model.particles();
    const double weight = correlations::bed_weight_per_area(spec.medium, p, spec.column);
    fmt::print("{}: {} particles, {}, grid {}x{}x{}, {} (rho {} kg/m3, mu {} Pa s)\n", spec.program, p.size(),
               spec.column.describe(), spec.cells[0], spec.cells[1], spec.cells[2], spec.medium.name,
               spec.medium.density, spec.medium.viscosity);
    fmt::print("  drag {}, void fraction {}, dt_DEM {:.3g} s ({:.3f} of Rayleigh), dt_CFD {:.3g} s\n", Drag::name,
               Scheme::name, spec.dt_dem, spec.dt_dem / model.dem().rayleigh_time_step(), model.cfd_time_step());
    fmt::print("  Us {:.4g} m/s = {:.3g} Umf (Wen-Yu, small diameter: {:.4g} m/s); bed weight {:.1f} Pa\n", spec.us,
               spec.us / spec.umf, spec.umf, weight);
    {   // The correlations that set up and read the run, and the dimensionless groups.
        const double rho_p = spec.material.density;
        double d_min = INFINITY, d_max = 0.0;
        for (double r : p.radius) {
            d_min = std::min(d_min, 2 * r);
            d_max = std::max(d_max, 2 * r);
        }
        const double d32 = correlations::sauter_mean_diameter(p);
        const double ar_small = correlations::archimedes(spec.medium, d_min, rho_p);
        const double umf_large = correlations::wen_yu_umf(spec.medium, d_max, rho_p);
        const double solid_volume = p.total_volume();
        const double h0 = dem::bed_surface_height(p, spec.column);
        const double af0 = h0 > 0 ? 1.0 - solid_volume / (spec.column.cross_section_area() * h0) : 1.0;
        fmt::print("  Ar (small) {:.4g}, Re_mf (Wen-Yu) {:.4g}; Umf of the large particles {:.4g} m/s; d32 {:.4g} mm; "
                   "Ergun dP of the packed bed at Us (H {:.4f} m, af {:.3f}) {:.1f} Pa\n",
                   ar_small, correlations::wen_yu_reynolds_mf(ar_small), umf_large, d32 * 1e3, h0, af0,
                   correlations::ergun_pressure_gradient(spec.medium, spec.us, af0, d32) * h0);
        fmt::print("  {}\n", correlations::dimensionless_groups(spec.medium, rho_p, d32, 0.5 * spec.umf, 3.0 * spec.umf).describe());
    }

    if (!restart) {
        ps.average_from = spec.average_from >= 0 ? spec.average_from : 0.5 * spec.end_time;
        ps.mid_plane_times = spec.analysis.mid_plane_times;
        if (ps.mid_plane_times.empty()) ps.mid_plane_times = {ps.average_from, spec.end_time};
    }
    const double average_from = ps.average_from;
    const auto& as = spec.analysis;
    const fluid::Grid& grid = model.fluid().grid();

    // The analysers (all on unless --no-analyse).
    RunAnalysers an;
    if (as.enabled) {
        for (double c : as.lacey_cells) {
            an.lacey.emplace_back(spec.column, analysis::LaceyMixingIndex::Params{c, as.lacey_min_particles, large_species, as.lacey_composition});
            if (std::abs(c - 0.0075) < 1e-9) an.lacey_headline = an.lacey.size() - 1;
        }
        an.trajectories.emplace(ps.trajectory_ids);
        const double r_max = spec.column.is_cylinder() ? spec.column.radius()
                                                       : 0.5 * std::min(spec.column.width_x(), spec.column.width_y());
        auto from = [&](double t) { return t >= 0.0 ? t : average_from; };
        an.radial.emplace(analysis::RadialProfile::Params{.r_max = r_max, .bins = 10, .t_start = from(as.radial_from)});
        const auto zbins = static_cast<std::size_t>(std::clamp(std::lround(spec.column.height() / (2.0 * spec.d_large)), 10L, 200L));
        an.axial.emplace(analysis::AxialProfile::Params{.z_min = 0.0, .z_max = spec.column.height(), .bins = zbins,
                                                        .t_start = from(as.axial_from)});
        const Vec3 g = model.dem().settings().gravity;
        an.contact_pdf.emplace(analysis::ContactForcePdf::Params{.bins = as.pdf_bins, .t_start = average_from, .gravity = g});
        an.drag_pdf.emplace(analysis::DragForcePdf::Params{.bins = as.pdf_bins, .t_start = average_from, .gravity = g});
        an.fluctuation.emplace(grid, analysis::FluidVelocityFluctuation::Params{.t_start = average_from, .interval = as.every});
        an.mid_plane.emplace(grid, analysis::MidPlane::Params{ps.mid_plane_times, {}});
        an.force_balance.emplace(analysis::VerticalForceBalance::Params{.area = spec.column.cross_section_area(),
                                                                        .fluid_density = spec.medium.density,
                                                                        .gravity_z = g.z(),
                                                                        .t_start = average_from});
        // Where each species sits: slabs of half the smallest diameter, as the bed height.
        bool layers_in_checkpoint = true;
        if (restart)
            io::read_checkpoint(spec.restart, [&](io::StateReader& r) {
                layers_in_checkpoint = r.has("analysis/species_layers/samples");
            });
        if (layers_in_checkpoint)
            an.species_layers.emplace(spec.column, analysis::SpeciesLayers::Params{
                                                       .species = std::max(small_species, large_species) + 1,
                                                       .lower_species = large_species,
                                                       .upper_species = small_species,
                                                       .slab = p.min_radius(),
                                                       .threshold = as.bed_threshold,
                                                       .t_start = average_from});
        else
            fmt::print("  species_layers.csv: off in this run (its checkpoint was written before the analyser "
                       "existed)\n");
        // An instant's PDF is one sample: the window [t, t] (t on the sampling grid, checked with the options).
        for (double t : as.pdf_times) {
            an.contact_pdf_at.emplace_back(
                analysis::ContactForcePdf::Params{.bins = as.pdf_bins, .t_start = t, .t_end = t, .gravity = g});
            an.drag_pdf_at.emplace_back(
                analysis::DragForcePdf::Params{.bins = as.pdf_bins, .t_start = t, .t_end = t, .gravity = g});
        }
    }
    // Sample every analyser at `t` (one coupling step has just ended, or t = 0).
    auto analyse = [&](double t) {
        const auto t0 = clock::now();
        an.sample(t, model);
        an.wall_seconds += std::chrono::duration<double>(clock::now() - t0).count();
    };

    analysis::PressureDrop pressure({.t_start = average_from});
    analysis::PressureDrop pressure_to_outlet({.t_start = average_from});  // inlet to outlet: the freeboard's share too
    analysis::BedHeight bed_height({.threshold = as.bed_threshold});
    std::vector<double> profile, z, row;

    // Everything a continued run needs, written to a temporary and renamed (never a half file).
    auto write_checkpoint = [&](const std::filesystem::path& path) {
        io::write_checkpoint(path, [&](io::StateWriter& w) {
            state::visit_nested(w, "model", model);
            state::visit_nested(w, "analysis", an);
            state::visit_nested(w, "pressure_drop", pressure);
            state::visit_nested(w, "pressure_drop_to_outlet", pressure_to_outlet);
            state::visit_nested(w, "bed_height", bed_height);
            state::visit_nested(w, "program", ps);
            w("program/name", std::string(spec.program));  // which program may continue it
        });
    };
    if (restart) {
        io::read_checkpoint(spec.restart, [&](io::StateReader& r) {
            state::visit_nested(r, "model", model);
            state::visit_nested(r, "analysis", an);
            state::visit_nested(r, "pressure_drop", pressure);
            state::visit_nested(r, "pressure_drop_to_outlet", pressure_to_outlet);
            state::visit_nested(r, "bed_height", bed_height);
        });
        model.after_restore();
        an.after_restore();
        fmt::print("  continuing from {} at t = {:.6g} s (coupling step {})\n", spec.restart.string(), model.time(),
                   model.coupling_steps());
    }
    const auto steps = static_cast<std::uint64_t>(std::llround(spec.end_time / model.cfd_time_step()));
    if (restart && model.coupling_steps() >= steps)
        grainflow::detail::fail("--end-time {} s is not after the time of the checkpoint {} ({:.6g} s): give a later "
                                "end time to continue the run",
                                spec.end_time, spec.restart.string(), model.time());
    // --stop-at: the last step this process takes; the run's outputs are those of a run interrupted
    // there (the end-of-run files are not written), so they compare row for row with the full run's.
    const std::uint64_t last_step =
        spec.stop_at > 0.0 ? std::min(steps, static_cast<std::uint64_t>(std::llround(spec.stop_at / model.cfd_time_step())))
                           : steps;
    if (spec.stop_at > 0.0 && last_step <= model.coupling_steps())
        grainflow::detail::fail("--stop-at {} s is not after the run's time {:.6g} s: give a later time, at most "
                                "--end-time {} s",
                                spec.stop_at, model.time(), spec.end_time);

    std::filesystem::create_directories(spec.out);
    // top_layer_solids_fraction and within_50mm_of_lid (share of the particles whose centre is
    // within 0.05 m of the lid): the evidence of a layer held against the lid (theory.md).
    std::vector<std::string> columns{"time", "bed_height", "pressure_drop", "max_courant", "max_overlap_ratio",
                                     "pressure_iterations", "top_layer_solids_fraction", "within_50mm_of_lid"};
    if (as.enabled) {
        for (const auto& l : an.lacey) columns.push_back("lacey_index_" + cell_tag(l.params().cell));
        columns.insert(columns.end(), {"msd_small_m2", "msd_large_m2", "coordination_mean"});
    }
    // A continued run appends to the series of the run it continues, dropping what that run wrote
    // after its checkpoint, so its files equal those of a run that went straight through.
    const auto mode = restart ? io::SeriesMode::append : io::SeriesMode::create;
    const double resume_time = restart ? model.time() : std::numeric_limits<double>::infinity();
    io::CsvSeries timeseries(spec.out / "timeseries.csv", columns, mode, resume_time);
    io::ParticleSeries particle_out(spec.out / "particles", mode, resume_time);
    io::GridSeries fluid_out(spec.out / "fluid", fluid::grid_spec(model.fluid().grid()), mode, resume_time);
    if (!restart) {
        particle_out.write(model.time(), p);
        fluid::write_fields(fluid_out, model.fluid());
        if (as.enabled) analyse(0.0);
        ps.bed_height_initial = bed_height_of(p, spec.column, as.bed_threshold, profile, z);
        bed_height.sample(0.0, z, profile);
    }
    const double height0 = ps.bed_height_initial;
    const auto n0 = static_cast<std::size_t>(ps.particles_initial);
    const double mass0 = ps.mass_initial;
    const auto checkpoint_path = spec.out / "checkpoint.h5";
    using Model = std::remove_cvref_t<decltype(model)>;
    const double start_time = model.time();
    const std::uint64_t first_step = model.coupling_steps() + 1;
    double bed_wall = 0.0, output_wall = 0.0;
    double height = 0.0, dp = 0.0;  // of the last coupling step
    model.reset_timings();  // the time split covers this process's steps

    // The observers of a coupling step, in the order they look at it (coupling/run.hpp): the
    // health check, the bed height and pressure drop (every step), the analysers and the time
    // series, the snapshots and CSVs, the checkpoint, the progress line.
    coupling::HealthObserver health(health_limits_for(spec));
    auto bed_and_pressure = coupling::every(1, [&](const Model& m, const coupling::RunPoint& at) {
        const auto tb = clock::now();
        height = bed_height_of(p, spec.column, as.bed_threshold, profile, z);
        dp = pressure.sample(at.time, m.fluid(), 0.0, height);
        pressure_to_outlet.sample(at.time, m.fluid(), 0.0, spec.column.height());
        bed_wall += std::chrono::duration<double>(clock::now() - tb).count();
    });
    auto series = coupling::every(coupling::steps_per(model, as.every), [&](const Model& m, const coupling::RunPoint& at) {
        const double t = at.time;
        bed_height.sample(t, z, profile);
        if (as.enabled) analyse(t);
        const auto& fs = m.fluid().last_stats();
        std::size_t near_lid = 0;
        const double z_band = spec.column.height() - 0.05;
        for (std::size_t i = 0; i < p.size(); ++i) near_lid += p.position[i].z() > z_band;
        row = {t, height, dp, fs.max_courant, health.last().overlap.ratio, static_cast<double>(fs.pressure_iterations),
               health.last().top_layer_solids_fraction,
               p.empty() ? 0.0 : static_cast<double>(near_lid) / static_cast<double>(p.size())};
        if (as.enabled) {
            for (const auto& l : an.lacey) row.push_back(l.results().back().index);
            const auto& msd = an.msd.samples().back().msd;
            row.push_back(small_species < msd.size() ? msd[small_species] : NAN);
            row.push_back(large_species < msd.size() ? msd[large_species] : NAN);
            row.push_back(an.coordination.mean(an.coordination.samples().size() - 1));
            for (double& v : row)
                if (!std::isfinite(v)) v = -1.0;  // undefined (e.g. Lacey with < 2 valid cells)
        }
        timeseries.append(row);
    });
    auto snapshots = coupling::every(coupling::steps_per(model, spec.write_every), [&](const Model& m, const coupling::RunPoint& at) {
        const auto to = clock::now();
        particle_out.write(at.time, p);
        fluid::write_fields(fluid_out, m.fluid());
        pressure.write_csv(spec.out / "pressure_drop.csv");
        bed_height.write_csv(spec.out / "bed_height.csv");
        double analysers_csv = 0.0;
        if (as.enabled) {
            const auto tw = clock::now();
            an.write(spec.out);
            analysers_csv = std::chrono::duration<double>(clock::now() - tw).count();
            an.wall_seconds += analysers_csv;  // counted with the analysers
        }
        output_wall += std::chrono::duration<double>(clock::now() - to).count() - analysers_csv;
    });
    coupling::CheckpointObserver checkpoints(
        coupling::steps_per(model, spec.checkpoint_every),
        [&](const Model&, const coupling::RunPoint&) {
            const auto tc = clock::now();
            write_checkpoint(checkpoint_path);
            output_wall += std::chrono::duration<double>(clock::now() - tc).count();
        },
        restart ? model.time() : -1.0);
    coupling::ProgressReport progress(
        spec.progress_every, [&](const Model&) { return fmt::format("dP {:.1f} Pa, H {:.4f} m", dp, height); }, wall_start);
    try {
        coupling::run(model, {.end_time = spec.end_time, .stop_at = spec.stop_at}, health, bed_and_pressure, series,
                      snapshots, checkpoints, progress);
    } catch (const run_error& e) {
        // Stop with the state as it is, for inspection; checkpoint.h5 stays the last good one.
        const auto stop_path = spec.out / "checkpoint_at_stop.h5";
        std::string saved;
        try {
            write_checkpoint(stop_path);
            saved = fmt::format(" The state at the stop is in {}.", stop_path.string());
        } catch (const std::exception& w) {
            saved = fmt::format(" (The state at the stop could not be written: {}.)", w.what());
        }
        const std::string last =
            checkpoints.last_time() >= 0
                ? fmt::format(" The last good checkpoint is {} (t = {:.6g} s); --restart continues from it with the "
                              "same options (a changed option needs a new run).",
                              checkpoint_path.string(), checkpoints.last_time())
                : std::string(" No checkpoint was written before the stop (--checkpoint-every).");
        throw run_error(fmt::format("{} stopped at t = {:.6g} s: {}.{}{}", spec.program, model.time(), e.what(), saved, last));
    }
    const double health_wall = health.wall_seconds();
    if (last_step < steps) {
        fmt::print("{}: stopped at t = {:.6g} s as --stop-at asked; the outputs are those of a run interrupted there "
                   "(no summary){}\n",
                   spec.program, model.time(),
                   spec.checkpoint_every > 0 ? fmt::format("; --restart {} continues it", checkpoint_path.string()) : "");
        return 0;
    }
    const double wall = std::chrono::duration<double>(clock::now() - wall_start).count();
    const auto& tm = model.timings();
    const auto [h_mean, h_std] = bed_height.mean_std(average_from);
    io::SummaryJson summary;
    summary.set("medium", std::string(spec.medium.name));
    summary.set("umf_wen_yu", spec.umf);
    summary.set("us", spec.us);
    summary.set("inlet_ramp_time_s", spec.ramp_time);
    summary.set("us_over_umf", spec.us / spec.umf);
    summary.set("particles", p.size());
    summary.set("lost_particles", n0 - p.size());
    summary.set("particle_mass_change_kg", p.total_mass() - mass0);
    set_or_undefined(summary, "pressure_drop_mean_pa", pressure.mean());
    set_or_undefined(summary, "pressure_drop_std_pa", pressure.std_dev());
    set_or_undefined(summary, "pressure_drop_relative_fluctuation", pressure.relative_fluctuation());
    set_or_undefined(summary, "pressure_drop_to_outlet_mean_pa", pressure_to_outlet.mean());
    set_or_undefined(summary, "bed_height_mean_m", h_mean);
    set_or_undefined(summary, "bed_height_std_m", h_std);
    summary.set("bed_weight_pa", weight);
    summary.set("bed_height_initial_m", height0);
    // Solids fraction of the initial bed: particle volume over the column volume below its surface.
    double solid_volume = 0.0;
    for (double r : p.radius) solid_volume += sphere_volume(r);
    summary.set("solids_fraction_initial", height0 > 0.0 ? solid_volume / (spec.column.cross_section_area() * height0) : 0.0);
    summary.set("pressure_drop_over_bed_weight", std::isfinite(pressure.mean()) ? pressure.mean() / weight : -1.0);
    summary.set("average_from_s", average_from);
    summary.set("d_small_m", spec.d_small);
    summary.set("d_large_m", spec.d_large);
    if (!p.empty()) summary.set("d32_m", correlations::sauter_mean_diameter(p));
    summary.set("particle_density_kg_m3", spec.material.density);
    summary.set("fluid_density_kg_m3", spec.medium.density);
    summary.set("fluid_viscosity_pa_s", spec.medium.viscosity);
    const double lacey_from = as.lacey_from >= 0.0 ? as.lacey_from : average_from;
    if (as.enabled) {
        summary.set("lacey_from_s", lacey_from);
        summary.set("radial_profile_from_s", an.radial->params().t_start);
        summary.set("axial_profile_from_s", an.axial->params().t_start);
        const auto window_values = [&](auto&& get, const auto& results) {
            std::vector<double> v;
            for (const auto& r : results)
                if (r.time >= lacey_from - 1e-12) v.push_back(get(r));
            return finite_mean(v);
        };
        summary.set("lacey_composition", std::string(analysis::LaceyMixingIndex::composition_name(as.lacey_composition)));
        for (std::size_t k = 0; k < an.lacey.size(); ++k) {
            const auto& l = an.lacey[k];
            const std::string tag = cell_tag(l.params().cell);
            const auto& r = l.results();
            const double m = l.mean_index(lacey_from - 1e-12);
            if (k == an.lacey_headline) set_or_undefined(summary, "lacey_mean", m);
            set_or_undefined(summary, "lacey_mean_" + tag, m);
            set_or_undefined(summary, "lacey_final_" + tag, r.back().index);
            set_or_undefined(summary, "lacey_valid_cells_" + tag,
                             window_values([](const auto& x) { return static_cast<double>(x.valid_cells); }, r));
            set_or_undefined(summary, "lacey_mean_occupancy_" + tag,
                             window_values([](const auto& x) { return x.mean_occupancy; }, r));
            set_or_undefined(summary, "lacey_rejected_share_" + tag,
                             window_values([](const auto& x) { return x.rejected_share; }, r));
        }
        summary.set("species_small", small_species);
        summary.set("species_large", large_species);
        set_or_undefined(summary, "msd_small_final", an.msd.final_msd(small_species));
        set_or_undefined(summary, "msd_large_final", an.msd.final_msd(large_species));
        const double uf = an.fluctuation->value();
        set_or_undefined(summary, "fluid_velocity_fluctuation", uf);
        set_or_undefined(summary, "fluid_velocity_fluctuation_over_umf", uf / spec.umf);
        summary.set("fluid_velocity_fluctuation_instants", an.fluctuation->instants());
        // Coordination means over the window, per species and over all particles.
        const auto& cs = an.coordination.samples();
        auto cn_mean = [&](std::uint32_t s) {
            std::vector<double> v;
            for (std::size_t k = 0; k < cs.size(); ++k)
                if (cs[k].time >= average_from - 1e-12 && (s == analysis::CoordinationNumber::all || s + 1 < cs[k].counts.size()))
                    v.push_back(an.coordination.mean(k, s));
            return finite_mean(v);
        };
        set_or_undefined(summary, "coordination_mean_small", cn_mean(small_species));
        set_or_undefined(summary, "coordination_mean_large", cn_mean(large_species));
        set_or_undefined(summary, "coordination_mean_all", cn_mean(analysis::CoordinationNumber::all));
        set_or_undefined(summary, "coordination_initial_mean_all", an.coordination.mean(0));
        auto pdf_means = [&](const auto& pdf, std::string_view stem) {
            const bool ok = pdf.samples() > 0 && pdf.f_max() > 0.0;
            set_or_undefined(summary, fmt::format("{}_mean_small_n", stem), ok ? pdf.mean(small_species) : NAN);
            set_or_undefined(summary, fmt::format("{}_mean_large_n", stem), ok ? pdf.mean(large_species) : NAN);
            set_or_undefined(summary, fmt::format("{}_mean_all_n", stem), ok ? pdf.mean() : NAN);
            summary.set(fmt::format("{}_overflow_share", stem), ok ? pdf.overflow_share() : 0.0);
        };
        pdf_means(*an.contact_pdf, "contact_force");
        pdf_means(*an.drag_pdf, "drag_force");
        for (const auto& a : an.contact_pdf_at) pdf_means(a, "contact_force_" + time_tag(a.params().t_start));
        for (const auto& a : an.drag_pdf_at) pdf_means(a, "drag_force_" + time_tag(a.params().t_start));
        // Where the weight goes (analysis/force_balance.hpp), per unit cross-section, over the window.
        const auto fb = an.force_balance->means();
        set_or_undefined(summary, "force_balance_weight_net_pa", fb.weight_net);
        set_or_undefined(summary, "force_balance_fluid_net_pa", fb.fluid_net);
        set_or_undefined(summary, "force_balance_drag_pa", fb.drag);
        set_or_undefined(summary, "force_balance_floor_pa", fb.floor);
        set_or_undefined(summary, "force_balance_lid_pa", fb.lid);
        set_or_undefined(summary, "force_balance_side_wall_pa", fb.side);
        set_or_undefined(summary, "force_balance_momentum_rate_pa", fb.momentum_rate);
        set_or_undefined(summary, "force_balance_residual_pa", fb.residual);
        summary.set("mid_plane_snapshots", an.mid_plane->snapshots());
        if (an.species_layers) {  // the layers over the window; layer height = top - bottom
            const auto m = an.species_layers->mean();
            set_or_undefined(summary, "species_layers_total_height_mean_m", m.total_height);
            for (std::size_t s = 0; s < m.top.size(); ++s) {
                set_or_undefined(summary, fmt::format("species_layers_bottom_mean_m_{}", s), m.bottom[s]);
                set_or_undefined(summary, fmt::format("species_layers_top_mean_m_{}", s), m.top[s]);
            }
            set_or_undefined(summary, "large_layer_height_m", m.top[large_species] - m.bottom[large_species]);
            set_or_undefined(summary, "small_layer_height_m", m.top[small_species] - m.bottom[small_species]);
            set_or_undefined(summary, "mixed_zone_height_m", m.mixed_zone);
        }
        an.write(spec.out);
    }
    pressure.write_csv(spec.out / "pressure_drop.csv");
    bed_height.write_csv(spec.out / "bed_height.csv");
    summary.set("analysis_enabled", as.enabled);
    summary.set("analyse_every_s", as.every);
    // Wall time of the analysers (sampling and writing their CSVs), and of the bed height and
    // pressure drop taken at every coupling step (always on).
    summary.set("analysis_wall_seconds", an.wall_seconds);
    summary.set("analysis_overhead_fraction", an.wall_seconds / std::max(wall - an.wall_seconds, 1e-9));
    summary.set("bed_height_pressure_wall_seconds", bed_wall);
    // The run health checks after every coupling step, and the warnings they gave.
    summary.set("health_check_wall_seconds", health_wall);
    summary.set("health_warnings", health.last().warnings);
    summary.set("max_overlap_ratio_last", health.last().overlap.ratio);
    // The void-fraction clamp (af raised to alpha_min where a cell got more solid than it holds),
    // over the coupling steps of this process (a continued run counts from its restart).
    const auto& ms = model.mapping().stats();
    summary.set("void_fraction_scheme", std::string(Scheme::name));
    if constexpr (std::is_same_v<Scheme, coupling::void_fraction::Spread>) {
        summary.set("spread_factor", model.mapping().scheme().spread_factor());
        summary.set("spread_above_diameter_over_cell", model.mapping().scheme().large_diameter_over_cell());
    }
    summary.set("void_fraction_steps_this_process", ms.steps);
    summary.set("void_fraction_clipped_steps_this_process", ms.steps_with_clipping);
    summary.set("void_fraction_clipped_cells_per_step", ms.steps > 0 ? static_cast<double>(ms.total_clipped_cells) / ms.steps : 0.0);
    summary.set("void_fraction_clipped_volume_share", ms.steps > 0 && solid_volume > 0.0 ? ms.total_clipped_volume / ms.steps / solid_volume : 0.0);
    summary.set("simulated_seconds", model.time());
    summary.set("wall_seconds", wall);
    summary.set("simulated_seconds_per_wall_hour", (model.time() - start_time) / wall * 3600.0);  // this process
    summary.set("seconds_dem", tm.dem);
    summary.set("seconds_mapping", tm.mapping);
    summary.set("seconds_fluid", tm.fluid);
    summary.set("seconds_forces", tm.forces);
    summary.write(spec.out / "summary.json");
    fmt::print("{}: dP {:.1f} +- {:.1f} Pa (bed weight {:.1f} Pa), bed height {:.4f} m, {} particles, {} lost\n",
               spec.program, pressure.mean(), pressure.std_dev(), weight, h_mean, p.size(), n0 - p.size());
    if (as.enabled && !an.lacey.empty())
        fmt::print("analysis: Lacey ({}, by {}) {:.3f}, MSD small {:.3g} m2, large {:.3g} m2, u'_fz {:.3g} m/s; analysers "
                   "took {:.3f} s of {:.1f} s wall ({:.2f} % of the rest)\n",
                   cell_tag(an.lacey[an.lacey_headline].params().cell),
                   analysis::LaceyMixingIndex::composition_name(as.lacey_composition), an.lacey[an.lacey_headline].mean_index(lacey_from - 1e-12),
                   an.msd.final_msd(small_species), an.msd.final_msd(large_species), an.fluctuation->value(),
                   an.wall_seconds, wall, 100.0 * an.wall_seconds / std::max(wall - an.wall_seconds, 1e-9));
    const double analyser_wall = an.wall_seconds + bed_wall;
    fmt::print("{}", describe_time_split(model, steps - first_step + 1,
                                         {.analysers = analyser_wall, .health = health_wall, .output = output_wall}, wall));
    fmt::print("results in {}: timeseries.csv, summary.json, pressure_drop.csv, bed_height.csv{}, particles.h5/.xdmf, "
               "fluid.h5/.xdmf\n",
               spec.out.string(),
               as.enabled ? ", lacey_*.csv, msd.csv, trajectories.csv, coordination_number.csv, contact_force_pdf.csv, "
                            "drag_force_pdf.csv, radial_profile.csv, axial_profile.csv, fluid_velocity_fluctuation.csv, "
                            "mid_plane.csv, species_layers.csv"
                          : "");
    return 0;
}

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
    add_bed_options(opt);
    opt.add_string("packing", "", "settled packing CSV (x,y,z,radius[,species]); empty: settle the bed first");
    opt.add_double("us-over-umf", 3.0, "superficial velocity as a multiple of the Wen-Yu Umf of the small particles",
                   {.min = 0.0, .max = 1000.0});
    opt.add_double("us", 0.0, "superficial velocity [m/s]; overrides --us-over-umf when given", {.min = 0.0, .max = 100.0});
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
    if (opt.given("rho-f") || opt.given("mu-f")) spec.medium.name = "custom";
    if (spec.medium.density >= spec.material.density)
        grainflow::detail::fail("--rho-f {} kg/m3 is not below the particle density {} kg/m3: the bed would float",
                                spec.medium.density, spec.material.density);
    spec.umf = correlations::wen_yu_umf(spec.medium, bed_spec_from(opt).small.diameter, spec.material.density);
    spec.us = opt.given("us") ? opt.real("us") : opt.real("us-over-umf") * spec.umf;
    spec.dt_dem = opt.real("dt-dem");
    spec.coupling_interval = static_cast<int>(opt.integer("coupling-interval"));
    const auto& cells = opt.int_list("cells");
    const std::array<int, 3> preset = preset_cells(spec.column, opt.text("grid"));
    spec.cells = cells.empty() ? preset
                               : std::array<int, 3>{static_cast<int>(cells[0]), static_cast<int>(cells[1]),
                                                    static_cast<int>(cells[2])};
    if (opt.given("grid") && !cells.empty() && spec.cells != preset)
        grainflow::detail::fail("--cells {},{},{} disagrees with --grid {} ({},{},{} cells for this column): give one "
                                "of them",
                                spec.cells[0], spec.cells[1], spec.cells[2], opt.text("grid"), preset[0], preset[1],
                                preset[2]);
    spec.threads = static_cast<int>(opt.integer("threads"));
    spec.ramp_time = opt.real("ramp-time");
    spec.max_courant = opt.real("max-courant");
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

particles::ParticleSet particles_of_checkpoint(const std::filesystem::path& path) {
    particles::ParticleSet bed;
    io::read_checkpoint(path, [&](io::StateReader& r) {
        bed.for_each_field([&](const char* name, auto& field) { r(std::string("model/dem/particles/") + name, field); });
    });
    return bed;
}

int run_fluidized_bed(int argc, char** argv, const char* name, const media::Fluid& default_medium) {
    return app::run_program(argc, argv, [&](int argc, char** argv) {
        app::Options opt = make_options(name, default_medium);
        if (!opt.parse(argc, argv)) return 0;
        const bool restart = !opt.text("restart").empty();
        if (restart) opt = continued_options(opt, name, default_medium);

        RunSpec spec;
        static_cast<BedModelSpec&>(spec) = model_spec_from(opt, default_medium);
        spec.program = name;
        const dem::LayeredBedSpec bed_spec = bed_spec_from(opt);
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
        for (const auto& a : opt.given_arguments())
            if (a.rfind("--restart=", 0) != 0 && a.rfind("--dry-run", 0) != 0) spec.arguments += a + "\n";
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

        // Every input is checked before the output directory is touched or any time is spent.
        dem::check_time_step(spec.dt_dem, dem::rayleigh_time_step(spec.material, 0.5 * bed_spec.small.diameter));
        particles::ParticleSet bed;
        if (!restart && !opt.text("packing").empty()) {
            bed = io::read_packing_csv(opt.text("packing"), spec.column, spec.material.density);
            if (!as.trajectory_ids.empty()) {
                std::uint64_t max_id = 0;
                for (auto id : bed.id) max_id = std::max(max_id, id);
                for (auto id : as.trajectory_ids)
                    if (id > max_id)
                        grainflow::detail::fail("--trajectory-ids: id {} is not in the packing (ids 0..{}); give ids "
                                                "of particles of the bed",
                                                id, max_id);
            }
        }
        for (const char* o : {"spread-factor", "spread-above"})
            if (opt.given(o) && opt.text("void-fraction") != "spread")
                grainflow::detail::fail("--{} {} applies to --void-fraction spread only (this run has --void-fraction "
                                        "{}): leave it out, or choose the spread scheme",
                                        o, opt.real(o), opt.text("void-fraction"));
        if (opt.flag("dry-run")) {
            fmt::print("{}: grid {}x{}x{}\n", name, spec.cells[0], spec.cells[1], spec.cells[2]);
            fmt::print("{}: options checked (Us {:.4g} m/s = {:.3g} Umf, end time {} s, out {}); --dry-run: nothing run\n",
                       name, spec.us, spec.us / spec.umf, spec.end_time, spec.out.string());
            return 0;
        }
        if (!restart && opt.text("packing").empty()) {
            dem::LayeredBedSpec s = bed_spec;
            s.threads = spec.threads;
            // Settle with the run's own step: the constant-torque rolling resistance chatters at
            // rest with a kinetic energy that grows as dt^2 (about 1e-10 J per particle at
            // 2e-5 s, the default threshold), so a larger step may never reach the threshold.
            s.time_step = spec.dt_dem;
            fmt::print("{}: no --packing given; settling the layered bed first (DEM step {:.3g} s)\n", name, s.time_step);
            auto [settled, report] = dem::layered_binary_bed(spec.column, s);
            fmt::print("  settled {} particles in {:.3f} s simulated, {:.1f} s wall: bed height {:.4f} m, solid "
                       "fraction {:.3f}\n",
                       report.particles, report.settle_time, report.wall_seconds, report.bed_height,
                       report.solid_fraction);
            bed = std::move(settled);
            // Kept so that later runs (a sweep) can start from it with --packing.
            std::filesystem::create_directories(spec.out);
            io::write_packing_csv(spec.out / "packing.csv", bed);
            fmt::print("  settled packing written to {} (reuse it with --packing)\n", (spec.out / "packing.csv").string());
        }
        // The closure and the scheme are compile-time types: one instantiation per pair.
        auto with_scheme = [&](auto drag) {
            const std::string& scheme = opt.text("void-fraction");
            if (scheme == "divided") return fluidize(spec, std::move(bed), drag, coupling::void_fraction::Divided{});
            if (scheme == "spread")
                return fluidize(spec, std::move(bed), drag,
                                coupling::void_fraction::Spread{opt.real("spread-factor"), opt.real("spread-above")});
            return fluidize(spec, std::move(bed), drag, coupling::void_fraction::Centre{});
        };
        const std::string& drag = opt.text("drag");
        if (drag == "difelice") return with_scheme(coupling::drag::DiFelice{});
        if (drag == "huilin-gidaspow") return with_scheme(coupling::drag::HuilinGidaspow{});
        if (drag == "beetstra") return with_scheme(coupling::drag::Beetstra{});
        if (drag == "koch-hill") return with_scheme(coupling::drag::KochHill{});
        if (drag == "rong") return with_scheme(coupling::drag::Rong{});
        if (drag == "syamlal-obrien") return with_scheme(coupling::drag::SyamlalOBrien{});
        return with_scheme(coupling::drag::ErgunWenYu{});
    });
}

}  // namespace grainflow::programs
