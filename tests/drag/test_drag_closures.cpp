// The closures beyond the study's: Beetstra-van der Hoef-Kuipers (with its size-mixture form),
// Koch-Hill, Rong-Dong-Yu, Syamlal-O'Brien and the Huilin-Gidaspow switch. Each against its
// formula written out here independently of the headers, in the form the papers print (per unit
// mixture volume or normalized, then converted), at several (Re, af).
#include <catch2/catch.hpp>
#include <grainflow/concepts/drag_closure.hpp>
#include <grainflow/coupling/drag/beetstra.hpp>
#include <grainflow/coupling/drag/di_felice.hpp>
#include <grainflow/coupling/drag/ergun_wen_yu.hpp>
#include <grainflow/coupling/drag/huilin_gidaspow.hpp>
#include <grainflow/coupling/drag/koch_hill.hpp>
#include <grainflow/coupling/drag/rong.hpp>
#include <grainflow/coupling/drag/syamlal_obrien.hpp>
#include <grainflow/media.hpp>
#include <cmath>

using namespace grainflow;
using coupling::DragClosure;
using coupling::MixtureDragClosure;
using namespace coupling::drag;

static_assert(DragClosure<Beetstra> && DragClosure<KochHill> && DragClosure<Rong> && DragClosure<SyamlalOBrien> &&
              DragClosure<HuilinGidaspow>);
// Only Beetstra reads the cells' Sauter mean; the others (and the study's Di Felice) keep the
// coupling's monodisperse path.
static_assert(MixtureDragClosure<Beetstra>);
static_assert(!MixtureDragClosure<DiFelice> && !MixtureDragClosure<ErgunWenYu> && !MixtureDragClosure<KochHill> &&
              !MixtureDragClosure<Rong> && !MixtureDragClosure<SyamlalOBrien> && !MixtureDragClosure<HuilinGidaspow>);

