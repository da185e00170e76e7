#pragma once
// Load accumulation of the DEM: the padded per-particle records a run sums forces and torques in,
// the contiguous range of particles each thread owns while contacts are evaluated, and the
// per-thread spill buffers for loads on partners beyond a thread's range. It owns the summation
// order, and so the result's independence of thread scheduling.
#include <grainflow/core/large_pages.hpp>
#include <grainflow/core/types.hpp>
#include <grainflow/particles/particle_set.hpp>
#include <algorithm>
#include <cstdint>
#include <span>
#include <vector>

namespace grainflow::dem {

#if defined(__GNUC__)
/// Four doubles as one vector register (a GCC/Clang extension): a contact adds to a particle's
/// force in one aligned read-modify-write.
using Double4 = double __attribute__((vector_size(32)));
#else
struct Double4 {
    double v[4];
    double& operator[](int k) { return v[k]; }
    double operator[](int k) const { return v[k]; }
    Double4& operator+=(const Double4& o) {
        for (int k = 0; k < 4; ++k) v[k] += o.v[k];
        return *this;
    }
    Double4& operator-=(const Double4& o) {
        for (int k = 0; k < 4; ++k) v[k] -= o.v[k];
        return *this;
    }
};
#endif

/// The force and torque summed on one particle while a run evaluates contacts: one cache line,
/// each padded to four doubles. Measured against two Vec3 arrays: 6 % faster (the partner's
/// force and torque were six scalar read-modify-writes over two lines, and a 16-byte load of
/// what two 8-byte stores had just written stalls on store forwarding).
struct alignas(64) ParticleLoad {
    Double4 force;   // x, y, z, 0
    Double4 torque;  // x, y, z, 0

    static ParticleLoad of(const Vec3& f, const Vec3& t) {
        ParticleLoad l;
        l.force = Double4{f.x(), f.y(), f.z(), 0.0};
        l.torque = Double4{t.x(), t.y(), t.z(), 0.0};
        return l;
    }
    Vec3 force_vector() const { return {force[0], force[1], force[2]}; }
    Vec3 torque_vector() const { return {torque[0], torque[1], torque[2]}; }
};

/// The loads of every particle, the threads' ranges and their spill buffers.
///
/// Each thread owns a contiguous range of particles and writes their loads directly; loads on
/// partners beyond its range (j > i always in a half list) go to a small buffer of that thread,
/// added in thread order afterwards (add_spills), so the result does not depend on scheduling.
class LoadAccumulation {
public:
    std::size_t size() const { return load_.size(); }
    bool empty() const { return load_.empty(); }
    ParticleLoad* data() { return load_.data(); }
    const ParticleLoad* data() const { return load_.data(); }
    ParticleLoad& operator[](std::size_t i) { return load_[i]; }
    const ParticleLoad& operator[](std::size_t i) const { return load_[i]; }
    std::span<ParticleLoad> loads() { return load_; }

    /// First particle of thread t's range (range t is [begin(t), begin(t + 1))).
    std::size_t begin(int t) const { return range_begin_[static_cast<std::size_t>(t)]; }
    std::size_t end(int t) const { return range_begin_[static_cast<std::size_t>(t) + 1]; }

    /// Sizes the loads for the list's particles and places the threads' ranges and spill buffers
    /// for the half list `offsets`/`partners` (after every list build).
    ///
    /// The ranges share the work, not the particles: a particle costs about as much as one of its
    /// candidate pairs (the per-particle loads, walls and kicks against the pair gather), so
    /// range t starts where particles plus list entries before it reach t / threads of the total.
    /// In a fluidized bed, sorted by height, the dense bottom otherwise keeps one thread busy while
    /// the other, holding the dilute top, waits at the barrier.
    void prepare(std::span<const std::uint32_t> offsets, std::span<const std::uint32_t> partners, int threads) {
        const std::size_t n = offsets.size() - 1;
        load_.resize(n);
        range_begin_.resize(static_cast<std::size_t>(threads) + 1);
        const std::uint64_t total = n + static_cast<std::uint64_t>(offsets[n]);
        for (int t = 0; t <= threads; ++t) {
            const std::uint64_t target = total * static_cast<std::uint64_t>(t) / static_cast<std::uint64_t>(threads);
            std::size_t lo = 0, hi = n;  // the first i with i + offsets[i] >= target
            while (lo < hi) {
                const std::size_t mid = lo + (hi - lo) / 2;
                if (mid + offsets[mid] < target)
                    lo = mid + 1;
                else
                    hi = mid;
            }
            range_begin_[static_cast<std::size_t>(t)] = lo;
        }
        range_begin_[static_cast<std::size_t>(threads)] = n;
        spill_.resize(static_cast<std::size_t>(threads));
        for (int t = 0; t < threads; ++t) {
            std::size_t last = end(t);
            for (std::size_t i = begin(t); i < end(t); ++i)
                if (offsets[i + 1] > offsets[i]) last = std::max<std::size_t>(last, partners[offsets[i + 1] - 1] + 1);
            spill_[static_cast<std::size_t>(t)].resize(last - end(t));
        }
    }

    /// Thread t's spill buffer, emptied: entry k stands for particle end(t) + k.
    ParticleLoad* clear_spill(int t) {
        auto& s = spill_[static_cast<std::size_t>(t)];
        std::fill(s.begin(), s.end(), ParticleLoad{});
        return s.data();
    }

    /// Adds to thread t's range the loads the threads before it spilled there. A thread spills
    /// only beyond its range, so they come from the threads before it; they are added in thread
    /// order, for every particle the order a serial sum would take. After a barrier: every
    /// thread must have finished its contacts.
    void add_spills(int t) {
        const std::size_t lo_t = begin(t), hi_t = end(t);
        for (int s = 0; s < t; ++s) {
            const std::size_t base = end(s);
            const auto& from_s = spill_[static_cast<std::size_t>(s)];
            const std::size_t lo = std::max(base, lo_t), hi = std::min(base + from_s.size(), hi_t);
            const ParticleLoad* from = from_s.data();
            for (std::size_t k = lo; k < hi; ++k) {
                load_[k].force += from[k - base].force;
                load_[k].torque += from[k - base].torque;
            }
        }
    }

    /// The particle set's force and torque into the loads (the caller, as the fluid coupling,
    /// may have changed them since the last run), and back when a run ends.
    void fetch(std::span<const Vec3> force, std::span<const Vec3> torque, int threads) {
        const std::size_t n = force.size();
#pragma omp parallel for num_threads(threads) schedule(static)
        for (std::size_t i = 0; i < n; ++i) load_[i] = ParticleLoad::of(force[i], torque[i]);
    }
    void publish(std::span<Vec3> force, std::span<Vec3> torque, int threads) const {
        const std::size_t n = force.size();
#pragma omp parallel for num_threads(threads) schedule(static)
        for (std::size_t i = 0; i < n; ++i) {
            force[i] = load_[i].force_vector();
            torque[i] = load_[i].torque_vector();
        }
    }

    /// Re-orders the loads with the particles (mid-run they hold the base forces of the step).
    void permute(std::span<const std::uint32_t> old_of_new) {
        if (!load_.empty()) particles::permute_rows(load_, old_of_new);
    }

private:
    LargePageVector<ParticleLoad> load_;            // the force and torque a run sums on
    std::vector<std::size_t> range_begin_;          // thread t owns [range_begin_[t], range_begin_[t + 1])
    std::vector<std::vector<ParticleLoad>> spill_;  // per thread: loads on partners beyond its range
};

}  // namespace grainflow::dem
