#pragma once
#include <grainflow/concepts/drag_closure.hpp>
#include <grainflow/core/types.hpp>
#include <grainflow/media.hpp>
#include <cmath>
#include <string_view>

namespace grainflow::coupling::drag {

/// Gidaspow (1994) drag: Ergun (1952) in dense regions, Wen and Yu (1966) in dilute ones.
///
/// The correlations give the interphase momentum-exchange coefficient per unit mixture volume,
/// beta_cell (kg/(m^3 s)), with af_s = 1 - af, s = |u - v| and Re = rho_f d af s / mu:
///
///     af <  0.8 (Ergun):  beta_cell = 150 af_s^2 mu / (af d^2) + 1.75 af_s rho_f s / d
///     af >= 0.8 (Wen-Yu): beta_cell = 3/4 Cd af af_s rho_f s / d af^-2.65
///                         Cd = 24/Re (1 + 0.15 Re^0.687) for Re < 1000, 0.44 above
///                         (Schiller-Naumann)
///
/// Per particle: the solids in a unit of mixture volume are af_s / V_p particles, so
///
///     beta_i = beta_cell V_p / (1 - af),   V_p = pi d^3 / 6
///
/// i.e. Ergun: beta_i = V_p (150 af_s mu / (af d^2) + 1.75 rho_f s / d), and
/// Wen-Yu: beta_i = (pi/8) Cd rho_f d^2 s af^-1.65 (the single-sphere drag when af -> 1).
/// Neither form divides by af_s or by s, so beta_i is finite at af = 1 and at zero slip
/// (Cd s -> 24 mu / (rho_f d af)).
///
/// The switch at af = 0.8 is discontinuous (Gidaspow's original): at Re -> 0 the Ergun side gives
/// beta_i = 37.5 V_p mu / d^2 and the Wen-Yu side 18 * 0.8^-2.65 V_p mu / d^2 = 32.5 V_p mu / d^2,
/// 13 % less. `switching = Switching::smooth` blends the two with Huilin and Gidaspow's (2003)
/// weight phi = 1/2 + atan(150 * 1.75 (af - 0.8)) / pi, beta = (1 - phi) Ergun + phi Wen-Yu,
/// which is continuous; its weight is within 2.5 % of 0 or 1 once |af - 0.8| >= 0.05.
struct ErgunWenYu {
    enum class Switching { sharp, smooth };
    Switching switching = Switching::sharp;
    double switch_fraction = 0.8;  ///< fluid fraction at which Ergun gives way to Wen-Yu

    static constexpr std::string_view name = "ergun-wen-yu";

    /// Schiller-Naumann Cd times Re: 24 (1 + 0.15 Re^0.687) below Re = 1000, 0.44 Re above.
    static double cd_times_re(double re) noexcept {
        return re < 1000.0 ? 24.0 * (1.0 + 0.15 * std::pow(re, 0.687)) : 0.44 * re;
    }

    /// Per-particle Ergun coefficient beta_i (kg/s).
    static double ergun_beta(const media::Fluid& fluid, double d, double af, double s) noexcept {
        const double vp = pi * d * d * d / 6.0;
        return vp * (150.0 * (1.0 - af) * fluid.viscosity / (af * d * d) + 1.75 * fluid.density * s / d);
    }
    /// Per-particle Wen-Yu coefficient beta_i (kg/s). Cd s is written as (Cd Re) mu / (rho_f d af).
    static double wen_yu_beta(const media::Fluid& fluid, double d, double af, double s) noexcept {
        const double re = fluid.density * d * af * s / fluid.viscosity;
        const double cd_s = cd_times_re(re) * fluid.viscosity / (fluid.density * d * af);
        return (pi / 8.0) * cd_s * fluid.density * d * d * std::pow(af, -1.65);
    }

    double beta(const media::Fluid& fluid, double d, double af, double slip_speed) const noexcept {
        if (switching == Switching::sharp)
            return af < switch_fraction ? ergun_beta(fluid, d, af, slip_speed) : wen_yu_beta(fluid, d, af, slip_speed);
        const double phi = 0.5 + std::atan(150.0 * 1.75 * (af - switch_fraction)) / pi;
        return (1.0 - phi) * ergun_beta(fluid, d, af, slip_speed) + phi * wen_yu_beta(fluid, d, af, slip_speed);
    }

    Vec3 force(const media::Fluid& fluid, double d, double af, const Vec3& slip) const noexcept {
        return beta(fluid, d, af, slip.norm()) * slip;
    }
};

static_assert(DragClosure<ErgunWenYu>);

}  // namespace grainflow::coupling::drag
