#pragma once
// Packings as CSV: a header line `x,y,z,radius` or `x,y,z,radius,species`, then one sphere per
// line, SI units (metres), the column's frame (axis on x = y = 0, bottom at z = 0). Lines that
// are empty or start with '#' are skipped. A LIGGGHTS dump converted to these columns loads as is.
//
//   io::write_packing_csv("out/packing.csv", particle_set);          // atomic, full precision
//   auto packing = io::read_packing_csv("packing.csv", column);      // validated (see below)
//   auto set = io::make_particles(packing, species_table);           // masses from the densities
//   particles::ParticleSet p = io::read_packing_csv("packing.csv", column, 2230.0);  // one density
//
// Import refuses, naming the line, the value, the allowed range and the fix: a wrong header, a
// field that is not a number, a non-finite value, radius <= 0, a species index out of range, a
// sphere not inside the column, and two spheres overlapping by more than
// `overlap_tolerance` x the smaller radius.
//
// Tolerances. A settled soft-sphere bed has real overlaps: with the reference glass
// (E = 1e7 Pa) a 3 mm bead at the bottom of a 0.3 m bed overlaps its neighbours by ~2 % of its
// radius, so a tight default such as 1e-3 would refuse the library's own settled beds. The
// default, 0.05 (5 %), is the health check's warning level (issue 6): anything above it is not a
// settled packing of this material but an error in the file (diameters given as radii, wrong
// units, duplicated lines). Walls get the same 5 % of the radius.
#include <grainflow/core/error.hpp>
#include <grainflow/core/types.hpp>
#include <grainflow/geometry/column.hpp>
#include <grainflow/io/atomic_file.hpp>
#include <grainflow/particles/material.hpp>
#include <grainflow/particles/particle_set.hpp>
#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <iterator>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

namespace grainflow::io {

/// Spheres read from (or to be written to) a packing file.
struct Packing {
    std::vector<Vec3> position;
    std::vector<double> radius;
    std::vector<std::uint32_t> species;  ///< all 0 when the file has no species column
    bool has_species = false;
    std::vector<std::size_t> line;       ///< the file line of each sphere (for messages); may be empty

