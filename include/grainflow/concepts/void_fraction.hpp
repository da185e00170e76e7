#pragma once
#include <grainflow/core/types.hpp>
#include <grainflow/fluid/grid.hpp>
#include <array>
#include <concepts>
#include <cstddef>
#include <string_view>

namespace grainflow::coupling {

/// One share of a particle: the fluid cell (grid.index) that receives it and the fraction of the
/// particle's volume it stands for.
struct SubVolume {
    Index cell = -1;
    double weight = 0.0;
};

/// A void-fraction scheme: how a sphere of radius r centred at x is shared among fluid cells.
///
/// The scheme splits the particle into a fixed, small number of parts and names the open cell
/// that receives each one. The coupling uses the same parts for everything it maps onto the
/// grid (solid volume, hence af; the implicit exchange coefficient K; the explicit source K v_p;
/// the mean particle velocity), so that the fluid feels exactly the drag the particles feel.
///
/// Requirements on a model of the concept:
/// - `S::max_parts`: a compile-time bound on the parts of one particle (>= 1), so that callers
///   hold the result in a `std::array<SubVolume, S::max_parts>` and nothing is allocated.
/// - `s.split(grid, x, r, out)`: fills out[0..n) and returns n. The cells are distinct, open
///   (grid.is_open) and the weights are > 0 and sum to 1 (to rounding). A part that would fall
///   outside the fluid (outside the grid's box, outside the column's cross-section, or in a closed
///   cut cell) goes to the cell of the centre instead. n = 0 means the centre itself has no open
///   cell nearby (the particle has left the column): the caller reports it. noexcept, no
///   allocation, safe to call concurrently.
/// - `S::name`: short identifier used in output and on the command line.
template <class S>
concept VoidFractionScheme =
    std::default_initializable<S> && std::copy_constructible<S> && requires { S::max_parts; } &&
    (S::max_parts >= 1) &&
    requires(const S& s, const fluid::Grid& g, const Vec3& x, double r, std::array<SubVolume, S::max_parts>& out) {
        { s.split(g, x, r, out) } noexcept -> std::same_as<int>;
        { S::name } -> std::convertible_to<std::string_view>;
    };

/// Calls f(SubVolume) for each part of the particle (radius r at x); returns the number of parts
/// (0: the particle has no open cell, see above).
template <VoidFractionScheme S, class F>
int visit_sub_volumes(const S& scheme, const fluid::Grid& grid, const Vec3& x, double r, F&& f) {
    std::array<SubVolume, S::max_parts> parts;
    const int n = scheme.split(grid, x, r, parts);
    for (int k = 0; k < n; ++k) f(parts[static_cast<std::size_t>(k)]);
    return n;
}

}  // namespace grainflow::coupling
