// A single particle released at rest in still fluid reaches the terminal velocity of its drag
// closure's force balance (correlations::terminal_velocity), through the whole coupled model:
// mapping, drag coefficient at the particle's af, one-way-held forces, buoyancy, the fluid's
// response to the particle's drag, and the DEM integration.
#include <catch2/catch.hpp>
#include "coupling_test_util.hpp"
#include <grainflow/correlations/terminal_velocity.hpp>
#include <cmath>
#include <cstdio>
#include <vector>

using namespace grainflow;
using cpl_test::Model;

namespace {

constexpr double d = 3e-3;        // 3 mm glass bead
constexpr double rho_p = 2230.0;  // kg/m^3
// Cells 10 diameters wide (30 mm), 3 x 3 across: the closure sees the fluid fraction of the
// particle's cell, af = 1 - V_p / V_cell = 1 - 5.2e-4, not 1. With Di Felice's af^(2-chi)
// (chi ~ 3.5 here) the drag is then 0.08 % higher than at af = 1 and the terminal speed 0.04 %
// lower; with Wen-Yu's af^-1.65 about the same. So af = 1 in the reference is honest to well
// inside the 2 % tolerance, and the test also prints the reference at the cell's af. Large
// cells also keep the fluid's own response small: the particle's drag, spread over a 30 mm
// cell, sets the fluid around it moving at well under 1 % of the particle's speed.
constexpr double cell = 0.03;

struct Fall {
    std::vector<double> t, speed, accel;  // speed > 0 downwards; accel of the speed over the interval
    double af_cell = 1.0;
    double mass = 0.0, volume = 0.0;
};

/// Drops one particle from near the top of a box column of 3 x 3 x nz cubic cells and records
/// its falling speed after every coupling step until t_end.
template <class Drag>
Fall drop(const media::Fluid& medium, int nz, double t_end, double dt_dem, int nc) {
    const double h = nz * cell;
    const auto column = geometry::Column::box(3 * cell, 3 * cell, h);
    particles::ParticleSet p;
    // Centre of the centre column of cells, half a cell below the top: symmetric, so the
    // particle falls straight down the axis and never meets a wall.
    p.add({0.0, 0.0, h - 0.5 * cell}, 0.5 * d, rho_p, 0);
    dem::DemSettings ds;
    ds.time_step = dt_dem;
    ds.execution.threads = 1;
    // One particle: a wide skin keeps the neighbour grid small and its rebuilds rare.
    ds.skin = 0.02;
    auto species = cpl_test::one_species(p);
    dem::DemSolver<> dem(std::move(p), species, column, ds);
    REQUIRE(dt_dem < 0.5 * dem.rayleigh_time_step());
    const fluid::PisoSettings piso{.execution = ds.execution};
    Model<Drag> model(std::move(dem), fluid::make_vans_piso(fluid::Grid(column, {3, 3, nz}), medium, piso), medium,
                      {0.0, nc});
    Fall f;
    f.af_cell = 1.0 - sphere_volume(0.5 * d) / (cell * cell * cell);
    f.mass = model.particles().mass[0];
    f.volume = sphere_volume(0.5 * d);
    const double dt = model.cfd_time_step();
    double v_prev = 0.0;
    while (model.time() < t_end - 1e-12) {
        model.step();
        const double v = -model.particles().velocity[0].z();
        f.t.push_back(model.time());
        f.speed.push_back(v);
        f.accel.push_back((v - v_prev) / dt);  // the fluid force is held over the interval
        v_prev = v;
        // The fluid never moves much: its Courant number stays far below the limit.
        REQUIRE(model.fluid().last_stats().max_courant < 0.5);
        REQUIRE(model.particles().position[0].z() > 2 * cell);  // still falling freely
    }
    return f;
}

/// Terminal speed from a falling trajectory that has not reached it: the drag the particle
/// actually felt, D = m (g - a) - rho_f V g (the kinematics minus Archimedes' buoyancy), is
/// fitted as a power law c s^n of the speed s over the late part of the fall (s > 0.5 of the
/// last speed; the exponent varies little there: Cd(Re) is nearly flat at Re ~ 10^3), and the
/// speed at which c s^n balances the buoyant weight is the asymptote. The fit sees only what the
/// coupled model did; the closure's formula does not enter.
double fitted_terminal_speed(const Fall& f, double rho_f) {
    const double g = standard_gravity;
    const double weight = (f.mass - rho_f * f.volume) * g;
    double sx = 0, sy = 0, sxx = 0, sxy = 0, n = 0;
    // accel[k] belongs to the interval that started at speed[k-1] (forces are computed from the
    // velocity at the start of each coupling interval and held).
    const double s_last = f.speed.back();
    for (std::size_t k = 1; k < f.speed.size(); ++k) {
        const double s = f.speed[k - 1];
        if (s < 0.5 * s_last) continue;
        const double drag = f.mass * (g - f.accel[k]) - rho_f * f.volume * g;
        const double x = std::log(s), y = std::log(drag);
        sx += x;
        sy += y;
        sxx += x * x;
        sxy += x * y;
        n += 1;
    }
    const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
    const double intercept = (sy - slope * sx) / n;
    return std::exp((std::log(weight) - intercept) / slope);
}

template <class Drag>
void check_water(const char* name) {
    const media::Fluid water = media::water();
    const double vt = correlations::terminal_velocity(Drag{}, water, d, rho_p, 1.0);
    // Relaxation time vt / g' ~ 0.06 s: by 0.6 s (10 of them, 0.2 m of fall) the particle is at
    // its terminal speed to machine precision.
    const Fall f = drop<Drag>(water, 12, 0.6, 2e-5, 25);
    const double vt_cell = correlations::terminal_velocity(Drag{}, water, d, rho_p, f.af_cell);
    double mean = 0.0;
    int n = 0;
    for (std::size_t k = 0; k < f.t.size(); ++k)
        if (f.t[k] > 0.5) {
            mean += f.speed[k];
            ++n;
        }
    mean /= n;
    std::printf("terminal velocity, water, %s: coupled %.5f m/s, closure %.5f m/s (af = 1), %.5f m/s (cell af = %.6f): "
                "%+.3f %%\n",
                name, mean, vt, vt_cell, f.af_cell, 100.0 * (mean / vt - 1.0));
    CHECK(mean == Approx(vt).epsilon(0.02));
    CHECK(std::abs(vt_cell / vt - 1.0) < 1e-3);  // the af = 1 reference is honest (see above)
}

template <class Drag>
void check_air(const char* name) {
    const media::Fluid air = media::air();
    const double vt = correlations::terminal_velocity(Drag{}, air, d, rho_p, 1.0);
    // vt ~ 12 m/s, relaxation time vt / g ~ 1.2 s and 15 m of fall per relaxation time: the
    // particle falls 1.2 s (to about 0.8 vt, 7 m) and the asymptote is taken by fitting the drag
    // it felt (fitted_terminal_speed).
    const Fall f = drop<Drag>(air, 280, 1.2, 5e-5, 20);
    const double fit = fitted_terminal_speed(f, air.density);
    std::printf("terminal velocity, air, %s: fitted asymptote %.4f m/s (last speed %.4f m/s = %.3f vt), closure %.4f "
                "m/s (af = 1): %+.3f %%\n",
                name, fit, f.speed.back(), f.speed.back() / vt, vt, 100.0 * (fit / vt - 1.0));
    CHECK(f.speed.back() > 0.7 * vt);  // far enough for the fit to extrapolate little
    CHECK(fit == Approx(vt).epsilon(0.02));
}

}  // namespace

TEST_CASE("coupled model: a particle settling in still water reaches the terminal velocity, Di Felice") {
    check_water<coupling::drag::DiFelice>("DiFelice");
}
TEST_CASE("coupled model: a particle settling in still water reaches the terminal velocity, Ergun/Wen-Yu") {
    check_water<coupling::drag::ErgunWenYu>("ErgunWenYu");
}
TEST_CASE("coupled model: a particle falling in still air approaches the terminal velocity, Di Felice") {
    check_air<coupling::drag::DiFelice>("DiFelice");
}
TEST_CASE("coupled model: a particle falling in still air approaches the terminal velocity, Ergun/Wen-Yu") {
    check_air<coupling::drag::ErgunWenYu>("ErgunWenYu");
}
