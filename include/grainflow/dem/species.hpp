#pragma once
// The pair coefficients of a DEM model (its contact law's and its rolling resistance's) and the
// species table that mixes them.
#include <grainflow/concepts/contact_law.hpp>
#include <grainflow/concepts/rolling_resistance.hpp>
#include <grainflow/dem/contact/hertz_mindlin.hpp>
#include <grainflow/dem/rolling/rolling.hpp>
#include <grainflow/particles/material.hpp>

namespace grainflow::dem {

/// The coefficients of one interacting pair under a contact law and a rolling resistance, each
/// part mixed by its own rule; precomputed per pair so that the contact kernel does no mixing.
template <class ContactCoefficients, class RollingCoefficients>
struct PairCoefficients {
    ContactCoefficients contact{};
    [[no_unique_address]] RollingCoefficients rolling{};

    bool operator==(const PairCoefficients&) const = default;

    static PairCoefficients mix(const particles::Material& a, const particles::Material& b) {
        return {ContactCoefficients::mix(a, b), RollingCoefficients::mix(a, b)};
    }
};

template <ContactLaw Law, RollingResistance Rolling>
using PairCoefficientsOf = PairCoefficients<typename Law::Coefficients, typename Rolling::Coefficients>;

/// The species table of a DEM with this contact law and rolling resistance (rolling models with
/// the same coefficients share it).
template <ContactLaw Law = HertzMindlin, RollingResistance Rolling = rolling::ConstantTorque>
using SpeciesTable = particles::SpeciesTable<PairCoefficientsOf<Law, Rolling>>;

}  // namespace grainflow::dem
