#include <grainflow/grainflow.hpp>
#include <hdf5.h>
#include <cstdio>
int main() {
    unsigned maj = 0, min = 0, rel = 0;
    H5get_libversion(&maj, &min, &rel);
    std::printf("hdf5 %u.%u.%u\n", maj, min, rel);
    return maj == 1 ? 0 : 1;
}
