#include <catch2/catch.hpp>
#include <grainflow/concepts/drag_closure.hpp>
#include <grainflow/coupling/drag/di_felice.hpp>
#include <grainflow/coupling/drag/beetstra.hpp>
#include <grainflow/coupling/drag/ergun_wen_yu.hpp>
#include <grainflow/coupling/drag/koch_hill.hpp>
#include <grainflow/coupling/drag/rong.hpp>
#include <grainflow/coupling/drag/syamlal_obrien.hpp>
#include <grainflow/media.hpp>
#include <cmath>

using namespace grainflow;
using coupling::DragClosure;
using coupling::drag::DiFelice;
using coupling::drag::ErgunWenYu;

// ---- concept checks (compile-time) ------------------------------------------------------------
namespace {
struct NoName {  // has beta and force but no name
    double beta(const media::Fluid&, double, double, double) const noexcept { return 0; }
    Vec3 force(const media::Fluid&, double, double, const Vec3&) const noexcept { return Vec3::Zero(); }
};
struct MayThrow {  // not noexcept: a hot kernel cannot call it
    static constexpr std::string_view name = "x";
    double beta(const media::Fluid&, double, double, double) const { return 0; }
    Vec3 force(const media::Fluid&, double, double, const Vec3&) const { return Vec3::Zero(); }
};
struct ForceAsScalar {  // force returns a scalar, not a vector
    static constexpr std::string_view name = "x";
    double beta(const media::Fluid&, double, double, double) const noexcept { return 0; }
    double force(const media::Fluid&, double, double, const Vec3&) const noexcept { return 0; }
};
}  // namespace
static_assert(DragClosure<DiFelice>);
static_assert(DragClosure<ErgunWenYu>);
static_assert(!DragClosure<int>);
static_assert(!DragClosure<NoName>);
static_assert(!DragClosure<MayThrow>);
static_assert(!DragClosure<ForceAsScalar>);

TEST_CASE("drag closures satisfy the concept and wrong types are rejected") {
    CHECK(DragClosure<DiFelice>);
    CHECK_FALSE(DragClosure<int>);
    CHECK_FALSE(DragClosure<media::Fluid>);
    CHECK(DiFelice::name == "difelice");
    CHECK(ErgunWenYu::name == "ergun-wen-yu");
}

// ---- reference formulas written out independently of the headers ---------------------------------
namespace {
// Di Felice: F = (pi/8) Cd rho d^2 af^(2-chi) |U| U, Re = rho d a |U| / mu.
double di_felice_force_ref(double rho, double mu, double d, double af, double s, bool superficial) {
    const double re = rho * d * (superficial ? af : 1.0) * s / mu;
    const double cd = std::pow(0.63 + 4.8 / std::sqrt(re), 2.0);
    const double chi = 3.7 - 0.65 * std::exp(-std::pow(1.5 - std::log10(re), 2.0) / 2.0);
    return M_PI / 8.0 * cd * rho * d * d * std::pow(af, 2.0 - chi) * s * s;
}
// Gidaspow per unit mixture volume, converted per particle: F_i = beta_cell * Vp / (1 - af) * s.
double gidaspow_force_ref(double rho, double mu, double d, double af, double s) {
    const double es = 1.0 - af;
    double beta_cell;
    if (af < 0.8) {
        beta_cell = 150.0 * es * es * mu / (af * d * d) + 1.75 * es * rho * s / d;
    } else {
        const double re = af * rho * d * s / mu;
        const double cd = re < 1000.0 ? 24.0 / re * (1.0 + 0.15 * std::pow(re, 0.687)) : 0.44;
        beta_cell = 0.75 * cd * af * es * rho * s / d * std::pow(af, -2.65);
    }
    const double vp = M_PI * d * d * d / 6.0;
    return beta_cell * vp / es * s;
}
}  // namespace

