// bench_memory: the rate at which one thread streams a working set of a given size through the
// memory hierarchy (the triad a = b + s c over three arrays of doubles that together hold the
// set), for each size asked. It is the machine's side of the DEM's scale question (docs/
// performance.md, section 3, "What the 540,000-bead rate is bounded by"): a kernel whose time is
// its streamed bytes slows between a working set the last-level cache holds and one it does not
// by the ratio printed here. Counts the bytes the loop reads and writes (two read, one written;
// the write-allocate read is not counted). One line per size: `<MB> MB: <GB/s> GB/s`.
#include <grainflow/app/options.hpp>
#include <chrono>
#include <cstddef>
#include <fmt/core.h>
#include <vector>

using namespace grainflow;

int main(int argc, char** argv) {
    return app::run_program(argc, argv, [](int argc, char** argv) {
        app::Options opt{"bench_memory", "Times one thread streaming working sets of the given sizes."};
        opt.add_double_list("megabytes", {8, 39, 128, 342},
                            "working-set sizes [MB, 1e6 bytes] (39 and 342: bench_dem's peak resident set at 45,102 "
                            "and 540,000 beads)",
                            {.min = 0.01, .max = 8000});
        opt.add_double("bytes-per-size", 4e9, "bytes to stream per size (sets the repetitions)", {.min = 1e6});
        if (!opt.parse(argc, argv)) return 0;
        double first_rate = 0.0;
        for (double mb : opt.real_list("megabytes")) {
            const auto n = static_cast<std::size_t>(mb * 1e6 / (3 * sizeof(double)));
            std::vector<double> a(n, 1.0), b(n, 2.0), c(n, 3.0);
            const double per_pass = 3.0 * sizeof(double) * static_cast<double>(n);
            const long passes = static_cast<long>(opt.real("bytes-per-size") / per_pass) + 1;
            for (std::size_t i = 0; i < n; ++i) a[i] = b[i] + 0.5 * c[i];  // pages touched before timing
            const auto t0 = std::chrono::steady_clock::now();
            for (long pass = 0; pass < passes; ++pass) {
                for (std::size_t i = 0; i < n; ++i) a[i] = b[i] + 0.5 * c[i];
                b[static_cast<std::size_t>(pass) % n] = a[(static_cast<std::size_t>(pass) * 7) % n];  // passes depend on each other
            }
            const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            const double rate = static_cast<double>(passes) * per_pass / seconds / 1e9;
            if (first_rate == 0.0) first_rate = rate;
            fmt::print("{:8.2f} MB: {:6.2f} GB/s ({:.3f} of the first size's; checksum {})\n", mb, rate,
                       rate / first_rate, a[n / 2]);
        }
        return 0;
    });
}
