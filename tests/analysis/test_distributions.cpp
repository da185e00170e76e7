#include <catch2/catch.hpp>
#include <grainflow/analysis/bed_height.hpp>
#include <grainflow/analysis/coordination.hpp>
#include <grainflow/analysis/histogram.hpp>
#include <grainflow/analysis/lacey.hpp>
#include <grainflow/analysis/msd.hpp>
#include <grainflow/analysis/profiles.hpp>
#include <grainflow/analysis/umf_tangent.hpp>
#include <grainflow/core/random.hpp>
#include <cmath>
#include <fstream>
#include <string>

using namespace grainflow;

static_assert(analysis::ParticleAnalyser<analysis::LaceyMixingIndex>);
static_assert(analysis::ParticleAnalyser<analysis::MeanSquareDisplacement>);
static_assert(analysis::ParticleAnalyser<analysis::Trajectories>);
static_assert(analysis::ParticleAnalyser<analysis::CoordinationNumber>);
static_assert(analysis::ParticleAnalyser<analysis::RadialProfile>);
static_assert(analysis::ParticleAnalyser<analysis::AxialProfile>);
static_assert(analysis::Analyser<analysis::BedHeight>);
static_assert(analysis::Analyser<analysis::TangentIntersectionUmf>);
static_assert(!analysis::ParticleAnalyser<analysis::BedHeight>);  // it needs a profile, not particles
static_assert(!analysis::ParticleAnalyser<int>);
static_assert(!analysis::Analyser<analysis::Histogram>);  // a utility: no name

TEST_CASE("histogram PDF integrates to 1 and approximates the sampled density") {
    Random rng(3);
    std::vector<double> x(200000);
    for (auto& v : x) v = -std::log(1.0 - rng.uniform());  // exponential, mean 1
    const auto h = analysis::Histogram::from_data(x, 60, true);
    double integral = 0.0;
    for (std::size_t k = 0; k < h.bins(); ++k) integral += h.pdf(k) * h.bin_width();
    CHECK(integral == Approx(1.0).epsilon(1e-12));
    CHECK(h.total() == x.size());
    CHECK(h.overflow() + h.underflow() == 0);
    // pdf(x) ~ exp(-x) near the origin (bins of width ~0.2; compare with the bin average).
    for (std::size_t k = 0; k < 5; ++k) {
        const double a = h.bin_lo(k), b = a + h.bin_width();
        const double exact = (std::exp(-a) - std::exp(-b)) / h.bin_width();
        CHECK(h.pdf(k) == Approx(exact).epsilon(0.03));
    }
    CHECK(h.mean() == Approx(1.0).epsilon(0.02));
}

TEST_CASE("histogram bins: edges, out-of-range values and non-finite values as documented") {
    analysis::Histogram h(0.0, 1.0, 4);
    for (double v : {0.0, 0.25, 0.2499, 0.999, 1.0, -0.1, 1.5, std::nan("")}) h.add(v);
    CHECK(h.count(0) == 2);  // 0, 0.2499
    CHECK(h.count(1) == 1);  // 0.25
    CHECK(h.count(3) == 2);  // 0.999 and hi itself
    CHECK(h.underflow() == 1);
    CHECK(h.overflow() == 1);
    CHECK(h.rejected() == 1);
    CHECK(h.total() == 7);
    double integral = 0.0;
    for (std::size_t k = 0; k < h.bins(); ++k) integral += h.pdf(k) * h.bin_width();
    CHECK(integral == Approx(5.0 / 7.0));  // the in-range share
    CHECK_THROWS_WITH(analysis::Histogram(1.0, 1.0, 3), Catch::Contains("[1, 1] is empty"));
    // Force magnitudes from vectors (the drag/contact-force PDF input).
    std::vector<Vec3> f{{3, 4, 0}, {0, 0, 2}, {1, 2, 2}};
    std::vector<double> mags;
    analysis::magnitudes(std::span<const Vec3>(f), mags);
    CHECK(mags == std::vector<double>{5.0, 2.0, 3.0});
    const auto g = analysis::Histogram::from_data(mags, 3);
    CHECK(g.lo() == 2.0);
    CHECK(g.hi() == 5.0);
    CHECK(g.count(0) == 1);
    CHECK(g.count(1) == 1);
    CHECK(g.count(2) == 1);
    const std::string path = std::string(GRAINFLOW_BINARY_DIR) + "/test_output/pdf.csv";
    g.write_csv(path, "drag_force_n");
    std::ifstream in(path);
    std::string header;
    std::getline(in, header);
    CHECK(header == "drag_force_n_lo,drag_force_n_hi,drag_force_n_centre,count,pdf");
}

