#pragma once
#include <grainflow/concepts/contact_law.hpp>
#include <grainflow/concepts/rolling_resistance.hpp>
#include <grainflow/core/error.hpp>
#include <grainflow/dem/contact/hertz_mindlin.hpp>
#include <grainflow/dem/neighbor_list.hpp>
#include <grainflow/dem/rolling/rolling.hpp>
#include <grainflow/dem/time_step.hpp>
#include <grainflow/geometry/column.hpp>
#include <grainflow/particles/material.hpp>
#include <grainflow/particles/particle_set.hpp>
#include <chrono>
#include <cmath>
#include <vector>
#ifdef _OPENMP
#include <omp.h>
#endif

namespace grainflow::dem {

struct DemSettings {
    double time_step = 5.0e-6;
    Vec3 gravity = gravity_vector();
    /// Verlet skin; 0 means 0.2 of the smallest diameter. The list is rebuilt when a particle has
    /// moved more than half the skin since the last build.
    double skin = 0.0;
    /// Spatially re-sort the particle arrays (by neighbour cell) at every `sort_every`-th rebuild;
    /// 0 never.
    int sort_every = 1;
    /// OpenMP threads; 0 means omp_get_max_threads().
    int threads = 0;
    /// Stop with run_error when a particle leaves the column or becomes non-finite.
    bool check_particles = true;
};

/// Contact history of one pair: tangential displacement and the rolling model's own history.
template <class Rolling>
struct PairHistory {
    Vec3 shear = Vec3::Zero();
    [[no_unique_address]] typename Rolling::history_type rolling{};
    void flip() {
        shear = -shear;
        rolling.flip();
    }
    void reset() {
        shear.setZero();
        rolling.reset();
    }
};

/// Wall-clock seconds spent in each part of the DEM step.
struct DemTimings {
    double neighbor = 0.0, contact = 0.0, integrate = 0.0;
    std::uint64_t rebuilds = 0;
};

/// Soft-sphere DEM of spheres in a column: velocity Verlet for translation and rotation, contact
/// law and rolling resistance chosen at compile time, Verlet lists with a skin whose contact
/// history survives rebuilds and spatial re-sorting. Forces on particles from outside the DEM
/// (the fluid) are read from `particles().fluid_force` at every step.
template <ContactLaw Law = HertzMindlin, RollingResistance Rolling = rolling::ConstantTorque>
class DemSolver {
public:
    using History = PairHistory<Rolling>;

    DemSolver(particles::ParticleSet particles, particles::SpeciesTable species, geometry::Column column,
              DemSettings settings = {}, Law law = {}, Rolling rolling = {})
        : p_(std::move(particles)), species_(std::move(species)), column_(column), walls_(column.walls()),
          settings_(settings), law_(law), rolling_(rolling) {
        if (p_.empty()) throw error("the DEM needs at least one particle");
        for (std::size_t i = 0; i < p_.size(); ++i) {
            if (p_.species[i] >= species_.size())
                detail::fail("particle {} has species {}, but the species table has {} species", p_.id[i],
                             p_.species[i], species_.size());
            if (!column_.contains(p_.position[i], 0.0))
                detail::fail("particle {} at ({}, {}, {}) lies outside the column ({}); move it inside", p_.id[i],
                             p_.position[i].x(), p_.position[i].y(), p_.position[i].z(), column_.describe());
        }
        rayleigh_ = INFINITY;
        for (std::size_t i = 0; i < p_.size(); ++i)
            rayleigh_ = std::min(rayleigh_, dem::rayleigh_time_step(species_.material(p_.species[i]), p_.radius[i]));
        check_time_step(settings_.time_step, rayleigh_);
        if (settings_.skin <= 0.0) settings_.skin = 0.4 * p_.min_radius();
        require_positive("Verlet skin", settings_.skin);
#ifdef _OPENMP
        threads_ = settings_.threads > 0 ? settings_.threads : omp_get_max_threads();
#else
        threads_ = 1;
#endif
        const geometry::Box3 box = column_.bounding_box();
        grid_ = CellGrid(box.lo, box.hi, 2.0 * p_.max_radius() + settings_.skin);
        wall_history_.assign(p_.size() * walls_.size(), History{});
        rebuild();
        compute_forces();
    }

