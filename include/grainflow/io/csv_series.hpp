#pragma once
// A CSV time series (one row per output time, first column `time`) that is never half-written
// and continues across restarts.
//
// Every append rewrites the file atomically (temporary + rename); these files hold one row per
// output time, a few thousand rows at most, so the rewrite costs nothing next to a coupling step.
// SeriesMode::append reads the existing file, checks its header, drops rows later than
// `resume_time` (written after the checkpoint the run continues from) and carries on, so a
// restarted run's file equals a straight run's line by line. Numbers are written with shortest
// round-trip precision; only simulated quantities belong here (no wall-clock columns).
//
//   io::CsvSeries lacey{"out/lacey.csv", {"time", "lacey_index"}, mode, restart_time};
//   lacey.append({t, m});
#include <grainflow/core/error.hpp>
#include <grainflow/io/atomic_file.hpp>
#include <grainflow/io/series_mode.hpp>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <initializer_list>
#include <limits>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace grainflow::io {

class CsvSeries {
public:
    CsvSeries(std::filesystem::path path, std::vector<std::string> columns, SeriesMode mode = SeriesMode::create,
              double resume_time = std::numeric_limits<double>::infinity())
        : path_(std::move(path)), columns_(std::move(columns)) {
        if (columns_.empty() || columns_.front() != "time")
            grainflow::detail::fail("CSV series '{}': the first column must be 'time'", path_.string());
        for (const auto& c : columns_)
            if (c.empty() || c.find_first_of(",\n\r\"") != std::string::npos)
                grainflow::detail::fail("CSV series '{}': column name '{}' is empty or holds a comma, quote or newline",
                                        path_.string(), c);
        std::string header;
        for (std::size_t i = 0; i < columns_.size(); ++i) {
            if (i) header += ',';
            header += columns_[i];
        }
        text_ = header + "\n";
        if (mode == SeriesMode::append && std::filesystem::exists(path_)) resume(header, resume_time);
        write();
    }

    /// Appends one row (row[0] is the time, which must increase); the file is rewritten atomically.
    void append(std::span<const double> row) {
        if (row.size() != columns_.size())
            grainflow::detail::fail("CSV series '{}': a row of {} values for {} columns", path_.string(), row.size(),
                                    columns_.size());
        for (std::size_t i = 0; i < row.size(); ++i)
            if (!std::isfinite(row[i]))
                grainflow::detail::fail("CSV series '{}': column '{}' = {} at time {} is not finite", path_.string(),
                                        columns_[i], row[i], row[0]);
        if (rows_ > 0 && !(row[0] > last_time_))
            grainflow::detail::fail("CSV series '{}': time {} is not after the last row's time {}", path_.string(),
                                    row[0], last_time_);
        for (std::size_t i = 0; i < row.size(); ++i) {
            if (i) text_ += ',';
            char buf[64];
            auto [p, ec] = std::to_chars(buf, buf + sizeof buf, row[i]);
            text_.append(buf, p);
        }
        text_ += '\n';
        last_time_ = row[0];
        ++rows_;
        write();
    }
    void append(std::initializer_list<double> row) { append(std::span<const double>(row.begin(), row.size())); }

    std::size_t rows() const { return rows_; }
    const std::filesystem::path& path() const { return path_; }

private:
    void resume(const std::string& header, double resume_time) {
        const std::string old = read_file(path_);
        std::size_t pos = old.find('\n');
        if (pos == std::string::npos || old.substr(0, pos) != header)
            grainflow::detail::fail("cannot continue CSV series '{}': its header '{}' is not '{}' (remove the file or "
                                    "write to another output directory)",
                                    path_.string(), old.substr(0, pos), header);
        ++pos;
        std::size_t line = 1;
        while (pos < old.size()) {
            const std::size_t end = std::min(old.find('\n', pos), old.size());
            const std::string_view row(old.data() + pos, end - pos);
            ++line;
            if (!row.empty()) {
                double t = 0.0;
                const std::size_t comma = std::min(row.find(','), row.size());
                auto [p, ec] = std::from_chars(row.data(), row.data() + comma, t);
                if (ec != std::errc() || p != row.data() + comma)
                    grainflow::detail::fail("cannot continue CSV series '{}': line {} does not start with a time",
                                            path_.string(), line);
                if (after_resume_time(t, resume_time)) break;  // rows after the restart state: dropped (times increase)
                text_.append(row);
                text_ += '\n';
                last_time_ = t;
                ++rows_;
            }
            pos = end + 1;
        }
    }
    void write() const { write_file_atomically(path_, text_, false); }

    std::filesystem::path path_;
    std::vector<std::string> columns_;
    std::string text_;
    double last_time_ = -std::numeric_limits<double>::infinity();
    std::size_t rows_ = 0;
};

}  // namespace grainflow::io
