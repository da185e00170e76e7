#pragma once
// Time series that ParaView opens: HDF5 for the data + an XDMF 2 index.
//
// One series is two files, `<base>.h5` (one group `snapshot_NNNNNN` per snapshot, attribute
// `time`) and `<base>.xdmf` (a temporal collection of every snapshot). The XDMF is a function of
// the HDF5 file alone; it is rewritten atomically after every snapshot, so it can be opened at any
// time and never refers to data that is not yet written. The HDF5 file is opened, written and
// closed for each snapshot (and without file locking, so a viewer holding it open does not stop
// the run).
//
// Appending (restart, issue 6): opening with SeriesMode::append continues an existing series;
// snapshots later than `resume_time` (written after the checkpoint the run restarts from) are
// dropped from the series first, so the continued series has each time once.
//
//   io::ParticleSeries parts{"out/particles"};                     // new series (truncates)
//   parts.write(t, particle_set);                                   // + optional extra arrays:
//   parts.write(t, particle_set, {io::NamedArray::vec3("fluid_force", dem.external_forces())});
//
//   io::GridSpec g{.origin = {-0.07, -0.07, 0.0}, .spacing = {dx, dy, dz}, .cells = {nx, ny, nz}};
//   io::GridSeries fluid{"out/fluid", g, io::SeriesMode::append, restart_time};
//   fluid.write(t, {io::NamedArray::scalar("void_fraction", eps), io::NamedArray::vector("U", u_flat),
//                   io::NamedArray::scalar("p", p)});
//
// Grid fields are cell-centred and stored with x fastest: value of cell (i, j, k), component c,
// is at index ((k * ny + j) * nx + i) * components + c.
#include <grainflow/core/error.hpp>
#include <grainflow/core/types.hpp>
#include <grainflow/io/atomic_file.hpp>
#include <grainflow/io/hdf5.hpp>
#include <grainflow/io/series_mode.hpp>
#include <grainflow/particles/particle_set.hpp>
#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <limits>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace grainflow::io {

/// A named per-particle or per-cell array of doubles with 1 (scalar) or 3 (vector) components.
struct NamedArray {
    std::string name;
    std::span<const double> values;
    int components = 1;

    static NamedArray scalar(std::string name, std::span<const double> v) { return {std::move(name), v, 1}; }
    /// Interleaved 3-vectors: x0 y0 z0 x1 y1 z1 ...
    static NamedArray vector(std::string name, std::span<const double> xyz) { return {std::move(name), xyz, 3}; }
    static NamedArray vec3(std::string name, std::span<const Vec3> v) {
        static_assert(sizeof(Vec3) == 3 * sizeof(double));
        return {std::move(name), std::span<const double>(v.empty() ? nullptr : v.data()->data(), 3 * v.size()), 3};
    }
};

/// A uniform grid of cells: origin (lowest corner), spacing and the number of cells per axis.
struct GridSpec {
    std::array<double, 3> origin{0.0, 0.0, 0.0};
    std::array<double, 3> spacing{1.0, 1.0, 1.0};
    std::array<std::size_t, 3> cells{1, 1, 1};
    std::size_t cell_count() const { return cells[0] * cells[1] * cells[2]; }
    void validate() const {
        for (int a = 0; a < 3; ++a) {
            if (!std::isfinite(origin[a]))
                grainflow::detail::fail("grid origin component {} = {} is not finite", a, origin[a]);
            require_positive(fmt::format("grid spacing component {}", a), spacing[a]);
            if (cells[a] == 0) grainflow::detail::fail("grid cell count component {} = 0: it must be >= 1", a);
        }
    }
    bool operator==(const GridSpec&) const = default;
};

