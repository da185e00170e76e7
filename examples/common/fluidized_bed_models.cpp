// water_bed and air_bed with a contact or rolling law other than the study's: each law pair
// with the study's closure (Di Felice) and every void-fraction scheme. A separate translation
// unit, so that the two halves of the programs' instantiations compile in parallel.
#include "fluidize.hpp"
#include <grainflow/dem/contact/linear_spring_dashpot.hpp>
#include <grainflow/dem/rolling/rolling.hpp>
#include <string>

namespace grainflow::programs::bed_run {

int fluidize_other_laws(const RunSpec& spec, particles::ParticleSet bed, const app::Options& opt) {
    const auto drag = difelice_of(opt);
    auto with_rolling = [&](auto law) {
        if (spec.rolling == "none")
            return fluidize_with_scheme(spec, std::move(bed), opt, law, dem::rolling::None{}, drag);
        if (spec.rolling == "epsd")
            return fluidize_with_scheme(spec, std::move(bed), opt, law, dem::rolling::ElasticPlasticSpringDashpot{}, drag);
        return fluidize_with_scheme(spec, std::move(bed), opt, law, dem::rolling::ConstantTorque{}, drag);
    };
    if (spec.contact == "linear-spring-dashpot") return with_rolling(linear_spring_dashpot_of(spec));
    // Hertz-Mindlin with another rolling law (constant-torque with it is fluidized_bed.cpp's).
    const auto law = hertz_mindlin_of(spec);
    if (spec.rolling == "none") return fluidize_with_scheme(spec, std::move(bed), opt, law, dem::rolling::None{}, drag);
    return fluidize_with_scheme(spec, std::move(bed), opt, law, dem::rolling::ElasticPlasticSpringDashpot{}, drag);
}

}  // namespace grainflow::programs::bed_run
