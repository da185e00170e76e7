// A downstream program built against the installed package: it composes the coupled model from
// its policies and steps it. Eight glass beads start at rest in still water; after 20 coupling
// steps (4 ms) each falls at the buoyant free-fall speed (1 - rho_f / rho_p) g t less a little drag
// (within 5 %: the drag at 2 cm/s is a few per cent of the buoyant weight), and the water moves.
#include <grainflow/grainflow.hpp>
#include <cmath>
#include <cstdio>

using namespace grainflow;

using Model = coupling::CfdDem<fluid::VansPiso<>, dem::HertzMindlin, dem::rolling::ConstantTorque,
                               coupling::drag::DiFelice, coupling::void_fraction::Divided>;

int main() {
    const auto column = geometry::Column::cylinder(0.03, 0.06);
    const media::Fluid water = media::water();
    const particles::Material glass;
    particles::ParticleSet beads;
    for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 2; ++j)
            for (int k = 0; k < 2; ++k)
                beads.add(Vec3(-0.004 + 0.008 * i, -0.004 + 0.008 * j, 0.02 + 0.008 * k), 1.5e-3, glass.density, 0);
    dem::DemSolver<dem::HertzMindlin, dem::rolling::ConstantTorque> dem(
        std::move(beads), dem::SpeciesTable<>({glass}, glass), column, {.time_step = 5e-6});
    Model model(std::move(dem), fluid::make_vans_piso(fluid::Grid(column, {6, 6, 12}), water), water,
                {.superficial_velocity = 0.0, .coupling_interval = 40});
    coupling::HealthObserver health;
    coupling::run_to(model, 0.004, health);

    const double t = model.time(), buoyant_fall = -(1.0 - water.density / glass.density) * 9.81 * t;
    bool ok = std::abs(t - 0.004) < 1e-12;
    for (std::size_t i = 0; i < model.particles().size(); ++i) {
        const double vz = model.particles().velocity[i].z();
        ok = ok && vz > buoyant_fall && vz < 0.95 * buoyant_fall;  // drag slows it, by a little
    }
    double fluid_speed = 0.0;
    for (const auto& u : model.fluid().fields().w) fluid_speed = std::max(fluid_speed, std::abs(u));
    std::printf("t %.4f s: bead 0 falls at %.5f m/s (buoyant free fall %.5f), water up to %.2e m/s\n", t,
                model.particles().velocity[0].z(), buoyant_fall, fluid_speed);
    return ok && fluid_speed > 0.0 ? 0 : 1;
}