TEST_CASE("Di Felice force equals its formula at several (Re, af), superficial Reynolds number") {
    const DiFelice closure;  // default: Re on af |u - v|, as CFDEMcoupling
    for (auto fluid : {media::water(), media::air()}) {
        for (double d : {3e-3, 4e-3}) {
            for (double af : {0.38, 0.5, 0.7, 0.9, 1.0}) {
                for (double re : {0.05, 1.0, 20.0, 86.0, 251.0, 2000.0}) {
                    const double s = re * fluid.viscosity / (fluid.density * d * af);  // gives Re_p = re
                    const Vec3 dir = Vec3(0.3, -0.4, 1.2).normalized();
                    const Vec3 f = closure.force(fluid, d, af, s * dir);
                    const double ref = di_felice_force_ref(fluid.density, fluid.viscosity, d, af, s, true);
                    INFO(fluid.name << " d=" << d << " af=" << af << " Re=" << re);
                    CHECK(f.norm() == Approx(ref).epsilon(1e-12));
                    CHECK(f.normalized().dot(dir) == Approx(1.0).epsilon(1e-14));
                    CHECK(closure.beta(fluid, d, af, s) * s == Approx(ref).epsilon(1e-12));
                    CHECK(closure.reynolds_number(fluid, d, af, s) == Approx(re).epsilon(1e-12));
                }
            }
        }
    }
}

TEST_CASE("Di Felice printed form builds Re on the interstitial slip and gives less drag in a bed") {
    const DiFelice printed{.reynolds = DiFelice::Reynolds::interstitial};
    const DiFelice superficial;
    const auto w = media::water();
    const double d = 3e-3;
    for (double af : {0.4, 0.6, 0.8}) {
        for (double s : {1e-3, 0.03, 0.1}) {
            const double ref = di_felice_force_ref(w.density, w.viscosity, d, af, s, false);
            CHECK(printed.beta(w, d, af, s) * s == Approx(ref).epsilon(1e-12));
            // The printed form's Reynolds number is larger by 1/af: Cd smaller, drag smaller.
            CHECK(printed.beta(w, d, af, s) < superficial.beta(w, d, af, s));
        }
    }
    // The documented size of the difference: at af = 0.4 and superficial Re_p = 100, 19.6 % less.
    const double s100 = 100.0 * w.viscosity / (w.density * d * 0.4);
    CHECK(printed.beta(w, d, 0.4, s100) / superficial.beta(w, d, 0.4, s100) == Approx(0.8037).epsilon(1e-3));
    // At af = 1 the two forms coincide.
    CHECK(printed.beta(w, d, 1.0, 0.05) == Approx(superficial.beta(w, d, 1.0, 0.05)).epsilon(1e-14));
}

TEST_CASE("Di Felice is finite at zero slip with the documented Stokes-like limit") {
    const DiFelice closure;
    for (auto fluid : {media::water(), media::air()}) {
        const double d = 3e-3, af = 0.45;
        const double b0 = closure.beta(fluid, d, af, 0.0);
        REQUIRE(std::isfinite(b0));
        // Re -> 0: chi -> 3.7, beta -> (pi/8) 4.8^2 mu d af^(2-3.7) / af.
        CHECK(b0 == Approx(M_PI / 8.0 * 23.04 * fluid.viscosity * d * std::pow(af, -1.7) / af).epsilon(1e-12));
        CHECK(closure.beta(fluid, d, af, 1e-14) == Approx(b0).epsilon(1e-5));
        CHECK(closure.force(fluid, d, af, Vec3::Zero()).norm() == 0.0);
        // Close to Stokes' 3 pi mu d at af = 1 (Di Felice's Cd is 23.04/Re at low Re, Stokes 24/Re).
        CHECK(closure.beta(fluid, d, 1.0, 0.0) / (3 * M_PI * fluid.viscosity * d) == Approx(23.04 / 24.0).epsilon(1e-12));
    }
}

TEST_CASE("Ergun/Wen-Yu force equals Gidaspow's cell formula converted per particle") {
    const ErgunWenYu closure;
    for (auto fluid : {media::water(), media::air()}) {
        for (double d : {3e-3, 4e-3}) {
            for (double af : {0.36, 0.5, 0.7, 0.799, 0.8, 0.85, 0.95, 0.999}) {
                for (double re : {0.01, 1.0, 50.0, 400.0, 999.0, 1001.0, 5000.0}) {
                    const double s = re * fluid.viscosity / (fluid.density * d * af);
                    const Vec3 dir = Vec3(-1.0, 2.0, 0.5).normalized();
                    const Vec3 f = closure.force(fluid, d, af, s * dir);
                    INFO(fluid.name << " d=" << d << " af=" << af << " Re=" << re);
                    CHECK(f.norm() == Approx(gidaspow_force_ref(fluid.density, fluid.viscosity, d, af, s)).epsilon(1e-12));
                    CHECK(f.normalized().dot(dir) == Approx(1.0).epsilon(1e-14));
                }
            }
        }
    }
}

