// Restart state of the analysers: an analyser that took half its samples, checkpointed and
// restored into a fresh one built from the same Params, gives after the second half the same
// results (bit for bit) and the same CSV (byte for byte) as the one that went straight on.
#include <catch2/catch.hpp>
#include <grainflow/analysis/bed_height.hpp>
#include <grainflow/analysis/coordination.hpp>
#include <grainflow/analysis/fluid_fluctuation.hpp>
#include <grainflow/analysis/force_pdf.hpp>
#include <grainflow/analysis/histogram.hpp>
#include <grainflow/analysis/lacey.hpp>
#include <grainflow/analysis/mid_plane.hpp>
#include <grainflow/analysis/msd.hpp>
#include <grainflow/analysis/pressure_drop.hpp>
#include <grainflow/analysis/profiles.hpp>
#include <grainflow/analysis/time_average.hpp>
#include <grainflow/analysis/umf_tangent.hpp>
#include <grainflow/core/random.hpp>
#include <grainflow/fluid/fields.hpp>
#include <grainflow/io/checkpoint.hpp>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <string>

using namespace grainflow;

namespace {

std::filesystem::path scratch(const std::string& name) {
    auto d = std::filesystem::path(GRAINFLOW_BINARY_DIR) / "test_analysis_scratch" / name;
    std::filesystem::remove_all(d);
    std::filesystem::create_directories(d);
    return d;
}

std::string slurp(const std::filesystem::path& p) {
    std::ifstream in(p);
    return {std::istreambuf_iterator<char>(in), {}};
}

template <class A>
void save(A& a, const std::filesystem::path& path) {
    io::write_checkpoint(path, [&](io::StateWriter& w) { a.visit_state(w); });
}
template <class A>
void load(A& a, const std::filesystem::path& path) {
    io::read_checkpoint(path, [&](io::StateReader& r) { a.visit_state(r); });
    if constexpr (requires { a.after_restore(); }) a.after_restore();
}

/// Equal to the bit (NaN equals NaN).
bool same(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
bool same(const Vec3& a, const Vec3& b) { return same(a.x(), b.x()) && same(a.y(), b.y()) && same(a.z(), b.z()); }
template <class T>
bool same(const std::vector<T>& a, const std::vector<T>& b) {
    if (a.size() != b.size()) return false;
    for (std::size_t i = 0; i < a.size(); ++i)
        if (!same(a[i], b[i])) return false;
    return true;
}

/// Both CSVs written and compared byte for byte (`with_rows`: more than the header).
template <class A>
void require_same_csv(const A& went_on, const A& restored, const std::filesystem::path& dir, bool with_rows) {
    went_on.write_csv(dir / "went_on.csv");
    restored.write_csv(dir / "restored.csv");
    const auto a = slurp(dir / "went_on.csv"), b = slurp(dir / "restored.csv");
    if (with_rows) REQUIRE(std::count(a.begin(), a.end(), '\n') > 1);
    REQUIRE(a == b);
}

/// The restart protocol: `feed(analyser, k)` gives sample k. One analyser from `make()` takes
/// k = 0 .. n-1 and is checkpointed, and a fresh one from `make_fresh()` is restored from the file;
/// both are compared, take k = n .. 2n-1 and are compared again (`compare(went_on, restored)` and
/// the CSVs).
template <class Make, class MakeFresh, class Feed, class Compare>
void round_trip(const std::string& name, Make make, MakeFresh make_fresh, Feed feed, int n, Compare compare) {
    const auto dir = scratch(name);
    auto went_on = make();
    for (int k = 0; k < n; ++k) feed(went_on, k);
    save(went_on, dir / "checkpoint.h5");
    auto restored = make_fresh();
    load(restored, dir / "checkpoint.h5");
    {
        INFO("right after the restart");
        compare(went_on, restored);
        require_same_csv(went_on, restored, dir, false);  // a PDF without its range has only the header
    }
    for (int k = n; k < 2 * n; ++k) {
        feed(went_on, k);
        feed(restored, k);
    }
    INFO("after the second half");
    compare(went_on, restored);
    require_same_csv(went_on, restored, dir, true);
}
/// The same, the fresh analyser built as the first one (a restarted program rebuilds it from the
/// same options).
template <class Make, class Feed, class Compare>
void round_trip(const std::string& name, Make make, Feed feed, int n, Compare compare) {
    round_trip(name, make, make, feed, n, compare);
}

/// The bed of sample k: `count` particles at random places in the box [-0.02, 0.02]^2 x
/// [0, 0.08] m, with random velocities, forces and contact counts, species cycling through
/// 0 .. species-1 (radius 1.5 mm + 0.5 mm per species). Particle 7 is lost at odd samples, and
/// the arrays are shuffled (the solver re-sorts them). With the fluid's forces on the particles
/// (the DEM's and the coupling's arrays in a run), shuffled alike.
struct Bed {
    particles::ParticleSet p;
    std::vector<Vec3> fluid_force, drag_force;
    analysis::FluidForces forces() const { return {fluid_force, drag_force}; }
};
Bed bed_with_forces(int k, std::uint32_t species, bool drag = true, int count = 240) {
    Random rng(1000 + static_cast<std::uint64_t>(k));
    const Vec3 g(0.0, 0.0, -9.81);
    Bed b;
    particles::ParticleSet& p = b.p;
    std::vector<std::uint64_t> ids;
    for (int i = 0; i < count; ++i) {
        if (i == 7 && k % 2) continue;
        const auto s = static_cast<std::uint32_t>(i) % species;
        const Vec3 x(rng.uniform(-0.02, 0.02), rng.uniform(-0.02, 0.02), rng.uniform(0.0, 0.08));
        const Vec3 v(rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1), rng.uniform(-0.2, 0.3));
        const auto j = p.add(x, 1.5e-3 + 0.5e-3 * s, 2500.0, s, v);
        b.drag_force.push_back(drag ? Vec3(0.0, 0.0, 1e-4 * (1.0 + s) * rng.uniform(0.5, 1.5)) : Vec3::Zero());
        b.fluid_force.push_back(b.drag_force[j] + Vec3(0.0, 0.0, 1e-5));
        p.force[j] = p.mass[j] * g + b.fluid_force[j] + Vec3(1e-4 * rng.uniform(), 0.0, 2e-4 * rng.uniform());
        p.coordination_number[j] = static_cast<std::uint32_t>(rng.next() % (4 + 2 * s));
        ids.push_back(static_cast<std::uint64_t>(i));
    }
    p.id = ids;
    std::vector<std::uint32_t> order(p.size());
    std::iota(order.begin(), order.end(), 0u);
    for (std::size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[rng.next() % i]);
    p.permute(order);
    particles::permute_rows(b.fluid_force, order);
    particles::permute_rows(b.drag_force, order);
    return b;
}
particles::ParticleSet bed(int k, std::uint32_t species, bool drag = true, int count = 240) {
    return bed_with_forces(k, species, drag, count).p;
}

/// A stand-in fluid solver with prescribed fields (as in tests/analysis_fluid): the void fraction
/// and the cell-centred velocity of sample k are random.
struct FakeFluid {
    fluid::Grid g;
    fluid::FluidFields f;
    std::vector<Vec3> u;
    explicit FakeFluid(fluid::Grid grid) : g(std::move(grid)), f(g), u(static_cast<std::size_t>(g.size())) {}
    void set(int k) {
        Random rng(2000 + static_cast<std::uint64_t>(k));
        for (auto& a : f.void_fraction) a = rng.uniform(0.4, 1.0);
        for (auto& v : u) v = Vec3(rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05), rng.uniform(0.0, 0.2));
    }
    const fluid::Grid& grid() const { return g; }
    const fluid::FluidFields& fields() const { return f; }
    Vec3 cell_velocity(int i, int j, int k) const { return u[static_cast<std::size_t>(g.index(i, j, k))]; }
    void cell_velocities(std::vector<Vec3>& out) const { out = u; }
};

