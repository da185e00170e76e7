#pragma once
// Where the bed's weight goes: the vertical forces on all particles, per unit cross-section,
// time-averaged over a window.
#include <grainflow/analysis/csv.hpp>
#include <grainflow/concepts/analyser.hpp>
#include <grainflow/core/error.hpp>
#include <grainflow/particles/particle_set.hpp>
#include <cmath>
#include <limits>
#include <span>
#include <string_view>
#include <vector>

namespace grainflow::analysis {

/// The vertical momentum balance of all the particles together (internal contacts cancel):
///
///     d/dt sum m_i v_z,i = sum m_i g_z + F_fluid,z + F_floor,z + F_lid,z + F_side,z
///
/// F_fluid is the fluid's force on the particles (drag, pressure gradient and buoyancy, as the
/// DEM applies it), the wall terms are the walls' contact forces on the particles. Each is kept
/// per sample and reported per unit cross-section A, upwards positive, with buoyancy
/// B = rho_f |g| sum V_i taken out of both the weight and the fluid force:
///
///     W_net  = (|g| sum m_i - B) / A      (the "bed weight" the pressure drop is compared with)
///     F_net  = (F_fluid,z - B) / A         (what the fluid holds up beyond buoyancy)
///     W_net  = F_net + (F_floor + F_lid + F_side) / A - (dP_z/dt) / A + residual
///
/// F_net splits into the drag D_z (sum of the particles' drag forces) and the rest, the force of
/// the dynamic pressure gradient on the particle volumes. The pressure drop inlet-to-surface
/// measures F_net only if the fluid feels the drag the particles feel (discretely, the exchange
/// on the grid and the drag at the particles need not sum alike), no particle sits above the
/// surface and the fluid loses nothing to the walls; this table shows how far each medium is
/// from that.
/// Means over t_start <= t <= t_end; the momentum rate is the change of the total vertical
/// momentum between the window's first and last sample over their time apart.
class VerticalForceBalance {
public:
    static constexpr std::string_view name = "force_balance";

    struct Params {
        double area = 1.0;           ///< column cross-section [m^2]
        double fluid_density = 0.0;  ///< rho_f [kg/m^3]
        double gravity_z = -9.81;    ///< [m/s^2]
        double t_start = 0.0;
        double t_end = INFINITY;
    };

    struct Sample {
        double time = 0.0;
        double weight = 0.0;      ///< |g| sum m_i [N]
        double buoyancy = 0.0;    ///< rho_f |g| sum V_i [N]
        double fluid = 0.0;       ///< F_fluid,z [N]
        double drag = 0.0;        ///< D_z, the drag part of F_fluid,z [N]
        double floor = 0.0, lid = 0.0, side = 0.0;  ///< wall contact forces, z [N]
        double momentum = 0.0;    ///< sum m_i v_z,i [kg m/s]
    };

    /// Window means, each per unit cross-section [Pa]; NaN without samples.
    struct Means {
        double weight_net = NAN, fluid_net = NAN, drag = NAN, floor = NAN, lid = NAN, side = NAN, momentum_rate = NAN;
        double residual = NAN;  ///< fluid_net + floor + lid + side - momentum_rate - weight_net
        std::size_t samples = 0;
    };

    VerticalForceBalance() : VerticalForceBalance(Params{}) {}
    explicit VerticalForceBalance(Params p) : p_(p) {
        require_positive("force balance cross-section area", p.area, "Give the column's cross-section in m^2");
        if (!(p.t_end >= p.t_start))
            grainflow::detail::fail("force balance window [{}, {}] s is empty; give t_start <= t_end", p.t_start,
                                    p.t_end);
    }

