#pragma once
// Reproducible parallel sums. An OpenMP `reduction(+ : s)` adds the threads' partial sums in the
// order the threads finish, so with three or more threads the last bits of a sum, and everything
// computed from it (a solver's iteration count, the fields), change from run to run. Here every
// thread sums its static block into its own slot and the slots are added in thread order: the
// same inputs and thread count give bitwise the same sum.
#include <grainflow/core/types.hpp>
#include <algorithm>
#include <array>
#include <cstddef>
#ifdef _OPENMP
#include <omp.h>
#endif

namespace grainflow {

/// Sums K quantities over i in [0, n): `term(i, acc)` adds the terms of i to acc[0..K). Runs on
/// `threads` threads (0: omp_get_max_threads()) when `parallel`, serially otherwise.
template <std::size_t K, class Term>
std::array<double, K> ordered_sum(Index n, bool parallel, Term&& term, int threads = 0) {
    std::array<double, K> total{};
#ifdef _OPENMP
    if (parallel && n > 1) {
        constexpr int max_threads = 256;
        struct alignas(64) Slot {
            std::array<double, K> sum{};
        };
        Slot slots[max_threads];
        int used = 1;
#pragma omp parallel num_threads(std::min(threads > 0 ? threads : omp_get_max_threads(), max_threads))
        {
            const int t = omp_get_thread_num(), nt = omp_get_num_threads();
#pragma omp single
            used = nt;
            const Index begin = n * t / nt, end = n * (t + 1) / nt;
            std::array<double, K> acc{};
            for (Index i = begin; i < end; ++i) term(i, acc);
            slots[t].sum = acc;
        }
        for (int t = 0; t < used; ++t)
            for (std::size_t k = 0; k < K; ++k) total[k] += slots[t].sum[k];
        return total;
    }
#endif
    for (Index i = 0; i < n; ++i) term(i, total);
    return total;
}

}  // namespace grainflow