const auto column = geometry::Column::box(0.04, 0.04, 0.08);

}  // namespace

TEST_CASE("analysis restart: bed height series") {
    std::vector<double> z(20);
    for (int k = 0; k < 20; ++k) z[k] = (k + 0.5) * 0.004;
    auto feed = [&](analysis::BedHeight& a, int k) {
        // A dense bed whose surface moves with k (0.03 .. 0.07 m), falling to 0 over 8 mm.
        Random rng(3000 + static_cast<std::uint64_t>(k));
        const double top = rng.uniform(0.03, 0.07);
        std::vector<double> alpha(z.size());
        for (std::size_t i = 0; i < z.size(); ++i) alpha[i] = std::clamp(0.6 * (top - z[i]) / 0.008, 0.0, 0.6);
        a.sample(0.1 * k, z, alpha);
    };
    round_trip(
        "bed_height", [] { return analysis::BedHeight({.threshold = 0.1}); }, feed, 6,
        [](const analysis::BedHeight& a, const analysis::BedHeight& b) {
            CHECK(same(a.times(), b.times()));
            CHECK(same(a.heights(), b.heights()));
            const auto [ma, sa] = a.mean_std(0.2, 1.0);
            const auto [mb, sb] = b.mean_std(0.2, 1.0);
            CHECK(same(ma, mb));
            CHECK(same(sa, sb));
        });
}

