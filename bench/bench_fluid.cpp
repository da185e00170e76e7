// bench_fluid: PISO steps (2 correctors) on the paper's medium grid, 37 x 39 x 105 cells over the
// D 0.14 m x H 0.45 m column, water at Us = 0.087 m/s through a prescribed dense bed in the lower
// 0.1 m. Prints the pressure iterations per solve, compares the multigrid pressure solver with
// Eigen's Jacobi-preconditioned CG on the same system, and ends with cfd_steps_per_second=<n>.
//
// GCC 12 with -march=native reports a false -Wmaybe-uninitialized in the AVX-512 reductions that
// Eigen's ConjugateGradient inlines; the location is the compiler's intrinsics header, so only a
// pragma ahead of every include silences it.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <grainflow/app/options.hpp>
#include <grainflow/fluid/linear_solver/eigen_cg.hpp>
#include <grainflow/fluid/vans_piso.hpp>
#include "prescribed_bed.hpp"
#include <chrono>
#include <cmath>
#include <fmt/core.h>
#include <vector>

using namespace grainflow;

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

struct Timing {
    double seconds = 0.0, assemble = 0.0, predictor = 0.0, pressure = 0.0;
    int steps = 0;
    long iterations = 0, solves = 0;
};

template <class Fluid>
Timing timed_steps(Fluid& fl, int steps, double dt) {
    Timing t;
    for (int n = 0; n < steps; ++n) {
        bench::set_bed(fl, fl.time() + dt);  // the coupling's work, outside the timed step
        const auto t0 = Clock::now();
        const auto& st = fl.step(dt);
        t.seconds += seconds_since(t0);
        t.assemble += st.assemble_seconds;
        t.predictor += st.predictor_seconds;
        t.pressure += st.pressure_seconds;
        t.iterations += st.pressure_iterations;
        t.solves += st.pressure_solves;
        ++t.steps;
    }
    return t;
}

}  // namespace

