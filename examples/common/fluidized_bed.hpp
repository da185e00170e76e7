#pragma once
// The shared implementation of water_bed and air_bed: start from a settled layered bed and
// fluidize it with the chosen medium.
#include "bed_model.hpp"
#include <grainflow/app/options.hpp>
#include <grainflow/io/checkpoint.hpp>
#include <grainflow/media.hpp>
#include <grainflow/particles/particle_set.hpp>
#include <filesystem>
#include <initializer_list>
#include <string>
#include <string_view>

namespace grainflow::programs {

/// Runs the fluidized-bed program `name` whose default medium is `medium`; returns the exit code.
int run_fluidized_bed(int argc, char** argv, const char* name, const media::Fluid& medium);

/// The options of water_bed and air_bed.
app::Options make_options(const char* name, const media::Fluid& default_medium);
/// The options of a run continued with --restart: those of the run in the checkpoint, with the
/// continuable ones (end time, output, threads, ...) as given now.
app::Options continued_options(const app::Options& given, const char* name, const media::Fluid& medium);
/// Whether a continued run (--restart) may give `option` otherwise than the run it continues
/// (end time, output, threads, ...); every other option is the run's own.
bool continuable(std::string_view option);
/// The model the options of water_bed or air_bed describe.
BedModelSpec model_spec_from(const app::Options& opt, const media::Fluid& default_medium);

/// The program that wrote a checkpoint (water_bed or air_bed), and its default medium.
std::string program_of_checkpoint(const std::filesystem::path& path);
media::Fluid default_medium_of(std::string_view program);
/// The options of the run in a checkpoint, as --restart continues it.
app::Options options_of_checkpoint(const std::filesystem::path& path);
/// For a benchmark that starts from the checkpoint `restart`: giving a column or material option,
/// or one of `extra`, is an error, since the run in the checkpoint fixes them.
void refuse_run_options(const app::Options& given, const std::filesystem::path& restart,
                        std::initializer_list<std::string_view> extra = {});
/// A benchmark's starting bed: from --packing, in the column and of the material the options
/// give, or from the checkpoint --restart, with its run's column and material (giving those
/// options with it is an error). Exactly one of the two must be given.
struct BenchmarkBed {
    geometry::Column column;
    particles::Material material;
    particles::ParticleSet particles;
};
BenchmarkBed benchmark_bed(const app::Options& opt);
/// The particles of a checkpoint in its (spatially sorted) order.
particles::ParticleSet particles_of_checkpoint(const std::filesystem::path& path);
/// The same from a checkpoint being read.
void read_checkpoint_particles(io::StateReader& r, particles::ParticleSet& bed);

}  // namespace grainflow::programs