    /// Records the balance of the current state: the particles, the fluid's forces on them (the
    /// held fluid force and its drag part; FluidForces) and the walls' vertical forces on them at
    /// the same step.
    void sample(double time, const particles::ParticleSet& p, const FluidForces& forces, double floor_z, double lid_z,
                double side_z) {
        const std::span<const Vec3> fluid = forces.fluid_of(p.size(), name), drag = forces.drag_of(p.size(), name);
        Sample s;
        s.time = time;
        const double g = std::abs(p_.gravity_z);
        double volume = 0.0;
        for (std::size_t i = 0; i < p.size(); ++i) {
            s.weight += g * p.mass[i];
            volume += sphere_volume(p.radius[i]);
            s.fluid += fluid[i].z();
            s.drag += drag[i].z();
            s.momentum += p.mass[i] * p.velocity[i].z();
        }
        s.buoyancy = p_.fluid_density * g * volume;
        s.floor = floor_z;
        s.lid = lid_z;
        s.side = side_z;
        samples_.push_back(s);
    }

    Means means() const {
        Means m;
        double w = 0, f = 0, d = 0, fl = 0, li = 0, si = 0;
        const Sample* first = nullptr;
        const Sample* last = nullptr;
        for (const auto& s : samples_) {
            if (s.time < p_.t_start - 1e-12 || s.time > p_.t_end + 1e-12) continue;
            if (!first) first = &s;
            last = &s;
            w += s.weight - s.buoyancy;
            f += s.fluid - s.buoyancy;
            d += s.drag;
            fl += s.floor;
            li += s.lid;
            si += s.side;
            ++m.samples;
        }
        if (m.samples == 0) return m;
        const double k = 1.0 / (static_cast<double>(m.samples) * p_.area);
        m.weight_net = w * k;
        m.fluid_net = f * k;
        m.drag = d * k;
        m.floor = fl * k;
        m.lid = li * k;
        m.side = si * k;
        m.momentum_rate =
            last->time > first->time ? (last->momentum - first->momentum) / (last->time - first->time) / p_.area : 0.0;
        m.residual = m.fluid_net + m.floor + m.lid + m.side - m.momentum_rate - m.weight_net;
        return m;
    }

    const std::vector<Sample>& samples() const { return samples_; }
    const Params& params() const { return p_; }

    /// The whole series, per unit cross-section [Pa] (momentum rate is not per sample).
    void write_csv(const std::filesystem::path& path) const {
        detail::CsvFile f(path, "time_s,weight_net_pa,fluid_net_pa,drag_pa,floor_pa,lid_pa,side_wall_pa,momentum_per_area_kg_m_s");
        const double k = 1.0 / p_.area;
        for (const auto& s : samples_)
            f << s.time << ',' << (s.weight - s.buoyancy) * k << ',' << (s.fluid - s.buoyancy) * k << ',' << s.drag * k << ',' << s.floor * k
              << ',' << s.lid * k << ',' << s.side * k << ',' << s.momentum * k << '\n';
        f.close();
    }

    /// Restart state (core/state.hpp): the samples, one column per field.
    template <class V>
    void visit_state(V&& v) {
        constexpr int n_cols = 9;
        static constexpr const char* names[n_cols] = {"time", "weight", "buoyancy", "fluid", "drag",
                                                      "floor", "lid",    "side",     "momentum"};
        std::vector<double> cols[n_cols];
        for (const auto& s : samples_) {
            const double x[n_cols] = {s.time, s.weight, s.buoyancy, s.fluid, s.drag, s.floor, s.lid, s.side, s.momentum};
            for (int c = 0; c < n_cols; ++c) cols[c].push_back(x[c]);
        }
        for (int c = 0; c < n_cols; ++c) v(names[c], cols[c]);
        const std::size_t n = cols[0].size();
        for (int c = 1; c < n_cols; ++c)
            if (cols[c].size() != n)
                grainflow::detail::fail("force balance: the checkpoint's columns differ in length ({} against {})",
                                        cols[c].size(), n);
        samples_.assign(n, Sample{});
        for (std::size_t i = 0; i < n; ++i)
            samples_[i] = {cols[0][i], cols[1][i], cols[2][i], cols[3][i], cols[4][i],
                           cols[5][i], cols[6][i], cols[7][i], cols[8][i]};
    }

private:
    Params p_;
    std::vector<Sample> samples_;
};

}  // namespace grainflow::analysis