namespace {
// Brute-force contact count at a tolerance: what the DEM's contact detection delivers.
void count_contacts(particles::ParticleSet& p, double tol) {
    for (std::size_t i = 0; i < p.size(); ++i) {
        p.coordination_number[i] = 0;
        for (std::size_t j = 0; j < p.size(); ++j)
            if (i != j && (p.position[i] - p.position[j]).norm() <= p.radius[i] + p.radius[j] + tol)
                ++p.coordination_number[i];
    }
}
}  // namespace

TEST_CASE("coordination number distribution: simple-cubic lattice and FCC cluster at contact") {
    const double r = 1e-3, d = 2 * r;
    {
        // n^3 simple-cubic lattice at contact: corners 3, edges 4, faces 5, interior 6 contacts.
        const int n = 6;
        particles::ParticleSet p;
        for (int k = 0; k < n; ++k)
            for (int j = 0; j < n; ++j)
                for (int i = 0; i < n; ++i) p.add({i * d, j * d, k * d}, r, 2230.0, (i + j + k) % 2);
        count_contacts(p, 1e-9);
        analysis::CoordinationNumber cn;
        cn.sample(0.0, p);
        const auto pdf = cn.pdf(0);
        const double total = n * n * n;
        REQUIRE(pdf.size() == 7);
        CHECK(pdf[3] == Approx(8 / total));
        CHECK(pdf[4] == Approx(12 * (n - 2) / total));
        CHECK(pdf[5] == Approx(6 * (n - 2) * (n - 2) / total));
        CHECK(pdf[6] == Approx((n - 2) * (n - 2) * (n - 2) / total));
        double sum = 0.0;
        for (double v : pdf) sum += v;
        CHECK(sum == Approx(1.0).epsilon(1e-14));
        // Per species: the two sublattices of the checkerboard.
        double s0 = 0, s1 = 0;
        for (double v : cn.pdf(0, 0)) s0 += v;
        for (double v : cn.pdf(0, 1)) s1 += v;
        CHECK(s0 == Approx(1.0));
        CHECK(s1 == Approx(1.0));
        CHECK(cn.mean(0) == Approx((8 * 3 + 12 * (n - 2) * 4 + 6 * (n - 2) * (n - 2) * 5 + std::pow(n - 2, 3) * 6) / total));
        CHECK_THROWS_WITH(cn.pdf(0, 5), Catch::Contains("species 5 is not present"));
    }
    {
        // FCC: a 13-sphere cluster (centre and its 12 nearest neighbours at distance d); the
        // centre has 12 contacts, each outer sphere 5 (the centre and 4 neighbours in the shell).
        particles::ParticleSet p;
        p.add({0, 0, 0}, r, 2230.0, 1);
        const double a = d / std::sqrt(2.0);
        for (int s1 : {-1, 1})
            for (int s2 : {-1, 1}) {
                p.add({s1 * a, s2 * a, 0}, r, 2230.0, 0);
                p.add({s1 * a, 0, s2 * a}, r, 2230.0, 0);
                p.add({0, s1 * a, s2 * a}, r, 2230.0, 0);
            }
        count_contacts(p, 1e-9);
        analysis::CoordinationNumber cn;
        cn.sample(2.0, p);
        CHECK(cn.pdf(0, 1)[12] == 1.0);       // the centre
        CHECK(cn.pdf(0, 0)[5] == 1.0);        // every shell sphere
        CHECK(cn.mean(0) == Approx((12.0 + 12 * 5.0) / 13.0));
        const std::string path = std::string(GRAINFLOW_BINARY_DIR) + "/test_output/cn.csv";
        cn.write_csv(path);
        std::ifstream in(path);
        std::string header;
        std::getline(in, header);
        CHECK(header == "time_s,species,coordination_number,count,pdf");
    }
}

