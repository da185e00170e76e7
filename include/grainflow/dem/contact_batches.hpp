#pragma once
// Contact batches of the DEM, templated on the model (contact law and rolling resistance): a
// thread gathers the touching pairs and wall contacts of its particles into fixed-size batches,
// evaluates each batch in one vectorizable loop, and accumulates the forces and torques into the
// loads (load_accumulation.hpp) while it stores the contacts' histories back. It owns the contact
// histories' per-contact type (PairHistory) and the kernels; no virtual call, std::function or
// allocation per contact.
#include <grainflow/concepts/contact_law.hpp>
#include <grainflow/concepts/rolling_resistance.hpp>
#include <grainflow/dem/load_accumulation.hpp>
#include <grainflow/dem/neighbor_search.hpp>
#include <grainflow/dem/rolling/rolling.hpp>
#include <grainflow/dem/species.hpp>
#include <grainflow/geometry/walls.hpp>
#include <grainflow/particles/material.hpp>
#include <grainflow/particles/particle_set.hpp>
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <memory>
#include <type_traits>
#include <vector>

namespace grainflow::dem {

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

/// Whether a force evaluation advances the contact histories over the step (a DEM step), or
/// reads them as they are, with the history's increment over a step of 0, and leaves them
/// untouched (the forces of a state, for analysis and tests).
enum class HistoryMode { advance, hold };

/// What one force evaluation reads and writes besides the batches: the particles, their species'
/// coefficients, the walls, the candidate contacts with their histories, and the loads.
template <class History, class Species>
struct ContactInputs {
    const particles::ParticleSet& particles;
    const Species& species;
    const geometry::Walls& walls;
    NeighborSearch<History>& search;
    ParticleLoad* load;
    double time_step;
};

/// The batch kernels of one contact model, and a batch of pairs and one of wall contacts per
/// thread, reused from step to step.
template <ContactLaw Law, RollingResistance Rolling>
class ContactBatches {
public:
    using History = PairHistory<Rolling>;
    using Coefficients = PairCoefficientsOf<Law, Rolling>;
    using Species = particles::SpeciesTable<Coefficients>;
    using Inputs = ContactInputs<History, Species>;
    static constexpr bool rolling_has_history =
        !std::is_same_v<typename Rolling::history_type, rolling::NoHistory>;

    ContactBatches() = default;
    ContactBatches(Law law, Rolling rolling) : law_(law), rolling_(rolling) {}
    const Law& law() const { return law_; }
    const Rolling& rolling() const { return rolling_; }

    /// A batch of each kind for each of `threads` threads (before a parallel evaluation).
    void reserve(int threads) {
        while (batches_.size() < static_cast<std::size_t>(threads)) batches_.push_back(std::make_unique<ContactBatch>());
        while (wall_batches_.size() < static_cast<std::size_t>(threads))
            wall_batches_.push_back(std::make_unique<WallBatch>());
    }

    /// Vertical contact force [N] that wall w exerted on the particles at the last evaluation,
    /// summed over the batches of `threads` threads in thread order.
    double wall_force_z(std::size_t w, int threads) const {
        double f = 0.0;
        for (std::size_t t = 0; t < wall_batches_.size() && t < static_cast<std::size_t>(threads); ++t)
            f += wall_batches_[t]->force_z[w];
        return f;
    }

