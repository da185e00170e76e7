#include <catch2/catch.hpp>
#include "vf_test_util.hpp"
#include <grainflow/concepts/void_fraction.hpp>
#include <grainflow/coupling/void_fraction/centre.hpp>
#include <grainflow/coupling/void_fraction/divided.hpp>
#include <grainflow/fluid/grid.hpp>
#include <cmath>
#include <map>

using namespace grainflow;
using coupling::SubVolume;
using coupling::VoidFractionScheme;
using coupling::void_fraction::CellLocator;
using coupling::void_fraction::Centre;
using coupling::void_fraction::Divided;

// ---- concept checks (compile-time) ------------------------------------------------------------
namespace {
struct NoMaxParts {  // split but no compile-time bound
    static constexpr std::string_view name = "x";
    int split(const fluid::Grid&, const Vec3&, double, std::array<SubVolume, 1>&) const noexcept { return 0; }
};
struct MayThrow {  // not noexcept: the mapping calls it inside a parallel loop
    static constexpr std::string_view name = "x";
    static constexpr std::size_t max_parts = 1;
    int split(const fluid::Grid&, const Vec3&, double, std::array<SubVolume, 1>&) const { return 0; }
};
struct NoName {
    static constexpr std::size_t max_parts = 1;
    int split(const fluid::Grid&, const Vec3&, double, std::array<SubVolume, 1>&) const noexcept { return 0; }
};
struct ZeroParts {
    static constexpr std::string_view name = "x";
    static constexpr std::size_t max_parts = 0;
    int split(const fluid::Grid&, const Vec3&, double, std::array<SubVolume, 0>&) const noexcept { return 0; }
};
}  // namespace
static_assert(VoidFractionScheme<Centre>);
static_assert(VoidFractionScheme<Divided>);
static_assert(!VoidFractionScheme<int>);
static_assert(!VoidFractionScheme<NoMaxParts>);
static_assert(!VoidFractionScheme<MayThrow>);
static_assert(!VoidFractionScheme<NoName>);
static_assert(!VoidFractionScheme<ZeroParts>);

namespace {
// Weights of one particle summed per cell (a map, so the order of parts does not matter).
template <class S>
std::map<Index, double> shares(const S& s, const fluid::Grid& g, const Vec3& x, double r) {
    std::map<Index, double> m;
    double total = 0.0;
    const int n = coupling::visit_sub_volumes(s, g, x, r, [&](const SubVolume& sv) {
        CHECK(g.is_open(sv.cell));
        CHECK(sv.weight > 0.0);
        CHECK(m.count(sv.cell) == 0);  // parts are merged per cell
        m[sv.cell] += sv.weight;
        total += sv.weight;
    });
    CHECK(n == static_cast<int>(m.size()));
    CHECK(total == Approx(1.0).epsilon(1e-15));
    return m;
}
}  // namespace

TEST_CASE("Divided: the shell radii are the volume centroids of the equal-volume shells") {
    const auto s = Divided::shell_radii();
    CHECK(s.inner == Approx(0.6276).margin(5e-5));
    CHECK(s.outer == Approx(0.9085).margin(5e-5));
    // The centroid radius is the mean of r over the shell's volume: check it by quadrature.
    const double r0 = std::cbrt(1.0 / 29), r1 = std::cbrt(15.0 / 29);
    auto mean_r = [](double a, double b) {
        const int n = 20000;
        double num = 0, den = 0;
        for (int k = 0; k < n; ++k) {
            const double r = a + (b - a) * (k + 0.5) / n;
            num += r * r * r;
            den += r * r;
        }
        return num / den;
    };
    CHECK(s.inner == Approx(mean_r(r0, r1)).epsilon(1e-8));
    CHECK(s.outer == Approx(mean_r(r1, 1.0)).epsilon(1e-8));
    // Equal volumes: core 1/29, each shell 14/29.
    CHECK(r0 * r0 * r0 == Approx(1.0 / 29));
    CHECK(r1 * r1 * r1 - r0 * r0 * r0 == Approx(14.0 / 29));
    CHECK(1.0 - r1 * r1 * r1 == Approx(14.0 / 29));
}

TEST_CASE("Divided: 29 points, centre + 2 shells of 6 axis and 8 diagonal directions, balanced") {
    const Divided d;
    const auto& off = d.offsets();
    REQUIRE(off.size() == 29);
    CHECK(off[0].norm() == 0.0);
    const auto s = Divided::shell_radii();
    Vec3 sum = Vec3::Zero();
    int axis = 0, diagonal = 0;
    for (int k = 1; k < 29; ++k) {
        const double rho = k < 15 ? s.inner : s.outer;
        CHECK(off[k].norm() == Approx(rho).epsilon(1e-14));
        const Vec3 u = off[k] / rho;
        const int zeros = (std::abs(u.x()) < 1e-15) + (std::abs(u.y()) < 1e-15) + (std::abs(u.z()) < 1e-15);
        if (zeros == 2) {
            ++axis;
        } else {
            ++diagonal;
            // polar angle 45 or 135 degrees, azimuth 45, 135, 225 or 315 degrees
            const double polar = std::acos(u.z()) * 180 / pi;
            const double azimuth = std::atan2(u.y(), u.x()) * 180 / pi;
            CHECK((std::abs(polar - 45) < 1e-12 || std::abs(polar - 135) < 1e-12));
            CHECK(std::abs(std::fmod(azimuth + 360.0, 90.0) - 45.0) < 1e-12);
        }
        sum += off[k];
    }
    CHECK(axis == 12);
    CHECK(diagonal == 16);
    CHECK(sum.norm() < 1e-14);  // the points' centroid is the sphere's centre
}

