// water_bed: the reference study's binary bed fluidized by water (1000 kg/m3, 1e-3 Pa s).
#include "common/fluidized_bed.hpp"

int main(int argc, char** argv) {
    grainflow::app::limit_openmp_spinning(argv);  // waiting threads soon sleep: a shared machine
    return grainflow::programs::run_fluidized_bed(argc, argv, "water_bed", grainflow::media::water());
}