int main(int argc, char** argv) {
    app::limit_openmp_spinning(argv);  // waiting threads soon sleep: a shared machine
    return app::run_program(argc, argv, [](int argc, char** argv) {
        app::Options opt{"bench_fluid", "PISO steps on the medium grid through a prescribed dense bed."};
        opt.add_int("threads", 1, "OpenMP threads", {.min = 1, .max = 1024});
        opt.add_int("steps", 40, "timed PISO steps", {.min = 1, .max = 100000});
        opt.add_int("warmup", 10, "untimed steps first", {.min = 0, .max = 100000});
        opt.add_int("compare-steps", 5, "timed steps with Eigen's CG as the pressure solver (0: skip)",
                    {.min = 0, .max = 100000});
        opt.add_int_list("cells", {37, 39, 105}, "fluid cells NX,NY,NZ", {.min = 3, .max = 100000}, 3);
        opt.add_double("dt", 2e-4, "CFD time step [s]", {.min = 0.0, .min_open = true});
        opt.add_double("us", 0.087, "inlet superficial velocity [m/s]", {.min = 0.0, .min_open = true});
        opt.add_int("mg-smooth", 2, "multigrid Gauss-Seidel sweeps before and after the coarse correction",
                    {.min = 1, .max = 10});
        opt.add_double("mg-coarse-scale", 0.5, "multigrid coarse-operator scale", {.min = 0.0, .min_open = true, .max = 1.0});
        if (!opt.parse(argc, argv)) return 0;
        fluid::solvers::MultigridSettings mgs;
        mgs.pre_smooth = mgs.post_smooth = static_cast<int>(opt.integer("mg-smooth"));
        mgs.coarse_scale = opt.real("mg-coarse-scale");
        const auto& c = opt.int_list("cells");
        const auto column = geometry::Column::cylinder(0.14, 0.45);
        fluid::Grid grid(column, {static_cast<int>(c[0]), static_cast<int>(c[1]), static_cast<int>(c[2])});
        const fluid::FluidProperties water{.density = 1000.0, .viscosity = 1e-3};
        const ExecutionContext execution{static_cast<int>(opt.integer("threads"))};
        const fluid::PisoSettings piso{.inlet_velocity = opt.real("us"), .execution = execution};
        const double dt = opt.real("dt");
        fmt::print("bench_fluid: {} ; {} x {} x {} cells, {} open; water, Us {} m/s, dt {} s, {} thread(s)\n",
                   column.describe(), grid.nx(), grid.ny(), grid.nz(), grid.open_cell_count(), opt.real("us"), dt,
                   opt.integer("threads"));

        fluid::VansPiso<fluid::solvers::Multigrid> mg(grid, water, piso, fluid::solvers::Multigrid(mgs));
        bench::warm_up(mg, static_cast<int>(opt.integer("warmup")), dt);
        const Timing t = timed_steps(mg, static_cast<int>(opt.integer("steps")), dt);
        const auto& st = mg.last_stats();
        fmt::print("multigrid-pcg ({} levels): {} steps in {:.3f} s = {:.2f} ms/step; pressure iterations per solve "
                   "{:.2f} (last step: {} + {}, residual {:.2e} -> {:.2e}); velocity sweeps {}; max Courant {:.3f}; "
                   "max divergence {:.2e}\n",
                   mg.pressure_solver().levels(), t.steps, t.seconds, 1e3 * t.seconds / t.steps,
                   static_cast<double>(t.iterations) / t.solves, st.pressure[0].iterations, st.pressure[1].iterations,
                   st.pressure[0].initial_residual, st.pressure[1].final_residual, st.velocity_sweeps, st.max_courant,
                   st.max_divergence);

        fmt::print("  per step: momentum assembly {:.2f} ms, predictor {:.2f} ms, pressure (set-up + {} solves) {:.2f} "
                   "ms, rest {:.2f} ms\n",
                   1e3 * t.assemble / t.steps, 1e3 * t.predictor / t.steps, piso.correctors, 1e3 * t.pressure / t.steps,
                   1e3 * (t.seconds - t.assemble - t.predictor - t.pressure) / t.steps);
        // The same system (last step, last corrector), solved from zero by both solvers.
        {
            const auto& a = mg.pressure_system();
            const auto& b = mg.pressure_rhs();
            const fluid::SolveControl ctl{piso.pressure_tolerance, st.reference_velocity * grid.face_area(2), 5000};
            std::vector<double> x(b.size(), 0.0);
            fluid::solvers::Multigrid m(mgs);
            m.set_execution(execution);
            auto t0 = Clock::now();
            m.setup(a);
            const double m_setup = seconds_since(t0);
            t0 = Clock::now();
            const auto ms = m.solve(a, b, x, ctl);
            const double m_solve = seconds_since(t0);
            std::fill(x.begin(), x.end(), 0.0);
            fluid::solvers::EigenCG e;
            e.set_execution(execution);
            t0 = Clock::now();
            e.setup(a);
            const double e_setup = seconds_since(t0);
            t0 = Clock::now();
            const auto es = e.solve(a, b, x, ctl);
            const double e_solve = seconds_since(t0);
            fmt::print("cold solve of one pressure system ({} unknowns, ||r|| <= {} u_ref dx dy):\n", grid.open_cell_count(),
                       piso.pressure_tolerance);
            fmt::print("  multigrid-pcg   : {:4d} iterations, set-up {:.2f} ms, solve {:.2f} ms, residual {:.2e}\n",
                       ms.iterations, 1e3 * m_setup, 1e3 * m_solve, ms.final_residual);
            fmt::print("  eigen-jacobi-cg : {:4d} iterations, set-up {:.2f} ms, solve {:.2f} ms, residual {:.2e}\n",
                       es.iterations, 1e3 * e_setup, 1e3 * e_solve, es.final_residual);
        }
        if (opt.integer("compare-steps") > 0) {
            fluid::VansPiso<fluid::solvers::EigenCG> cg(grid, water, piso);
            bench::warm_up(cg, static_cast<int>(opt.integer("warmup")), dt);
            const Timing tc = timed_steps(cg, static_cast<int>(opt.integer("compare-steps")), dt);
            fmt::print("eigen-jacobi-cg as the PISO pressure solver: {:.2f} ms/step, pressure iterations per solve "
                       "{:.2f}\n",
                       1e3 * tc.seconds / tc.steps, static_cast<double>(tc.iterations) / tc.solves);
        }
        fmt::print("pressure_iterations_per_solve={:.2f}\n", static_cast<double>(t.iterations) / t.solves);
        fmt::print("cfd_steps_per_second={:.3f}\n", t.steps / t.seconds);
        return 0;
    });
}
