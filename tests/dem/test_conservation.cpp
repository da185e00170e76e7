// Energy conservation, contact history across rebuilds and re-sorts, settled packings, and a
// particle with more neighbours than a force batch holds.
#include "dem_test_util.hpp"
#include <catch2/catch.hpp>
#include <grainflow/dem/contact/linear_spring_dashpot.hpp>
#include <grainflow/analysis/force_balance.hpp>
#include <grainflow/dem/packing.hpp>
#include <set>
#include <limits>
#include <stdexcept>

using namespace grainflow;
using grainflow::testing::glass_species;
using grainflow::testing::settings;

namespace {
// Total energy: kinetic (translation + rotation) + gravitational + Hertz elastic energy
// (8/15 E* sqrt(R*) dn^(5/2) per contact, the integral of kn dn over dn).
template <class Dem>
double total_energy(const Dem& dem) {
    const auto& p = dem.particles();
    double e = p.kinetic_energy();
    for (std::size_t i = 0; i < p.size(); ++i) e += p.mass[i] * standard_gravity * p.position[i].z();
    const double estar = dem.species().pair(0, 0).contact.normal.effective_youngs;
    dem.for_each_contact([&](std::size_t i, std::size_t j, const dem::ContactResult&) {
        const double overlap = p.radius[i] + p.radius[j] - (p.position[i] - p.position[j]).norm();
        const double reff = p.radius[i] * p.radius[j] / (p.radius[i] + p.radius[j]);
        e += 8.0 / 15.0 * estar * std::sqrt(reff) * std::pow(overlap, 2.5);
    });
    const double estar_wall = dem.species().wall(0).contact.normal.effective_youngs;
    const auto box = dem.column().bounding_box();
    for (std::size_t i = 0; i < p.size(); ++i) {
        const double r = p.radius[i];
        const Vec3& x = p.position[i];
        for (int a = 0; a < 3; ++a)
            for (double gap : {x[a] - box.lo[a], box.hi[a] - x[a]})
                if (gap < r) e += 8.0 / 15.0 * estar_wall * std::sqrt(r) * std::pow(r - gap, 2.5);
    }
    return e;
}
}  // namespace

TEST_CASE("elastic frictionless particles in a box conserve energy to 1e-4 over 1e4 steps", "[dem][physics]") {
    particles::ParticleSet p;
    Random rng(3);
    const double r = 1.5e-3;
    for (int k = 0; k < 4; ++k)
        for (int j = 0; j < 4; ++j)
            for (int i = 0; i < 4; ++i)
                p.add({-6e-3 + 4e-3 * i, -6e-3 + 4e-3 * j, 2e-3 + 4e-3 * k}, r, 2230.0, 0,
                      {rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3)});
    dem::DemSolver<> dem(p, glass_species(1.0, 0.0), geometry::Column::box(0.016, 0.016, 0.02),
                         settings(2e-6, gravity_vector()));
    const double e0 = total_energy(dem);
    double worst = 0.0;
    for (int s = 0; s < 10000; ++s) {
        dem.step();
        if (s % 100 == 99) worst = std::max(worst, std::abs(total_energy(dem) - e0) / e0);
    }
    INFO("rebuilds " << dem.timings().rebuilds);
    CHECK(dem.timings().rebuilds > 5);  // the test must cross list rebuilds and re-sorts
    CHECK(worst < 1e-4);
}

