#include <catch2/catch.hpp>
#include <grainflow/analysis/fluid_fluctuation.hpp>
#include <grainflow/analysis/force_pdf.hpp>
#include <grainflow/analysis/mid_plane.hpp>
#include <grainflow/analysis/pressure_drop.hpp>
#include <grainflow/analysis/time_average.hpp>
#include <grainflow/analysis/time_average_output.hpp>
#include <grainflow/core/random.hpp>
#include <grainflow/fluid/vans_piso.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

using namespace grainflow;

static_assert(analysis::Analyser<analysis::PressureDrop>);
static_assert(analysis::Analyser<analysis::FluidVelocityFluctuation>);
static_assert(analysis::Analyser<analysis::MidPlane>);
static_assert(analysis::Analyser<analysis::TimeAveragedFields>);
static_assert(analysis::FluidForceAnalyser<analysis::ContactForcePdf>);
static_assert(analysis::FluidForceAnalyser<analysis::DragForcePdf>);
// The fluid's forces are not in the particle set: the PDFs must be given them.
static_assert(!analysis::ParticleAnalyser<analysis::ContactForcePdf>);
static_assert(!analysis::ParticleAnalyser<analysis::DragForcePdf>);

namespace {

/// A stand-in fluid solver with prescribed fields: a grid, void fraction, a cell velocity
/// function and a linear mean-pressure profile.
struct FakeFluid {
    fluid::Grid g;
    fluid::FluidFields f;
    std::vector<Vec3> u;  // cell-centred velocity per cell
    double p0 = 0.0, dpdz = 0.0;
    explicit FakeFluid(fluid::Grid grid) : g(std::move(grid)), f(g), u(static_cast<std::size_t>(g.size()), Vec3::Zero()) {}
    const fluid::Grid& grid() const { return g; }
    const fluid::FluidFields& fields() const { return f; }
    Vec3 cell_velocity(int i, int j, int k) const { return u[static_cast<std::size_t>(g.index(i, j, k))]; }
    void cell_velocities(std::vector<Vec3>& out) const { out = u; }
    double mean_pressure_at(double z) const { return p0 - dpdz * z; }
};

std::string slurp(const std::filesystem::path& p) {
    std::ifstream in(p);
    return {std::istreambuf_iterator<char>(in), {}};
}

std::filesystem::path tmp_dir(const char* name) {
    auto d = std::filesystem::path(GRAINFLOW_BINARY_DIR) / "test_analysis_fluid_out" / name;
    std::filesystem::create_directories(d);
    return d;
}

}  // namespace

TEST_CASE("pressure drop: mean, sample std and relative fluctuation over the window") {
    analysis::PressureDrop dp({.t_start = 1.0, .t_end = 3.0});
    // Outside the window: ignored by the statistics.
    dp.sample(0.5, 1000.0, 0.1);
    // In the window: 640, 660, 640, 660 -> mean 650, sample std sqrt(4 * 100 / 3).
    const double v[] = {640.0, 660.0, 640.0, 660.0};
    for (int i = 0; i < 4; ++i) dp.sample(1.0 + 0.5 * i, v[i], 0.1);
    dp.sample(3.5, 0.0, 0.1);
    CHECK(dp.count() == 4);
    CHECK(dp.mean() == Approx(650.0));
    CHECK(dp.std_dev() == Approx(std::sqrt(400.0 / 3.0)));
    CHECK(dp.relative_fluctuation() == Approx(std::sqrt(400.0 / 3.0) / 650.0));

    // Measured from a solver's mean pressure: a linear profile gives dpdz * H.
    fluid::Grid grid(geometry::Column::cylinder(0.05, 0.2), {5, 5, 20});
    FakeFluid fluid(grid);
    fluid.p0 = 5000.0;
    fluid.dpdz = 9000.0;
    analysis::PressureDrop m;
    CHECK(m.sample(0.1, fluid, 0.0, 0.08) == Approx(720.0));
    CHECK(std::isnan(analysis::PressureDrop({.t_start = 10.0}).mean()));

    const auto dir = tmp_dir("pressure_drop");
    dp.write_csv(dir / "pressure_drop.csv");
    const auto text = slurp(dir / "pressure_drop.csv");
    CHECK(text.rfind("time_s,pressure_drop_pa,bed_height_m,in_window\n", 0) == 0);
    CHECK(std::count(text.begin(), text.end(), '\n') == 7);
    CHECK_THROWS_WITH(analysis::PressureDrop({.t_start = 2.0, .t_end = 1.0}), Catch::Contains("[2, 1] s is empty"));
}

