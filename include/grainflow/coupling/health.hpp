#pragma once
// Run health: the checks a long coupled run makes after every coupling step, so that nothing goes
// silently wrong for hours. Each is one pass over the particles, the Verlet list or the cells:
// together about 1 % of a coupling step of the reference bed (bench_cfd_dem prints the figure).
//
//   coupling::RunHealth health;            // limits: HealthLimits
//   const auto& report = health.check(model);   // throws run_error naming the culprit
#include <grainflow/core/error.hpp>
#include <grainflow/dem/dem_solver.hpp>
#include <grainflow/fluid/grid.hpp>
#include <cmath>
#include <cstdio>
#include <span>
#include <string>
#include <vector>

namespace grainflow::coupling {

/// Where a run warns and where it stops.
struct HealthLimits {
    double overlap_warning = 0.05;  ///< max overlap / smaller radius: warn above
    double overlap_stop = 0.20;     ///< ... stop above
    double courant_stop = 1.0;      ///< fluid Courant number of the last (sub-)step: stop above
    double mass_balance_warning = 1e-6;  ///< |inflow - outflow - storage| / flow: warn above
    double mass_balance_stop = 1e-3;     ///< ... stop above
    /// A packed layer held against the lid (a gas bed lifted as a plug at start-up): warn when the
    /// top cell layer's solids fraction stays above this for longer than `lid_hold_time` [s].
    double lid_solids_warning = 0.3;
    double lid_hold_time = 0.1;

    void validate() const {
        require_in_range("overlap warning level", overlap_warning, 0.0, 1.0, true);
        require_in_range("overlap stop level", overlap_stop, overlap_warning, 1.0);
        require_positive("Courant stop level", courant_stop);
        require_in_range("mass balance warning level", mass_balance_warning, 0.0, 1.0, true);
        require_in_range("mass balance stop level", mass_balance_stop, mass_balance_warning, 1.0);
        require_in_range("lid solids-fraction warning level", lid_solids_warning, 0.0, 1.0, true);
        require_in_range("lid hold time", lid_hold_time, 0.0, 1e6);
    }
};

/// The measures of the last check.
struct HealthReport {
    double time = 0.0;
    dem::OverlapReport overlap;
    double max_courant = 0.0;
    double dt_over_rayleigh = 0.0;
    double mass_imbalance = 0.0;  ///< relative to the through-flow (or u_max times the open cross-section)
    double top_layer_solids_fraction = 0.0;  ///< 1 - af, open-volume mean over the top cell layer
    std::size_t warnings = 0;     ///< warnings so far in the run
};

/// Checks the coupled model's state: non-finite values (which particle or cell, which field),
/// particles outside the column (ids), the largest overlap, the fluid Courant number,
/// dt_DEM / dt_Rayleigh, the fluid's mass balance and a layer held against the lid. A failed check throws run_error whose
/// message names the culprit and what to change; warnings go to stderr, once per kind.
class RunHealth {
public:
    explicit RunHealth(HealthLimits limits = {}) : limits_(limits) { limits_.validate(); }

    const HealthLimits& limits() const { return limits_; }
    const HealthReport& last() const { return report_; }

