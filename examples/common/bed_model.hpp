#pragma once
// The coupled model of the bed programs (water_bed, air_bed) and of bench_cfd_dem, built in one
// place so that the benchmark times the model the programs run.
#include <grainflow/coupling/cfd_dem.hpp>
#include <grainflow/coupling/drag/di_felice.hpp>
#include <grainflow/dem/contact/hertz_mindlin.hpp>
#include <grainflow/dem/contact/linear_spring_dashpot.hpp>
#include <grainflow/dem/rolling/rolling.hpp>
#include <grainflow/coupling/health.hpp>
#include <grainflow/fluid/grid.hpp>
#include <grainflow/particles/material.hpp>
#include <fmt/core.h>
#include <fmt/ranges.h>
#include <algorithm>
#include <array>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace grainflow::programs {

/// The programs' model: contact law, rolling resistance, drag, void fraction and the fluid's
/// pressure solver chosen.
template <class Law, class Rolling, class Drag, class Scheme, class PressureSolver = fluid::solvers::Multigrid>
using BedModelOf = coupling::CfdDem<fluid::VansPiso<PressureSolver>, Law, Rolling, Drag, Scheme>;
/// ... with the study's contact and rolling laws.
template <class Drag, class Scheme>
using BedModel = BedModelOf<dem::HertzMindlin, dem::rolling::ConstantTorque, Drag, Scheme>;

/// A run-time choice's word in the programs' options and summaries: one table per choice, read
/// both ways, so that an option and the summary cannot spell it differently. The first entry is
/// the option's default.
template <class E>
struct ChoiceWord {
    E value;
    std::string_view word;
};
inline constexpr std::array<ChoiceWord<coupling::VoidFractionRate>, 3> void_fraction_rate_words{{
    {coupling::VoidFractionRate::solid_continuity, "solid-continuity"},
    {coupling::VoidFractionRate::direct, "direct"},
    {coupling::VoidFractionRate::off, "off"},
}};
inline constexpr std::array<ChoiceWord<coupling::FluidSampling>, 2> fluid_sampling_words{{
    {coupling::FluidSampling::mapping_weights, "mapping-weights"},
    {coupling::FluidSampling::trilinear, "trilinear"},
}};
inline constexpr std::array<ChoiceWord<coupling::drag::DiFelice::Reynolds>, 2> difelice_reynolds_words{{
    {coupling::drag::DiFelice::Reynolds::superficial, "superficial"},
    {coupling::drag::DiFelice::Reynolds::interstitial, "interstitial"},
}};

/// The words of a choice, its default first (for app::Options::add_choice).
template <class E, std::size_t N>
std::vector<std::string> words_of(const std::array<ChoiceWord<E>, N>& table) {
    std::vector<std::string> out;
    for (const auto& c : table) out.emplace_back(c.word);
    return out;
}
/// The value a word names; the options have checked the word, so another is a programming error.
template <class E, std::size_t N>
E value_of(const std::array<ChoiceWord<E>, N>& table, std::string_view word) {
    for (const auto& c : table)
        if (c.word == word) return c.value;
    grainflow::detail::fail("'{}' is none of the words of its choice ({})", word, fmt::join(words_of(table), ", "));
}
/// The word of a value.
template <class E, std::size_t N>
std::string word_of(const std::array<ChoiceWord<E>, N>& table, E value) {
    for (const auto& c : table)
        if (c.value == value) return std::string(c.word);
    grainflow::detail::fail("a choice's value has no word: its table misses an entry");
}

