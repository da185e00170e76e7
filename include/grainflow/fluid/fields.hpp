#pragma once
#include <grainflow/core/types.hpp>
#include <grainflow/fluid/grid.hpp>
#include <vector>

namespace grainflow::fluid {

/// The fluid state on a `Grid`: a staggered (MAC) arrangement.
///
/// Cell-centred (size grid.size(), index grid.index(i, j, k)): `void_fraction` af, its old value
/// af_old (d af/dt = (af - af_old) / dt), the modified pressure p (gravity-free, Pa), the implicit
/// exchange coefficient K (kg/m^3/s) and the explicit exchange source K v_p (N/m^3). A coupled
/// step copies af, K and the source in from its CouplingSources (coupling_sources.hpp) and sets
/// af_old from their d af/dt; af defaults to 1, K and the source to 0.
///
/// Face-centred (index grid.face_index(axis, i, j, k)): the interstitial velocity components u, v,
/// w normal to the x, y and z faces, and the volumetric fluid fluxes af * open area * velocity
/// through them (m^3/s). The z face k = 0 is the inlet, k = nz the outlet.
struct FluidFields {
    std::vector<double> void_fraction;
    std::vector<double> void_fraction_old;
    std::vector<double> pressure;
    std::vector<double> exchange_coefficient;
    std::vector<Vec3> exchange_source;
    std::vector<double> u, v, w;
    std::vector<double> flux_x, flux_y, flux_z;

    explicit FluidFields(const Grid& g) { resize(g); }
    FluidFields() = default;

    void resize(const Grid& g) {
        const auto n = static_cast<std::size_t>(g.size());
        void_fraction.assign(n, 1.0);
        void_fraction_old.assign(n, 1.0);
        pressure.assign(n, 0.0);
        exchange_coefficient.assign(n, 0.0);
        exchange_source.assign(n, Vec3::Zero());
        u.assign(static_cast<std::size_t>(g.face_count(0)), 0.0);
        v.assign(static_cast<std::size_t>(g.face_count(1)), 0.0);
        w.assign(static_cast<std::size_t>(g.face_count(2)), 0.0);
        flux_x.assign(u.size(), 0.0);
        flux_y.assign(v.size(), 0.0);
        flux_z.assign(w.size(), 0.0);
    }
    std::vector<double>& velocity(int axis) { return axis == 0 ? u : axis == 1 ? v : w; }
    const std::vector<double>& velocity(int axis) const { return axis == 0 ? u : axis == 1 ? v : w; }
    std::vector<double>& flux(int axis) { return axis == 0 ? flux_x : axis == 1 ? flux_y : flux_z; }
    const std::vector<double>& flux(int axis) const { return axis == 0 ? flux_x : axis == 1 ? flux_y : flux_z; }
};

}  // namespace grainflow::fluid
