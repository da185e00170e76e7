#pragma once
// HDF5 + XDMF output of the fluid fields (needs the grainflow::io target, i.e. HDF5).
#include <grainflow/fluid/vans_piso.hpp>
#include <grainflow/io/xdmf.hpp>
#include <vector>

namespace grainflow::fluid {

/// The XDMF 3DCoRectMesh description of a fluid grid.
inline io::GridSpec grid_spec(const Grid& g) {
    io::GridSpec s;
    for (int a = 0; a < 3; ++a) {
        s.origin[a] = g.origin()[a];
        s.spacing[a] = g.spacing(a);
        s.cells[a] = static_cast<std::size_t>(g.cells()[a]);
    }
    return s;
}

/// Writes one snapshot of the cell-centred fields `void_fraction`, `U` (interstitial velocity,
/// the mean of the two face values of each component) and `p` (modified pressure).
template <class Solver>
void write_fields(io::GridSeries& series, const Solver& fluid) {
    std::vector<Vec3> u;
    fluid.cell_velocities(u);
    const auto& f = fluid.fields();
    series.write(fluid.time(), {io::NamedArray::scalar("void_fraction", f.void_fraction), io::NamedArray::vec3("U", u),
                                io::NamedArray::scalar("p", f.pressure)});
}

}  // namespace grainflow::fluid