/// What the model is built from, beside the particles.
struct BedModelSpec {
    geometry::Column column = geometry::Column::cylinder(0.05, 0.2);
    media::Fluid medium;
    particles::Material material;
    std::array<int, 3> cells{13, 13, 47};
    double us = 0.0;         ///< superficial velocity (m/s)
    double umf = 0.0;        ///< Wen-Yu Umf of the small species, what --us-over-umf multiplies (m/s)
    double dt_dem = 5e-6;    ///< s
    double ramp_time = 0.0;  ///< Us ramped up linearly over this time from t = 0 (s)
    /// A CFD step whose Courant number would exceed this is split into sub-steps
    /// (CouplingSettings::max_courant).
    double max_courant = 0.5;
    int coupling_interval = 40;
    int threads = 0;  ///< of the DEM, the mapping and the fluid alike (one ExecutionContext); 0: all
    coupling::VoidFractionRate void_fraction_rate = coupling::VoidFractionRate::solid_continuity;
    coupling::FluidSampling fluid_sampling = coupling::FluidSampling::mapping_weights;
    std::string contact = "hertz-mindlin";   ///< --contact: hertz-mindlin | linear-spring-dashpot
    std::string rolling = "constant-torque"; ///< --rolling: constant-torque | none | epsd
    bool normal_force_clamp = false;         ///< --normal-force-clamp: Fn clamped at 0 (limit_force)
    double lsd_stiffness = 1.0e4;            ///< --lsd-stiffness: kn of the linear spring (N/m)
    std::string pressure_solver = "multigrid";  ///< --pressure-solver: multigrid | eigen-cg
};

/// One species table entry per species of `bed`, all of `material` (the study's beads differ
/// only in size).
template <class Law = dem::HertzMindlin, class Rolling = dem::rolling::ConstantTorque>
dem::SpeciesTable<Law, Rolling> species_of(const particles::ParticleSet& bed, const particles::Material& material) {
    std::uint32_t nspecies = 1;
    for (auto s : bed.species) nspecies = std::max(nspecies, s + 1);
    return dem::SpeciesTable<Law, Rolling>(std::vector<particles::Material>(nspecies, material), material);
}

/// The fluid Courant number at which a run stops: 1 for the default sub-step target of 0.5, twice
/// a larger target (the fluid solver's limit and the run health check's alike).
inline double courant_stop_for(double max_courant) { return std::max(1.0, 2.0 * max_courant); }

/// The run health check's limits for a model of `spec`.
inline coupling::HealthLimits health_limits_for(const BedModelSpec& spec) {
    coupling::HealthLimits limits;
    limits.courant_stop = courant_stop_for(spec.max_courant);
    return limits;
}

/// The DEM's, the coupling's and the fluid solver's settings of a model spec (the one-rank model's
/// and the model over MPI ranks' alike).
struct ModelSettings {
    dem::DemSettings dem;
    coupling::CouplingSettings coupling;
    fluid::PisoSettings piso;
};
inline ModelSettings model_settings(const BedModelSpec& spec) {
    ModelSettings m;
    const ExecutionContext execution{spec.threads};
    m.dem.time_step = spec.dt_dem;
    m.dem.execution = execution;
    m.coupling.superficial_velocity = spec.us;
    m.coupling.coupling_interval = spec.coupling_interval;
    m.coupling.inlet_ramp_time = spec.ramp_time;
    m.coupling.max_courant = spec.max_courant;
    m.coupling.void_fraction_rate = spec.void_fraction_rate;
    m.coupling.fluid_sampling = spec.fluid_sampling;
    // The fluid's warning and error levels stay above the sub-step target (they are 0.6 and 1
    // for the default target of 0.5).
    m.piso.courant_warning = std::max(m.piso.courant_warning, 1.2 * spec.max_courant);
    m.piso.courant_limit = courant_stop_for(spec.max_courant);
    m.piso.execution = execution;
    return m;
}

template <class Law, class Rolling, class Drag, class Scheme, class PressureSolver = fluid::solvers::Multigrid>
BedModelOf<Law, Rolling, Drag, Scheme, PressureSolver> make_bed_model_of(const BedModelSpec& spec,
                                                                         particles::ParticleSet bed, Law law,
                                                                         Rolling rolling, Drag drag, Scheme scheme,
                                                                         PressureSolver solver = {}) {
    auto species = species_of<Law, Rolling>(bed, spec.material);
    const ModelSettings m = model_settings(spec);
    dem::DemSolver<Law, Rolling> dem(std::move(bed), std::move(species), spec.column, m.dem, law, rolling);
    return BedModelOf<Law, Rolling, Drag, Scheme, PressureSolver>(
        std::move(dem),
        fluid::make_vans_piso(fluid::Grid(spec.column, spec.cells), spec.medium, m.piso, std::move(solver)),
        spec.medium, m.coupling, drag, scheme);
}

