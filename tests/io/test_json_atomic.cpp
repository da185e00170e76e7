#include "io_test_util.hpp"
#include <catch2/catch.hpp>
#include <grainflow/io/atomic_file.hpp>
#include <grainflow/io/summary_json.hpp>
#include <cmath>
#include <filesystem>
#include <limits>

using namespace grainflow;
namespace fs = std::filesystem;

namespace {
using grainflow::testing::scratch;
}  // namespace

TEST_CASE("atomic write: replaces the file and an interrupted write leaves the previous one intact") {
    const auto dir = scratch("atomic");
    const auto target = dir / "summary.json";
    io::write_file_atomically(target, "first\n");
    CHECK(io::read_file(target) == "first\n");
    io::write_file_atomically(target, "second\n");
    CHECK(io::read_file(target) == "second\n");

    // Simulated crash: the temporary is written, then an exception before the rename.
    CHECK_THROWS_WITH(io::write_text_atomically(target,
                                                [](std::ostream& os) {
                                                    os << "half of a new ver";
                                                    throw error("simulated crash while writing");
                                                }),
                      "simulated crash while writing");
    CHECK(io::read_file(target) == "second\n");
    std::size_t files = 0;
    for (auto& e : fs::directory_iterator(dir)) {
        (void)e;
        ++files;
    }
    CHECK(files == 1);  // the temporary was removed

    // By hand: nothing reaches the target before commit().
    {
        io::AtomicFile f{target};
        io::write_file_atomically(dir / "other.txt", "x");  // unrelated
        { std::ofstream(f.temp_path()) << "third\n"; }
        CHECK(io::read_file(target) == "second\n");
        f.commit();
    }
    CHECK(io::read_file(target) == "third\n");
    {
        io::AtomicFile f{target};
        { std::ofstream(f.temp_path()) << "never\n"; }
    }  // destroyed uncommitted: the crash case
    CHECK(io::read_file(target) == "third\n");
    CHECK_FALSE(fs::exists(fs::path(target.string() + ".tmp." + std::to_string(::getpid()))));

    // A path writer (as used for HDF5 checkpoints) that throws.
    CHECK_THROWS(io::write_atomically(target, [](const fs::path& tmp) {
        std::ofstream(tmp) << "partial";
        throw error("disk full");
    }));
    CHECK(io::read_file(target) == "third\n");
    // New directories are created.
    io::write_file_atomically(dir / "a" / "b" / "c.txt", "deep");
    CHECK(io::read_file(dir / "a" / "b" / "c.txt") == "deep");
    CHECK_THROWS_WITH(io::read_file(dir / "missing.txt"), Catch::Contains("missing.txt"));
}

TEST_CASE("summary json: round trip with full double precision") {
    const auto dir = scratch("json");
    io::SummaryJson s;
    s.set("particles", std::uint64_t{45102});
    s.set("negative", -3);
    s.set("bed_height_m", 0.1 + 0.2);
    s.set("tiny", 4.9406564584124654e-324);
    s.set("huge", 1.7976931348623157e308);
    s.set("one", 1.0);
    s.set("third", 1.0 / 3.0);
    s.set("name", "di \"felice\"\n\t\\ é");
    s.set("ok", true);
    s.set("no", false);
    s.set("big", std::uint64_t{18446744073709551615ull});
    s.set("ok", false);  // replaces
    CHECK(s.size() == 11);
    s.write(dir / "summary.json");

    auto r = io::FlatJson::read(dir / "summary.json");
    CHECK(r.size() == 11);
    CHECK(r.integer("particles") == 45102);
    CHECK(r.integer("negative") == -3);
    CHECK(r.number("bed_height_m") == 0.1 + 0.2);
    CHECK(r.number("tiny") == 4.9406564584124654e-324);
    CHECK(r.number("huge") == 1.7976931348623157e308);
    CHECK(std::holds_alternative<double>(r.at("one")));
    CHECK(r.number("one") == 1.0);
    CHECK(r.number("third") == 1.0 / 3.0);
    CHECK(r.string("name") == "di \"felice\"\n\t\\ é");
    CHECK(r.boolean("ok") == false);
    CHECK(r.boolean("no") == false);
    CHECK(r.unsigned_integer("big") == 18446744073709551615ull);
    CHECK(r.entries().front().first == "particles");
    CHECK_THROWS_WITH(r.number("name"), Catch::Contains("\"name\" is not a number"));
    CHECK_THROWS_WITH(r.number("absent"), Catch::Contains("no key \"absent\""));
}

TEST_CASE("summary json: NaN and infinity are refused and malformed input is reported with its place") {
    io::SummaryJson s;
    CHECK_THROWS_WITH(s.set("solid_fraction", std::nan("")), Catch::Contains("'solid_fraction' = nan is not finite"));
    CHECK_THROWS_WITH(s.set("dp", std::numeric_limits<double>::infinity()), Catch::Contains("'dp' = inf is not finite"));
    CHECK(s.size() == 0);
    CHECK(s.str() == "{}\n");

    auto j = io::FlatJson::parse(R"({ "a" : 1 , "b":"\u00e9\ud83d\ude00", "c": -2.5e-3 })");
    CHECK(j.integer("a") == 1);
    CHECK(j.string("b") == "é\xF0\x9F\x98\x80");
    CHECK(j.number("c") == -2.5e-3);
    CHECK(io::FlatJson::parse("{}").size() == 0);
    CHECK_THROWS_WITH(io::FlatJson::parse("{\"a\": {\"b\": 1}}"), Catch::Contains("nested objects"));
    CHECK_THROWS_WITH(io::FlatJson::parse("{\"a\": [1]}"), Catch::Contains("nested objects and arrays"));
    CHECK_THROWS_WITH(io::FlatJson::parse("{\"a\": null}"), Catch::Contains("null values"));
    CHECK_THROWS_WITH(io::FlatJson::parse("{\"a\": 1,\n \"a\": 2}"), Catch::Contains("appears twice"));
    CHECK_THROWS_WITH(io::FlatJson::parse("{\"a\": 1.2.3}"), Catch::Contains("parse error at line 1, column 10"));
    CHECK_THROWS_WITH(io::FlatJson::parse("{\"a\": 1"), Catch::Contains("unexpected end"));
    CHECK_THROWS_WITH(io::FlatJson::parse("{\"a\": 1} x"), Catch::Contains("expected end of input"));
}