    template <class Model>
    const HealthReport& check(const Model& model) {
        const auto& dem = model.dem();
        const auto& p = dem.particles();
        report_.time = model.time();
        check_particles(p, dem);
        check_fluid(model.fluid().grid(), model.fluid().fields());

        report_.dt_over_rayleigh = dem.time_step() / dem.rayleigh_time_step();
        if (!(report_.dt_over_rayleigh <= 1.0))
            stop("the DEM time step {:.4g} s is above the Rayleigh limit {:.4g} s (ratio {:.3g}); give a step "
                 "below {:.3g} s (--dt-dem)",
                 dem.time_step(), dem.rayleigh_time_step(), report_.dt_over_rayleigh, 0.2 * dem.rayleigh_time_step());

        report_.overlap = dem.worst_overlap();
        const auto& o = report_.overlap;
        const std::string between = o.wall >= 0 ? fmt::format("particle {} and wall {}", o.id_i, o.wall)
                                                : fmt::format("particles {} and {}", o.id_i, o.id_j);
        if (o.ratio > limits_.overlap_stop)
            stop("the overlap of {} is {:.1f} % of the smaller radius at t = {:.6g} s (stop above {:.0f} %): the "
                 "contacts are too soft or the step too large; raise --youngs-modulus or reduce --dt-dem",
                 between, 100.0 * o.ratio, report_.time, 100.0 * limits_.overlap_stop);
        if (o.ratio > limits_.overlap_warning)
            warn(warned_overlap_, "the overlap of {} is {:.1f} % of the smaller radius at t = {:.6g} s (above {:.0f} %); "
                                  "results depend on the contact stiffness",
                 between, 100.0 * o.ratio, report_.time, 100.0 * limits_.overlap_warning);

        const auto& fs = model.fluid().last_stats();
        report_.max_courant = fs.max_courant;
        if (fs.max_courant > limits_.courant_stop)
            stop("the fluid Courant number is {:.3g} at t = {:.6g} s (stop above {}): reduce the CFD time step "
                 "(--coupling-interval or --dt-dem)",
                 fs.max_courant, report_.time, limits_.courant_stop);

        // Against the larger of the through-flow and the flux of the fastest fluid velocity over
        // the open cross-section, so that a bed at Us = 0 is not judged by round-off.
        const double flow = std::max({std::abs(fs.inlet_flux), std::abs(fs.outlet_flux),
                                      fs.reference_velocity * model.fluid().grid().open_cross_section()});
        report_.mass_imbalance = flow > 0.0 ? std::abs(fs.inlet_flux - fs.outlet_flux - fs.storage_rate) / flow : 0.0;
        if (!(report_.mass_imbalance <= limits_.mass_balance_stop))
            stop("the fluid's mass balance is off by {:.3g} of the inflow at t = {:.6g} s (inflow {:.6g}, outflow {:.6g}, "
                 "storage {:.6g} m3/s; stop above {:.3g}): the pressure solver did not converge; tighten "
                 "PisoSettings::pressure_tolerance or reduce the CFD time step",
                 report_.mass_imbalance, report_.time, fs.inlet_flux, fs.outlet_flux, fs.storage_rate,
                 limits_.mass_balance_stop);
        if (report_.mass_imbalance > limits_.mass_balance_warning)
            warn(warned_mass_, "the fluid's mass balance is off by {:.3g} of the inflow at t = {:.6g} s",
                 report_.mass_imbalance, report_.time);
        check_lid(model.fluid().grid(), model.fluid().fields(), p);
        return report_;
    }

private:
    /// The top cell layer's solids fraction; the warning names when the layer formed and the
    /// particle mass in it.
    template <class Fields>
    void check_lid(const fluid::Grid& grid, const Fields& f, const particles::ParticleSet& p) {
        const int k = grid.nz() - 1;
        double solid = 0.0, open = 0.0;
        for (int j = 0; j < grid.ny(); ++j)
            for (int i = 0; i < grid.nx(); ++i) {
                const auto c = grid.index(i, j, k);
                const double v = grid.open_volume(c);
                solid += (1.0 - f.void_fraction[static_cast<std::size_t>(c)]) * v;
                open += v;
            }
        report_.top_layer_solids_fraction = open > 0.0 ? solid / open : 0.0;
        if (report_.top_layer_solids_fraction <= limits_.lid_solids_warning) {
            lid_since_ = -1.0;
            return;
        }
        if (lid_since_ < 0.0) lid_since_ = report_.time;
        if (warned_lid_ || report_.time - lid_since_ <= limits_.lid_hold_time) return;
        const double z_layer = grid.origin().z() + k * grid.dz();
        double held = 0.0, total = 0.0;
        for (std::size_t i = 0; i < p.size(); ++i) {
            total += p.mass[i];
            if (p.position[i].z() >= z_layer) held += p.mass[i];
        }
        warn(warned_lid_,
             "a packed layer is held against the lid: the top cell layer's solids fraction has been above {} since "
             "t = {:.4g} s (now {:.3f} at t = {:.4g} s), holding {:.4g} kg ({:.1f} % of the particles' mass); the bed "
             "was lifted as a plug: a longer inlet ramp (--ramp-time) lets it bubble instead",
             limits_.lid_solids_warning, lid_since_, report_.top_layer_solids_fraction, report_.time, held,
             total > 0.0 ? 100.0 * held / total : 0.0);
    }

