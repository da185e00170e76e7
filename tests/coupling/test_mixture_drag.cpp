// The coupling of closures for size mixtures (MixtureDragClosure): the cells' Sauter mean
// diameter from the mapping's weights, its reduction to the particle's own diameter in a
// monodisperse bed, and the pressure drop of a frozen, well-mixed binary bed under every closure
// against Ergun with the mixture's d32.
#include <catch2/catch.hpp>
#include "coupling_test_util.hpp"
#include <grainflow/correlations/fluidization.hpp>
#include <grainflow/correlations/sauter.hpp>
#include <grainflow/coupling/drag/beetstra.hpp>
#include <grainflow/coupling/drag/huilin_gidaspow.hpp>
#include <grainflow/coupling/drag/koch_hill.hpp>
#include <grainflow/coupling/drag/rong.hpp>
#include <grainflow/coupling/drag/syamlal_obrien.hpp>
#include <grainflow/dem/packing.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>

using namespace grainflow;
using cpl_test::Model;

namespace {

/// Beetstra with only the monodisperse interface: the coupling takes its monodisperse path.
struct BeetstraOwnDiameter {
    static constexpr std::string_view name = "beetstra-own-diameter";
    coupling::drag::Beetstra b;
    double beta(const media::Fluid& f, double d, double af, double s) const noexcept { return b.beta(f, d, af, s); }
    Vec3 force(const media::Fluid& f, double d, double af, const Vec3& slip) const noexcept { return b.force(f, d, af, slip); }
};
static_assert(coupling::DragClosure<BeetstraOwnDiameter> && !coupling::MixtureDragClosure<BeetstraOwnDiameter>);

/// Spheres on a jittered lattice in a box, none touching, moving in random directions; radius
/// `r_small` or `r_large` at random (both equal: monodisperse).
particles::ParticleSet moving_spheres(const geometry::Column& col, double r_small, double r_large, double top) {
    std::mt19937_64 g(7);
    auto u = [&](double a, double b) { return a + (b - a) * static_cast<double>(g() >> 11) * 0x1.0p-53; };
    particles::ParticleSet p;
    const double pitch = 5e-3;
    const geometry::Box3 box = col.bounding_box();
    for (double z = pitch; z < top; z += pitch)
        for (double y = box.lo.y() + 0.5 * pitch; y < box.hi.y(); y += pitch)
            for (double x = box.lo.x() + 0.5 * pitch; x < box.hi.x(); x += pitch) {
                const bool large = u(0, 1) < 0.3;
                const double r = large ? r_large : r_small;
                Vec3 c(x + u(-5e-4, 5e-4), y + u(-5e-4, 5e-4), z + u(-5e-4, 5e-4));
                if (!col.contains(c, r)) continue;
                p.add(c, r, 2230.0, large ? 1 : 0, Vec3(u(-0.2, 0.2), u(-0.2, 0.2), u(-0.2, 0.2)));
            }
    return p;
}

template <class Drag>
Model<Drag> moving_model(double r_small, double r_large) {
    const auto col = geometry::Column::box(0.03, 0.03, 0.06);
    auto p = moving_spheres(col, r_small, r_large, 0.04);
    auto species = cpl_test::one_species(p);
    dem::DemSettings ds;
    ds.time_step = 2e-5;
    ds.execution.threads = 1;
    dem::DemSolver<> dem(std::move(p), species, col, ds);
    // 3.75 mm cells: particles straddle cells, cells hold a few particles of both sizes.
    const fluid::PisoSettings piso{.execution = ds.execution};
    return Model<Drag>(std::move(dem), fluid::make_vans_piso(fluid::Grid(col, {8, 8, 16}), media::water(), piso),
                       media::water(), {0.05, 10});
}

}  // namespace

