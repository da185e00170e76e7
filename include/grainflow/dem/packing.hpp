#pragma once
#include <grainflow/core/error.hpp>
#include <grainflow/core/random.hpp>
#include <grainflow/dem/dem_solver.hpp>
#include <grainflow/geometry/column.hpp>
#include <grainflow/particles/insertion.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <map>

namespace grainflow::dem {

/// One species of a bed: its diameter and the mass of it in the bed.
struct SpeciesAmount {
    double diameter = 3.0e-3;
    double mass = 1.0;
};

/// How the particles enter the column before they settle.
enum class BedInsertion {
    /// Poured, as a DEM user builds a bed: each species in turn (large first) at random,
    /// non-overlapping positions in a slab above the bed so far, falls under gravity and settles
    /// before the next is poured.
    pour,
    /// Both species at once on jittered cubic lattices (large below small), then settled: quick,
    /// but a looser packing than a pour gives.
    lattice,
};

/// How to build and settle a layered binary bed. Defaults: the reference study's bed.
struct LayeredBedSpec {
    SpeciesAmount small{3.0e-3, 1.0};
    SpeciesAmount large{4.0e-3, 1.0};
    particles::Material material{};
    std::uint64_t seed = 42;
    double time_step = 5.0e-6;
    int threads = 0;
    /// Settled when the mean kinetic energy per particle (translation + rotation) is below this.
    double kinetic_energy_threshold = 1.0e-10;
    double max_settle_time = 5.0;  ///< error if not settled by then
    double check_interval = 0.01;  ///< simulated seconds between kinetic-energy checks
    BedInsertion insertion = BedInsertion::pour;
    double pour_fill_fraction = 0.25;  ///< solids fraction of each pour's insertion slab
};

/// Bed height and solid fraction of a packing. The bed height is the mean over the column's
/// cross-section of the local surface height: the cross-section is divided into square columns
/// two large diameters wide and in each the highest particle top (z + r) is taken. The solid
/// fraction is the particles' volume over the column volume below that height.
struct BedReport {
    std::size_t particles = 0;
    double bed_height = 0.0;
    double solid_fraction = 0.0;
    double settle_time = 0.0;
    std::uint64_t steps = 0;
    double wall_seconds = 0.0;
    double kinetic_energy_per_particle = 0.0;
};

inline double bed_surface_height(const particles::ParticleSet& p, const geometry::Column& column) {
    const double w = 4.0 * p.max_radius();
    const geometry::Box3 box = column.bounding_box();
    const int nx = std::max(1, static_cast<int>(box.extent().x() / w));
    const int ny = std::max(1, static_cast<int>(box.extent().y() / w));
    std::vector<double> top(static_cast<std::size_t>(nx) * ny, -1.0);
    for (std::size_t i = 0; i < p.size(); ++i) {
        const int ix = std::clamp(static_cast<int>((p.position[i].x() - box.lo.x()) / box.extent().x() * nx), 0, nx - 1);
        const int iy = std::clamp(static_cast<int>((p.position[i].y() - box.lo.y()) / box.extent().y() * ny), 0, ny - 1);
        auto& t = top[static_cast<std::size_t>(iy) * nx + ix];
        t = std::max(t, p.position[i].z() + p.radius[i]);
    }
    double sum = 0.0;
    int used = 0;
    for (int iy = 0; iy < ny; ++iy)
        for (int ix = 0; ix < nx; ++ix) {
            const double x = box.lo.x() + (ix + 0.5) * box.extent().x() / nx;
            const double y = box.lo.y() + (iy + 0.5) * box.extent().y() / ny;
            const double t = top[static_cast<std::size_t>(iy) * nx + ix];
            // Only surface columns whose centre is well inside the wall count (the wall disturbs the top).
            if (t > 0.0 && column.contains_xy(x, y, 0.5 * w)) {
                sum += t;
                ++used;
            }
        }
    return used ? sum / used : 0.0;
}

inline BedReport bed_report(const particles::ParticleSet& p, const geometry::Column& column) {
    BedReport r;
    r.particles = p.size();
    r.bed_height = bed_surface_height(p, column);
    r.solid_fraction = r.bed_height > 0 ? p.total_volume() / (column.cross_section_area() * r.bed_height) : 0.0;
    r.kinetic_energy_per_particle = p.empty() ? 0.0 : p.kinetic_energy() / static_cast<double>(p.size());
    return r;
}

/// What settle() asks of a DEM: the highest particle centre, the mean kinetic energy per
/// particle, and the report of the bed as it stands. These serve a DemSolver; the DEM over MPI
/// ranks has its own (parallel/distributed_packing.hpp), found by argument-dependent lookup.
template <class Solver>
double highest_centre(const Solver& dem) {
    const auto& p = dem.particles();
    double top = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i) top = std::max(top, p.position[i].z());
    return top;
}
template <class Solver>
double kinetic_energy_per_particle(const Solver& dem) {
    return dem.particles().kinetic_energy() / static_cast<double>(dem.particles().size());
}
template <class Solver>
BedReport report_of_bed(const Solver& dem) {
    return bed_report(dem.particles(), dem.column());
}