TEST_CASE("analysis restart: coordination-number distribution, with a species only before the checkpoint") {
    // Three species in the first half, two in the second: the species count is kept, not recounted.
    auto feed = [](analysis::CoordinationNumber& a, int k) { a.sample(0.1 * k, bed(k, k < 4 ? 3 : 2)); };
    round_trip(
        "coordination", [] { return analysis::CoordinationNumber(); }, feed, 4,
        [](const analysis::CoordinationNumber& a, const analysis::CoordinationNumber& b) {
            CHECK(a.species_count() == b.species_count());
            REQUIRE(a.samples().size() == b.samples().size());
            for (std::size_t k = 0; k < a.samples().size(); ++k) {
                CHECK(same(a.samples()[k].time, b.samples()[k].time));
                CHECK(a.samples()[k].counts == b.samples()[k].counts);
                CHECK(same(a.mean(k), b.mean(k)));
                CHECK(same(a.pdf(k, 1), b.pdf(k, 1)));
            }
        });
}

TEST_CASE("analysis restart: fluid velocity fluctuation on the mid-plane, between sampled instants") {
    FakeFluid fluid(fluid::Grid(geometry::Column::box(0.03, 0.03, 0.04), {3, 3, 4}));
    const analysis::FluidVelocityFluctuation::Params params{.t_start = 0.05, .t_end = 0.6, .interval = 0.1};
    // Calls every 0.03 s, instants every 0.1 s: the last call before the checkpoint (t = 0.36 s)
    // took an instant, and the next is not due at the first call after it.
    auto feed = [&](analysis::FluidVelocityFluctuation& a, int k) {
        fluid.set(k);
        a.sample(0.03 * k, fluid);
    };
    round_trip(
        "fluid_fluctuation", [&] { return analysis::FluidVelocityFluctuation(fluid.grid(), params); }, feed, 13,
        [](const analysis::FluidVelocityFluctuation& a, const analysis::FluidVelocityFluctuation& b) {
            CHECK(same(a.times(), b.times()));
            CHECK(same(a.value(), b.value()));
            for (std::size_t c = 0; c < a.cells(); ++c) {
                CHECK(same(a.cell_mean(c), b.cell_mean(c)));
                CHECK(same(a.cell_rms(c), b.cell_rms(c)));
            }
            for (double t : {0.39, 0.42, 0.45}) CHECK(a.due(t) == b.due(t));
        });
}

