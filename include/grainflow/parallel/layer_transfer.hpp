#pragma once
// Cell fields between two cuts of the grid into z-slabs: a field every rank holds whole, each
// layer current on the rank that computes it (its "own" slab of one cut), copied to the ranks
// that read it (their "reach", the layers of the other cut's slab and its halo). The coupled model
// over ranks cuts its particles by their count and its fluid by its cells
// (parallel/distributed_cfd_dem.hpp): the mapping's fields go from the first cut to the second, the
// fluid's cell values back. With one cut for both, a transfer to the slab and its one-layer halo
// is the slab's halo refresh.
//
//   const LayerTransfer to_fluid(comm, grid.nz(), {dem_k0, dem_k1}, {fluid_k0 - 1, fluid_k1 + 1});
//   to_fluid.refresh_halo(af, grid.layer_size());   // collective
#include <grainflow/core/error.hpp>
#include <grainflow/core/types.hpp>
#include <grainflow/parallel/communicator.hpp>
#include <algorithm>
#include <span>
#include <vector>

namespace grainflow::parallel {

/// Cell layers [begin, end) along z.
struct LayerRange {
    int begin = 0, end = 0;
    bool empty() const { return end <= begin; }
};

class LayerTransfer {
public:
    /// `own`: the layers this rank computes (the ranks' own ranges do not overlap); `reach`: the
    /// layers it reads, clipped to the grid's `layers`. Collective.
    LayerTransfer(const Communicator& comm, int layers, LayerRange own, LayerRange reach) : comm_(comm) {
        reach.begin = std::max(reach.begin, 0);
        reach.end = std::min(reach.end, layers);
        struct Ranges {
            LayerRange own, reach;
        };
        const std::vector<Ranges> all = comm_.all_gather(Ranges{own, reach});
        const auto n = static_cast<std::size_t>(comm_.size());
        send_.assign(n, {});
        recv_.assign(n, {});
        for (std::size_t q = 0; q < n; ++q) {
            if (static_cast<int>(q) == comm_.rank()) continue;
            const LayerRange mine = all[q].own;
            if (!mine.empty() && !own.empty() && mine.begin < own.end && own.begin < mine.end)
                grainflow::detail::fail("the layers rank {} computes, [{}, {}), overlap those of rank {}, [{}, {}): "
                                        "each layer of a cut belongs to one rank",
                                        comm_.rank(), own.begin, own.end, q, mine.begin, mine.end);
            send_[q] = overlap(own, all[q].reach);
            recv_[q] = overlap(all[q].own, reach);
        }
        send_spans_.resize(n);
        recv_spans_.resize(n);
    }

    /// The layers of `field` (z-major, `layer` values per cell layer) that this rank reads and
    /// others compute, from them (collective; nothing allocated).
    void refresh_halo(std::span<double> field, Index layer) const {
        const auto l = static_cast<std::size_t>(layer);
        auto part = [&](const LayerRange& r) {
            return r.empty() ? std::span<double>()
                             : field.subspan(static_cast<std::size_t>(r.begin) * l,
                                             static_cast<std::size_t>(r.end - r.begin) * l);
        };
        for (std::size_t q = 0; q < send_.size(); ++q) {
            send_spans_[q] = part(send_[q]);
            recv_spans_[q] = part(recv_[q]);
        }
        comm_.exchange_known<double>(send_spans_, recv_spans_);
    }

    /// The layers this rank sends to rank q and receives from it.
    LayerRange sent_to(int q) const { return send_[static_cast<std::size_t>(q)]; }
    LayerRange received_from(int q) const { return recv_[static_cast<std::size_t>(q)]; }

private:
    static LayerRange overlap(LayerRange a, LayerRange b) {
        const LayerRange r{std::max(a.begin, b.begin), std::min(a.end, b.end)};
        return r.empty() ? LayerRange{} : r;
    }

    Communicator comm_;
    std::vector<LayerRange> send_, recv_;
    mutable std::vector<std::span<const double>> send_spans_;
    mutable std::vector<std::span<double>> recv_spans_;
};

}  // namespace grainflow::parallel
