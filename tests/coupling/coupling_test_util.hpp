#pragma once
// Helpers shared by the coupled-model tests.
#include <grainflow/coupling/cfd_dem.hpp>
#include <grainflow/coupling/drag/di_felice.hpp>
#include <grainflow/coupling/drag/ergun_wen_yu.hpp>
#include <grainflow/coupling/void_fraction/centre.hpp>
#include <grainflow/coupling/void_fraction/divided.hpp>
#include <grainflow/dem/packing.hpp>
#include <grainflow/fluid/vans_piso.hpp>
#include <cmath>
#include <cstdint>
#include <map>
#include <vector>

namespace cpl_test {

using namespace grainflow;

template <class Drag, class Scheme = coupling::void_fraction::Divided>
using Model = coupling::CfdDem<fluid::VansPiso<>, dem::HertzMindlin, dem::rolling::ConstantTorque, Drag, Scheme>;

inline dem::SpeciesTable<> one_species(const particles::ParticleSet& p, const particles::Material& m = {}) {
    std::uint32_t n = 1;
    for (auto s : p.species) n = std::max(n, s + 1);
    return dem::SpeciesTable<>(std::vector<particles::Material>(n, m), m);
}

/// A small settled packing in a box column, settled once per process and reused (settling is
/// the slow part of the bed tests). Large particles (4 mm) below the small ones (3 mm), as the
/// reference study's bed.
inline const particles::ParticleSet& settled_box_bed() {
    static const particles::ParticleSet bed = [] {
        dem::LayeredBedSpec s;
        s.small = {3e-3, 0.02};
        s.large = {4e-3, 0.02};
        s.time_step = 2e-5;
        s.threads = 1;
        s.kinetic_energy_threshold = 1e-10;
        s.insertion = dem::BedInsertion::lattice;  // the start validation.md section 5's figures were measured on
        auto [p, report] = dem::layered_binary_bed(geometry::Column::box(0.03, 0.03, 0.12), s);
        (void)report;
        return p;
    }();
    return bed;
}

/// Keeps every particle where it is: restores positions, zeroes velocities and spins (matched
/// by id, since the DEM may re-sort its arrays), and recomputes the forces. The DEM has no
/// "frozen" flag; this hook after each coupling step makes the next coupling see the packing as
/// it was, at rest.
class Freezer {
public:
    explicit Freezer(const particles::ParticleSet& p) {
        for (std::size_t i = 0; i < p.size(); ++i) home_[p.id[i]] = p.position[i];
    }
    template <class M>
    void restore(M& model) {
        auto& p = model.dem().particles();
        for (std::size_t i = 0; i < p.size(); ++i) {
            p.position[i] = home_.at(p.id[i]);
            p.velocity[i].setZero();
            p.angular_velocity[i].setZero();
        }
        model.dem().refresh(true);
    }

private:
    std::map<std::uint64_t, Vec3> home_;
};

}  // namespace cpl_test
