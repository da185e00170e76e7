#include <catch2/catch.hpp>
#include <grainflow/app/options.hpp>
#include <string>
#include <vector>

using namespace grainflow;

namespace {
app::Options make() {
    app::Options o{"water_bed", "test program"};
    o.add_double("dt", 5e-6, "DEM time step [s]", {.min = 0.0, .min_open = true, .max = 1e-3});
    o.add_double("end-time", 20.0, "end time [s]", {.min = 0.0, .min_open = true});
    o.add_int("seed", 42, "random seed", {.min = 0});
    o.add_int("threads", 1, "threads", {.min = 1, .max = 256});
    o.add_string("out", "out/water", "output directory");
    o.add_string("column", "cylinder:0.14,0.45", "column, cylinder:D,H or box:LX,LY,LZ");
    o.add_choice("drag", "di_felice", {"di_felice", "ergun_wen_yu"}, "drag closure");
    o.add_flag("quiet", "print nothing");
    o.add_int_list("cells", {37, 39, 105}, "cells in x,y,z", {.min = 1}, 3);
    o.add_double_list("times", {0.5, 1.0}, "output times", {.min = 0.0});
    app::add_material_options(o);
    return o;
}
bool parse(app::Options& o, std::vector<std::string_view> args) { return o.parse(args); }
}  // namespace

TEST_CASE("options: parsed values") {
    auto o = make();
    REQUIRE(parse(o, {"--dt", "1e-5", "--seed=7", "--drag", "ergun_wen_yu", "--quiet", "--cells", "10,20,30",
                      "--out", "x/y", "--times=0,0.25,3", "--column", "box:0.1,0.02,0.5"}));
    CHECK(o.real("dt") == 1e-5);
    CHECK(o.integer("seed") == 7);
    CHECK(o.integer("threads") == 1);
    CHECK_FALSE(o.given("threads"));
    CHECK(o.given("seed"));
    CHECK(o.text("drag") == "ergun_wen_yu");
    CHECK(o.flag("quiet"));
    CHECK(o.int_list("cells") == std::vector<std::int64_t>{10, 20, 30});
    CHECK(o.real_list("times") == std::vector<double>{0.0, 0.25, 3.0});
    CHECK(o.text("out") == "x/y");
    CHECK(o.text("column") == "box:0.1,0.02,0.5");
    CHECK(o.real("end-time") == 20.0);
    auto m = app::material_from(o);
    CHECK(m.youngs_modulus == 1e7);
    CHECK(m.poisson_ratio == 0.3);
    CHECK(m.restitution == 0.6);
    CHECK(m.friction == 0.3);
    CHECK(m.rolling_friction == 0.002);
    CHECK(m.density == 2230.0);
    const auto vals = o.values();
    CHECK(vals.front().first == "dt");
    CHECK(vals.front().second == "1e-05");
    CHECK(vals[1].second == "20");
}

TEST_CASE("options: material block fills a Material") {
    auto o = make();
    REQUIRE(parse(o, {"--youngs-modulus", "5e6", "--restitution", "0.9", "--density", "2500", "--friction", "0.5",
                      "--rolling-friction", "0", "--poisson-ratio", "0.25"}));
    auto m = app::material_from(o);
    CHECK(m.youngs_modulus == 5e6);
    CHECK(m.restitution == 0.9);
    CHECK(m.density == 2500.0);
    CHECK(m.friction == 0.5);
    CHECK(m.rolling_friction == 0.0);
    CHECK(m.poisson_ratio == 0.25);
}

TEST_CASE("options: out-of-range values name the option, the value and the range") {
    struct Case {
        std::vector<std::string_view> args;
        std::string message;
    };
    const std::vector<Case> cases{
        {{"--dt", "0"}, "option --dt = 0 is out of range: it must lie in (0, 0.001]"},
        {{"--dt", "-1e-6"}, "option --dt = -1e-6 is out of range: it must lie in (0, 0.001]"},
        {{"--threads", "0"}, "option --threads = 0 is out of range: it must lie in [1, 256]"},
        {{"--restitution", "1.5"}, "option --restitution = 1.5 is out of range: it must lie in (0, 1]"},
        {{"--restitution", "0"}, "option --restitution = 0 is out of range"},
        {{"--density", "-2230"}, "option --density = -2230 is out of range: it must lie in (0, 1e+05]"},
        {{"--poisson-ratio", "0.6"}, "option --poisson-ratio = 0.6 is out of range: it must lie in (-1, 0.5]"},
        {{"--cells", "10,0,30"}, "option --cells value 2 = 0 is out of range: it must lie in [1, inf)"},
        {{"--cells", "10,20"}, "option --cells = '10,20' has 2 values; it needs exactly 3"},
        {{"--times", "1,-1"}, "option --times value 2 = -1 is out of range"},
        {{"--drag", "stokes"}, "option --drag = 'stokes' is not allowed: it must be one of di_felice, ergun_wen_yu"},
    };
    for (const auto& c : cases) {
        auto o = make();
        INFO(c.args[0] << " " << c.args[1]);
        CHECK_THROWS_AS(parse(o, c.args), grainflow::error);
        CHECK_THROWS_WITH(parse(o, c.args), Catch::Contains(c.message));
    }
}

