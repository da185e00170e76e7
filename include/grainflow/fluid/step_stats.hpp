#pragma once
#include <grainflow/fluid/linear_solver/stencil.hpp>
#include <array>

namespace grainflow::fluid {

/// What one step did.
struct StepStats {
    double time = 0.0;  ///< at the end of the step
    double dt = 0.0;
    int pressure_solves = 0;
    std::array<SolveStats, 8> pressure{};  ///< one per corrector
    int pressure_iterations = 0;           ///< summed over the correctors
    int velocity_sweeps = 0;               ///< red-black sweeps of the momentum predictor (all components)
    double velocity_residual = 0.0;        ///< max |r| / (a_P u_ref) at the end of the predictor
    double max_courant = 0.0;              ///< max |u_face| dt / h over the faces
    /// max over cells of |net outflow + V d af/dt| / (u_ref dx dy) after the last corrector.
    double max_divergence = 0.0;
    double inlet_flux = 0.0;    ///< m^3/s into the column at z = 0
    double outlet_flux = 0.0;   ///< m^3/s out at z = H
    double storage_rate = 0.0;  ///< sum of V d af/dt (m^3/s): inlet = outlet + storage
    double reference_velocity = 0.0;
    bool courant_warning = false;
    double wall_seconds = 0.0;
    double assemble_seconds = 0.0;   ///< momentum coefficients
    double predictor_seconds = 0.0;  ///< momentum predictor sweeps
    double pressure_seconds = 0.0;   ///< pressure set-up and solves
};

}  // namespace grainflow::fluid
