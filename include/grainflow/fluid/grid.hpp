#pragma once
#include <grainflow/core/error.hpp>
#include <grainflow/core/types.hpp>
#include <grainflow/geometry/column.hpp>
#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

namespace grainflow::fluid {

/// The column cross-section as the cut-cell geometry sees it: a disk of radius `radius` centred
/// on the axis, or a rectangle of half-widths `half_x`, `half_y`. The column is invariant in z,
/// so every open fraction of a cell, a face or a momentum control volume is a 2-D quantity.
struct CrossSection {
    bool disk = true;
    double radius = 0.07;
    double half_x = 0.07;
    double half_y = 0.07;

    static CrossSection of(const geometry::Column& c) {
        CrossSection s;
        s.disk = c.is_cylinder();
        s.radius = c.radius();
        s.half_x = 0.5 * c.width_x();
        s.half_y = 0.5 * c.width_y();
        return s;
    }

    /// Open length of the segment x = c, y in [y0, y1]. A segment lying on a box wall is closed.
    double segment_x(double c, double y0, double y1) const {
        if (disk) {
            if (std::abs(c) >= radius) return 0.0;
            const double s = std::sqrt(radius * radius - c * c);
            return std::max(0.0, std::min(y1, s) - std::max(y0, -s));
        }
        if (std::abs(c) >= half_x * (1.0 - 1e-12)) return 0.0;
        return std::max(0.0, std::min(y1, half_y) - std::max(y0, -half_y));
    }
    /// Open length of the segment y = c, x in [x0, x1].
    double segment_y(double c, double x0, double x1) const {
        if (disk) return segment_x(c, x0, x1);
        if (std::abs(c) >= half_y * (1.0 - 1e-12)) return 0.0;
        return std::max(0.0, std::min(x1, half_x) - std::max(x0, -half_x));
    }

    struct AreaMoments {
        double area = 0.0;
        double cx = 0.0;  ///< centroid of the open part (meaningful when area > 0)
        double cy = 0.0;
    };
    /// Exact open area and centroid of the rectangle [x0, x1] x [y0, y1].
    AreaMoments rectangle(double x0, double x1, double y0, double y1) const {
        AreaMoments m;
        if (!disk) {
            const double a0 = std::max(x0, -half_x), a1 = std::min(x1, half_x);
            const double b0 = std::max(y0, -half_y), b1 = std::min(y1, half_y);
            if (a1 <= a0 || b1 <= b0) return m;
            m.area = (a1 - a0) * (b1 - b0);
            m.cx = 0.5 * (a0 + a1);
            m.cy = 0.5 * (b0 + b1);
            return m;
        }
        const double r = radius, r2 = r * r;
        const double xa = std::max(x0, -r), xb = std::min(x1, r);
        if (xb <= xa) return m;
        // Breakpoints where the circle crosses y = y0 or y = y1: between them the chord's
        // upper and lower ends are each either a straight side or the circle.
        std::array<double, 6> bp{};
        int n = 0;
        bp[n++] = xa;
        bp[n++] = xb;
        for (double y : {y0, y1})
            if (std::abs(y) < r)
                for (double sx : {-1.0, 1.0}) {
                    const double x = sx * std::sqrt(r2 - y * y);
                    if (x > xa && x < xb) bp[n++] = x;
                }
        for (int p = 1; p < n; ++p)  // insertion sort of at most 6 values
            for (int q = p; q > 0 && bp[q - 1] > bp[q]; --q) std::swap(bp[q - 1], bp[q]);
        auto g = [&](double x) {  // integral of sqrt(r^2 - x^2)
            const double xc = std::clamp(x / r, -1.0, 1.0);
            return 0.5 * (x * std::sqrt(std::max(0.0, r2 - x * x)) + r2 * std::asin(xc));
        };
        auto h = [&](double x) { return -std::pow(std::max(0.0, r2 - x * x), 1.5) / 3.0; };  // of x sqrt(.)
        double area = 0.0, mx = 0.0, my = 0.0;
        for (int p = 0; p + 1 < n; ++p) {
            const double a = bp[p], b = bp[p + 1];
            if (b <= a) continue;
            // Which end is the circle is constant on a piece; test off-centre so that a tangent
            // point (|y0| or |y1| = r at x = 0) is never the point tested.
            const double xm = a + 0.4142135623730951 * (b - a), sm = std::sqrt(std::max(0.0, r2 - xm * xm));
            const bool up_circle = sm < y1, lo_circle = -sm > y0;
            const double up_m = up_circle ? sm : y1, lo_m = lo_circle ? -sm : y0;
            if (up_m <= lo_m) continue;
            // integrals over [a, b] of upper, lower, x*upper, x*lower, upper^2, lower^2
            const double is = g(b) - g(a), ixs = h(b) - h(a);
            const double i1 = b - a, ix = 0.5 * (b * b - a * a);
            const double is2 = r2 * (b - a) - (b * b * b - a * a * a) / 3.0;
            const double iu = up_circle ? is : y1 * i1, il = lo_circle ? -is : y0 * i1;
            const double ixu = up_circle ? ixs : y1 * ix, ixl = lo_circle ? -ixs : y0 * ix;
            const double iu2 = up_circle ? is2 : y1 * y1 * i1, il2 = lo_circle ? is2 : y0 * y0 * i1;
            area += iu - il;
            mx += ixu - ixl;
            my += 0.5 * (iu2 - il2);
        }
        m.area = area;
        if (area > 0.0) {
            m.cx = mx / area;
            m.cy = my / area;
        }
        return m;
    }

