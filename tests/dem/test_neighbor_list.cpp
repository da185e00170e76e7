// The Verlet list against a brute-force search over all pairs: particles in cell order take the
// half-stencil search, particles in a few cell-ordered runs the half stencil in their own run and
// the whole one in later runs, particles in any other order the full 27-cell one; all must list
// exactly the pairs within r_i + r_j + skin, each once, sorted. Then the DEM's neighbour search
// over a run of moving polydisperse particles: at every rebuild the list is the brute-force one,
// between rebuilds it holds every touching pair, and the histories follow their pairs and walls
// through the spatial sorts.
#include <catch2/catch.hpp>
#include <grainflow/core/random.hpp>
#include <grainflow/dem/dem_solver.hpp>
#include <grainflow/dem/neighbor_search.hpp>
#include <algorithm>
#include <set>
#include <numeric>
#include <random>
#include <utility>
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
            REQUIRE(list.cell_ordered_runs() == 0);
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
            REQUIRE(list.cell_ordered_runs() == 1);
        }
        for (std::size_t runs : {2, 3, 4, 5}) {
            DYNAMIC_SECTION("in " << runs << " runs each in cell order, " << threads << " thread(s)") {
                // The particles dealt at random into `runs` groups, each sorted by cell, one after
                // the other (the MPI decomposition's owned particles, then its ghosts): up to
                // max_runs the runs are searched run by run, beyond it through the members.
                const Binned first = bin(x, grid);
                std::vector<std::vector<std::uint32_t>> groups(runs);
                std::mt19937_64 deal(11);
                for (std::size_t m = 0; m < n; ++m) groups[deal() % runs].push_back(first.members[m]);
                std::vector<Vec3> xs;
                std::vector<double> rs;
                for (const auto& g : groups)
                    for (std::uint32_t i : g) {
                        xs.push_back(x[i]);
                        rs.push_back(r[i]);
                    }
                const Binned b = bin(xs, grid);
                dem::VerletList<dem::PairHistory<dem::rolling::None>> list;
                list.rebuild(xs, rs, skin, grid, b.cell_of, b.cell_start, b.members, {}, threads);
                require_equal(list, all_pairs(xs, rs, skin));
                REQUIRE(list.cell_ordered_runs() == (runs <= list.max_runs ? runs : 0));
            }
        }
    }
}

namespace {

using History = dem::PairHistory<dem::rolling::None>;

/// A tangential history that names its pair: odd under the swap of i and j, as a history is
/// (its normal points from j to i), so a carried-over history must arrive flipped exactly when
/// the pair's order swapped.
Vec3 pair_tag(std::uint64_t id_i, std::uint64_t id_j) {
    const double a = static_cast<double>(id_i), b = static_cast<double>(id_j);
    return {a - b, (a - b) * (a + b), (a - b) * a * b};
}
Vec3 wall_tag(std::uint64_t id, std::size_t wall) { return {static_cast<double>(id) + 1.0, static_cast<double>(wall), -1.0}; }

bool in_row(const dem::VerletList<History>& list, std::size_t i, std::uint32_t j) {
    return std::binary_search(list.partners.begin() + list.offsets[i], list.partners.begin() + list.offsets[i + 1], j);
}

}  // namespace

