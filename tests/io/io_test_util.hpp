#pragma once
#include <filesystem>
#include <string>

namespace grainflow::testing {

/// An empty scratch folder of the io tests, under the build tree.
inline std::filesystem::path scratch(const std::string& name) {
    std::filesystem::path d = std::filesystem::path(GRAINFLOW_BINARY_DIR) / "test_io_scratch" / name;
    std::filesystem::remove_all(d);
    std::filesystem::create_directories(d);
    return d;
}

}  // namespace grainflow::testing