    /// Visits the wall curve in short pieces: f(point x, y, outward normal nx, ny, length dl).
    template <class F>
    void march_wall(double dl, F&& f) const {
        if (disk) {
            const int n = std::max(64, static_cast<int>(std::ceil(2.0 * pi * radius / dl)));
            const double dth = 2.0 * pi / n;
            for (int s = 0; s < n; ++s) {
                const double th = (s + 0.5) * dth, c = std::cos(th), sn = std::sin(th);
                f(radius * c, radius * sn, c, sn, radius * dth);
            }
            return;
        }
        auto side = [&](double xa, double ya, double xb, double yb, double nx, double ny) {
            const double len = std::hypot(xb - xa, yb - ya);
            const int n = std::max(8, static_cast<int>(std::ceil(len / dl)));
            for (int s = 0; s < n; ++s) {
                const double t = (s + 0.5) / n;
                f(xa + t * (xb - xa), ya + t * (yb - ya), nx, ny, len / n);
            }
        };
        side(-half_x, -half_y, half_x, -half_y, 0.0, -1.0);
        side(half_x, -half_y, half_x, half_y, 1.0, 0.0);
        side(half_x, half_y, -half_x, half_y, 0.0, 1.0);
        side(-half_x, half_y, -half_x, -half_y, -1.0, 0.0);
    }
};

/// Cut-cell geometry of one family of 2-D control volumes: node (i, j) owns the rectangle of
/// size hx x hy centred on (x0 + i hx, y0 + j hy). Used for the pressure cells (which are also
/// the control volumes of the z velocity) and for the staggered x and y velocity volumes.
struct CutLattice {
    int nx = 0, ny = 0;
    double x0 = 0.0, y0 = 0.0, hx = 0.0, hy = 0.0;
    std::vector<double> area;    ///< open area fraction of the node's rectangle, nx*ny
    std::vector<double> face_x;  ///< open fraction of the rectangle side x = x0 + (i - 1/2) hx, (nx+1)*ny
    std::vector<double> face_y;  ///< open fraction of the side y = y0 + (j - 1/2) hy, nx*(ny+1)
    std::vector<double> centroid_x, centroid_y;
    /// No-slip wall conductance: sum over the wall pieces inside the rectangle of dl / d_n, d_n the
    /// normal distance from the open centroid to the wall (dimensionless; times mu * dz gives a
    /// coefficient in kg/s).
    std::vector<double> wall;

    Index node(int i, int j) const { return i + static_cast<Index>(nx) * j; }
    Index fx(int i, int j) const { return i + static_cast<Index>(nx + 1) * j; }
    Index fy(int i, int j) const { return i + static_cast<Index>(nx) * j; }