    /// Thread t's share of a force evaluation: every touching pair (i, j) with i in [begin, end)
    /// and every touching wall contact of those particles, added to the loads, loads on partners
    /// at or beyond `end` to `spill` (entry k for particle end + k). With HistoryMode::hold the
    /// histories are read with a step of 0 and not written.
    template <HistoryMode Mode>
    void evaluate(int t, std::size_t begin, std::size_t end, ParticleLoad* spill, const Inputs& in) {
        const auto& p = in.particles;
        ContactBatch& b = *batches_[static_cast<std::size_t>(t)];
        WallBatch& wb = *wall_batches_[static_cast<std::size_t>(t)];
        wb.force_z.fill(0.0);
        // Array pointers held in locals: the batch's stores could otherwise alias them, and
        // the compiler would reload them (and the history just written) for every pair.
        const double* pos = p.position.data()->data();
        const double* rad = p.radius.data();
        const std::uint32_t* offsets = in.search.list().offsets.data();
        const std::uint32_t* partners = in.search.list().partners.data();
        History* hist = in.search.list().history.data();
        std::size_t count = 0;  // a local, not b.size: no store-to-load chain between pairs
        const std::uint32_t* wall_mask = in.search.wall_mask().data();
        for (std::size_t i = begin; i < end; ++i) {
            // The wall histories of the few particles near a wall are scattered through a
            // large array: fetch them a few particles ahead.
            constexpr std::size_t wall_lookahead = 8;
            if (i + wall_lookahead < end && wall_mask[i + wall_lookahead])
                GRAINFLOW_PREFETCH_FOR_WRITE(wall_histories_of(in, i + wall_lookahead));
            const double xi = pos[3 * i], yi = pos[3 * i + 1], zi = pos[3 * i + 2];
            const double ri = rad[i];
            // In chunks of a batch: a particle far larger than its neighbours can have more
            // candidates than a batch holds (one chunk for the beads of the study).
            for (std::uint32_t first = offsets[i], last_all = offsets[i + 1]; first < last_all;) {
                const std::uint32_t last =
                    std::min<std::uint32_t>(last_all, first + static_cast<std::uint32_t>(ContactBatch::capacity));
                if (count + (last - first) > ContactBatch::capacity) {
                    flush_batch<Mode>(b, count, end, spill, in);
                    count = 0;
                }
                for (std::uint32_t k = first; k < last; ++k) {
                    // Branch-free: every candidate is written at the batch's end, and the end
                    // moves on only for a touching pair (touching or not is a coin toss for
                    // the branch predictor in a dense bed).
                    const std::uint32_t j = partners[k];
                    const double dx = xi - pos[3 * j], dy = yi - pos[3 * j + 1], dz = zi - pos[3 * j + 2];
                    const double rsum = ri + rad[j];
                    const double dist2 = dx * dx + dy * dy + dz * dz;
                    const bool touching = dist2 < rsum * rsum;
                    const std::size_t c = count;
                    b.i[c] = static_cast<std::uint32_t>(i);
                    b.j[c] = j;
                    b.k[c] = k;
                    b.dx[c] = dx;
                    b.dy[c] = dy;
                    b.dz[c] = dz;
                    b.template put<Mode>(c, hist[k], touching);  // a separated pair forgets its history
                    count += touching;
                }
                first = last;
            }
            if (wall_mask[i]) gather_wall_contacts<Mode>(i, wb, in);
        }
        flush_batch<Mode>(b, count, end, spill, in);
        flush_wall_batch<Mode>(wb, in);
    }

private:
    /// The histories of a batch's contacts as columns, in and out: tangential (s) and rolling (h).
    template <std::size_t N>
    struct HistoryColumns {
        double sx[N], sy[N], sz[N];
        double hx[N], hy[N], hz[N];
        /// Contact c's history into the columns; a contact that is not touching forgets it (in
        /// `h` as well, when the histories advance). Without a branch on `touching` for the
        /// tangential part: in a dense bed it is a coin toss (measured: faster than a branch
        /// that writes only on separation, and than listing the pairs that separated to reset
        /// them afterwards).
        template <HistoryMode Mode>
        GRAINFLOW_INLINE void put(std::size_t c, History& h, bool touching) {
            const double keep = touching ? 1.0 : 0.0;
            const double x = keep * h.shear.x(), y = keep * h.shear.y(), z = keep * h.shear.z();
            if constexpr (Mode == HistoryMode::advance) h.shear = Vec3(x, y, z);
            sx[c] = x;
            sy[c] = y;
            sz[c] = z;
            if constexpr (rolling_has_history) {
                // A contact that is not touching is not evaluated: in hold mode its columns may
                // keep the old history, the next candidate overwrites them.
                if constexpr (Mode == HistoryMode::advance)
                    if (!touching) h.rolling.reset();
                RollingScalars rs{};
                h.rolling.load(rs);
                hx[c] = rs.hx;
                hy[c] = rs.hy;
                hz[c] = rs.hz;
            }
        }
        /// Writes contact c's history back.
        GRAINFLOW_INLINE void take(std::size_t c, History& h) const {
            h.shear = Vec3(sx[c], sy[c], sz[c]);
            if constexpr (rolling_has_history) {
                RollingScalars rs{};
                load_rolling(c, rs);
                h.rolling.store(rs);
            }
        }
        GRAINFLOW_INLINE void load_rolling(std::size_t c, RollingScalars& rs) const {
            if constexpr (rolling_has_history) {
                rs.hx = hx[c];
                rs.hy = hy[c];
                rs.hz = hz[c];
            }
        }
        GRAINFLOW_INLINE void store_rolling(std::size_t c, const RollingScalars& rs) {
            if constexpr (rolling_has_history) {
                hx[c] = rs.hx;
                hy[c] = rs.hy;
                hz[c] = rs.hz;
            }
        }
    };

