#pragma once
#include <grainflow/concepts/drag_closure.hpp>
#include <grainflow/core/types.hpp>
#include <grainflow/media.hpp>
#include <algorithm>
#include <cmath>
#include <string_view>

namespace grainflow::coupling::drag {

/// Koch and Hill (2001) drag (Hill, Koch and Ladd 2001, J. Fluid Mech. 448, lattice-Boltzmann
/// simulations of ordered and random arrays), in the form used in practice: the fits over all
/// solids fractions and Reynolds numbers of Benyahia, Syamlal and O'Brien (2006, Powder
/// Technol. 162), as in MFiX's KOCH_HILL.
///
/// Normalization: F = F_tot / (3 pi mu d U), the total fluid force on a particle of the array
/// (the mean pressure gradient's share included) over the Stokes drag at the superficial slip
/// U = af |u - v|. The model-A drag (without that share) is af F_tot, so
///
///     beta = 3 pi mu d af^2 F,     Re = rho_f d U / (2 mu)   (Koch and Hill's radius-based Re)
///
/// With phi = 1 - af and w = exp(-10 (0.4 - phi) / phi):
///
///     F_0 = (1 - w) (1 + 3 sqrt(phi/2) + (135/64) phi ln phi + 17.14 phi)
///                   / (1 + 0.681 phi - 8.48 phi^2 + 8.16 phi^3) + w 10 phi / af^3     0.01 < phi < 0.4
///         = 10 phi / af^3                                                               phi >= 0.4
///     F_1 = sqrt(2 / phi) / 40                         0.01 < phi <= 0.1
///         = 0.11 + 5.1e-4 exp(11.6 phi)                phi > 0.1
///     F_2 = (1 - w) (1 + 3 sqrt(phi/2) + (135/64) phi ln phi + 17.89 phi)
///                   / (1 + 0.681 phi - 11.03 phi^2 + 15.41 phi^3) + w 10 phi / af^3   phi < 0.4
///         = 10 phi / af^3                                                               phi >= 0.4
///     F_3 = 0.9351 phi + 0.03667                       phi < 0.0953
///         = 0.0673 + 0.212 phi + 0.0232 / af^5         phi >= 0.0953
///
///     low Re (Koch-Hill's quadratic form):   phi <= 0.01: F = 1 + 3/8 Re;  phi > 0.01: F = F_0 + F_1 Re^2
///     moderate Re (linear form):             F = F_2 + F_3 Re
///
/// switching where the two meet: Re_1 = (F_2 - 1) / (3/8 - F_3) for phi <= 0.01, and for
/// phi > 0.01 the root Re_2 = (F_3 + sqrt(F_3^2 - 4 F_1 (F_0 - F_2))) / (2 F_1) of
/// F_0 + F_1 Re^2 = F_2 + F_3 Re, so F is continuous in Re. (The discriminant is positive for
/// every phi in (0.01, 1): checked on a 1e-3 grid.) At zero slip F = F_0 (or 1 for phi <= 0.01):
/// beta is finite, and 3 pi mu d (Stokes) at af = 1. MFiX returns 0 at Re = 0; here the limit is
/// kept, because the coupling's implicit exchange needs beta at rest.
struct KochHill {
    static constexpr std::string_view name = "koch-hill";

    /// The four fitted functions of phi.
    struct Coefficients {
        double f0, f1, f2, f3;
    };
    static Coefficients coefficients(double af) noexcept {
        const double phi = 1.0 - af;
        const double af3 = af * af * af;
        const double packed = 10.0 * phi / af3;  // Carman-Kozeny in this normalization
        Coefficients c{};
        if (phi < 0.4) {
            // phi ln phi -> 0 as phi -> 0; w underflows to 0 below phi ~ 0.01.
            const double pl = phi > 0.0 ? phi * std::log(phi) : 0.0;
            const double w = phi > 0.0 ? std::exp(-10.0 * (0.4 - phi) / phi) : 0.0;
            const double head = 1.0 + 3.0 * std::sqrt(0.5 * phi) + (135.0 / 64.0) * pl;
            c.f0 = (1.0 - w) * (head + 17.14 * phi) / (1.0 + 0.681 * phi - 8.48 * phi * phi + 8.16 * phi * phi * phi) +
                   w * packed;
            c.f2 = (1.0 - w) * (head + 17.89 * phi) / (1.0 + 0.681 * phi - 11.03 * phi * phi + 15.41 * phi * phi * phi) +
                   w * packed;
        } else {
            c.f0 = packed;
            c.f2 = packed;
        }
        c.f1 = phi <= 0.1 ? std::sqrt(2.0 / std::max(phi, 0.01)) / 40.0 : 0.11 + 5.1e-4 * std::exp(11.6 * phi);
        c.f3 = phi < 0.0953 ? 0.9351 * phi + 0.03667 : 0.0673 + 0.212 * phi + 0.0232 / (af3 * af * af);
        return c;
    }

    /// Koch and Hill's F(phi, Re), Re = rho_f d af |u - v| / (2 mu).
    static double normalized_drag(double af, double re) noexcept {
        const double phi = 1.0 - af;
        const Coefficients c = coefficients(af);
        if (phi <= 0.01) {
            const double re1 = (c.f2 - 1.0) / (0.375 - c.f3);
            return re <= re1 ? 1.0 + 0.375 * re : c.f2 + c.f3 * re;
        }
        const double re2 = (c.f3 + std::sqrt(c.f3 * c.f3 - 4.0 * c.f1 * (c.f0 - c.f2))) / (2.0 * c.f1);
        return re <= re2 ? c.f0 + c.f1 * re * re : c.f2 + c.f3 * re;
    }

    static double reynolds_number(const media::Fluid& fluid, double d, double af, double slip_speed) noexcept {
        return fluid.density * d * af * slip_speed / (2.0 * fluid.viscosity);
    }

    double beta(const media::Fluid& fluid, double d, double af, double slip_speed) const noexcept {
        return 3.0 * pi * fluid.viscosity * d * af * af * normalized_drag(af, reynolds_number(fluid, d, af, slip_speed));
    }

    Vec3 force(const media::Fluid& fluid, double d, double af, const Vec3& slip) const noexcept {
        return beta(fluid, d, af, slip.norm()) * slip;
    }
};

static_assert(DragClosure<KochHill>);

}  // namespace grainflow::coupling::drag
