#pragma once
// Building and settling a bed with the DEM over MPI ranks: dem::settle() and
// dem::layered_binary_bed_with() (dem/packing.hpp) on a DistributedDem. The three questions
// settle() asks of a DEM are answered here for the whole bed (collective calls), so every rank
// runs the same settling loop and stops at the same check.
#include <grainflow/dem/packing.hpp>
#include <grainflow/parallel/decomposition.hpp>
#include <grainflow/parallel/distributed_dem.hpp>
#include <algorithm>
#include <array>
#include <functional>
#include <vector>
#include <utility>

namespace grainflow::parallel {

template <class Law, class Rolling>
double highest_centre(const DistributedDem<Law, Rolling>& dem) {
    return dem.highest_centre();
}
template <class Law, class Rolling>
double kinetic_energy_per_particle(const DistributedDem<Law, Rolling>& dem) {
    return dem.kinetic_energy() / static_cast<double>(dem.total_count());
}
/// The report of the whole bed, the same on every rank (the bed gathered everywhere).
template <class Law, class Rolling>
dem::BedReport report_of_bed(const DistributedDem<Law, Rolling>& dem) {
    return dem::bed_report(dem.gather_everywhere(), dem.column());
}

/// How a bed is cut into blocks for its settling: the ranks per axis and the cell grid the cuts
/// fall on (blocks at least the contact cut-off plus the skin thick), balanced for each stage by
/// where its particles will settle (settled_positions_estimate).
struct SettlingDecomposition {
    RankGrid ranks{1, 1, 1};
    std::array<int, 3> cells{1, 1, 1};

    /// `ranks` for the bed of `spec` in `column`: the cuts fall on cells as thick as the
    /// thinnest block allowed (the contact cut-off 2 r_max plus the skin, 0.4 r_min), so the
    /// slabs balance to a cell of that size.
    static SettlingDecomposition of(RankGrid ranks, const geometry::Column& column, const dem::LayeredBedSpec& spec) {
        SettlingDecomposition d{ranks};
        const geometry::Box3 box = column.bounding_box();
        const double cell = std::max(spec.small.diameter, spec.large.diameter) +
                            0.2 * std::min(spec.small.diameter, spec.large.diameter);
        for (int a = 0; a < 3; ++a) d.cells[a] = std::max(1, static_cast<int>(box.extent()[a] / cell));
        return d;
    }
};

/// Where poured particles will lie once settled, roughly, for cutting the blocks: the particles
/// in order of height, each at the top of a column of solid of the particles below it at a
/// solids fraction of 0.6 on the column's cross-section, from the floor; x and y as they are.
/// A pour falls from a slab above the bed, so blocks balanced on the poured positions would hold
/// the settled bed on the lowest ranks.
inline std::vector<Vec3> settled_positions_estimate(const particles::ParticleSet& p, const geometry::Column& column) {
    std::vector<std::uint32_t> by_height(p.size());
    for (std::uint32_t i = 0; i < by_height.size(); ++i) by_height[i] = i;
    std::sort(by_height.begin(), by_height.end(),
              [&](std::uint32_t a, std::uint32_t b) { return p.position[a].z() < p.position[b].z(); });
    std::vector<Vec3> x(p.position.begin(), p.position.end());
    const double area = column.cross_section_area(), floor = column.bounding_box().lo.z();
    double solid = 0.0;
    for (const std::uint32_t i : by_height) {
        solid += sphere_volume(p.radius[i]);
        x[i].z() = floor + solid / (0.6 * area);
    }
    return x;
}

/// dem::layered_binary_bed over the ranks of `comm`: each stage's particles (the same on every
/// rank) distributed by `cut`, balanced by where they will settle, settled by a DistributedDem, and
/// gathered on every rank for the next stage. `progress(time, ke_per_particle, dem)` is called
/// on every rank at each check (print on rank 0). The bed and the report are the same on every
/// rank.
template <dem::ContactLaw Law = dem::HertzMindlin, dem::RollingResistance Rolling = dem::rolling::ConstantTorque,
          class Progress>
std::pair<particles::ParticleSet, dem::BedReport> layered_binary_bed(const Communicator& comm,
                                                                     const SettlingDecomposition& cut,
                                                                     const geometry::Column& column,
                                                                     const dem::LayeredBedSpec& spec,
                                                                     Progress&& progress) {
    const dem::SpeciesTable<Law, Rolling> species({spec.material, spec.material}, spec.material);
    dem::DemSettings s = dem::settling_settings(spec);
    return dem::layered_binary_bed_with(column, spec, [&](particles::ParticleSet p, double time_before) {
        s.skin = default_skin(p);  // DistributedDem's choice, known here for the blocks' check
        const geometry::Box3 box = column.bounding_box();
        BlockDecomposition blocks(cut.ranks, cut.cells, box.lo, box.hi, comm.size(), min_block_thickness(p, s.skin));
        blocks.balance(settled_positions_estimate(p, column));
        DistributedDem<Law, Rolling> d(comm, blocks, p, species, column, s);
        dem::BedReport r = dem::settle(d, spec.kinetic_energy_threshold, spec.max_settle_time, spec.check_interval,
                                       [&](double t, double ke) { progress(time_before + t, ke, d); });
        return std::pair<particles::ParticleSet, dem::BedReport>{d.gather_everywhere(), r};
    });
}

}  // namespace grainflow::parallel
