#pragma once
// The fluid benchmarks' bed (bench_fluid, bench_pressure_mpi): a void fraction and an exchange
// coefficient prescribed on the grid, as a dense bed in the lower 0.1 m of the column, for timing
// the fluid solver without particles.
#include <grainflow/fluid/vans_piso.hpp>
#include <algorithm>
#include <cmath>

namespace grainflow::bench {

/// The bed: af = 0.40 with a +-0.05 ripple below 0.1 m, a 1 cm ramp to 1 above; K from Ergun
/// (d = 3.4 mm) at the superficial velocity. Time-dependent ripple, so d af/dt is exercised.
template <class Fluid>
void set_bed(Fluid& fl, double t) {
    const auto& g = fl.grid();
    auto& f = fl.fields();
    const double mu = fl.fluid().viscosity, rho = fl.fluid().density, d = 3.4e-3, us = fl.inlet_velocity();
    for (Index c = 0; c < g.size(); ++c) {
        const Vec3 x = g.cell_centre(c);
        const double ripple = 0.05 * std::sin(60.0 * x.x() + 40.0 * x.y() + 8.0 * t) * std::cos(50.0 * x.z());
        const double s = std::clamp((x.z() - 0.1) / 0.01, 0.0, 1.0);
        const double af = (1.0 - s) * (0.40 + ripple) + s * 1.0;
        f.void_fraction[c] = af;
        const double k = af < 0.999 ? 150.0 * mu * (1 - af) * (1 - af) / (af * d * d) + 1.75 * rho * (1 - af) * us / (af * d)
                                    : 0.0;
        f.exchange_coefficient[c] = k;
        f.exchange_source[c] = Vec3::Zero();
    }
}

template <class Fluid>
void warm_up(Fluid& fl, int steps, double dt) {
    set_bed(fl, 0.0);
    fl.mark_void_fraction_baseline();
    fl.set_plug_flow();
    for (int n = 0; n < steps; ++n) {
        set_bed(fl, fl.time() + dt);
        fl.step(dt);
    }
}

}  // namespace grainflow::bench