namespace detail {

inline std::string xml_escape(std::string_view s) {
    std::string out;
    for (char c : s) {
        switch (c) {
            case '&': out += "&amp;"; break;
            case '<': out += "&lt;"; break;
            case '>': out += "&gt;"; break;
            case '"': out += "&quot;"; break;
            case '\'': out += "&apos;"; break;
            default: out += c;
        }
    }
    return out;
}

inline std::string xml_number(double v) {
    char buf[64];
    auto [p, ec] = std::to_chars(buf, buf + sizeof buf, v);
    return ec == std::errc() ? std::string(buf, p) : fmt::format("{}", v);
}

inline std::string dims_text(const h5::Dims& d) {
    std::string s;
    for (std::size_t i = 0; i < d.size(); ++i) s += fmt::format("{}{}", i ? " " : "", d[i]);
    return s;
}

/// The XDMF NumberType/Precision of a stored dataset.
inline std::string xdmf_number_type(const h5::Dataset& d) {
    const std::string t = d.type_name();
    if (t == "float64") return R"(NumberType="Float" Precision="8")";
    if (t == "float32") return R"(NumberType="Float" Precision="4")";
    if (t == "int32") return R"(NumberType="Int" Precision="4")";
    if (t == "int64") return R"(NumberType="Int" Precision="8")";
    if (t == "uint32") return R"(NumberType="UInt" Precision="4")";
    if (t == "uint8") return R"(NumberType="UChar" Precision="1")";
    grainflow::detail::fail("XDMF: dataset '{}' in '{}' has type {}, which the series does not describe", d.path(),
                            d.file_name(), t);
}

inline std::string data_item(const h5::Group& g, std::string_view name, std::string_view h5_file_name) {
    const auto d = g.open_dataset(name);
    return fmt::format(R"(<DataItem Dimensions="{}" {} Format="HDF">{}:{}</DataItem>)", dims_text(d.dims()),
                       xdmf_number_type(d), xml_escape(h5_file_name), xml_escape(d.path()));
}

inline std::string attribute_xml(const h5::Group& g, std::string_view name, std::string_view h5_file_name,
                                 std::string_view center, std::size_t scalar_rank) {
    const auto dims = g.dims(name);
    const char* type = dims.size() > scalar_rank ? "Vector" : "Scalar";
    return fmt::format("        <Attribute Name=\"{}\" AttributeType=\"{}\" Center=\"{}\">\n          {}\n"
                       "        </Attribute>\n",
                       xml_escape(name), type, center, data_item(g, name, h5_file_name));
}

inline constexpr std::string_view snapshot_prefix = "snapshot_";

/// Index of a group named snapshot_NNNNNN, or -1.
inline long snapshot_index(std::string_view name) {
    if (name.substr(0, snapshot_prefix.size()) != snapshot_prefix) return -1;
    const std::string_view digits = name.substr(snapshot_prefix.size());
    long v = -1;
    auto [p, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), v);
    return ec == std::errc() && p == digits.data() + digits.size() && !digits.empty() ? v : -1;
}

/// Machinery shared by the particle and grid series: the snapshot list, appending, the XDMF.
class Series {
public:
    const std::filesystem::path& h5_path() const { return h5_; }
    const std::filesystem::path& xdmf_path() const { return xdmf_; }
    std::size_t size() const { return entries_.size(); }
    /// Times of the snapshots in the series, in order.
    std::vector<double> times() const {
        std::vector<double> t;
        for (const auto& e : entries_) t.push_back(e.time);
        return t;
    }

protected:
    struct Entry {
        double time;
        long index;
        std::string xml;  ///< the <Grid> element of this snapshot
    };

    Series(std::filesystem::path base, std::string kind) : kind_(std::move(kind)) {
        if (base.empty()) throw error("series output: the base path is empty");
        h5_ = base;
        h5_ += ".h5";
        xdmf_ = base;
        xdmf_ += ".xdmf";
        if (h5_.has_parent_path()) std::filesystem::create_directories(h5_.parent_path());
    }

