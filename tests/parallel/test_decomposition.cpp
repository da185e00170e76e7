// The block decomposition shared by the grid and the particles of an MPI run: its blocks, the
// owner of a point, the distance to a block, and the messages for a decomposition that cannot
// work. Pure arithmetic: these run without MPI.
#include <catch2/catch.hpp>
#include <grainflow/parallel/decomposition.hpp>
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

using namespace grainflow;
using parallel::BlockDecomposition;

namespace {
// The paper's column on the study's medium grid: 37 x 39 x 105 cells over 0.14 x 0.14 x 0.45 m.
BlockDecomposition paper_grid(parallel::RankGrid ranks, int rank_count, double min_thickness = 0.005) {
    return {ranks, {37, 39, 105}, Vec3(-0.07, -0.07, 0.0), Vec3(0.07, 0.07, 0.45), rank_count, min_thickness};
}
std::string message_of(auto&& f) {
    try {
        f();
    } catch (const grainflow::error& e) {
        return e.what();
    }
    return "no error";
}
}  // namespace

TEST_CASE("the decomposition option parses NX,NY,NZ and names what is wrong with bad text", "[parallel]") {
    CHECK(parallel::parse_decomposition("1,1,2") == parallel::RankGrid{1, 1, 2});
    CHECK(parallel::parse_decomposition("2,3,4") == parallel::RankGrid{2, 3, 4});
    for (const char* bad : {"1,1", "1,1,2,1", "0,1,2", "1,x,2", "", "1,,2", "-1,1,1", "1,1,2 "}) {
        const std::string m = message_of([&] { parallel::parse_decomposition(bad); });
        INFO(bad << ": " << m);
        CHECK(m.find("--decomposition") != std::string::npos);
        CHECK(m.find("NX,NY,NZ") != std::string::npos);
    }
}

TEST_CASE("blocks cut the cells on cell faces, evenly to a cell, and every cell has one block", "[parallel]") {
    const auto d = paper_grid({1, 2, 3}, 6);
    CHECK(d.rank_count() == 6);
    // 105 cells in z over 3 ranks: 35 each; 39 in y over 2: 19 and 20.
    CHECK(d.cell_begin(0) == std::array<int, 3>{0, 0, 0});
    CHECK(d.cell_end(0) == std::array<int, 3>{37, 19, 35});
    CHECK(d.cell_begin(5) == std::array<int, 3>{0, 19, 70});
    CHECK(d.cell_end(5) == std::array<int, 3>{37, 39, 105});
    int cells = 0;
    for (int r = 0; r < 6; ++r) {
        const auto b = d.cell_begin(r), e = d.cell_end(r);
        cells += (e[0] - b[0]) * (e[1] - b[1]) * (e[2] - b[2]);
        CHECK(d.rank_at(d.coordinates(r)) == r);
    }
    CHECK(cells == 37 * 39 * 105);
}

TEST_CASE("a point belongs to the block of its cell, and a point outside the box to the nearest block", "[parallel]") {
    const auto d = paper_grid({1, 1, 2}, 2);
    const double h = 0.45 / 105;  // cell height; the cut lies at cell 52 (z = 52 h)
    CHECK(d.owner_of(Vec3(0, 0, 52 * h - 1e-9)) == 0);
    CHECK(d.owner_of(Vec3(0, 0, 52 * h + 1e-9)) == 1);
    CHECK(d.owner_of(Vec3(0, 0, -0.01)) == 0);   // below the floor: the lowest block
    CHECK(d.owner_of(Vec3(0.2, 0, 0.5)) == 1);   // beyond the side and the lid
    // The distance to a block: 0 inside, the gap to the cut face outside, none beyond the box's
    // edge (the edge blocks reach out to infinity).
    CHECK(d.distance_to_block(Vec3(0, 0, 0.1), 0) == 0.0);
    CHECK(d.distance_to_block(Vec3(0, 0, 52 * h + 0.003), 0) == Approx(0.003).epsilon(1e-9));
    CHECK(d.distance_to_block(Vec3(0.5, -0.5, 52 * h - 0.002), 1) == Approx(0.002).epsilon(1e-9));
    CHECK(d.distance_to_block(Vec3(0, 0, 1.0), 1) == 0.0);
    // Every point has exactly one owner whose block distance is 0.
    for (double z = -0.01; z < 0.46; z += 0.0037) {
        const Vec3 x(0.01, -0.02, z);
        const int owner = d.owner_of(x);
        CHECK(d.distance_to_block(x, owner) == 0.0);
    }
}

