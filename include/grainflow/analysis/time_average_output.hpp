#pragma once
// HDF5 + XDMF output of the time-averaged fields (needs the grainflow::io target, i.e. HDF5):
// BASE.h5 and BASE.xdmf, one snapshot at the window's last instant, which ParaView opens.
#include <grainflow/analysis/time_average.hpp>
#include <grainflow/fluid/field_output.hpp>
#include <grainflow/io/hdf5.hpp>
#include <grainflow/io/xdmf.hpp>
#include <cstdint>
#include <filesystem>
#include <string>

namespace grainflow::analysis {

/// Writes `base`.h5 / `base`.xdmf (replacing them): cell-centred `void_fraction_mean`,
/// `fluid_velocity_mean`, `solids_velocity_mean`, `fluid_velocity_rms`, `solids_velocity_rms`
/// (m/s; 3-vectors as [nz, ny, nx, 3], x fastest), the grid's origin and spacing (m) and the
/// window as attributes of the file's root (origin_x .. spacing_z, window_start_s,
/// window_end_s, instants). Nothing is written before the first instant.
inline void write_time_average(const TimeAveragedFields& a, const std::filesystem::path& base) {
    if (a.instants() == 0) return;
    namespace fs = std::filesystem;
    const auto m = a.arrays();
    const auto spec = fluid::grid_spec(a.grid());
    // Written in a scratch folder beside them and moved into place, so that a run killed while
    // writing leaves the previous pair (never a half file); the XDMF names its HDF5 file
    // relative to itself, so the pair moves together.
    const fs::path dir = base.has_parent_path() ? base.parent_path() : fs::path(".");
    const fs::path scratch = dir / (base.filename().string() + ".writing");
    fs::remove_all(scratch);
    const fs::path tmp = scratch / base.filename();
    {
        io::GridSeries out(tmp, spec, io::SeriesMode::create);
        out.write(a.times().back(), {io::NamedArray::scalar("void_fraction_mean", m.void_fraction),
                                     io::NamedArray::vec3("fluid_velocity_mean", m.fluid_velocity),
                                     io::NamedArray::vec3("solids_velocity_mean", m.solids_velocity),
                                     io::NamedArray::vec3("fluid_velocity_rms", m.fluid_rms),
                                     io::NamedArray::vec3("solids_velocity_rms", m.solids_rms)});
    }
    {
        auto file = io::h5::File::open(fs::path(tmp.string() + ".h5"), io::h5::File::Access::read_write, false);
        const char* axes = "xyz";
        for (int d = 0; d < 3; ++d) {
            file.set_attribute(std::string("origin_") + axes[d], spec.origin[d]);
            file.set_attribute(std::string("spacing_") + axes[d], spec.spacing[d]);
        }
        file.set_attribute("window_start_s", a.times().front());
        file.set_attribute("window_end_s", a.times().back());
        file.set_attribute("instants", static_cast<std::uint64_t>(a.instants()));
        file.close();
    }
    for (const char* ext : {".h5", ".xdmf"}) fs::rename(tmp.string() + ext, base.string() + ext);
    fs::remove_all(scratch);
}

}  // namespace grainflow::analysis