    // --- state -----------------------------------------------------------------------------
    particles::ParticleSet& particles() { return p_; }
    const particles::ParticleSet& particles() const { return p_; }
    const particles::SpeciesTable& species() const { return species_; }
    const geometry::Column& column() const { return column_; }
    const DemSettings& settings() const { return settings_; }
    double time() const { return time_; }
    std::uint64_t step_count() const { return steps_; }
    double time_step() const { return settings_.time_step; }
    double rayleigh_time_step() const { return rayleigh_; }
    int threads() const { return threads_; }
    const DemTimings& timings() const { return timings_; }
    const VerletList<History>& neighbor_list() const { return list_; }
    const std::vector<History>& wall_history() const { return wall_history_; }

    /// Advances one velocity-Verlet step.
    void step() {
        using clock = std::chrono::steady_clock;
        auto t0 = clock::now();
        const double dt = settings_.time_step;
        const double half = 0.5 * dt;
        const std::size_t n = p_.size();
        double max_move2 = 0.0;
        int bad = 0;
        const double half_skin2 = 0.25 * settings_.skin * settings_.skin;
#pragma omp parallel for num_threads(threads_) schedule(static) reduction(max : max_move2) reduction(| : bad)
        for (std::size_t i = 0; i < n; ++i) {
            p_.velocity[i] += half * p_.inverse_mass[i] * p_.force[i];
            p_.angular_velocity[i] += half * p_.inverse_inertia[i] * p_.torque[i];
            p_.position[i] += dt * p_.velocity[i];
            max_move2 = std::max(max_move2, (p_.position[i] - reference_position_[i]).squaredNorm());
            if (settings_.check_particles)
                bad |= !(p_.position[i].allFinite() && p_.velocity[i].allFinite()) ||
                       !column_.contains(p_.position[i], -p_.radius[i]);
        }
        if (bad) report_bad_particle();
        auto t1 = clock::now();
        timings_.integrate += std::chrono::duration<double>(t1 - t0).count();
        if (max_move2 > half_skin2) rebuild();
        compute_forces();
        auto t2 = clock::now();
#pragma omp parallel for num_threads(threads_) schedule(static)
        for (std::size_t i = 0; i < n; ++i) {
            p_.velocity[i] += half * p_.inverse_mass[i] * p_.force[i];
            p_.angular_velocity[i] += half * p_.inverse_inertia[i] * p_.torque[i];
        }
        timings_.integrate += std::chrono::duration<double>(clock::now() - t2).count();
        time_ += dt;
        ++steps_;
    }

    void run(std::uint64_t steps) {
        for (std::uint64_t s = 0; s < steps; ++s) step();
    }

    /// Recomputes forces and torques at the current state (after the caller changed velocities,
    /// fluid forces or positions). Rebuilds the list first when positions changed.
    void refresh(bool positions_changed = false) {
        if (positions_changed) rebuild();
        compute_forces();
    }

    /// Number of particle–particle contacts (overlap > 0) of each particle, into
    /// particles().coordination_number; returns the mean.
    double update_coordination_numbers() {
        auto& cn = p_.coordination_number;
        std::fill(cn.begin(), cn.end(), 0u);
        std::size_t contacts = 0;
        for_each_contact([&](std::size_t i, std::size_t j, const ContactResult&) {
            ++cn[i];
            ++cn[j];
            ++contacts;
        });
        return p_.empty() ? 0.0 : 2.0 * static_cast<double>(contacts) / static_cast<double>(p_.size());
    }

    /// Calls f(i, j, result) for every touching particle pair with its normal force (history is
    /// not advanced); serial, for analysis.
    template <class F>
    void for_each_contact(F&& f) const {
        for (std::size_t i = 0; i < p_.size(); ++i) {
            for (std::uint32_t k = list_.offsets[i]; k < list_.offsets[i + 1]; ++k) {
                const std::uint32_t j = list_.partners[k];
                ContactGeometry g;
                if (!pair_geometry(i, j, g)) continue;
                f(i, static_cast<std::size_t>(j), law_.normal_force(g, species_.pair(p_.species[i], p_.species[j])));
            }
        }
    }

    /// Largest overlap relative to the smaller radius, over pairs and walls.
    double max_overlap_ratio() const {
        double worst = 0.0;
        for_each_contact([&](std::size_t i, std::size_t j, const ContactResult&) {
            const double d = (p_.position[i] - p_.position[j]).norm();
            worst = std::max(worst, (p_.radius[i] + p_.radius[j] - d) / std::min(p_.radius[i], p_.radius[j]));
        });
        for (std::size_t i = 0; i < p_.size(); ++i) {
            for (const auto& w : walls_.planes) worst = std::max(worst, (p_.radius[i] - w.distance(p_.position[i])) / p_.radius[i]);
            for (const auto& c : walls_.cylinders) {
                const double rho = std::hypot(p_.position[i].x() - c.centre_x, p_.position[i].y() - c.centre_y);
                worst = std::max(worst, (p_.radius[i] - (c.radius - rho)) / p_.radius[i]);
            }
        }
        return worst;
    }