TEST_CASE("mixture drag: in a monodisperse bed the cells' d32 is the diameter and Beetstra's mixture form is its monodisperse form to 1e-12") {
    auto mix = moving_model<coupling::drag::Beetstra>(1.5e-3, 1.5e-3);
    auto own = moving_model<BeetstraOwnDiameter>(1.5e-3, 1.5e-3);
    mix.step();
    own.step();
    const auto& bm = mix.drag_coefficients();
    const auto& bo = own.drag_coefficients();
    REQUIRE(bm.size() == bo.size());
    REQUIRE(mix.sauter_diameter_at_particles().size() == bm.size());
    CHECK(own.sauter_diameter_at_particles().empty());  // the monodisperse path computes no d32
    double worst_beta = 0.0, worst_d = 0.0;
    std::size_t exact = 0;
    for (std::size_t i = 0; i < bm.size(); ++i) {
        const double d32 = mix.sauter_diameter_at_particles()[i];
        worst_beta = std::max(worst_beta, std::abs(bm[i] - bo[i]) / bo[i]);
        worst_d = std::max(worst_d, std::abs(d32 - 3e-3) / 3e-3);
        // Where the weighted mean rounds to the diameter itself, the two paths are the same arithmetic.
        if (d32 == 3e-3) {
            ++exact;
            CHECK(bm[i] == bo[i]);
        }
    }
    std::printf("  (%zu of them read d32 == d exactly)\n", exact);
    std::printf("mixture drag, monodisperse bed of %zu: worst |beta_mixture / beta_own - 1| = %.1e, worst |d32 / d - 1| = %.1e\n",
                bm.size(), worst_beta, worst_d);
    CHECK(worst_beta < 1e-12);
    CHECK(worst_d < 1e-12);
}

TEST_CASE("mixture drag: the cells' d32 is sum w V / sum w V / d over the mapping's parts, and each particle reads it through its own weights") {
    auto m = moving_model<coupling::drag::Beetstra>(1.5e-3, 2e-3);
    m.step();
    const auto& map = m.mapping();
    const auto& p = m.particles();
    // Recompute per cell from the parts of each particle (the same weights as af).
    std::vector<double> v(map.void_fraction().size(), 0.0), vd(v.size(), 0.0);
    for (std::size_t i = 0; i < p.size(); ++i)
        for (const auto& part : map.parts(i)) {
            const double dv = part.weight * sphere_volume(p.radius[i]);
            v[static_cast<std::size_t>(part.cell)] += dv;
            vd[static_cast<std::size_t>(part.cell)] += dv / (2.0 * p.radius[i]);
        }
    const auto d32 = map.sauter_diameter();
    int mixed = 0;
    for (std::size_t c = 0; c < v.size(); ++c) {
        if (vd[c] == 0.0) {
            CHECK(d32[c] == 0.0);
            continue;
        }
        const double ref = v[c] / vd[c];
        CHECK(d32[c] == Approx(ref).epsilon(1e-12));
        CHECK(d32[c] >= 3e-3 * (1 - 1e-12));
        CHECK(d32[c] <= 4e-3 * (1 + 1e-12));
        mixed += ref > 3.01e-3 && ref < 3.99e-3;
    }
    CHECK(mixed > 20);  // the bed has cells of both sizes
    for (std::size_t i = 0; i < p.size(); ++i) {
        double s = 0.0;
        for (const auto& part : map.parts(i)) s += part.weight * d32[static_cast<std::size_t>(part.cell)];
        CHECK(m.sauter_diameter_at_particles()[i] == Approx(s).epsilon(1e-12));
    }
}

// ---- the binary fixed bed ------------------------------------------------------------------------

