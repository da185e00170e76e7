#include <catch2/catch.hpp>
#include <grainflow/fluid/vans_piso.hpp>
#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

using namespace grainflow;

namespace {

/// c + sum of A prod_a sin(k_a x_a + p_a): smooth, non-separable fields with analytic gradients.
struct Field {
    struct Mode {
        double amp;
        std::array<double, 3> k, p;
    };
    double c = 0.0;
    std::vector<Mode> modes;

    double operator()(const Vec3& x) const {
        double s = c;
        for (const auto& m : modes) {
            double v = m.amp;
            for (int a = 0; a < 3; ++a) v *= std::sin(m.k[a] * x[a] + m.p[a]);
            s += v;
        }
        return s;
    }
    Vec3 grad(const Vec3& x) const {
        Vec3 g = Vec3::Zero();
        for (const auto& m : modes)
            for (int a = 0; a < 3; ++a) {
                double v = m.amp * m.k[a] * std::cos(m.k[a] * x[a] + m.p[a]);
                for (int b = 0; b < 3; ++b)
                    if (b != a) v *= std::sin(m.k[b] * x[b] + m.p[b]);
                g[a] += v;
            }
        return g;
    }
};

/// The manufactured case: a 0.12 x 0.08 x 0.16 m box, af between 0.35 and 0.85 varying in all
/// three directions, a velocity of 1 cm/s with div(u) of order U k.
struct Manufactured {
    double lx = 0.12, ly = 0.08, lz = 0.16, mu = 1.0;
    Field af, vel[3];

    Manufactured() {
        const double kx = 2 * pi / lx, ky = 2 * pi / ly, kz = 2 * pi / lz, u0 = 0.01;
        af = {0.6, {{0.15, {kx, 0.5 * ky, 0.0}, {0.4, 1.9, 0.5 * pi}}, {0.1, {0.0, ky, kz}, {0.0, 0.3, 0.2}}}};
        vel[0] = {0.0, {{u0, {kx, ky, 0.5 * kz}, {0.3, 0.5 * pi + 0.1, 0.6}}}};
        vel[1] = {0.0, {{0.8 * u0, {0.5 * kx, ky, kz}, {0.5 * pi + 0.2, 0.7, 0.5 * pi}}}};
        vel[2] = {0.5 * u0, {{1.2 * u0, {kx, 0.5 * ky, kz}, {0.5 * pi, 0.2, 0.9}}}};
    }

    /// Row d of af mu ((grad u)^T - 2/3 div(u) I).
    Vec3 row(int d, const Vec3& x) const {
        double div = 0.0;
        Vec3 r;
        for (int a = 0; a < 3; ++a) {
            const Vec3 g = vel[a].grad(x);
            div += g[a];
            r[a] = g[d];  // du_a / dx_d
        }
        r[d] -= 2.0 / 3.0 * div;
        return af(x) * mu * r;
    }
    /// Its divergence: the analytic first derivatives, differentiated once more by a fourth-order
    /// central difference with a step of 1e-4 m (truncation about 1e-8 relative, far below the
    /// discretisation error being measured).
    double source(int d, const Vec3& x) const {
        const double e = 1e-4;
        double s = 0.0;
        for (int a = 0; a < 3; ++a) {
            Vec3 dx = Vec3::Zero();
            dx[a] = e;
            s += (8.0 * (row(d, x + dx)[a] - row(d, x - dx)[a]) - (row(d, x + 2 * dx)[a] - row(d, x - 2 * dx)[a])) /
                 (12.0 * e);
        }
        return s;
    }