    /// Test hooks: re-order the particles by `old_of_new` (as a spatial sort does) and rebuild;
    /// wipe every contact history and recompute the forces.
    void reorder_for_test(const std::vector<std::uint32_t>& old_of_new) {
        p_.permute(old_of_new);
        permute_wall_history(old_of_new);
        bin_particles();
        list_.rebuild(p_.position, p_.radius, settings_.skin, grid_, cell_of_, cell_start_, members_, old_of_new,
                      threads_);
        prepare_force_buffers();
        reference_position_.assign(p_.position.begin(), p_.position.end());
        recompute_forces();
    }
    void clear_history_for_test() {
        for (auto& h : list_.history) h.reset();
        for (auto& h : wall_history_) h.reset();
        recompute_forces();
    }

    /// Forces and torques at the current positions and velocities with the contact histories as
    /// they are: nothing is advanced.
    void recompute_forces() {
        auto pair_hist = list_.history;
        auto wall_hist = wall_history_;
        const double dt = settings_.time_step;
        settings_.time_step = 0.0;  // xi += vt * 0: the history is read, not advanced
        compute_forces();
        settings_.time_step = dt;
        list_.history = std::move(pair_hist);
        wall_history_ = std::move(wall_hist);
    }

private:

    bool pair_geometry(std::size_t i, std::size_t j, ContactGeometry& g) const {
        const Vec3 d = p_.position[i] - p_.position[j];
        const double rsum = p_.radius[i] + p_.radius[j];
        const double dist2 = d.squaredNorm();
        if (dist2 >= rsum * rsum) return false;
        const double dist = std::sqrt(dist2);
        g.normal = d / dist;
        g.overlap = rsum - dist;
        const double cri = p_.radius[i] - 0.5 * g.overlap, crj = p_.radius[j] - 0.5 * g.overlap;
        g.relative_velocity = p_.velocity[i] - p_.velocity[j] -
                              (cri * p_.angular_velocity[i] + crj * p_.angular_velocity[j]).cross(g.normal);
        g.effective_radius = p_.radius[i] * p_.radius[j] / rsum;
        g.effective_mass = p_.mass[i] * p_.mass[j] / (p_.mass[i] + p_.mass[j]);
        return true;
    }

    void report_bad_particle() const {
        for (std::size_t i = 0; i < p_.size(); ++i) {
            const Vec3& x = p_.position[i];
            if (!(x.allFinite() && p_.velocity[i].allFinite()))
                throw run_error(fmt::format("particle {} became non-finite at step {} (t = {} s): position ({}, {}, {}), "
                                            "velocity ({}, {}, {}); reduce the time step or check the forces",
                                            p_.id[i], steps_, time_, x.x(), x.y(), x.z(), p_.velocity[i].x(),
                                            p_.velocity[i].y(), p_.velocity[i].z()));
            if (!column_.contains(x, -p_.radius[i]))
                throw run_error(fmt::format("particle {} left the column ({}) at step {} (t = {} s): position ({}, {}, {}); "
                                            "a particle passing a wall means the time step is too large or the "
                                            "walls too soft",
                                            p_.id[i], column_.describe(), steps_, time_, x.x(), x.y(), x.z()));
        }
    }

    /// Bins particles into cells, re-sorts them spatially when due, and rebuilds the Verlet list
    /// carrying the contact history over.
    void rebuild() {
        auto t0 = std::chrono::steady_clock::now();
        const std::size_t n = p_.size();
        const bool sort = settings_.sort_every > 0 && (rebuilds_ % settings_.sort_every == 0);
        bin_particles();
        std::vector<std::uint32_t>& old_of_new = order_scratch_;
        old_of_new.clear();
        if (sort) {
            old_of_new.assign(members_.begin(), members_.end());
            p_.permute(old_of_new);
            permute_wall_history(old_of_new);
            bin_particles();  // members are now 0..n-1 in cell order
        }
        list_.rebuild(p_.position, p_.radius, settings_.skin, grid_, cell_of_, cell_start_, members_, old_of_new,
                      threads_);
        reference_position_.assign(p_.position.begin(), p_.position.end());
        prepare_force_buffers();
        ++rebuilds_;
        ++timings_.rebuilds;
        timings_.neighbor += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        (void)n;
    }

