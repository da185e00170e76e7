#include <catch2/catch.hpp>
#include <grainflow/analysis/lacey.hpp>
#include <grainflow/core/random.hpp>
#include <cmath>
#include <fstream>
#include <string>

using namespace grainflow;
using analysis::LaceyMixingIndex;
constexpr auto by_number = LaceyMixingIndex::Composition::number;

namespace {
// A 16 x 16 x 32 lattice (spacing 2.5 mm) in the box [0, 0.04]^2 x [0, 0.08]: 64 particles per
// 10 mm cell, cells never straddle z = 0.04. Large (species 1, r 2 mm) below z = 0.04.
particles::ParticleSet segregated_lattice() {
    particles::ParticleSet p;
    const double h = 2.5e-3;
    for (int k = 0; k < 32; ++k)
        for (int j = 0; j < 16; ++j)
            for (int i = 0; i < 16; ++i) {
                const Vec3 x((i + 0.5) * h, (j + 0.5) * h, (k + 0.5) * h);
                const bool large = x.z() < 0.04;
                p.add(x, large ? 2e-3 : 1.5e-3, 2230.0, large ? 1 : 0);
            }
    return p;
}
const geometry::Box3 lattice_box{{0, 0, 0}, {0.04, 0.04, 0.08}};
}  // namespace

TEST_CASE("Lacey index of a perfectly segregated layout is 0 (up to the N-1 of the sample variance)") {
    auto p = segregated_lattice();
    LaceyMixingIndex lacey(lattice_box, {.cell = 0.01, .composition = by_number});
    const auto r = lacey.evaluate(p);
    CHECK(lacey.reference_species() == 1u);  // the species of the largest particle
    CHECK(r.valid_cells == 128);
    CHECK(r.mean_occupancy == 64.0);
    CHECK(r.reference_fraction == 0.5);
    CHECK(r.rejected_cells == 0);
    // phi_i is 0 or 1: S^2 = N/(N-1) phi_m(1-phi_m), so M = -(1/(N-1)) / (1 - 1/n_mean).
    const double n = 128.0;
    CHECK(r.variance == Approx(0.25 * n / (n - 1)).epsilon(1e-14));
    CHECK(r.index == Approx(-(1.0 / (n - 1)) / (1.0 - 1.0 / 64.0)).epsilon(1e-12));
    CHECK(std::abs(r.index) < 2.0 / n);
    // The same layout with species swapped as reference: still 0.
    LaceyMixingIndex small_ref(lattice_box, {.cell = 0.01, .reference_species = 0u, .composition = by_number});
    CHECK(small_ref.evaluate(p).index == Approx(r.index).epsilon(1e-12));
}

TEST_CASE("Lacey index of a random mixture matches the expectation of a binomial draw") {
    // N particles at uniform random positions, each large with probability 0.3 independently.
    // For cell i with n_i particles, E[(phi_i - phi_m)^2] = p(1-p)(1/n_i - 1/N_tot), so
    // E[S^2] = sum_valid p(1-p)(1/n_i - 1/N_tot) / (N - 1), and the expected index
    // (S0^2 - E[S^2]) / (S0^2 - Sr^2) is slightly below 1 because mean(1/n_i) > 1/mean(n_i).
    const geometry::Box3 box{{-0.02, -0.02, 0.0}, {0.02, 0.02, 0.08}};
    double sum_diff = 0.0, sum_m = 0.0;
    const int seeds = 10;
    for (int seed = 1; seed <= seeds; ++seed) {
        Random rng(seed);
        particles::ParticleSet p;
        const int n_particles = 20000;
        for (int i = 0; i < n_particles; ++i) {
            const Vec3 x(rng.uniform(-0.02, 0.02), rng.uniform(-0.02, 0.02), rng.uniform(0.0, 0.08));
            const bool large = rng.uniform() < 0.3;
            p.add(x, large ? 2e-3 : 1.5e-3, 2230.0, large ? 1 : 0);
        }
        const double cell = 0.005;
        LaceyMixingIndex lacey(box, {.cell = cell, .composition = by_number});
        const auto r = lacey.evaluate(p);
        REQUIRE(r.valid_cells > 900);
        // Expected S^2 from the occupancies, counted independently here.
        std::vector<int> occ(8 * 8 * 16, 0);
        for (const auto& x : p.position) {
            const int i = std::min(7, int((x.x() + 0.02) / cell)), j = std::min(7, int((x.y() + 0.02) / cell)),
                      k = std::min(15, int(x.z() / cell));
            ++occ[(k * 8 + j) * 8 + i];
        }
        const double pm = r.reference_fraction, s0 = pm * (1 - pm);
        double es2 = 0.0, sum_n = 0.0;
        std::size_t valid = 0;
        for (int n : occ)
            if (n >= 3) {
                es2 += s0 * (1.0 / n - 1.0 / n_particles);
                sum_n += n;
                ++valid;
            }
        REQUIRE(valid == r.valid_cells);
        es2 /= double(valid - 1);
        const double sr = s0 / (sum_n / valid);
        const double expected = (s0 - es2) / (s0 - sr);
        CHECK(r.mean_occupancy == Approx(sum_n / valid).epsilon(1e-14));
        CHECK(r.index == Approx(expected).margin(0.02));  // one draw: ~4 standard deviations
        CHECK(expected < 1.0);  // ~0.997 at ~20 particles per cell
        CHECK(expected > 0.99);
        sum_diff += r.index - expected;
        sum_m += r.index;
    }
    // Mean over 10 draws: standard error ~0.001.
    CHECK(std::abs(sum_diff / seeds) < 0.005);
    CHECK(sum_m / seeds == Approx(1.0).margin(0.01));
}

