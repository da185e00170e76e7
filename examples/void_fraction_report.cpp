// void_fraction_report: maps a settled packing onto a fluid grid with each void-fraction scheme
// and reports what the alpha_min clamp had to do (cells with more solid than they hold), so that
// a scheme can be chosen for a bed before a run. Writes DIR/void_fraction_report.csv.
//
//   void_fraction_report --packing packing.csv --column-diameter 0.05 --column-height 0.7 --cells 17,17,238
#include <grainflow/app/options.hpp>
#include <grainflow/coupling/void_fraction/mapping.hpp>
#include <grainflow/coupling/void_fraction/spread.hpp>
#include <grainflow/fluid/grid.hpp>
#include <grainflow/io/atomic_file.hpp>
#include <grainflow/io/packing_csv.hpp>
#include <common/bed_options.hpp>
#include <algorithm>
#include <filesystem>
#include <fmt/core.h>
#include <string>

using namespace grainflow;
namespace vf = coupling::void_fraction;

namespace {

struct Row {
    std::string scheme;
    Index clipped_cells = 0;
    double clipped_share = 0.0;    ///< solid volume the clamp removed / particle volume
    double min_raw_af = 1.0;       ///< smallest 1 - Vs / V_open before the clamp
    double max_solids_whole = 0.0; ///< largest Vs / V over the uncut cells
    double parts_per_particle = 0.0;
};

template <class Scheme>
Row map_with(std::string label, const fluid::Grid& g, const particles::ParticleSet& p, Scheme scheme, double amin) {
    vf::ParticleMapping<Scheme> m(g, scheme, {.alpha_min = amin});
    m.map_volume(p);
    const auto& st = m.stats();
    Row r{std::move(label)};
    r.clipped_cells = st.clipped_cells;
    r.clipped_share = st.particle_volume > 0.0 ? st.clipped_volume / st.particle_volume : 0.0;
    r.min_raw_af = st.min_raw_void_fraction;
    for (Index c = 0; c < g.size(); ++c)
        if (g.open_fraction(c) == 1.0)
            r.max_solids_whole = std::max(r.max_solids_whole, m.solid_volume()[static_cast<std::size_t>(c)] / g.open_volume(c));
    r.parts_per_particle = st.particles > 0 ? static_cast<double>(st.entries) / static_cast<double>(st.particles) : 0.0;
    return r;
}

}  // namespace

int main(int argc, char** argv) {
    return app::run_program(argc, argv, [](int argc, char** argv) {
        app::Options opt{"void_fraction_report",
                         "Maps a packing with each void-fraction scheme and reports the alpha_min clamp."};
        opt.add_string("packing", "", "settled packing CSV (x,y,z,radius[,species]) as settle_bed writes it");
        programs::add_column_options(opt);
        opt.add_int_list("cells", {17, 17, 68}, "fluid cells NX,NY,NZ", {.min = 3, .max = 100000}, 3);
        opt.add_double("alpha-min", 0.2, "lower bound of the fluid fraction", {.min = 0.0, .min_open = true, .max = 1.0, .max_open = true});
        opt.add_double("spread-factor", 1.8, "the spread scheme's kernel half-width over the particle radius",
                       {.min = 1.0, .max = 10.0});
        opt.add_string("out", "results/void_fraction_report", "output directory");
        if (!opt.parse(argc, argv)) return 0;
        if (opt.text("packing").empty())
            grainflow::detail::fail("--packing is required: give the settled packing CSV to map (settle_bed writes one)");
        const auto column = programs::column_from(opt);
        const auto& c = opt.int_list("cells");
        const fluid::Grid g(column, {static_cast<int>(c[0]), static_cast<int>(c[1]), static_cast<int>(c[2])});
        const particles::ParticleSet p = io::read_packing_csv(opt.text("packing"), column, 2230.0);
        const double amin = opt.real("alpha-min"), sf = opt.real("spread-factor");
        const double h = std::min({g.dx(), g.dy(), g.dz()});
        double dmax = 0.0;
        for (double r : p.radius) dmax = std::max(dmax, 2.0 * r);
        fmt::print("void_fraction_report: {} particles (largest {:.4g} mm = {:.3g} cells) on {}x{}x{} cells of {:.4g} mm, "
                   "{}; alpha_min {}\n",
                   p.size(), 1e3 * dmax, dmax / h, g.nx(), g.ny(), g.nz(), 1e3 * h, column.describe(), amin);
        const Row rows[] = {
            map_with("divided", g, p, vf::Divided{}, amin),
            map_with("centre", g, p, vf::Centre{}, amin),
            map_with(fmt::format("spread (d > 1.5 cells, {})", sf), g, p, vf::Spread{sf, 1.5}, amin),
            map_with(fmt::format("spread (every particle, {})", sf), g, p, vf::Spread{sf, 0.0}, amin),
        };
        std::string csv = "scheme,clipped_cells,clipped_volume_share,min_raw_void_fraction,max_solids_fraction_whole_cells,"
                          "parts_per_particle\n";
        fmt::print("  {:<30} {:>13} {:>14} {:>10} {:>12} {:>9}\n", "scheme", "clipped cells", "clipped solid", "min raw af",
                   "max solids", "parts/p");
        for (const Row& r : rows) {
            fmt::print("  {:<30} {:>13} {:>13.3f}% {:>10.3f} {:>12.3f} {:>9.1f}\n", r.scheme, r.clipped_cells,
                       100.0 * r.clipped_share, r.min_raw_af, r.max_solids_whole, r.parts_per_particle);
            csv += fmt::format("{},{},{:.6g},{:.6g},{:.6g},{:.4g}\n", r.scheme, r.clipped_cells, r.clipped_share,
                               r.min_raw_af, r.max_solids_whole, r.parts_per_particle);
        }
        const std::filesystem::path out = opt.text("out");
        std::filesystem::create_directories(out);
        io::write_file_atomically(out / "void_fraction_report.csv", csv);
        fmt::print("written {}\n", (out / "void_fraction_report.csv").string());
        return 0;
    });
}
