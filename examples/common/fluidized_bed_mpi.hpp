#pragma once
// water_bed_mpi and air_bed_mpi: water_bed and air_bed over MPI ranks (built with
// -DGRAINFLOW_MPI=ON), the study's model (Hertz-Mindlin, constant-torque rolling, Di Felice,
// Divided) as parallel::DistributedCfdDem. The same options and case files as the one-rank
// programs, plus --decomposition (slabs along z, 1,1,<ranks>) and --fluid-cuts; the bed from
// --packing, or poured and settled over the ranks (its packing written for later runs).
//
// What it measures: the bed height and the pressure drop at every coupling step
// (parallel/bed_measures.hpp), timeseries.csv every --analyse-every, summary.json at the end. The
// analysers of the one-rank programs (mixing, profiles, PDFs, ...) read the whole bed and are not
// run over ranks yet: giving one of their options is refused, naming it. Checkpoints go to
// <out>/checkpoint/ (one file per rank and an index); --restart <out>/checkpoint continues the run
// on the same rank count with the options it was started with (give them again).
//
//   mpirun -np 2 build/examples/water_bed_mpi --packing packing.csv --us-over-umf 3 --end-time 1
#include <grainflow/app/options.hpp>
#include <grainflow/media.hpp>

namespace grainflow::programs {

/// Runs the fluidized-bed program over MPI ranks `name` whose default medium is `medium` (it
/// starts and ends MPI); returns the exit code, the same on every rank.
int run_fluidized_bed_mpi(int argc, char** argv, const char* name, const media::Fluid& default_medium);

}  // namespace grainflow::programs