    std::size_t size() const { return position.size(); }
    void push_back(const Vec3& x, double r, std::uint32_t s = 0, std::size_t file_line = 0) {
        position.push_back(x);
        radius.push_back(r);
        species.push_back(s);
        if (file_line) line.push_back(file_line);
    }
};

struct PackingImport {
    /// Largest allowed particle-particle overlap, as a fraction of the smaller radius.
    double overlap_tolerance = 0.05;
    /// Largest allowed penetration of a wall, as a fraction of the particle radius.
    double wall_tolerance = 0.05;
    /// When > 0, species indices must be smaller than this (the species table's size).
    std::uint32_t species_count = 0;
};

/// The spheres of a particle set (positions, radii, species).
inline Packing packing_of(const particles::ParticleSet& p) {
    Packing k;
    k.position = p.position;
    k.radius = p.radius;
    k.species = p.species;
    k.has_species = true;
    return k;
}

/// The packing as CSV text; every number with shortest round-trip precision.
inline std::string packing_csv_text(const Packing& k, bool with_species = true) {
    std::string out = with_species ? "x,y,z,radius,species\n" : "x,y,z,radius\n";
    out.reserve(out.size() + k.size() * (with_species ? 96 : 92));
    for (std::size_t i = 0; i < k.size(); ++i) {
        const Vec3& x = k.position[i];
        if (with_species)
            fmt::format_to(std::back_inserter(out), "{},{},{},{},{}\n", x.x(), x.y(), x.z(), k.radius[i],
                           k.species[i]);
        else
            fmt::format_to(std::back_inserter(out), "{},{},{},{}\n", x.x(), x.y(), x.z(), k.radius[i]);
    }
    return out;
}

/// Writes the packing atomically (temporary + rename).
inline void write_packing_csv(const std::filesystem::path& path, const Packing& k, bool with_species = true) {
    write_file_atomically(path, packing_csv_text(k, with_species));
}
inline void write_packing_csv(const std::filesystem::path& path, const particles::ParticleSet& p,
                              bool with_species = true) {
    write_packing_csv(path, packing_of(p), with_species);
}

namespace detail {

inline std::string where(std::string_view source, const Packing& k, std::size_t i) {
    return i < k.line.size() ? fmt::format("{} line {}", source, k.line[i]) : fmt::format("{} particle {}", source, i);
}

inline std::string_view trim_field(std::string_view t) {
    while (!t.empty() && (t.front() == ' ' || t.front() == '\t')) t.remove_prefix(1);
    while (!t.empty() && (t.back() == ' ' || t.back() == '\t' || t.back() == '\r')) t.remove_suffix(1);
    return t;
}

}  // namespace detail

/// Checks that every sphere lies inside the column (within `wall_tolerance`) and that no two
/// spheres overlap by more than `overlap_tolerance` of the smaller radius. Cell list: O(n).
inline void check_packing(const Packing& k, const geometry::Column& column, const PackingImport& opt = {},
                          std::string_view source = "packing") {
    require_in_range("PackingImport::overlap_tolerance", opt.overlap_tolerance, 0.0, 1.0);
    require_in_range("PackingImport::wall_tolerance", opt.wall_tolerance, 0.0, 1.0);
    const std::size_t n = k.size();
    if (k.radius.size() != n || k.species.size() != n)
        grainflow::detail::fail("{}: positions, radii and species differ in length", source);
    const char* frame =
        "Coordinates are in metres, in the column's frame: axis on x = y = 0, bottom at z = 0. Shift or rescale "
        "the packing, or give the column it was made for";

    // Inside the column.
    for (std::size_t i = 0; i < n; ++i) {
        const Vec3& x = k.position[i];
        const double r = k.radius[i];
        const double m = r * (1.0 - opt.wall_tolerance);  // allowed distance of the centre from a wall
        auto outside = [&](std::string_view what, double value, double lo, double hi) {
            grainflow::detail::fail(
                "{}: the particle at (x, y, z) = ({}, {}, {}) with radius {} is outside the column ({}): its {} = "
                "{} m must lie in [{}, {}] m (the column shrunk by the radius, less a {}% wall overlap). {}",
                detail::where(source, k, i), x.x(), x.y(), x.z(), r, column.describe(), what, value, lo, hi,
                100.0 * opt.wall_tolerance, frame);
        };
        if (x.z() < m || x.z() > column.height() - m) outside("z", x.z(), m, column.height() - m);
        if (column.is_cylinder()) {
            const double rho = std::hypot(x.x(), x.y());
            if (rho > column.radius() - m) outside("distance from the axis sqrt(x^2 + y^2)", rho, 0.0, column.radius() - m);
        } else {
            const double hx = 0.5 * column.width_x() - m, hy = 0.5 * column.width_y() - m;
            if (std::abs(x.x()) > hx) outside("x", x.x(), -hx, hx);
            if (std::abs(x.y()) > hy) outside("y", x.y(), -hy, hy);
        }
    }
    if (n < 2) return;

    // Overlaps: cell list with cells of the largest contact distance.
    double rmax = 0.0;
    Vec3 lo = k.position[0], hi = k.position[0];
    for (std::size_t i = 0; i < n; ++i) {
        rmax = std::max(rmax, k.radius[i]);
        lo = lo.cwiseMin(k.position[i]);
        hi = hi.cwiseMax(k.position[i]);
    }
    double cell = 2.0 * rmax;
    std::array<std::size_t, 3> dims{};
    for (int attempt = 0;; ++attempt) {
        std::size_t total = 1;
        for (int a = 0; a < 3; ++a) {
            dims[a] = static_cast<std::size_t>((hi[a] - lo[a]) / cell) + 1;
            total *= dims[a];
        }
        if (total <= 8 * n + 1024 || attempt > 60) break;
        cell *= 1.5;  // sparse packing in a large column: coarser cells, same result
    }
    auto cell_of = [&](const Vec3& x, int a) {
        return std::min(dims[a] - 1, static_cast<std::size_t>((x[a] - lo[a]) / cell));
    };
    const std::size_t ncells = dims[0] * dims[1] * dims[2];
    std::vector<std::uint32_t> start(ncells + 1, 0), order(n);
    std::vector<std::size_t> cell_index(n);
    for (std::size_t i = 0; i < n; ++i) {
        const Vec3& x = k.position[i];
        cell_index[i] = (cell_of(x, 2) * dims[1] + cell_of(x, 1)) * dims[0] + cell_of(x, 0);
        ++start[cell_index[i] + 1];
    }
    for (std::size_t c = 0; c < ncells; ++c) start[c + 1] += start[c];
    {
        std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
        for (std::size_t i = 0; i < n; ++i) order[fill[cell_index[i]]++] = static_cast<std::uint32_t>(i);
    }

    std::size_t bad = 0, first_i = n, first_j = n, worst_i = n, worst_j = n;
    double worst = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
        const Vec3& x = k.position[i];
        const long ci[3] = {long(cell_of(x, 0)), long(cell_of(x, 1)), long(cell_of(x, 2))};
        for (long dz = -1; dz <= 1; ++dz)
            for (long dy = -1; dy <= 1; ++dy)
                for (long dx = -1; dx <= 1; ++dx) {
                    const long cx = ci[0] + dx, cy = ci[1] + dy, cz = ci[2] + dz;
                    if (cx < 0 || cy < 0 || cz < 0 || cx >= long(dims[0]) || cy >= long(dims[1]) ||
                        cz >= long(dims[2]))
                        continue;
                    const std::size_t c = (std::size_t(cz) * dims[1] + std::size_t(cy)) * dims[0] + std::size_t(cx);
                    for (std::uint32_t s = start[c]; s < start[c + 1]; ++s) {
                        const std::size_t j = order[s];
                        if (j <= i) continue;
                        const double rsum = k.radius[i] + k.radius[j];
                        const double d2 = (k.position[j] - x).squaredNorm();
                        if (d2 >= rsum * rsum) continue;
                        const double rel = (rsum - std::sqrt(d2)) / std::min(k.radius[i], k.radius[j]);
                        if (rel <= opt.overlap_tolerance) continue;
                        ++bad;
                        if (i < first_i || (i == first_i && j < first_j)) {
                            first_i = i;
                            first_j = j;
                        }
                        if (rel > worst) {
                            worst = rel;
                            worst_i = i;
                            worst_j = j;
                        }
                    }
                }
    }
    if (bad == 0) return;
    const std::size_t i = first_i, j = first_j;
    const double rmin = std::min(k.radius[i], k.radius[j]);
    const double overlap = k.radius[i] + k.radius[j] - (k.position[j] - k.position[i]).norm();
    std::string more;
    if (bad > 1)
        more = fmt::format(" In all {} pairs overlap more than that; the worst ({} and {}) by {:.3g}% of the smaller "
                           "radius.",
                           bad, detail::where(source, k, worst_i), detail::where(source, k, worst_j), 100.0 * worst);
    grainflow::detail::fail(
        "{} and {}: the particles at ({}, {}, {}) and ({}, {}, {}) overlap by {:.4g} m = {:.3g}% of the smaller radius "
        "{} m; at most {}% (PackingImport::overlap_tolerance = {}) is allowed.{} Check that the radius column holds "
        "radii (not diameters) in metres and that no line is repeated, or raise the tolerance.",
        detail::where(source, k, i), detail::where(source, k, j).substr(source.size() + 1), k.position[i].x(),
        k.position[i].y(), k.position[i].z(), k.position[j].x(), k.position[j].y(), k.position[j].z(), overlap,
        100.0 * overlap / rmin, rmin, 100.0 * opt.overlap_tolerance, opt.overlap_tolerance, more);
}