    /// Touching pairs gathered for one batch of the force loop (one per thread, reused).
    struct ContactBatch : HistoryColumns<128> {
        static constexpr std::size_t capacity = 128;
        std::uint32_t i[capacity], j[capacity], k[capacity];  // k: the pair's list entry (history)
        double dx[capacity], dy[capacity], dz[capacity];
        double fx[capacity], fy[capacity], fz[capacity];
        double tix[capacity], tiy[capacity], tiz[capacity];
        double tjx[capacity], tjy[capacity], tjz[capacity];
        std::size_t size = 0;
    };

    /// Touching particle–wall contacts gathered for one batch (one per thread, reused), evaluated
    /// in a vectorized loop as the pairs are: scalar, the square roots of one wall contact after
    /// another made the walls cost several times a pair contact.
    struct WallBatch : HistoryColumns<64> {
        static constexpr std::size_t capacity = 64;
        std::uint32_t i[capacity], slot[capacity];  // slot: the contact's entry in the wall histories
        double nx[capacity], ny[capacity], nz[capacity], gap[capacity];
        double fx[capacity], fy[capacity], fz[capacity];
        double tx[capacity], ty[capacity], tz[capacity];
        std::size_t size = 0;
        std::array<double, 32> force_z{};  ///< vertical force of each wall on this thread's particles
    };

    /// The contact law and the rolling resistance of contact c of a batch (pair or wall), with
    /// the relative angular velocity w: both histories advance in the batch's columns. Returns
    /// the rolling torque; the force is in `cs`.
    template <class Batch>
    GRAINFLOW_INLINE RollingScalars contact_law_and_rolling(Batch& b, int c, ContactScalars& cs,
                                                            const Coefficients& coeff, double wx,
                                                            double wy, double wz, double dt) const {
        law_.compute(cs, coeff.contact, dt);
        b.sx[c] = cs.sx;
        b.sy[c] = cs.sy;
        b.sz[c] = cs.sz;
        RollingScalars rs{cs.nx, cs.ny, cs.nz, wx, wy, wz, cs.effective_radius,
                          cs.normal_elastic, cs.normal_total, cs.normal_stiffness};
        b.load_rolling(c, rs);
        rolling_.compute(rs, coeff.rolling, dt);
        b.store_rolling(c, rs);
        return rs;
    }