/// The model with the study's contact and rolling laws (bench_cfd_dem's).
template <class Drag, class Scheme>
BedModel<Drag, Scheme> make_bed_model(const BedModelSpec& spec, particles::ParticleSet bed, Drag drag = {},
                                      Scheme scheme = {}) {
    return make_bed_model_of(spec, std::move(bed), dem::HertzMindlin{}, dem::rolling::ConstantTorque{}, drag, scheme);
}

/// Wall time of a run outside the model's own step: analysers, health checks, output.
struct RunOverheads {
    double analysers = 0.0, health = 0.0, output = 0.0;
};

/// The time split of the coupled step over `coupling_steps` steps, per coupling step, as
/// bench_cfd_dem and the programs print it: DEM contact forces, integration and list rebuilds;
/// mapping; the fluid's assembly, predictor, pressure and the rest (fluxes and corrections);
/// fluid forces; then what the run did besides.
template <class Model>
std::string describe_time_split(const Model& model, std::uint64_t coupling_steps, const RunOverheads& extra,
                                double wall) {
    const auto& tm = model.timings();
    const auto& dt = model.dem().timings();
    const double n = static_cast<double>(std::max<std::uint64_t>(coupling_steps, 1));
    auto ms = [&](double s) { return 1e3 * s / n; };
    auto pct = [&](double s) { return wall > 0.0 ? 100.0 * s / wall : 0.0; };
    const double fluid_rest = tm.fluid - tm.fluid_assembly - tm.fluid_predictor - tm.fluid_pressure;
    const double dem_rest = tm.dem - dt.contact - dt.integrate - dt.neighbor;
    std::string s = fmt::format("time per coupling step ({} steps, {:.4g} s wall):\n", coupling_steps, wall);
    s += fmt::format("  DEM {:.2f} ms ({:.1f} %): contact forces {:.2f}, integration {:.2f}, list rebuilds {:.2f} ({} "
                     "rebuilds, one per {:.1f} DEM steps), other {:.2f}\n",
                     ms(tm.dem), pct(tm.dem), ms(dt.contact), ms(dt.integrate), ms(dt.neighbor), dt.rebuilds,
                     n * model.settings().coupling_interval / static_cast<double>(std::max<std::uint64_t>(dt.rebuilds, 1)),
                     ms(dem_rest));
    s += fmt::format("  mapping {:.2f} ms ({:.1f} %)\n", ms(tm.mapping), pct(tm.mapping));
    s += fmt::format("  fluid {:.2f} ms ({:.1f} %): assembly {:.2f}, predictor {:.2f}, pressure {:.2f} ({:.2f} "
                     "iterations per step), fluxes and corrections {:.2f}; {:.3f} sub-steps per coupling step\n",
                     ms(tm.fluid), pct(tm.fluid), ms(tm.fluid_assembly), ms(tm.fluid_predictor), ms(tm.fluid_pressure),
                     static_cast<double>(tm.pressure_iterations) / n, ms(fluid_rest),
                     static_cast<double>(tm.fluid_substeps) / n);
    s += fmt::format("  fluid forces {:.2f} ms ({:.1f} %)\n", ms(tm.forces), pct(tm.forces));
    s += fmt::format("  analysers {:.2f} ms ({:.1f} %), health check {:.2f} ms ({:.1f} %), output and checkpoints "
                     "{:.2f} ms ({:.1f} %)\n",
                     ms(extra.analysers), pct(extra.analysers), ms(extra.health), pct(extra.health), ms(extra.output),
                     pct(extra.output));
    return s;
}

}  // namespace grainflow::programs