/// Settles a DEM system under gravity until the mean kinetic energy per particle falls below the
/// threshold, checked every `check_interval` after the free-fall time of the highest particle.
/// `progress(time, ke_per_particle)` is called at each check.
template <class Solver>
BedReport settle(Solver& dem, double ke_threshold, double max_time, double check_interval,
                 const std::function<void(double, double)>& progress = {}) {
    auto t0 = std::chrono::steady_clock::now();
    const double top = highest_centre(dem);
    const double g = std::max(1e-12, dem.settings().gravity.norm());
    const double fall_time = std::sqrt(2.0 * top / g);
    const auto steps_per_check = std::max<std::uint64_t>(1, std::llround(check_interval / dem.time_step()));
    const double start = dem.time();
    double ke = INFINITY;
    while (true) {
        dem.run(steps_per_check);
        ke = kinetic_energy_per_particle(dem);
        if (progress) progress(dem.time(), ke);
        if (dem.time() - start > fall_time && ke < ke_threshold) break;
        if (dem.time() - start > max_time)
            throw run_error(fmt::format("the bed did not settle within {} s: kinetic energy per particle is {:.3g} J, "
                                        "above the threshold {:.3g} J; raise the time limit or the threshold",
                                        max_time, ke, ke_threshold));
    }
    BedReport r = report_of_bed(dem);
    r.settle_time = dem.time() - start;
    r.steps = dem.step_count();
    r.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    r.kinetic_energy_per_particle = ke;
    return r;
}

/// Inserts the binary bed, large particles (species 1) in the lower region and small ones
/// (species 0) above, with counts computed from the masses, without overlap; deterministic for
/// a given seed.
inline particles::ParticleSet insert_layered_binary_bed(const geometry::Column& column, const LayeredBedSpec& spec) {
    spec.material.validate("bed material");
    const double rho = spec.material.density;
    const std::size_t n_large = particles::particle_count_for_mass(spec.large.mass, spec.large.diameter, rho);
    const std::size_t n_small = particles::particle_count_for_mass(spec.small.mass, spec.small.diameter, rho);
    particles::ParticleSet p;
    p.reserve(n_large + n_small);
    Random rng(spec.seed);
    const double z = particles::insert_lattice_layers(p, column, n_large, 0.5 * spec.large.diameter, rho, 1, 0.0, rng);
    particles::insert_lattice_layers(p, column, n_small, 0.5 * spec.small.diameter, rho, 0, z, rng);
    return p;
}

