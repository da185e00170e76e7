#pragma once
// Where a model's parallel loops run. One value is given to every part of a coupled model (the
// DEM, the particle mapping, the fluid and its pressure solver), so that all of them run on the
// same team and none reads or sets OpenMP's global thread count (omp_set_num_threads would also
// change every other OpenMP loop of the program). Room for the MPI ranks of a distributed run.
#include <grainflow/core/error.hpp>
#ifdef _OPENMP
#include <omp.h>
#endif

namespace grainflow {

struct ExecutionContext {
    /// OpenMP threads of every parallel loop of the part; 0: omp_get_max_threads() (OMP_NUM_THREADS,
    /// else the cores) when the part is built.
    int threads = 0;

    /// The thread count the loops use (>= 1): `threads`, or omp_get_max_threads() for 0; 1 without
    /// OpenMP.
    int thread_count() const {
        validate();
#ifdef _OPENMP
        return threads > 0 ? threads : omp_get_max_threads();
#else
        return 1;
#endif
    }
    /// This context with its thread count fixed: what a part keeps, so that a later change of the
    /// OpenMP default does not change the part's team.
    ExecutionContext resolved() const { return {thread_count()}; }

    void validate() const {
        if (threads < 0 || threads > 1024)
            grainflow::detail::fail("execution context threads = {} is out of range: it must lie in [0, 1024] (0: all "
                                    "the threads OpenMP offers)",
                                    threads);
    }
    bool operator==(const ExecutionContext&) const = default;
};

}  // namespace grainflow