    /// Creates or reopens the HDF5 file. `describe` builds a snapshot's XML from its group;
    /// `check_root` validates an existing file's root (e.g. the grid) when appending.
    template <class Describe, class InitRoot, class CheckRoot>
    void open(SeriesMode mode, double resume_time, Describe&& describe, InitRoot&& init_root, CheckRoot&& check_root) {
        if (mode == SeriesMode::append && std::filesystem::exists(h5_)) {
            auto f = h5::File::open(h5_, h5::File::Access::read_write, false);
            if (!f.has_attribute("series") || f.attribute<std::string>("series") != kind_)
                grainflow::detail::fail("cannot continue the {} series in '{}': the file is not such a series "
                                        "(remove it or choose another output directory)",
                                        kind_, h5_.string());
            check_root(static_cast<h5::Group&>(f));
            std::vector<std::pair<long, std::string>> groups;
            for (const auto& name : f.children())
                if (const long i = snapshot_index(name); i >= 0) groups.emplace_back(i, name);
            std::sort(groups.begin(), groups.end());
            for (const auto& [i, name] : groups) {
                auto g = f.open_group(name);
                const double t = g.template attribute<double>("time");
                if (after_resume_time(t, resume_time)) {
                    f.remove(name);  // written after the state the run continues from
                    continue;
                }
                entries_.push_back({t, i, describe(g, t, i)});
                next_index_ = i + 1;
            }
            f.close();
        } else {
            auto f = h5::File::create(h5_, false);
            f.set_attribute("series", kind_);
            init_root(static_cast<h5::Group&>(f));
            f.close();
        }
        write_xdmf();
    }

    /// Writes one snapshot: `fill(file, group)` writes its datasets; then the XDMF is rewritten.
    template <class Fill, class Describe>
    void append_snapshot(double time, Fill&& fill, Describe&& describe) {
        if (!std::isfinite(time)) grainflow::detail::fail("{} snapshot time = {} is not finite", kind_, time);
        if (!entries_.empty() && !(time > entries_.back().time))
            grainflow::detail::fail("{} snapshot at time {} is not after the last one in '{}' (time {}); snapshot "
                                    "times must increase (when restarting, open the series with the restart time)",
                                    kind_, time, h5_.string(), entries_.back().time);
        auto f = h5::File::open(h5_, h5::File::Access::read_write, false);
        const std::string name = fmt::format("{}{:06}", snapshot_prefix, next_index_);
        if (f.exists(name)) f.remove(name);
        {
            auto g = f.create_group(name);
            g.set_attribute("time", time);
            fill(f, g);
            entries_.push_back({time, next_index_, describe(g, time, next_index_)});
        }
        f.close();
        ++next_index_;
        write_xdmf();
    }

    void write_xdmf() const {
        std::string x = "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"2.0\">\n  <Domain>\n";
        x += fmt::format("    <Grid Name=\"{}\" GridType=\"Collection\" CollectionType=\"Temporal\">\n",
                         xml_escape(kind_));
        for (const auto& e : entries_) x += e.xml;
        x += "    </Grid>\n  </Domain>\n</Xdmf>\n";
        write_file_atomically(xdmf_, x, false);
    }

    std::string h5_file_name() const { return h5_.filename().string(); }

    std::string kind_;
    std::filesystem::path h5_;
    std::filesystem::path xdmf_;
    std::vector<Entry> entries_;
    long next_index_ = 0;
};

inline void check_array(const NamedArray& a, std::size_t n, std::string_view what) {
    if (a.name.empty()) grainflow::detail::fail("{} output: an extra array has no name", what);
    if (a.components != 1 && a.components != 3)
        grainflow::detail::fail("{} output: array '{}' has {} components; give 1 (scalar) or 3 (vector)", what,
                                a.name, a.components);
    if (a.values.size() != n * static_cast<std::size_t>(a.components))
        grainflow::detail::fail("{} output: array '{}' has {} values but {} x {} = {} are needed", what, a.name,
                                a.values.size(), n, a.components, n * static_cast<std::size_t>(a.components));
}

}  // namespace detail

/// Particle snapshots: Polyvertex topology, per-particle attributes id, species, diameter,
/// velocity, omega, force, coordination_number and any extra named arrays.
class ParticleSeries : public detail::Series {
public:
    /// Standard attributes every snapshot holds (extra arrays may not reuse these names).
    static constexpr std::array<std::string_view, 8> standard_names{
        "position", "id", "species", "diameter", "velocity", "omega", "force", "coordination_number"};

    explicit ParticleSeries(const std::filesystem::path& base, SeriesMode mode = SeriesMode::create,
                            double resume_time = std::numeric_limits<double>::infinity())
        : Series(base, "particles") {
        open(
            mode, resume_time, [this](const h5::Group& g, double t, long i) { return describe(g, t, i); },
            [](h5::Group&) {}, [](h5::Group&) {});
    }