TEST_CASE("analysis restart: time-averaged fields, between sampled instants") {
    FakeFluid fluid(fluid::Grid(geometry::Column::box(0.03, 0.03, 0.04), {3, 3, 4}));
    std::vector<Vec3> solids(static_cast<std::size_t>(fluid.g.size()));
    const analysis::TimeAveragedFields::Params params{.t_start = 0.05, .t_end = 0.6, .interval = 0.1};
    auto feed = [&](analysis::TimeAveragedFields& a, int k) {
        fluid.set(k);
        Random rng(5000 + static_cast<std::uint64_t>(k));
        for (auto& v : solids) v = Vec3(rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1), rng.uniform(-0.2, 0.2));
        a.sample(0.03 * k, fluid, solids);
    };
    round_trip(
        "time_average", [&] { return analysis::TimeAveragedFields(fluid.grid(), params); }, feed, 13,
        [](const analysis::TimeAveragedFields& a, const analysis::TimeAveragedFields& b) {
            CHECK(same(a.times(), b.times()));
            const auto ma = a.arrays(), mb = b.arrays();
            CHECK(same(ma.void_fraction, mb.void_fraction));
            CHECK(same(ma.fluid_velocity, mb.fluid_velocity));
            CHECK(same(ma.fluid_rms, mb.fluid_rms));
            CHECK(same(ma.solids_velocity, mb.solids_velocity));
            CHECK(same(ma.solids_rms, mb.solids_rms));
            for (double t : {0.39, 0.42, 0.45}) CHECK(a.due(t) == b.due(t));
        });
}

namespace {
template <class Pdf>
void compare_pdfs(const Pdf& a, const Pdf& b) {
    CHECK(a.samples() == b.samples());
    CHECK(a.species_count() == b.species_count());
    CHECK(same(a.f_max(), b.f_max()));
    CHECK(same(a.mean(), b.mean()));
    CHECK(same(a.overflow_share(), b.overflow_share()));
    if (a.f_max() > 0.0) {
        std::vector<std::uint32_t> rows(a.species_count());
        std::iota(rows.begin(), rows.end(), 0u);
        rows.push_back(Pdf::all);
        for (std::uint32_t s : rows) {
            const auto &ha = a.histogram(s), &hb = b.histogram(s);
            CHECK(ha.total() == hb.total());
            CHECK(same(ha.bin_width(), hb.bin_width()));
            CHECK(same(ha.pdf(), hb.pdf()));
        }
    }
}
}  // namespace

TEST_CASE("analysis restart: contact-force PDF with its range from the first sample, a species added later") {
    // Two species before the checkpoint, three after: the histograms grow after the restart.
    auto feed = [](analysis::ContactForcePdf& a, int k) {
        const Bed b = bed_with_forces(k, k < 4 ? 2 : 3);
        a.sample(0.05 * k, b.p, b.forces());
    };
    round_trip(
        "contact_force_pdf",
        [] { return analysis::ContactForcePdf({.bins = 20, .range_margin = 1.2, .t_start = 0.05}); }, feed, 4,
        compare_pdfs<analysis::ContactForcePdf>);
}

TEST_CASE("analysis restart: drag-force PDF checkpointed before any non-zero drag set its range") {
    // No drag in the first half: only zeros are held at the checkpoint, and no range.
    auto feed = [](analysis::DragForcePdf& a, int k) {
        const Bed b = bed_with_forces(k, 2, k >= 3);
        a.sample(0.05 * k, b.p, b.forces());
    };
    round_trip(
        "drag_force_pdf", [] { return analysis::DragForcePdf({.bins = 16}); }, feed, 3,
        compare_pdfs<analysis::DragForcePdf>);
}

TEST_CASE("analysis restart: histogram with its range from the data, restored into a default one") {
    auto feed = [](analysis::Histogram& h, int k) {
        Random rng(4000 + static_cast<std::uint64_t>(k));
        for (int i = 0; i < 50; ++i) h.add(rng.uniform(-0.2, 1.2));
        h.add(std::nan(""));
    };
    round_trip(
        "histogram",
        [] {
            const double range[] = {-0.1, 1.0};
            return analysis::Histogram::from_data(range, 12);
        },
        [] { return analysis::Histogram(); }, feed, 3,
        [](const analysis::Histogram& a, const analysis::Histogram& b) {
            CHECK(same(a.lo(), b.lo()));
            CHECK(same(a.hi(), b.hi()));
            CHECK(same(a.bin_width(), b.bin_width()));
            CHECK(a.total() == b.total());
            CHECK(a.underflow() == b.underflow());
            CHECK(a.overflow() == b.overflow());
            CHECK(a.rejected() == b.rejected());
            CHECK(same(a.pdf(), b.pdf()));
            CHECK(same(a.mean(), b.mean()));
        });
}

