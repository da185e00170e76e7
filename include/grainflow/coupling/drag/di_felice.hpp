#pragma once
#include <grainflow/concepts/drag_closure.hpp>
#include <grainflow/core/types.hpp>
#include <grainflow/media.hpp>
#include <algorithm>
#include <cmath>
#include <string_view>

namespace grainflow::coupling::drag {

/// Di Felice (1994) drag, per particle with its own diameter d:
///
///     Re_p = rho_f d a |u - v| / mu                 a = af (default) or 1 (see below)
///     Cd   = (0.63 + 4.8 / sqrt(Re_p))^2
///     chi  = 3.7 - 0.65 exp(-(1.5 - log10 Re_p)^2 / 2)
///     F    = (pi/8) Cd rho_f d^2 af^(2 - chi) |u - v| (u - v)
///
/// Which Reynolds number: Di Felice builds Re_p on the superficial slip af |u - v|, and so does
/// CFDEMcoupling (the code the reference study ran). The study's text prints Re_p on the
/// interstitial slip |u - v|; `reynolds = Reynolds::interstitial` gives that printed form. The two
/// differ by the factor af inside Cd and chi: the printed form's Re_p is larger by 1/af, its Cd
/// smaller, so it gives less drag at the same slip: at af = 0.4, 60 % less at a superficial
/// Re_p of 1, 49 % less at 10, 20 % less at 100, 5 % less at 1000; at af = 1 the two coincide.
///
/// As beta (F = beta (u - v)), with s = |u - v| and Re_p = rho_f d a s / mu:
///
///     beta = (pi/8) Cd rho_f d^2 af^(2-chi) s = (pi/8) (mu d / a) af^(2-chi) (0.63 sqrt(Re_p) + 4.8)^2
///
/// The right-hand form is the one evaluated: it has no 1/s, so beta is finite at zero slip
/// (Re_p -> 0: chi -> 3.7, beta -> (pi/8) 23.04 mu d af^-1.7 / a, close to Stokes' 3 pi mu d).
struct DiFelice {
    enum class Reynolds { superficial, interstitial };
    Reynolds reynolds = Reynolds::superficial;

    static constexpr std::string_view name = "difelice";

    /// Di Felice's voidage exponent chi(Re_p); Re_p = 0 gives 3.7.
    static double chi(double re) noexcept {
        // log10 of a positive floor: Re_p = 0 would give -inf, whose square is fine in IEEE but not
        // under -ffast-math; below 1e-30 the exponential is 0 either way.
        const double l = 1.5 - std::log10(std::max(re, 1e-30));
        return 3.7 - 0.65 * std::exp(-0.5 * l * l);
    }
    /// Di Felice's single-particle drag coefficient Cd(Re_p) (infinite at Re_p = 0).
    static double drag_coefficient(double re) noexcept {
        const double c = 0.63 + 4.8 / std::sqrt(re);
        return c * c;
    }

    /// The Reynolds number this closure uses (superficial or interstitial, see above).
    double reynolds_number(const media::Fluid& fluid, double d, double af, double slip_speed) const noexcept {
        const double a = reynolds == Reynolds::superficial ? af : 1.0;
        return fluid.density * d * a * slip_speed / fluid.viscosity;
    }

    double beta(const media::Fluid& fluid, double d, double af, double slip_speed) const noexcept {
        const double a = reynolds == Reynolds::superficial ? af : 1.0;
        const double re = fluid.density * d * a * slip_speed / fluid.viscosity;
        const double c = 0.63 * std::sqrt(re) + 4.8;
        return (pi / 8.0) * (fluid.viscosity * d / a) * std::pow(af, 2.0 - chi(re)) * c * c;
    }

    Vec3 force(const media::Fluid& fluid, double d, double af, const Vec3& slip) const noexcept {
        return beta(fluid, d, af, slip.norm()) * slip;
    }
};

static_assert(DragClosure<DiFelice>);

}  // namespace grainflow::coupling::drag
