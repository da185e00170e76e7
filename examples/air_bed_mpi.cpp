// air_bed_mpi: air_bed over MPI ranks (built with -DGRAINFLOW_MPI=ON; common/fluidized_bed_mpi.hpp).
#include "common/fluidized_bed_mpi.hpp"

int main(int argc, char** argv) {
    grainflow::app::limit_openmp_spinning(argv);  // waiting threads soon sleep: a shared machine
    return grainflow::programs::run_fluidized_bed_mpi(argc, argv, "air_bed_mpi", grainflow::media::air());
}