    /// Evaluates the `count` contacts gathered in a batch, adds their forces and stores their
    /// histories, and empties the batch.
    template <HistoryMode Mode>
    void flush_batch(ContactBatch& b, std::size_t count, std::size_t end, ParticleLoad* spill, const Inputs& in) {
        b.size = count;
        if (in.species.uniform_pairs())
            evaluate_batch_with<true>(b, in, step_of<Mode>(in));
        else
            evaluate_batch_with<false>(b, in, step_of<Mode>(in));
        accumulate_batch<Mode>(b, end, spill, in);
        b.size = 0;
    }

    /// The step the histories advance over: none when they are held.
    template <HistoryMode Mode>
    static double step_of(const Inputs& in) {
        return Mode == HistoryMode::advance ? in.time_step : 0.0;
    }

    /// Evaluates the contacts of a batch: a loop over independent contacts on plain arrays, so
    /// the compiler can vectorize it and the processor overlap the square roots of many contacts.
    /// `UniformPairs`: every pair has the coefficients of pair (0, 0), held in registers; the
    /// per-contact lookup otherwise costs an eighth of the kernel's instructions (measured).
    template <bool UniformPairs>
    void evaluate_batch_with(ContactBatch& b, const Inputs& in, double dt) const {
        const auto& p = in.particles;
        const double* v = p.velocity.data()->data();
        const double* w = p.angular_velocity.data()->data();
        const double* rad = p.radius.data();
        const double* mass = p.mass.data();
        const std::uint32_t* sp = p.species.data();
        const Coefficients* pairs = &in.species.pair(0, 0);
        const std::size_t ns = in.species.size();
        const int count = static_cast<int>(b.size);
        const Coefficients uniform = pairs[0];  // a copy: the batch's stores cannot alias it
#pragma omp simd
        for (int c = 0; c < count; ++c) {
            const std::uint32_t i = b.i[c], j = b.j[c];
            const double dist = std::sqrt(b.dx[c] * b.dx[c] + b.dy[c] * b.dy[c] + b.dz[c] * b.dz[c]);
            const double ri = rad[i], rj = rad[j], rsum = ri + rj;
            const double mi = mass[i], mj = mass[j], msum = mi + mj;
            // 1 / dist, R* = ri rj / (ri + rj) and m* = mi mj / (mi + mj) from one division: the
            // divider is the kernel's narrowest unit.
            const double q = 1.0 / (dist * rsum * msum);
            const double inv = rsum * msum * q;
            const double nx = b.dx[c] * inv, ny = b.dy[c] * inv, nz = b.dz[c] * inv;
            const double overlap = rsum - dist;
            const double cri = ri - 0.5 * overlap, crj = rj - 0.5 * overlap;
            const double wix = w[3 * i], wiy = w[3 * i + 1], wiz = w[3 * i + 2];
            const double wjx = w[3 * j], wjy = w[3 * j + 1], wjz = w[3 * j + 2];
            const double ax = cri * wix + crj * wjx, ay = cri * wiy + crj * wjy, az = cri * wiz + crj * wjz;
            const Coefficients& coeff = UniformPairs ? uniform : pairs[sp[i] * ns + sp[j]];
            ContactScalars cs{nx, ny, nz,
                              v[3 * i] - v[3 * j] - (ay * nz - az * ny),
                              v[3 * i + 1] - v[3 * j + 1] - (az * nx - ax * nz),
                              v[3 * i + 2] - v[3 * j + 2] - (ax * ny - ay * nx),
                              overlap, ri * rj * (dist * msum * q), mi * mj * (dist * rsum * q),
                              b.sx[c], b.sy[c], b.sz[c]};
            const RollingScalars rs = contact_law_and_rolling(b, c, cs, coeff, wix - wjx, wiy - wjy, wiz - wjz, dt);
            // Torque of the contact force about each centre: -c n x F.
            const double qx = ny * cs.fz - nz * cs.fy, qy = nz * cs.fx - nx * cs.fz, qz = nx * cs.fy - ny * cs.fx;
            b.fx[c] = cs.fx;
            b.fy[c] = cs.fy;
            b.fz[c] = cs.fz;
            b.tix[c] = rs.tx - cri * qx;
            b.tiy[c] = rs.ty - cri * qy;
            b.tiz[c] = rs.tz - cri * qz;
            b.tjx[c] = -rs.tx - crj * qx;
            b.tjy[c] = -rs.ty - crj * qy;
            b.tjz[c] = -rs.tz - crj * qz;
        }
    }