TEST_CASE("analysis restart: Lacey index with the reference species chosen at the first evaluation") {
    auto feed = [](analysis::LaceyMixingIndex& a, int k) { a.sample(0.1 * k, bed(k, 2)); };
    round_trip(
        "lacey", [] { return analysis::LaceyMixingIndex(column, {.cell = 0.02}); }, feed, 3,
        [](const analysis::LaceyMixingIndex& a, const analysis::LaceyMixingIndex& b) {
            CHECK(a.reference_species() == b.reference_species());
            REQUIRE(a.results().size() == b.results().size());
            for (std::size_t k = 0; k < a.results().size(); ++k) {
                const auto &ra = a.results()[k], &rb = b.results()[k];
                CHECK(same(ra.time, rb.time));
                CHECK(same(ra.index, rb.index));
                CHECK(same(ra.variance, rb.variance));
                CHECK(ra.valid_cells == rb.valid_cells);
            }
            CHECK(same(a.mean_index(), b.mean_index()));
        });
}

TEST_CASE("analysis restart: mid-plane snapshots, the next requested time kept") {
    FakeFluid fluid(fluid::Grid(column, {4, 3, 8}));
    // Calls every 0.05 s; 0.2 twice gives one snapshot; none is due at the first call after the
    // checkpoint (0.5 s).
    const analysis::MidPlane::Params params{.times = {0.9, 0.1, 0.2, 0.2, 0.45, 0.62}};
    auto feed = [&](analysis::MidPlane& a, int k) {
        fluid.set(k);
        a.sample(0.05 * k, fluid, bed(k, 2));
    };
    round_trip(
        "mid_plane", [&] { return analysis::MidPlane(fluid.grid(), params); }, feed, 10,
        [](const analysis::MidPlane& a, const analysis::MidPlane& b) {
            CHECK(a.snapshots() == b.snapshots());
            REQUIRE(a.rows().size() == b.rows().size());
            for (std::size_t k = 0; k < a.rows().size(); ++k) {
                const auto &ra = a.rows()[k], &rb = b.rows()[k];
                CHECK(same(ra.time, rb.time));
                CHECK(same(ra.solids_fraction, rb.solids_fraction));
                CHECK(same(ra.fluid_velocity, rb.fluid_velocity));
                CHECK(same(ra.particle_velocity, rb.particle_velocity));
                CHECK(ra.particles == rb.particles);
            }
            for (double t : {0.5, 0.6, 0.65}) CHECK(a.due(t) == b.due(t));
        });
}

TEST_CASE("analysis restart: mean square displacement from the reference of the first sample") {
    auto feed = [](analysis::MeanSquareDisplacement& a, int k) { a.sample(0.05 + 0.1 * k, bed(k, 2)); };
    round_trip(
        "msd", [] { return analysis::MeanSquareDisplacement(); }, feed, 3,
        [](const analysis::MeanSquareDisplacement& a, const analysis::MeanSquareDisplacement& b) {
            CHECK(a.has_reference() == b.has_reference());
            CHECK(same(a.reference_time(), b.reference_time()));
            CHECK(a.species_count() == b.species_count());
            REQUIRE(a.samples().size() == b.samples().size());
            for (std::size_t k = 0; k < a.samples().size(); ++k) {
                CHECK(same(a.samples()[k].time, b.samples()[k].time));
                CHECK(same(a.samples()[k].msd, b.samples()[k].msd));
                CHECK(a.samples()[k].count == b.samples()[k].count);
            }
            CHECK(same(a.final_msd(1), b.final_msd(1)));
        });
}