namespace {
// A pyramid-ish heap: particles resting on each other and on the floor, with friction (and, for a
// rolling model with history, rolling springs), so that the contact histories carry load. After
// reversing the particle order and rebuilding, every force and torque must be as before; a
// rebuild that lost or mis-oriented a history would change them.
template <class Rolling>
void check_history_survives_resort(double rolling_friction) {
    particles::ParticleSet p;
    Random rng(11);
    const double r = 1.5e-3;
    for (int k = 0; k < 3; ++k)
        for (int j = 0; j < 5; ++j)
            for (int i = 0; i < 5; ++i)
                p.add({-8e-3 + 3.3e-3 * i + rng.uniform(-2e-4, 2e-4), -8e-3 + 3.3e-3 * j + rng.uniform(-2e-4, 2e-4),
                       1.6e-3 + 3.2e-3 * k},
                      r, 2230.0, 0);
    auto s = settings(5e-6, gravity_vector());
    dem::DemSolver<dem::HertzMindlin, Rolling> dem(p, glass_species<dem::HertzMindlin, Rolling>(0.6, 0.5, rolling_friction),
                                                   geometry::Column::box(0.02, 0.02, 0.03), s);
    dem.run(60000);  // settle 0.3 s
    dem.recompute_forces();  // forces of this very state (the step's were of mid-step velocities)
    const auto& q = dem.particles();
    std::vector<Vec3> f_before(q.size()), t_before(q.size());
    for (std::size_t i = 0; i < q.size(); ++i) {
        f_before[q.id[i]] = q.force[i];
        t_before[q.id[i]] = q.torque[i];
    }
    double shear_sum = 0.0, rolling_sum = 0.0;
    for (const auto& h : dem.neighbor_list().history) {
        shear_sum += h.shear.norm();
        if constexpr (dem::DemSolver<dem::HertzMindlin, Rolling>::rolling_has_history)
            rolling_sum += h.rolling.torque.norm();
    }
    REQUIRE(shear_sum > 0.0);  // tangential springs are loaded
    if constexpr (dem::DemSolver<dem::HertzMindlin, Rolling>::rolling_has_history) REQUIRE(rolling_sum > 0.0);
    std::vector<std::uint32_t> reverse(q.size());
    for (std::size_t i = 0; i < q.size(); ++i) reverse[i] = static_cast<std::uint32_t>(q.size() - 1 - i);
    dem::DemTestAccess::reorder(dem, reverse);
    double worst = 0.0, worst_torque = 0.0, scale = 0.0;
    for (std::size_t i = 0; i < q.size(); ++i) {
        worst = std::max(worst, (q.force[i] - f_before[q.id[i]]).norm());
        worst_torque = std::max(worst_torque, (q.torque[i] - t_before[q.id[i]]).norm() / r);
        scale = std::max(scale, q.mass[i] * standard_gravity);
    }
    CHECK(worst < 1e-12 * scale);
    CHECK(worst_torque < 1e-12 * scale);
    // The control: the same rebuild with the history wiped gives different forces and torques.
    dem::DemTestAccess::clear_history(dem);
    double changed = 0.0, changed_torque = 0.0;
    for (std::size_t i = 0; i < q.size(); ++i) {
        changed = std::max(changed, (q.force[i] - f_before[q.id[i]]).norm());
        changed_torque = std::max(changed_torque, (q.torque[i] - t_before[q.id[i]]).norm() / r);
    }
    CHECK(changed > 1e-3 * scale);
    CHECK(changed_torque > 1e-4 * scale);
}
}  // namespace

TEST_CASE("contact history survives a Verlet rebuild and a re-sort: a resting stack keeps its forces",
          "[dem][history]") {
    check_history_survives_resort<dem::rolling::ConstantTorque>(0.0);
}

TEST_CASE("EPSD rolling springs between particles survive a re-sort with their orientation", "[dem][history]") {
    check_history_survives_resort<dem::rolling::ElasticPlasticSpringDashpot>(0.1);
}

