// first_bed: a first coupled CFD-DEM program. A small binary bed of glass beads (3 mm above
// 4 mm) is settled by the DEM, then fluidized by water at three times its minimum fluidization
// velocity; the bed's pressure drop, averaged over the second half of the run, is printed
// against its buoyant weight per area, which it carries once fluidized.
//
//   first_bed [end time in s, default 0.2] [Us / Umf, default 3]
#include <grainflow/grainflow.hpp>
#include <grainflow/coupling/cfd_dem.hpp>
#include <grainflow/coupling/run.hpp>
#include <fmt/core.h>
#include <cmath>
#include <cstdlib>
#include <exception>

using namespace grainflow;

// The model, composed at compile time from its policies: the fluid solver, the contact law,
// rolling resistance, the drag closure and the void-fraction scheme (the reference study's).
using Model = coupling::CfdDem<fluid::VansPiso<>, dem::HertzMindlin, dem::rolling::ConstantTorque,
                               coupling::drag::DiFelice, coupling::void_fraction::Divided>;

// Pressure drop across the bed (Pa): at the inlet, extrapolated linearly from the two lowest
// cell layers (the gradient is uniform in the bed), minus at 0.15 m, well above the bed.
double pressure_drop(const Model& m) {
    const auto& f = m.fluid();
    const double dz = f.grid().dz();
    return 1.5 * f.mean_pressure_at(0.5 * dz) - 0.5 * f.mean_pressure_at(1.5 * dz) - f.mean_pressure_at(0.15);
}

int main(int argc, char** argv) try {
    const double end_time = argc > 1 ? std::atof(argv[1]) : 0.2;  // s
    const double us_over_umf = argc > 2 ? std::atof(argv[2]) : 3.0;
    if (!(end_time > 0.0 && end_time <= 100.0)) throw error("give the end time in s, in (0, 100]");
    if (!(us_over_umf > 0.0 && us_over_umf <= 20.0)) throw error("give Us / Umf in (0, 20]");
    const auto column = geometry::Column::cylinder(0.05, 0.2);  // diameter, height (m)
    const media::Fluid water = media::water();
    const particles::Material glass;  // the study's beads: 2230 kg/m3, E 5 MPa, e 0.6, mu 0.4

    // 20 g of each size, the large beads below, inserted on lattices and settled under gravity.
    dem::LayeredBedSpec beads{.small = {3e-3, 0.02}, .large = {4e-3, 0.02}, .material = glass};
    beads.insertion = dem::BedInsertion::lattice;
    auto [bed, settled] = dem::layered_binary_bed(column, beads);
    fmt::print("first_bed: {} beads settled in {:.2f} s, bed {:.4f} m high\n", settled.particles,
               settled.settle_time, settled.bed_height);

    const dem::SpeciesTable<> species({glass, glass}, glass);  // species 0 small, 1 large; walls
    dem::DemSolver<dem::HertzMindlin, dem::rolling::ConstantTorque> dem(std::move(bed), species, column,
                                                                       {.time_step = 5e-6});
    const double umf = correlations::wen_yu_umf(water, 3e-3, glass.density);  // of the small beads
    Model model(std::move(dem), fluid::make_vans_piso(fluid::Grid(column, {13, 13, 47}), water), water,
                {.superficial_velocity = us_over_umf * umf, .coupling_interval = 40});

    // Observers: the health checks after every coupling step, the pressure drop averaged over
    // the second half, and a progress line every 10 s of wall time.
    coupling::HealthObserver health;
    double dp_sum = 0.0;
    std::uint64_t dp_samples = 0;
    auto average = coupling::every(1, [&](const Model& m, const coupling::RunPoint& at) {
        if (at.time < 0.5 * end_time) return;
        dp_sum += pressure_drop(m);
        ++dp_samples;
    });
    coupling::ProgressReport progress(10.0, [](const Model& m) { return fmt::format("dP {:.1f} Pa", pressure_drop(m)); });
    coupling::run_to(model, end_time, health, average, progress);

    const double dp = dp_sum / static_cast<double>(dp_samples);
    const double weight = correlations::bed_weight_per_area(water, model.particles(), column);
    fmt::print("Us {:.4f} m/s = {:g} Umf: pressure drop {:.1f} Pa, buoyant weight {:.1f} Pa ({:.3f} of it)\n",
               us_over_umf * umf, us_over_umf, dp, weight, dp / weight);
    return 0;
} catch (const std::exception& e) {
    fmt::print(stderr, "first_bed: error: {}\n", e.what());
    return 2;
}