    /// Adds a batch's forces and stores its histories: to partners inside the thread's range
    /// directly, beyond it to the thread's spill buffer (`spill` stands for particle `end`).
    template <HistoryMode Mode>
    void accumulate_batch(const ContactBatch& b, std::size_t end, ParticleLoad* spill, const Inputs& in) {
        History* hist = in.search.list().history.data();
        ParticleLoad* load = in.load;
        for (std::size_t c = 0; c < b.size; ++c) {
            const std::uint32_t i = b.i[c], j = b.j[c];
            if constexpr (Mode == HistoryMode::advance) b.take(c, hist[b.k[c]]);
            const Double4 f{b.fx[c], b.fy[c], b.fz[c], 0.0};
            load[i].force += f;
            load[i].torque += Double4{b.tix[c], b.tiy[c], b.tiz[c], 0.0};
            ParticleLoad& lj = j < end ? load[j] : spill[j - end];
            lj.force -= f;
            lj.torque += Double4{b.tjx[c], b.tjy[c], b.tjz[c], 0.0};
        }
    }

    /// The contact histories of particle i with each wall (the wall histories are particle by particle).
    static History* wall_histories_of(const Inputs& in, std::size_t i) {
        return in.search.wall_history().data() + i * in.walls.size();
    }

    /// Adds particle i's touching wall contacts to the batch (evaluating the batch first when it
    /// could not hold them all); the history of a wall it does not touch is reset. Without
    /// branches on touching or not, as the pair gather: for a particle near a wall it is a coin
    /// toss.
    template <HistoryMode Mode>
    void gather_wall_contacts(std::size_t i, WallBatch& b, const Inputs& in) {
        const geometry::Walls& walls = in.walls;
        const std::size_t nplanes = walls.planes.size(), nwalls = walls.size();
        if (b.size + nwalls > WallBatch::capacity) flush_wall_batch<Mode>(b, in);
        const Vec3 xi = in.particles.position[i];
        const double ri = in.particles.radius[i];
        History* wh = wall_histories_of(in, i);
        std::size_t count = b.size;
        // The walls within the skin at the last rebuild.
        for (std::uint32_t mask = in.search.wall_mask()[i]; mask != 0; mask &= mask - 1) {
            const auto w = static_cast<std::size_t>(std::countr_zero(mask));
            double gap;
            Vec3 normal;
            if (w < nplanes) {
                const auto& plane = walls.planes[w];
                gap = plane.distance(xi);
                normal = plane.normal;
            } else {
                const auto& cyl = walls.cylinders[w - nplanes];
                const double dx = xi.x() - cyl.centre_x, dy = xi.y() - cyl.centre_y;
                const double rho = std::sqrt(dx * dx + dy * dy);
                gap = cyl.radius - rho;
                const double inv = rho > 0.0 ? 1.0 / rho : 0.0;  // on the axis: any normal will do, it is far from the wall
                normal = Vec3(rho > 0.0 ? -dx * inv : 1.0, -dy * inv, 0.0);
            }
            const bool touching = gap < ri;
            b.i[count] = static_cast<std::uint32_t>(i);
            b.slot[count] = static_cast<std::uint32_t>(i * nwalls + w);
            b.nx[count] = normal.x();
            b.ny[count] = normal.y();
            b.nz[count] = normal.z();
            b.gap[count] = gap;
            b.template put<Mode>(count, wh[w], touching);  // a wall it left forgets its history
            count += touching;
        }
        b.size = count;
    }

