// Momentum exchange of the coupled model: equal and opposite per coupling step, and the
// pressure drop of a fixed (frozen) bed below Umf against its drag and against Ergun.
#include <catch2/catch.hpp>
#include "coupling_test_util.hpp"
#include <grainflow/correlations/fluidization.hpp>
#include <grainflow/correlations/sauter.hpp>
#include <grainflow/dem/packing.hpp>
#include <cmath>
#include <cstdio>
#include <random>

using namespace grainflow;
using cpl_test::Model;

namespace {

double rel(double a, double b) { return std::abs(a - b) / std::max(std::abs(a), std::abs(b)); }
double rel(const Vec3& a, const Vec3& b) { return (a - b).norm() / std::max(a.norm(), b.norm()); }

/// Spheres on a jittered lattice filling a cylinder, no two touching, some touching the wall
/// (cut cells), every one moving in a random direction: a state where every cell gets a
/// different mix of particles and velocities.
particles::ParticleSet moving_spheres(const geometry::Column& col, double top) {
    std::mt19937_64 g(11);
    auto u = [&](double a, double b) { return a + (b - a) * static_cast<double>(g() >> 11) * 0x1.0p-53; };
    particles::ParticleSet p;
    const double r_large = 2e-3, r_small = 1.5e-3, pitch = 5e-3;
    const double R = col.radius();
    for (double z = pitch; z < top; z += pitch)
        for (double y = -R; y <= R; y += pitch)
            for (double x = -R; x <= R; x += pitch) {
                const double r = p.size() % 3 == 0 ? r_large : r_small;
                Vec3 c(x + u(-5e-4, 5e-4), y + u(-5e-4, 5e-4), z + u(-5e-4, 5e-4));
                if (!col.contains(c, r)) continue;
                p.add(c, r, 2230.0, r == r_large ? 1 : 0, Vec3(u(-0.2, 0.2), u(-0.2, 0.2), u(-0.2, 0.2)));
            }
    // On the wall itself: centres at R - r, touching it, at several angles and heights.
    for (int k = 0; k < 12; ++k) {
        const double a = 2.0 * pi * k / 12.0, r = r_small, rho = R - r;
        p.add({rho * std::cos(a), rho * std::sin(a), top + 3e-3 + 1e-3 * k}, r, 2230.0, 0,
              Vec3(u(-0.2, 0.2), u(-0.2, 0.2), u(-0.2, 0.2)));
    }
    return p;
}

template <class Drag, class Scheme>
void check_exchange(const char* name) {
    const auto col = geometry::Column::cylinder(0.03, 0.08);
    auto p = moving_spheres(col, 0.04);
    auto species = cpl_test::one_species(p);
    dem::DemSettings ds;
    ds.time_step = 2e-5;
    ds.execution.threads = 1;
    dem::DemSolver<> dem(std::move(p), species, col, ds);
    // Cells 3.75 mm, about one large diameter: particles straddle cells and cut cells.
    const fluid::PisoSettings piso{.execution = ds.execution};
    Model<Drag, Scheme> model(std::move(dem), fluid::make_vans_piso(fluid::Grid(col, {8, 8, 21}), media::water(), piso),
                              media::water(), {0.05, 10});
    for (int s = 0; s < 3; ++s) {
        model.step();
        const auto& x = model.exchange();
        INFO(name << " step " << s);
        // The same weights map beta_i and beta_i v_i onto the grid: sums agree to rounding.
        CHECK(rel(x.beta_cells, x.beta_particles) < 1e-12);
        CHECK(rel(x.source_cells, x.source_particles) < 1e-12);
        // Drag: the particles see u interpolated trilinearly to their centres, the fluid its
        // cell-centred u under the mapping's weights; with particles moving at 0.2 m/s through a
        // fluid that they set in motion, u varies within a cell and the two differ: measured
        // 1.1 % (Divided) and 2.3 % (Centre) here, tested to 10 %. Exact agreement holds where
        // the two samplings coincide (particles at cell centres, below).
        CHECK(x.drag_on_particles.dot(x.drag_on_fluid) < 0.0);
        CHECK(rel(x.drag_on_particles, -x.drag_on_fluid) < 0.1);
        if (s == 2)
            std::printf("exchange, %s: beta %.3e vs %.3e (rel %.1e), source rel %.1e, drag on particles (%.3e, %.3e, %.3e) "
                        "N vs -drag on fluid (%.3e, %.3e, %.3e) N: rel %.2e\n",
                        name, x.beta_particles, x.beta_cells, rel(x.beta_cells, x.beta_particles),
                        rel(x.source_cells, x.source_particles), x.drag_on_particles.x(), x.drag_on_particles.y(),
                        x.drag_on_particles.z(), -x.drag_on_fluid.x(), -x.drag_on_fluid.y(), -x.drag_on_fluid.z(),
                        rel(x.drag_on_particles, -x.drag_on_fluid));
    }
}

struct FixedBedResult {
    double dp_extrapolated = 0, dp_first_centre = 0;  // Pa
    double drag = 0, drag_on_fluid = 0, drag_plus_gradp = 0;  // N, z components
    double ergun = 0, af = 0, d32 = 0, height = 0;
};

/// The settled box bed, frozen, with water at Us below Umf; runs until the flow is steady.
template <class Drag>
FixedBedResult fixed_bed(double us) {
    const auto col = geometry::Column::box(0.03, 0.03, 0.12);
    particles::ParticleSet p = cpl_test::settled_box_bed();
    const dem::BedReport bed = dem::bed_report(p, col);
    auto species = cpl_test::one_species(p);
    dem::DemSettings ds;
    ds.time_step = 2e-5;
    ds.execution.threads = 1;
    dem::DemSolver<> dem(std::move(p), species, col, ds);
    const media::Fluid water = media::water();
    const fluid::PisoSettings piso{.execution = ds.execution};
    Model<Drag> model(std::move(dem), fluid::make_vans_piso(fluid::Grid(col, {6, 6, 24}), water, piso), water, {us, 10});
    cpl_test::Freezer freeze(model.particles());
    // The drag relaxation time af rho / K in the bed is a few ms, the viscous time of the
    // freeboard (5 mm cells) tens of ms: 0.2 s is steady.
    while (model.time() < 0.2 - 1e-12) {
        model.step();
        freeze.restore(model);
    }
    const auto& x = model.exchange();
    const auto& f = model.fluid();
    const auto& pp = model.particles();
    FixedBedResult r;
    r.height = bed.bed_height;
    r.af = 1.0 - pp.total_volume() / (col.cross_section_area() * bed.bed_height);
    r.d32 = correlations::sauter_mean_diameter(pp);
    r.ergun = correlations::ergun_pressure_gradient(water, us, r.af, r.d32) * r.height;
    // Inlet: the first cell-centre layer sits dz/2 above the inlet, where the solver keeps
    // dp/dn = 0 across the inlet face; the pressure profile in the bed is linear, so the value at
    // z = 0 is the linear extrapolation of the first two layers. Top: the outlet (p = 0); the
    // freeboard above the bed adds only its wall friction (below 0.1 % here).
    const double dz = f.grid().dz();
    const double p0 = f.mean_pressure_at(0.5 * dz), p1 = f.mean_pressure_at(1.5 * dz);
    r.dp_extrapolated = p0 + 0.5 * (p0 - p1);
    r.dp_first_centre = p0;
    const double g = standard_gravity;
    const auto fluid_force = model.dem().external_forces();
    for (std::size_t i = 0; i < pp.size(); ++i)
        r.drag_plus_gradp += fluid_force[i].z() - water.density * sphere_volume(pp.radius[i]) * g;
    r.drag = x.drag_on_particles.z();
    r.drag_on_fluid = -x.drag_on_fluid.z();
    return r;
}

template <class Drag>
void check_fixed_bed(const char* name) {
    const double umf = correlations::wen_yu_umf(media::water(), 3e-3, 2230.0);
    const double us = 0.5 * umf;
    const FixedBedResult r = fixed_bed<Drag>(us);
    const double area = 0.03 * 0.03;
    std::printf("fixed bed, %s, Us = %.4f m/s (0.5 Umf): H %.4f m, af %.4f, d32 %.4f mm; dP (inlet extrapolated) %.3f Pa "
                "[first centre %.3f]; (drag + gradp force)/A %.3f Pa; drag/A %.3f Pa; -drag on fluid/A %.3f Pa; "
                "Ergun %.3f Pa (dP/Ergun %.3f)\n",
                name, us, r.height, r.af, r.d32 * 1e3, r.dp_extrapolated, r.dp_first_centre, r.drag_plus_gradp / area,
                r.drag / area, r.drag_on_fluid / area, r.ergun, r.dp_extrapolated / r.ergun);
    // Momentum balance of the mixture: the column's pressure drop carries everything the fluid
    // does to the particles besides Archimedes' buoyancy, i.e. drag plus -V grad p per particle
    // ("model A": the fluid has -af grad p, so the drag alone carries only the af share).
    CHECK(r.dp_extrapolated * area == Approx(r.drag_plus_gradp).epsilon(0.01));
    // Drag on the particles against the drag the fluid felt: the particles see u interpolated
    // trilinearly to their centres, the fluid its cell-centred u under the mapping's weights.
    // In a packed bed u follows af from cell to cell (u ~ Us / af), so the two sums differ at
    // the order of the cell-to-cell variation of u times the share of particles straddling
    // cells: measured 1.2 % on this bed (5 mm cells, 3-4 mm beads), tested to 3 %. The exact
    // case (particles at cell centres) is the test case below, to 1e-12.
    CHECK(r.drag == Approx(r.drag_on_fluid).epsilon(0.03));
    // Ergun: within 25 % (Ergun's constants scatter by that much between packings, and the
    // Divided mapping on 5 mm cells sees a wall-layer af above the mean).
    CHECK(r.dp_extrapolated == Approx(r.ergun).epsilon(0.25));
}

/// Frozen spheres exactly at cell centres, one per cell, in a duct flow: trilinear u at a cell
/// centre is the mean of the cell's two faces per component, which is the cell-centred velocity
/// the fluid's exchange uses, and every Divided sub-volume point lies in the particle's own cell.
/// So the drag on the particles and the drag the fluid felt must cancel to rounding.
template <class Drag, class Scheme>
void check_exchange_at_cell_centres(const char* name) {
    const auto col = geometry::Column::box(0.03, 0.03, 0.06);
    const fluid::Grid grid(col, {6, 6, 12});
    particles::ParticleSet p;
    for (int k = 2; k < 6; ++k)
        for (int j = 0; j < 6; ++j)
            for (int i = 0; i < 6; ++i) p.add(grid.cell_centre(i, j, k), 1.5e-3, 2230.0, 0);
    auto species = cpl_test::one_species(p);
    dem::DemSettings ds;
    ds.time_step = 2e-5;
    ds.execution.threads = 1;
    ds.gravity = Vec3::Zero();
    dem::DemSolver<> dem(std::move(p), species, col, ds);
    Model<Drag, Scheme> model(std::move(dem), fluid::make_vans_piso(grid, media::water(), {.execution = ds.execution}),
                              media::water(), {0.02, 10});
    cpl_test::Freezer freeze(model.particles());
    double worst = 0.0;
    for (int s = 0; s < 20; ++s) {
        model.step();
        freeze.restore(model);
        const auto& x = model.exchange();
        worst = std::max(worst, rel(x.drag_on_particles, -x.drag_on_fluid));
        CHECK(rel(x.drag_on_particles, -x.drag_on_fluid) < 1e-12);
        CHECK(x.drag_on_particles.z() > 0.0);  // the flow pushes the particles up
    }
    std::printf("exchange at cell centres, %s: worst |drag on particles + drag on fluid| / |drag| = %.1e\n", name, worst);
}

}  // namespace

