// The MPI tests' main: MPI around Catch2's session. Every rank runs every test case in the same
// order, so the collective calls inside them match; a test's checks use values every rank holds
// (broadcast from rank 0 where rank 0 computed them), so all ranks pass or fail together.
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>
#include <grainflow/parallel/communicator.hpp>

int main(int argc, char** argv) {
    grainflow::parallel::MpiSession mpi(argc, argv);
    return Catch::Session().run(argc, argv);
}
