#pragma once
#include <grainflow/concepts/drag_closure.hpp>
#include <grainflow/coupling/drag/ergun_wen_yu.hpp>
#include <string_view>

namespace grainflow::coupling::drag {

/// Huilin and Gidaspow (2003): Gidaspow's Ergun / Wen-Yu drag with the smooth switch
/// phi = 1/2 + atan(150 * 1.75 (af - 0.8)) / pi (see ErgunWenYu), as a closure of its own name,
/// so that programs and tables can choose it like any other. The same arithmetic as
/// `ErgunWenYu{.switching = ErgunWenYu::Switching::smooth}`.
struct HuilinGidaspow : ErgunWenYu {
    static constexpr std::string_view name = "huilin-gidaspow";
    HuilinGidaspow() noexcept { switching = Switching::smooth; }
};

static_assert(DragClosure<HuilinGidaspow>);

}  // namespace grainflow::coupling::drag
