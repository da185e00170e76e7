#pragma once
// A small CSV writer for the analysers: header line first, full double precision, and an error
// naming the file when it cannot be written.
#include <grainflow/core/error.hpp>
#include <grainflow/io/atomic_file.hpp>
#include <filesystem>
#include <fstream>
#include <string_view>

namespace grainflow::analysis::detail {

class CsvFile {
public:
    /// Writes go to a temporary beside `path`; close() renames it into place, so a reader (or a
    /// run stopped half way) never sees a half-written file. Not durable (no fsync): analyser
    /// files are rewritten at every output.
    CsvFile(const std::filesystem::path& path, std::string_view header) : file_(path, /*durable=*/false) {
        os_.open(file_.temp_path());
        if (!os_) grainflow::detail::fail("cannot open '{}' for writing; check that the directory is writable", path.string());
        os_.precision(17);
        os_ << header << '\n';
    }
    /// Flushes, closes and puts the file in place; throws if any write failed. Call it at the end
    /// of write_csv (without it the temporary is removed and the previous file stays).
    void close() {
        os_.flush();
        const bool ok = static_cast<bool>(os_);
        os_.close();
        if (!ok) grainflow::detail::fail("writing '{}' failed (disk full?)", file_.target().string());
        file_.commit();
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
    io::AtomicFile file_;
    std::ofstream os_;
};

}  // namespace grainflow::analysis::detail
