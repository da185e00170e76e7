#pragma once

namespace grainflow::io {

/// How an output time series (XDMF, CSV) is opened.
enum class SeriesMode {
    create,  ///< start a new series (existing files are replaced)
    append,  ///< continue the series in the existing files (or start one if there is none)
};

}  // namespace grainflow::io