TEST_CASE("analysis restart: trajectories of chosen ids, one lost at times, one never present") {
    auto feed = [](analysis::Trajectories& a, int k) { a.sample(0.1 * k, bed(k, 2)); };
    round_trip(
        "trajectories", [] { return analysis::Trajectories({3, 7, 42, 100000}); }, feed, 3,
        [](const analysis::Trajectories& a, const analysis::Trajectories& b) {
            CHECK(same(a.times(), b.times()));
            for (std::size_t k = 0; k < a.ids().size(); ++k) CHECK(same(a.path(k), b.path(k)));
        });
}

TEST_CASE("analysis restart: pressure drop series and its window statistics") {
    auto feed = [](analysis::PressureDrop& a, int k) {
        Random rng(5000 + static_cast<std::uint64_t>(k));
        a.sample(0.1 * k, rng.uniform(600.0, 700.0), rng.uniform(0.05, 0.06));
    };
    round_trip(
        "pressure_drop", [] { return analysis::PressureDrop({.t_start = 0.25, .t_end = 0.85}); }, feed, 5,
        [](const analysis::PressureDrop& a, const analysis::PressureDrop& b) {
            CHECK(same(a.times(), b.times()));
            CHECK(same(a.values(), b.values()));
            CHECK(a.count() == b.count());
            CHECK(same(a.mean(), b.mean()));
            CHECK(same(a.std_dev(), b.std_dev()));
            CHECK(same(a.relative_fluctuation(), b.relative_fluctuation()));
        });
}

TEST_CASE("analysis restart: radial and axial velocity profiles") {
    auto radial = [](analysis::RadialProfile& a, int k) { a.sample(0.1 * k, bed(k, 2)); };
    round_trip(
        "radial_profile",
        [] {
            return analysis::RadialProfile({.r_max = 0.02, .bins = 8, .t_start = 0.1, .t_end = 0.75, .z_min = 0.01});
        },
        radial, 4, [](const analysis::RadialProfile& a, const analysis::RadialProfile& b) {
            CHECK(a.samples() == b.samples());
            for (std::size_t k = 0; k < a.bins(); ++k) {
                CHECK(a.count(k) == b.count(k));
                CHECK(same(a.mean_axial_velocity(k), b.mean_axial_velocity(k)));
            }
        });
    auto axial = [](analysis::AxialProfile& a, int k) { a.sample(0.1 * k, bed(k, 2)); };
    round_trip(
        "axial_profile",
        [] { return analysis::AxialProfile({.z_min = 0.0, .z_max = 0.08, .bins = 10, .t_start = 0.1, .species = 1u}); },
        axial, 4, [](const analysis::AxialProfile& a, const analysis::AxialProfile& b) {
            CHECK(a.samples() == b.samples());
            for (std::size_t k = 0; k < a.bins(); ++k) {
                CHECK(a.count(k) == b.count(k));
                CHECK(same(a.mean_axial_velocity(k), b.mean_axial_velocity(k)));
                CHECK(same(a.rms_fluctuation(k), b.rms_fluctuation(k)));
            }
        });
}

TEST_CASE("analysis restart: tangent-intersection Umf of a sweep's points") {
    // A sweep steps Us up by 5 mm/s: dP rises, then levels off at 700 Pa past 0.04 m/s.
    auto feed = [](analysis::TangentIntersectionUmf& a, int k) {
        Random rng(6000 + static_cast<std::uint64_t>(k));
        const double us = 0.005 * (k + 1);
        a.add(us, std::min(700.0 * us / 0.04, 700.0) * rng.uniform(0.99, 1.01));
    };
    round_trip(
        "umf_tangent", [] { return analysis::TangentIntersectionUmf(); }, feed, 6,
        [](const analysis::TangentIntersectionUmf& a, const analysis::TangentIntersectionUmf& b) {
            CHECK(a.points() == b.points());
            const auto ra = a.compute(), rb = b.compute();
            CHECK(same(ra.umf, rb.umf));
            CHECK(same(ra.pressure_drop, rb.pressure_drop));
            CHECK(ra.fixed_bed_points == rb.fixed_bed_points);
            CHECK(ra.consistent == rb.consistent);
        });
}