TEST_CASE("mid-plane RMS fluctuation of a synthetic field with known variance") {
    // Box column, 9 x 7 x 12 cells: the plane y = 0 is the middle row j = 3, all cells open.
    const auto column = geometry::Column::box(0.09, 0.07, 0.12);
    fluid::Grid grid(column, {9, 7, 12});
    FakeFluid fluid(grid);
    analysis::FluidVelocityFluctuation fl(grid, {.t_start = 1.0, .t_end = 19.6, .interval = 0.5});
    CHECK(fl.cells() == 9u * 12u);

    // u_z(c, t) = m_c + a_c s(t): s alternates +1, -1 at the sampled instants (population
    // variance exactly a_c^2), a_c = 0.01 (1 + i + k) in the plane, and off-plane cells carry a
    // much larger fluctuation that must not leak in.
    auto amplitude = [](int i, int k) { return 0.01 * (1 + i + k); };
    double expected = 0.0;
    for (int k = 0; k < 12; ++k)
        for (int i = 0; i < 9; ++i) expected += amplitude(i, k);
    expected /= 9.0 * 12.0;

    int instant = 0;
    for (int step = 0; step <= 400; ++step) {
        const double t = 0.05 * step;  // calls every 0.05 s; instants every 0.5 s from t = 1
        const bool will_sample = fl.due(t);
        const double s = (instant % 2 == 0) ? 1.0 : -1.0;
        for (int k = 0; k < 12; ++k)
            for (int j = 0; j < 7; ++j)
                for (int i = 0; i < 9; ++i) {
                    const double a = j == 3 ? amplitude(i, k) : 10.0;
                    fluid.u[static_cast<std::size_t>(grid.index(i, j, k))] = Vec3(0.3, -0.2, 0.1 * k + a * s);
                }
        fl.sample(t, fluid);
        if (will_sample) ++instant;
    }
    CHECK(fl.instants() == 38);  // t = 1.0, 1.5, ..., 19.5: an even count, so the mean of s is 0
    CHECK(fl.value() == Approx(expected).epsilon(1e-12));
    CHECK(fl.cell_mean(0) == Approx(0.0).margin(1e-12));

    // Random field: u_z ~ N(0.2, sigma^2) per instant; u' -> sigma within sampling noise.
    analysis::FluidVelocityFluctuation rnd(grid, {});
    Random rng(7);
    const double sigma = 0.05;
    for (int t = 0; t < 4000; ++t) {
        for (auto& v : fluid.u) {
            const double g = std::sqrt(-2.0 * std::log(1.0 - rng.uniform())) * std::cos(2.0 * pi * rng.uniform());
            v = Vec3(0.0, 0.0, 0.2 + sigma * g);
        }
        rnd.sample(1e-3 * t, fluid);
    }
    CHECK(rnd.instants() == 4000);
    // The RMS of 4000 normal samples is sigma within ~1/sqrt(2 * 4000) = 1.1 % per cell; the
    // mean over the 108 plane cells scatters by ~0.1 %: allow 1 %.
    CHECK(rnd.value() == Approx(sigma).epsilon(0.01));

    const auto dir = tmp_dir("fluctuation");
    fl.write_csv(dir / "fluid_velocity_fluctuation.csv");
    const auto text = slurp(dir / "fluid_velocity_fluctuation.csv");
    CHECK(text.rfind("s_m,z_m,open_fraction,instants,mean_axial_velocity_m_s,rms_axial_velocity_fluctuation_m_s\n", 0) == 0);
    CHECK(std::count(text.begin(), text.end(), '\n') == 1 + 9 * 12);
}