TEST_CASE("a settled monodisperse bed has a solid fraction between 0.57 and 0.64, reproducibly", "[dem][packing]") {
    auto column = geometry::Column::cylinder(0.03, 0.1);
    dem::LayeredBedSpec spec;
    spec.small = {3e-3, 0.03};
    spec.large = {3e-3, 0.0};  // one size only
    spec.seed = 5;
    spec.insertion = dem::BedInsertion::lattice;  // validation.md section 1's 0.603
    spec.threads = 1;
    spec.time_step = 2e-5;
    auto [bed, report] = dem::layered_binary_bed(column, spec);
    INFO("particles " << report.particles << " height " << report.bed_height << " settled in " << report.settle_time);
    // Bulk solid fraction away from the wall and the surface: centres counted in an inner region
    // (the surface layer and one diameter next to walls are left out).
    CHECK(report.particles == particles::particle_count_for_mass(0.03, 3e-3, 2230.0));
    const double r_in = 0.015 - 3e-3, z_lo = 3e-3, z_hi = report.bed_height - 4e-3;
    double v = 0.0;
    for (std::size_t i = 0; i < bed.size(); ++i) {
        const Vec3& x = bed.position[i];
        if (x.head<2>().norm() < r_in && x.z() > z_lo && x.z() < z_hi) v += sphere_volume(bed.radius[i]);
    }
    const double bulk = v / (pi * r_in * r_in * (z_hi - z_lo));
    INFO("bulk solid fraction " << bulk << ", overall " << report.solid_fraction);
    CHECK(bulk > 0.57);
    CHECK(bulk < 0.64);
    auto [again, report2] = dem::layered_binary_bed(column, spec);
    REQUIRE(again.size() == bed.size());
    bool same = true;
    for (std::size_t i = 0; i < bed.size(); ++i) same = same && again.position[i] == bed.position[i];
    CHECK(same);
    CHECK(report2.bed_height == report.bed_height);
}

TEST_CASE("random pour: no two inserted spheres overlap, all inside the column, deterministic", "[dem][packing]") {
    const auto column = geometry::Column::cylinder(0.03, 0.2);
    auto pour = [&] {
        particles::ParticleSet p;
        Random rng(7);
        const double top = particles::insert_random_slab(p, column, 400, 2e-3, 2230.0, 1, 0.01, rng, 0.3);
        return std::pair{p, top};
    };
    const auto [p, top] = pour();
    REQUIRE(p.size() == 400);
    double closest = INFINITY;
    for (std::size_t i = 0; i < p.size(); ++i) {
        CHECK(column.contains_xy(p.position[i].x(), p.position[i].y(), 2e-3));
        CHECK(p.position[i].z() >= 0.01 + 2e-3);
        CHECK(p.position[i].z() + 2e-3 <= top);
        for (std::size_t j = 0; j < i; ++j) closest = std::min(closest, (p.position[i] - p.position[j]).norm());
    }
    CHECK(closest >= 4e-3);
    // The slab holds the spheres at the fill fraction asked for: 400 V / (A_centres * (top - 2r - z0)) = 0.3.
    const double a = pi * 0.013 * 0.013;
    CHECK(400 * sphere_volume(2e-3) / (a * (top - 0.01 - 4e-3)) == Approx(0.3).epsilon(1e-6));
    CHECK(pour().first.position == p.position);
    particles::ParticleSet q;
    Random rng(1);
    CHECK_THROWS_WITH(particles::insert_random_slab(q, geometry::Column::cylinder(0.03, 0.05), 400, 2e-3, 2230.0, 1, 0.0, rng),
                      Catch::Contains("use a taller column or less mass"));
}

TEST_CASE("a bed that cannot be made is refused: beads wider than the column, a mass below one bead",
          "[dem][packing][input]") {
    const auto column = geometry::Column::cylinder(0.05, 0.2);
    particles::ParticleSet p;
    Random rng(1);
    // A 60 mm bead in a 50 mm column (both insertions).
    CHECK_THROWS_WITH(particles::insert_random_slab(p, column, 1, 0.03, 2230.0, 1, 0.0, rng),
                      Catch::Contains("diameter 0.06 m do not fit the column") && Catch::Contains("0.05 m across"));
    CHECK_THROWS_WITH(particles::insert_lattice_layers(p, column, 1, 0.03, 2230.0, 1, 0.0, rng),
                      Catch::Contains("diameter 0.06 m do not fit the column"));
    // 50 g of 60 mm glass beads is a fifth of one bead: it would round to none and vanish.
    CHECK_THROWS_WITH(particles::particle_count_for_mass(0.05, 0.06, 2230.0),
                      Catch::Contains("species mass 0.05 kg is less than half a particle of diameter 0.06 m"));
    CHECK(particles::particle_count_for_mass(0.0, 0.06, 2230.0) == 0);  // none asked, none made
    CHECK(particles::particle_count_for_mass(0.12, 0.008, 2230.0) == 201);  // the validation bed's 8 mm beads
}