TEST_CASE("Divided spreads a particle across the cells it straddles; Centre does not") {
    const auto col = geometry::Column::box(0.04, 0.04, 0.04);
    const fluid::Grid g(col, {4, 4, 4});  // 10 mm cells
    const double r = 2e-3, eps = 1e-9;
    const Divided div;
    const Centre cen;

    SECTION("centre just above an x face: 19 of 29 parts above it, 10 below") {
        const Vec3 x(0.0 + eps, -0.015, 0.025);  // x = 0 is the face between cells i = 1 and 2
        const auto m = shares(div, g, x, r);
        REQUIRE(m.size() == 2);
        CHECK(m.at(g.index(2, 0, 2)) == Approx(19.0 / 29).epsilon(1e-15));
        CHECK(m.at(g.index(1, 0, 2)) == Approx(10.0 / 29).epsilon(1e-15));
        const auto c = shares(cen, g, x, r);
        REQUIRE(c.size() == 1);
        CHECK(c.at(g.index(2, 0, 2)) == 1.0);
    }
    SECTION("centre just inside a cell corner: shares by octant") {
        const Vec3 x(eps, 0.01 + eps, 0.02 + eps);  // corner of cells i 1|2, j 2|3, k 1|2
        const auto m = shares(div, g, x, r);
        // Count the points in each octant from their offsets (a zero coordinate counts as upper).
        std::map<Index, int> expect;
        for (const Vec3& o : div.offsets())
            ++expect[g.index(o.x() >= 0 ? 2 : 1, o.y() >= 0 ? 3 : 2, o.z() >= 0 ? 2 : 1)];
        REQUIRE(m.size() == expect.size());
        CHECK(m.size() == 8);  // every octant gets at least one diagonal point
        for (const auto& [cell, count] : expect) CHECK(m.at(cell) == Approx(count / 29.0).epsilon(1e-15));
        CHECK(expect.at(g.index(2, 3, 2)) == 1 + 6 + 2);  // centre, +x +y +z axes, one diagonal per shell
        CHECK(shares(cen, g, x, r).size() == 1);
    }
    SECTION("a particle inside one cell stays whole") {
        const auto m = shares(div, g, Vec3(0.005, 0.005, 0.005), r);
        REQUIRE(m.size() == 1);
        CHECK(m.begin()->second == Approx(1.0).epsilon(1e-15));
    }
}

TEST_CASE("Divided: points outside the fluid give their share to the centre's cell") {
    SECTION("box: a particle touching the x wall") {
        const auto col = geometry::Column::box(0.04, 0.04, 0.04);
        const fluid::Grid g(col, {4, 4, 4});
        const double r = 2e-3;
        const Vec3 x(0.02 - r, 0.005, 0.005);  // touches x = +0.02; the +x axis point is inside
        const auto m = shares(Divided{}, g, x, r);
        REQUIRE(m.size() == 1);
        CHECK(m.begin()->first == g.index(3, 2, 0));
        // Half a radius past the wall: the outer +x point (0.9085 R) and the inner one are outside.
        const Vec3 y(0.02 - 0.5 * r, 0.005, 0.005);
        CHECK(shares(Divided{}, g, y, r).size() == 1);
    }
    SECTION("cylinder: a particle touching the wall lies in a cut cell and keeps all its volume") {
        const auto col = geometry::Column::cylinder(0.05, 0.1);
        const fluid::Grid g(col, {9, 9, 10});
        const double r = 2e-3;
        const CellLocator loc(g);
        int cut_cells = 0;
        for (int k = 0; k < 16; ++k) {
            const double th = 2 * pi * (k + 0.37) / 16;
            const Vec3 x((0.025 - r) * std::cos(th), (0.025 - r) * std::sin(th), 0.05);
            const Index c = loc.fluid_cell(x);
            REQUIRE(c >= 0);
            cut_cells += g.open_fraction(c) < 1.0;
            shares(Divided{}, g, x, r);  // checks open cells, weights > 0, sum 1
            const auto m = shares(Centre{}, g, x, r);
            CHECK(m.begin()->first == c);
        }
        CHECK(cut_cells > 0);
    }
}

TEST_CASE("CellLocator: fluid cells, faces, and centres outside the fluid") {
    const auto col = geometry::Column::cylinder(0.05, 0.1);
    const fluid::Grid g(col, {9, 9, 10});
    const CellLocator loc(g);
    CHECK(loc.fluid_cell({0.0, 0.0, 0.05}) == g.linear_cell_of({0.0, 0.0, 0.05}));
    CHECK(loc.fluid_cell({0.0, 0.0, -1e-9}) == -1);     // below the inlet
    CHECK(loc.fluid_cell({0.024, 0.024, 0.05}) == -1);  // in the box, outside the cylinder
    CHECK(loc.fluid_cell({0.0, 0.0, 0.1}) == g.index(4, 4, 9));  // the outlet face: last cell
    // A centre 0.1 mm past the curved wall (a contact overlap) goes to the nearest open cell.
    const Vec3 past(0.0251 * std::cos(0.3), 0.0251 * std::sin(0.3), 0.05);
    const Index c = loc.centre_cell(past);
    REQUIRE(c >= 0);
    CHECK(g.is_open(c));
    CHECK((g.cell_centre(c) - past).head<2>().norm() < 1.5 * g.dx());
    CHECK(loc.centre_cell({0.0, 0.0, 0.2}) == -1);  // above the column
    std::array<SubVolume, 29> out;
    CHECK(Divided{}.split(g, {0.0, 0.0, 0.2}, 1e-3, out) == 0);
    std::array<SubVolume, 1> one;
    CHECK(Centre{}.split(g, {0.0, 0.0, 0.2}, 1e-3, one) == 0);
}
