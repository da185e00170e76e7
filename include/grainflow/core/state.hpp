#pragma once
// Restart state. Every stateful object lists what it needs to continue bit for bit in one member
// template, `visit_state(v)`, that calls `v(name, member)` for each member; io/checkpoint.hpp
// writes and reads a checkpoint through it. One list serves saving and restoring, so the two
// cannot drift apart, and the core library stays free of the file format.
//
// A member may be:
//  - an arithmetic scalar or bool;
//  - std::string;
//  - a `Bytewise` struct (stored as its bytes; a reader checks the size);
//  - std::vector<T> of arithmetic, Vec3 or `Bytewise` T;
//  - std::vector<std::vector<T>> of those (stored flattened, with offsets).
// A name may hold '/', which nests it in groups ("dem/pair_history"). Derived data (neighbour
// cells, force buffers, scratch) is not state: the object rebuilds it in `after_restore()`.
#include <grainflow/core/types.hpp>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace grainflow::state {

/// Plain data copied as bytes. Eigen's fixed-size vectors are standard layout and trivially
/// destructible but declare their copy constructor, so std::is_trivially_copyable rejects them;
/// their bytes are their value all the same.
template <class T>
concept Bytewise = std::is_standard_layout_v<T> && std::is_trivially_destructible_v<T> && !std::is_pointer_v<T> &&
                   !std::is_arithmetic_v<T>;

/// A visitor that puts `prefix/` before every name it passes on.
template <class V>
class Prefixed {
public:
    Prefixed(V& v, std::string_view prefix) : v_(v), prefix_(prefix) { prefix_ += '/'; }
    template <class T>
    void operator()(std::string_view name, T& member) {
        v_(prefix_ + std::string(name), member);
    }

private:
    V& v_;
    std::string prefix_;
};

/// Visits `obj`'s state under `prefix/`.
template <class V, class Obj>
void visit_nested(V& v, std::string_view prefix, Obj& obj) {
    Prefixed<V> p(v, prefix);
    obj.visit_state(p);
}

}  // namespace grainflow::state
