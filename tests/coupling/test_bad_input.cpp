// Bad input to the coupled model and to the water_bed program is refused with a clear message
// before anything is written; and the model's template slots accept exactly the right types.
#include <catch2/catch.hpp>
#include "coupling_test_util.hpp"
#include "program_run.hpp"
#include <grainflow/io/packing_csv.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

using namespace grainflow;
namespace fs = std::filesystem;

// ---- compile time: the model composes with every closure and scheme, and only with closures --
namespace {
template <class Drag, class Scheme>
concept composes = requires {
    typename coupling::CfdDem<fluid::VansPiso<>, dem::HertzMindlin, dem::rolling::ConstantTorque, Drag, Scheme>;
};
/// Looks like a closure but its beta may throw: not a DragClosure (the coupling's loops are noexcept).
struct ThrowingDrag {
    static constexpr std::string_view name = "throwing";
    double beta(const media::Fluid&, double, double, double) const { return 1.0; }
    Vec3 force(const media::Fluid&, double, double, const Vec3& s) const { return s; }
};
/// A closure without a name.
struct NamelessDrag {
    double beta(const media::Fluid&, double, double, double) const noexcept { return 1.0; }
    Vec3 force(const media::Fluid&, double, double, const Vec3& s) const noexcept { return s; }
};
}  // namespace
static_assert(composes<coupling::drag::DiFelice, coupling::void_fraction::Divided>);
static_assert(composes<coupling::drag::DiFelice, coupling::void_fraction::Centre>);
static_assert(composes<coupling::drag::ErgunWenYu, coupling::void_fraction::Divided>);
static_assert(composes<coupling::drag::ErgunWenYu, coupling::void_fraction::Centre>);
static_assert(!composes<int, coupling::void_fraction::Divided>);
static_assert(!composes<ThrowingDrag, coupling::void_fraction::Divided>);
static_assert(!composes<NamelessDrag, coupling::void_fraction::Divided>);
static_assert(!composes<coupling::void_fraction::Divided, coupling::void_fraction::Divided>);  // slots swapped
static_assert(!composes<coupling::drag::DiFelice, coupling::drag::DiFelice>);
static_assert(std::is_constructible_v<cpl_test::Model<coupling::drag::DiFelice>, dem::DemSolver<>, fluid::VansPiso<>,
                                      media::Fluid, coupling::CouplingSettings>);
// The fluid is built outside: a grid alone is no longer a fluid.
static_assert(!std::is_constructible_v<cpl_test::Model<coupling::drag::DiFelice>, dem::DemSolver<>, fluid::Grid,
                                       media::Fluid, coupling::CouplingSettings>);

// ---- the library ---------------------------------------------------------------------------
namespace {
cpl_test::Model<coupling::drag::DiFelice> model_with(coupling::CouplingSettings cs, const Vec3& x = {0, 0, 0.05}) {
    const auto col = geometry::Column::cylinder(0.03, 0.1);
    particles::ParticleSet p;
    p.add(x, 1.5e-3, 2230.0, 0);
    auto species = cpl_test::one_species(p);
    dem::DemSolver<> dem(std::move(p), species, col, {});
    return {std::move(dem), fluid::make_vans_piso(fluid::Grid(col, {6, 6, 20}), media::water()), media::water(), cs};
}
}  // namespace

TEST_CASE("bad input to the model: negative Us, a coupling interval of 0, Us changed to a negative value") {
    CHECK_THROWS_WITH(model_with({-0.01, 40}), Catch::Contains("superficial velocity"));
    CHECK_THROWS_WITH(model_with({0.01, 0}), Catch::Contains("coupling interval = 0"));
    CHECK_THROWS_WITH(model_with({0.01, -3}), Catch::Contains("coupling interval"));
    auto m = model_with({0.01, 40});
    CHECK_THROWS_WITH(m.set_superficial_velocity(-1.0), Catch::Contains("superficial velocity"));
}

// ---- the program ---------------------------------------------------------------------------
namespace {
void check_refused(const std::string& args, const std::vector<std::string>& mentions) {
    const fs::path out = fs::temp_directory_path() / ("grainflow_cpl_bad_input_out_" + std::to_string(::getpid()));
    fs::remove_all(out);
    const auto r = cpl_test::run_example("water_bed", fmt::format("{} --out \"{}\"", args, out.string()));
    INFO("water_bed " << args << "\nstderr: " << r.err);
    CHECK(r.code != 0);
    for (const auto& m : mentions) CHECK_THAT(r.err, Catch::Contains(m, Catch::CaseSensitive::No));
    CHECK_FALSE(fs::exists(out));  // nothing written before the input is checked
    fs::remove_all(out);
}
}  // namespace

