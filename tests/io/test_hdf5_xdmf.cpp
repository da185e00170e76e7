#include "io_test_util.hpp"
#include <catch2/catch.hpp>
#include <grainflow/io/hdf5.hpp>
#include <grainflow/io/xdmf.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>

using namespace grainflow;
namespace fs = std::filesystem;

namespace {
using grainflow::testing::scratch;

particles::ParticleSet some_particles(std::size_t n, double shift = 0.0) {
    particles::ParticleSet p;
    for (std::size_t i = 0; i < n; ++i) {
        p.add({0.01 * double(i), 0.002 * double(i % 7), 0.05 + shift}, 1.5e-3 + 1e-4 * double(i % 3), 2230.0,
              std::uint32_t(i % 2), {0.1 * double(i), 0.0, -1.0}, {0.0, double(i), 0.0});
        p.force.back() = {1.0, 2.0, 3.0 + double(i)};
        p.coordination_number.back() = std::uint32_t(i % 5);
    }
    return p;
}

struct Reference {
    std::string file, path, dims;
};

/// Parses `xdmf` with python3's XML parser; returns every HDF reference (file:path and Dimensions)
/// and the Time values. Empty optional when python3 is missing.
std::optional<std::pair<std::vector<Reference>, std::vector<double>>> parse_with_python(const fs::path& xdmf) {
    if (std::system("python3 -c 'import xml.etree.ElementTree' > /dev/null 2>&1") != 0) return std::nullopt;
    const fs::path out = fs::path(xdmf).replace_extension(".refs");
    const fs::path script = fs::path(xdmf).replace_extension(".py");
    std::ofstream(script) << R"(import sys, xml.etree.ElementTree as ET
root = ET.parse(sys.argv[1]).getroot()
assert root.tag == 'Xdmf', root.tag
dom = root.find('Domain')
coll = dom.find('Grid')
assert coll.get('GridType') == 'Collection' and coll.get('CollectionType') == 'Temporal'
with open(sys.argv[2], 'w') as out:
    for g in coll.findall('Grid'):
        out.write('T %s\n' % g.find('Time').get('Value'))
        topo = g.find('Topology')
        assert topo.get('TopologyType') in ('Polyvertex', '3DCoRectMesh')
        for item in g.iter('DataItem'):
            if item.get('Format') == 'HDF':
                f, p = item.text.strip().split(':', 1)
                out.write('R %s %s %s\n' % (f, p, item.get('Dimensions').replace(' ', 'x')))
)";
    const std::string cmd = "python3 '" + script.string() + "' '" + xdmf.string() + "' '" + out.string() + "'";
    REQUIRE(std::system(cmd.c_str()) == 0);
    std::vector<Reference> refs;
    std::vector<double> times;
    std::ifstream is(out);
    std::string tag;
    while (is >> tag) {
        if (tag == "T") {
            double t;
            is >> t;
            times.push_back(t);
        } else {
            Reference r;
            is >> r.file >> r.path >> r.dims;
            refs.push_back(r);
        }
    }
    return std::make_pair(refs, times);
}

/// Every reference names an existing dataset of the stated shape.
void check_references(const fs::path& dir, const std::vector<Reference>& refs) {
    REQUIRE_FALSE(refs.empty());
    for (const auto& r : refs) {
        INFO(r.file << ":" << r.path);
        auto f = io::h5::File::open(dir / r.file);
        const auto slash = r.path.rfind('/');
        const std::string group = r.path.substr(1, slash == 0 ? 0 : slash - 1);
        const std::string name = r.path.substr(slash + 1);
        const auto dims = group.empty() ? f.dims(name) : f.open_group(group).dims(name);
        std::string d;
        for (std::size_t i = 0; i < dims.size(); ++i) {
            if (i) d += "x";
            d += std::to_string(dims[i]);
        }
        CHECK(d == r.dims);
    }
}
}  // namespace

