#pragma once
#include <grainflow/core/error.hpp>
#include <grainflow/core/types.hpp>
#include <grainflow/particles/particle_set.hpp>
#include <concepts>
#include <filesystem>
#include <span>
#include <string_view>

namespace grainflow::analysis {

/// Anything that measures and writes its result: a name (also its CSV file stem) and
/// `write_csv(path)` (header line, SI units).
template <class A>
concept Analyser = requires(const A& a, const std::filesystem::path& path) {
    { A::name } -> std::convertible_to<std::string_view>;
    { a.write_csv(path) } -> std::same_as<void>;
};

/// An analyser that observes the particles: `sample(time, particles)` is called every so often by
/// the run loop. It must cost O(N) and allocate nothing per particle; it must not rely on the
/// particle order (the solver re-sorts the arrays; `particles.id` is the stable identity).
template <class A>
concept ParticleAnalyser = Analyser<A> && requires(A& a, double time, const particles::ParticleSet& p) {
    { a.sample(time, p) } -> std::same_as<void>;
};

/// The fluid's forces on the particles, which the particle set does not hold: the force the DEM
/// holds between couplings is the DEM's (DemSolver::external_forces()), its drag part the
/// coupling's (CfdDem::drag_forces()). Views of them, one entry per particle in the particle
/// set's current order:
///
///     analysis::FluidForces forces{model.dem().external_forces(), model.drag_forces()};
///     pdf.sample(t, model.particles(), forces);
///
/// Without a fluid (a DEM alone) `fluid` is the DEM's external forces (zero unless set) and
/// `drag` may be left empty for an analyser that does not read it.
struct FluidForces {
    std::span<const Vec3> fluid;  ///< drag + pressure gradient + buoyancy, as the DEM applies it [N]
    std::span<const Vec3> drag;   ///< the drag part of `fluid` (what the fluid feels) [N]

    /// `fluid`, checked to hold one force per particle (`who` names the analyser in the error).
    std::span<const Vec3> fluid_of(std::size_t particles, std::string_view who) const {
        return checked(fluid, particles, who, "fluid");
    }
    /// `drag`, checked to hold one force per particle.
    std::span<const Vec3> drag_of(std::size_t particles, std::string_view who) const {
        return checked(drag, particles, who, "drag");
    }

private:
    static std::span<const Vec3> checked(std::span<const Vec3> f, std::size_t n, std::string_view who,
                                         std::string_view what) {
        if (f.size() != n)
            grainflow::detail::fail("{}: given {} {} forces for {} particles; give one per particle, in the particle "
                                    "set's order",
                                    who, f.size(), what, n);
        return f;
    }
};

/// An analyser of the fluid's forces on the particles, which the particle set does not hold:
/// `sample(time, particles, forces)` with the forces of every particle in the set's order
/// (FluidForces). The same rules as for a ParticleAnalyser.
template <class A>
concept FluidForceAnalyser =
    Analyser<A> && requires(A& a, double time, const particles::ParticleSet& p, const FluidForces& f) {
        { a.sample(time, p, f) } -> std::same_as<void>;
    };

}  // namespace grainflow::analysis
