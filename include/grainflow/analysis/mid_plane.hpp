#pragma once
// Fields on the vertical mid-plane of the column: the cells it cuts, and snapshots of solids
// fraction, fluid velocity and particle velocity there.
#include <grainflow/analysis/csv.hpp>
#include <grainflow/concepts/analyser.hpp>
#include <grainflow/core/error.hpp>
#include <grainflow/fluid/grid.hpp>
#include <grainflow/particles/particle_set.hpp>
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace grainflow::analysis {

/// Which vertical plane: `normal` 0 is the plane x = position (cells (j, k) at i fixed), 1 the
/// plane y = position (cells (i, k) at j fixed, the default). The plane's cells are the layer of
/// grid cells that holds the plane (for an odd cell count across the column and position 0 they
/// are centred on it); cells with an open fraction below `min_open_fraction` (cut by the cylinder
/// wall down to a sliver) are left out.
struct PlaneSpec {
    int normal = 1;
    double position = 0.0;
    double min_open_fraction = 0.5;

    void validate() const {
        if (normal != 0 && normal != 1)
            grainflow::detail::fail("mid-plane normal axis {} is out of range: give 0 (plane x = const) or 1 (plane "
                                    "y = const)",
                                    normal);
        require_in_range("mid-plane minimum open fraction", min_open_fraction, 0.0, 1.0, false,
                         "Give a share of the cell volume inside the column, e.g. 0.5");
    }
};

namespace detail {

/// One cell of the plane: grid indices, linear index, in-plane coordinate s (x or y) and z.
struct PlaneCell {
    int i = 0, j = 0, k = 0;
    Index cell = 0;
    double s = 0.0, z = 0.0, open_fraction = 0.0;
};

/// The open cells of the plane, ordered by k then the in-plane index.
inline std::vector<PlaneCell> plane_cells(const fluid::Grid& grid, const PlaneSpec& spec) {
    spec.validate();
    const int across = spec.normal == 0 ? grid.nx() : grid.ny();
    const double lo = grid.origin()[spec.normal], h = grid.spacing(spec.normal);
    const double q = (spec.position - lo) / h;
    if (!(q >= 0.0 && q <= static_cast<double>(across)))
        grainflow::detail::fail("mid-plane position {} m lies outside the grid [{}, {}] m along axis {}", spec.position,
                                lo, lo + across * h, spec.normal);
    const int fixed = std::min(static_cast<int>(q), across - 1);
    std::vector<PlaneCell> out;
    const int along = spec.normal == 0 ? grid.ny() : grid.nx();
    for (int k = 0; k < grid.nz(); ++k)
        for (int a = 0; a < along; ++a) {
            PlaneCell c;
            c.i = spec.normal == 0 ? fixed : a;
            c.j = spec.normal == 0 ? a : fixed;
            c.k = k;
            c.cell = grid.index(c.i, c.j, c.k);
            c.open_fraction = grid.open_fraction(c.i, c.j);
            if (!(c.open_fraction > 0.0) || c.open_fraction < spec.min_open_fraction) continue;
            const Vec3 x = grid.cell_centre(c.i, c.j, c.k);
            c.s = spec.normal == 0 ? x.y() : x.x();
            c.z = x.z();
            out.push_back(c);
        }
    if (out.empty())
        grainflow::detail::fail("the mid-plane at {} m (axis {}) has no cell with open fraction >= {}; lower "
                                "min_open_fraction",
                                spec.position, spec.normal, spec.min_open_fraction);
    return out;
}

}  // namespace detail

/// Snapshots of the mid-plane at chosen times: per plane cell the solids fraction 1 - af (the
/// mapped void fraction of the cell), the cell-centred interstitial fluid velocity, and the mean
/// velocity of the particles whose centres lie in the cell (NaN for an empty cell), with their
/// count. A requested time t_r is taken at the first `sample` call with time >= t_r (each
/// requested time once); `sample` is cheap when no time is due (one comparison).
///
/// The fluid solver must give `grid()`, `fields().void_fraction` and `cell_velocity(i, j, k)`.
class MidPlane {
public:
    static constexpr std::string_view name = "mid_plane";

    struct Params {
        std::vector<double> times;  ///< requested snapshot times (s), any order
        PlaneSpec plane{};
    };
    struct Row {
        double time, s, z, open_fraction, solids_fraction;
        Vec3 fluid_velocity, particle_velocity;
        std::uint64_t particles;  // 64-bit: a row without padding is the same bytes in every checkpoint
    };

    MidPlane(const fluid::Grid& grid, Params p) : p_(std::move(p)), grid_(grid), cells_(detail::plane_cells(grid, p_.plane)) {
        std::sort(p_.times.begin(), p_.times.end());
        for (double t : p_.times)
            if (!std::isfinite(t)) grainflow::detail::fail("mid-plane snapshot time {} s is not finite", t);
        slot_.assign(static_cast<std::size_t>(grid.size()), none);
        for (std::size_t c = 0; c < cells_.size(); ++c) slot_[static_cast<std::size_t>(cells_[c].cell)] = static_cast<std::uint32_t>(c);
        sum_.resize(cells_.size());
        n_.resize(cells_.size());
    }

    /// True when a requested time is due at `time`.
    bool due(double time) const { return next_ < p_.times.size() && time >= p_.times[next_] - 1e-12; }

    template <class Fluid>
    void sample(double time, const Fluid& fluid, const particles::ParticleSet& p) {
        if (!due(time)) return;
        while (due(time)) ++next_;  // several requested times passed at once give one snapshot
        std::fill(sum_.begin(), sum_.end(), Vec3::Zero());
        std::fill(n_.begin(), n_.end(), 0u);
        for (std::size_t i = 0; i < p.size(); ++i) {
            if (!grid_.in_box(p.position[i])) continue;
            const std::uint32_t c = slot_[static_cast<std::size_t>(grid_.linear_cell_of(p.position[i]))];
            if (c == none) continue;
            sum_[c] += p.velocity[i];
            ++n_[c];
        }
        const auto& af = fluid.fields().void_fraction;
        const Vec3 nan = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
        for (std::size_t c = 0; c < cells_.size(); ++c) {
            const auto& pc = cells_[c];
            rows_.push_back({time, pc.s, pc.z, pc.open_fraction, 1.0 - af[static_cast<std::size_t>(pc.cell)],
                             fluid.cell_velocity(pc.i, pc.j, pc.k), n_[c] ? Vec3(sum_[c] / n_[c]) : nan, n_[c]});
        }
        ++snapshots_;
    }

    std::size_t snapshots() const { return snapshots_; }
    std::size_t cells() const { return cells_.size(); }
    const std::vector<Row>& rows() const { return rows_; }
    const PlaneSpec& plane() const { return p_.plane; }

    /// Long format, one row per snapshot and plane cell: time_s, s_m (x for the plane y = const,
    /// y for x = const), z_m, open_fraction, solids_fraction, fluid_u{x,y,z}_m_s,
    /// particle_v{x,y,z}_m_s (NaN where no particle centre lies in the cell), particles.
    void write_csv(const std::filesystem::path& path) const {
        detail::CsvFile f(path, "time_s,s_m,z_m,open_fraction,solids_fraction,fluid_ux_m_s,fluid_uy_m_s,fluid_uz_m_s,"
                                "particle_vx_m_s,particle_vy_m_s,particle_vz_m_s,particles");
        for (const auto& r : rows_)
            f << r.time << ',' << r.s << ',' << r.z << ',' << r.open_fraction << ',' << r.solids_fraction << ','
              << r.fluid_velocity.x() << ',' << r.fluid_velocity.y() << ',' << r.fluid_velocity.z() << ','
              << r.particle_velocity.x() << ',' << r.particle_velocity.y() << ',' << r.particle_velocity.z() << ','
              << r.particles << '\n';
        f.close();
    }

    /// Restart state (core/state.hpp): the snapshot rows, their count and the next requested time
    /// (an index into the sorted Params times). The plane's cells come from the grid and Params.
    template <class V>
    void visit_state(V&& v) {
        v("rows", rows_);
        v("snapshots", snapshots_);
        v("next_requested", next_);
    }
    /// After visit_state restored the state: checks it against the plane and the requested times.
    void after_restore() {
        if (next_ > p_.times.size() || rows_.size() != snapshots_ * cells_.size())
            grainflow::detail::fail("mid-plane: the checkpoint holds {} rows of {} snapshots, {} of {} requested "
                                    "times taken, and this plane has {} cells; restart with the grid, plane and times "
                                    "of the run that wrote it",
                                    rows_.size(), snapshots_, next_, p_.times.size(), cells_.size());
    }

private:
    static constexpr std::uint32_t none = std::numeric_limits<std::uint32_t>::max();
    Params p_;
    fluid::Grid grid_;
    std::vector<detail::PlaneCell> cells_;
    std::vector<std::uint32_t> slot_;
    std::vector<Vec3> sum_;
    std::vector<std::uint32_t> n_;
    std::vector<Row> rows_;
    std::size_t next_ = 0, snapshots_ = 0;
};

static_assert(Analyser<MidPlane>);

}  // namespace grainflow::analysis