TEST_CASE("Lacey cell counting and rejection on a hand-built case") {
    // 27 cells of 10 mm in [0, 0.03]^3. Species 1 is large (r 2 mm), species 0 small (r 1.5 mm).
    particles::ParticleSet p;
    auto put = [&](double x, double y, double z, bool large) { p.add({x, y, z}, large ? 2e-3 : 1.5e-3, 2230.0, large); };
    // cell (0,0,0): 2 large + 2 small -> phi = 1/2
    put(0.002, 0.002, 0.002, true);
    put(0.008, 0.002, 0.002, true);
    put(0.002, 0.008, 0.002, false);
    put(0.005, 0.005, 0.009, false);
    // cell (1,0,0): 3 large -> phi = 1
    put(0.012, 0.002, 0.002, true);
    put(0.015, 0.005, 0.005, true);
    put(0.018, 0.008, 0.008, true);
    // cell (2,0,0): 1 large + 1 small -> rejected (2 < 3); the far face x = 0.03 belongs to it
    put(0.025, 0.005, 0.005, true);
    put(0.030, 0.005, 0.005, false);
    // cell (0,1,0): 5 small -> phi = 0
    for (int i = 0; i < 5; ++i) put(0.001 + 0.002 * i, 0.015, 0.005, false);
    // outside the grid
    put(0.05, 0.005, 0.005, true);
    // shuffle the arrays: nothing may depend on the order
    std::vector<std::uint32_t> order(p.size());
    for (std::uint32_t i = 0; i < order.size(); ++i) order[i] = (i * 7) % order.size();
    p.permute(order);

    LaceyMixingIndex lacey(geometry::Box3{{0, 0, 0}, {0.03, 0.03, 0.03}}, {.cell = 0.01, .composition = by_number});
    CHECK(lacey.grid() == std::array<std::size_t, 3>{3, 3, 3});
    lacey.sample(1.5, p);
    const auto& r = lacey.results().back();
    CHECK(r.time == 1.5);
    CHECK(r.particles == 14);
    CHECK(r.particles_outside == 1);
    CHECK(r.occupied_cells == 4);
    CHECK(r.rejected_cells == 1);
    CHECK(r.valid_cells == 3);
    CHECK(r.rejected_share == 0.25);
    CHECK(r.mean_occupancy == Approx(4.0));
    const double pm = 6.0 / 14.0;
    CHECK(r.reference_fraction == Approx(pm).epsilon(1e-15));
    const double s2 = (std::pow(0.5 - pm, 2) + std::pow(1 - pm, 2) + std::pow(0 - pm, 2)) / 2.0;
    const double s0 = pm * (1 - pm), sr = s0 / 4.0;
    CHECK(r.variance == Approx(s2).epsilon(1e-14));
    CHECK(r.segregated_variance == Approx(s0).epsilon(1e-14));
    CHECK(r.random_variance == Approx(sr).epsilon(1e-14));
    CHECK(r.index == Approx((s0 - s2) / (s0 - sr)).epsilon(1e-14));

    // The same cells by volume (the study defines the index by number; the two differ here).
    // r^3 weights: large 8, small 3.375 (x 1e-9 m^3, the 4/3 pi cancels). Cell (0,0,0): 16 / 22.75;
    // cell (1,0,0): 1; cell (0,1,0): 0; phi_m over the 14 counted: 6 large, 8 small -> 48 / 75.
    LaceyMixingIndex by_volume(geometry::Box3{{0, 0, 0}, {0.03, 0.03, 0.03}},
                               {.cell = 0.01, .composition = LaceyMixingIndex::Composition::volume});
    const auto rv = by_volume.evaluate(p);
    const double pv = 48.0 / 75.0;
    CHECK(rv.reference_fraction == Approx(pv).epsilon(1e-14));
    const double s2v = (std::pow(16.0 / 22.75 - pv, 2) + std::pow(1 - pv, 2) + std::pow(0 - pv, 2)) / 2.0;
    const double s0v = pv * (1 - pv), srv = s0v / 4.0;
    CHECK(rv.variance == Approx(s2v).epsilon(1e-14));
    CHECK(rv.index == Approx((s0v - s2v) / (s0v - srv)).epsilon(1e-14));
    CHECK(std::abs(rv.index - r.index) > 0.05);  // the forms differ on this case
    // The default is the study's form, by number.
    LaceyMixingIndex by_default(geometry::Box3{{0, 0, 0}, {0.03, 0.03, 0.03}}, {.cell = 0.01});
    CHECK(by_default.evaluate(p).index == r.index);

    // min_particles = 2 accepts the pair cell.
    LaceyMixingIndex loose(geometry::Box3{{0, 0, 0}, {0.03, 0.03, 0.03}}, {.cell = 0.01, .min_particles = 2, .composition = by_number});
    const auto r2 = loose.evaluate(p);
    CHECK(r2.valid_cells == 4);
    CHECK(r2.rejected_cells == 0);
    CHECK(r2.mean_occupancy == Approx(14.0 / 4.0));

    // A second evaluation sees the same (the grid counters are reset).
    CHECK(lacey.evaluate(p).index == Approx(r.index).epsilon(1e-15));

    // CSV: header + one row.
    const std::string path = std::string(GRAINFLOW_BINARY_DIR) + "/test_output/lacey.csv";
    lacey.write_csv(path);
    std::ifstream in(path);
    std::string header, row, extra;
    std::getline(in, header);
    std::getline(in, row);
    CHECK(header.rfind("time_s,cell_size_m,lacey_index,", 0) == 0);
    CHECK(row.rfind("1.5,0.01", 0) == 0);
    CHECK(header.size() > 12);
    CHECK(header.substr(header.size() - 12) == ",composition");
    CHECK(row.substr(row.size() - 7) == ",number");
    CHECK_FALSE(std::getline(in, extra));
}

