#include "io_test_util.hpp"
#include <catch2/catch.hpp>
#include <grainflow/io/csv_series.hpp>
#include <grainflow/io/hdf5.hpp>
#include <filesystem>

using namespace grainflow;
namespace fs = std::filesystem;

namespace {
using grainflow::testing::scratch;
}  // namespace

TEST_CASE("csv series: a restarted series equals the straight one line by line") {
    const auto dir = scratch("csv_series");
    {
        io::CsvSeries s{dir / "straight.csv", {"time", "lacey", "height"}};
        for (int k = 0; k < 6; ++k) s.append({0.1 * k, 1.0 / (k + 1), 0.2 + 1e-3 * k});
    }
    {
        io::CsvSeries s{dir / "restarted.csv", {"time", "lacey", "height"}};
        for (int k = 0; k < 5; ++k) s.append({0.1 * k, 1.0 / (k + 1), 0.2 + 1e-3 * k});  // ran past the checkpoint
    }
    {
        // Checkpoint at k = 2 (t = 0.2): rows 3 and 4 are dropped, then the run continues.
        io::CsvSeries s{dir / "restarted.csv", {"time", "lacey", "height"}, io::SeriesMode::append, 0.1 * 2};
        CHECK(s.rows() == 3);
        for (int k = 3; k < 6; ++k) s.append({0.1 * k, 1.0 / (k + 1), 0.2 + 1e-3 * k});
    }
    CHECK(io::read_file(dir / "restarted.csv") == io::read_file(dir / "straight.csv"));
    CHECK(io::read_file(dir / "straight.csv").substr(0, 18) == "time,lacey,height\n");
    CHECK_THROWS_WITH(io::CsvSeries(dir / "straight.csv", {"time", "msd"}, io::SeriesMode::append),
                      Catch::Contains("its header 'time,lacey,height' is not 'time,msd'"));
    io::CsvSeries s{dir / "x.csv", {"time", "a"}};
    s.append({1.0, 2.0});
    CHECK_THROWS_WITH(s.append({1.0, 3.0}), Catch::Contains("time 1 is not after the last row's time 1"));
    CHECK_THROWS_WITH(s.append({2.0, std::nan("")}), Catch::Contains("column 'a' = nan at time 2 is not finite"));
    CHECK_THROWS_WITH(s.append({2.0}), Catch::Contains("a row of 1 values for 2 columns"));
    CHECK_THROWS_WITH(io::CsvSeries(dir / "y.csv", {"t", "a"}), Catch::Contains("the first column must be 'time'"));
}

TEST_CASE("csv series: a row at the checkpoint's instant by a summed clock is kept by a step-count clock") {
    // A run whose clock summed its steps wrote 0.11000000000003962 s for step 22000 of 5e-6 s;
    // continued by a clock of t = n dt (0.11 s), that row is the checkpoint's own, not a later one.
    const auto dir = scratch("csv_series_clock");
    {
        io::CsvSeries s{dir / "series.csv", {"time", "height"}};
        s.append({0.10000000000003, 0.2});
        s.append({0.11000000000003962, 0.3});
        s.append({0.12000000000004, 0.4});  // after the checkpoint: dropped
    }
    io::CsvSeries s{dir / "series.csv", {"time", "height"}, io::SeriesMode::append, 0.11};
    CHECK(s.rows() == 2);
    CHECK(io::after_resume_time(0.11000000000003962, 0.11) == false);
    CHECK(io::after_resume_time(0.110001, 0.11) == true);  // a microsecond later is later
    CHECK(io::after_resume_time(1000.0 + 5e-7, 1000.0) == false);  // relative for long runs
}

TEST_CASE("atomic write: an interrupted HDF5 checkpoint leaves the previous checkpoint usable") {
    const auto dir = scratch("checkpoint");
    const auto target = dir / "checkpoint.h5";
    auto write_checkpoint = [&](double time, bool crash) {
        io::write_atomically(target, [&](const fs::path& tmp) {
            auto f = io::h5::File::create(tmp);
            f.set_attribute("time", time);
            f.write("position", std::vector<double>(300, time), {100, 3});
            if (crash) throw error("simulated crash in the middle of a checkpoint");
            f.close();
        });
    };
    write_checkpoint(1.0, false);
    CHECK_THROWS_WITH(write_checkpoint(2.0, true), "simulated crash in the middle of a checkpoint");
    auto f = io::h5::File::open(target);
    CHECK(f.attribute<double>("time") == 1.0);
    CHECK(f.read<double>("position")[299] == 1.0);
    std::size_t files = 0;
    for (auto& e : fs::directory_iterator(dir)) {
        (void)e;
        ++files;
    }
    CHECK(files == 1);
}