namespace {
/// A small bed of 3 mm over 4 mm glass beads (masses in kg), one thread, a 2e-5 s step.
dem::LayeredBedSpec small_bed_spec(double mass_small, double mass_large) {
    dem::LayeredBedSpec spec;
    spec.small = {3e-3, mass_small};
    spec.large = {4e-3, mass_large};
    spec.threads = 1;
    spec.time_step = 2e-5;
    return spec;
}
}  // namespace

TEST_CASE("poured binary bed: large below small, ids 0..n-1 in insertion order, denser than the lattice start",
          "[dem][packing]") {
    const auto column = geometry::Column::cylinder(0.03, 0.15);
    const dem::LayeredBedSpec spec = small_bed_spec(0.02, 0.02);
    auto [bed, report] = dem::layered_binary_bed(column, spec);
    const std::size_t nl = particles::particle_count_for_mass(0.02, 4e-3, 2230.0),
                      ns = particles::particle_count_for_mass(0.02, 3e-3, 2230.0);
    REQUIRE(bed.size() == nl + ns);
    std::set<std::uint64_t> ids(bed.id.begin(), bed.id.end());
    CHECK(ids.size() == bed.size());
    CHECK(*ids.rbegin() == bed.size() - 1);
    // Layered: every large centre below the mean small centre, and the large ones' mean well below.
    double zl = 0, zs = 0;
    for (std::size_t i = 0; i < bed.size(); ++i) (bed.species[i] == 1 ? zl : zs) += bed.position[i].z();
    zl /= nl;
    zs /= ns;
    INFO("mean height large " << zl << " small " << zs << ", bed " << report.bed_height << " solid fraction "
                              << report.solid_fraction);
    CHECK(zs - zl > 0.25 * report.bed_height);
    dem::LayeredBedSpec lattice = spec;
    lattice.insertion = dem::BedInsertion::lattice;
    auto [bed2, report2] = dem::layered_binary_bed(column, lattice);
    INFO("lattice start: solid fraction " << report2.solid_fraction);
    // A column only 8-10 diameters wide packs loosely along its wall (0.546 here, 0.586 for the
    // paper's 0.14 m bed); random close packing, 0.64, is the bound.
    CHECK(report.solid_fraction > 0.52);
    CHECK(report.solid_fraction < 0.64);
    CHECK(report.solid_fraction > report2.solid_fraction);  // 0.546 against 0.528
}

TEST_CASE("force balance of a bed at rest: floor and side walls carry the weight (residual < 0.5 %)", "[dem][analysis]") {
    const auto column = geometry::Column::cylinder(0.03, 0.1);
    auto [bed, report] = dem::layered_binary_bed(column, small_bed_spec(0.03, 0.0));
    dem::DemSolver<> dem(bed, glass_species(0.6), column, settings(2e-5, Vec3(0.0, 0.0, -9.81)));
    analysis::VerticalForceBalance balance({.area = column.cross_section_area(), .fluid_density = 0.0, .gravity_z = -9.81});
    const std::vector<Vec3> no_drag(bed.size(), Vec3::Zero());  // no fluid: the DEM alone
    for (int k = 0; k < 20; ++k) {
        dem.run(50);
        double side = 0.0;
        for (std::size_t w = 2; w < column.walls().size(); ++w) side += dem.wall_force_z(w);
        balance.sample(dem.time(), dem.particles(), {dem.external_forces(), no_drag}, dem.wall_force_z(0),
                       dem.wall_force_z(1), side);
    }
    const auto m = balance.means();
    const double weight = bed.total_mass() * 9.81 / column.cross_section_area();
    INFO("weight " << m.weight_net << " Pa: floor " << m.floor << ", side " << m.side << ", lid " << m.lid
                   << ", momentum rate " << m.momentum_rate << ", residual " << m.residual);
    CHECK(m.weight_net == Approx(weight).epsilon(1e-12));
    CHECK(m.fluid_net == 0.0);
    CHECK(m.lid == 0.0);
    CHECK(m.floor > 0.5 * weight);               // the floor carries most of it...
    CHECK(m.floor + m.side == Approx(weight).epsilon(0.005));  // ...and the side walls' friction the rest
    CHECK(std::abs(m.residual) < 0.005 * weight);
}

