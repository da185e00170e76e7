// The coupled model's contract with its fluid solver (concepts::FluidSolver): a solver other than
// VansPiso plugs in without a change to CfdDem and gets the coupling sources as one value; a
// solver of another medium, or on other threads than the DEM, is refused.
#include <catch2/catch.hpp>
#include "coupling_test_util.hpp"
#include <algorithm>
#include <span>
#include <string_view>
#include <vector>

using namespace grainflow;

namespace {
/// A fluid at rest everywhere (u = 0, grad p = 0) that keeps the sources of its last step.
class QuiescentFluid {
public:
    QuiescentFluid(fluid::Grid grid, const media::Fluid& medium, ExecutionContext execution)
        : grid_(std::move(grid)), props_{medium.density, medium.viscosity}, execution_(execution.resolved()),
          f_(grid_) {}

    const fluid::Grid& grid() const { return grid_; }
    const fluid::FluidProperties& fluid() const { return props_; }
    const ExecutionContext& execution() const { return execution_; }
    void set_void_fraction_baseline(std::span<const double> af) { f_.void_fraction.assign(af.begin(), af.end()); }
    const fluid::StepStats& step(double dt, const fluid::CouplingSources& s) {
        f_.void_fraction.assign(s.void_fraction.begin(), s.void_fraction.end());
        f_.exchange_coefficient.assign(s.exchange_coefficient.begin(), s.exchange_coefficient.end());
        f_.exchange_source.assign(s.exchange_source.begin(), s.exchange_source.end());
        rate.assign(s.void_fraction_rate.begin(), s.void_fraction_rate.end());
        inlet = s.inlet_velocity;
        time_ += dt;
        stats_.dt = dt;
        stats_.time = time_;
        ++steps;
        return stats_;
    }
    const fluid::StepStats& last_stats() const { return stats_; }
    const fluid::FluidFields& fields() const { return f_; }
    void cell_velocities(std::vector<Vec3>& out) const {
        out.assign(static_cast<std::size_t>(grid_.size()), Vec3::Zero());
    }
    void cell_pressure_gradients(std::vector<Vec3>& out) const { cell_velocities(out); }
    Vec3 velocity_at(const Vec3&) const { return Vec3::Zero(); }
    Vec3 pressure_gradient_at(const Vec3&) const { return Vec3::Zero(); }
    template <class V>
    void visit_state(V&& v) {
        v("time", time_);
    }
    void after_restore() {}

    std::vector<double> rate;  ///< d af/dt of the last step
    double inlet = -1.0;       ///< Us of the last step
    int steps = 0;

private:
    fluid::Grid grid_;
    fluid::FluidProperties props_;
    ExecutionContext execution_;
    fluid::FluidFields f_;
    fluid::StepStats stats_;
    double time_ = 0.0;
};

using QuiescentModel = coupling::CfdDem<QuiescentFluid, dem::HertzMindlin, dem::rolling::ConstantTorque,
                                        coupling::drag::DiFelice, coupling::void_fraction::Divided>;

const geometry::Column column = geometry::Column::box(0.02, 0.02, 0.06);

/// One bead of 3 mm in the upper half of the column, thrown down at 0.2 m/s (so that its
/// sub-volume points cross cell faces within a few coupling steps).
dem::DemSolver<> one_bead(int threads) {
    particles::ParticleSet p;
    p.add(Vec3(0.001, -0.002, 0.04), 1.5e-3, 2230.0, 0, Vec3(0.0, 0.0, -0.2));
    auto species = cpl_test::one_species(p);
    dem::DemSettings ds;
    ds.time_step = 1e-5;
    ds.execution.threads = threads;
    return dem::DemSolver<>(std::move(p), species, column, ds);
}
}  // namespace

static_assert(concepts::FluidSolver<QuiescentFluid>);