TEST_CASE("hdf5: 1-D and 2-D round trips of double, uint32, uint64 and attributes") {
    const auto dir = scratch("h5");
    const std::vector<double> d{1.0, -2.5, 1e-300, 0.1 + 0.2, 6.0, 7.0};
    const std::vector<std::uint32_t> u32{0, 1, 4294967295u};
    const std::vector<std::uint64_t> u64{0, 18446744073709551615ull, 42};
    {
        auto f = io::h5::File::create(dir / "a.h5");
        f.write("d1", d);
        f.write("d2", d, {2, 3});
        auto g = f.create_group("state");
        g.write("u32", u32);
        g.write("u64", u64);
        g.write("empty", std::vector<double>{});
        g.write_vec3("v", std::vector<Vec3>{{1, 2, 3}, {4, 5, 6}});
        g.set_attribute("time", 0.125);
        g.set_attribute("step", std::uint64_t{123456789012345ull});
        g.set_attribute("count", std::int64_t{-7});
        g.set_attribute("name", "water_bed");
        g.set_attribute("time", 0.25);  // replaced
        f.close();
    }
    auto f = io::h5::File::open(dir / "a.h5");
    CHECK(f.read<double>("d1") == d);
    CHECK(f.dims("d2") == io::h5::Dims{2, 3});
    CHECK(f.read<double>("d2") == d);
    auto g = f.open_group("state");
    CHECK(g.read<std::uint32_t>("u32") == u32);
    CHECK(g.read<std::uint64_t>("u64") == u64);
    CHECK(g.read<double>("empty").empty());
    const auto v = g.read_vec3("v");
    REQUIRE(v.size() == 2);
    CHECK(v[1] == Vec3(4, 5, 6));
    CHECK(g.attribute<double>("time") == 0.25);
    CHECK(g.attribute<std::uint64_t>("step") == 123456789012345ull);
    CHECK(g.attribute<std::int64_t>("count") == -7);
    CHECK(g.attribute<std::string>("name") == "water_bed");
    CHECK(f.children() == std::vector<std::string>{"d1", "d2", "state"});
    CHECK(f.is_group("state"));
    CHECK_FALSE(f.is_group("d1"));
}

TEST_CASE("hdf5: errors name the file and the dataset and are not printed by HDF5") {
    const auto dir = scratch("h5err");
    CHECK_THROWS_WITH(io::h5::File::open(dir / "missing.h5"), Catch::Contains("missing.h5") && Catch::Contains("does not exist"));
    std::ofstream(dir / "not.h5") << "plain text";
    CHECK_THROWS_WITH(io::h5::File::open(dir / "not.h5"), Catch::Contains("HDF5: cannot open the file in file '") &&
                                                              Catch::Contains("not.h5"));
    CHECK_FALSE(io::h5::File::is_hdf5(dir / "not.h5"));
    {
        auto f = io::h5::File::create(dir / "b.h5");
        f.write("x", std::vector<double>{1, 2});
        CHECK_THROWS_WITH(f.read<std::uint64_t>("x"),
                          Catch::Contains("dataset '/x'") && Catch::Contains("holds float64 but uint64"));
        CHECK_THROWS_WITH(f.read<double>("y"), Catch::Contains("has no dataset '/y'") && Catch::Contains("b.h5"));
        CHECK_THROWS_WITH(f.open_group("g"), Catch::Contains("has no group '/g'"));
        CHECK_THROWS_WITH(f.attribute<double>("t"), Catch::Contains("has no attribute 't'"));
        CHECK_THROWS_WITH(f.write("z", std::vector<double>{1, 2, 3}, {2, 2}), Catch::Contains("do not fill"));
        f.create_group("g");
        CHECK_THROWS_WITH(f.create_group("g"), Catch::Contains("cannot create group '/g'") && Catch::Contains("b.h5"));
    }
    auto r = io::h5::File::open(dir / "b.h5");
    CHECK_THROWS_WITH(r.write("w", std::vector<double>{1}), Catch::Contains("create dataset '/w'"));
}

