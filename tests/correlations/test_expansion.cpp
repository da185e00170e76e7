// Expansion of a liquid-fluidized bed (correlations/expansion.hpp): Richardson and Zaki's law and
// a closure's own homogeneous balance, against the numbers the validation case (3 + 8 mm beads in
// water) is judged by.
#include <catch2/catch.hpp>
#include <grainflow/correlations/expansion.hpp>
#include <grainflow/correlations/terminal_velocity.hpp>
#include <grainflow/coupling/drag/di_felice.hpp>
#include <grainflow/coupling/drag/ergun_wen_yu.hpp>
#include <grainflow/media.hpp>
#include <cmath>

using namespace grainflow;
using namespace grainflow::correlations;

namespace {
constexpr double rho_p = 2230.0;

// Di Felice's homogeneous bed written out: with Re = rho_f d Us / mu fixed by Us, chi and Cd are
// constants and af^(chi + 1) = F0 / W has a closed form.
double di_felice_homogeneous_ref(const media::Fluid& f, double d, double us) {
    const double re = f.density * d * us / f.viscosity;
    const double cd = std::pow(0.63 + 4.8 / std::sqrt(re), 2);
    const double chi = 3.7 - 0.65 * std::exp(-std::pow(1.5 - std::log10(re), 2) / 2.0);
    const double f0 = M_PI / 8.0 * cd * f.density * d * d * us * us;
    const double w = (rho_p - f.density) * M_PI * d * d * d / 6.0 * 9.81;
    return std::pow(f0 / w, 1.0 / (chi + 1.0));
}
}  // namespace

TEST_CASE("Richardson-Zaki exponent: the five ranges of Richardson and Zaki (1954)") {
    CHECK(richardson_zaki_exponent(0.1) == Approx(4.65));
    CHECK(richardson_zaki_exponent(0.1, 0.06) == Approx(4.65 + 19.5 * 0.06));
    CHECK(richardson_zaki_exponent(0.5, 0.06) == Approx((4.35 + 17.5 * 0.06) * std::pow(0.5, -0.03)));
    CHECK(richardson_zaki_exponent(100.0, 0.06) == Approx((4.45 + 18.0 * 0.06) * std::pow(100.0, -0.1)));
    CHECK(richardson_zaki_exponent(300.0, 0.06) == Approx(4.45 * std::pow(300.0, -0.1)));
    CHECK(richardson_zaki_exponent(990.0, 0.06) == 2.39);
    CHECK_THROWS_WITH(richardson_zaki_exponent(-1.0), Catch::Contains("terminal Reynolds number = -1"));
    CHECK(richardson_zaki_void_fraction(0.10, 0.33, 2.39) == Approx(std::pow(0.10 / 0.33, 1.0 / 2.39)));
    CHECK(richardson_zaki_void_fraction(0.40, 0.33, 2.39) == 1.0);
}

TEST_CASE("3 mm glass in water at 0.10 m/s: Di Felice's bed at af 0.66, Richardson-Zaki's at 0.61") {
    const auto water = media::water();
    const double d = 3e-3;
    const coupling::drag::DiFelice df;
    const coupling::drag::ErgunWenYu standard;  // Wen-Yu at af = 1: Schiller-Naumann, the standard curve
    // The terminal velocities the two closures give one bead: Di Felice's Cd 0.276 m/s, the
    // standard drag curve 0.33 m/s (the measured value for such beads).
    const double ut_df = terminal_velocity(df, water, d, rho_p);
    const double ut_sn = terminal_velocity(standard, water, d, rho_p);
    CHECK(ut_df == Approx(0.276).epsilon(0.01));
    CHECK(ut_sn == Approx(0.33).epsilon(0.01));
    // Di Felice's homogeneous balance: the library's root against the closed form, and the value.
    const double af_df = homogeneous_void_fraction(df, water, d, rho_p, 0.10);
    CHECK(af_df == Approx(di_felice_homogeneous_ref(water, d, 0.10)).epsilon(1e-10));
    CHECK(af_df == Approx(0.66).margin(0.01));
    // Richardson-Zaki with the standard terminal velocity (Re_t ~ 990: n = 2.39).
    const double re_t = water.density * ut_sn * d / water.viscosity;
    CHECK(re_t > 500.0);
    const double af_rz = richardson_zaki_void_fraction(0.10, ut_sn, richardson_zaki_exponent(re_t));
    CHECK(af_rz == Approx(0.61).margin(0.01));
    // Model A with Di Felice expands the bed more than Richardson-Zaki: its beads settle slower.
    CHECK(af_df > af_rz + 0.04);
}

TEST_CASE("homogeneous balance: the closure's terminal velocity carries the bed out, a slow flow leaves it packed") {
    const auto water = media::water();
    const coupling::drag::DiFelice df;
    const coupling::drag::ErgunWenYu ewy{coupling::drag::ErgunWenYu::Switching::smooth};
    for (double d : {3e-3, 8e-3}) {
        const double ut = terminal_velocity(df, water, d, rho_p);
        CHECK(homogeneous_void_fraction(df, water, d, rho_p, 1.001 * ut) == 1.0);
        CHECK(homogeneous_void_fraction(df, water, d, rho_p, 0.999 * ut) < 1.0);
        CHECK(homogeneous_void_fraction(df, water, d, rho_p, 1e-4) == 0.36);
        // Between the limits, the balance holds at the root, and af rises with Us.
        double last = 0.0;
        for (double us : {0.05, 0.1, 0.15, 0.2}) {
            const double af = homogeneous_void_fraction(ewy, water, d, rho_p, us);
            if (af > 0.36 && af < 1.0) {
                const double w = (rho_p - water.density) * M_PI * d * d * d / 6.0 * 9.81;
                CHECK(ewy.beta(water, d, af, us / af) * us / af == Approx(af * w).epsilon(1e-9));
            }
            CHECK(af >= last);
            last = af;
        }
    }
    CHECK_THROWS_WITH(homogeneous_void_fraction(df, water, 3e-3, 900.0, 0.1), Catch::Contains("particle density = 900"));
}

TEST_CASE("layer height: mass over density, cross-section and solids fraction") {
    const double area = M_PI * 0.025 * 0.025;
    CHECK(layer_height(0.12, rho_p, area, 0.6) == Approx(0.12 / (rho_p * area * 0.4)).epsilon(1e-15));
    CHECK(layer_height(0.0, rho_p, area, 0.6) == 0.0);
    CHECK_THROWS_WITH(layer_height(0.12, rho_p, area, 1.0), Catch::Contains("carried out"));
}