TEST_CASE("bad input to water_bed: each refused with the option and value named, no output left behind") {
    // Every kind of option (number, integer, list, choice, text, flag), out of range, malformed,
    // unknown or inconsistent with another: a non-zero exit, a message naming the option, the
    // value and what is allowed, and no output directory.
    struct Case {
        std::string args;
        std::vector<std::string> mentions;
    };
    const std::vector<Case> table{
        {"--us -0.1", {"--us", "-0.1", "[0, 100]"}},
        {"--us-over-umf -2", {"--us-over-umf", "-2"}},
        {"--us-over-umf fast", {"--us-over-umf", "fast", "not a finite number"}},
        {"--coupling-interval 0", {"--coupling-interval", "0", "[1, 1e+05]"}},
        {"--coupling-interval 2.5", {"--coupling-interval", "2.5", "integer"}},
        {"--drag stokes", {"--drag", "stokes", "difelice"}},
        {"--void-fraction smooth", {"--void-fraction", "smooth", "divided"}},
        {"--end-time 0", {"--end-time", "0"}},
        {"--end-time", {"--end-time", "needs a value"}},
        {"--dt-dem 5e-4", {"0.0005", "Rayleigh", "--dt-dem"}},
        {"--dt-dem -1e-6", {"--dt-dem", "-1e-6", "(0, 0.001]"}},
        {"--restitution 1.5", {"--restitution", "1.5", "(0, 1]"}},
        {"--poisson-ratio 0.7", {"--poisson-ratio", "0.7"}},
        {"--youngs-modulus 0", {"--youngs-modulus", "0"}},
        {"--density -2230", {"--density", "-2230"}},
        {"--friction nan", {"--friction", "nan"}},
        {"--rho-f 3000", {"--rho-f", "3000", "float"}},
        {"--mu-f 0", {"--mu-f", "0"}},
        {"--d-small 0.005", {"--d-small", "0.005", "--d-large"}},
        {"--mass-small 0 --mass-large 0", {"--mass-small", "empty"}},
        {"--cells 3,3", {"--cells", "exactly 3"}},
        {"--cells 2,10,10", {"--cells", "2"}},
        {"--threads -1", {"--threads", "-1"}},
        {"--column box:0.1,0.1", {"--column", "three lengths"}},
        {"--column sphere", {"--column", "sphere"}},
        {"--analyse-every 2 --end-time 1", {"--analyse-every", "2", "--end-time"}},
        {"--average-from 5 --end-time 1", {"--average-from", "5"}},
        {"--lacey-cells 0.005,0", {"--lacey-cells", "0"}},
        {"--pdf-bins 0", {"--pdf-bins", "0"}},
        {"--checkpoint-every -1", {"--checkpoint-every", "-1"}},
        {"--restart /nonexistent/checkpoint.h5", {"--restart", "/nonexistent/checkpoint.h5", "no such file"}},
        {"--end-tme 1", {"unknown option --end-tme", "did you mean --end-time"}},
        {"--no-analyse=maybe", {"--no-analyse", "flag"}},
        {"--us 0.1 --us 0.2", {"--us", "twice"}},
        {"stray", {"stray", "--name value"}},
    };
    for (const auto& c : table) check_refused(c.args, c.mentions);

    // A packing that does not fit the column: settled in a wider column than the default 0.05 m.
    const fs::path csv = fs::temp_directory_path() / ("grainflow_cpl_wide_packing_" + std::to_string(::getpid()) + ".csv");
    particles::ParticleSet p;
    p.add({0.0, 0.0, 0.01}, 1.5e-3, 2230.0, 0);
    p.add({0.04, 0.0, 0.01}, 1.5e-3, 2230.0, 0);  // 40 mm off the axis of a 50 mm column
    io::write_packing_csv(csv, p);
    std::string packing = "--packing \"";
    packing.append(csv.string()).append("\"");
    check_refused(packing, {"column"});
    // And one sticking out of the top of a short column.
    check_refused(packing + " --column-diameter 0.1 --column-height 0.005", {"column"});
    fs::remove(csv);
}
