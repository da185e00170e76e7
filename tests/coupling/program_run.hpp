#pragma once
// Runs an example program (water_bed, air_bed) as a subprocess with its stderr captured, for the
// tests of the programs' behaviour: bad input, restart, health stops.
#include <catch2/catch.hpp>
#include <fmt/format.h>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

namespace cpl_test {

struct ProgramRun {
    int code = 0;     ///< exit code (-1 when it did not exit normally)
    std::string err;  ///< what it wrote to stderr
};

/// The whole content of a file.
inline std::string file_text(const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

/// Runs examples/<program> with `args` (stdout discarded). The stderr file is per process and
/// call: ctest runs the test cases of one file as parallel processes, and another build's tests
/// may run at the same time.
inline ProgramRun run_example(const std::string& program, const std::string& args) {
    namespace fs = std::filesystem;
    const fs::path exe = fs::path(GRAINFLOW_BINARY_DIR) / "examples" / program;
    REQUIRE(fs::exists(exe));
    static int calls = 0;
    const fs::path err = fs::temp_directory_path() / fmt::format("grainflow_{}_stderr_{}_{}.txt", program, ::getpid(), ++calls);
    const std::string cmd = fmt::format("\"{}\" {} > /dev/null 2> \"{}\"", exe.string(), args, err.string());
    const int status = std::system(cmd.c_str());
    ProgramRun r;
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.err = file_text(err);
    fs::remove(err);
    return r;
}

}  // namespace cpl_test
