#pragma once
// The table of dimensionless groups of a fluidized-bed run (the reference study's table of
// rho_p/rho_f, Ar and the Re_s range, all with the Sauter mean diameter).
#include <grainflow/correlations/fluidization.hpp>
#include <grainflow/media.hpp>
#include <string>

namespace grainflow::correlations {

struct DimensionlessGroups {
    double density_ratio = 0.0;  ///< rho_p / rho_f
    double archimedes = 0.0;     ///< g d32^3 rho_f (rho_p - rho_f) / mu^2
    double reynolds_min = 0.0;   ///< rho_f d32 Us_min / mu
    double reynolds_max = 0.0;   ///< rho_f d32 Us_max / mu

    /// One line, e.g. "rho_p/rho_f = 2.23, Ar = 4.74e+05, Re_s = 49-294".
    std::string describe() const {
        return fmt::format("rho_p/rho_f = {:.6g}, Ar = {:.3g}, Re_s = {:.0f}-{:.0f}", density_ratio, archimedes,
                           reynolds_min, reynolds_max);
    }
};

/// The groups for a bed of Sauter mean diameter d32 run between superficial velocities us_min and
/// us_max (the reference study: Us/Umf = 0.5 to 3).
inline DimensionlessGroups dimensionless_groups(const media::Fluid& fluid, double particle_density, double d32,
                                                double us_min, double us_max, double g = standard_gravity) {
    require_in_range("minimum superficial velocity", us_min, 0.0, INFINITY);
    require_in_range("maximum superficial velocity", us_max, us_min, INFINITY, false,
                     "The maximum superficial velocity must not be below the minimum");
    DimensionlessGroups t;
    t.density_ratio = particle_density / fluid.density;
    t.archimedes = archimedes(fluid, d32, particle_density, g);
    t.reynolds_min = particle_reynolds(fluid, d32, us_min);
    t.reynolds_max = particle_reynolds(fluid, d32, us_max);
    return t;
}

}  // namespace grainflow::correlations
