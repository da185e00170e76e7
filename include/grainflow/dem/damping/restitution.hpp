#pragma once
#include <grainflow/core/types.hpp>
#include <cmath>

namespace grainflow::dem::damping {

/// The damping ratio of a linear oscillator that rebounds with restitution e:
///   beta = ln e / sqrt(ln^2 e + pi^2), <= 0 (e = 1: 0).
inline double restitution_beta(double restitution) {
    const double l = std::log(restitution);
    return l / std::sqrt(l * l + pi * pi);
}

}  // namespace grainflow::dem::damping