TEST_CASE("a decomposition that cannot work is refused with the values and the fix", "[parallel][input]") {
    const std::string product = message_of([] { paper_grid({1, 1, 2}, 3); });
    INFO(product);
    CHECK(product.find("makes 2 blocks, but the run has 3 ranks") != std::string::npos);
    CHECK(product.find("1,1,3") != std::string::npos);
    // 105 cells over 60 ranks: blocks of 1 cell.
    const std::string thin_cells = message_of([] { paper_grid({1, 1, 60}, 60, 1e-4); });
    INFO(thin_cells);
    CHECK(thin_cells.find("blocks of 1 cells") != std::string::npos);
    CHECK(thin_cells.find("at least 2 cells") != std::string::npos);
    CHECK(thin_cells.find("at most 52 ranks along z") != std::string::npos);
    // Blocks of 10 cells (0.043 m) against a 0.05 m cut-off plus skin.
    const std::string thin_length = message_of([] { paper_grid({1, 1, 10}, 10, 0.05); });
    INFO(thin_length);
    CHECK(thin_length.find("0.05 m (the contact cut-off plus the skin)") != std::string::npos);
    CHECK(thin_length.find("at most 8 ranks along z") != std::string::npos);
    CHECK(message_of([] { paper_grid({1, 1, 8}, 8, 0.05); }) == "no error");
}

TEST_CASE("balanced slabs share a bed in a tall column evenly and stay thick enough", "[parallel]") {
    // 4000 particles in the lowest 0.1 m of the 0.45 m column, densest at the bottom.
    std::vector<Vec3> bed;
    for (int i = 0; i < 4000; ++i) bed.emplace_back(0.0, 0.0, 0.1 * std::sqrt((i + 0.5) / 4000.0));
    for (int ranks : {2, 3, 4}) {
        auto d = paper_grid({1, 1, ranks}, ranks, 0.0086);  // 0.0086 m: 3 cells of 0.45 / 105 m
        std::vector<int> even(ranks, 0), balanced(ranks, 0);
        for (const Vec3& x : bed) ++even[d.owner_of(x)];
        d.balance(bed);
        for (const Vec3& x : bed) ++balanced[d.owner_of(x)];
        INFO(ranks << " ranks: even cuts put " << even[0] << " in the lowest slab, balanced " << balanced[0]);
        CHECK(even[0] == 4000);  // the even cut at 0.45 / ranks lies above the whole bed
        // Within one cell layer's particles of the even share (a layer of 0.0043 m holds < 200 here).
        for (int c = 0; c < ranks; ++c) CHECK(std::abs(balanced[c] - 4000 / ranks) < 200);
        for (int c = 0; c < ranks; ++c) CHECK(d.cell_end(c)[2] - d.cell_begin(c)[2] >= 3);
        CHECK(d.cell_end(ranks - 1)[2] == 105);
    }
}

TEST_CASE("slabs balanced by the work of each layer", "[parallel]") {
    // A coupled step's work: the bed's 40 lowest layers cost 4 units each (particles and fluid),
    // the 65 layers above them 1 (fluid only): 225 units, so two ranks cut at the layer boundary
    // nearest 112.5 (layer 28: 28 x 4 = 112, not 116), three nearest 75 and 150 (layers 19 and 37:
    // 76, not 72, and 148, not 152: a tie keeps the lower).
    std::vector<double> work(105, 1.0);
    std::fill(work.begin(), work.begin() + 40, 4.0);
    auto two = paper_grid({1, 1, 2}, 2, 0.0086);
    two.balance_layers(2, work);
    CHECK(two.cell_end(0)[2] == 28);
    auto three = paper_grid({1, 1, 3}, 3, 0.0086);
    three.balance_layers(2, work);
    CHECK(three.cell_end(0)[2] == 19);
    CHECK(three.cell_end(1)[2] == 37);
    CHECK(three.cell_end(2)[2] == 105);
    // The work of every layer of the axis, no fewer.
    CHECK_THROWS_WITH(two.balance_layers(2, std::vector<double>(104, 1.0)), Catch::Contains("the grid has 105"));

    // Aligned to 4 layers (the pressure solve coarsens a slab on its rank while it starts on an
    // even layer): equal cells cut at 52.5 go to 52; three ranks' 19 and 37 to 20 and 36; a cut
    // that the blocks' thickness forbids at the multiple keeps the nearest one allowed.
    std::vector<double> cells(105, 1.0);
    auto aligned = paper_grid({1, 1, 2}, 2, 0.0086);
    aligned.balance_layers(2, cells, 4);
    CHECK(aligned.cell_end(0)[2] == 52);
    auto aligned3 = paper_grid({1, 1, 3}, 3, 0.0086);
    aligned3.balance_layers(2, work, 4);
    CHECK(aligned3.cell_end(0)[2] == 20);
    CHECK(aligned3.cell_end(1)[2] == 36);
    std::vector<double> low(105, 0.0);
    low[0] = 1.0;  // all the work in layer 0: the cut goes as low as the 2-cell minimum lets it
    auto thin = paper_grid({1, 1, 2}, 2, 0.0);
    thin.balance_layers(2, low, 4);
    CHECK(thin.cell_end(0)[2] == 4);  // the minimum is 2 layers: 2 is not a multiple of 4, 4 is allowed
    CHECK_THROWS_WITH(thin.balance_layers(2, low, 0), Catch::Contains("alignment of 0 layers"));
}
