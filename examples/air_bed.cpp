// air_bed: the reference study's binary bed fluidized by air (1.2 kg/m3, 1.9e-5 Pa s).
#include "common/fluidized_bed.hpp"

int main(int argc, char** argv) {
    grainflow::app::limit_openmp_spinning(argv);  // waiting threads soon sleep: a shared machine
    return grainflow::programs::run_fluidized_bed(argc, argv, "air_bed", grainflow::media::air());
}