TEST_CASE("bed height on synthetic solids-fraction profiles") {
    // Dense 0.6 below z = 0.08, falling linearly to 0 at z = 0.12; threshold 0.05 is crossed at
    // z = 0.12 - 0.05 * 0.04 / 0.6 (linear interpolation is exact on a linear profile).
    std::vector<double> z, a;
    for (int k = 0; k < 90; ++k) {
        const double zc = (k + 0.5) * 0.005;
        z.push_back(zc);
        a.push_back(zc < 0.08 ? 0.6 : std::max(0.0, 0.6 * (0.12 - zc) / 0.04));
    }
    const double expected = 0.12 - 0.05 * 0.04 / 0.6;
    analysis::BedHeight bh;
    CHECK(bh.evaluate(z, a) == Approx(expected).epsilon(1e-12));
    // A bubble (alpha_s 0.01 for 0.03 < z < 0.05) does not change the highest crossing, but ends
    // the bed for the lowest-crossing rule (crossing between the centres 0.0275 and 0.0325).
    auto bubbly = a;
    for (std::size_t k = 0; k < z.size(); ++k)
        if (z[k] > 0.03 && z[k] < 0.05) bubbly[k] = 0.01;
    CHECK(bh.evaluate(z, bubbly) == Approx(expected).epsilon(1e-12));
    const analysis::BedHeight low({.rule = analysis::BedHeight::Rule::lowest_crossing});
    CHECK(low.evaluate(z, bubbly) == Approx(0.0275 + (0.6 - 0.05) / (0.6 - 0.01) * 0.005).epsilon(1e-12));
    CHECK(low.evaluate(z, a) == Approx(expected).epsilon(1e-12));
    // Splashed particles above: a sparse layer (0.02) is ignored, a dense one (0.1) is bed.
    auto splash = a;
    splash[60] = 0.02;
    CHECK(bh.evaluate(z, splash) == Approx(expected).epsilon(1e-12));
    // A higher threshold puts the surface lower on the ramp.
    const analysis::BedHeight t30({.threshold = 0.3});
    CHECK(t30.evaluate(z, a) == Approx(0.12 - 0.3 * 0.04 / 0.6).epsilon(1e-12));
    // Edge cases: empty column 0, bed up to the top: z of the top sample.
    CHECK(bh.evaluate(z, std::vector<double>(90, 0.0)) == 0.0);
    CHECK(bh.evaluate(z, std::vector<double>(90, 0.5)) == z.back());
    CHECK_THROWS_WITH(bh.evaluate(z, std::vector<double>(3, 0.5)), Catch::Contains("90 heights and 3"));
    CHECK_THROWS_WITH(analysis::BedHeight({.threshold = 0.0}), Catch::Contains("threshold = 0"));
    // Time series: mean and standard deviation of two heights.
    bh.sample(0.0, z, a);
    bh.sample(1.0, z, splash);
    auto higher = a;
    for (std::size_t k = 0; k < z.size(); ++k) higher[k] = z[k] < 0.1 ? 0.6 : std::max(0.0, 0.6 * (0.14 - z[k]) / 0.04);
    bh.sample(2.0, z, higher);
    const auto [m, sd] = bh.mean_std(0.5, 2.0);
    CHECK(m == Approx(expected + 0.01).epsilon(1e-12));
    CHECK(sd == Approx(0.01).epsilon(1e-9));
    const std::string path = std::string(GRAINFLOW_BINARY_DIR) + "/test_output/bed_height.csv";
    bh.write_csv(path);
    std::ifstream in(path);
    std::string header;
    std::getline(in, header);
    CHECK(header == "time_s,bed_height_m");
}

