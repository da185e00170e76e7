#pragma once
#include <grainflow/dem/contact/contact_model.hpp>
#include <grainflow/dem/damping/viscous.hpp>
#include <grainflow/dem/normal/hooke.hpp>
#include <grainflow/dem/tangential/history.hpp>

namespace grainflow::dem {

/// Linear spring–dashpot (Cundall & Strack) with a Coulomb limit: constant stiffnesses kn
/// (`normal.stiffness`) and kt = ratio kn (`tangential.stiffness_ratio`), damping
/// gn = -2 beta sqrt(kn m*), which gives exactly the pair's restitution for a linear oscillator,
/// and the same tangential history and sliding rule as HertzMindlin.
using LinearSpringDashpot = ContactModel<normal::Hooke, damping::Viscous, tangential::Linear>;

}  // namespace grainflow::dem
