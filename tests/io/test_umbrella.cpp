// The core umbrella must not pull in HDF5; the io umbrella adds it; the program support (options,
// summary) has its own.
#include <grainflow/grainflow.hpp>
#ifdef H5_VERS_MAJOR
#error "<grainflow/grainflow.hpp> includes HDF5; keep HDF5 behind <grainflow/io.hpp>"
#endif
#include <grainflow/io.hpp>
#include <grainflow/app.hpp>
#include <catch2/catch.hpp>

TEST_CASE("umbrella headers: grainflow.hpp without HDF5, io.hpp with it, app.hpp for programs") {
    CHECK(H5_VERS_MAJOR == 1);
    grainflow::app::Options o{"p"};
    grainflow::io::SummaryJson s;
    CHECK(s.size() == 0);
}
