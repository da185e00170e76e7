// The Verlet list against a brute-force search over all pairs: particles in cell order take the
// half-stencil search, particles in any other order the full 27-cell one; both must list
// exactly the pairs within r_i + r_j + skin, each once, sorted.
#include <catch2/catch.hpp>
#include <grainflow/dem/dem_solver.hpp>
#include <algorithm>
#include <numeric>
#include <random>
#include <vector>

using namespace grainflow;

namespace {

struct Binned {
    std::vector<std::uint32_t> cell_of, cell_start, members;
};

Binned bin(const std::vector<Vec3>& x, const dem::CellGrid& grid) {
    Binned b;
    b.cell_of.resize(x.size());
    b.cell_start.assign(grid.size() + 1, 0);
    for (std::size_t i = 0; i < x.size(); ++i) ++b.cell_start[(b.cell_of[i] = grid.cell_of(x[i])) + 1];
    for (std::size_t c = 0; c < grid.size(); ++c) b.cell_start[c + 1] += b.cell_start[c];
    std::vector<std::uint32_t> fill(b.cell_start.begin(), b.cell_start.end() - 1);
    b.members.resize(x.size());
    for (std::size_t i = 0; i < x.size(); ++i) b.members[fill[b.cell_of[i]]++] = static_cast<std::uint32_t>(i);
    return b;
}

/// Every pair j > i within the cut-off, row by row, sorted: the list the Verlet list must equal.
std::vector<std::vector<std::uint32_t>> all_pairs(const std::vector<Vec3>& x, const std::vector<double>& r, double skin) {
    std::vector<std::vector<std::uint32_t>> rows(x.size());
    for (std::size_t i = 0; i < x.size(); ++i)
        for (std::size_t j = i + 1; j < x.size(); ++j) {
            const double cut = r[i] + r[j] + skin;
            if ((x[i] - x[j]).squaredNorm() < cut * cut) rows[i].push_back(static_cast<std::uint32_t>(j));
        }
    return rows;
}

void require_equal(const dem::VerletList<dem::PairHistory<dem::rolling::None>>& list,
                   const std::vector<std::vector<std::uint32_t>>& rows) {
    REQUIRE(list.particles() == rows.size());
    std::size_t pairs = 0;
    for (std::size_t i = 0; i < rows.size(); ++i) {
        const std::vector<std::uint32_t> got(list.partners.begin() + list.offsets[i], list.partners.begin() + list.offsets[i + 1]);
        REQUIRE(got == rows[i]);
        pairs += rows[i].size();
    }
    REQUIRE(list.size() == pairs);
}

}  // namespace

TEST_CASE("the Verlet list holds exactly the pairs within the cut-off, in cell order and in any order", "[dem][neighbours]") {
    // 3000 spheres of 3 and 4 mm at random in a 6 x 5 x 8 cm box: dense enough for rows of
    // several partners, with cells on every face of the box.
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const Vec3 lo(0.0, 0.0, 0.0), hi(0.06, 0.05, 0.08);
    const std::size_t n = 3000;
    std::vector<Vec3> x(n);
    std::vector<double> r(n);
    for (std::size_t i = 0; i < n; ++i) {
        x[i] = Vec3(u(rng) * hi.x(), u(rng) * hi.y(), u(rng) * hi.z());
        r[i] = u(rng) < 0.5 ? 1.5e-3 : 2.0e-3;
    }
    const double skin = 0.6e-3;
    const dem::CellGrid grid(lo, hi, 2.0 * 2.0e-3 + skin);
    REQUIRE(grid.nx >= 3);

    for (int threads : {1, 2}) {
        DYNAMIC_SECTION("in the order of insertion (full stencil), " << threads << " thread(s)") {
            const Binned b = bin(x, grid);
            REQUIRE_FALSE(std::is_sorted(b.cell_of.begin(), b.cell_of.end()));
            dem::VerletList<dem::PairHistory<dem::rolling::None>> list;
            list.rebuild(x, r, skin, grid, b.cell_of, b.cell_start, b.members, {}, threads);
            require_equal(list, all_pairs(x, r, skin));
        }
        DYNAMIC_SECTION("in cell order (half stencil), " << threads << " thread(s)") {
            // Sort by cell, as the DEM does at a rebuild: members are then 0, 1, 2, ...
            const Binned first = bin(x, grid);
            std::vector<Vec3> xs(n);
            std::vector<double> rs(n);
            for (std::size_t m = 0; m < n; ++m) {
                xs[m] = x[first.members[m]];
                rs[m] = r[first.members[m]];
            }
            const Binned b = bin(xs, grid);
            std::vector<std::uint32_t> identity(n);
            std::iota(identity.begin(), identity.end(), 0u);
            REQUIRE(b.members == identity);
            dem::VerletList<dem::PairHistory<dem::rolling::None>> list;
            list.rebuild(xs, rs, skin, grid, b.cell_of, b.cell_start, b.members, {}, threads);
            const auto rows = all_pairs(xs, rs, skin);
            std::size_t pairs = 0;
            for (const auto& row : rows) pairs += row.size();
            REQUIRE(pairs > n);  // rows worth comparing: about 1.7 partners a particle
            require_equal(list, rows);
        }
    }
}
