// Species layers (analysis/species_layers.hpp) on lattice beds whose profiles are known in closed
// form: a simple cubic layer of spheres of radius r and spacing a has the solids fraction
// phi(z) = pi (r^2 - (z - z_c)^2) / a^2 within r of a plane of centres z_c, so a layer's edge at
// the threshold phi_t lies sqrt(r^2 - phi_t a^2 / pi) beyond its outermost plane of centres.
#include <grainflow/analysis/species_layers.hpp>
#include <catch2/catch.hpp>
#include <cmath>

using namespace grainflow;

namespace {

const double width = 0.048;  // 12 spacings of 4 mm and 16 of 3 mm: the lattices fill the box
const auto column = geometry::Column::box(width, width, 0.2);

/// `planes` planes of a simple cubic lattice (radius r, spacing a) from the centre height z0 up.
void add_lattice(particles::ParticleSet& p, double r, double a, double z0, int planes, std::uint32_t species) {
    const int n = static_cast<int>(std::lround(width / a));
    for (int k = 0; k < planes; ++k)
        for (int i = 0; i < n; ++i)
            for (int j = 0; j < n; ++j)
                p.add({(i + 0.5) * a - 0.5 * width, (j + 0.5) * a - 0.5 * width, z0 + k * a}, r, 2230.0, species);
}

/// Where a lattice layer's profile crosses phi_t beyond its outermost plane of centres.
double edge_beyond_centres(double r, double a, double phi_t) { return std::sqrt(r * r - phi_t * a * a / pi); }

}  // namespace

TEST_CASE("species layers: two lattice layers, their edges and no mixed zone", "[species_layers]") {
    // The study's sizes: 4 mm spheres (species 1) on a 4 mm lattice, five planes from z = 2 mm,
    // and 3 mm spheres (species 0) on a 3 mm lattice, six planes from 21.5 mm.
    particles::ParticleSet p;
    add_lattice(p, 2e-3, 4e-3, 2e-3, 5, 1);
    add_lattice(p, 1.5e-3, 3e-3, 21.5e-3, 6, 0);
    const double slab = 0.5e-3;
    analysis::SpeciesLayers layers(column, {.slab = slab, .threshold = 0.05});
    layers.sample(0.0, p);
    const auto& s = layers.samples().back();
    // Tolerance: one slab, the profile's resolution.
    CHECK(s.bottom[1] == 0.0);
    CHECK(s.top[1] == Approx(18e-3 + edge_beyond_centres(2e-3, 4e-3, 0.05)).margin(slab));
    CHECK(s.bottom[0] == Approx(21.5e-3 - edge_beyond_centres(1.5e-3, 3e-3, 0.05)).margin(slab));
    CHECK(s.top[0] == Approx(36.5e-3 + edge_beyond_centres(1.5e-3, 3e-3, 0.05)).margin(slab));
    CHECK(s.total_height == Approx(s.top[0]).margin(slab));
    // The layers touch at z = 20 mm but do not interpenetrate: their edges (19.94 and 20.05 mm)
    // leave no mixed zone, up to the slab's smearing of each edge.
    CHECK(s.mixed_zone == Approx(0.0).margin(slab));
}

TEST_CASE("species layers: an upper layer reaching into the lower one gives the mixed zone", "[species_layers]") {
    // The 3 mm lattice started 4 mm lower (centres from 17.5 mm): the profiles overlap between
    // its bottom edge (about 16.05 mm) and the 4 mm layer's top edge (about 19.94 mm).
    particles::ParticleSet apart, p;
    add_lattice(apart, 2e-3, 4e-3, 2e-3, 5, 1);
    add_lattice(apart, 1.5e-3, 3e-3, 21.5e-3, 6, 0);
    add_lattice(p, 2e-3, 4e-3, 2e-3, 5, 1);
    add_lattice(p, 1.5e-3, 3e-3, 17.5e-3, 6, 0);
    const double slab = 0.5e-3;
    analysis::SpeciesLayers layers(column, {.slab = slab, .threshold = 0.05, .t_start = 1.0});
    layers.sample(0.5, apart);  // before the window: not in the mean
    layers.sample(1.0, p);
    const double top_lower = 18e-3 + edge_beyond_centres(2e-3, 4e-3, 0.05);
    const double bottom_upper = 17.5e-3 - edge_beyond_centres(1.5e-3, 3e-3, 0.05);
    const auto m = layers.mean();
    CHECK(m.mixed_zone == Approx(top_lower - bottom_upper).margin(2 * slab));
    CHECK(m.mixed_zone > 3e-3);
    CHECK(m.top[0] == Approx(32.5e-3 + edge_beyond_centres(1.5e-3, 3e-3, 0.05)).margin(slab));

    // The series survives a checkpoint round trip through visit_state.
    struct Copy {
        std::vector<double> held;
        void operator()(const char*, std::vector<double>& v) {
            if (held.empty()) held = v;
            else v = held;
        }
    } copy;
    layers.visit_state(copy);  // writes into held
    analysis::SpeciesLayers restored(column, {.slab = slab, .threshold = 0.05, .t_start = 1.0});
    restored.visit_state(copy);  // reads from held
    REQUIRE(restored.samples().size() == 2);
    CHECK(restored.mean().mixed_zone == m.mixed_zone);
    CHECK(restored.samples()[0].mixed_zone == layers.samples()[0].mixed_zone);
    CHECK(restored.samples()[0].mixed_zone < slab);
    CHECK(restored.samples()[1].top == layers.samples()[1].top);
}

TEST_CASE("species layers: a bed of one species has its layer and no mixed zone", "[species_layers]") {
    // A monodisperse bed: the programs give lower = upper = its species. Without the rule the
    // mixed zone would be top - bottom, the whole bed (19.5 mm here).
    particles::ParticleSet p;
    add_lattice(p, 1.5e-3, 3e-3, 1.5e-3, 6, 0);
    analysis::SpeciesLayers layers(column, {.species = 1, .lower_species = 0, .upper_species = 0, .slab = 0.5e-3});
    layers.sample(0.0, p);
    const auto& s = layers.samples().back();
    const double top = 1.5e-3 + 5 * 3e-3 + edge_beyond_centres(1.5e-3, 3e-3, 0.05);
    CHECK(s.top[0] == Approx(top).margin(0.5e-3));
    CHECK(s.bottom[0] == 0.0);
    CHECK(s.mixed_zone == 0.0);
}

TEST_CASE("species layers: bad parameters are refused with the value", "[species_layers]") {
    CHECK_THROWS_WITH(analysis::SpeciesLayers(column, {.species = 2, .lower_species = 2}),
                      Catch::Contains("lower species 2"));
    CHECK_THROWS_WITH(analysis::SpeciesLayers(column, {.slab = 0.0}), Catch::Contains("slab"));
}