/// Parses packing CSV text (`source` names it in messages) and checks it against `column`.
inline Packing parse_packing_csv(std::string_view text, const geometry::Column& column, const PackingImport& opt = {},
                                 std::string_view source = "packing CSV") {
    Packing k;
    std::size_t line_no = 0, pos = 0, columns = 0;
    static constexpr std::string_view names[5] = {"x", "y", "z", "radius", "species"};
    while (pos < text.size()) {
        const std::size_t end = std::min(text.find('\n', pos), text.size());
        const std::string_view raw = text.substr(pos, end - pos);
        pos = end + 1;
        ++line_no;
        const std::string_view line = detail::trim_field(raw);
        if (line.empty() || line.front() == '#') continue;

        std::string_view fields[6];
        std::size_t nf = 0, s = 0;
        while (true) {
            const std::size_t comma = line.find(',', s);
            const std::string_view f =
                detail::trim_field(line.substr(s, comma == std::string_view::npos ? std::string_view::npos : comma - s));
            if (nf < 6) fields[nf] = f;
            ++nf;
            if (comma == std::string_view::npos) break;
            s = comma + 1;
        }

        if (columns == 0) {  // the header
            bool ok = nf == 4 || nf == 5;
            for (std::size_t c = 0; ok && c < nf; ++c) ok = fields[c] == names[c];
            if (!ok)
                grainflow::detail::fail("{} line {}: the header '{}' is not 'x,y,z,radius' or 'x,y,z,radius,species'; "
                                        "the first line must name the columns (SI units: metres)",
                                        source, line_no, line);
            columns = nf;
            k.has_species = columns == 5;
            continue;
        }
        if (nf != columns)
            grainflow::detail::fail("{} line {}: {} fields where the header has {} ({}); write one sphere per line "
                                    "as {}",
                                    source, line_no, nf, columns, k.has_species ? "x,y,z,radius,species" : "x,y,z,radius",
                                    k.has_species ? "x,y,z,radius,species" : "x,y,z,radius");
        double v[4];
        for (int c = 0; c < 4; ++c) {
            const std::string_view f = fields[c];
            const char* b = f.data();
            const char* e = f.data() + f.size();
            if (!f.empty() && *b == '+') ++b;
            auto [p, ec] = std::from_chars(b, e, v[c]);
            if (f.empty() || ec != std::errc() || p != e)
                grainflow::detail::fail("{} line {}: {} = '{}' is not a number; give {} in metres as a decimal number "
                                        "(e.g. 1.5e-3)",
                                        source, line_no, names[c], f, names[c]);
            if (!std::isfinite(v[c]))
                grainflow::detail::fail("{} line {}: {} = {} is not finite; every value must be a finite number", source,
                                        line_no, names[c], f);
        }
        if (!(v[3] > 0.0))
            grainflow::detail::fail("{} line {}: radius = {} is out of range: it must be > 0 (radii in metres, e.g. "
                                    "0.0015 for a 3 mm bead)",
                                    source, line_no, fields[3]);
        std::uint32_t sp = 0;
        if (k.has_species) {
            const std::string_view f = fields[4];
            auto [p, ec] = std::from_chars(f.data(), f.data() + f.size(), sp);
            if (f.empty() || ec != std::errc() || p != f.data() + f.size())
                grainflow::detail::fail("{} line {}: species = '{}' is not a species index (an integer >= 0)", source,
                                        line_no, f);
            if (opt.species_count > 0 && sp >= opt.species_count)
                grainflow::detail::fail("{} line {}: species = {} is out of range: it must lie in [0, {}] ({} species "
                                        "are defined); renumber the species from 0 or define more",
                                        source, line_no, sp, opt.species_count - 1, opt.species_count);
        }
        k.push_back({v[0], v[1], v[2]}, v[3], sp, line_no);
    }
    if (columns == 0)
        grainflow::detail::fail("{}: the file is empty; it needs the header x,y,z,radius[,species] and one sphere per "
                                "line",
                                source);
    if (k.size() == 0) grainflow::detail::fail("{}: the file has a header but no particles", source);
    check_packing(k, column, opt, source);
    return k;
}