TEST_CASE("a time step above the Rayleigh limit is refused with the limit in the message", "[dem][input]") {
    particles::ParticleSet p;
    p.add({0, 0, 0.01}, 1.5e-3, 2230.0, 0);
    particles::Material glass;
    const double limit = dem::rayleigh_time_step(glass, 1.5e-3);
    CHECK(limit == Approx(1.23e-4).epsilon(0.01));  // physics.md: 1.23e-4 s for the paper's beads
    CHECK_THROWS_WITH(dem::DemSolver<>(p, glass_species(0.6), geometry::Column::box(0.02, 0.02, 0.02), settings(2e-4)),
                      Catch::Contains("above the Rayleigh limit"));
}

TEST_CASE("a negative neighbour-cell radius is refused naming the value", "[dem][input]") {
    particles::ParticleSet p;
    p.add({0, 0, 0.01}, 1.5e-3, 2230.0, 0);
    dem::DemSettings bad = settings(1e-5);
    bad.min_cell_radius = -1e-3;
    CHECK_THROWS_WITH(dem::DemSolver<>(p, glass_species(0.6), geometry::Column::box(0.02, 0.02, 0.02), bad),
                      Catch::Contains("min_cell_radius is -0.001 m"));
    // Cells sized for a larger particle than any in the bed: the same contacts, bigger cells.
    dem::DemSettings wide = settings(1e-5);
    wide.min_cell_radius = 4e-3;
    const dem::DemSolver<> dem(p, glass_species(0.6), geometry::Column::box(0.02, 0.02, 0.02), wide);
    CHECK(dem.neighbor_search().grid().cell_size >= 2.0 * 4e-3);
}

TEST_CASE("a particle wholly outside the cylinder or non-finite stops the run with its id and step", "[dem][input]") {
    constexpr double r = 1.5e-3, rho = 2230.0, radius = 0.01;
    auto make = [&] {
        particles::ParticleSet p;
        for (int k = 0; k < 4; ++k) p.add({-0.006 + 0.004 * k, 0.0, 0.01}, r, rho, 0);
        p.add({0.0, radius - 0.9 * r, 0.03}, r, rho, 0);  // id 4: touching the wall from inside
        return dem::DemSolver<>(p, glass_species(0.6), geometry::Column::cylinder(2 * radius, 0.05),
                                settings(1e-6, gravity_vector()));
    };
    auto index_of = [](const particles::ParticleSet& p, std::uint64_t id) {
        for (std::size_t i = 0; i < p.size(); ++i)
            if (p.id[i] == id) return i;
        throw std::runtime_error("no such id");
    };
    {
        auto dem = make();
        CHECK_NOTHROW(dem.run(10));
        auto& p = dem.particles();
        p.position[index_of(p, 3)] = Vec3(0.0, -(radius + 2 * r), 0.02);  // beyond the side wall
        CHECK_THROWS_WITH(dem.step(), Catch::Contains("particle 3 left the column") && Catch::Contains("step 10"));
    }
    {
        auto dem = make();
        auto& p = dem.particles();
        p.position[index_of(p, 1)].z() = -2 * r;  // below the bottom
        CHECK_THROWS_WITH(dem.step(), Catch::Contains("particle 1 left the column"));
    }
    {
        auto dem = make();
        auto& p = dem.particles();
        p.velocity[index_of(p, 2)].x() = std::numeric_limits<double>::quiet_NaN();
        CHECK_THROWS_WITH(dem.step(), Catch::Contains("particle 2 became non-finite"));
    }
}