namespace {
const double kPi = M_PI;

// ---- the formulas as printed -------------------------------------------------------------------
// Beetstra et al. (2007): F = F_d / (3 pi mu d U), U the superficial slip, Re = rho d U / mu.
double beetstra_F(double phi, double re) {
    const double e = 1.0 - phi;
    double f = 10.0 * phi / (e * e) + e * e * (1.0 + 1.5 * std::sqrt(phi));
    if (re > 0.0)
        f += 0.413 * re / (24.0 * e * e) * (1.0 / e + 3.0 * e * phi + 8.4 * std::pow(re, -0.343)) /
             (1.0 + std::pow(10.0, 3.0 * phi) * std::pow(re, -(1.0 + 4.0 * phi) / 2.0));
    return f;
}
// Drag force magnitude on particle d in a mixture of Sauter mean dm: F_d = y F(phi, <Re>) 3 pi mu d U.
double beetstra_force_ref(double rho, double mu, double d, double dm, double af, double s) {
    const double u = af * s;
    return (d / dm) * beetstra_F(1.0 - af, rho * dm * u / mu) * 3.0 * kPi * mu * d * u;
}

// Koch-Hill as extended by Benyahia, Syamlal and O'Brien (2006): F = F_tot / (3 pi mu d U),
// Re = rho d U / (2 mu); the model-A drag is af F_tot.
double koch_hill_F(double phi, double re) {
    const double e = 1.0 - phi;
    const double w = phi > 0.0 ? std::exp(-10.0 * (0.4 - phi) / phi) : 0.0;
    const double lg = phi > 0.0 ? std::log(phi) : 0.0;
    double f0, f1, f2, f3;
    if (phi < 0.4) {
        f0 = (1 - w) * (1 + 3 * std::sqrt(phi / 2) + 135.0 / 64.0 * phi * lg + 17.14 * phi) /
                 (1 + 0.681 * phi - 8.48 * phi * phi + 8.16 * std::pow(phi, 3)) +
             w * 10 * phi / std::pow(e, 3);
        f2 = (1 - w) * (1 + 3 * std::sqrt(phi / 2) + 135.0 / 64.0 * phi * lg + 17.89 * phi) /
                 (1 + 0.681 * phi - 11.03 * phi * phi + 15.41 * std::pow(phi, 3)) +
             w * 10 * phi / std::pow(e, 3);
    } else {
        f0 = f2 = 10 * phi / std::pow(e, 3);
    }
    f1 = phi <= 0.1 ? std::sqrt(2 / phi) / 40 : 0.11 + 5.1e-4 * std::exp(11.6 * phi);
    f3 = phi < 0.0953 ? 0.9351 * phi + 0.03667 : 0.0673 + 0.212 * phi + 0.0232 / std::pow(e, 5);
    if (phi <= 0.01) return re <= (f2 - 1) / (3.0 / 8.0 - f3) ? 1 + 3.0 / 8.0 * re : f2 + f3 * re;
    const double rt = (f3 + std::sqrt(f3 * f3 - 4 * f1 * (f0 - f2))) / (2 * f1);
    return re <= rt ? f0 + f1 * re * re : f2 + f3 * re;
}
double koch_hill_force_ref(double rho, double mu, double d, double af, double s) {
    const double u = af * s;
    const double f_tot = koch_hill_F(1.0 - af, rho * d * u / (2.0 * mu)) * 3.0 * kPi * mu * d * u;
    return af * f_tot;
}

// Rong, Dong and Yu (2013): F = 0.125 Cd rho pi d^2 af^2 |U|^2 af^-b, Re = rho d af s / mu.
double rong_force_ref(double rho, double mu, double d, double af, double s) {
    const double re = rho * d * af * s / mu;
    const double cd = std::pow(0.63 + 4.8 / std::sqrt(re), 2.0);
    const double b = 2.65 * (af + 1) - (5.3 - 3.5 * af) * af * af * std::exp(-std::pow(1.5 - std::log10(re), 2.0) / 2);
    return 0.125 * cd * rho * kPi * d * d * af * af * s * s * std::pow(af, -b);
}

// Syamlal and O'Brien (1987), per unit mixture volume, converted per particle (x V_p / phi).
double syamlal_force_ref(double rho, double mu, double d, double af, double s) {
    const double phi = 1.0 - af;
    const double re = rho * d * s / mu;
    const double a = std::pow(af, 4.14);
    const double b = af <= 0.85 ? 0.8 * std::pow(af, 1.28) : std::pow(af, 2.65);
    const double vr = 0.5 * (a - 0.06 * re + std::sqrt(std::pow(0.06 * re, 2) + 0.12 * re * (2 * b - a) + a * a));
    const double cd = std::pow(0.63 + 4.8 / std::sqrt(re / vr), 2.0);
    const double beta_cell = 0.75 * phi * af * rho / (vr * vr * d) * cd * s;
    const double vp = kPi * d * d * d / 6.0;
    return beta_cell * vp / phi * s;
}

/// The slip that gives the superficial Reynolds number re = rho d af s / mu.
double slip_for(const media::Fluid& f, double d, double af, double re) { return re * f.viscosity / (f.density * d * af); }

template <class C, class Ref>
void check_against(const C& closure, Ref ref, std::initializer_list<double> afs) {
    for (auto fluid : {media::water(), media::air()}) {
        for (double d : {3e-3, 4e-3}) {
            for (double af : afs) {
                for (double re : {0.05, 1.0, 20.0, 86.0, 251.0, 2000.0}) {
                    const double s = slip_for(fluid, d, af, re);
                    const Vec3 dir = Vec3(0.3, -0.4, 1.2).normalized();
                    const Vec3 f = closure.force(fluid, d, af, s * dir);
                    const double r = ref(fluid.density, fluid.viscosity, d, af, s);
                    INFO(C::name << " " << fluid.name << " d=" << d << " af=" << af << " Re_sup=" << re);
                    CHECK(f.norm() == Approx(r).epsilon(1e-12));
                    CHECK(closure.beta(fluid, d, af, s) * s == Approx(r).epsilon(1e-12));
                    CHECK(f.normalized().dot(dir) == Approx(1.0).epsilon(1e-14));
                }
            }
        }
    }
}
}  // namespace

TEST_CASE("closure names") {
    CHECK(Beetstra::name == "beetstra");
    CHECK(KochHill::name == "koch-hill");
    CHECK(Rong::name == "rong");
    CHECK(SyamlalOBrien::name == "syamlal-obrien");
    CHECK(HuilinGidaspow::name == "huilin-gidaspow");
}

TEST_CASE("Beetstra (monodisperse) equals its normalized drag times 3 pi mu d U at several (Re, af)") {
    check_against(
        Beetstra{}, [](double rho, double mu, double d, double af, double s) { return beetstra_force_ref(rho, mu, d, d, af, s); },
        {0.36, 0.45, 0.6, 0.8, 0.95, 1.0});
    // Published limits of the correlation: Stokes (F = 1) for a single sphere, Carman-Kozeny's
    // 10 phi / af^2 dominating a packed bed at low Re.
    CHECK(Beetstra::normalized_drag(1.0, 0.0) == 1.0);
    const double phi = 0.6;
    CHECK(Beetstra::normalized_drag(0.4, 0.0) == Approx(10 * phi / 0.16 + 0.16 * (1 + 1.5 * std::sqrt(phi))).epsilon(1e-14));
}