    void write(double time, const particles::ParticleSet& p, std::span<const NamedArray> extra = {}) {
        const std::size_t n = p.size();
        for (const auto& a : extra) {
            detail::check_array(a, n, "particle");
            if (std::find(standard_names.begin(), standard_names.end(), a.name) != standard_names.end() ||
                a.name.find('/') != std::string::npos)
                grainflow::detail::fail("particle output: extra array name '{}' is taken or invalid; choose another",
                                        a.name);
        }
        append_snapshot(
            time,
            [&](h5::File& root, h5::Group& g) {
                g.write_vec3("position", p.position);
                std::vector<std::int64_t> id(p.id.begin(), p.id.end());
                g.write("id", id);
                g.write("species", p.species);
                std::vector<double> d(n);
                for (std::size_t i = 0; i < n; ++i) d[i] = 2.0 * p.radius[i];
                g.write("diameter", d);
                g.write_vec3("velocity", p.velocity);
                g.write_vec3("omega", p.angular_velocity);
                g.write_vec3("force", p.force);
                g.write("coordination_number", p.coordination_number);
                for (const auto& a : extra)
                    g.write(a.name, a.values,
                            a.components == 1 ? h5::Dims{n} : h5::Dims{n, static_cast<hsize_t>(a.components)});
                // Connectivity 0..n-1, shared by every snapshot of n particles.
                const std::string c = polyvertex_name(n);
                if (!root.exists(c)) {
                    std::vector<std::int32_t> conn(n);
                    for (std::size_t i = 0; i < n; ++i) conn[i] = static_cast<std::int32_t>(i);
                    root.write(c, conn, {n, 1});
                }
            },
            [this](const h5::Group& g, double t, long i) { return describe(g, t, i); });
    }
    void write(double time, const particles::ParticleSet& p, std::initializer_list<NamedArray> extra) {
        write(time, p, std::span<const NamedArray>(extra.begin(), extra.size()));
    }

private:
    static std::string polyvertex_name(std::size_t n) { return fmt::format("polyvertex_{}", n); }

    std::string describe(const h5::Group& g, double t, long index) const {
        const auto dims = g.dims("position");
        const std::size_t n = dims.empty() ? 0 : dims[0];
        const std::string h5name = h5_file_name();
        std::string x = fmt::format("      <Grid Name=\"particles_{:06}\" GridType=\"Uniform\">\n", index);
        x += fmt::format("        <Time Value=\"{}\"/>\n", detail::xml_number(t));
        x += fmt::format("        <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"{}\" NodesPerElement=\"1\">\n"
                         "          <DataItem Dimensions=\"{} 1\" NumberType=\"Int\" Precision=\"4\" "
                         "Format=\"HDF\">{}:/{}</DataItem>\n        </Topology>\n",
                         n, n, detail::xml_escape(h5name), polyvertex_name(n));
        x += fmt::format("        <Geometry GeometryType=\"XYZ\">\n          {}\n        </Geometry>\n",
                         detail::data_item(g, "position", h5name));
        for (const auto& name : g.children())
            if (name != "position") x += detail::attribute_xml(g, name, h5name, "Node", 1);
        x += "      </Grid>\n";
        return x;
    }
};