    void build(const CrossSection& s, int nx_, int ny_, double x0_, double y0_, double hx_, double hy_) {
        nx = nx_, ny = ny_, x0 = x0_, y0 = y0_, hx = hx_, hy = hy_;
        area.assign(static_cast<std::size_t>(nx) * ny, 0.0);
        centroid_x.assign(area.size(), 0.0);
        centroid_y.assign(area.size(), 0.0);
        wall.assign(area.size(), 0.0);
        face_x.assign(static_cast<std::size_t>(nx + 1) * ny, 0.0);
        face_y.assign(static_cast<std::size_t>(nx) * (ny + 1), 0.0);
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
                const double xc = x0 + i * hx, yc = y0 + j * hy;
                auto m = s.rectangle(xc - 0.5 * hx, xc + 0.5 * hx, yc - 0.5 * hy, yc + 0.5 * hy);
                area[node(i, j)] = std::clamp(m.area / (hx * hy), 0.0, 1.0);
                centroid_x[node(i, j)] = m.area > 0.0 ? m.cx : xc;
                centroid_y[node(i, j)] = m.area > 0.0 ? m.cy : yc;
            }
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i <= nx; ++i) {
                const double x = x0 + (i - 0.5) * hx, yc = y0 + j * hy;
                face_x[fx(i, j)] = std::clamp(s.segment_x(x, yc - 0.5 * hy, yc + 0.5 * hy) / hy, 0.0, 1.0);
            }
        for (int j = 0; j <= ny; ++j)
            for (int i = 0; i < nx; ++i) {
                const double y = y0 + (j - 0.5) * hy, xc = x0 + i * hx;
                face_y[fy(i, j)] = std::clamp(s.segment_y(y, xc - 0.5 * hx, xc + 0.5 * hx) / hx, 0.0, 1.0);
            }
        // Slivers below 1e-9 of a cell are closed, and a face is closed unless both its volumes are
        // open, so no flux can reach a closed volume.
        for (auto& a : area)
            if (a < 1e-9) a = 0.0;
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i <= nx; ++i)
                if (i == 0 || i == nx || area[node(i - 1, j)] == 0.0 || area[node(i, j)] == 0.0) face_x[fx(i, j)] = 0.0;
        for (int j = 0; j <= ny; ++j)
            for (int i = 0; i < nx; ++i)
                if (j == 0 || j == ny || area[node(i, j - 1)] == 0.0 || area[node(i, j)] == 0.0) face_y[fy(i, j)] = 0.0;
        const double h = std::min(hx, hy);
        s.march_wall(h / 256.0, [&](double px, double py, double nxw, double nyw, double dl) {
            const int i = std::clamp(static_cast<int>(std::floor((px - (x0 - 0.5 * hx)) / hx)), 0, nx - 1);
            const int j = std::clamp(static_cast<int>(std::floor((py - (y0 - 0.5 * hy)) / hy)), 0, ny - 1);
            const Index n = node(i, j);
            if (area[n] <= 0.0) return;
            const double dn = std::abs((px - centroid_x[n]) * nxw + (py - centroid_y[n]) * nyw);
            wall[n] += dl / std::max(dn, 1e-3 * h);
        });
    }
};

/// Uniform Cartesian grid over the column's bounding box, with cut cells for a cylinder.
///
/// Indexing: cell (i, j, k) is i + nx (j + ny k); x faces (i = 0..nx) are i + (nx+1)(j + ny k);
/// y faces (j = 0..ny) i + nx (j + (ny+1) k); z faces (k = 0..nz) i + nx (j + ny k).
/// Face (i, j, k) of the x family lies on the low-x side of cell (i, j, k).
class Grid {
public:
    Grid(const geometry::Column& column, std::array<int, 3> cells) : column_(column) {
        static constexpr const char* axis[3] = {"x", "y", "z"};
        for (int a = 0; a < 3; ++a)
            if (cells[a] < 3 || cells[a] > 100000)
                grainflow::detail::fail("fluid grid cells in {} = {} is out of range: it must lie in [3, 100000]. Give at "
                             "least 3 cells in every direction (the paper's medium grid is 37,39,105)",
                             axis[a], cells[a]);
        n_ = cells;
        const auto box = column.bounding_box();
        lo_ = box.lo;
        const Vec3 ext = box.extent();
        for (int a = 0; a < 3; ++a) h_[a] = ext[a] / n_[a];
        section_ = CrossSection::of(column);
        cells_.build(section_, n_[0], n_[1], lo_.x() + 0.5 * h_[0], lo_.y() + 0.5 * h_[1], h_[0], h_[1]);
        xvol_.build(section_, n_[0] + 1, n_[1], lo_.x(), lo_.y() + 0.5 * h_[1], h_[0], h_[1]);
        yvol_.build(section_, n_[0], n_[1] + 1, lo_.x() + 0.5 * h_[0], lo_.y(), h_[0], h_[1]);
    }

    /// A grid whose cells are as close as possible to `cell_size` (at least 3 per direction).
    static Grid with_cell_size(const geometry::Column& column, double cell_size) {
        require_positive("fluid cell size", cell_size, "Give the target edge length of a fluid cell in metres");
        const Vec3 ext = column.bounding_box().extent();
        std::array<int, 3> n{};
        for (int a = 0; a < 3; ++a) n[a] = std::max(3, static_cast<int>(std::lround(ext[a] / cell_size)));
        return Grid(column, n);
    }

    const geometry::Column& column() const { return column_; }
    const CrossSection& cross_section() const { return section_; }
    std::array<int, 3> cells() const { return n_; }
    int nx() const { return n_[0]; }
    int ny() const { return n_[1]; }
    int nz() const { return n_[2]; }
    Index size() const { return static_cast<Index>(n_[0]) * n_[1] * n_[2]; }
    Index layer_size() const { return static_cast<Index>(n_[0]) * n_[1]; }
    Index face_count(int axis) const {
        return static_cast<Index>(n_[0] + (axis == 0)) * (n_[1] + (axis == 1)) * (n_[2] + (axis == 2));
    }
    const Vec3& origin() const { return lo_; }
    double dx() const { return h_[0]; }
    double dy() const { return h_[1]; }
    double dz() const { return h_[2]; }
    double spacing(int axis) const { return h_[axis]; }
    double cell_volume() const { return h_[0] * h_[1] * h_[2]; }