TEST_CASE("analysis restart: a checkpoint of other options is refused, naming the analyser") {
    const auto dir = scratch("mismatch");
    {
        analysis::RadialProfile a({.bins = 8});
        a.sample(0.5, bed(0, 2));
        save(a, dir / "radial.h5");
        analysis::RadialProfile b({.bins = 9});
        CHECK_THROWS_WITH(load(b, dir / "radial.h5"), Catch::Contains("radial profile") && Catch::Contains("8 bins"));
    }
    {
        analysis::ContactForcePdf a({.bins = 10, .f_max = 1e-3});
        const Bed b0 = bed_with_forces(0, 2);
        a.sample(0.5, b0.p, b0.forces());
        save(a, dir / "contact.h5");
        analysis::ContactForcePdf b({.bins = 10, .f_max = 2e-3});
        CHECK_THROWS_WITH(load(b, dir / "contact.h5"),
                          Catch::Contains("contact_force_pdf") && Catch::Contains("f_max"));
        analysis::ContactForcePdf c({.bins = 12, .f_max = 1e-3});
        CHECK_THROWS_WITH(load(c, dir / "contact.h5"),
                          Catch::Contains("contact_force_pdf") && Catch::Contains("12 bins"));
    }
    {
        analysis::Trajectories a({1, 2, 3});
        a.sample(0.5, bed(0, 2));
        save(a, dir / "trajectories.h5");
        analysis::Trajectories b({1, 2});
        CHECK_THROWS_WITH(load(b, dir / "trajectories.h5"),
                          Catch::Contains("trajectories") && Catch::Contains("2 ids"));
    }
    {
        const fluid::Grid grid(column, {4, 3, 8});
        FakeFluid fluid(grid);
        fluid.set(0);
        analysis::FluidVelocityFluctuation a(grid, {});
        a.sample(0.0, fluid);
        save(a, dir / "fluctuation.h5");
        analysis::FluidVelocityFluctuation b(fluid::Grid(column, {4, 3, 6}), {});
        CHECK_THROWS_WITH(load(b, dir / "fluctuation.h5"), Catch::Contains("fluid velocity fluctuation"));
        analysis::MidPlane m(grid, {.times = {0.0}});
        m.sample(0.0, fluid, bed(0, 2));
        save(m, dir / "mid_plane.h5");
        analysis::MidPlane n(grid, {.times = {0.0}, .plane = {.normal = 0}});
        CHECK_THROWS_WITH(load(n, dir / "mid_plane.h5"), Catch::Contains("mid-plane"));
    }
    {
        analysis::LaceyMixingIndex a(column, {.cell = 0.02});
        a.sample(0.0, bed(0, 2));
        save(a, dir / "lacey.h5");
        analysis::LaceyMixingIndex b(column, {.cell = 0.02, .reference_species = 0u});
        CHECK_THROWS_WITH(load(b, dir / "lacey.h5"), Catch::Contains("Lacey index") && Catch::Contains("gives 0"));
    }
    {
        // An analyser's state under another name is missing, and the reader says which entry.
        analysis::BedHeight a;
        save(a, dir / "bed_height.h5");
        analysis::PressureDrop b;
        CHECK_THROWS_WITH(load(b, dir / "bed_height.h5"), Catch::Contains("'pressure_drop'"));
    }
}

TEST_CASE("analysis CSV: a file is replaced whole or not at all") {
    const auto dir = scratch("csv_whole");
    const auto path = dir / "series.csv";
    {
        analysis::detail::CsvFile f(path, "t_s,value");
        f << 0.5 << ',' << 1.25 << '\n';
        f.close();
    }
    REQUIRE(slurp(path) == "t_s,value\n0.5,1.25\n");
    {
        analysis::detail::CsvFile f(path, "t_s,value");
        f << 1.0 << ',';  // a write_csv that throws here never reaches close()
        // A reader during the write sees the previous file, not the half-written one.
        CHECK(slurp(path) == "t_s,value\n0.5,1.25\n");
    }
    CHECK(slurp(path) == "t_s,value\n0.5,1.25\n");
    // The temporary went with the writer: the directory holds the one file.
    CHECK(std::distance(std::filesystem::directory_iterator(dir), std::filesystem::directory_iterator()) == 1);
}