TEST_CASE("a fluid solver other than VansPiso plugs into the model and receives the coupling sources as one value") {
    const double us = 0.01, ramp = 1.0;
    const fluid::Grid grid(column, {4, 4, 12});
    coupling::CouplingSettings cs{.superficial_velocity = us, .coupling_interval = 10};
    cs.inlet_ramp_time = ramp;
    SECTION("d af/dt from the solid continuity equation (default)") {
        QuiescentModel model(one_bead(1), QuiescentFluid(grid, media::water(), {1}), media::water(), cs);
        const auto& fl = model.fluid();
        REQUIRE(fl.steps == 0);
        // The first mapping is the fluid's af before the first step.
        CHECK(std::equal(fl.fields().void_fraction.begin(), fl.fields().void_fraction.end(),
                         model.mapping().void_fraction().begin()));
        for (int n = 1; n <= 20; ++n) {
            const double t = model.time();
            model.step();
            REQUIRE(fl.steps == n);
            // Us at the end of the step, on the ramp.
            CHECK(fl.inlet == Approx(us * (t + model.cfd_time_step()) / ramp).epsilon(1e-12));
        }
        // The bead sinks through the still water and the drag holds it back.
        const auto& p = model.particles();
        CHECK(p.velocity[0].z() < 0.0);
        const auto& x = model.exchange();
        CHECK(x.drag_on_particles.z() > 0.0);
        // The sources are the mapping's: af, K = sum beta / V_open, S = sum beta v / V_open, so
        // with u = 0 the fluid felt minus the particle's drag.
        CHECK(std::equal(fl.fields().void_fraction.begin(), fl.fields().void_fraction.end(),
                         model.mapping().void_fraction().begin()));
        CHECK(x.beta_cells == Approx(model.drag_coefficients()[0]).epsilon(1e-12));
        CHECK((x.drag_on_fluid + x.drag_on_particles).norm() <= 1e-12 * x.drag_on_particles.norm());
        // Solid continuity: the rates sum to zero over the column (no solid leaves it).
        double total = 0.0, largest = 0.0;
        for (Index c = 0; c < grid.size(); ++c) {
            total += fl.rate[static_cast<std::size_t>(c)] * grid.open_volume(c);
            largest = std::max(largest, std::abs(fl.rate[static_cast<std::size_t>(c)]));
        }
        CHECK(largest > 0.0);
        CHECK(std::abs(total) <= 1e-12 * largest * grid.total_open_volume());
    }
    SECTION("d af/dt direct and off") {
        cs.void_fraction_rate = coupling::VoidFractionRate::direct;
        QuiescentModel direct(one_bead(1), QuiescentFluid(grid, media::water(), {1}), media::water(), cs);
        cs.void_fraction_rate = coupling::VoidFractionRate::off;
        QuiescentModel off(one_bead(1), QuiescentFluid(grid, media::water(), {1}), media::water(), cs);
        bool moved = false;
        for (int n = 0; n < 40; ++n) {
            const std::vector<double> before = direct.fluid().fields().void_fraction;
            direct.step();
            off.step();
            // (af - af of the fluid's last step) / dt_CFD, in the model's arithmetic.
            const auto& af = direct.fluid().fields().void_fraction;
            for (std::size_t c = 0; c < af.size(); ++c) {
                CHECK(direct.fluid().rate[c] == (af[c] - before[c]) / direct.cfd_time_step());
                moved = moved || af[c] != before[c];
            }
            CHECK(std::all_of(off.fluid().rate.begin(), off.fluid().rate.end(), [](double r) { return r == 0.0; }));
        }
        CHECK(moved);  // the bead crossed a sub-volume point: the rate was exercised
    }
}

TEST_CASE("the model refuses a fluid solver of another medium, or on other threads than the DEM") {
    const fluid::Grid grid(column, {4, 4, 12});
    const coupling::CouplingSettings cs{.superficial_velocity = 0.01, .coupling_interval = 10};
    CHECK_THROWS_WITH(QuiescentModel(one_bead(1), QuiescentFluid(grid, media::air(), {1}), media::water(), cs),
                      Catch::Contains("density 1.2 kg/m^3 and viscosity 1.9e-05 Pa s are not those of the medium "
                                      "water (1000 kg/m^3, 0.001 Pa s)") &&
                          Catch::Contains("make_vans_piso"));
    CHECK_THROWS_WITH(QuiescentModel(one_bead(1), QuiescentFluid(grid, media::water(), {2}), media::water(), cs),
                      Catch::Contains("the fluid solver runs on 2 threads and the DEM on 1") &&
                          Catch::Contains("same execution context"));
    using Model = cpl_test::Model<coupling::drag::DiFelice>;
    CHECK_THROWS_WITH(Model(one_bead(1), fluid::make_vans_piso(grid, media::water(), {.execution = {2}}),
                            media::water(), cs),
                      Catch::Contains("runs on 2 threads and the DEM on 1"));
    CHECK_THROWS_WITH(Model(one_bead(2), fluid::make_vans_piso(grid, media::custom(998.0, 1e-3)), media::water(), cs),
                      Catch::Contains("density 998"));
    // The same context in both: accepted; the mapping shares it.
    Model same(one_bead(2), fluid::make_vans_piso(grid, media::water(), {.execution = {2}}), media::water(), cs);
    CHECK(same.mapping().threads() == 2);
    CHECK(same.fluid().execution().threads == 2);
}
