#pragma once
// Correlations used to set up and read fluidized-bed runs: Archimedes and particle Reynolds
// numbers, Wen-Yu minimum fluidization, Ergun fixed-bed pressure gradient, weight of the bed.
#include <grainflow/core/error.hpp>
#include <grainflow/core/types.hpp>
#include <grainflow/geometry/column.hpp>
#include <grainflow/media.hpp>
#include <grainflow/particles/particle_set.hpp>
#include <cmath>

namespace grainflow::correlations {

namespace detail {
inline void check_particle(const media::Fluid& fluid, double d, double particle_density) {
    fluid.validate();
    require_positive("particle diameter", d, "Diameters are in metres, e.g. 3e-3 for a 3 mm bead");
    require_positive("particle density", particle_density, "Densities are in kg/m^3, e.g. 2230 for glass");
}
inline void check_fluid_fraction(double af) {
    require_in_range("fluid fraction af", af, 0.0, 1.0, true,
                     "Give the bed voidage as a fraction in (0, 1), e.g. 0.374 for a settled bed at solid holdup 0.626");
}
}  // namespace detail

/// Archimedes number Ar = g d^3 rho_f (rho_p - rho_f) / mu^2.
inline double archimedes(const media::Fluid& fluid, double d, double particle_density,
                         double g = standard_gravity) {
    detail::check_particle(fluid, d, particle_density);
    return g * d * d * d * fluid.density * (particle_density - fluid.density) / (fluid.viscosity * fluid.viscosity);
}

/// Particle Reynolds number Re = rho_f d U / mu at the speed U (superficial or slip, as given).
inline double particle_reynolds(const media::Fluid& fluid, double d, double speed) {
    fluid.validate();
    require_positive("particle diameter", d);
    return fluid.density * d * std::abs(speed) / fluid.viscosity;
}

/// Constants of Re_mf = sqrt(A^2 + B Ar) - A; Wen and Yu (1966): A = 33.7, B = 0.0408.
struct WenYuConstants {
    double a = 33.7;
    double b = 0.0408;
};

/// Reynolds number at minimum fluidization, Re_mf = sqrt(A^2 + B Ar) - A.
inline double wen_yu_reynolds_mf(double ar, WenYuConstants c = {}) {
    require_positive("Archimedes number", ar, "The particle must be denser than the fluid");
    return std::sqrt(c.a * c.a + c.b * ar) - c.a;
}

/// Minimum fluidization velocity Umf = mu Re_mf / (rho_f d) (Wen and Yu 1966). For a binary bed
/// the reference study evaluates it with the small diameter.
inline double wen_yu_umf(const media::Fluid& fluid, double d, double particle_density, WenYuConstants c = {},
                         double g = standard_gravity) {
    const double re = wen_yu_reynolds_mf(archimedes(fluid, d, particle_density, g), c);
    return fluid.viscosity * re / (fluid.density * d);
}

/// Ergun (1952) fixed-bed pressure gradient (Pa/m) at superficial velocity `us`, voidage `af` and
/// (Sauter mean) diameter `d`:
///     dP/H = 150 (1-af)^2 mu U / (af^3 d^2) + 1.75 (1-af) rho_f U^2 / (af^3 d)
inline double ergun_pressure_gradient(const media::Fluid& fluid, double us, double af, double d) {
    fluid.validate();
    detail::check_fluid_fraction(af);
    require_positive("particle diameter", d);
    if (!std::isfinite(us)) grainflow::detail::fail("superficial velocity = {} is not finite", us);
    const double s = 1.0 - af, a3 = af * af * af;
    return 150.0 * s * s * fluid.viscosity * us / (a3 * d * d) + 1.75 * s * fluid.density * us * std::abs(us) / (a3 * d);
}

/// Pressure gradient that carries the buoyant weight of a bed at voidage af (Pa/m):
/// (rho_p - rho_f)(1 - af) g.
inline double fluidized_pressure_gradient(const media::Fluid& fluid, double particle_density, double af,
                                          double g = standard_gravity) {
    fluid.validate();
    detail::check_fluid_fraction(af);
    require_positive("particle density", particle_density);
    return (particle_density - fluid.density) * (1.0 - af) * g;
}

/// Minimum fluidization velocity from Ergun = bed weight at the voidage af (the reference study's
/// "theoretical" Umf): the positive root of
///     1.75 rho_f U^2 / (af^3 d) + 150 (1-af) mu U / (af^3 d^2) = (rho_p - rho_f) g.
inline double ergun_umf(const media::Fluid& fluid, double d, double particle_density, double af,
                        double g = standard_gravity) {
    detail::check_particle(fluid, d, particle_density);
    detail::check_fluid_fraction(af);
    const double a3 = af * af * af;
    const double qa = 1.75 * fluid.density / (a3 * d);
    const double qb = 150.0 * (1.0 - af) * fluid.viscosity / (a3 * d * d);
    const double qc = (particle_density - fluid.density) * g;
    if (!(qc > 0.0))
        grainflow::detail::fail("particle density {} kg/m^3 is not above the fluid density {} kg/m^3: the bed "
                                "cannot be fluidized from below", particle_density, fluid.density);
    return 2.0 * qc / (qb + std::sqrt(qb * qb + 4.0 * qa * qc));  // cancellation-free root
}

/// Buoyant weight of the bed per unit cross-section (Pa): (rho_p - rho_f) g V_s / A with
/// V_s = solid_mass / rho_p. This is the pressure drop of a fully fluidized bed.
inline double bed_weight_per_area(const media::Fluid& fluid, double particle_density, double solid_mass,
                                  double area, double g = standard_gravity) {
    fluid.validate();
    require_positive("particle density", particle_density);
    require_positive("solid mass", solid_mass, "Give the total mass of particles in kg");
    require_positive("cross-section area", area);
    return (particle_density - fluid.density) * g * (solid_mass / particle_density) / area;
}

/// Buoyant weight per cross-section of the particles of a set (each with its own mass and volume).
inline double bed_weight_per_area(const media::Fluid& fluid, const particles::ParticleSet& p,
                                  const geometry::Column& column, double g = standard_gravity) {
    fluid.validate();
    double w = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i) w += p.mass[i] - fluid.density * sphere_volume(p.radius[i]);
    return w * g / column.cross_section_area();
}

}  // namespace grainflow::correlations