    template <class Dem>
    void check_particles(const particles::ParticleSet& p, const Dem& dem) const {
        const std::size_t n = p.size();
        const std::span<const Vec3> fluid_force = dem.external_forces();  // held by the DEM, the particles' order
        bool bad = !(all_finite(p.position) && all_finite(p.velocity) && all_finite(p.angular_velocity) &&
                     all_finite(fluid_force) && all_finite(p.force));
        if (!bad) {
            int outside = 0;
#pragma omp parallel for schedule(static) reduction(| : outside) num_threads(dem.threads())
            for (std::size_t i = 0; i < n; ++i) outside |= !dem.column().contains(p.position[i], -p.radius[i]);
            bad = outside;
        }
        if (!bad) return;
        for (std::size_t i = 0; i < n; ++i) {
            const Vec3& x = p.position[i];
            const char* field = !x.allFinite()                      ? "position"
                                : !p.velocity[i].allFinite()        ? "velocity"
                                : !p.angular_velocity[i].allFinite() ? "angular velocity"
                                : !fluid_force[i].allFinite()       ? "fluid force"
                                : !p.force[i].allFinite()           ? "force"
                                                                    : nullptr;
            if (field)
                stop("particle {} has a non-finite {} at t = {:.6g} s (position ({}, {}, {})); a NaN in the fluid force "
                     "points at the fluid fields or the drag, one in the force at the contacts: reduce the time step",
                     p.id[i], field, report_.time, x.x(), x.y(), x.z());
            if (!dem.column().contains(x, -p.radius[i]))
                stop("particle {} is outside the column ({}) at t = {:.6g} s: position ({}, {}, {}); a particle passing "
                     "a wall means the time step is too large or the walls too soft (--dt-dem, --youngs-modulus)",
                     p.id[i], dem.column().describe(), report_.time, x.x(), x.y(), x.z());
        }
    }

    template <class Fields>
    void check_fluid(const fluid::Grid& grid, const Fields& f) const {
        const auto cell_field = [&](const char* name, const auto& v) {
            const std::size_t bad = first_non_finite(v);
            if (bad == v.size()) return;
            const auto [i, j, k] = grid.ijk(static_cast<Index>(bad));
            stop("the fluid's {} is non-finite in cell ({}, {}, {}) at t = {:.6g} s; check the fluid time step (Courant "
                 "number) and the void fraction near the particles there",
                 name, i, j, k, report_.time);
        };
        const auto face_field = [&](const char* name, int axis, const auto& v) {
            const std::size_t bad = first_non_finite(v);
            if (bad == v.size()) return;
            const auto [i, j, k] = grid.face_ijk(axis, static_cast<Index>(bad));
            stop("the fluid velocity {} is non-finite on the face ({}, {}, {}) at t = {:.6g} s; reduce the CFD time "
                 "step (--coupling-interval or --dt-dem)",
                 name, i, j, k, report_.time);
        };
        cell_field("void fraction", f.void_fraction);
        cell_field("pressure", f.pressure);
        cell_field("exchange coefficient K", f.exchange_coefficient);
        cell_field("exchange source", f.exchange_source);
        face_field("u", 0, f.u);
        face_field("v", 1, f.v);
        face_field("w", 2, f.w);
    }

    /// x - x is 0 for a finite x and NaN otherwise, and a sum holding a NaN stays NaN: one
    /// vectorized pass decides; only a failed one looks for the culprit.
    static bool all_finite(std::span<const double> v) {
        double acc = 0.0;
#pragma omp simd reduction(+ : acc)
        for (std::size_t i = 0; i < v.size(); ++i) acc += v[i] - v[i];
        return acc == 0.0;
    }
    static bool all_finite(const std::vector<double>& v) { return all_finite(std::span<const double>(v)); }
    static bool all_finite(std::span<const Vec3> v) {
        static_assert(sizeof(Vec3) == 3 * sizeof(double));
        return v.empty() || all_finite(std::span<const double>(v.data()->data(), 3 * v.size()));
    }
    template <class T>
    static std::size_t first_non_finite(const std::vector<T>& v) {
        if (all_finite(v)) return v.size();
        for (std::size_t c = 0; c < v.size(); ++c)
            if (!finite(v[c])) return c;
        return v.size();
    }
    static bool finite(double x) { return std::isfinite(x); }
    static bool finite(const Vec3& x) { return x.allFinite(); }

    template <class... Args>
    [[noreturn]] static void stop(fmt::format_string<Args...> f, Args&&... args) {
        throw run_error(fmt::format(f, std::forward<Args>(args)...));
    }
    template <class... Args>
    void warn(bool& once, fmt::format_string<Args...> f, Args&&... args) {
        ++report_.warnings;
        if (once) return;
        once = true;
        std::fprintf(stderr, "grainflow warning: %s (reported once)\n", fmt::format(f, std::forward<Args>(args)...).c_str());
    }

    HealthLimits limits_;
    HealthReport report_;
    bool warned_overlap_ = false, warned_mass_ = false, warned_lid_ = false;
    double lid_since_ = -1.0;  ///< time the top layer went above the warning level; < 0: it is not
};

}  // namespace grainflow::coupling
