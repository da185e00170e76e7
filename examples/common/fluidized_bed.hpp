#pragma once
// The shared implementation of water_bed and air_bed: start from a settled layered bed and
// fluidize it with the chosen medium.
#include <grainflow/media.hpp>

namespace grainflow::programs {

/// Runs the fluidized-bed program `name` whose default medium is `medium`; returns the exit code.
int run_fluidized_bed(int argc, char** argv, const char* name, const media::Fluid& medium);

}  // namespace grainflow::programs
