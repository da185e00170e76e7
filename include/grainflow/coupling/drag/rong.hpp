#pragma once
#include <grainflow/concepts/drag_closure.hpp>
#include <grainflow/core/types.hpp>
#include <grainflow/media.hpp>
#include <algorithm>
#include <cmath>
#include <string_view>

namespace grainflow::coupling::drag {

/// Rong, Dong and Yu (2013, Chem. Eng. Sci. 99) drag, from lattice-Boltzmann simulations of
/// packed beds of uniform spheres over af = 0.4-0.9: Di Felice's form with an exponent that
/// depends on af as well as on Re,
///
///     Re   = rho_f d af |u - v| / mu
///     Cd   = (0.63 + 4.8 / sqrt(Re))^2
///     b    = 2.65 (af + 1) - (5.3 - 3.5 af) af^2 exp(-(1.5 - log10 Re)^2 / 2)
///     F    = (pi/8) Cd rho_f d^2 af^(2 - b) |u - v| (u - v)
///
/// used, like Di Felice in this library (and in CFDEMcoupling), as the model-A drag beside
/// -V grad p. Evaluated as beta = (pi/8) mu d af^(1-b) (0.63 sqrt(Re) + 4.8)^2 (Cd |u - v|
/// rewritten so that nothing divides by the slip); at zero slip b -> 2.65 (af + 1) and
/// beta -> (pi/8) 23.04 mu d af^(1 - 2.65 (af + 1)), finite for 0 < af <= 1 (0.96 of Stokes at
/// af = 1, as Di Felice).
struct Rong {
    static constexpr std::string_view name = "rong";

    /// Rong et al.'s voidage exponent b(af, Re); Re = 0 gives 2.65 (af + 1).
    static double exponent(double af, double re) noexcept {
        const double l = 1.5 - std::log10(std::max(re, 1e-30));  // floor as in DiFelice::chi
        return 2.65 * (af + 1.0) - (5.3 - 3.5 * af) * af * af * std::exp(-0.5 * l * l);
    }

    double beta(const media::Fluid& fluid, double d, double af, double slip_speed) const noexcept {
        const double re = fluid.density * d * af * slip_speed / fluid.viscosity;
        const double c = 0.63 * std::sqrt(re) + 4.8;
        return (pi / 8.0) * fluid.viscosity * d * std::pow(af, 1.0 - exponent(af, re)) * c * c;
    }

    Vec3 force(const media::Fluid& fluid, double d, double af, const Vec3& slip) const noexcept {
        return beta(fluid, d, af, slip.norm()) * slip;
    }
};

static_assert(DragClosure<Rong>);

}  // namespace grainflow::coupling::drag