    /// A solver on `cells` with af and the velocity set to the manufactured fields.
    fluid::VansPiso<> solver(std::array<int, 3> cells, fluid::PisoSettings piso = {}) const {
        fluid::VansPiso<> s(fluid::Grid(geometry::Column::box(lx, ly, lz), cells), {.density = 1000.0, .viscosity = mu},
                            piso);
        const auto& g = s.grid();
        auto& f = s.fields();
        for (Index c = 0; c < g.size(); ++c) f.void_fraction[c] = af(g.cell_centre(c));
        for (int d = 0; d < 3; ++d) {
            auto& v = f.velocity(d);
            for_each_node(g, d, [&](int i, int j, int k) {
                if (g.face_fraction(d, i, j) > 0.0)  // wall nodes keep their zero (no-slip)
                    v[g.face_index(d, i, j, k)] = vel[d](node_position(g, d, i, j, k));
            });
        }
        return s;
    }

    static Vec3 node_position(const fluid::Grid& g, int d, int i, int j, int k) {
        const int q[3] = {i, j, k};
        Vec3 x;
        for (int a = 0; a < 3; ++a) x[a] = g.origin()[a] + (q[a] + (a == d ? 0.0 : 0.5)) * g.spacing(a);
        return x;
    }
    template <class F>
    static void for_each_node(const fluid::Grid& g, int d, F&& f) {
        for (int k = 0; k < g.nz() + (d == 2); ++k)
            for (int j = 0; j < g.ny() + (d == 1); ++j)
                for (int i = 0; i < g.nx() + (d == 0); ++i) f(i, j, k);
    }
    /// The nodes compared: at least a quarter of the box from every wall, the inlet and the outlet
    /// (the same region on every grid; the boundary treatment is not what is measured).
    bool inside(const Vec3& x) const {
        const double m = 0.25;
        return std::abs(x.x()) <= (0.5 - m) * lx && std::abs(x.y()) <= (0.5 - m) * ly && x.z() >= m * lz &&
               x.z() <= (1 - m) * lz;
    }
};

}  // namespace

TEST_CASE("the explicit viscous source is div(af mu ((grad u)^T - 2/3 div u I)), second order") {
    const Manufactured mf;
    // Errors of the three rows, max over the compared nodes relative to the largest |source|
    // there, on h = 1 cm and h = 0.5 cm.
    std::array<std::array<double, 3>, 2> err{};
    const std::array<std::array<int, 3>, 2> grids{{{12, 8, 16}, {24, 16, 32}}};
    for (int level = 0; level < 2; ++level) {
        auto s = mf.solver(grids[level]);
        s.step(1e-3);  // the source of this step is built from the fields set above
        const auto& g = s.grid();
        for (int d = 0; d < 3; ++d) {
            std::vector<double> src;
            s.explicit_viscous_source(d, src);
            double worst = 0.0, scale = 0.0;
            int count = 0;
            Manufactured::for_each_node(g, d, [&](int i, int j, int k) {
                const Vec3 x = Manufactured::node_position(g, d, i, j, k);
                if (!mf.inside(x)) return;
                const double exact = mf.source(d, x);
                worst = std::max(worst, std::abs(src[g.face_index(d, i, j, k)] - exact));
                scale = std::max(scale, std::abs(exact));
                ++count;
            });
            REQUIRE(count > 20);
            err[level][d] = worst / scale;
            INFO("grid " << level << " row " << d << ": max |S - S_exact| / max |S_exact| = " << err[level][d]
                         << " over " << count << " nodes, max |S_exact| " << scale << " N/m^3");
            CHECK(scale > 1.0);  // of order mu U k^2: the fields really exercise the terms
            // measured 8.3 / 5.7 / 4.8 % on h = 1 cm, 2.0 / 1.5 / 1.3 % on h = 0.5 cm
            CHECK(err[level][d] < (level == 0 ? 0.1 : 0.025));
        }
    }
    for (int d = 0; d < 3; ++d) {
        const double ratio = err[0][d] / err[1][d];
        INFO("row " << d << ": error ratio for h -> h/2 = " << ratio);
        CHECK(ratio > 3.5);
        CHECK(ratio < 4.5);
    }
}