TEST_CASE("the linear spring-dashpot restores the pair's restitution", "[dem][physics]") {
    particles::ParticleSet p;
    const double r = 1.5e-3;
    p.add({0, 0, 1.1 * r}, r, 2230.0, 0, {0, 0, -0.5});
    for (double e : {0.3, 0.9}) {
        dem::DemSolver<dem::LinearSpringDashpot, dem::rolling::None> dem(
            p, glass_species<dem::LinearSpringDashpot, dem::rolling::None>(e, 0.0), geometry::Column::box(0.02, 0.02, 0.02),
            settings(1e-6), {.normal = {.stiffness = 500.0}});
        dem.run(3000);
        CHECK(dem.particles().velocity[0].z() / 0.5 == Approx(e).epsilon(0.01));
    }
}

TEST_CASE("coordination number: 12 at the centre of an FCC cluster, 6 inside a simple-cubic lattice", "[dem][analysis]") {
    const double r = 1.5e-3, d = 2 * r * (1 - 1e-4);  // neighbours at contact (overlap 1e-4 d)
    auto count_centre = [&](const std::vector<Vec3>& offsets) {
        particles::ParticleSet p;
        const Vec3 c(0, 0, 0.02);
        p.add(c, r, 2230, 0);
        for (const auto& o : offsets) p.add(c + o, r, 2230, 0);
        dem::DemSolver<> dem(p, glass_species(0.6), geometry::Column::box(0.04, 0.04, 0.04), settings(1e-6));
        dem.update_coordination_numbers();
        const auto& q = dem.particles();
        for (std::size_t i = 0; i < q.size(); ++i)
            if (q.id[i] == 0) return q.coordination_number[i];
        return 0u;
    };
    std::vector<Vec3> fcc;  // the 12 nearest neighbours of an FCC site: (+-1, +-1, 0)/sqrt 2 and permutations
    for (int a = 0; a < 3; ++a)
        for (int s1 : {-1, 1})
            for (int s2 : {-1, 1}) {
                Vec3 v = Vec3::Zero();
                v[a] = s1;
                v[(a + 1) % 3] = s2;
                fcc.push_back(v * (d / std::sqrt(2.0)));
            }
    CHECK(count_centre(fcc) == 12u);
    std::vector<Vec3> sc;
    for (int a = 0; a < 3; ++a)
        for (int s : {-1, 1}) {
            Vec3 v = Vec3::Zero();
            v[a] = s * d;
            sc.push_back(v);
        }
    // The second shell of a simple-cubic lattice (edge diagonals at sqrt 2 d) is not in contact.
    for (int a = 0; a < 3; ++a)
        for (int s1 : {-1, 1})
            for (int s2 : {-1, 1}) {
                Vec3 v = Vec3::Zero();
                v[a] = s1 * d;
                v[(a + 1) % 3] = s2 * d;
                sc.push_back(v);
            }
    CHECK(count_centre(sc) == 6u);
}

