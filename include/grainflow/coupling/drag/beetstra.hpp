#pragma once
#include <grainflow/concepts/drag_closure.hpp>
#include <grainflow/core/types.hpp>
#include <grainflow/media.hpp>
#include <cmath>
#include <string_view>

namespace grainflow::coupling::drag {

/// Beetstra, van der Hoef and Kuipers (2007) drag, from lattice-Boltzmann simulations of flow
/// through random arrays of spheres, with its correction for size mixtures.
///
/// The correlation gives the normalized drag F = F_d / (3 pi mu d U), the drag per particle over
/// the Stokes drag at the superficial slip U = af |u - v|, as a function of the solids fraction
/// phi = 1 - af and Re = rho_f d U / mu:
///
///     F = 10 phi / af^2 + af^2 (1 + 1.5 sqrt(phi))
///         + 0.413 Re / (24 af^2) (1/af + 3 af phi + 8.4 Re^-0.343) / (1 + 10^(3 phi) Re^-(1 + 4 phi)/2)
///
/// F_d excludes the share of the mean pressure gradient (the "model A" split used here, where
/// each particle also feels -V grad p), so beta = F_d / |u - v| = 3 pi mu d af F. The first term
/// is Carman-Kozeny (10 phi / af^3 in the total-force normalization, times af), the second
/// tends to 1 as phi -> 0 (Stokes), the third is the inertial part.
///
/// Size mixtures (the polydisperse correction). With <d> the local Sauter mean diameter and
/// y_i = d_i / <d>, Beetstra et al. write the total fluid force on a particle of species i (its
/// pressure-gradient share included, "model B") as (af y_i + phi y_i^2 + 0.064 af y_i^3) times the
/// monodisperse force at the mixture's Reynolds number <Re> = rho_f <d> U / mu. For the model-A
/// drag take away the particle's own V_i (-grad p): without the small cubic term, the mixture's
/// momentum balance gives -grad p = sum_j n_j F_tot,j = 18 mu U F phi / (af <d>^2) (the sum of
/// phi_j / y_j is phi by the definition of d32), and the y_i^2 terms cancel:
///
///     F_d,i / (3 pi mu d_i U) = y_i F(phi, <Re>)   =>   beta_i = 3 pi mu d_i af y_i F(phi, <Re>)
///
/// Dropping the cubic term for model A follows the authors' erratum; the factor y_i is derived
/// here, and the derivation is redone in the tests. Kept, the cubic term would give
/// 1 + 0.064 af instead of 1 in a monodisperse bed; without it y_i = 1 is the monodisperse
/// closure exactly.
/// The coupling passes <d> (the d32 of the particle's cells, from the mapping's weights) through
/// the five-argument `beta`; the four-argument form is the monodisperse closure (<d> = d).
///
/// Zero slip: the inertial term is evaluated with numerator and denominator multiplied by
/// Re^((1 + 4 phi)/2), so it is 0 at Re = 0 and beta -> 3 pi mu d af (10 phi/af^2 + af^2 (1 + 1.5
/// sqrt(phi))), finite for 0 < af <= 1 (3 pi mu d at af = 1, Stokes).
struct Beetstra {
    static constexpr std::string_view name = "beetstra";

    /// Beetstra et al.'s normalized drag F(phi, Re) (Re on the superficial slip).
    static double normalized_drag(double af, double re) noexcept {
        const double phi = 1.0 - af;
        const double af2 = af * af;
        const double stokes = 10.0 * phi / af2 + af2 * (1.0 + 1.5 * std::sqrt(phi));
        // 0.413 Re/(24 af^2) (1/af + 3 af phi + 8.4 Re^-0.343) / (1 + 10^(3 phi) Re^-q), q = (1 + 4 phi)/2,
        // times Re^q / Re^q: nothing is raised to a negative power, so Re = 0 gives 0.
        const double rq = std::pow(re, 0.5 + 2.0 * phi);
        const double inertial = 0.413 / (24.0 * af2) * (re / af + 3.0 * af * phi * re + 8.4 * std::pow(re, 0.657)) * rq /
                                (rq + std::pow(10.0, 3.0 * phi));
        return stokes + inertial;
    }

    /// beta_i of a particle of diameter d in a mixture whose local Sauter mean diameter is d32.
    double beta(const media::Fluid& fluid, double d, double af, double slip_speed, double d32) const noexcept {
        const double re = fluid.density * d32 * af * slip_speed / fluid.viscosity;  // the mixture's <Re>
        const double y = d / d32;
        return 3.0 * pi * fluid.viscosity * d * af * y * normalized_drag(af, re);
    }
    /// Monodisperse: the particle's own diameter as the mean.
    double beta(const media::Fluid& fluid, double d, double af, double slip_speed) const noexcept {
        return beta(fluid, d, af, slip_speed, d);
    }

    Vec3 force(const media::Fluid& fluid, double d, double af, const Vec3& slip) const noexcept {
        return beta(fluid, d, af, slip.norm()) * slip;
    }
    Vec3 force(const media::Fluid& fluid, double d, double af, const Vec3& slip, double d32) const noexcept {
        return beta(fluid, d, af, slip.norm(), d32) * slip;
    }
};

static_assert(DragClosure<Beetstra>);
static_assert(MixtureDragClosure<Beetstra>);

}  // namespace grainflow::coupling::drag