TEST_CASE("the explicit viscous source enters the momentum balance as a force per unit volume") {
    // One very short step from the manufactured state with and without the explicit part. With
    // the time term dominant (mu dt / (rho h^2) = 1e-4), rho (u_on - u_off) / dt = S / af_node
    // - grad(dp) at every node; the pressure part has no discrete curl, so the z curl of both sides
    // must agree. This fails if the source is missing from the equation, scaled or signed wrongly.
    const Manufactured mf;
    const std::array<int, 3> cells{12, 8, 16};
    fluid::PisoSettings piso{.pressure_tolerance = 1e-12, .velocity_tolerance = 1e-12};
    auto on = mf.solver(cells, piso);
    piso.full_viscous_stress = false;
    auto off = mf.solver(cells, piso);
    const double dt = 1e-5, rho = 1000.0;
    on.step(dt);
    off.step(dt);
    std::array<std::vector<double>, 3> src;
    for (int d = 0; d < 3; ++d) {
        off.explicit_viscous_source(d, src[d]);
        for (double q : src[d]) REQUIRE(q == 0.0);
        on.explicit_viscous_source(d, src[d]);
    }
    const auto& g = on.grid();
    auto du = [&](int d, int i, int j, int k) {
        const Index n = g.face_index(d, i, j, k);
        return rho * (on.fields().velocity(d)[n] - off.fields().velocity(d)[n]) / dt;
    };
    // S / af at the node, af the mean of its two cells (the node af of the time term).
    auto sa = [&](int d, int i, int j, int k) {
        int lo[3] = {i, j, k};
        lo[d] -= 1;
        const double af = 0.5 * (on.fields().void_fraction[g.index(i, j, k)] +
                                 on.fields().void_fraction[g.index(lo[0], lo[1], lo[2])]);
        return src[d][g.face_index(d, i, j, k)] / af;
    };
    double worst = 0.0, scale = 0.0;
    for (int k = 2; k < g.nz() - 2; ++k)
        for (int j = 2; j < g.ny() - 1; ++j)
            for (int i = 2; i < g.nx() - 1; ++i) {
                // z curl on the edge (x face i, y face j)
                const double lhs = (du(1, i, j, k) - du(1, i - 1, j, k)) / g.dx() - (du(0, i, j, k) - du(0, i, j - 1, k)) / g.dy();
                const double rhs = (sa(1, i, j, k) - sa(1, i - 1, j, k)) / g.dx() - (sa(0, i, j, k) - sa(0, i, j - 1, k)) / g.dy();
                worst = std::max(worst, std::abs(lhs - rhs));
                scale = std::max(scale, std::abs(rhs));
            }
    INFO("max |curl(rho du/dt) - curl(S/af)| = " << worst << " against max |curl(S/af)| = " << scale);
    CHECK(scale > 100.0);
    CHECK(worst < 0.01 * scale);
}

TEST_CASE("the explicit viscous source vanishes for uniform af and divergence-free flow") {
    // Developing laminar flow in a square duct (walls on grid faces): the pressure equation makes
    // div(u) zero cell by cell to its tolerance, and on the MAC grid the explicit row then reduces
    // to (1/3) mu grad of that divergence.
    const double a = 0.1, mu = 1.0, us = 0.01;
    fluid::VansPiso<> s(fluid::Grid(geometry::Column::box(a, a, 0.3), {12, 12, 24}), {.density = 1000.0, .viscosity = mu},
                        {.inlet_velocity = us});
    s.set_plug_flow();
    for (int n = 0; n < 10; ++n) s.step(0.05);
    s.step(0.05);
    const double h = s.grid().dx(), ref = mu * us / (h * h);  // the size of each viscous term
    double worst = 0.0;
    std::vector<double> src;
    for (int d = 0; d < 3; ++d) {
        s.explicit_viscous_source(d, src);
        for (double q : src) worst = std::max(worst, std::abs(q));
    }
    INFO("max |S| = " << worst << " N/m^3 against mu U / h^2 = " << ref);
    CHECK(worst < 1e-6 * ref);  // measured 1.2e-8
}
