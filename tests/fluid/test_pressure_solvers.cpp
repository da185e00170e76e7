// The two pressure solvers on the same system: the library's multigrid-preconditioned CG and
// Eigen's Jacobi-preconditioned CG must give the same pressure, on a system shaped as the fluid
// solver builds it (a cylinder cut out of a box of cells, face coefficients varying by a factor
// of ten as af and K do in a bed, a fixed pressure at the outlet).
//
// GCC 12 with -march=native reports a false -Wmaybe-uninitialized in the AVX-512 reductions that
// Eigen's ConjugateGradient inlines (as in bench_fluid); the location is the compiler's
// intrinsics header, so only a pragma ahead of every include silences it.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include "cut_cylinder_system.hpp"
#include <grainflow/core/random.hpp>
#include <grainflow/fluid/linear_solver/eigen_cg.hpp>
#include <grainflow/fluid/linear_solver/multigrid.hpp>
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

using namespace grainflow;

namespace {

double norm(const std::vector<double>& v) {
    double s = 0.0;
    for (double x : v) s += x * x;
    return std::sqrt(s);
}

}  // namespace

TEST_CASE("pressure solvers: multigrid-PCG and Eigen's CG give the same pressure on the same system", "[pressure]") {
    Random rng(7);
    const auto a = grainflow::testing::cut_cylinder_system(24, 20, 36, rng);
    const auto n = static_cast<std::size_t>(a.size());
    std::vector<double> b(n, 0.0);
    for (std::size_t c = 0; c < n; ++c)
        if (a.active[c]) b[c] = rng.uniform(-1.0, 1.0);
    const fluid::SolveControl ctl{.tolerance = 1e-11, .scale = norm(b), .max_iterations = 2000};

    fluid::solvers::Multigrid mg;
    fluid::solvers::EigenCG cg;
    mg.set_execution({2});
    cg.set_execution({2});
    mg.setup(a);
    cg.setup(a);
    std::vector<double> x_mg(n, 0.0), x_cg(n, 0.0);
    const auto s_mg = mg.solve(a, b, x_mg, ctl);
    const auto s_cg = cg.solve(a, b, x_cg, ctl);
    REQUIRE(s_mg.converged);
    REQUIRE(s_cg.converged);
    // The multigrid preconditioner is what pays: far fewer iterations than Jacobi's.
    CHECK(s_mg.iterations * 3 < s_cg.iterations);

    // Each solves the system: ||b - A x|| / ||b|| at the tolerance, checked here with A itself.
    std::vector<double> ax(n);
    for (const auto* x : {&x_mg, &x_cg}) {
        a.apply(*x, ax, 1);
        double r = 0.0;
        for (std::size_t c = 0; c < n; ++c)
            if (a.active[c]) r += (b[c] - ax[c]) * (b[c] - ax[c]);
        CHECK(std::sqrt(r) / norm(b) < 1e-10);
    }
    // And they agree: the relative gap is bounded by the condition number times the residual.
    std::vector<double> diff(n);
    for (std::size_t c = 0; c < n; ++c) diff[c] = x_mg[c] - x_cg[c];
    CHECK(norm(diff) / norm(x_cg) < 1e-7);
    // Inactive cells keep p = 0 in both.
    for (std::size_t c = 0; c < n; ++c)
        if (!a.active[c]) {
            CHECK(x_mg[c] == 0.0);
            CHECK(x_cg[c] == 0.0);
        }
}
