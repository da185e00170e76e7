#pragma once
#include <grainflow/particles/particle_set.hpp>
#include <concepts>
#include <filesystem>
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

}  // namespace grainflow::analysis