    Index index(int i, int j, int k) const { return i + static_cast<Index>(n_[0]) * (j + static_cast<Index>(n_[1]) * k); }
    std::array<int, 3> ijk(Index c) const {
        const Index l = layer_size();
        const int k = static_cast<int>(c / l);
        const Index r = c - k * l;
        return {static_cast<int>(r % n_[0]), static_cast<int>(r / n_[0]), k};
    }
    Index face_index(int axis, int i, int j, int k) const {
        return i + static_cast<Index>(n_[0] + (axis == 0)) * (j + static_cast<Index>(n_[1] + (axis == 1)) * k);
    }

    /// (i, j, k) of a face of `axis` from its face_index.
    std::array<int, 3> face_ijk(int axis, Index f) const {
        const int fx = n_[0] + (axis == 0), fy = n_[1] + (axis == 1);
        const Index l = static_cast<Index>(fx) * fy;
        const int k = static_cast<int>(f / l);
        const Index r = f - k * l;
        return {static_cast<int>(r % fx), static_cast<int>(r / fx), k};
    }

    Vec3 cell_centre(int i, int j, int k) const {
        return {lo_.x() + (i + 0.5) * h_[0], lo_.y() + (j + 0.5) * h_[1], lo_.z() + (k + 0.5) * h_[2]};
    }
    Vec3 cell_centre(Index c) const {
        const auto [i, j, k] = ijk(c);
        return cell_centre(i, j, k);
    }
    /// True when x lies in the bounding box of the grid.
    bool in_box(const Vec3& x) const {
        for (int a = 0; a < 3; ++a)
            if (!(x[a] >= lo_[a] && x[a] <= lo_[a] + n_[a] * h_[a])) return false;
        return true;
    }
    /// The cell holding x, clamped to the grid (a point on the outer boundary belongs to the last cell).
    std::array<int, 3> cell_of(const Vec3& x) const {
        std::array<int, 3> c{};
        for (int a = 0; a < 3; ++a)
            c[a] = std::clamp(static_cast<int>(std::floor((x[a] - lo_[a]) / h_[a])), 0, n_[a] - 1);
        return c;
    }
    Index linear_cell_of(const Vec3& x) const {
        const auto c = cell_of(x);
        return index(c[0], c[1], c[2]);
    }

    /// Share of the cell's volume inside the column, in [0, 1] (the same on every layer).
    double open_fraction(int i, int j) const { return cells_.area[cells_.node(i, j)]; }
    double open_fraction(Index c) const { return cells_.area[static_cast<std::size_t>(c % layer_size())]; }
    double open_volume(Index c) const { return open_fraction(c) * cell_volume(); }
    bool is_open(Index c) const { return open_fraction(c) > 0.0; }
    /// Open share of a face: axis 0 = x face (i in 0..nx), 1 = y face, 2 = z face (the cell's share).
    double face_fraction(int axis, int i, int j) const {
        if (axis == 0) return (i == 0 || i == n_[0]) ? 0.0 : cells_.face_x[cells_.fx(i, j)];
        if (axis == 1) return (j == 0 || j == n_[1]) ? 0.0 : cells_.face_y[cells_.fy(i, j)];
        return cells_.area[cells_.node(i, j)];
    }
    double face_area(int axis) const { return axis == 0 ? h_[1] * h_[2] : axis == 1 ? h_[0] * h_[2] : h_[0] * h_[1]; }

    double total_open_volume() const {
        double a = 0.0;
        for (double f : cells_.area) a += f;
        return a * h_[0] * h_[1] * h_[2] * n_[2];
    }
    double open_cross_section() const {
        double a = 0.0;
        for (double f : cells_.area) a += f;
        return a * h_[0] * h_[1];
    }
    Index open_cell_count() const {
        Index n = 0;
        for (double f : cells_.area) n += f > 0.0;
        return n * n_[2];
    }

    /// Cut-cell geometry of the pressure cells (= z-velocity volumes), and of the staggered x and y
    /// velocity volumes (node i of `x_volumes` is centred on x face i).
    const CutLattice& cell_lattice() const { return cells_; }
    const CutLattice& x_volumes() const { return xvol_; }
    const CutLattice& y_volumes() const { return yvol_; }

private:
    geometry::Column column_;
    CrossSection section_;
    std::array<int, 3> n_{};
    Vec3 lo_{0, 0, 0};
    std::array<double, 3> h_{};
    CutLattice cells_, xvol_, yvol_;
};

}  // namespace grainflow::fluid
