#pragma once
// The analysers of a water_bed or air_bed run, listed once (RunAnalysers::each) for their
// sampling, their checkpoint state, their CSVs and their summary keys.
#include "run_spec.hpp"
#include <grainflow/analysis/coordination.hpp>
#include <grainflow/analysis/fluid_fluctuation.hpp>
#include <grainflow/analysis/force_balance.hpp>
#include <grainflow/analysis/force_pdf.hpp>
#include <grainflow/analysis/lacey.hpp>
#include <grainflow/analysis/mid_plane.hpp>
#include <grainflow/analysis/msd.hpp>
#include <grainflow/analysis/profiles.hpp>
#include <grainflow/analysis/species_layers.hpp>
#include <grainflow/analysis/time_average.hpp>
#include <grainflow/analysis/time_average_output.hpp>
#include <grainflow/core/state.hpp>
#include <grainflow/fluid/grid.hpp>
#include <grainflow/io/summary_json.hpp>
#include <fmt/core.h>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace grainflow::programs {

/// Text of a cell size for file and key names: 0.0075 -> "7p5mm".
inline std::string cell_tag(double cell) {
    std::string t = fmt::format("{:g}", cell * 1e3);
    std::replace(t.begin(), t.end(), '.', 'p');
    return t + "mm";
}

/// "t2p2s" for 2.2 s: an instant in a file or checkpoint name.
inline std::string time_tag(double t) {
    std::string s = fmt::format("t{:g}s", t);
    std::replace(s.begin(), s.end(), '.', 'p');
    return s;
}

