#include "io_test_util.hpp"
#include <catch2/catch.hpp>
#include <grainflow/dem/species.hpp>
#include <grainflow/io/packing_csv.hpp>
#include <chrono>
#include <cmath>
#include <filesystem>

using namespace grainflow;
namespace fs = std::filesystem;

namespace {
using grainflow::testing::scratch;
const auto column = geometry::Column::cylinder(0.14, 0.45);
#ifdef NDEBUG
constexpr double time_factor = 1.0;
#else
constexpr double time_factor = 20.0;  // Debug and sanitizer builds: timings are not meaningful
#endif

/// A simple cubic lattice of spheres touching with a small overlap, inside the cylinder.
io::Packing lattice(double r, double gap, std::size_t max_count) {
    io::Packing k;
    const double a = 2.0 * r + gap;
    for (double z = r; z <= 0.45 - r && k.size() < max_count; z += a)
        for (double y = -0.07 + r; y <= 0.07 - r && k.size() < max_count; y += a)
            for (double x = -0.07 + r; x <= 0.07 - r && k.size() < max_count; x += a)
                if (std::hypot(x, y) <= 0.07 - r) k.push_back({x, y, z}, r, std::uint32_t(k.size() % 2));
    return k;
}
}  // namespace

TEST_CASE("packing csv: round trip with full precision, with and without species") {
    const auto dir = scratch("csv");
    particles::ParticleSet p;
    p.add({0.01, -0.02, 0.1 / 3.0}, 1.5e-3, 2230, 0);
    p.add({-0.03, 0.0, 0.2 + 1e-17}, 2e-3 + 1e-19, 2230, 1);
    p.add({0.0, 0.0, 0.3}, 1.0 / 700.0, 2230, 1);
    io::write_packing_csv(dir / "packing.csv", p);
    CHECK(io::read_file(dir / "packing.csv").substr(0, 21) == "x,y,z,radius,species\n");
    auto k = io::read_packing_csv(dir / "packing.csv", column);
    REQUIRE(k.size() == 3);
    CHECK(k.has_species);
    for (std::size_t i = 0; i < 3; ++i) {
        CHECK(k.position[i] == p.position[i]);
        CHECK(k.radius[i] == p.radius[i]);
        CHECK(k.species[i] == p.species[i]);
    }
    CHECK(k.line == std::vector<std::size_t>{2, 3, 4});

    io::write_packing_csv(dir / "plain.csv", p, false);
    auto plain = io::read_packing_csv(dir / "plain.csv", column);
    CHECK_FALSE(plain.has_species);
    CHECK(plain.species == std::vector<std::uint32_t>{0, 0, 0});

    // Comments, blank lines, spaces, CRLF and a leading '+' are accepted.
    auto c = io::parse_packing_csv("# converted dump\r\n x , y , z , radius \r\n\r\n+0.0,0,0.01,1e-3\r\n", column);
    CHECK(c.size() == 1);
    CHECK(c.line[0] == 4);

    dem::SpeciesTable<> table({particles::Material{}, particles::Material{.density = 2500.0}});
    auto set = io::make_particles(k, table);
    CHECK(set.size() == 3);
    CHECK(set.mass[1] == Approx(2500.0 * sphere_volume(p.radius[1])));
    dem::SpeciesTable<> one({particles::Material{}});
    CHECK_THROWS_WITH(io::make_particles(k, one), Catch::Contains("species = 1 is out of range"));
}

