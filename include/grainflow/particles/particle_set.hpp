#pragma once
#include <grainflow/core/error.hpp>
#include <grainflow/core/types.hpp>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <span>
#include <vector>

namespace grainflow::particles {

/// Reorders `v`, rows of `row` elements per particle, so that new row k holds old row order[k].
template <class V>
void permute_rows(V& v, std::span<const std::uint32_t> order, std::size_t row = 1) {
    V tmp(v.size());
    for (std::size_t k = 0; k < order.size(); ++k)
        for (std::size_t e = 0; e < row; ++e) tmp[k * row + e] = v[order[k] * row + e];
    v.swap(tmp);
}

/// Spheres as a structure of arrays. Every per-particle array is declared once in
/// `for_each_field`, with its output name, so that re-sorting, output and checkpoints visit the
/// same list and cannot drift from the data.
///
/// Index order is an implementation detail (the solver re-sorts particles spatially); `id` is the
/// stable identity a user refers to.
///
/// The set holds what the DEM integrates and reports; a force from outside the DEM is held by the
/// DEM itself (DemSolver::external_forces()) and the coupling's drag by the coupling
/// (CfdDem::drag_forces()), both in this set's order.
struct ParticleSet {
    std::vector<Vec3> position;
    std::vector<Vec3> velocity;
    std::vector<Vec3> angular_velocity;
    std::vector<Vec3> force;             ///< contact + body force of the current step
    std::vector<Vec3> torque;
    std::vector<double> radius;
    std::vector<double> mass;
    std::vector<double> inverse_mass;
    std::vector<double> inverse_inertia;  ///< 1 / I, I = 2/5 m r^2 for a solid sphere
    std::vector<std::uint32_t> species;
    std::vector<std::uint64_t> id;
    std::vector<std::uint32_t> coordination_number;  ///< particle contacts of the last force evaluation

    std::size_t size() const { return position.size(); }
    bool empty() const { return position.empty(); }

    /// Visits every per-particle array as f(name, vector&). The names are the output names.
    template <class F>
    constexpr void for_each_field(F&& f) {
        f("position", position);
        f("velocity", velocity);
        f("angular_velocity", angular_velocity);
        f("force", force);
        f("torque", torque);
        f("radius", radius);
        f("mass", mass);
        f("inverse_mass", inverse_mass);
        f("inverse_inertia", inverse_inertia);
        f("species", species);
        f("id", id);
        f("coordination_number", coordination_number);
    }
    template <class F>
    void for_each_field(F&& f) const {
        const_cast<ParticleSet*>(this)->for_each_field([&](const char* name, const auto& v) { f(name, v); });
    }

    /// The number of per-particle arrays, at compile time: a copy of the fields listed by hand
    /// elsewhere (the MPI migration record) asserts against it, so a new field cannot be dropped
    /// silently.
    static consteval std::size_t field_count() {
        std::size_t n = 0;
        ParticleSet p;
        p.for_each_field([&n](const char*, auto&) { ++n; });
        return n;
    }

    void reserve(std::size_t n) {
        for_each_field([n](const char*, auto& v) { v.reserve(n); });
    }

    /// Appends a sphere at rest. Returns its index. Throws on a non-physical radius or density.
    std::size_t add(const Vec3& x, double r, double density, std::uint32_t species_index,
                    const Vec3& v = Vec3::Zero(), const Vec3& w = Vec3::Zero()) {
        require_positive("particle radius", r, "Radii are in metres, e.g. 1.5e-3 for a 3 mm bead");
        require_positive("particle density", density, "Densities are in kg/m^3, e.g. 2230 for glass");
        if (!x.allFinite() || !v.allFinite() || !w.allFinite())
            grainflow::detail::fail("particle {} has a non-finite position or velocity ({}, {}, {})", size(), x.x(), x.y(),
                         x.z());
        const double m = density * sphere_volume(r);
        const std::uint64_t next_id = id.empty() ? 0 : id.back() + 1;
        position.push_back(x);
        velocity.push_back(v);
        angular_velocity.push_back(w);
        force.push_back(Vec3::Zero());
        torque.push_back(Vec3::Zero());
        radius.push_back(r);
        mass.push_back(m);
        inverse_mass.push_back(1.0 / m);
        inverse_inertia.push_back(1.0 / (0.4 * m * r * r));
        species.push_back(species_index);
        id.push_back(next_id);
        coordination_number.push_back(0);
        return size() - 1;
    }

    /// Reorders every field so that new index k holds old index order[k].
    void permute(std::span<const std::uint32_t> order) {
        for_each_field([&](const char*, auto& v) { permute_rows(v, order); });
    }

    double total_mass() const { return std::accumulate(mass.begin(), mass.end(), 0.0); }
    double total_volume() const {
        double v = 0.0;
        for (double r : radius) v += sphere_volume(r);
        return v;
    }
    double min_radius() const {
        double r = INFINITY;
        for (double x : radius) r = std::min(r, x);
        return r;
    }
    double max_radius() const {
        double r = 0.0;
        for (double x : radius) r = std::max(r, x);
        return r;
    }
    double kinetic_energy() const { return kinetic_energy(size()); }
    /// Translational plus rotational kinetic energy of particles 0 .. count-1 [J].
    double kinetic_energy(std::size_t count) const {
        double e = 0.0;
        for (std::size_t i = 0; i < count && i < size(); ++i)
            e += 0.5 * mass[i] * velocity[i].squaredNorm() +
                 0.5 / inverse_inertia[i] * angular_velocity[i].squaredNorm();
        return e;
    }
};

}  // namespace grainflow::particles
