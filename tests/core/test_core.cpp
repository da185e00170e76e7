#include <catch2/catch.hpp>
#include <grainflow/core/large_pages.hpp>
#include <grainflow/core/random.hpp>
#include <grainflow/geometry/column.hpp>
#include <grainflow/particles/material.hpp>
#include <grainflow/particles/particle_set.hpp>

using namespace grainflow;

TEST_CASE("cylinder column has the open cross-section pi D^2/4 and three walls") {
    auto c = geometry::Column::cylinder(0.14, 0.45);
    CHECK(c.cross_section_area() == Approx(pi * 0.14 * 0.14 / 4).epsilon(1e-14));
    CHECK(c.walls().size() == 3);
    CHECK(c.contains({0.06, 0.0, 0.1}, 0.002));
    CHECK_FALSE(c.contains({0.069, 0.0, 0.1}, 0.002));
    CHECK_THROWS_WITH(geometry::Column::cylinder(-1.0, 0.45), Catch::Contains("column diameter = -1"));
}

TEST_CASE("particle set fields permute together") {
    particles::ParticleSet p;
    p.add({0, 0, 1}, 1e-3, 2230, 0);
    p.add({0, 0, 2}, 2e-3, 2230, 1);
    std::vector<std::uint32_t> order{1, 0};
    p.permute(order);
    CHECK(p.id[0] == 1);
    CHECK(p.radius[0] == 2e-3);
    CHECK(p.position[0].z() == 2.0);
    CHECK(p.species[1] == 0);
    CHECK_THROWS_WITH(p.add({0, 0, 0}, 0.0, 2230, 0), Catch::Contains("particle radius = 0"));
}

TEST_CASE("random numbers are reproducible and uniform") {
    Random a(7), b(7);
    double sum = 0.0;
    for (int i = 0; i < 100000; ++i) {
        const double x = a.uniform();
        REQUIRE(x == b.uniform());
        REQUIRE(x >= 0.0);
        REQUIRE(x < 1.0);
        sum += x;
    }
    CHECK(sum / 100000 == Approx(0.5).margin(0.005));
}

TEST_CASE("large-page vectors keep their values through growth, copies and swaps") {
    // A large array starts on a 2 MiB boundary (where the system has transparent huge pages);
    // growing from small to large storage and back keeps every value.
    LargePageVector<double> v;
    const std::size_t large = 3 * LargePageAllocator<double>::threshold_bytes / sizeof(double);
    for (std::size_t k = 0; k < large; ++k) v.push_back(0.5 * static_cast<double>(k));
#ifdef GRAINFLOW_LARGE_PAGES
    CHECK(reinterpret_cast<std::uintptr_t>(v.data()) % LargePageAllocator<double>::page_bytes == 0);
#endif
    LargePageVector<double> copy = v, small(10, 1.0);
    copy.swap(small);
    REQUIRE(small.size() == large);
    bool same = true;
    for (std::size_t k = 0; k < large; ++k) same = same && small[k] == 0.5 * static_cast<double>(k);
    CHECK(same);
    CHECK(copy.size() == 10);
    small.resize(5);
    small.shrink_to_fit();
    CHECK(small.back() == 2.0);
}