namespace {

/// A well-mixed binary bed of the study's beads (3 and 4 mm, equal volumes of each), settled once
/// per process: a jittered lattice with the species at random, dropped and settled under DEM.
const particles::ParticleSet& mixed_box_bed() {
    static const particles::ParticleSet bed = [] {
        const auto col = geometry::Column::box(0.03, 0.03, 0.12);
        std::mt19937_64 g(5);
        auto u = [&](double a, double b) { return a + (b - a) * static_cast<double>(g() >> 11) * 0x1.0p-53; };
        particles::ParticleSet p;
        const double pitch = 4.3e-3;
        // Equal volumes: a large bead is 64/27 small ones, so 27 of every 91 are large.
        for (double z = 2.5e-3; z < 0.1; z += pitch)
            for (double y = -0.015 + 2.3e-3; y < 0.015 - 2.2e-3; y += pitch)
                for (double x = -0.015 + 2.3e-3; x < 0.015 - 2.2e-3; x += pitch) {
                    const bool large = u(0, 91) < 27;
                    const double r = large ? 2e-3 : 1.5e-3;
                    const Vec3 c(x + u(-1e-4, 1e-4), y + u(-1e-4, 1e-4), z);
                    if (col.contains(c, r)) p.add(c, r, 2230.0, large ? 1 : 0);
                }
        auto species = cpl_test::one_species(p);
        dem::DemSettings ds;
        ds.time_step = 2e-5;
        ds.execution.threads = 1;
        dem::DemSolver<> dem(std::move(p), species, col, ds);
        const auto t0 = std::chrono::steady_clock::now();
        const dem::BedReport rep = dem::settle(dem, 1e-10, 3.0, 0.01);
        std::printf("binary fixed bed: %zu particles settled in %.3f s simulated, %.2f s wall\n", rep.particles,
                    rep.settle_time, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
        auto out = dem.particles();
        for (auto& w : out.velocity) w.setZero();
        for (auto& w : out.angular_velocity) w.setZero();
        return out;
    }();
    return bed;
}

struct BinaryBedResult {
    double dp = 0, ergun = 0, af = 0, d32 = 0, height = 0, predicted = 0;
};

/// The uniform-bed pressure gradient of a closure: -dp/dz = sum_i (drag_i + V_i (-dp/dz)) per
/// volume, i.e. n beta U / af^2 per species at the interstitial slip U / af, summed over the
/// mixture; with the cells' d32 for a mixture closure.
template <class Drag>
double uniform_bed_gradient(const Drag& c, const media::Fluid& f, double us, double af, double d32) {
    const double phi = 1.0 - af, s = us / af;
    double k = 0.0;  // sum_j n_j beta_j
    for (double d : {3e-3, 4e-3}) {
        const double n = 0.5 * phi / (pi * d * d * d / 6.0);
        double b;
        if constexpr (coupling::MixtureDragClosure<Drag>)
            b = c.beta(f, d, af, s, d32);
        else
            b = c.beta(f, d, af, s);
        k += n * b;
    }
    return k * s / af;  // n beta s (the drags) over af (their af share of -dp/dz)
}

template <class Drag>
BinaryBedResult binary_fixed_bed(double us) {
    const auto col = geometry::Column::box(0.03, 0.03, 0.08);
    particles::ParticleSet p = mixed_box_bed();
    const dem::BedReport bed = dem::bed_report(p, col);
    auto species = cpl_test::one_species(p);
    dem::DemSettings ds;
    ds.time_step = 5e-5;
    ds.execution.threads = 1;
    dem::DemSolver<> dem(std::move(p), species, col, ds);
    const media::Fluid water = media::water();
    const fluid::PisoSettings piso{.execution = ds.execution};
    Model<Drag> model(std::move(dem), fluid::make_vans_piso(fluid::Grid(col, {6, 6, 16}), water, piso), water, {us, 4});
    cpl_test::Freezer freeze(model.particles());
    // Steady by 0.1 s: the pressure drop changes by 0.15 % from 0.1 s to 0.2 s (measured).
    while (model.time() < 0.1 - 1e-12) {
        model.step();
        freeze.restore(model);
    }
    const auto& f = model.fluid();
    const auto& pp = model.particles();
    BinaryBedResult r;
    r.height = bed.bed_height;
    r.af = 1.0 - pp.total_volume() / (col.cross_section_area() * bed.bed_height);
    r.d32 = correlations::sauter_mean_diameter(pp);
    r.ergun = correlations::ergun_pressure_gradient(water, us, r.af, r.d32) * r.height;
    r.predicted = uniform_bed_gradient(model.drag(), water, us, r.af, r.d32) * r.height;
    const double dz = f.grid().dz();
    const double p0 = f.mean_pressure_at(0.5 * dz), p1 = f.mean_pressure_at(1.5 * dz);
    r.dp = p0 + 0.5 * (p0 - p1);  // extrapolated to the inlet, as the monodisperse test
    return r;
}

struct Row {
    std::string name;
    BinaryBedResult r;
};

template <class Drag>
Row run_binary_bed() {
    const double umf = correlations::wen_yu_umf(media::water(), 3e-3, 2230.0);
    const auto t0 = std::chrono::steady_clock::now();
    Row row{std::string(Drag::name), binary_fixed_bed<Drag>(0.5 * umf)};
    std::printf("binary fixed bed, %-22s dP %.2f Pa, Ergun(d32) %.2f Pa, uniform-bed prediction %.2f Pa (%.2f s wall)\n",
                row.name.c_str(), row.r.dp, row.r.ergun, row.r.predicted,
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    return row;
}

}  // namespace

TEST_CASE("binary fixed bed: pressure drop of every closure against Ergun with the mixture's d32") {
    const std::vector<Row> rows{run_binary_bed<coupling::drag::DiFelice>(),        run_binary_bed<coupling::drag::ErgunWenYu>(),
                                run_binary_bed<coupling::drag::HuilinGidaspow>(),  run_binary_bed<coupling::drag::Beetstra>(),
                                run_binary_bed<BeetstraOwnDiameter>(),             run_binary_bed<coupling::drag::KochHill>(),
                                run_binary_bed<coupling::drag::Rong>(),            run_binary_bed<coupling::drag::SyamlalOBrien>()};
    const BinaryBedResult& e = rows[1].r;  // Ergun/Wen-Yu: Ergun itself, per particle, in a packed bed
    std::printf("binary fixed bed (water, Us = 0.5 Umf = %.4f m/s, H %.4f m, af %.4f, d32 %.4f mm, Ergun(d32) %.2f Pa):\n"
                "| closure | dP (Pa) | dP / Ergun(d32) | uniform bed / Ergun(d32) | dP / uniform bed |\n",
                0.5 * correlations::wen_yu_umf(media::water(), 3e-3, 2230.0), e.height, e.af, e.d32 * 1e3, e.ergun);
    for (const Row& row : rows)
        std::printf("| %s | %.2f | %.3f | %.3f | %.3f |\n", row.name.c_str(), row.r.dp, row.r.dp / row.r.ergun,
                    row.r.predicted / row.r.ergun, row.r.dp / row.r.predicted);
    const double geometry = e.dp / e.predicted;
    for (const Row& row : rows) {
        const BinaryBedResult& r = row.r;
        INFO(row.name << ": dP " << r.dp << " Pa, Ergun " << r.ergun << " Pa, uniform bed " << r.predicted << " Pa");
        // The coupled bed against the closure's own uniform-bed value at the bed's mean af: every
        // closure exceeds it by the same factor (measured 1.10-1.14), which Ergun/Wen-Yu, Ergun
        // per particle, shows too: the bed's af is not uniform (looser at the walls and the
        // surface, denser inside, and the drag is convex in af) and the mean af counts the
        // surface roughness into the bed height. Tested: within 5 % of Ergun/Wen-Yu's factor, so
        // each closure reaches the fluid as it does alone.
        CHECK(r.dp / r.predicted == Approx(geometry).epsilon(0.05));
        CHECK(geometry > 1.0);
        CHECK(geometry < 1.2);
        // Against Ergun with the mixture's d32: the closures' own departures from Ergun at this
        // state (uniform bed / Ergun 0.86-1.02) times that factor; all within [0.85, 1.25].
        CHECK(r.dp / r.ergun > 0.85);
        CHECK(r.dp / r.ergun < 1.25);
    }
    // The mixture form matters: Beetstra with the cells' d32 against Beetstra with each particle's
    // own diameter as the mean, on the same bed. With d32 the small beads see a larger <Re>
    // (more inertial drag) and the large ones less, and y_i redistributes; the net on the bed's
    // pressure drop is small but not zero.
    CHECK(rows[3].r.dp != rows[4].r.dp);
    CHECK(rows[3].r.dp / rows[4].r.dp == Approx(1.0).epsilon(0.05));
}
