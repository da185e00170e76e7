// pipe_flow: laminar flow through the empty column (Hagen-Poiseuille in the cylinder), run to
// steady state; writes DIR/summary.json and the fields DIR/fluid.h5 + DIR/fluid.xdmf.
#include <grainflow/app/options.hpp>
#include <grainflow/fluid/field_output.hpp>
#include <grainflow/fluid/vans_piso.hpp>
#include <grainflow/io/summary_json.hpp>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fmt/core.h>

using namespace grainflow;

int main(int argc, char** argv) {
    app::limit_openmp_spinning(argv);  // waiting threads soon sleep: a shared machine
    return app::run_program(argc, argv, [](int argc, char** argv) {
        app::Options opt{"pipe_flow", "Laminar flow through the empty column, run to steady state."};
        opt.add_double("column-diameter", 0.05, "column inner diameter [m]", {.min = 0.0, .min_open = true});
        opt.add_double("column-height", 0.15, "column height [m]", {.min = 0.0, .min_open = true});
        opt.add_int_list("cells", {24, 24, 36}, "fluid cells NX,NY,NZ", {.min = 3, .max = 100000}, 3);
        opt.add_double("us", 0.01, "inlet superficial velocity [m/s]", {.min = 0.0, .min_open = true});
        opt.add_double("rho", 1000.0, "fluid density [kg/m3]", {.min = 0.0, .min_open = true});
        opt.add_double("mu", 0.1, "fluid dynamic viscosity [Pa s]", {.min = 0.0, .min_open = true});
        opt.add_double("end-time", 20.0, "stop here if not steady before [s]", {.min = 0.0, .min_open = true});
        opt.add_double("dt", 0.0, "CFD time step [s] (0: Courant number 0.25 at twice Us)", {.min = 0.0});
        opt.add_double("steady-tolerance", 1e-7, "steady when the centreline velocity changes less per step",
                       {.min = 0.0, .min_open = true});
        opt.add_int("threads", 0, "OpenMP threads (0: all cores)", {.min = 0, .max = 1024});
        opt.add_string("out", "results/pipe_flow", "output directory");
        if (!opt.parse(argc, argv)) return 0;

        const double d = opt.real("column-diameter"), h = opt.real("column-height"), us = opt.real("us");
        const double rho = opt.real("rho"), mu = opt.real("mu");
        const auto& c = opt.int_list("cells");
        const auto column = geometry::Column::cylinder(d, h);
        fluid::Grid grid(column, {static_cast<int>(c[0]), static_cast<int>(c[1]), static_cast<int>(c[2])});
        fluid::VansPiso<> fl(grid, {.density = rho, .viscosity = mu},
                             {.inlet_velocity = us, .execution = {static_cast<int>(opt.integer("threads"))}});
        const double hmin = std::min({grid.dx(), grid.dy(), grid.dz()});
        const double dt = opt.real("dt") > 0.0 ? opt.real("dt") : 0.25 * hmin / (2.0 * us);
        const double re = rho * us * d / mu;
        fmt::print("pipe_flow: {} ; {} x {} x {} cells ({} open), open cross-section {:.6g} m2 (pi D^2/4 = {:.6g})\n",
                   column.describe(), grid.nx(), grid.ny(), grid.nz(), grid.open_cell_count(), grid.open_cross_section(),
                   column.cross_section_area());
        fmt::print("  Us {} m/s, rho {} kg/m3, mu {} Pa s: Re = {:.3g}; dt {:.3g} s\n", us, rho, mu, re, dt);
        if (re > 2000.0) fmt::print("  warning: Re > 2000, the laminar solution may not be physical\n");

        fl.set_plug_flow();
        const auto t0 = std::chrono::steady_clock::now();
        const Vec3 probe{0.0, 0.0, 0.6 * h};
        double last = 0.0;
        long steps = 0;
        bool steady = false;
        while (fl.time() < opt.real("end-time") - 1e-12) {
            fl.step(std::min(dt, opt.real("end-time") - fl.time()));
            ++steps;
            const double cl = fl.velocity_at(probe).z();
            if (steps > 5 && std::abs(cl - last) < opt.real("steady-tolerance") * std::abs(cl)) {
                steady = true;
                break;
            }
            last = cl;
        }
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        const auto& st = fl.last_stats();
        const double centre = fl.velocity_at(probe).z();
        const double dp = fl.mean_pressure_at(0.0) - fl.mean_pressure_at(h);
        // Developed-flow gradient between 1/3 and 5/6 of the height (away from the entrance).
        const double z1 = h / 3.0, z2 = 5.0 * h / 6.0;
        const double grad = (fl.mean_pressure_at(z1) - fl.mean_pressure_at(z2)) / (z2 - z1);
        const double grad_hp = 32.0 * mu * us / (d * d);

        const std::filesystem::path out = opt.text("out");
        std::filesystem::create_directories(out);
        {
            io::GridSeries series(out / "fluid", fluid::grid_spec(grid));
            fluid::write_fields(series, fl);
        }
        io::SummaryJson s;
        s.set("centreline_velocity", centre);
        s.set("centreline_velocity_over_2us", centre / (2.0 * us));
        s.set("pressure_drop_pa", dp);
        s.set("pressure_gradient_pa_per_m", grad);
        s.set("pressure_gradient_hagen_poiseuille", grad_hp);
        s.set("inlet_flux", st.inlet_flux);
        s.set("outlet_flux", st.outlet_flux);
        s.set("max_divergence", st.max_divergence);
        s.set("max_courant", st.max_courant);
        s.set("reynolds_number", re);
        s.set("steady", steady);
        s.set("simulated_time", fl.time());
        s.set("cfd_steps", steps);
        s.set("wall_seconds", wall);
        s.write(out / "summary.json");
        fmt::print("  {} steps to t = {:.4g} s ({}), {:.2f} s wall\n", steps, fl.time(), steady ? "steady" : "not steady",
                   wall);
        fmt::print("  centreline {:.6g} m/s = {:.4f} x 2 Us; dp/dz {:.6g} Pa/m = {:.4f} x 32 mu U / D^2\n", centre,
                   centre / (2.0 * us), grad, grad / grad_hp);
        fmt::print("  pressure drop inlet - outlet {:.6g} Pa; inlet flux {:.6e} m3/s, outlet {:.6e} m3/s; max "
                   "divergence {:.2e}\n",
                   dp, st.inlet_flux, st.outlet_flux, st.max_divergence);
        fmt::print("results in {}: summary.json, fluid.h5, fluid.xdmf\n", out.string());
        return steady ? 0 : 1;
    });
}