TEST_CASE("Ergun/Wen-Yu: single-sphere limit, zero slip, and the documented jump at af = 0.8") {
    const ErgunWenYu sharp;
    const auto w = media::water();
    const double d = 3e-3, vp = M_PI * d * d * d / 6.0;
    // af = 1: (pi/8) Cd rho d^2 s^2 with Schiller-Naumann Cd, the drag on an isolated sphere.
    const double s = 0.2, re = w.density * d * s / w.viscosity;
    const double cd = 24.0 / re * (1.0 + 0.15 * std::pow(re, 0.687));
    CHECK(sharp.beta(w, d, 1.0, s) * s == Approx(M_PI / 8.0 * cd * w.density * d * d * s * s).epsilon(1e-12));
    // Zero slip: finite on both sides, Stokes-like.
    CHECK(sharp.beta(w, d, 0.5, 0.0) == Approx(vp * 150.0 * 0.5 * w.viscosity / (0.5 * d * d)).epsilon(1e-12));
    CHECK(sharp.beta(w, d, 1.0, 0.0) == Approx(3.0 * M_PI * w.viscosity * d).epsilon(1e-12));
    CHECK(std::isfinite(sharp.beta(w, d, 1.0, 0.0)));
    // The sharp switch is discontinuous: at Re -> 0 the Ergun side is 37.5 Vp mu / d^2, the Wen-Yu
    // side 18 * 0.8^-2.65 Vp mu / d^2 (13 % lower).
    const double below = sharp.beta(w, d, std::nextafter(0.8, 0.0), 0.0);
    const double at = sharp.beta(w, d, 0.8, 0.0);
    CHECK(below == Approx(37.5 * vp * w.viscosity / (d * d)).epsilon(1e-9));
    CHECK(at == Approx(18.0 * std::pow(0.8, -2.65) * vp * w.viscosity / (d * d)).epsilon(1e-12));
    CHECK(below / at == Approx(37.5 / (18.0 * std::pow(0.8, -2.65))).epsilon(1e-9));
    CHECK(below / at > 1.1);
    // The smooth (Huilin-Gidaspow) option is continuous, halfway at 0.8 and the sharp form away from it.
    const ErgunWenYu smooth{.switching = ErgunWenYu::Switching::smooth};
    const double sl = smooth.beta(w, d, 0.8 - 1e-9, 0.01), sr = smooth.beta(w, d, 0.8 + 1e-9, 0.01);
    CHECK(sl == Approx(sr).epsilon(1e-6));
    CHECK(smooth.beta(w, d, 0.8, 0.01) ==
          Approx(0.5 * (ErgunWenYu::ergun_beta(w, d, 0.8, 0.01) + ErgunWenYu::wen_yu_beta(w, d, 0.8, 0.01))).epsilon(1e-12));
    CHECK(smooth.beta(w, d, 0.5, 0.01) == Approx(sharp.beta(w, d, 0.5, 0.01)).epsilon(3e-3));
    CHECK(smooth.beta(w, d, 0.95, 0.01) == Approx(sharp.beta(w, d, 0.95, 0.01)).epsilon(3e-3));
}

TEST_CASE("every closure grows with slip and with solids fraction in the bed's range") {
    const auto a = media::air();
    const double d = 4e-3;
    auto check = [&](const auto& c) {
        INFO(c.name);
        double prev = 0.0;
        for (double s = 0.01; s < 20.0; s *= 1.5) {
            const double f = c.beta(a, d, 0.6, s) * s;
            CHECK(f > prev);
            prev = f;
        }
        CHECK(c.beta(a, d, 0.4, 1.0) > c.beta(a, d, 0.6, 1.0));
        CHECK(c.beta(a, d, 0.6, 1.0) > c.beta(a, d, 0.9, 1.0));
    };
    check(DiFelice{});
    check(ErgunWenYu{});
    check(coupling::drag::Beetstra{});
    check(coupling::drag::KochHill{});
    check(coupling::drag::Rong{});
    check(coupling::drag::SyamlalOBrien{});
}