/// Fluid fields on a uniform grid (XDMF 3DCoRectMesh), cell-centred scalars and 3-vectors.
/// The grid is stored in the file; appending to a series of another grid is an error.
class GridSeries : public detail::Series {
public:
    GridSeries(const std::filesystem::path& base, const GridSpec& grid, SeriesMode mode = SeriesMode::create,
               double resume_time = std::numeric_limits<double>::infinity())
        : Series(base, "fluid"), grid_(grid) {
        grid_.validate();
        open(
            mode, resume_time, [this](const h5::Group& g, double t, long i) { return describe(g, t, i); },
            [this](h5::Group& root) {
                root.write("grid_origin", std::vector<double>(grid_.origin.begin(), grid_.origin.end()));
                root.write("grid_spacing", std::vector<double>(grid_.spacing.begin(), grid_.spacing.end()));
                root.write("grid_cells", std::vector<std::uint64_t>(grid_.cells.begin(), grid_.cells.end()));
            },
            [this](h5::Group& root) {
                GridSpec stored;
                const auto o = root.read<double>("grid_origin");
                const auto h = root.read<double>("grid_spacing");
                const auto c = root.read<std::uint64_t>("grid_cells");
                if (o.size() != 3 || h.size() != 3 || c.size() != 3)
                    grainflow::detail::fail("'{}': the stored grid is malformed", h5_.string());
                for (int a = 0; a < 3; ++a) {
                    stored.origin[a] = o[a];
                    stored.spacing[a] = h[a];
                    stored.cells[a] = c[a];
                }
                if (!(stored == grid_))
                    grainflow::detail::fail(
                        "cannot continue the fluid series in '{}': it was written on a grid of {} x {} x {} cells "
                        "of {} x {} x {} m from ({}, {}, {}), not on the grid of {} x {} x {} cells given now; "
                        "restart with the same grid or write to another output directory",
                        h5_.string(), stored.cells[0], stored.cells[1], stored.cells[2], stored.spacing[0],
                        stored.spacing[1], stored.spacing[2], stored.origin[0], stored.origin[1], stored.origin[2],
                        grid_.cells[0], grid_.cells[1], grid_.cells[2]);
            });
    }

    const GridSpec& grid() const { return grid_; }

    /// Writes one snapshot of cell fields (x fastest; see the top of this header).
    void write(double time, std::span<const NamedArray> fields) {
        const std::size_t n = grid_.cell_count();
        for (std::size_t k = 0; k < fields.size(); ++k) {
            detail::check_array(fields[k], n, "grid");
            if (fields[k].name.find('/') != std::string::npos)
                grainflow::detail::fail("grid output: field name '{}' may not contain '/'", fields[k].name);
            for (std::size_t j = 0; j < k; ++j)
                if (fields[j].name == fields[k].name)
                    grainflow::detail::fail("grid output: field '{}' is given twice", fields[k].name);
        }
        const hsize_t nx = grid_.cells[0], ny = grid_.cells[1], nz = grid_.cells[2];
        append_snapshot(
            time,
            [&](h5::File&, h5::Group& g) {
                for (const auto& a : fields)
                    g.write(a.name, a.values,
                            a.components == 1 ? h5::Dims{nz, ny, nx} : h5::Dims{nz, ny, nx, hsize_t(a.components)});
            },
            [this](const h5::Group& g, double t, long i) { return describe(g, t, i); });
    }
    void write(double time, std::initializer_list<NamedArray> fields) {
        write(time, std::span<const NamedArray>(fields.begin(), fields.size()));
    }

private:
    std::string describe(const h5::Group& g, double t, long index) const {
        const auto& c = grid_.cells;
        const auto& o = grid_.origin;
        const auto& h = grid_.spacing;
        using detail::xml_number;
        std::string x = fmt::format("      <Grid Name=\"fluid_{:06}\" GridType=\"Uniform\">\n", index);
        x += fmt::format("        <Time Value=\"{}\"/>\n", xml_number(t));
        // XDMF orders the axes slowest first (z y x) and counts nodes, one more than cells.
        x += fmt::format("        <Topology TopologyType=\"3DCoRectMesh\" Dimensions=\"{} {} {}\"/>\n", c[2] + 1,
                         c[1] + 1, c[0] + 1);
        x += fmt::format("        <Geometry GeometryType=\"ORIGIN_DXDYDZ\">\n"
                         "          <DataItem Dimensions=\"3\" NumberType=\"Float\" Precision=\"8\" "
                         "Format=\"XML\">{} {} {}</DataItem>\n"
                         "          <DataItem Dimensions=\"3\" NumberType=\"Float\" Precision=\"8\" "
                         "Format=\"XML\">{} {} {}</DataItem>\n        </Geometry>\n",
                         xml_number(o[2]), xml_number(o[1]), xml_number(o[0]), xml_number(h[2]), xml_number(h[1]),
                         xml_number(h[0]));
        const std::string h5name = h5_file_name();
        for (const auto& name : g.children()) x += detail::attribute_xml(g, name, h5name, "Cell", 3);
        x += "      </Grid>\n";
        return x;
    }

    GridSpec grid_;
};

}  // namespace grainflow::io
