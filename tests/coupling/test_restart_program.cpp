// water_bed continued from a checkpoint in a fresh process writes the same files, byte for byte,
// as a run that went straight through (same thread count), and ends in the same state.
#include "program_run.hpp"
#include <catch2/catch.hpp>
#include <grainflow/io/hdf5.hpp>
#include <algorithm>
#include <filesystem>
#include <set>
#include <string>

namespace fs = std::filesystem;
namespace h5 = grainflow::io::h5;

namespace {

using Run = cpl_test::ProgramRun;
Run water_bed(const std::string& args) { return cpl_test::run_example("water_bed", args); }
using cpl_test::file_text;

/// The raw bytes of a dataset, in its own type.
std::vector<unsigned char> dataset_bytes(const h5::Group& g, const std::string& name) {
    const auto d = g.open_dataset(name);
    const hid_t type = H5Dget_type(d.id());
    std::size_t count = 1;
    for (auto n : d.dims()) count *= n;
    std::vector<unsigned char> bytes(count * H5Tget_size(type));
    if (!bytes.empty()) REQUIRE(H5Dread(d.id(), type, H5S_ALL, H5S_ALL, H5P_DEFAULT, bytes.data()) >= 0);
    H5Tclose(type);
    return bytes;
}

/// Every dataset under `a` equals the one of the same path under `b`, byte for byte; returns the count.
std::size_t compare_groups(const h5::Group& a, const h5::Group& b, const std::string& path) {
    std::size_t n = 0;
    const auto names = a.children();
    REQUIRE(names == b.children());
    for (const auto& name : names) {
        if (a.is_group(name)) {
            n += compare_groups(a.open_group(name), b.open_group(name), path + "/" + name);
        } else {
            INFO("dataset " << path << "/" << name);
            CHECK(dataset_bytes(a, name) == dataset_bytes(b, name));
            ++n;
        }
    }
    return n;
}

}  // namespace

TEST_CASE("restart (program): water_bed run N steps, continued N more in a fresh process, equals 2N straight") {
    const fs::path work = fs::path(GRAINFLOW_BINARY_DIR) / "test_coupling_scratch" / "restart_program";
    fs::remove_all(work);
    fs::create_directories(work);
    const fs::path packing = fs::path(GRAINFLOW_BINARY_DIR) / "examples" / "program_tests" / "lattice_packing.csv";
    REQUIRE(fs::exists(packing));
    // Outputs every 4 ms, the checkpoint every 8 ms, both halves end on an output time.
    const std::string common = "--packing \"" + packing.string() +
                               "\" --analyse-every 0.004 --write-every 0.004 --average-from 0.004 "
                               "--mid-plane-times 0.008,0.016 --checkpoint-every 0.008 --threads 2 --progress-every 0";
    const fs::path straight = work / "straight", restarted = work / "restarted";
    Run a = water_bed(common + " --end-time 0.016 --out \"" + straight.string() + "\"");
    INFO(a.err);
    REQUIRE(a.code == 0);
    Run b = water_bed(common + " --end-time 0.008 --out \"" + restarted.string() + "\"");
    INFO(b.err);
    REQUIRE(b.code == 0);
    const fs::path checkpoint = restarted / "checkpoint.h5";
    REQUIRE(fs::exists(checkpoint));

    // Continuing with another physics option, or to a time already reached, is refused.
    Run conflict = water_bed("--restart \"" + checkpoint.string() + "\" --end-time 0.016 --us-over-umf 2");
    CHECK(conflict.code != 0);
    CHECK_THAT(conflict.err, Catch::Contains("--us-over-umf 2 differs from the run being continued"));
    // air_bed (another default medium) refuses a checkpoint of water_bed.
    CHECK(cpl_test::run_example("air_bed", "--restart \"" + checkpoint.string() + "\" --end-time 0.016").code != 0);
    Run early = water_bed("--restart \"" + checkpoint.string() + "\" --end-time 0.004");
    CHECK(early.code != 0);
    CHECK_THAT(early.err, Catch::Contains("is not after the time of the checkpoint"));

    // The continuation: only the checkpoint and the new end time (the run's options, its output
    // directory among them, come from the checkpoint).
    Run c = water_bed("--restart \"" + checkpoint.string() + "\" --end-time 0.016");
    INFO(c.err);
    REQUIRE(c.code == 0);

    std::set<std::string> csv_a, csv_b;
    for (const auto& e : fs::directory_iterator(straight))
        if (e.path().extension() == ".csv") csv_a.insert(e.path().filename().string());
    for (const auto& e : fs::directory_iterator(restarted))
        if (e.path().extension() == ".csv") csv_b.insert(e.path().filename().string());
    REQUIRE(csv_a.size() >= 14);
    REQUIRE(csv_a == csv_b);
    for (const auto& name : csv_a) {
        INFO(name);
        CHECK(file_text(straight / name) == file_text(restarted / name));
    }
    // The time series went on where the checkpoint was: one row per 4 ms, none repeated.
    const std::string ts = file_text(restarted / "timeseries.csv");
    CHECK(std::count(ts.begin(), ts.end(), '\n') == 1 + 4);

    // The final state: particles, contact histories, neighbour list, fluid fields, analysers.
    const auto fa = h5::File::open(straight / "checkpoint.h5");
    const auto fb = h5::File::open(checkpoint);
    const std::size_t datasets = compare_groups(fa, fb, "");
    CHECK(datasets > 40);
    CHECK(fa.open_group("model").open_group("dem").attribute<std::uint64_t>("steps") == 80 * 40);
    CHECK(fb.open_group("model").open_group("dem").attribute<std::uint64_t>("steps") == 80 * 40);
    // The particle snapshots continued too: t = 0, 4, ..., 16 ms.
    CHECK(h5::File::open(restarted / "particles.h5").children().size() == h5::File::open(straight / "particles.h5").children().size());
}

