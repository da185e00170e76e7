#pragma once
#include <grainflow/core/error.hpp>
#include <grainflow/core/types.hpp>
#include <algorithm>
#include <cmath>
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

/// Coefficients of one interacting pair (particle-particle or particle-wall), precomputed so the
/// contact kernel does no mixing. Hertz-Mindlin: 1/E* = (1-nu1^2)/E1 + (1-nu2^2)/E2,
/// 1/G* = 2(2-nu1)(1+nu1)/E1 + 2(2-nu2)(1+nu2)/E2, beta = ln e / sqrt(ln^2 e + pi^2).
struct PairCoefficients {
    double effective_youngs = 0.0;  ///< E*
    double effective_shear = 0.0;   ///< G*
    double damping_beta = 0.0;      ///< beta(e), <= 0
    double restitution = 1.0;
    double friction = 0.0;
    double rolling_friction = 0.0;
    // Derived, so the contact kernel takes no square root it need not:
    double sqrt_2e = 0.0;  ///< sqrt(2 E*)
    double sqrt_8g = 0.0;  ///< sqrt(8 G*)
    double damping = 0.0;  ///< -2 sqrt(5/6) beta, >= 0

    bool operator==(const PairCoefficients&) const = default;

    void update_derived() {
        sqrt_2e = std::sqrt(2.0 * effective_youngs);
        sqrt_8g = std::sqrt(8.0 * effective_shear);
        damping = -2.0 * 0.91287092917527685576 * damping_beta;
    }
};

inline double damping_beta(double restitution) {
    const double l = std::log(restitution);
    return l / std::sqrt(l * l + pi * pi);
}

/// Pair coefficients of two materials; `b == nullptr` means a rigid wall of material `wall`
/// (walls are given the same elastic properties as the particle by default, as in LIGGGHTS input
/// decks where the wall is a type of the same material).
inline PairCoefficients mix(const Material& a, const Material& b) {
    PairCoefficients c;
    c.effective_youngs = 1.0 / ((1.0 - a.poisson_ratio * a.poisson_ratio) / a.youngs_modulus +
                                (1.0 - b.poisson_ratio * b.poisson_ratio) / b.youngs_modulus);
    c.effective_shear = 1.0 / (2.0 * (2.0 - a.poisson_ratio) * (1.0 + a.poisson_ratio) / a.youngs_modulus +
                               2.0 * (2.0 - b.poisson_ratio) * (1.0 + b.poisson_ratio) / b.youngs_modulus);
    // Dissipation coefficients of unlike materials: the mean, as a pair value is all LIGGGHTS has.
    c.restitution = 0.5 * (a.restitution + b.restitution);
    c.friction = 0.5 * (a.friction + b.friction);
    c.rolling_friction = 0.5 * (a.rolling_friction + b.rolling_friction);
    c.damping_beta = damping_beta(c.restitution);
    c.update_derived();
    return c;
}

/// Species table: one material per species, per-pair coefficients for every pair and for every
/// species against the walls. Pair values can be overridden (restitution, friction) as a LIGGGHTS
/// `peratomtypepair` matrix does.
class SpeciesTable {
public:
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
    const PairCoefficients& pair(std::size_t a, std::size_t b) const { return pairs_[a * size() + b]; }
    const PairCoefficients& wall(std::size_t a) const { return walls_[a]; }
    /// True when every particle pair has the same coefficients (one material, or species that
    /// differ only in size): the contact kernel then holds them in registers instead of
    /// looking them up for each contact.
    bool uniform_pairs() const { return uniform_pairs_; }
    /// The same for the particle–wall coefficients of every species.
    bool uniform_walls() const { return uniform_walls_; }

    /// Overrides restitution and friction of one pair (both orders).
    void set_pair(std::size_t a, std::size_t b, double restitution, double friction, double rolling_friction) {
        require_in_range("pair coefficient of restitution", restitution, 0.0, 1.0, true);
        for (auto* c : {&pairs_[a * size() + b], &pairs_[b * size() + a]}) {
            c->restitution = restitution;
            c->damping_beta = damping_beta(restitution);
            c->friction = friction;
            c->rolling_friction = rolling_friction;
            c->update_derived();
        }
        update_uniform();
    }

private:
    void rebuild() {
        const std::size_t n = size();
        pairs_.assign(n * n, {});
        walls_.assign(n, {});
        for (std::size_t a = 0; a < n; ++a) {
            for (std::size_t b = 0; b < n; ++b) pairs_[a * n + b] = mix(materials_[a], materials_[b]);
            walls_[a] = mix(materials_[a], wall_);
        }
        update_uniform();
    }
    void update_uniform() {
        uniform_pairs_ = std::all_of(pairs_.begin(), pairs_.end(), [&](const PairCoefficients& c) { return c == pairs_[0]; });
        uniform_walls_ = std::all_of(walls_.begin(), walls_.end(), [&](const PairCoefficients& c) { return c == walls_[0]; });
    }
    std::vector<Material> materials_;
    Material wall_{};
    std::vector<PairCoefficients> pairs_;
    std::vector<PairCoefficients> walls_;
    bool uniform_pairs_ = true;
    bool uniform_walls_ = true;
};

}  // namespace grainflow::particles
