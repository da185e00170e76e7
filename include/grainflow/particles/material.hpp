#pragma once
#include <grainflow/core/error.hpp>
#include <grainflow/core/types.hpp>
#include <algorithm>
#include <concepts>
#include <cstdint>
#include <vector>

namespace grainflow::particles {

/// Solid material of one species. Defaults are the reference study's glass beads.
struct Material {
    double density = 2230.0;
    double youngs_modulus = 1.0e7;
    double poisson_ratio = 0.3;
    double restitution = 0.6;
    double friction = 0.3;          ///< sliding (Coulomb) friction coefficient mu_s
    double rolling_friction = 0.002;  ///< rolling friction coefficient mu_r

    double shear_modulus() const { return youngs_modulus / (2.0 * (1.0 + poisson_ratio)); }

    void validate(std::string_view who = "material") const {
        require_positive(fmt::format("{} density", who), density, "Give the solid density in kg/m^3");
        require_positive(fmt::format("{} Young's modulus", who), youngs_modulus, "Give E in Pa");
        require_in_range(fmt::format("{} Poisson ratio", who), poisson_ratio, -1.0, 0.5, true);
        require_in_range(fmt::format("{} coefficient of restitution", who), restitution, 0.0, 1.0, true,
                         "e must be > 0 (e = 0 has no finite damping) and at most 1");
        require_in_range(fmt::format("{} friction coefficient", who), friction, 0.0, 1e6);
        require_in_range(fmt::format("{} rolling friction coefficient", who), rolling_friction, 0.0, 1e6);
    }
};

/// Coefficients of one interacting pair, of whatever shape a contact model gives them: a type
/// that mixes them from the two materials (`C::mix(a, b)`; a rigid wall is the second material)
/// and compares equal when two pairs interact alike. A mixing rule must give back a property
/// when both materials have the same value of it (the mean does): a pair override below relies
/// on it.
template <class C>
concept MixedCoefficients = std::equality_comparable<C> && requires(const Material& a, const Material& b) {
    { C::mix(a, b) } -> std::same_as<C>;
};

/// Species table: one material per species, per-pair coefficients for every pair and for every
/// species against the walls, mixed by the contact model's rules (`Coefficients`). Pair values
/// can be overridden (restitution, friction, rolling friction) as a LIGGGHTS `peratomtypepair`
/// matrix does.
template <MixedCoefficients Coefficients>
class SpeciesTable {
public:
    using coefficients_type = Coefficients;

    SpeciesTable() = default;
    explicit SpeciesTable(std::vector<Material> species, Material wall = Material{})
        : materials_(std::move(species)), wall_(wall) {
        if (materials_.empty()) throw error("a species table needs at least one species");
        for (std::size_t s = 0; s < materials_.size(); ++s) materials_[s].validate(fmt::format("species {}", s));
        wall_.validate("wall");
        rebuild();
    }

    std::size_t size() const { return materials_.size(); }
    const Material& material(std::size_t s) const { return materials_[s]; }
    const Material& wall_material() const { return wall_; }
    const Coefficients& pair(std::size_t a, std::size_t b) const { return pairs_[a * size() + b]; }
    const Coefficients& wall(std::size_t a) const { return walls_[a]; }
    /// True when every particle pair has the same coefficients (one material, or species that
    /// differ only in size): the contact kernel then holds them in registers instead of
    /// looking them up for each contact.
    bool uniform_pairs() const { return uniform_pairs_; }
    /// The same for the particle–wall coefficients of every species.
    bool uniform_walls() const { return uniform_walls_; }

    /// Overrides restitution, friction and rolling friction of one pair (both orders): the pair
    /// gets the coefficients of two materials that have these values and are otherwise
    /// species a and b, so every part of the model derives what it needs from them.
    void set_pair(std::size_t a, std::size_t b, double restitution, double friction, double rolling_friction) {
        require_in_range("pair coefficient of restitution", restitution, 0.0, 1.0, true);
        Material ma = materials_[a], mb = materials_[b];
        for (Material* m : {&ma, &mb}) {
            m->restitution = restitution;
            m->friction = friction;
            m->rolling_friction = rolling_friction;
        }
        const Coefficients c = Coefficients::mix(ma, mb);
        pairs_[a * size() + b] = c;
        pairs_[b * size() + a] = c;
        update_uniform();
    }

private:
    void rebuild() {
        const std::size_t n = size();
        pairs_.assign(n * n, {});
        walls_.assign(n, {});
        for (std::size_t a = 0; a < n; ++a) {
            for (std::size_t b = 0; b < n; ++b) pairs_[a * n + b] = Coefficients::mix(materials_[a], materials_[b]);
            walls_[a] = Coefficients::mix(materials_[a], wall_);
        }
        update_uniform();
    }
    void update_uniform() {
        uniform_pairs_ = std::all_of(pairs_.begin(), pairs_.end(), [&](const Coefficients& c) { return c == pairs_[0]; });
        uniform_walls_ = std::all_of(walls_.begin(), walls_.end(), [&](const Coefficients& c) { return c == walls_[0]; });
    }
    std::vector<Material> materials_;
    Material wall_{};
    std::vector<Coefficients> pairs_;
    std::vector<Coefficients> walls_;
    bool uniform_pairs_ = true;
    bool uniform_walls_ = true;
};

}  // namespace grainflow::particles