TEST_CASE("solids-fraction profile from particles conserves volume and finds a lattice bed's top") {
    // A simple-cubic lattice of 2 mm spheres, spacing 2 mm, 10 x 10 x 20 in a 20 x 20 mm box:
    // solids fraction pi/6 inside, top of the spheres at z = 40 mm.
    particles::ParticleSet p;
    const double r = 1e-3, d = 2e-3;
    for (int k = 0; k < 20; ++k)
        for (int j = 0; j < 10; ++j)
            for (int i = 0; i < 10; ++i) p.add({(i + 0.5) * d, (j + 0.5) * d, (k + 0.5) * d}, r, 2230.0, 0);
    const double area = 0.02 * 0.02;
    std::vector<double> prof;
    analysis::solids_fraction_profile(p, area, 0.0, 0.06, 30, prof);  // 2 mm slabs, one layer each
    double vol = 0.0;
    for (double v : prof) vol += v * area * 0.002;
    CHECK(vol == Approx(p.total_volume()).epsilon(1e-12));
    for (int k = 0; k < 20; ++k) CHECK(prof[k] == Approx(M_PI / 6.0).epsilon(1e-12));
    for (int k = 20; k < 30; ++k) CHECK(prof[k] == 0.0);
    // Slabs of 3 mm cut the spheres: volume still conserved.
    analysis::solids_fraction_profile(p, area, 0.0, 0.06, 20, prof);
    vol = 0.0;
    for (double v : prof) vol += v * area * 0.003;
    CHECK(vol == Approx(p.total_volume()).epsilon(1e-12));
    std::vector<double> z(20);
    for (int k = 0; k < 20; ++k) z[k] = (k + 0.5) * 0.003;
    const double h = analysis::BedHeight{}.evaluate(z, prof);
    CHECK(h == Approx(0.04).margin(0.003));  // within one 3 mm slab of the top of the spheres
}

TEST_CASE("tangent-intersection Umf on synthetic data with a known kink") {
    // dP = k Us up to Umf = 0.049 m/s, then the plateau 700 Pa (the study's water sweep shape:
    // Us/Umf_WY = 0.5 ... 3 with Umf_WY = 0.0288, a kink at 1.7 Umf_WY).
    const double umf_wy = 0.0288, kink = 1.7 * umf_wy, plateau = 700.0;
    analysis::TangentIntersectionUmf t;
    for (double x : {3.0, 0.5, 2.0, 1.0, 2.5, 1.5}) {  // unsorted on purpose
        const double us = x * umf_wy;
        t.add(us, us < kink ? plateau * us / kink : plateau);
    }
    auto r = t.compute();
    CHECK(r.umf == Approx(kink).epsilon(1e-12));
    CHECK(r.umf / umf_wy == Approx(1.7).epsilon(1e-12));
    CHECK(r.pressure_drop == Approx(plateau).epsilon(1e-12));
    CHECK(r.fixed_bed_points == 3);
    CHECK(r.fluidized_points == 3);
    CHECK(r.consistent);

    // Noisy data, a slightly rising plateau and a fixed-bed line with curvature (Ergun's U^2 term).
    Random rng(11);
    analysis::TangentIntersectionUmf noisy({.fixed_bed_through_origin = false, .horizontal_plateau = false});
    for (int i = 1; i <= 16; ++i) {
        const double us = 0.01 * i;
        const double dp = us < 0.08 ? 9000.0 * us + 5000.0 * us * us : 752.0 + 200.0 * (us - 0.08);
        noisy.add(us, dp * (1.0 + 0.005 * (rng.uniform() - 0.5)));
    }
    r = noisy.compute();
    // Us = 0.01 ... 0.07 rise; 0.08 is the kink itself and lies on both branches.
    CHECK((r.fixed_bed_points == 7 || r.fixed_bed_points == 8));
    CHECK(r.umf == Approx(0.08).epsilon(0.05));
    CHECK(r.plateau_slope == Approx(200.0).margin(150.0));

    // A forced split and its bounds.
    analysis::TangentIntersectionUmf forced({.fixed_bed_points = 2});
    for (double x : {0.5, 1.0, 1.5, 2.0, 2.5, 3.0}) {
        const double us = x * umf_wy;
        forced.add(us, us < kink ? plateau * us / kink : plateau);
    }
    r = forced.compute();
    CHECK(r.fixed_bed_points == 2);
    CHECK_FALSE(r.consistent);  // the plateau then includes a fixed-bed point
    analysis::TangentIntersectionUmf few;
    few.add(0.01, 100.0);
    CHECK_THROWS_WITH(few.compute(), Catch::Contains("at least 2"));
    const std::string path = std::string(GRAINFLOW_BINARY_DIR) + "/test_output/umf.csv";
    t.write_csv(path);
    std::ifstream in(path);
    std::string header, first;
    std::getline(in, header);
    std::getline(in, first);
    CHECK(header.rfind("us_m_s,pressure_drop_pa,branch,umf_m_s", 0) == 0);
    CHECK(first.find(",fixed,") != std::string::npos);
}