TEST_CASE("packing csv: each validation error fires and names the line, the value and the range") {
    struct Case {
        std::string text, message;
    };
    const std::vector<Case> cases{
        {"", "the file is empty"},
        {"x,y,z,radius\n", "has a header but no particles"},
        {"x,y,z,r\n0,0,0.1,1e-3\n", "line 1: the header 'x,y,z,r' is not 'x,y,z,radius'"},
        {"0,0,0.1,1e-3\n", "line 1: the header '0,0,0.1,1e-3' is not"},
        {"x,y,z,radius\n0,0,0.1\n", "line 2: 3 fields where the header has 4"},
        {"x,y,z,radius\n0,0,0.1,1e-3\n0,abc,0.2,1e-3\n", "line 3: y = 'abc' is not a number"},
        {"x,y,z,radius\n0,0,0.1,1.5mm\n", "line 2: radius = '1.5mm' is not a number"},
        {"x,y,z,radius\n0,0,,1e-3\n", "line 2: z = '' is not a number"},
        {"x,y,z,radius\n0,nan,0.1,1e-3\n", "line 2: y = nan is not finite"},
        {"x,y,z,radius\n0,0,inf,1e-3\n", "line 2: z = inf is not finite"},
        {"x,y,z,radius\n0,0,0.1,0\n", "line 2: radius = 0 is out of range: it must be > 0"},
        {"x,y,z,radius\n0,0,0.1,-1e-3\n", "line 2: radius = -1e-3 is out of range: it must be > 0"},
        {"x,y,z,radius,species\n0,0,0.1,1e-3,-1\n", "line 2: species = '-1' is not a species index"},
        {"x,y,z,radius,species\n0,0,0.1,1e-3,2\n", "line 2: species = 2 is out of range: it must lie in [0, 1]"},
        {"x,y,z,radius\n0,0,0.1,1e-3\n0.0695,0,0.2,1e-3\n",
         "line 3: the particle at (x, y, z) = (0.0695, 0, 0.2) with radius 0.001 is outside the column (cylinder D "
         "0.14 m x H 0.45 m): its distance from the axis sqrt(x^2 + y^2) = 0.0695 m must lie in [0, 0.06905] m"},
        {"x,y,z,radius\n0,0,-0.01,1e-3\n", "line 2: the particle at (x, y, z) = (0, 0, -0.01)"},
        {"x,y,z,radius\n0,0,-0.01,1e-3\n", "its z = -0.01 m must lie in [0.00095, 0.44905] m"},
        {"x,y,z,radius\n0,0,0.46,1e-3\n", "its z = 0.46 m must lie in"},
        {"x,y,z,radius\n0,0,0.1,1e-3\n0,0,0.1019,1e-3\n",
         "line 2 and line 3: the particles at (0, 0, 0.1) and (0, 0, 0.1019) overlap by 0.0001 m = 10% of the "
         "smaller radius 0.001 m; at most 5% (PackingImport::overlap_tolerance = 0.05) is allowed"},
    };
    for (const auto& c : cases) {
        INFO(c.text);
        io::PackingImport opt;
        opt.species_count = 2;
        CHECK_THROWS_AS(io::parse_packing_csv(c.text, column, opt, "bed.csv"), grainflow::error);
        CHECK_THROWS_WITH(io::parse_packing_csv(c.text, column, opt, "bed.csv"),
                          Catch::StartsWith("bed.csv") && Catch::Contains(c.message));
    }
    // Box columns name the coordinate.
    const auto box = geometry::Column::box(0.1, 0.02, 0.5);
    CHECK_THROWS_WITH(io::parse_packing_csv("x,y,z,radius\n0,0.0195,0.1,1e-3\n", box),
                      Catch::Contains("its y = 0.0195 m must lie in [-0.00905, 0.00905] m"));
    CHECK_THROWS_WITH(io::parse_packing_csv("x,y,z,radius\n-0.06,0,0.1,1e-3\n", box),
                      Catch::Contains("its x = -0.06 m must lie in [-0.04905, 0.04905] m"));
    // Within the tolerances: a 4% overlap and a 4% wall penetration pass.
    CHECK_NOTHROW(io::parse_packing_csv("x,y,z,radius\n0,0,0.1,1e-3\n0,0,0.10196,1e-3\n0,0,0.00096,1e-3\n", column));
    // A looser tolerance accepts a 10% overlap.
    CHECK_NOTHROW(io::parse_packing_csv("x,y,z,radius\n0,0,0.1,1e-3\n0,0,0.1019,1e-3\n", column,
                                        {.overlap_tolerance = 0.2}));
    // Several overlapping pairs: the count and the worst are reported.
    CHECK_THROWS_WITH(io::parse_packing_csv("x,y,z,radius\n0,0,0.1,1e-3\n0,0,0.1019,1e-3\n0.01,0,0.1,1e-3\n0.01,0,"
                                            "0.1,1e-3\n",
                                            column, {}, "bed.csv"),
                      Catch::Contains("In all 2 pairs overlap") && Catch::Contains("the worst (bed.csv line 4 and "
                                                                                   "bed.csv line 5) by 200%"));
}

TEST_CASE("packing csv: 50k particles are checked for overlaps in well under a second") {
    auto k = lattice(1.5e-3, -2e-5, 50000);  // neighbours overlap by 2e-5 m = 1.3 % of r
    REQUIRE(k.size() == 50000);
    const auto t0 = std::chrono::steady_clock::now();
    io::check_packing(k, column);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    CHECK(seconds < 0.5 * time_factor);
    // One pushed particle among them is found.
    k.position[31234] = k.position[31235] + Vec3(0.0, 0.0, 1e-3);
    CHECK_THROWS_WITH(io::check_packing(k, column, {}, "big"), Catch::Contains("particle 31234"));
    // The text round trip parses 50k lines fast too.
    k = lattice(1.5e-3, -2e-5, 50000);
    const auto t1 = std::chrono::steady_clock::now();
    auto back = io::parse_packing_csv(io::packing_csv_text(k), column);
    const double parse_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
    CHECK(back.size() == 50000);
    CHECK(back.position[49999] == k.position[49999]);
    CHECK(parse_seconds < 1.0 * time_factor);
}

TEST_CASE("packing csv: read straight into particles of one density") {
    const auto dir = scratch("csv_density");
    io::write_file_atomically(dir / "p.csv", "x,y,z,radius,species\n0,0,0.01,1e-3,1\n0,0,0.02,2e-3,0\n");
    particles::ParticleSet p = io::read_packing_csv(dir / "p.csv", column, 2500.0);
    REQUIRE(p.size() == 2);
    CHECK(p.species[0] == 1);
    CHECK(p.mass[1] == Approx(2500.0 * sphere_volume(2e-3)));
    CHECK_THROWS_WITH(io::read_packing_csv(dir / "p.csv", column, -1.0), Catch::Contains("particle density = -1"));
}