TEST_CASE("mid-plane cells of a cylinder leave out wall slivers; bad plane specs are refused") {
    fluid::Grid grid(geometry::Column::cylinder(0.05, 0.1), {13, 13, 10});
    const auto mid = analysis::detail::plane_cells(grid, {});
    CHECK(mid.size() == 13u * 10u);  // the middle row: every cell open more than half
    for (const auto& c : mid) CHECK(c.j == 6);
    // An off-centre plane (y = 0.02 m, row j = 11) cuts the wall obliquely: slivers are dropped.
    const auto all = analysis::detail::plane_cells(grid, {.normal = 1, .position = 0.02, .min_open_fraction = 0.0});
    const auto half = analysis::detail::plane_cells(grid, {.normal = 1, .position = 0.02});
    CHECK(half.size() < all.size());
    for (const auto& c : half) {
        CHECK(c.j == 11);
        CHECK(c.open_fraction >= 0.5);
    }
    CHECK_THROWS_WITH(analysis::detail::plane_cells(grid, {.normal = 2}), Catch::Contains("normal axis 2"));
    CHECK_THROWS_WITH(analysis::detail::plane_cells(grid, {.position = 1.0}), Catch::Contains("outside the grid"));
}

TEST_CASE("mid-plane snapshots: solids fraction, fluid and particle velocity at the requested times") {
    const auto column = geometry::Column::box(0.03, 0.03, 0.03);
    fluid::Grid grid(column, {3, 3, 3});
    FakeFluid fluid(grid);
    for (Index c = 0; c < grid.size(); ++c) {
        fluid.f.void_fraction[static_cast<std::size_t>(c)] = 0.4 + 0.01 * static_cast<double>(c);
        fluid.u[static_cast<std::size_t>(c)] = Vec3(0.0, 0.0, static_cast<double>(c));
    }
    particles::ParticleSet p;
    // Two particles in the plane cell (i = 0, j = 1, k = 0), one off the plane.
    const Vec3 centre = grid.cell_centre(0, 1, 0);
    p.add(centre + Vec3(1e-3, 0, 0), 1e-3, 2500.0, 0, Vec3(0.1, 0.0, 0.2));
    p.add(centre - Vec3(1e-3, 0, 0), 1e-3, 2500.0, 1, Vec3(0.3, 0.0, 0.4));
    p.add(grid.cell_centre(0, 0, 0), 1e-3, 2500.0, 0, Vec3(9.0, 9.0, 9.0));

    analysis::MidPlane mp(grid, {.times = {0.5, 0.2}});
    mp.sample(0.1, fluid, p);
    CHECK(mp.snapshots() == 0);
    mp.sample(0.25, fluid, p);
    mp.sample(0.3, fluid, p);
    mp.sample(0.6, fluid, p);
    mp.sample(0.7, fluid, p);
    CHECK(mp.snapshots() == 2);
    REQUIRE(mp.rows().size() == 2u * 9u);
    const auto& r = mp.rows().front();  // first cell: k = 0, i = 0, j = 1
    const Index c = grid.index(0, 1, 0);
    CHECK(r.time == 0.25);
    CHECK(r.solids_fraction == Approx(1.0 - (0.4 + 0.01 * static_cast<double>(c))));
    CHECK(r.fluid_velocity.z() == Approx(static_cast<double>(c)));
    CHECK(r.particles == 2u);
    CHECK(r.particle_velocity.x() == Approx(0.2));
    CHECK(r.particle_velocity.z() == Approx(0.3));
    CHECK(std::isnan(mp.rows()[1].particle_velocity.z()));  // (i = 1, j = 1, k = 0) is empty
    CHECK(mp.rows()[9].time == 0.6);

    const auto dir = tmp_dir("mid_plane");
    mp.write_csv(dir / "mid_plane.csv");
    const auto text = slurp(dir / "mid_plane.csv");
    CHECK(text.rfind("time_s,s_m,z_m,open_fraction,solids_fraction,", 0) == 0);
    CHECK(std::count(text.begin(), text.end(), '\n') == 1 + 18);
}

