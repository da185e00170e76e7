#pragma once
#include <grainflow/core/error.hpp>
#include <grainflow/particles/material.hpp>
#include <cmath>
#include <cstdint>

namespace grainflow::dem {

/// Rayleigh time step: dt_R = pi r_min / (0.163 nu + 0.8766) sqrt(rho / G) (Thornton 2015).
inline double rayleigh_time_step(const particles::Material& m, double min_radius) {
    return pi * min_radius / (0.163 * m.poisson_ratio + 0.8766) * std::sqrt(m.density / m.shear_modulus());
}

/// Peak overlap of an elastic Hertz impact: dn_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5).
inline double hertz_peak_overlap(double effective_youngs, double effective_radius, double effective_mass,
                                 double impact_speed) {
    return std::pow(15.0 * effective_mass * impact_speed * impact_speed /
                        (16.0 * effective_youngs * std::sqrt(effective_radius)),
                    0.4);
}

/// Duration of an elastic Hertz impact at normal speed v: t_c = 2.94328 dn_max / v, with
/// 2.94328 = 2 * integral_0^1 dx / sqrt(1 - x^(5/2)) (Hertz; Johnson, Contact Mechanics, sec. 11.1).
inline double hertz_contact_time(double effective_youngs, double effective_radius, double effective_mass,
                                 double impact_speed) {
    return 2.94328 * hertz_peak_overlap(effective_youngs, effective_radius, effective_mass, impact_speed) /
           impact_speed;
}

/// Simulated time t = n dt after n steps, not a sum of dt (which drifts: 0.11 s of 5e-6 s steps
/// summed is 0.11000000000003962). A step that is the reciprocal of a whole number of steps per
/// second (5e-6 s: 200000) divides by that number instead, which gives the double nearest the
/// decimal time (0.11, where 22000 x 5e-6 rounds to 0.11000000000000001).
inline double step_time(std::uint64_t steps, double dt) {
    const double rate = std::round(1.0 / dt);
    const bool whole_rate = rate >= 1.0 && rate < 9.0e15 && std::abs(rate * dt - 1.0) < 1e-12;
    return whole_rate ? static_cast<double>(steps) / rate : static_cast<double>(steps) * dt;
}

/// Throws when dt exceeds the Rayleigh limit of the softest-and-smallest particle.
inline void check_time_step(double dt, double rayleigh_limit) {
    require_positive("DEM time step", dt);
    if (dt > rayleigh_limit)
        grainflow::detail::fail("DEM time step {} s is above the Rayleigh limit {} s of the smallest particle (ratio {:.3f}); "
                     "give a step of at most {:.3g} s (--dt-dem of water_bed and air_bed, --dt of settle_bed; "
                     "0.1-0.2 of the limit is usual)",
                     dt, rayleigh_limit, dt / rayleigh_limit, rayleigh_limit);
}

}  // namespace grainflow::dem
