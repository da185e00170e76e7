#pragma once
// Fluidizing media: a Newtonian, incompressible fluid is its density and dynamic viscosity.
#include <grainflow/core/error.hpp>
#include <string_view>

namespace grainflow::media {

/// A Newtonian fluid at constant density and viscosity (SI: kg/m^3, Pa s).
struct Fluid {
    double density = 1000.0;
    double viscosity = 1.0e-3;  ///< dynamic viscosity mu
    std::string_view name = "custom";

    double kinematic_viscosity() const { return viscosity / density; }

    /// Throws grainflow::error unless density and viscosity are finite and > 0. The upper limits
    /// catch unit mistakes (g/cm^3 given as kg/m^3 is fine, but 1e6 kg/m^3 or 1e3 Pa s is not a
    /// fluidizing medium).
    void validate() const {
        require_in_range(fmt::format("{} fluid density", name), density, 0.0, 3.0e4, true,
                         "Give the fluid density in kg/m^3 (water 1000, air 1.2)");
        require_in_range(fmt::format("{} fluid viscosity", name), viscosity, 0.0, 1.0e2, true,
                         "Give the dynamic viscosity in Pa s (water 1e-3, air 1.9e-5)");
    }
};

/// Water as in the reference study: 1000 kg/m^3, 1e-3 Pa s.
inline constexpr Fluid water() { return {1000.0, 1.0e-3, "water"}; }
/// Air as in the reference study: 1.2 kg/m^3, 1.9e-5 Pa s.
inline constexpr Fluid air() { return {1.2, 1.9e-5, "air"}; }
/// Any other fluid; validated.
inline Fluid custom(double density, double viscosity, std::string_view name = "custom") {
    Fluid f{density, viscosity, name};
    f.validate();
    return f;
}

}  // namespace grainflow::media