/// Mean of finite values; NaN when none.
inline double finite_mean(const std::vector<double>& v) {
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
inline void set_or_undefined(io::SummaryJson& summary, std::string_view key, double v) {
    summary.set(key, std::isfinite(v) ? v : -1.0);
}

/// Two ids per species: the particles at the first and third quartile of the species' heights.
inline std::vector<std::uint64_t> default_trajectory_ids(const particles::ParticleSet& p) {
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

/// Which species is which in a binary bed: those of the smallest and of the largest particle.
struct SpeciesRoles {
    std::uint32_t small = 0, large = 0;
};

inline SpeciesRoles species_roles(const particles::ParticleSet& bed) {
    SpeciesRoles r;
    if (!bed.empty()) {
        const auto [lo, hi] = std::minmax_element(bed.radius.begin(), bed.radius.end());
        r.small = bed.species[static_cast<std::size_t>(lo - bed.radius.begin())];
        r.large = bed.species[static_cast<std::size_t>(hi - bed.radius.begin())];
    }
    return r;
}

/// Every analyser of a run, sampled together every `AnalysisSpec::every` seconds.
struct RunAnalysers {
    /// What the analysers are built from, beside the options.
    struct Setup {
        const RunSpec& spec;
        const ProgramState& program;  ///< the averaging window, the followed ids, the mid-plane instants
        const fluid::Grid& grid;
        Vec3 gravity;
        SpeciesRoles species;
        double min_radius = 0.0;  ///< of the bed: the slabs of the species layers are this thick
        /// False in a run continued from a checkpoint written before the species-layer analyser
        /// existed (it has no history to continue): the analyser is then off. The same for the
        /// time-averaged fields.
        bool species_layers = true;
        bool time_average = true;
    };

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
    std::optional<analysis::SpeciesLayers> species_layers;
    std::optional<analysis::TimeAveragedFields> time_average;
    std::vector<analysis::ContactForcePdf> contact_pdf_at;  ///< one per --pdf-times instant
    std::vector<analysis::DragForcePdf> drag_pdf_at;
    std::vector<double> coordination_times;
    double wall_seconds = 0.0;
    SpeciesRoles roles;
    double average_from = 0.0, lacey_from = 0.0, umf = 0.0;
    analysis::LaceyMixingIndex::Composition lacey_composition = analysis::LaceyMixingIndex::Composition::number;

    RunAnalysers() = default;  ///< none (--no-analyse)
    explicit RunAnalysers(const Setup& s)
        : roles(s.species), average_from(s.program.average_from), umf(s.spec.umf),
          lacey_composition(s.spec.analysis.lacey_composition) {
        const auto& as = s.spec.analysis;
        const auto& column = s.spec.column;
        lacey_from = as.lacey_from >= 0.0 ? as.lacey_from : average_from;
        for (double c : as.lacey_cells) {
            lacey.emplace_back(column, analysis::LaceyMixingIndex::Params{c, as.lacey_min_particles, roles.large,
                                                                          as.lacey_composition});
            if (std::abs(c - 0.0075) < 1e-9) lacey_headline = lacey.size() - 1;
        }
        trajectories.emplace(s.program.trajectory_ids);
        const double r_max = column.is_cylinder() ? column.radius() : 0.5 * std::min(column.width_x(), column.width_y());
        auto from = [&](double t) { return t >= 0.0 ? t : average_from; };
        radial.emplace(analysis::RadialProfile::Params{.r_max = r_max, .bins = 10, .t_start = from(as.radial_from)});
        const auto zbins = static_cast<std::size_t>(std::clamp(std::lround(column.height() / (2.0 * s.spec.d_large)), 10L, 200L));
        axial.emplace(analysis::AxialProfile::Params{.z_min = 0.0, .z_max = column.height(), .bins = zbins,
                                                     .t_start = from(as.axial_from)});
        const Vec3 g = s.gravity;
        contact_pdf.emplace(analysis::ContactForcePdf::Params{.bins = as.pdf_bins, .t_start = average_from, .gravity = g});
        drag_pdf.emplace(analysis::DragForcePdf::Params{.bins = as.pdf_bins, .t_start = average_from, .gravity = g});
        fluctuation.emplace(s.grid, analysis::FluidVelocityFluctuation::Params{.t_start = average_from, .interval = as.every});
        mid_plane.emplace(s.grid, analysis::MidPlane::Params{s.program.mid_plane_times, {}});
        force_balance.emplace(analysis::VerticalForceBalance::Params{.area = column.cross_section_area(),
                                                                     .fluid_density = s.spec.medium.density,
                                                                     .gravity_z = g.z(),
                                                                     .t_start = average_from});
        // Where each species sits: slabs of half the smallest diameter, as the bed height.
        if (s.species_layers)
            species_layers.emplace(column, analysis::SpeciesLayers::Params{.species = std::max(roles.small, roles.large) + 1,
                                                                           .lower_species = roles.large,
                                                                           .upper_species = roles.small,
                                                                           .slab = s.min_radius,
                                                                           .threshold = as.bed_threshold,
                                                                           .t_start = average_from});
        // The time-averaged fields over the window, sampled with the other analysers.
        if (s.time_average)
            time_average.emplace(s.grid, analysis::TimeAveragedFields::Params{.t_start = average_from, .interval = as.every});
        // An instant's PDF is one sample: the window [t, t] (t on the sampling grid, checked with the options).
        for (double t : as.pdf_times) {
            contact_pdf_at.emplace_back(analysis::ContactForcePdf::Params{.bins = as.pdf_bins, .t_start = t, .t_end = t, .gravity = g});
            drag_pdf_at.emplace_back(analysis::DragForcePdf::Params{.bins = as.pdf_bins, .t_start = t, .t_end = t, .gravity = g});
        }
    }

    /// Calls f(name, csv, analyser) for every analyser in use, in the order they are sampled:
    /// `name` is its group in the checkpoint, `csv` its file in the run's folder (without .csv).
    /// The one list of the analysers: their state, their sampling, their CSVs and their summary
    /// keys all go through it.
    template <class F>
    void for_each_analyser(F&& f) {
        each(*this, f);
    }
    template <class F>
    void for_each_analyser(F&& f) const {
        each(*this, f);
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
            } else if constexpr (std::is_same_v<A, analysis::TimeAveragedFields>) {
                a.sample(t, model.fluid(), model.mapping().particle_velocity());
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
    /// The fields on the grid (time_average.h5/.xdmf), larger than the CSVs: written at
    /// checkpoints and at the end, not with every snapshot.
    void write_fields(const std::filesystem::path& dir) const {
        if (time_average) analysis::write_time_average(*time_average, dir / "time_average");
    }
    /// The CSV files write() writes, for the program's closing line.
    std::vector<std::string> csv_files() const {
        std::vector<std::string> files;
        for_each_analyser([&](const std::string&, const std::string& csv, const auto&) { files.push_back(csv + ".csv"); });
        return files;
    }

    /// Every analyser's means over its window, as summary keys (docs/guide.md lists them).
    void summarize(io::SummaryJson& summary) const {
        summary.set("lacey_from_s", lacey_from);
        summary.set("lacey_composition", std::string(analysis::LaceyMixingIndex::composition_name(lacey_composition)));
        std::size_t lacey_k = 0;
        for_each_analyser([&](const std::string&, const std::string& csv, const auto& a) {
            using A = std::remove_cvref_t<decltype(a)>;
            if constexpr (std::is_same_v<A, analysis::LaceyMixingIndex>) summarize_lacey(summary, a, lacey_k++ == lacey_headline);
            else if constexpr (std::is_same_v<A, analysis::MeanSquareDisplacement>) {
                set_or_undefined(summary, "msd_small_final", a.final_msd(roles.small));
                set_or_undefined(summary, "msd_large_final", a.final_msd(roles.large));
            } else if constexpr (std::is_same_v<A, analysis::CoordinationNumber>) summarize_coordination(summary, a);
            else if constexpr (std::is_same_v<A, analysis::RadialProfile>) summary.set("radial_profile_from_s", a.params().t_start);
            else if constexpr (std::is_same_v<A, analysis::AxialProfile>) summary.set("axial_profile_from_s", a.params().t_start);
            else if constexpr (std::is_same_v<A, analysis::ContactForcePdf> || std::is_same_v<A, analysis::DragForcePdf>) {
                // contact_force_pdf -> contact_force, contact_force_pdf_t2s -> contact_force_t2s.
                std::string stem = csv;
                stem.erase(stem.find("_pdf"), 4);
                summarize_pdf(summary, a, stem);
            } else if constexpr (std::is_same_v<A, analysis::FluidVelocityFluctuation>) {
                const double uf = a.value();
                set_or_undefined(summary, "fluid_velocity_fluctuation", uf);
                set_or_undefined(summary, "fluid_velocity_fluctuation_over_umf", uf / umf);
                summary.set("fluid_velocity_fluctuation_instants", a.instants());
            } else if constexpr (std::is_same_v<A, analysis::MidPlane>) summary.set("mid_plane_snapshots", a.snapshots());
            else if constexpr (std::is_same_v<A, analysis::VerticalForceBalance>) summarize_force_balance(summary, a);
            else if constexpr (std::is_same_v<A, analysis::SpeciesLayers>) summarize_species_layers(summary, a);
            else if constexpr (std::is_same_v<A, analysis::TimeAveragedFields>) {
                summary.set("time_average_from_s", a.params().t_start);
                summary.set("time_average_instants", a.instants());
            }
        });
    }

private:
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
        optional("time_average", self.time_average);  // its CSV is the axial profile; the fields: write_fields
        for (auto& a : self.contact_pdf_at) {
            const std::string tag = "contact_force_pdf_" + time_tag(a.params().t_start);
            f(tag, tag, a);
        }
        for (auto& a : self.drag_pdf_at) {
            const std::string tag = "drag_force_pdf_" + time_tag(a.params().t_start);
            f(tag, tag, a);
        }
    }

    void summarize_lacey(io::SummaryJson& summary, const analysis::LaceyMixingIndex& l, bool headline) const {
        const std::string tag = cell_tag(l.params().cell);
        const auto& r = l.results();
        const auto window_mean = [&](auto&& get) {
            std::vector<double> v;
            for (const auto& x : r)
                if (x.time >= lacey_from - 1e-12) v.push_back(get(x));
            return finite_mean(v);
        };
        const double m = l.mean_index(lacey_from - 1e-12);
        if (headline) set_or_undefined(summary, "lacey_mean", m);
        set_or_undefined(summary, "lacey_mean_" + tag, m);
        set_or_undefined(summary, "lacey_final_" + tag, r.back().index);
        set_or_undefined(summary, "lacey_valid_cells_" + tag,
                         window_mean([](const auto& x) { return static_cast<double>(x.valid_cells); }));
        set_or_undefined(summary, "lacey_mean_occupancy_" + tag, window_mean([](const auto& x) { return x.mean_occupancy; }));
        set_or_undefined(summary, "lacey_rejected_share_" + tag, window_mean([](const auto& x) { return x.rejected_share; }));
    }

    // Coordination means over the window, per species and over all particles.
    void summarize_coordination(io::SummaryJson& summary, const analysis::CoordinationNumber& c) const {
        const auto& cs = c.samples();
        auto window_mean = [&](std::uint32_t s) {
            std::vector<double> v;
            for (std::size_t k = 0; k < cs.size(); ++k)
                if (cs[k].time >= average_from - 1e-12 && (s == analysis::CoordinationNumber::all || s + 1 < cs[k].counts.size()))
                    v.push_back(c.mean(k, s));
            return finite_mean(v);
        };
        set_or_undefined(summary, "coordination_mean_small", window_mean(roles.small));
        set_or_undefined(summary, "coordination_mean_large", window_mean(roles.large));
        set_or_undefined(summary, "coordination_mean_all", window_mean(analysis::CoordinationNumber::all));
        set_or_undefined(summary, "coordination_initial_mean_all", c.mean(0));
    }

    template <class Pdf>
    void summarize_pdf(io::SummaryJson& summary, const Pdf& pdf, std::string_view stem) const {
        const bool ok = pdf.samples() > 0 && pdf.f_max() > 0.0;
        set_or_undefined(summary, fmt::format("{}_mean_small_n", stem), ok ? pdf.mean(roles.small) : NAN);
        set_or_undefined(summary, fmt::format("{}_mean_large_n", stem), ok ? pdf.mean(roles.large) : NAN);
        set_or_undefined(summary, fmt::format("{}_mean_all_n", stem), ok ? pdf.mean() : NAN);
        summary.set(fmt::format("{}_overflow_share", stem), ok ? pdf.overflow_share() : 0.0);
    }

    // Where the weight goes (analysis/force_balance.hpp), per unit cross-section, over the window.
    static void summarize_force_balance(io::SummaryJson& summary, const analysis::VerticalForceBalance& b) {
        const auto fb = b.means();
        set_or_undefined(summary, "force_balance_weight_net_pa", fb.weight_net);
        set_or_undefined(summary, "force_balance_fluid_net_pa", fb.fluid_net);
        set_or_undefined(summary, "force_balance_drag_pa", fb.drag);
        set_or_undefined(summary, "force_balance_floor_pa", fb.floor);
        set_or_undefined(summary, "force_balance_lid_pa", fb.lid);
        set_or_undefined(summary, "force_balance_side_wall_pa", fb.side);
        set_or_undefined(summary, "force_balance_momentum_rate_pa", fb.momentum_rate);
        set_or_undefined(summary, "force_balance_residual_pa", fb.residual);
    }

    // The layers over the window; a layer's height is its top minus its bottom.
    void summarize_species_layers(io::SummaryJson& summary, const analysis::SpeciesLayers& layers) const {
        const auto m = layers.mean();
        set_or_undefined(summary, "species_layers_total_height_mean_m", m.total_height);
        for (std::size_t s = 0; s < m.top.size(); ++s) {
            set_or_undefined(summary, fmt::format("species_layers_bottom_mean_m_{}", s), m.bottom[s]);
            set_or_undefined(summary, fmt::format("species_layers_top_mean_m_{}", s), m.top[s]);
        }
        set_or_undefined(summary, "large_layer_height_m", m.top[roles.large] - m.bottom[roles.large]);
        set_or_undefined(summary, "small_layer_height_m", m.top[roles.small] - m.bottom[roles.small]);
        set_or_undefined(summary, "mixed_zone_height_m", m.mixed_zone);
    }
};

}  // namespace grainflow::programs