    /// As flush_batch, for a wall batch.
    template <HistoryMode Mode>
    void flush_wall_batch(WallBatch& b, const Inputs& in) {
        if (in.species.uniform_walls())
            evaluate_wall_batch_with<true>(b, in, step_of<Mode>(in));
        else
            evaluate_wall_batch_with<false>(b, in, step_of<Mode>(in));
        accumulate_wall_batch<Mode>(b, in);
        b.size = 0;
    }

    /// The wall contacts of a batch: the pair kernel's law with R* = r and m* = m, the contact
    /// point at `gap` from the centre along -n (`UniformWalls` as `UniformPairs` for the pairs).
    template <bool UniformWalls>
    void evaluate_wall_batch_with(WallBatch& b, const Inputs& in, double dt) const {
        const auto& p = in.particles;
        const double* v = p.velocity.data()->data();
        const double* w = p.angular_velocity.data()->data();
        const double* rad = p.radius.data();
        const double* mass = p.mass.data();
        const std::uint32_t* sp = p.species.data();
        const Coefficients* walls = &in.species.wall(0);
        const Coefficients uniform = walls[0];  // a copy: the batch's stores cannot alias it
        const int count = static_cast<int>(b.size);
#pragma omp simd
        for (int c = 0; c < count; ++c) {
            const std::uint32_t i = b.i[c];
            const double nx = b.nx[c], ny = b.ny[c], nz = b.nz[c], gap = b.gap[c];
            const double ri = rad[i];
            const double wx = w[3 * i], wy = w[3 * i + 1], wz = w[3 * i + 2];
            const Coefficients& coeff = UniformWalls ? uniform : walls[sp[i]];
            // v_i - (gap w_i) x n: the velocity of the particle's surface at the contact.
            ContactScalars cs{nx, ny, nz,
                              v[3 * i] - gap * (wy * nz - wz * ny),
                              v[3 * i + 1] - gap * (wz * nx - wx * nz),
                              v[3 * i + 2] - gap * (wx * ny - wy * nx),
                              ri - gap, ri, mass[i],
                              b.sx[c], b.sy[c], b.sz[c]};
            const RollingScalars rs = contact_law_and_rolling(b, c, cs, coeff, wx, wy, wz, dt);  // R* = r
            b.fx[c] = cs.fx;
            b.fy[c] = cs.fy;
            b.fz[c] = cs.fz;
            // Torque: the rolling torque and -gap n x F.
            b.tx[c] = rs.tx - gap * (ny * cs.fz - nz * cs.fy);
            b.ty[c] = rs.ty - gap * (nz * cs.fx - nx * cs.fz);
            b.tz[c] = rs.tz - gap * (nx * cs.fy - ny * cs.fx);
        }
    }

    /// Adds a wall batch's forces to its particles (all in the thread's own range) and stores the
    /// histories.
    template <HistoryMode Mode>
    void accumulate_wall_batch(WallBatch& b, const Inputs& in) {
        ParticleLoad* load = in.load;
        History* hist = in.search.wall_history().data();
        const std::size_t nwalls = in.walls.size();
        for (std::size_t c = 0; c < b.size; ++c) {
            ParticleLoad& l = load[b.i[c]];
            b.force_z[b.slot[c] % nwalls] += b.fz[c];
            l.force += Double4{b.fx[c], b.fy[c], b.fz[c], 0.0};
            l.torque += Double4{b.tx[c], b.ty[c], b.tz[c], 0.0};
            if constexpr (Mode == HistoryMode::advance) b.take(c, hist[b.slot[c]]);
        }
    }

    Law law_;
    Rolling rolling_;
    std::vector<std::unique_ptr<ContactBatch>> batches_;
    std::vector<std::unique_ptr<WallBatch>> wall_batches_;
};

}  // namespace grainflow::dem
