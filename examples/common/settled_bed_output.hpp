#pragma once
// What settle_bed and settle_bed_mpi share: their settling options and the bed spec from them,
// and what they write of a settled bed (its height and holdup by the study's rule, its summary).
#include "common/bed_options.hpp"
#include <grainflow/analysis/bed_height.hpp>
#include <grainflow/app/case_file.hpp>
#include <grainflow/app/options.hpp>
#include <grainflow/dem/packing.hpp>
#include <grainflow/io/summary_json.hpp>
#include <vector>

namespace grainflow::programs {

/// --case, the bed's options, --dt and --max-time (each program adds its --threads and --out).
inline void add_settling_options(app::Options& opt) {
    app::add_case_option(opt);
    add_bed_options(opt);
    opt.add_double("dt", 5e-6, "DEM time step [s]", {.min = 0.0, .min_open = true, .max = 1e-3});
    opt.add_double("max-time", 5.0, "give up when not settled after this simulated time [s]",
                   {.min = 0.0, .min_open = true});
}

/// The bed to build and how to settle it, from those options and --threads.
inline dem::LayeredBedSpec settling_spec(const app::Options& opt) {
    dem::LayeredBedSpec spec = bed_spec_from(opt);
    spec.time_step = opt.real("dt");
    spec.threads = static_cast<int>(opt.integer("threads"));
    spec.max_settle_time = opt.real("max-time");
    return spec;
}

/// The study's rule: where the cross-section-averaged solids fraction falls through 0.05, here
/// from the particles' exact volume in 1 mm slabs; the holdup is the solids volume over the
/// column volume below it (the study's 0.093 m and 0.626).
struct ThresholdRuleBed {
    double height = 0.0, holdup = 0.0;
};
inline ThresholdRuleBed threshold_rule_bed(const particles::ParticleSet& bed, const geometry::Column& column) {
    std::vector<double> alpha, z;
    ThresholdRuleBed r;
    r.height = analysis::bed_height_of_particles(bed, column, 1e-3, 0.05, alpha, z);
    r.holdup = r.height > 0.0 ? bed.total_volume() / (column.cross_section_area() * r.height) : 0.0;
    return r;
}

/// The settled bed's summary.json entries.
inline io::SummaryJson settled_bed_summary(const dem::BedReport& report, const ThresholdRuleBed& rule,
                                           const app::Options& opt, double wall_seconds) {
    io::SummaryJson summary;
    summary.set("particles", report.particles);
    summary.set("bed_height_m", report.bed_height);
    summary.set("solid_fraction", report.solid_fraction);
    summary.set("insertion", opt.text("insertion"));
    summary.set("bed_height_threshold_rule_m", rule.height);
    summary.set("holdup_threshold_rule", rule.holdup);
    summary.set("settle_time_s", report.settle_time);
    summary.set("dem_steps", report.steps);
    summary.set("kinetic_energy_per_particle_j", report.kinetic_energy_per_particle);
    summary.set("wall_seconds", wall_seconds);
    return summary;
}

}  // namespace grainflow::programs
