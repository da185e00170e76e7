#pragma once
#include <grainflow/concepts/drag_closure.hpp>
#include <grainflow/core/types.hpp>
#include <grainflow/media.hpp>
#include <cmath>
#include <string_view>

namespace grainflow::coupling::drag {

/// Syamlal and O'Brien (1987) drag: the single-sphere drag of Dalla Valle (1948) at the
/// Reynolds number of a particle moving at its terminal velocity in the suspension, with the
/// ratio of that terminal velocity to the single particle's, V_r, from the Richardson-Zaki
/// relation as fitted by Garside and Al-Dibouni (1977).
///
/// Per unit mixture volume, with phi = 1 - af, s = |u - v| and Re = rho_f d s / mu (the
/// interstitial slip, as Syamlal and O'Brien):
///
///     beta_cell = 3/4 phi af rho_f s / (V_r^2 d) Cd(Re / V_r)
///     Cd(x)     = (0.63 + 4.8 / sqrt(x))^2                                     (Dalla Valle)
///     V_r       = (A - 0.06 Re + sqrt((0.06 Re)^2 + 0.12 Re (2 B - A) + A^2)) / 2
///     A = af^4.14,   B = c1 af^1.28 (af <= 0.85),   B = af^d1 (af > 0.85)
///
/// with the standard constants c1 = 0.8, d1 = 2.65 (the members `c1`, `d1`; calibrations to a
/// measured Umf change them, Syamlal and O'Brien 2003). V_r runs from A at Re -> 0 to B at
/// Re -> infinity: Richardson and Zaki's af^(n-1) with n = 5.14 and 2.65 at the two ends.
///
/// Per particle, beta_i = beta_cell V_p / phi, and with Cd(Re/V_r) s = (0.63 sqrt(Re) + 4.8 sqrt(V_r))^2
/// mu / (rho_f d) (the 1/Re of Cd taken into the square):
///
///     beta_i = (pi/8) mu d af (0.63 sqrt(Re) + 4.8 sqrt(V_r))^2 / V_r^2
///
/// Nothing divides by phi or s: at zero slip V_r = A and beta_i = (pi/8) 23.04 mu d af / A =
/// (pi/8) 23.04 mu d af^-3.14, finite for 0 < af <= 1 (0.96 of Stokes at af = 1).
struct SyamlalOBrien {
    double c1 = 0.8;    ///< B = c1 af^1.28 for af <= 0.85
    double d1 = 2.65;   ///< B = af^d1 for af > 0.85

    static constexpr std::string_view name = "syamlal-obrien";

    /// Terminal-velocity ratio V_r(af, Re) of Garside and Al-Dibouni's Richardson-Zaki fit.
    double velocity_ratio(double af, double re) const noexcept {
        const double a = std::pow(af, 4.14);
        const double b = af <= 0.85 ? c1 * std::pow(af, 1.28) : std::pow(af, d1);
        const double x = 0.06 * re;
        return 0.5 * (a - x + std::sqrt(x * x + 0.12 * re * (2.0 * b - a) + a * a));
    }

    double beta(const media::Fluid& fluid, double d, double af, double slip_speed) const noexcept {
        const double re = fluid.density * d * slip_speed / fluid.viscosity;
        const double vr = velocity_ratio(af, re);
        const double c = 0.63 * std::sqrt(re) + 4.8 * std::sqrt(vr);
        return (pi / 8.0) * fluid.viscosity * d * af * c * c / (vr * vr);
    }

    Vec3 force(const media::Fluid& fluid, double d, double af, const Vec3& slip) const noexcept {
        return beta(fluid, d, af, slip.norm()) * slip;
    }
};

static_assert(DragClosure<SyamlalOBrien>);

}  // namespace grainflow::coupling::drag
