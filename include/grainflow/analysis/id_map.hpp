#pragma once
// Stable particle identity -> slot of a reference table, independent of the array order.
#include <grainflow/core/error.hpp>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

namespace grainflow::analysis::detail {

/// Maps particle ids to slots 0..n-1 by a dense table indexed by id (ParticleSet gives ids
/// 0, 1, 2, ... in order of creation, so the table is about as long as the particle count).
/// Lookup is O(1); ids never registered map to `none`.
class IdMap {
public:
    static constexpr std::uint32_t none = std::numeric_limits<std::uint32_t>::max();

    /// Registers ids[k] as slot k. Throws on a duplicate id or ids far sparser than dense.
    void assign(std::span<const std::uint64_t> ids) {
        std::uint64_t max_id = 0;
        for (auto id : ids) max_id = std::max(max_id, id);
        const std::uint64_t limit = 16 * static_cast<std::uint64_t>(ids.size()) + (1u << 20);
        if (!ids.empty() && max_id >= limit)
            grainflow::detail::fail("particle id {} is far beyond the {} particles tracked; ids must be dense "
                                    "(0, 1, 2, ... as ParticleSet::add assigns them)", max_id, ids.size());
        slot_.assign(ids.empty() ? 0 : max_id + 1, none);
        for (std::size_t k = 0; k < ids.size(); ++k) {
            if (slot_[ids[k]] != none) grainflow::detail::fail("particle id {} appears twice in the particle set", ids[k]);
            slot_[ids[k]] = static_cast<std::uint32_t>(k);
        }
    }
    std::uint32_t operator[](std::uint64_t id) const { return id < slot_.size() ? slot_[id] : none; }

    /// Restart state (core/state.hpp): the table.
    template <class V>
    void visit_state(V&& v) {
        v("slots", slot_);
    }
    /// True when every registered slot is below `slots` (a check after restoring).
    bool slots_below(std::size_t slots) const {
        for (auto s : slot_)
            if (s != none && s >= slots) return false;
        return true;
    }

private:
    std::vector<std::uint32_t> slot_;
};

}  // namespace grainflow::analysis::detail
