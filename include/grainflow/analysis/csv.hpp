#pragma once
// A small CSV writer for the analysers: header line first, full double precision, and an error
// naming the file when it cannot be written.
#include <grainflow/core/error.hpp>
#include <filesystem>
#include <fstream>
#include <string_view>

namespace grainflow::analysis::detail {

class CsvFile {
public:
    CsvFile(const std::filesystem::path& path, std::string_view header) : path_(path) {
        if (path.has_parent_path()) {
            std::error_code ec;
            std::filesystem::create_directories(path.parent_path(), ec);
        }
        os_.open(path);
        if (!os_) grainflow::detail::fail("cannot open '{}' for writing; check that the directory is writable", path.string());
        os_.precision(17);
        os_ << header << '\n';
    }
    /// Flushes and closes; throws if any write failed. Call it at the end of write_csv.
    void close() {
        os_.flush();
        const bool ok = static_cast<bool>(os_);
        os_.close();
        if (!ok) grainflow::detail::fail("writing '{}' failed (disk full?)", path_.string());
    }
    CsvFile(const CsvFile&) = delete;
    CsvFile& operator=(const CsvFile&) = delete;
    std::ofstream& stream() { return os_; }
    template <class T>
    CsvFile& operator<<(const T& v) {
        os_ << v;
        return *this;
    }

private:
    std::filesystem::path path_;
    std::ofstream os_;
};

}  // namespace grainflow::analysis::detail
