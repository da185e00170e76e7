// A small binary bed fluidized by water well above Umf: the time-averaged pressure drop carries
// the bed's buoyant weight, and no particle or mass is lost.
#include <catch2/catch.hpp>
#include "coupling_test_util.hpp"
#include <grainflow/correlations/fluidization.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>

using namespace grainflow;
using cpl_test::Model;

namespace {

template <class Drag>
void check_fluidized(const char* name) {
    const auto col = geometry::Column::box(0.03, 0.03, 0.12);
    particles::ParticleSet p = cpl_test::settled_box_bed();
    const std::size_t n0 = p.size();
    const double mass0 = p.total_mass();
    const media::Fluid water = media::water();
    const double weight = correlations::bed_weight_per_area(water, p, col);
    // 3 Umf of the small beads (Wen-Yu) = 2.4 Umf of the large ones: both species fluidized.
    const double us = 3.0 * correlations::wen_yu_umf(water, 3e-3, 2230.0);
    auto species = cpl_test::one_species(p);
    dem::DemSettings ds;
    ds.time_step = 2e-5;  // 0.16 of the Rayleigh limit; the Hertz contact time is 23 steps
    ds.execution.threads = 1;
    dem::DemSolver<> dem(std::move(p), species, col, ds);
    // dt_CFD = 2e-4 s as the reference study; 5 mm cells (1.25-1.7 diameters, as its medium grid).
    const fluid::PisoSettings piso{.execution = ds.execution};
    Model<Drag> model(std::move(dem), fluid::make_vans_piso(fluid::Grid(col, {6, 6, 24}), water, piso), water, {us, 10});
    const auto& f = model.fluid();
    const double dz = f.grid().dz();
    double sum = 0.0, sum2 = 0.0, courant = 0.0, wall_sum = 0.0, fluid_sum = 0.0, dpart_sum = 0.0, dfluid_sum = 0.0, outlet_sum = 0.0;
    int n = 0;
    // The bed lifts and expands in about 0.2 s; the mean is taken over 0.3-0.8 s.
    while (model.time() < 0.8 - 1e-12) {
        model.step();
        courant = std::max(courant, f.last_stats().max_courant);
        if (model.time() < 0.3) continue;
        // Inlet pressure: the solver's first cell-centre layer lies dz/2 above the inlet, where it
        // imposes dp/dn = 0 on the inlet face; in the bed the profile is linear, and the
        // pressure at z = 0 is its linear extrapolation from the first two layers (the first
        // centre alone would miss dz/2 of the bed's gradient, 4 % here). Top: one cell above the
        // highest particle, where the freeboard holds only its wall friction.
        const double p0 = f.mean_pressure_at(0.5 * dz), p1 = f.mean_pressure_at(1.5 * dz);
        double top = 0.0;
        const auto& pp = model.particles();
        for (std::size_t i = 0; i < pp.size(); ++i) top = std::max(top, pp.position[i].z() + pp.radius[i]);
        const double dp = p0 + 0.5 * (p0 - p1) - f.mean_pressure_at(std::min(top + dz, col.height()));
        sum += dp;
        sum2 += dp * dp;
        // Walls: the net contact force on all particles (pair forces cancel) is what the walls
        // (the bottom, and friction at the sides) carry of the bed.
        double wall = 0.0, fluid_z = 0.0;
        const auto fluid_force = model.dem().external_forces();
        for (std::size_t i = 0; i < pp.size(); ++i) {
            wall += pp.force[i].z() - fluid_force[i].z() + pp.mass[i] * standard_gravity;
            fluid_z += fluid_force[i].z() - water.density * sphere_volume(pp.radius[i]) * standard_gravity;
        }
        wall_sum += wall / col.cross_section_area();
        dpart_sum += model.exchange().drag_on_particles.z() / col.cross_section_area();
        dfluid_sum += -model.exchange().drag_on_fluid.z() / col.cross_section_area();
        outlet_sum += p0 + 0.5 * (p0 - p1);
        fluid_sum += fluid_z / col.cross_section_area();
        ++n;
    }
    const double mean = sum / n, sd = std::sqrt(std::max(0.0, sum2 / n - mean * mean));
    const auto& pp = model.particles();
    std::printf("  walls carry %.2f Pa, fluid forces (drag + gradp) %.2f Pa, drag on particles %.2f Pa, -drag on fluid %.2f Pa, inlet-to-outlet %.2f Pa\n", wall_sum / n, fluid_sum / n, dpart_sum / n, dfluid_sum / n, outlet_sum / n);
    std::printf("fluidized bed, %s, Us = %.4f m/s: dP %.2f +- %.2f Pa vs bed weight %.2f Pa (%+.2f %%), %zu particles "
                "(%zu at start), mass change %.1e kg, max Courant %.3f\n",
                name, us, mean, sd, weight, 100.0 * (mean / weight - 1.0), pp.size(), n0, pp.total_mass() - mass0,
                courant);
    // The particles are carried: fluid forces plus the walls' share balance the weight (the
    // bed is steady on average), to 1 %.
    CHECK(fluid_sum / n + wall_sum / n == Approx(weight).epsilon(0.01));
    // The pressure drop: within 3 % of the weight. It falls short of the particle-side balance
    // above because the coupling is not conservative in the pressure-gradient force: each
    // particle samples grad p trilinearly at its centre, while the fluid's pressure field is set
    // by -af grad p in the cells. With trilinear sampling at the particle centres the particles
    // collected about 5 % more -V grad p than the fluid's pressure drop provides, and 1 % more
    // drag than the fluid gave up (dP -3.7 % of the weight with Di Felice); the default sampling
    // through the mapping's weights makes the two phases' momentum agree (-1.7 %).
    CHECK(mean == Approx(weight).epsilon(0.03));
    CHECK(pp.size() == n0);
    CHECK(pp.total_mass() == Approx(mass0).epsilon(1e-12));
    for (std::size_t i = 0; i < pp.size(); ++i) REQUIRE(col.contains(pp.position[i], 0.0));
    CHECK(courant < 0.5);
}

}  // namespace

TEST_CASE("fluidized bed in water at 3 Umf: the pressure drop carries the bed weight, Di Felice", "[coupling]") {
    check_fluidized<coupling::drag::DiFelice>("DiFelice");
}
TEST_CASE("fluidized bed in water at 3 Umf: the pressure drop carries the bed weight, Ergun/Wen-Yu") {
    check_fluidized<coupling::drag::ErgunWenYu>("ErgunWenYu");
}
