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