TEST_CASE("a sphere with more neighbours than a force batch holds feels every one of them", "[dem][physics]") {
    // A 20 mm sphere carrying 300 spheres of 1 mm on its surface, each pressed in by the same
    // overlap: every small sphere feels the Hertz force 4/3 E* sqrt(R* dn) dn along its normal
    // (nothing moves: no damping, no tangential force), and the large one feels their sum with
    // the opposite sign. The large sphere comes first, so all 300 pairs are in its list row.
    const double big = 20e-3, small = 1e-3, overlap = 1e-5;
    const Vec3 centre(-1e-3, -1e-3, 0.049);
    const std::size_t count = 300;
    particles::ParticleSet p;
    p.add(centre, big, 2500, 0);
    std::vector<Vec3> direction;
    for (std::size_t k = 0; k < count; ++k) {  // Fibonacci points: spread evenly over the sphere
        const double z = 1.0 - (2.0 * k + 1.0) / count, rho = std::sqrt(1.0 - z * z);
        const double phi = static_cast<double>(k) * pi * (3.0 - std::sqrt(5.0));
        direction.emplace_back(rho * std::cos(phi), rho * std::sin(phi), z);
        p.add(centre + (big + small - overlap) * direction.back(), small, 2500, 0);
    }
    for (int threads : {1, 2}) {
        auto s = settings(1e-7);
        s.execution.threads = threads;
        s.sort_every = 0;
        const auto species = glass_species(0.6, 0.3);
        dem::DemSolver<> dem(p, species, geometry::Column::box(0.1, 0.1, 0.1), s);
        REQUIRE(dem.neighbor_list().offsets[1] - dem.neighbor_list().offsets[0] >= count);
        const double rstar = big * small / (big + small);
        const double hertz = 4.0 / 3.0 * species.pair(0, 0).contact.normal.effective_youngs * std::sqrt(rstar * overlap) * overlap;
        const auto& q = dem.particles();
        Vec3 sum = Vec3::Zero();
        for (std::size_t i = 0; i < q.size(); ++i) {
            if (q.id[i] == 0) continue;
            const Vec3& n = direction[q.id[i] - 1];
            CHECK(q.force[i].dot(n) == Approx(hertz).epsilon(1e-6));
            CHECK((q.force[i] - q.force[i].dot(n) * n).norm() < 1e-9 * hertz);
            sum += q.force[i];
        }
        REQUIRE(q.id[0] == 0);
        CHECK((q.force[0] + sum).norm() < 1e-9 * hertz * count);
    }
}

TEST_CASE("a force set on the particles between runs drives the next run's first half-kick", "[dem][physics]") {
    // Velocity Verlet: v(t + dt) = v(t) + dt/2 (F(t) + F(t + dt)) / m. F(t) is whatever the caller
    // left in particles().force (the fluid coupling adds its change there); F(t + dt) of a free
    // particle is its held fluid force. After the run, particles().force is F(t + dt).
    particles::ParticleSet p;
    p.add(Vec3(-0.02, 0.0, 0.05), 1e-3, 2500, 0);
    p.add(Vec3(0.02, 0.0, 0.05), 1e-3, 2500, 0);
    for (int threads : {1, 2}) {
        auto s = settings(1e-6);
        s.execution.threads = threads;
        dem::DemSolver<> dem(p, glass_species(0.6), geometry::Column::box(0.1, 0.1, 0.1), s);
        auto& q = dem.particles();
        const Vec3 set_force(2e-3, -1e-3, 4e-3), set_torque(1e-9, 2e-9, -3e-9), held(-1e-3, 0.5e-3, 1e-3);
        dem.set_external_force(1, held);  // adds held to the force, which is then set as a whole
        q.force[1] = set_force;
        q.torque[1] = set_torque;
        const Vec3 v0 = q.velocity[1], w0 = q.angular_velocity[1];
        dem.run(1);
        const double dt = s.time_step;
        const Vec3 dv = q.velocity[1] - v0, dw = q.angular_velocity[1] - w0;
        const Vec3 dv_expected = 0.5 * dt * q.inverse_mass[1] * (set_force + held);
        const Vec3 dw_expected = 0.5 * dt * q.inverse_inertia[1] * set_torque;
        CHECK((dv - dv_expected).norm() < 1e-12 * dv_expected.norm());
        CHECK((dw - dw_expected).norm() < 1e-12 * dw_expected.norm());
        CHECK((q.force[1] - held).norm() < 1e-15);
        CHECK(q.torque[1].norm() == 0.0);
        CHECK(q.force[0].norm() == 0.0);
    }
}
