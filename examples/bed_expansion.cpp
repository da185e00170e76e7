// bed_expansion: the expanded heights of a segregated binary liquid-fluidized bed (each species a
// homogeneous layer) at a list of superficial velocities, by Richardson and Zaki's law and by the
// drag closures' own force balance (correlations/expansion.hpp): the references the coupled runs of
// the 3 + 8 mm validation bed are compared with. Writes DIR/expansion.csv.
//
//   bed_expansion --column-diameter 0.05 --d-small 0.003 --d-large 0.008 --mass-small 0.12 --mass-large 0.12
#include <grainflow/app/options.hpp>
#include <grainflow/correlations/expansion.hpp>
#include <grainflow/correlations/terminal_velocity.hpp>
#include <grainflow/coupling/drag/di_felice.hpp>
#include <grainflow/coupling/drag/ergun_wen_yu.hpp>
#include <grainflow/io/atomic_file.hpp>
#include <grainflow/media.hpp>
#include <algorithm>
#include <array>
#include <filesystem>
#include <fmt/core.h>
#include <string>

using namespace grainflow;

int main(int argc, char** argv) {
    return app::run_program(argc, argv, [](int argc, char** argv) {
        app::Options opt{"bed_expansion",
                         "Expanded layer heights of a segregated binary liquid-fluidized bed: Richardson-Zaki and the "
                         "closures' homogeneous balance."};
        opt.add_double("column-diameter", 0.05, "column inner diameter [m]", {.min = 0.0, .min_open = true, .max = 10.0});
        opt.add_double("d-small", 3e-3, "diameter of the small particles [m]", {.min = 0.0, .min_open = true, .max = 0.1});
        opt.add_double("d-large", 8e-3, "diameter of the large particles [m]", {.min = 0.0, .min_open = true, .max = 0.1});
        opt.add_double("mass-small", 0.12, "mass of the small species [kg]", {.min = 0.0, .max = 1e4});
        opt.add_double("mass-large", 0.12, "mass of the large species [kg]", {.min = 0.0, .max = 1e4});
        opt.add_double("density", 2230.0, "particle density [kg/m3]", {.min = 0.0, .min_open = true, .max = 1e5});
        opt.add_double("rho-f", 1000.0, "fluid density [kg/m3]", {.min = 0.0, .min_open = true, .max = 3e4});
        opt.add_double("mu-f", 1e-3, "fluid dynamic viscosity [Pa s]", {.min = 0.0, .min_open = true, .max = 100.0});
        opt.add_double("packed-void-fraction", 0.4, "fluid fraction of a layer that is not fluidized",
                       {.min = 0.0, .min_open = true, .max = 1.0, .max_open = true});
        opt.add_double_list("us", {0.141, 0.149, 0.156, 0.163, 0.170}, "superficial velocities [m/s]",
                          {.min = 0.0, .min_open = true, .max = 100.0});
        opt.add_string("out", "results/bed_expansion", "output directory");
        if (!opt.parse(argc, argv)) return 0;

        const media::Fluid fluid = media::custom(opt.real("rho-f"), opt.real("mu-f"), "liquid");
        const double rho_p = opt.real("density"), big_d = opt.real("column-diameter");
        const double area = pi * 0.25 * big_d * big_d, af_packed = opt.real("packed-void-fraction");
        const std::array<double, 2> d = {opt.real("d-small"), opt.real("d-large")};
        const std::array<double, 2> mass = {opt.real("mass-small"), opt.real("mass-large")};
        const coupling::drag::DiFelice difelice;
        // Gidaspow's original sharp switch: at af = 1 it is Wen-Yu's Schiller-Naumann sphere alone
        // (the smooth blend keeps 0.6 % of Ergun there, which lowers u_t by 2 %).
        const coupling::drag::ErgunWenYu gidaspow;

        // Per species: the standard terminal velocity (Schiller-Naumann, Gidaspow's single-particle
        // limit) and Richardson-Zaki's exponent with the wall effect d / D.
        std::array<double, 2> ut{}, n{};
        double carry_out = 1e300;  // the lowest Us that carries a species out under one of the models
        for (int s = 0; s < 2; ++s) {
            ut[s] = correlations::terminal_velocity(gidaspow, fluid, d[s], rho_p);
            const double ut_difelice = correlations::terminal_velocity(difelice, fluid, d[s], rho_p);
            carry_out = std::min({carry_out, ut[s], ut_difelice});
            n[s] = correlations::richardson_zaki_exponent(fluid.density * ut[s] * d[s] / fluid.viscosity, d[s] / big_d);
            fmt::print("bed_expansion: {} mm beads: u_t {:.4g} m/s (standard drag curve; Di Felice's {:.4g}), "
                       "Richardson-Zaki n = {:.3f}\n",
                       1e3 * d[s], ut[s], ut_difelice, n[s]);
        }
        // A layer at af = 1 has left the bed and has no height: say so rather than report one.
        for (double us : opt.real_list("us"))
            if (!(us < carry_out))
                grainflow::detail::fail("--us {} m/s is at or above {:.4g} m/s, the terminal velocity of a species under "
                                        "one of the models: that layer would be carried out of the bed; give "
                                        "velocities below it",
                                        us, carry_out);
        auto height = [&](int s, double af) {
            return correlations::layer_height(mass[static_cast<std::size_t>(s)], rho_p, area, af);
        };
        std::string csv = "us,af_small_rz,af_large_rz,af_small_difelice,af_large_difelice,af_small_gidaspow,"
                          "af_large_gidaspow,richardson_zaki_total_m,difelice_total_m,gidaspow_total_m,"
                          "richardson_zaki_small_m,richardson_zaki_large_m,difelice_small_m,difelice_large_m\n";
        fmt::print("  {:>7} | {:^23} | {:^23} | {:^23} | total height [m]\n", "Us", "Richardson-Zaki af",
                   "Di Felice af", "Gidaspow af");
        fmt::print("  {:>7} | {:>11} {:>11} | {:>11} {:>11} | {:>11} {:>11} | {:>7} {:>7} {:>7}\n", "[m/s]", "small",
                   "large", "small", "large", "small", "large", "R-Z", "DiFel.", "Gidasp.");
        for (double us : opt.real_list("us")) {
            std::array<double, 2> rz{}, df{}, gd{};
            for (int s = 0; s < 2; ++s) {
                rz[s] = std::max(af_packed, correlations::richardson_zaki_void_fraction(us, ut[s], n[s]));
                df[s] = correlations::homogeneous_void_fraction(difelice, fluid, d[s], rho_p, us, af_packed);
                gd[s] = correlations::homogeneous_void_fraction(gidaspow, fluid, d[s], rho_p, us, af_packed);
            }
            const double h_rz = height(0, rz[0]) + height(1, rz[1]);
            const double h_df = height(0, df[0]) + height(1, df[1]);
            const double h_gd = height(0, gd[0]) + height(1, gd[1]);
            fmt::print("  {:>7.3f} | {:>11.4f} {:>11.4f} | {:>11.4f} {:>11.4f} | {:>11.4f} {:>11.4f} | {:>7.4f} {:>7.4f} "
                       "{:>7.4f}\n",
                       us, rz[0], rz[1], df[0], df[1], gd[0], gd[1], h_rz, h_df, h_gd);
            csv += fmt::format("{},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g}\n",
                               us, rz[0], rz[1], df[0], df[1], gd[0], gd[1], h_rz, h_df, h_gd, height(0, rz[0]),
                               height(1, rz[1]), height(0, df[0]), height(1, df[1]));
        }
        fmt::print("  (a layer at its packed fluid fraction {} is not fluidized; a layer at 1 would be carried out)\n",
                   af_packed);
        const std::filesystem::path out = opt.text("out");
        std::filesystem::create_directories(out);
        io::write_file_atomically(out / "expansion.csv", csv);
        fmt::print("written {}\n", (out / "expansion.csv").string());
        return 0;
    });
}
