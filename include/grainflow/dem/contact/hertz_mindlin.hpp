#pragma once
#include <grainflow/dem/contact/contact_model.hpp>
#include <grainflow/dem/damping/viscoelastic.hpp>
#include <grainflow/dem/normal/hertz.hpp>
#include <grainflow/dem/tangential/history.hpp>

namespace grainflow::dem {

/// Hertz–Mindlin with tangential history and a Coulomb limit, as LIGGGHTS
/// `pair gran model hertz tangential history`:
///   kn = 4/3 E* sqrt(R* dn), kt = 8 G* sqrt(R* dn),
///   gn = -2 sqrt(5/6) beta sqrt(2 E* sqrt(R* dn) m*), gt = -2 sqrt(5/6) beta sqrt(kt m*),
///   Fn = kn dn - gn vn, and the tangential rule of detail::tangential_history.
using HertzMindlin = ContactModel<normal::Hertz, damping::Viscoelastic, tangential::Mindlin>;

}  // namespace grainflow::dem