TEST_CASE("health (program): beads too soft for their weight stop water_bed, naming the contact, with a last checkpoint") {
    const fs::path out = fs::path(GRAINFLOW_BINARY_DIR) / "test_coupling_scratch" / "health_stop";
    fs::remove_all(out);
    const fs::path packing = fs::path(GRAINFLOW_BINARY_DIR) / "examples" / "program_tests" / "lattice_packing.csv";
    REQUIRE(fs::exists(packing));
    // E = 3 kPa: the lattice falls onto the floor and sinks in by more than 20 % of a radius.
    Run r = water_bed("--packing \"" + packing.string() + "\" --youngs-modulus 3e3 --us 0 --end-time 0.2 --threads 1 "
                      "--checkpoint-every 0.01 --out \"" + out.string() + "\"");
    INFO(r.err);
    CHECK(r.code != 0);
    CHECK_THAT(r.err, Catch::Contains("stopped at t ="));
    CHECK_THAT(r.err, Catch::Contains("and wall 0 is 2") && Catch::Contains("% of the smaller radius") &&
                          Catch::Contains("(stop above 20 %)"));
    CHECK_THAT(r.err, Catch::Contains("raise --youngs-modulus"));
    CHECK_THAT(r.err, Catch::Contains("overlap") && Catch::Contains("(reported once)"));  // the 5 % warning came first
    CHECK(fs::exists(out / "checkpoint_at_stop.h5"));
    CHECK(fs::exists(out / "checkpoint.h5"));
    CHECK_THAT(r.err, Catch::Contains((out / "checkpoint.h5").string()));
    // The stop left no temporary behind.
    for (const auto& e : fs::directory_iterator(out)) CHECK(e.path().filename().string().find(".tmp.") == std::string::npos);
}

TEST_CASE("restart (program): --stop-at leaves the time series of the full run up to that time, byte for byte") {
    const fs::path work = fs::path(GRAINFLOW_BINARY_DIR) / "test_coupling_scratch" / "stop_at_program";
    fs::remove_all(work);
    fs::create_directories(work);
    const fs::path packing = fs::path(GRAINFLOW_BINARY_DIR) / "examples" / "program_tests" / "lattice_packing.csv";
    REQUIRE(fs::exists(packing));
    // The stop (10 ms) is between two sampling instants (4 ms apart): no extra row may appear.
    const std::string common = "--packing \"" + packing.string() +
                               "\" --analyse-every 0.004 --write-every 0.004 --end-time 0.02 --checkpoint-every 0 "
                               "--threads 1 --progress-every 0";
    const fs::path full = work / "full", part = work / "part";
    Run a = water_bed(common + " --out \"" + full.string() + "\"");
    INFO(a.err);
    REQUIRE(a.code == 0);
    Run b = water_bed(common + " --stop-at 0.01 --out \"" + part.string() + "\"");
    INFO(b.err);
    REQUIRE(b.code == 0);
    CHECK_FALSE(fs::exists(part / "summary.json"));  // as if interrupted
    const std::string whole = file_text(full / "timeseries.csv"), head = file_text(part / "timeseries.csv");
    // header + rows at 4 and 8 ms (rows are written after each sampled step)
    CHECK(std::count(head.begin(), head.end(), '\n') == 3);
    REQUIRE(head.size() < whole.size());
    CHECK(whole.compare(0, head.size(), head) == 0);
    // A stop beyond the end, or before the start, is refused before anything runs.
    Run late = water_bed(common + " --stop-at 0.03 --out \"" + (work / "late").string() + "\"");
    CHECK(late.code != 0);
    CHECK_THAT(late.err, Catch::Contains("--stop-at 0.03 s is after --end-time 0.02 s"));
}