    void bin_particles() {
        const std::size_t n = p_.size();
        cell_of_.resize(n);
        cell_start_.assign(grid_.size() + 1, 0);
        for (std::size_t i = 0; i < n; ++i) {
            cell_of_[i] = grid_.cell_of(p_.position[i]);
            ++cell_start_[cell_of_[i] + 1];
        }
        for (std::size_t c = 0; c < grid_.size(); ++c) cell_start_[c + 1] += cell_start_[c];
        members_.resize(n);
        fill_scratch_.assign(cell_start_.begin(), cell_start_.end() - 1);
        for (std::size_t i = 0; i < n; ++i) members_[fill_scratch_[cell_of_[i]]++] = static_cast<std::uint32_t>(i);
    }

    void permute_wall_history(const std::vector<std::uint32_t>& old_of_new) {
        const std::size_t nw = walls_.size();
        if (nw == 0) return;
        std::vector<History> tmp(wall_history_.size());
        for (std::size_t k = 0; k < old_of_new.size(); ++k)
            for (std::size_t w = 0; w < nw; ++w) tmp[k * nw + w] = wall_history_[old_of_new[k] * nw + w];
        wall_history_.swap(tmp);
    }

    /// Each thread owns a contiguous range of particles and writes their forces directly; forces
    /// on partners beyond its range (j > i always) go to a small buffer of that thread, added in
    /// thread order afterwards, so the result does not depend on scheduling.
    void prepare_force_buffers() {
        const std::size_t n = p_.size();
        range_begin_.resize(threads_ + 1);
        spill_end_.resize(threads_);
        for (int t = 0; t <= threads_; ++t) range_begin_[t] = n * t / threads_;
        spill_force_.resize(threads_);
        spill_torque_.resize(threads_);
        for (int t = 0; t < threads_; ++t) {
            std::size_t end = range_begin_[t + 1];
            for (std::size_t i = range_begin_[t]; i < range_begin_[t + 1]; ++i)
                if (list_.offsets[i + 1] > list_.offsets[i]) end = std::max<std::size_t>(end, list_.partners[list_.offsets[i + 1] - 1] + 1);
            spill_end_[t] = end;
            spill_force_[t].resize(end - range_begin_[t + 1]);
            spill_torque_[t].resize(end - range_begin_[t + 1]);
        }
    }

