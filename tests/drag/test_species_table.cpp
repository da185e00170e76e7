// The drag on each species of the reference study's bed (3 mm and 4 mm glass, 2230 kg/m^3,
// 1 kg each) at 3 Umf under every closure, in water and in air: prints the table of
// docs/theory.md ("What the choice of closure does") and checks its entries.
#include <catch2/catch.hpp>
#include <grainflow/coupling/drag/beetstra.hpp>
#include <grainflow/coupling/drag/di_felice.hpp>
#include <grainflow/coupling/drag/ergun_wen_yu.hpp>
#include <grainflow/coupling/drag/huilin_gidaspow.hpp>
#include <grainflow/coupling/drag/koch_hill.hpp>
#include <grainflow/coupling/drag/rong.hpp>
#include <grainflow/coupling/drag/syamlal_obrien.hpp>
#include <grainflow/correlations/fluidization.hpp>
#include <grainflow/correlations/sauter.hpp>
#include <grainflow/media.hpp>
#include <array>
#include <cmath>
#include <cstdio>
#include <string>

using namespace grainflow;
using namespace coupling::drag;

namespace {
constexpr double rho_p = 2230.0, d_small = 3e-3, d_large = 4e-3;
// The bed's fluid fraction at 3 Umf: 0.60 from the water run's bed height, 0.147 m (validation.md
// section 6: 1 - (2 kg / 2230 kg/m^3) / (pi 0.07^2 m^2 x 0.147 m) = 0.604). The air bed at 3 Umf
// bubbles up to the lid and has no single af; the same 0.60 is taken for it.
constexpr double af = 0.60;

struct Entry {
    std::string closure;
    double small = 0, large = 0;  // drag per particle (N)
};

/// Drag per particle on each species at the interstitial slip Us / af (the particles at rest on
/// average), a closure of mixtures at the bed's d32 (well mixed).
template <class C>
Entry entry(const C& c, const media::Fluid& f, double us, double d32, const char* label = nullptr) {
    const double s = us / af;
    auto one = [&](double d) {
        if constexpr (coupling::MixtureDragClosure<C>)
            return c.beta(f, d, af, s, d32) * s;
        else
            return c.beta(f, d, af, s) * s;
    };
    return {label ? label : std::string(C::name), one(d_small), one(d_large)};
}
}  // namespace

TEST_CASE("drag on each species of the study's bed at 3 Umf under every closure (the table of theory.md)") {
    const std::array<double, 2> dk{d_small, d_large}, mk{1.0, 1.0};
    const double d32 = correlations::sauter_mean_diameter_by_mass(dk, mk);
    CHECK(d32 == Approx(24.0 / 7.0 * 1e-3).epsilon(1e-14));
    for (const media::Fluid& f : {media::water(), media::air()}) {
        const double umf = correlations::wen_yu_umf(f, d_small, rho_p);  // as the study: the small beads
        const double us = 3.0 * umf;
        CHECK(umf == Approx(f.name == media::water().name ? 0.02881 : 1.3261).epsilon(2e-4));
        // Buoyant weight of one bead; in a uniformly fluidized bed (model A) the drag carries af of it.
        auto weight = [&](double d) { return (rho_p - f.density) * pi * d * d * d / 6.0 * standard_gravity; };
        // "beetstra (own d)": the monodisperse form, each bead as if alone (its own diameter as the mean).
        const double s = us / af;
        const Entry own{"beetstra (own d)", Beetstra{}.beta(f, d_small, af, s) * s, Beetstra{}.beta(f, d_large, af, s) * s};
        const Entry rows[] = {entry(DiFelice{}, f, us, d32),       entry(ErgunWenYu{}, f, us, d32),
                              entry(HuilinGidaspow{}, f, us, d32), entry(Beetstra{}, f, us, d32, "beetstra (bed d32)"),
                              own,                                 entry(KochHill{}, f, us, d32),
                              entry(Rong{}, f, us, d32),           entry(SyamlalOBrien{}, f, us, d32)};
        std::printf("\n%s: Umf %.5f m/s (Wen-Yu, 3 mm), Us = 3 Umf = %.5f m/s, af %.2f, slip Us/af %.5f m/s, d32 %.4f mm\n"
                    "| closure | F small (mN) | F large (mN) | F small / (af W) | F large / (af W) | large / small |\n"
                    "|---|---|---|---|---|---|\n",
                    std::string(f.name).c_str(), umf, us, af, s, d32 * 1e3);
        for (const Entry& e : rows) {
            const double ws = af * weight(d_small), wl = af * weight(d_large);
            std::printf("| %s | %.4g | %.4g | %.3f | %.3f | %.3f |\n", e.closure.c_str(), e.small * 1e3, e.large * 1e3,
                        e.small / ws, e.large / wl, e.large / e.small);
            INFO(f.name << " " << e.closure);
            CHECK(std::isfinite(e.small));
            CHECK(std::isfinite(e.large));
            CHECK(e.small > 0.0);
            CHECK(e.large > e.small);  // per particle the larger bead always takes more
            // Within a factor 3 of what holds a uniformly fluidized bed at this af: every closure
            // is meant to describe this state (a check on units and conversions, not on physics).
            CHECK(e.small / ws > 1.0 / 3.0);
            CHECK(e.small / ws < 3.0);
            CHECK(e.large / wl > 1.0 / 3.0);
            CHECK(e.large / wl < 3.0);
        }
        // The mixture form: in the bed's d32, per particle the large-to-small ratio is (4/3)^2 exactly.
        CHECK(rows[3].large / rows[3].small == Approx(16.0 / 9.0).epsilon(1e-13));
    }
}
