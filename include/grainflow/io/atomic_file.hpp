#pragma once
// Write-to-temporary-then-rename: a file a run writes is either its previous complete version or
// its new complete version, never half of one, whatever happens (exception, crash, kill) while
// it is being written. The temporary lives in the target's directory (rename(2) is atomic only
// within one file system) and is named `<target>.tmp.<pid>` so two processes do not collide.
//
//   io::write_text_atomically("out/summary.json", [&](std::ostream& os) { os << text; });
//   io::write_atomically("out/checkpoint.h5", [&](const std::filesystem::path& tmp) {
//       auto f = io::h5::File::create(tmp); ...                       // any writer of a path
//   });
//
// Or by hand: AtomicFile f{target}; write f.temp_path(); f.commit();  (the destructor of an
// uncommitted AtomicFile removes the temporary and leaves the target untouched).
#include <grainflow/core/error.hpp>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <string_view>
#include <system_error>
#include <fcntl.h>
#include <unistd.h>

namespace grainflow::io {

namespace detail {
/// Flushes a file's (or directory's) data to the disk; failures are ignored where the file
/// system does not support it (the rename is still atomic).
inline void fsync_path(const std::filesystem::path& p, bool directory) {
    const int fd = ::open(p.c_str(), directory ? (O_RDONLY | O_DIRECTORY) : O_RDONLY);
    if (fd < 0) return;
    (void)::fsync(fd);
    ::close(fd);
}
}  // namespace detail

class AtomicFile {
public:
    /// `durable`: fsync the temporary before the rename and the directory after it, so the new
    /// version survives a power cut too (costs a few milliseconds; off for files rewritten often).
    explicit AtomicFile(std::filesystem::path target, bool durable = true)
        : target_(std::move(target)), durable_(durable) {
        if (target_.empty()) throw error("atomic file write: the target path is empty");
        if (target_.has_parent_path()) {
            std::error_code ec;
            std::filesystem::create_directories(target_.parent_path(), ec);
            if (ec)
                grainflow::detail::fail("cannot create directory '{}' for '{}': {}",
                                        target_.parent_path().string(), target_.string(), ec.message());
        }
        temp_ = target_;
        temp_ += ".tmp." + std::to_string(::getpid());
        std::error_code ec;
        std::filesystem::remove(temp_, ec);  // a leftover of an earlier process with the same pid
    }
    AtomicFile(const AtomicFile&) = delete;
    AtomicFile& operator=(const AtomicFile&) = delete;
    ~AtomicFile() {
        if (!committed_) {
            std::error_code ec;
            std::filesystem::remove(temp_, ec);
        }
    }

    const std::filesystem::path& target() const { return target_; }
    /// Where to write: the temporary.
    const std::filesystem::path& temp_path() const { return temp_; }
    bool committed() const { return committed_; }

    /// Replaces the target by the temporary (atomically). Throws when the temporary is missing.
    void commit() {
        if (committed_) return;
        if (!std::filesystem::exists(temp_))
            grainflow::detail::fail("atomic write of '{}': the temporary '{}' was not written", target_.string(),
                                    temp_.string());
        if (durable_) detail::fsync_path(temp_, false);
        if (std::rename(temp_.c_str(), target_.c_str()) != 0)
            grainflow::detail::fail("cannot rename '{}' to '{}': {}", temp_.string(), target_.string(),
                                    std::strerror(errno));
        committed_ = true;
        if (durable_) {
            const auto dir = target_.has_parent_path() ? target_.parent_path() : std::filesystem::path(".");
            detail::fsync_path(dir, true);
        }
    }

private:
    std::filesystem::path target_;
    std::filesystem::path temp_;
    bool durable_ = true;
    bool committed_ = false;
};

/// Calls `write(temp_path)`, then renames the temporary onto `target`. If `write` throws, the
/// temporary is removed, `target` keeps its previous content and the exception propagates.
template <class F>
void write_atomically(const std::filesystem::path& target, F&& write, bool durable = true) {
    AtomicFile f{target, durable};
    write(f.temp_path());
    f.commit();
}

/// Text (or binary) stream version: `write(std::ostream&)`; stream failures are errors.
template <class F>
void write_text_atomically(const std::filesystem::path& target, F&& write, bool durable = true) {
    write_atomically(
        target,
        [&](const std::filesystem::path& tmp) {
            std::ofstream os(tmp, std::ios::binary | std::ios::trunc);
            if (!os) grainflow::detail::fail("cannot open '{}' for writing: {}", tmp.string(), std::strerror(errno));
            write(static_cast<std::ostream&>(os));
            os.flush();
            if (!os) grainflow::detail::fail("writing '{}' failed (disk full?)", target.string());
        },
        durable);
}

/// Writes `contents` to `target` atomically.
inline void write_file_atomically(const std::filesystem::path& target, std::string_view contents,
                                  bool durable = true) {
    write_text_atomically(target, [&](std::ostream& os) { os.write(contents.data(), std::streamsize(contents.size())); },
                          durable);
}

/// Reads a whole file; an error names the file.
inline std::string read_file(const std::filesystem::path& path) {
    std::ifstream is(path, std::ios::binary);
    if (!is) grainflow::detail::fail("cannot open '{}' for reading: {}", path.string(), std::strerror(errno));
    std::string s((std::istreambuf_iterator<char>(is)), std::istreambuf_iterator<char>());
    return s;
}

}  // namespace grainflow::io