TEST_CASE("Lacey: one species or a single valid cell gives NaN; bad parameters are errors") {
    particles::ParticleSet p;
    for (int i = 0; i < 5; ++i) p.add({0.001 * i + 0.001, 0.005, 0.005}, 1e-3, 2230.0, 0);
    LaceyMixingIndex lacey(geometry::Box3{{0, 0, 0}, {0.01, 0.01, 0.01}}, {.cell = 0.01, .composition = by_number});
    CHECK(std::isnan(lacey.evaluate(p).index));
    CHECK_THROWS_WITH(LaceyMixingIndex(geometry::Box3{{0, 0, 0}, {0.01, 0.01, 0.01}}, {.cell = -1.0}),
                      Catch::Contains("Lacey sampling cell size = -1"));
    CHECK_THROWS_WITH(LaceyMixingIndex(geometry::Box3{{0, 0, 0}, {0.01, 0.01, 0.01}}, {.cell = 0.01, .min_particles = 0, .composition = by_number}),
                      Catch::Contains("min_particles = 0"));
    const auto column = geometry::Column::cylinder(0.14, 0.45);
    LaceyMixingIndex paper(column, {.cell = 5e-3, .composition = by_number});
    CHECK(paper.grid() == std::array<std::size_t, 3>{28, 28, 90});
}

TEST_CASE("Lacey by volume: a layered bed of equal masses of 3 and 4 mm beads is segregated (M ~ 0), by number it is not") {
    // The study's layout in small: equal masses of 4 mm below 3 mm, each layer filling whole
    // sampling cells. By number the large beads are 30 % of the particles but half the cells.
    particles::ParticleSet p;
    const double rs = 1.5e-3, rl = 2.0e-3;
    for (int k = 0; k < 4; ++k)  // large: 4 x 4 x 4 lattice at 5 mm in z in [0, 0.02)
        for (int j = 0; j < 8; ++j)
            for (int i = 0; i < 8; ++i) p.add({2.5e-3 + 5e-3 * i, 2.5e-3 + 5e-3 * j, 2.5e-3 + 5e-3 * k}, rl, 2230, 1);
    // small: the same mass, (4/3)^3 = 2.37 times as many, 11 x 11 x 5 = 605 (mass ratio
    // 605 * 27 / (256 * 64) = 0.997) in the same volume above, z in [0.02, 0.04)
    for (int k = 0; k < 5; ++k)
        for (int j = 0; j < 11; ++j)
            for (int i = 0; i < 11; ++i)
                p.add({0.04 / 11 * (i + 0.5), 0.04 / 11 * (j + 0.5), 0.022 + 4e-3 * k}, rs, 2230, 0);
    const geometry::Box3 box{{0, 0, 0}, {0.04, 0.04, 0.04}};
    LaceyMixingIndex by_volume(box, {.cell = 0.01, .composition = LaceyMixingIndex::Composition::volume});
    LaceyMixingIndex number(box, {.cell = 0.01, .composition = by_number});
    const auto rv = by_volume.evaluate(p), rn = number.evaluate(p);
    INFO("by volume M = " << rv.index << " (phi_m " << rv.reference_fraction << "), by number M = " << rn.index
                          << " (phi_m " << rn.reference_fraction << ")");
    // Every valid cell is pure, so by volume S^2 = N/(N-1) S0^2 and M = -1/(N-1) / (1 - 1/n_mean).
    CHECK(std::abs(rv.index) < 0.05);
    // By number, phi_m is far from the share of cells each species fills, and M comes out negative.
    CHECK(rn.index < -0.1);
    CHECK(rv.reference_fraction == Approx(256.0 * 64 / (256.0 * 64 + 605.0 * 27)).epsilon(1e-12));
}