TEST_CASE("Beetstra for mixtures: y_i times the monodisperse F at the mixture's Reynolds number") {
    const Beetstra c;
    const auto w = media::water();
    const double ds = 3e-3, dl = 4e-3;
    const double d32 = 24.0 / 7.0 * 1e-3;  // the study's 1 kg + 1 kg
    for (double af : {0.38, 0.5, 0.7, 0.9}) {
        for (double s : {0.0, 1e-3, 0.03, 0.2}) {
            for (double d : {ds, dl}) {
                INFO("af=" << af << " s=" << s << " d=" << d);
                if (s > 0.0) CHECK(c.beta(w, d, af, s, d32) * s == Approx(beetstra_force_ref(w.density, w.viscosity, d, d32, af, s)).epsilon(1e-12));
                // d32 = d is the monodisperse closure exactly.
                CHECK(c.beta(w, d, af, s, d) == c.beta(w, d, af, s));
            }
            // Same cell, same <Re>: the per-particle coefficients scale as d^2.
            CHECK(c.beta(w, dl, af, s, d32) / c.beta(w, ds, af, s, d32) == Approx(16.0 / 9.0).epsilon(1e-13));
        }
    }
    // Where the form comes from: the model-B total force (af y + phi y^2) F 3 pi mu d_i U / af on
    // each species, minus its V_i grad p with grad p from the mixture's balance sum_j n_j F_tot,j,
    // is the model-A drag. Here for a binary mixture at equal volumes (the study's bed).
    const double af = 0.42, phi = 1 - af, s = 0.02, u = af * s;
    const double F = beetstra_F(phi, w.density * d32 * u / w.viscosity);
    auto total = [&](double d) {
        const double y = d / d32;
        return (af * y + phi * y * y) * F * 3 * kPi * w.viscosity * d * u / af;
    };
    double gradp = 0;  // -dp/dz
    for (double d : {ds, dl}) gradp += (phi / 2) / (kPi * d * d * d / 6) * total(d);
    CHECK(gradp == Approx(18 * w.viscosity * u * F * phi / (af * d32 * d32)).epsilon(1e-12));
    for (double d : {ds, dl}) {
        const double model_a = total(d) - kPi * d * d * d / 6 * gradp;
        CHECK(c.beta(w, d, af, s, d32) * s == Approx(model_a).epsilon(1e-12));
    }
}

TEST_CASE("Koch-Hill equals Benyahia et al.'s fits converted to the model-A drag, at several (Re, af)") {
    check_against(KochHill{}, koch_hill_force_ref, {0.36, 0.45, 0.6, 0.7, 0.85, 0.92, 0.995, 1.0});
    // Continuous across its Reynolds-number switch (the quadratic and linear forms meet there).
    for (double af : {0.45, 0.7, 0.92, 0.995}) {
        const double phi = 1 - af;
        const auto c = KochHill::coefficients(af);
        const double rt = phi <= 0.01 ? (c.f2 - 1) / (0.375 - c.f3)
                                      : (c.f3 + std::sqrt(c.f3 * c.f3 - 4 * c.f1 * (c.f0 - c.f2))) / (2 * c.f1);
        INFO("af=" << af << " Re_t=" << rt);
        REQUIRE(rt > 0.0);
        CHECK(KochHill::normalized_drag(af, rt * (1 - 1e-9)) == Approx(KochHill::normalized_drag(af, rt * (1 + 1e-9))).epsilon(1e-7));
    }
    // Stokes at af = 1, Carman-Kozeny (10 phi / af^3) in a packed bed at zero slip.
    const auto w = media::water();
    CHECK(KochHill{}.beta(w, 3e-3, 1.0, 0.0) == Approx(3 * kPi * w.viscosity * 3e-3).epsilon(1e-14));
    CHECK(KochHill{}.beta(w, 3e-3, 0.5, 0.0) == Approx(3 * kPi * w.viscosity * 3e-3 * 0.25 * 10 * 0.5 / 0.125).epsilon(1e-14));
}

TEST_CASE("Rong-Dong-Yu equals its exponent form at several (Re, af)") {
    check_against(Rong{}, rong_force_ref, {0.38, 0.45, 0.6, 0.8, 0.9, 1.0});
    // Against Di Felice: the same form with chi replaced by b(af, Re); the two coincide where
    // b = chi, e.g. at af = 1 b = 5.3 - 1.8 e(.) and chi = 3.7 - 0.65 e(.) differ, so check the
    // ratio is af^(chi - b) exactly.
    const auto w = media::water();
    for (double af : {0.4, 0.6, 0.8}) {
        const double s = 0.05, re = w.density * 3e-3 * af * s / w.viscosity;
        CHECK(Rong{}.beta(w, 3e-3, af, s) / DiFelice{}.beta(w, 3e-3, af, s) ==
              Approx(std::pow(af, DiFelice::chi(re) - Rong::exponent(af, re))).epsilon(1e-12));
    }
}