TEST_CASE("options: malformed numbers, missing values, duplicates and stray arguments are errors") {
    struct Case {
        std::vector<std::string_view> args;
        std::string message;
    };
    const std::vector<Case> cases{
        {{"--dt", "abc"}, "option --dt = 'abc' is not a finite number"},
        {{"--dt", "1e-5x"}, "option --dt = '1e-5x' is not a finite number"},
        {{"--dt", "nan"}, "option --dt = 'nan' is not a finite number"},
        {{"--dt", "inf"}, "option --dt = 'inf' is not a finite number"},
        {{"--dt="}, "option --dt = '' is not a finite number"},
        {{"--seed", "4.5"}, "option --seed = '4.5' is not an integer"},
        {{"--cells", "10,x,3"}, "option --cells value 2 = 'x' is not an integer"},
        {{"--dt"}, "option --dt needs a value (<number>)"},
        {{"--dt", "--seed", "3"}, "option --dt needs a value"},
        {{"--seed", "1", "--seed", "2"}, "option --seed is given twice"},
        {{"seed", "1"}, "unexpected argument 'seed'"},
        {{"--quiet=maybe"}, "option --quiet is a flag"},
    };
    for (const auto& c : cases) {
        auto o = make();
        INFO(c.args[0]);
        CHECK_THROWS_WITH(parse(o, c.args), Catch::Contains(c.message));
    }
    auto o = make();
    REQUIRE(parse(o, {"--seed", "1e3"}));  // integral values in number form are accepted
    CHECK(o.integer("seed") == 1000);
}

TEST_CASE("options: an unknown option is rejected with the closest valid name") {
    auto o = make();
    CHECK(app::edit_distance("kitten", "sitting") == 3);
    CHECK_THROWS_WITH(parse(o, {"--tread", "2"}), Catch::Contains("unknown option --tread; did you mean --threads?"));
    CHECK_THROWS_WITH(parse(o, {"--restitusion", "0.5"}), Catch::Contains("did you mean --restitution?"));
    CHECK_THROWS_WITH(parse(o, {"--youngs_modulus=1e7"}), Catch::Contains("did you mean --youngs-modulus?"));
    CHECK_THROWS_WITH(parse(o, {"--endtime", "3"}), Catch::Contains("did you mean --end-time?"));
    CHECK_THROWS_WITH(parse(o, {"--hlep"}), Catch::Contains("did you mean --help?"));
}

TEST_CASE("options: help lists every option with default and range and run_program maps errors to exit 2") {
    auto o = make();
    const std::string h = o.help();
    CHECK_THAT(h, Catch::Contains("usage: water_bed"));
    CHECK_THAT(h, Catch::Contains("--dt <number>"));
    CHECK_THAT(h, Catch::Contains("(default: 5e-06) (range: (0, 0.001])"));
    CHECK_THAT(h, Catch::Contains("--drag <di_felice|ergun_wen_yu>"));
    CHECK_THAT(h, Catch::Contains("--youngs-modulus"));
    CHECK_THAT(h, Catch::Contains("--cells"));
    CHECK_THAT(h, Catch::Contains("--quiet"));
    CHECK_FALSE(parse(o, {"--help"}));

    const char* argv_bad[] = {"water_bed", "--dt", "-1"};
    const int rc = app::run_program(3, const_cast<char**>(argv_bad), [](int argc, char** argv) {
        auto opt = make();
        if (!opt.parse(argc, argv)) return 0;
        return 0;
    });
    CHECK(rc == 2);
    const char* argv_ok[] = {"water_bed", "--dt", "1e-6"};
    const int rc_ok = app::run_program(3, const_cast<char**>(argv_ok), [](int argc, char** argv) {
        auto opt = make();
        if (!opt.parse(argc, argv)) return 0;
        return opt.real("dt") == 1e-6 ? 0 : 1;
    });
    CHECK(rc_ok == 0);
}

TEST_CASE("options: declaration mistakes are caught") {
    app::Options o{"p"};
    CHECK_THROWS_WITH(o.add_double("dt", -1.0, "x", {.min = 0.0}), Catch::Contains("default -1 lies outside"));
    o.add_int("n", 1, "x");
    CHECK_THROWS_WITH(o.add_int("n", 1, "x"), Catch::Contains("declared twice"));
    CHECK_THROWS_WITH(o.real("n"), Catch::Contains("declared as an integer"));
    CHECK_THROWS_WITH(o.real("m"), Catch::Contains("never declared"));
}