TEST_CASE("xdmf: particle series parses, references existing datasets and reads back") {
    const auto dir = scratch("xdmf_particles");
    auto p = some_particles(10);
    std::vector<double> extra(10, 3.5);
    {
        io::ParticleSeries s{dir / "particles"};
        s.write(0.0, p);
        p.position[3].z() = 0.3;
        s.write(0.5, p, {io::NamedArray::scalar("pressure", extra), io::NamedArray::vec3("fluid_force", p.velocity)});
        CHECK(s.size() == 2);
        CHECK_THROWS_WITH(s.write(0.5, p), Catch::Contains("is not after the last one"));
        CHECK_THROWS_WITH(s.write(0.7, p, {io::NamedArray::scalar("short", std::span(extra).first(3))}),
                          Catch::Contains("array 'short' has 3 values but 10 x 1 = 10 are needed"));
        CHECK_THROWS_WITH(s.write(0.7, p, {io::NamedArray::scalar("id", extra)}), Catch::Contains("'id' is taken"));
    }
    auto f = io::h5::File::open(dir / "particles.h5");
    auto g = f.open_group("snapshot_000001");
    CHECK(g.attribute<double>("time") == 0.5);
    CHECK(g.read_vec3("position")[3].z() == 0.3);
    CHECK(g.read<std::int64_t>("id")[9] == 9);
    CHECK(g.read<std::uint32_t>("species")[3] == 1);
    CHECK(g.read<double>("diameter")[0] == 2 * 1.5e-3);
    CHECK(g.read_vec3("omega")[4] == Vec3(0, 4, 0));
    CHECK(g.read_vec3("force")[2] == Vec3(1, 2, 5));
    CHECK(g.read<std::uint32_t>("coordination_number")[4] == 4);
    CHECK(g.read<double>("pressure") == extra);
    CHECK(g.read_vec3("fluid_force")[2] == p.velocity[2]);

    auto parsed = parse_with_python(dir / "particles.xdmf");
    if (!parsed) {
        WARN("python3 not found: XDMF not parsed");
        return;
    }
    CHECK(parsed->second == std::vector<double>{0.0, 0.5});
    check_references(dir, parsed->first);
    const std::string text = io::read_file(dir / "particles.xdmf");
    CHECK_THAT(text, Catch::Contains("Name=\"omega\" AttributeType=\"Vector\" Center=\"Node\""));
    CHECK_THAT(text, Catch::Contains("Name=\"coordination_number\" AttributeType=\"Scalar\""));
    CHECK_THAT(text, Catch::Contains("TopologyType=\"Polyvertex\" NumberOfElements=\"10\""));
}

TEST_CASE("xdmf: appending continues a series and drops snapshots after the restart time") {
    const auto dir = scratch("xdmf_append");
    auto p = some_particles(5);
    {
        io::ParticleSeries s{dir / "particles"};
        for (int k = 0; k < 4; ++k) s.write(0.1 * k, p);  // 0, 0.1, 0.2, 0.3
    }
    {
        // Restart from a checkpoint at t = 0.2: the snapshot at 0.3 is dropped, then continued.
        io::ParticleSeries s{dir / "particles", io::SeriesMode::append, 0.2 + 1e-12};
        CHECK(s.times() == std::vector<double>{0.0, 0.1, 0.2});
        auto q = some_particles(7);  // the count may change
        s.write(0.25, q);
        s.write(0.35, q);
        CHECK(s.size() == 5);
    }
    io::ParticleSeries again{dir / "particles", io::SeriesMode::append};
    CHECK(again.times() == std::vector<double>{0.0, 0.1, 0.2, 0.25, 0.35});
    auto parsed = parse_with_python(dir / "particles.xdmf");
    if (parsed) {
        CHECK(parsed->second == std::vector<double>{0.0, 0.1, 0.2, 0.25, 0.35});
        check_references(dir, parsed->first);
    }
    // A fresh (create) series starts over.
    io::ParticleSeries fresh{dir / "particles"};
    CHECK(fresh.size() == 0);
    // Appending to a file of another kind is refused.
    { io::GridSeries grid{dir / "fluid", io::GridSpec{}}; }
    fs::copy_file(dir / "fluid.h5", dir / "wrong.h5");
    CHECK_THROWS_WITH(io::ParticleSeries(dir / "wrong", io::SeriesMode::append),
                      Catch::Contains("is not such a series"));
}