    void compute_forces() {
        auto t0 = std::chrono::steady_clock::now();
        const std::size_t n = p_.size();
        const double dt = settings_.time_step;
        const Vec3 g = settings_.gravity;
        const std::size_t nplanes = walls_.planes.size(), nwalls = walls_.size();
#pragma omp parallel num_threads(threads_)
        {
#ifdef _OPENMP
            const int t = omp_get_thread_num();
#else
            const int t = 0;
#endif
            const std::size_t begin = range_begin_[t], end = range_begin_[t + 1];
            Vec3* spill_f = spill_force_[t].data();
            Vec3* spill_t = spill_torque_[t].data();
            std::fill(spill_force_[t].begin(), spill_force_[t].end(), Vec3::Zero());
            std::fill(spill_torque_[t].begin(), spill_torque_[t].end(), Vec3::Zero());
            for (std::size_t i = begin; i < end; ++i) {
                p_.force[i] = p_.mass[i] * g + p_.fluid_force[i];
                p_.torque[i].setZero();
            }
#pragma omp barrier
            for (std::size_t i = begin; i < end; ++i) {
                const Vec3 xi = p_.position[i];
                const Vec3 vi = p_.velocity[i];
                const Vec3 wi = p_.angular_velocity[i];
                const double ri = p_.radius[i], mi = p_.mass[i];
                const std::uint32_t si = p_.species[i];
                Vec3 fi = Vec3::Zero(), ti = Vec3::Zero();
                for (std::uint32_t k = list_.offsets[i]; k < list_.offsets[i + 1]; ++k) {
                    const std::uint32_t j = list_.partners[k];
                    const Vec3 d = xi - p_.position[j];
                    const double rj = p_.radius[j];
                    const double rsum = ri + rj;
                    const double dist2 = d.squaredNorm();
                    History& h = list_.history[k];
                    if (dist2 >= rsum * rsum) {
                        h.reset();
                        continue;
                    }
                    const double dist = std::sqrt(dist2);
                    ContactGeometry cg;
                    cg.normal = d * (1.0 / dist);
                    cg.overlap = rsum - dist;
                    const double cri = ri - 0.5 * cg.overlap, crj = rj - 0.5 * cg.overlap;
                    const Vec3 wj = p_.angular_velocity[j];
                    cg.relative_velocity = vi - p_.velocity[j] - (cri * wi + crj * wj).cross(cg.normal);
                    cg.effective_radius = ri * rj / rsum;
                    const double mj = p_.mass[j];
                    cg.effective_mass = mi * mj / (mi + mj);
                    const auto& coeff = species_.pair(si, p_.species[j]);
                    const ContactResult res = law_.evaluate(cg, coeff, h.shear, dt);
                    const Vec3 nxf = cg.normal.cross(res.force);
                    RollingGeometry rg{cg.normal, wi - wj, cg.effective_radius, res.normal_elastic,
                                       res.normal_total, res.normal_stiffness, coeff.rolling_friction};
                    const Vec3 tr = rolling_.torque(rg, h.rolling, dt);
                    fi += res.force;
                    ti += tr - cri * nxf;
                    const Vec3 tj = -tr - crj * nxf;
                    if (j < end) {
                        p_.force[j] -= res.force;
                        p_.torque[j] += tj;
                    } else {
                        spill_f[j - end] -= res.force;
                        spill_t[j - end] += tj;
                    }
                }
                // Walls: the same law with the wall's radius and mass infinite.
                History* wh = wall_history_.data() + i * nwalls;
                for (std::size_t w = 0; w < nwalls; ++w) {
                    double gap;
                    Vec3 normal;
                    if (w < nplanes) {
                        const auto& plane = walls_.planes[w];
                        gap = plane.distance(xi);
                        normal = plane.normal;
                    } else {
                        const auto& cyl = walls_.cylinders[w - nplanes];
                        const double dx = xi.x() - cyl.centre_x, dy = xi.y() - cyl.centre_y;
                        const double rho = std::sqrt(dx * dx + dy * dy);
                        gap = cyl.radius - rho;
                        normal = rho > 0.0 ? Vec3(-dx / rho, -dy / rho, 0.0) : Vec3(1.0, 0.0, 0.0);
                    }
                    if (gap >= ri) {
                        wh[w].reset();
                        continue;
                    }
                    ContactGeometry cg;
                    cg.normal = normal;
                    cg.overlap = ri - gap;
                    cg.relative_velocity = vi - (gap * wi).cross(normal);
                    cg.effective_radius = ri;
                    cg.effective_mass = mi;
                    const auto& coeff = species_.wall(si);
                    const ContactResult res = law_.evaluate(cg, coeff, wh[w].shear, dt);
                    RollingGeometry rg{normal, wi, ri, res.normal_elastic, res.normal_total, res.normal_stiffness,
                                       coeff.rolling_friction};
                    fi += res.force;
                    ti += rolling_.torque(rg, wh[w].rolling, dt) - gap * normal.cross(res.force);
                }
                p_.force[i] += fi;
                p_.torque[i] += ti;
            }
#pragma omp barrier
#pragma omp single
            for (int s = 0; s < threads_; ++s) {
                const std::size_t base = range_begin_[s + 1];
                for (std::size_t k = 0; k < spill_force_[s].size(); ++k) {
                    p_.force[base + k] += spill_force_[s][k];
                    p_.torque[base + k] += spill_torque_[s][k];
                }
            }
        }
        timings_.contact += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        (void)n;
    }

    particles::ParticleSet p_;
    particles::SpeciesTable species_;
    geometry::Column column_;
    geometry::Walls walls_;
    DemSettings settings_;
    Law law_;
    Rolling rolling_;
    int threads_ = 1;
    double rayleigh_ = 0.0;
    double time_ = 0.0;
    std::uint64_t steps_ = 0;
    std::uint64_t rebuilds_ = 0;
    DemTimings timings_;

    CellGrid grid_;
    VerletList<History> list_;
    std::vector<History> wall_history_;
    std::vector<Vec3> reference_position_;
    std::vector<std::uint32_t> cell_of_, cell_start_, members_, fill_scratch_, order_scratch_;
    std::vector<std::size_t> range_begin_, spill_end_;
    std::vector<std::vector<Vec3>> spill_force_, spill_torque_;
};

}  // namespace grainflow::dem
