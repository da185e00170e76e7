#pragma once
// Expansion of a liquid-fluidized bed: the fluid fraction a homogeneous bed of one species takes
// at a superficial velocity, by Richardson and Zaki's empirical law and by a drag closure's own
// force balance, and the layer height that follows.
#include <grainflow/concepts/drag_closure.hpp>
#include <grainflow/core/error.hpp>
#include <grainflow/core/types.hpp>
#include <grainflow/correlations/terminal_velocity.hpp>
#include <grainflow/media.hpp>
#include <algorithm>
#include <cmath>

namespace grainflow::correlations {

/// Richardson and Zaki's (1954) exponent n of Us / u_t = af^n, from the terminal Reynolds number
/// Re_t = rho_f u_t d / mu and the wall effect d / D (D the column diameter):
///     Re_t < 0.2:        n = 4.65 + 19.5 d/D
///     0.2 <= Re_t < 1:   n = (4.35 + 17.5 d/D) Re_t^-0.03
///     1 <= Re_t < 200:   n = (4.45 + 18 d/D) Re_t^-0.1
///     200 <= Re_t < 500: n = 4.45 Re_t^-0.1
///     Re_t >= 500:       n = 2.39
inline double richardson_zaki_exponent(double re_t, double d_over_column = 0.0) {
    require_in_range("terminal Reynolds number", re_t, 0.0, 1e7, false, "Give rho_f u_t d / mu >= 0");
    require_in_range("particle over column diameter", d_over_column, 0.0, 1.0, false,
                     "Give d / D in [0, 1] (0: no wall effect)");
    const double w = d_over_column;
    if (re_t < 0.2) return 4.65 + 19.5 * w;
    if (re_t < 1.0) return (4.35 + 17.5 * w) * std::pow(re_t, -0.03);
    if (re_t < 200.0) return (4.45 + 18.0 * w) * std::pow(re_t, -0.1);
    if (re_t < 500.0) return 4.45 * std::pow(re_t, -0.1);
    return 2.39;
}

/// The fluid fraction of Richardson and Zaki's law, af = (Us / u_t)^(1/n); 1 when Us >= u_t
/// (the particles are carried out).
inline double richardson_zaki_void_fraction(double us, double u_t, double n) {
    require_in_range("superficial velocity", us, 0.0, 1e3, true, "Give Us > 0 in m/s");
    require_positive("terminal velocity", u_t, "Give u_t > 0 in m/s");
    require_in_range("Richardson-Zaki exponent", n, 1.0, 10.0, false, "n lies near 2.4 to 4.8");
    return us >= u_t ? 1.0 : std::pow(us / u_t, 1.0 / n);
}

/// The fluid fraction at which a homogeneous fluidized bed of one species is in equilibrium under
/// a drag closure, as the coupled model ("model A": drag and the pressure-gradient force on each
/// particle) settles: the pressure gradient of the fluidized bed, (1 - af)(rho_p - rho_f) g,
/// carries 1 - af of each particle's buoyant weight W, the drag the rest,
///     beta(af, |u|) |u| = af W,   |u| = Us / af (the interstitial slip),
/// solved for af in [af_min, 1] by Brent's method. 1 when even af = 1 leaves the drag above
/// af W (Us at or above the closure's terminal velocity); af_min when the drag is still below
/// there (the bed stays packed: Us below minimum fluidization at af_min).
///
/// For Di Felice this is af^(chi + 1) = F0 / W with F0 = (pi/8) Cd(Re) rho_f d^2 Us^2 the drag at
/// the superficial velocity (Re = rho_f d Us / mu, superficial in the closure's default form).
/// A closure with a jump (Gidaspow's sharp switch at af = 0.8) may have no balance at all: the
/// drag exceeds af W just below the jump and falls short just above it, and the result is the
/// jump itself, where a bed of that closure sits.
template <coupling::DragClosure C>
double homogeneous_void_fraction(const C& closure, const media::Fluid& fluid, double d, double particle_density,
                                 double us, double af_min = 0.36, double g = standard_gravity) {
    fluid.validate();
    require_positive("particle diameter", d, "Diameters are in metres");
    require_in_range("particle density", particle_density, fluid.density, 1e5, true,
                     "The particle density must exceed the fluid density for a bed to fluidize");
    require_in_range("superficial velocity", us, 0.0, 1e3, true, "Give Us > 0 in m/s");
    require_in_range("packed fluid fraction", af_min, 0.0, 1.0, true, "Give the packed bed's fluid fraction, e.g. 0.36");
    const double w = (particle_density - fluid.density) * (pi * d * d * d / 6.0) * g;
    auto excess = [&](double af) { return closure.beta(fluid, d, af, us / af) * (us / af) - af * w; };
    if (excess(1.0) >= 0.0) return 1.0;
    if (excess(af_min) <= 0.0) return af_min;
    return detail::brent_root(excess, af_min, 1.0, 1e-13);
}

/// Height of a layer of `mass` kg of particles of density rho_p at fluid fraction af over the
/// cross-section `area`: m / (rho_p A (1 - af)).
inline double layer_height(double mass, double particle_density, double area, double af) {
    require_in_range("layer mass", mass, 0.0, 1e6, false, "Give the mass in kg");
    require_positive("particle density", particle_density);
    require_positive("cross-section area", area, "Give the column's cross-section in m^2");
    require_in_range("fluid fraction", af, 0.0, 1.0, false, "a layer at af = 1 has no height: check the velocity");
    if (!(af < 1.0))
        grainflow::detail::fail("a layer at fluid fraction 1 has been carried out of the bed: no height (its "
                                "superficial velocity is at or above the particles' terminal velocity)");
    return mass / (particle_density * area * (1.0 - af));
}

}  // namespace grainflow::correlations