TEST_CASE("exchange: frozen particles at cell centres exchange equal and opposite drag, Di Felice + Divided") {
    check_exchange_at_cell_centres<coupling::drag::DiFelice, coupling::void_fraction::Divided>("DiFelice/Divided");
}
TEST_CASE("exchange: frozen particles at cell centres exchange equal and opposite drag, Ergun/Wen-Yu + Centre") {
    check_exchange_at_cell_centres<coupling::drag::ErgunWenYu, coupling::void_fraction::Centre>("ErgunWenYu/Centre");
}
TEST_CASE("exchange: K and the explicit source map with the particles' weights, Di Felice + Divided") {
    check_exchange<coupling::drag::DiFelice, coupling::void_fraction::Divided>("DiFelice/Divided");
}
TEST_CASE("exchange: K and the explicit source map with the particles' weights, Ergun/Wen-Yu + Centre") {
    check_exchange<coupling::drag::ErgunWenYu, coupling::void_fraction::Centre>("ErgunWenYu/Centre");
}
TEST_CASE("fixed bed below Umf: pressure drop balances the fluid forces and agrees with Ergun, Di Felice") {
    check_fixed_bed<coupling::drag::DiFelice>("DiFelice");
}
TEST_CASE("fixed bed below Umf: pressure drop balances the fluid forces and agrees with Ergun, Ergun/Wen-Yu") {
    check_fixed_bed<coupling::drag::ErgunWenYu>("ErgunWenYu");
}
