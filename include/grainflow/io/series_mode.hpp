#pragma once
#include <algorithm>
#include <cmath>

namespace grainflow::io {

/// How an output time series (XDMF, CSV) is opened.
enum class SeriesMode {
    create,  ///< start a new series (existing files are replaced)
    append,  ///< continue the series in the existing files (or start one if there is none)
};

/// Whether a row or snapshot at time `t` of a series being continued was written after the
/// restart state at `resume_time`, and is dropped. Times within 1e-9 s (relative, for long runs)
/// count as the same instant: a checkpoint of an older run whose clock summed its steps is off
/// its step-count time by rounding only.
inline bool after_resume_time(double t, double resume_time) {
    return t > resume_time + 1e-9 * std::max(1.0, std::abs(resume_time));
}

}  // namespace grainflow::io