TEST_CASE("the neighbour search of moving polydisperse particles: the brute-force list at every rebuild, every touching "
          "pair between them, histories carried through the sorts",
          "[dem][neighbours]") {
    // 1500 spheres of 0.5 to 2.5 mm radius (a ratio of 5) at random in a 5 x 5 x 6 cm box
    // column, moving at random velocities and bouncing off the walls, 60 moves of at most a
    // tenth of the skin each. The search re-sorts at every second rebuild, so the list is built
    // both from cell order (half stencil) and from the order of the previous build (full stencil).
    const auto column = geometry::Column::cylinder(0.05, 0.06);
    const geometry::Walls walls = column.walls();
    const geometry::Box3 box = column.bounding_box();
    const std::size_t n = 1500;
    const double r_min = 0.5e-3, r_max = 2.5e-3, skin = 0.4 * r_min;
    for (int threads : {1, 2}) {
        DYNAMIC_SECTION(threads << " thread(s)") {
            Random rng(19);
            std::vector<Vec3> x, u;
            std::vector<double> r;
            std::vector<std::uint64_t> id;
            while (x.size() < n) {
                const double ri = rng.uniform(r_min, r_max);
                const Vec3 xi(rng.uniform(-0.025, 0.025), rng.uniform(-0.025, 0.025), rng.uniform(ri, 0.06 - ri));
                if (!column.contains(xi, ri)) continue;
                x.push_back(xi);
                r.push_back(ri);
                u.push_back(Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)).normalized() *
                            rng.uniform(0.02, 0.1) * skin);
                id.push_back(x.size() - 1);
            }
            dem::NeighborSearch<History> search(skin, 2, n, walls.size());
            search.set_cells(box.lo, box.hi, r_max);
            int sorted = 0, unsorted = 0, touching_checked = 0;
            auto build = [&] {
                // Tag every history with its pair or wall, then rebuild (re-ordering as planned).
                auto& list = search.list();
                std::set<std::pair<std::uint64_t, std::uint64_t>> listed;
                for (std::size_t i = 0; i + 1 < list.offsets.size(); ++i)
                    for (std::uint32_t k = list.offsets[i]; k < list.offsets[i + 1]; ++k) {
                        list.history[k].shear = pair_tag(id[i], id[list.partners[k]]);
                        listed.insert(std::minmax(id[i], id[list.partners[k]]));
                    }
                auto& wh = search.wall_history();
                for (std::size_t i = 0; i < n; ++i)
                    for (std::size_t w = 0; w < walls.size(); ++w) wh[i * walls.size() + w].shear = wall_tag(id[i], w);
                const auto plan = search.plan_rebuild(x);
                const std::vector<std::uint32_t> old_of_new(plan.begin(), plan.end());
                (old_of_new.empty() ? unsorted : sorted) += 1;
                if (!old_of_new.empty()) {
                    particles::permute_rows(x, old_of_new);
                    particles::permute_rows(u, old_of_new);
                    particles::permute_rows(r, old_of_new);
                    particles::permute_rows(id, old_of_new);
                }
                search.rebuild(x, r, old_of_new, walls, threads);
                require_equal(list, all_pairs(x, r, skin));
                // Surviving pairs keep their history in the new orientation; new pairs start at 0.
                for (std::size_t i = 0; i < n; ++i)
                    for (std::uint32_t k = list.offsets[i]; k < list.offsets[i + 1]; ++k) {
                        const std::uint32_t j = list.partners[k];
                        const bool was_listed = listed.count(std::minmax(id[i], id[j])) > 0;
                        REQUIRE(list.history[k].shear == (was_listed ? pair_tag(id[i], id[j]) : Vec3(Vec3::Zero())));
                    }
                for (std::size_t i = 0; i < n; ++i)
                    for (std::size_t w = 0; w < walls.size(); ++w)
                        REQUIRE(wh[i * walls.size() + w].shear == wall_tag(id[i], w));
                REQUIRE(search.reference_positions() == x);
            };
            build();
            for (int move = 0; move < 60; ++move) {
                double max_move2 = 0.0;
                for (std::size_t i = 0; i < n; ++i) {
                    x[i] += u[i];
                    // Bounce off the floor, the lid and the side wall (roughly: kept near the column).
                    if (x[i].z() - r[i] < box.lo.z() || x[i].z() + r[i] > box.hi.z()) u[i].z() = -u[i].z();
                    if (std::hypot(x[i].x(), x[i].y()) + r[i] > column.radius() && x[i].head<2>().dot(u[i].head<2>()) > 0.0)
                        u[i].head<2>() = -u[i].head<2>();
                    max_move2 = std::max(max_move2, (x[i] - search.reference_positions()[i]).squaredNorm());
                }
                if (search.rebuild_due(max_move2)) {
                    build();
                    continue;
                }
                // Between builds the list holds every touching pair, and the mask every wall in touch.
                const auto& list = search.list();
                for (std::size_t i = 0; i < n; ++i) {
                    for (std::size_t j = i + 1; j < n; ++j) {
                        const double rsum = r[i] + r[j];
                        if ((x[i] - x[j]).squaredNorm() >= rsum * rsum) continue;
                        REQUIRE(in_row(list, i, static_cast<std::uint32_t>(j)));
                        ++touching_checked;
                    }
                    for (std::size_t w = 0; w < walls.planes.size(); ++w)
                        if (walls.planes[w].distance(x[i]) < r[i]) REQUIRE((search.wall_mask()[i] >> w & 1u) == 1u);
                    const auto& cyl = walls.cylinders[0];
                    if (cyl.radius - std::hypot(x[i].x() - cyl.centre_x, x[i].y() - cyl.centre_y) < r[i])
                        REQUIRE((search.wall_mask()[i] >> walls.planes.size() & 1u) == 1u);
                }
            }
            INFO("rebuilds sorted " << sorted << ", unsorted " << unsorted);
            CHECK(sorted >= 3);
            CHECK(unsorted >= 3);
            CHECK(touching_checked > 1000);
            CHECK(search.rebuilds() == static_cast<std::uint64_t>(sorted + unsorted));
        }
    }
}
