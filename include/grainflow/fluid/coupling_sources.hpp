#pragma once
#include <grainflow/core/types.hpp>
#include <span>

namespace grainflow::fluid {

/// What the particles give the fluid for one step (coupling/cfd_dem.hpp), per cell in
/// Grid::index order: the coupling's terms of the volume-averaged equations
///
///   d af/dt + div(af u) = 0
///   rho (d(af u)/dt + div(af u u)) = -af grad p + div(af tau) - K u + S
///
/// and the inlet velocity. Views of the coupling's own arrays: a step reads them and keeps
/// copies of af, K and S in its fields (where output and analysers read them), not the views.
struct CouplingSources {
    std::span<const double> void_fraction;         ///< af at the end of the step, in (0, 1]
    std::span<const double> void_fraction_rate;    ///< d af/dt across the step (1/s)
    std::span<const double> exchange_coefficient;  ///< K >= 0 of the implicit drag (kg/m^3/s)
    std::span<const Vec3> exchange_source;         ///< S = K v_p, the explicit drag (N/m^3)
    double inlet_velocity = 0.0;                   ///< superficial velocity Us through the inlet z = 0 (m/s)
};

}  // namespace grainflow::fluid
