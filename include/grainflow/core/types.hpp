#pragma once
// grainflow works in SI units throughout: metres, kilograms, seconds, newtons, pascals.
// No name carries a unit suffix; this line is the one place the unit system is stated.
#include <Eigen/Core>
#include <Eigen/Geometry>  // cross products
#include <cstddef>
#include <cstdint>

namespace grainflow {

using Vec3 = Eigen::Vector3d;
using Index = std::ptrdiff_t;

/// Standard gravity, pointing in -z (the column axis is z, the inlet is at z = 0).
inline constexpr double standard_gravity = 9.81;
inline constexpr double pi = 3.14159265358979323846;

inline Vec3 gravity_vector() { return {0.0, 0.0, -standard_gravity}; }

inline constexpr double sphere_volume(double radius) { return 4.0 / 3.0 * pi * radius * radius * radius; }

}  // namespace grainflow

/// Forces inlining of small kernels called in per-contact loops (the compiler's heuristics give
/// up on them once the loop body is large).
#if defined(__GNUC__)
#define GRAINFLOW_INLINE [[gnu::always_inline]] inline
#else
#define GRAINFLOW_INLINE inline
#endif

/// Asks the processor to fetch, for writing, the cache line at `address` ahead of its use.
#if defined(__GNUC__)
#define GRAINFLOW_PREFETCH_FOR_WRITE(address) __builtin_prefetch((address), 1)
#else
#define GRAINFLOW_PREFETCH_FOR_WRITE(address) ((void)(address))
#endif