/// Reads and checks a packing file.
inline Packing read_packing_csv(const std::filesystem::path& path, const geometry::Column& column,
                                const PackingImport& opt = {}) {
    return parse_packing_csv(read_file(path), column, opt, path.string());
}

/// Particles of the packing, at rest, with the densities of `species` (species indices must be
/// smaller than its size).
template <class Coefficients>
particles::ParticleSet make_particles(const Packing& k, const particles::SpeciesTable<Coefficients>& species) {
    particles::ParticleSet p;
    p.reserve(k.size());
    for (std::size_t i = 0; i < k.size(); ++i) {
        if (k.species[i] >= species.size())
            grainflow::detail::fail("packing particle {}: species = {} is out of range: the species table has {} "
                                    "species (0 to {})",
                                    i, k.species[i], species.size(), species.size() - 1);
        p.add(k.position[i], k.radius[i], species.material(k.species[i]).density, k.species[i]);
    }
    return p;
}

/// Particles of the packing, at rest, all of density `density` (species indices kept).
inline particles::ParticleSet make_particles(const Packing& k, double density) {
    require_positive("particle density", density, "Densities are in kg/m^3, e.g. 2230 for glass");
    particles::ParticleSet p;
    p.reserve(k.size());
    for (std::size_t i = 0; i < k.size(); ++i) p.add(k.position[i], k.radius[i], density, k.species[i]);
    return p;
}

/// Reads and checks a packing file and returns its particles, all of density `density`.
inline particles::ParticleSet read_packing_csv(const std::filesystem::path& path, const geometry::Column& column,
                                               double density, const PackingImport& opt = {}) {
    return make_particles(read_packing_csv(path, column, opt), density);
}

}  // namespace grainflow::io