TEST_CASE("xdmf: grid series on a 3DCoRectMesh with scalar and vector cell fields") {
    const auto dir = scratch("xdmf_grid");
    io::GridSpec grid{.origin = {-0.07, -0.07, 0.0}, .spacing = {0.01, 0.01, 0.02}, .cells = {4, 3, 2}};
    const std::size_t n = grid.cell_count();
    std::vector<double> eps(n), u(3 * n), pres(n);
    for (std::size_t c = 0; c < n; ++c) {
        eps[c] = 0.4 + 0.01 * double(c);
        pres[c] = 1000.0 - double(c);
        for (int a = 0; a < 3; ++a) u[3 * c + a] = double(c) + 0.1 * a;
    }
    {
        io::GridSeries s{dir / "fluid", grid};
        s.write(0.0, {io::NamedArray::scalar("void_fraction", eps), io::NamedArray::vector("U", u),
                      io::NamedArray::scalar("p", pres)});
        s.write(0.05, {io::NamedArray::scalar("void_fraction", eps), io::NamedArray::vector("U", u),
                       io::NamedArray::scalar("p", pres)});
        CHECK_THROWS_WITH(s.write(0.1, {io::NamedArray::scalar("p", std::span(pres).first(5))}),
                          Catch::Contains("array 'p' has 5 values but 24 x 1 = 24 are needed"));
        CHECK_THROWS_WITH(s.write(0.1, {io::NamedArray::scalar("p", pres), io::NamedArray::scalar("p", pres)}),
                          Catch::Contains("field 'p' is given twice"));
    }
    {
        io::GridSeries s{dir / "fluid", grid, io::SeriesMode::append};
        s.write(0.1, {io::NamedArray::scalar("void_fraction", eps)});
        CHECK(s.size() == 3);
    }
    auto other = grid;
    other.cells[0] = 5;
    CHECK_THROWS_WITH(io::GridSeries(dir / "fluid", other, io::SeriesMode::append),
                      Catch::Contains("grid of 4 x 3 x 2 cells") && Catch::Contains("not on the grid of 5 x 3 x 2"));
    CHECK_THROWS_WITH(io::GridSeries(dir / "bad", io::GridSpec{.spacing = {0.0, 1.0, 1.0}}),
                      Catch::Contains("grid spacing component 0 = 0"));

    auto f = io::h5::File::open(dir / "fluid.h5");
    auto g = f.open_group("snapshot_000001");
    CHECK(g.dims("U") == io::h5::Dims{2, 3, 4, 3});
    CHECK(g.dims("void_fraction") == io::h5::Dims{2, 3, 4});
    CHECK(g.read<double>("U") == u);
    CHECK(g.read<double>("p") == pres);
    // x fastest: cell (i=1, j=2, k=1) is index (1*3 + 2)*4 + 1 = 21
    CHECK(g.read<double>("void_fraction")[21] == eps[21]);

    const std::string text = io::read_file(dir / "fluid.xdmf");
    CHECK_THAT(text, Catch::Contains("TopologyType=\"3DCoRectMesh\" Dimensions=\"3 4 5\""));
    CHECK_THAT(text, Catch::Contains(">0 -0.07 -0.07</DataItem>"));
    CHECK_THAT(text, Catch::Contains(">0.02 0.01 0.01</DataItem>"));
    CHECK_THAT(text, Catch::Contains("Name=\"U\" AttributeType=\"Vector\" Center=\"Cell\""));
    CHECK_THAT(text, Catch::Contains("Name=\"void_fraction\" AttributeType=\"Scalar\" Center=\"Cell\""));
    auto parsed = parse_with_python(dir / "fluid.xdmf");
    if (!parsed) {
        WARN("python3 not found: XDMF not parsed");
        return;
    }
    CHECK(parsed->second == std::vector<double>{0.0, 0.05, 0.1});
    check_references(dir, parsed->first);
}
