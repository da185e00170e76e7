#pragma once
#include <grainflow/core/types.hpp>
#include <grainflow/fluid/grid.hpp>
#include <concepts>
#include <span>

namespace grainflow::concepts {

/// The part of the grid a fluid solver steps (fluid/domain.hpp): the cell layers [layer_begin,
/// layer_end) along z that are its own, whether it holds the inlet (bottom) and outlet (top)
/// planes, how a field's halo layers (layer_begin - 1 and layer_end) are refreshed from the
/// domains that own them, and the reductions over all domains of the values a step shares
/// (maxima, and sums in a fixed order, so that a run repeats bit for bit). A field passed to
/// refresh_halo is z-major with `layer` values per cell layer (a staggered component's nodes
/// included: node layer k of every component is refreshed as cell layer k).
template <class D>
concept FluidDomain = std::copy_constructible<D> &&
                      requires(D d, const D cd, const fluid::Grid& g, std::span<double> field, Index layer, double v,
                               bool b) {
                          { d.attach(g) };
                          { cd.layer_begin() } -> std::convertible_to<int>;
                          { cd.layer_end() } -> std::convertible_to<int>;
                          { cd.has_bottom() } -> std::convertible_to<bool>;
                          { cd.has_top() } -> std::convertible_to<bool>;
                          { cd.lead() } -> std::convertible_to<bool>;
                          { cd.refresh_halo(field, layer) };
                          { cd.max(v) } -> std::convertible_to<double>;
                          { cd.sum(v) } -> std::convertible_to<double>;
                          { cd.any(b) } -> std::convertible_to<bool>;
                      };

}  // namespace grainflow::concepts