TEST_CASE("Syamlal-O'Brien equals its cell form converted per particle, standard c1 = 0.8, d1 = 2.65") {
    check_against(SyamlalOBrien{}, syamlal_force_ref, {0.38, 0.45, 0.6, 0.8, 0.85, 0.86, 0.95, 0.999});
    const SyamlalOBrien c;
    CHECK(c.c1 == 0.8);
    CHECK(c.d1 == 2.65);
    // V_r: A at Re -> 0, B at Re -> infinity (Richardson-Zaki at both ends).
    CHECK(c.velocity_ratio(0.5, 0.0) == Approx(std::pow(0.5, 4.14)).epsilon(1e-14));
    CHECK(c.velocity_ratio(0.5, 1e9) == Approx(0.8 * std::pow(0.5, 1.28)).epsilon(1e-6));
    CHECK(c.velocity_ratio(0.9, 1e9) == Approx(std::pow(0.9, 2.65)).epsilon(1e-6));
    // af = 1: Dalla Valle's single-sphere drag.
    const auto w = media::water();
    const double d = 3e-3, s = 0.1, re = w.density * d * s / w.viscosity;
    CHECK(c.beta(w, d, 1.0, s) * s ==
          Approx(kPi / 8 * std::pow(0.63 + 4.8 / std::sqrt(re), 2.0) * w.density * d * d * s * s).epsilon(1e-12));
}

TEST_CASE("Huilin-Gidaspow is ErgunWenYu's smooth switch") {
    const HuilinGidaspow hg;
    const ErgunWenYu smooth{.switching = ErgunWenYu::Switching::smooth};
    const auto a = media::air();
    for (double af : {0.4, 0.75, 0.8, 0.85, 0.95})
        for (double s : {0.0, 0.5, 3.0}) CHECK(hg.beta(a, 3e-3, af, s) == smooth.beta(a, 3e-3, af, s));
}

TEST_CASE("every closure is finite and >= 0 at zero slip and for 0 < af <= 1, and continuous at s -> 0") {
    auto check = [](const auto& c, const char* name) {
        for (auto fluid : {media::water(), media::air()}) {
            for (double af : {1e-3, 0.05, 0.2, 0.26, 0.4, 0.6, 0.8, 0.85, 0.95, 0.99, 1.0}) {
                for (double s : {0.0, 1e-12, 1e-3, 0.1, 10.0}) {
                    const double b = c.beta(fluid, 3e-3, af, s);
                    INFO(name << " " << fluid.name << " af=" << af << " s=" << s << " beta=" << b);
                    CHECK(std::isfinite(b));
                    CHECK(b > 0.0);
                }
                const double b0 = c.beta(fluid, 3e-3, af, 0.0);
                INFO(name << " " << fluid.name << " af=" << af);
                // Continuous at s -> 0 for every af a packing can have (>= 0.26). Below, Syamlal-
                // O'Brien's V_r leaves A = af^4.14 once Re ~ A^2 / (2 B), which at af = 0.05 is
                // Re ~ 1e-10: continuous still, on a slip scale this check does not resolve.
                if (af >= 0.26) CHECK(c.beta(fluid, 3e-3, af, 1e-13) == Approx(b0).epsilon(1e-4));
                CHECK(c.force(fluid, 3e-3, af, Vec3::Zero()).norm() == 0.0);
            }
        }
    };
    check(Beetstra{}, "beetstra");
    check(KochHill{}, "koch-hill");
    check(Rong{}, "rong");
    check(SyamlalOBrien{}, "syamlal-obrien");
    check(HuilinGidaspow{}, "huilin-gidaspow");
    // Beetstra with a mixture mean far from the particle's own diameter, too.
    for (double af : {1e-3, 0.4, 1.0})
        for (double s : {0.0, 0.1}) {
            const double b = Beetstra{}.beta(media::water(), 4e-3, af, s, 3e-3);
            CHECK(std::isfinite(b));
            CHECK(b > 0.0);
        }
    // The documented zero-slip limits.
    const auto w = media::water();
    const double d = 3e-3, mu = w.viscosity;
    for (double af : {0.4, 0.7, 1.0}) {
        const double phi = 1 - af;
        CHECK(Beetstra{}.beta(w, d, af, 0.0) ==
              Approx(3 * kPi * mu * d * af * (10 * phi / (af * af) + af * af * (1 + 1.5 * std::sqrt(phi)))).epsilon(1e-14));
        CHECK(Rong{}.beta(w, d, af, 0.0) == Approx(kPi / 8 * 23.04 * mu * d * std::pow(af, 1 - 2.65 * (af + 1))).epsilon(1e-12));
        CHECK(SyamlalOBrien{}.beta(w, d, af, 0.0) == Approx(kPi / 8 * 23.04 * mu * d * std::pow(af, -3.14)).epsilon(1e-12));
    }
}