TEST_CASE("drag-force and contact-force PDFs per species are normalised to 1") {
    particles::ParticleSet p;
    Random rng(11);
    const Vec3 g(0.0, 0.0, -9.81);
    std::vector<Vec3> drag_force, fluid_force;
    for (int i = 0; i < 2000; ++i) {
        const std::uint32_t s = i % 2;
        const auto k = p.add(Vec3(rng.uniform(), rng.uniform(), rng.uniform()), s ? 2e-3 : 1.5e-3, 2500.0, s);
        drag_force.push_back(Vec3(0.0, 0.0, (s ? 3e-4 : 1e-4) * (0.5 + rng.uniform())));
        fluid_force.push_back(drag_force[k] + Vec3(0.0, 0.0, 1e-5));
        const Vec3 contact(1e-4 * rng.uniform(), 0.0, 2e-4 * rng.uniform());
        p.force[k] = p.mass[k] * g + fluid_force[k] + contact;
    }
    const analysis::FluidForces forces{fluid_force, drag_force};
    analysis::DragForcePdf drag({.bins = 40, .t_start = 0.1});
    analysis::ContactForcePdf contact({.bins = 30, .f_max = 1e-3});
    for (int t = 0; t < 5; ++t) {
        drag.sample(0.05 * t, p, forces);
        contact.sample(0.05 * t, p, forces);
    }
    CHECK(drag.samples() == 3);  // t = 0.1, 0.15, 0.2
    CHECK(contact.samples() == 5);
    for (std::uint32_t s : {0u, 1u, analysis::DragForcePdf::all}) {
        for (const auto* h : {&drag.histogram(s), &contact.histogram(s)}) {
            double integral = 0.0;
            for (std::size_t k = 0; k < h->bins(); ++k) integral += h->pdf(k) * h->bin_width();
            CHECK(integral == Approx(1.0).epsilon(1e-12));
            CHECK(h->overflow() == 0);
        }
    }
    CHECK(drag.histogram(0).total() == 3000);
    CHECK(drag.histogram().total() == 6000);
    // Drag of species 1 is uniform on [1.5e-4, 4.5e-4] N: mean 3e-4 (bin centres: within a bin).
    CHECK(drag.mean(1) == Approx(3e-4).epsilon(0.02));
    CHECK(drag.mean(0) == Approx(1e-4).epsilon(0.05));
    // The range of the automatic PDF is the margin times the first sample's largest value.
    CHECK(drag.f_max() == Approx(2.0 * 4.5e-4).epsilon(0.01));
    // The contact force is what is left after gravity and the fluid force.
    double cmax = 0.0;
    for (std::size_t k = 0; k < contact.histogram().bins(); ++k)
        if (contact.histogram().count(k)) cmax = contact.histogram().bin_lo(k) + contact.histogram().bin_width();
    CHECK(cmax <= std::hypot(1e-4, 2e-4) + contact.histogram().bin_width());

    // A first sample of zeros (fluid at rest) does not fix a range; its zeros are kept.
    analysis::DragForcePdf late;
    const std::vector<Vec3> no_drag(p.size(), Vec3::Zero());
    late.sample(0.0, p, {fluid_force, no_drag});
    late.sample(0.1, p, forces);
    CHECK(late.histogram().total() == 4000);
    CHECK(late.histogram().count(0) >= 2000);
    double integral = 0.0;
    for (std::size_t k = 0; k < late.histogram().bins(); ++k) integral += late.histogram().pdf(k) * late.histogram().bin_width();
    CHECK(integral == Approx(1.0).epsilon(1e-12));

    const auto dir = tmp_dir("force_pdf");
    drag.write_csv(dir / "drag_force_pdf.csv");
    const auto text = slurp(dir / "drag_force_pdf.csv");
    CHECK(text.rfind("species,force_lo_n,force_hi_n,force_centre_n,count,pdf_per_n,overflow\n", 0) == 0);
    CHECK(std::count(text.begin(), text.end(), '\n') == 1 + 3 * 40);
    CHECK_THROWS_WITH(analysis::DragForcePdf({.bins = 0}), Catch::Contains("at least 1 bin"));
    // Forces of another particle count (or none: a DEM without a coupling has no drag) are refused.
    CHECK_THROWS_WITH(drag.sample(0.2, p, {fluid_force, {}}), Catch::Contains("0 drag forces for 2000 particles"));
    CHECK_THROWS_WITH(contact.sample(0.2, p, {std::span<const Vec3>(fluid_force).first(5), drag_force}),
                      Catch::Contains("5 fluid forces for 2000 particles"));
}