/// Builds the layered binary bed of the reference study (or any such bed) and settles it with
/// `settle_stage(particles, time_before)`, which settles the particles it is given (a DEM of
/// them started at simulated time 0; `time_before` is the settling time of the stages before, for
/// a progress display) and returns them with the stage's report. Species 0 are the small
/// particles, species 1 the large ones. With `BedInsertion::pour` the large particles are poured
/// and settled first, then the small ones onto them (two stages); the report's settle time, steps
/// and wall time are those of both. The returned particles are at rest.
template <class SettleStage>
std::pair<particles::ParticleSet, BedReport> layered_binary_bed_with(const geometry::Column& column,
                                                                     const LayeredBedSpec& spec,
                                                                     SettleStage&& settle_stage) {
    // Settles p and adds the time, steps and wall time to those of the stages before (in r).
    auto settled = [&](particles::ParticleSet p, BedReport& r) {
        const BedReport before = r;
        auto [out, stage] = settle_stage(std::move(p), before.settle_time);
        r = stage;
        r.settle_time += before.settle_time;
        r.steps += before.steps;
        r.wall_seconds += before.wall_seconds;
        for (auto& v : out.velocity) v.setZero();
        for (auto& w : out.angular_velocity) w.setZero();
        return std::move(out);
    };
    BedReport r;
    if (spec.insertion == BedInsertion::lattice) {
        auto out = settled(insert_layered_binary_bed(column, spec), r);
        return {std::move(out), r};
    }
    spec.material.validate("bed material");
    const double rho = spec.material.density;
    const std::size_t n_large = particles::particle_count_for_mass(spec.large.mass, spec.large.diameter, rho);
    const std::size_t n_small = particles::particle_count_for_mass(spec.small.mass, spec.small.diameter, rho);
    Random rng(spec.seed);
    particles::ParticleSet p;
    p.reserve(n_large + n_small);
    particles::insert_random_slab(p, column, n_large, 0.5 * spec.large.diameter, rho, 1, 0.0, rng,
                                  spec.pour_fill_fraction);
    if (n_large > 0) {
        p = settled(std::move(p), r);
        // Back in insertion (id) order: the solver sorts spatially, and the small ones' ids follow
        // the last particle's.
        std::vector<std::uint32_t> by_id(p.size());
        for (std::uint32_t i = 0; i < by_id.size(); ++i) by_id[i] = i;
        std::sort(by_id.begin(), by_id.end(), [&](std::uint32_t a, std::uint32_t b) { return p.id[a] < p.id[b]; });
        p.permute(by_id);
    }
    double top = 0.0;  // the small ones are poured from just above the settled large ones
    for (std::size_t i = 0; i < p.size(); ++i) top = std::max(top, p.position[i].z() + p.radius[i]);
    particles::insert_random_slab(p, column, n_small, 0.5 * spec.small.diameter, rho, 0, top, rng,
                                  spec.pour_fill_fraction);
    if (n_small > 0) p = settled(std::move(p), r);
    return {std::move(p), r};
}

/// The DEM settings of a bed's settling: the spec's step and threads.
inline DemSettings settling_settings(const LayeredBedSpec& spec) {
    DemSettings s;
    s.time_step = spec.time_step;
    s.execution.threads = spec.threads;
    return s;
}

/// layered_binary_bed_with a DemSolver settling each stage on this process.
template <ContactLaw Law = HertzMindlin, RollingResistance Rolling = rolling::ConstantTorque>
std::pair<particles::ParticleSet, BedReport> layered_binary_bed(
    const geometry::Column& column, const LayeredBedSpec& spec,
    const std::function<void(double, double)>& progress = {}) {
    const SpeciesTable<Law, Rolling> species({spec.material, spec.material}, spec.material);
    const DemSettings s = settling_settings(spec);
    return layered_binary_bed_with(column, spec, [&](particles::ParticleSet p, double time_before) {
        DemSolver<Law, Rolling> dem(std::move(p), species, column, s);
        BedReport r = settle(dem, spec.kinetic_energy_threshold, spec.max_settle_time, spec.check_interval,
                             [&](double t, double ke) {
                                 if (progress) progress(time_before + t, ke);
                             });
        return std::pair<particles::ParticleSet, BedReport>{dem.particles(), r};
    });
}

}  // namespace grainflow::dem