TEST_CASE("time-averaged fields: means and RMS of synthetic fields, the solids velocity weighted by solids") {
    // 4 x 3 x 5 cells. Instants every 0.5 s from t = 1 (calls every 0.1 s) to 5.5 s: 10 instants,
    // alternating s = +1, -1. Cell c: af = 0.6 + 0.2 s (mean 0.6), u = U_c + A_c s (mean U_c,
    // RMS |A_c| per component), v = V_c when s = +1 (solids fraction 0.2) and 2 V_c when s = -1
    // (solids fraction 0.6): the solids-weighted mean is (0.2 V + 0.6 2V) / 0.8 = 1.75 V and the
    // weighted RMS sqrt((0.2 V^2 + 0.6 (2V)^2) / 0.8 - (1.75 V)^2) = sqrt(3) / 4 |V|.
    const auto column = geometry::Column::box(0.04, 0.03, 0.05);
    fluid::Grid grid(column, {4, 3, 5});
    FakeFluid fluid(grid);
    const auto n = static_cast<std::size_t>(grid.size());
    std::vector<Vec3> solids(n);
    auto U = [](std::size_t c) { return Vec3(0.01 * c, -0.02, 0.1 + 0.001 * c); };
    auto A = [](std::size_t c) { return Vec3(0.003, 0.001 * (c % 3), -0.02); };
    auto V = [](std::size_t c) { return Vec3(0.0, 0.005, -0.01 * (1 + c % 4)); };
    analysis::TimeAveragedFields avg(grid, {.t_start = 1.0, .t_end = 5.5, .interval = 0.5});
    int instant = 0;
    for (int step = 0; step <= 80; ++step) {
        const double t = 0.1 * step;
        const bool due = avg.due(t);
        const double s = instant % 2 == 0 ? 1.0 : -1.0;
        for (std::size_t c = 0; c < n; ++c) {
            fluid.f.void_fraction[c] = 0.6 + 0.2 * s;
            fluid.u[c] = U(c) + s * A(c);
            solids[c] = s > 0 ? V(c) : Vec3(2.0 * V(c));
        }
        avg.sample(t, fluid, solids);
        if (due) ++instant;
    }
    REQUIRE(avg.instants() == 10);
    CHECK(avg.times().front() == Approx(1.0));
    CHECK(avg.times().back() == Approx(5.5));
    for (std::size_t c = 0; c < n; ++c) {
        const auto m = avg.cell(c);
        CHECK(m.void_fraction == Approx(0.6).epsilon(1e-12));
        for (int a = 0; a < 3; ++a) {
            CHECK(m.fluid_velocity[a] == Approx(U(c)[a]).margin(1e-14));
            CHECK(m.fluid_rms[a] == Approx(std::abs(A(c)[a])).margin(1e-9));
            CHECK(m.solids_velocity[a] == Approx(1.75 * V(c)[a]).margin(1e-14));
            CHECK(m.solids_rms[a] == Approx(std::sqrt(3.0) / 4.0 * std::abs(V(c)[a])).margin(1e-9));
        }
    }

    // The axial profile CSV: one row per layer, the layer means.
    const auto dir = tmp_dir("time_average");
    avg.write_csv(dir / "time_average.csv");
    const auto text = slurp(dir / "time_average.csv");
    CHECK(text.rfind("z_m,instants,void_fraction_mean,", 0) == 0);
    CHECK(std::count(text.begin(), text.end(), '\n') == 1 + 5);

    // The HDF5 file ParaView opens: the five fields on the grid, its origin and spacing.
    analysis::write_time_average(avg, dir / "time_average");
    CHECK(std::filesystem::exists(dir / "time_average.xdmf"));
    CHECK_FALSE(std::filesystem::exists(dir / "time_average.writing"));
    const auto file = io::h5::File::open(dir / "time_average.h5");
    CHECK(file.attribute<double>("spacing_x") == Approx(0.01));
    CHECK(file.attribute<double>("origin_z") == Approx(0.0));
    CHECK(file.attribute<std::uint64_t>("instants") == 10u);
    const auto xdmf = slurp(dir / "time_average.xdmf");
    for (const char* name : {"void_fraction_mean", "fluid_velocity_mean", "solids_velocity_mean", "fluid_velocity_rms",
                             "solids_velocity_rms"})
        CHECK(xdmf.find(name) != std::string::npos);

    // A cell that never held solid: mean and RMS 0, not NaN.
    analysis::TimeAveragedFields empty(grid, {});
    for (auto& a : fluid.f.void_fraction) a = 1.0;
    avg.sample(0.0, fluid, solids);
    empty.sample(0.0, fluid, solids);
    CHECK(empty.cell(0).solids_velocity == Vec3::Zero());
    CHECK(empty.cell(0).solids_rms == Vec3::Zero());
}
