#pragma once
// Checkpoints of an MPI run: one HDF5 file per rank plus an index, in one folder. Debian's HDF5
// (libhdf5-dev) is the serial library, and every grainflow program links it; parallel HDF5
// would be another build of HDF5 for every program, for files that each rank writes on its
// own anyway. Each rank's file is written atomically (temporary + rename) under a name with the
// step, and the index, written by rank 0 once every rank's file is complete, names that step:
// a run killed while writing leaves the previous index and the files it names.
//
//   parallel::write_checkpoint(dir, dem);   // collective
//   parallel::read_checkpoint(dir, dem);    // collective; the same rank count
#include <grainflow/io/atomic_file.hpp>
#include <grainflow/io/checkpoint.hpp>
#include <grainflow/parallel/distributed_dem.hpp>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace grainflow::parallel {

inline constexpr std::string_view distributed_checkpoint_format = "grainflow distributed checkpoint 1";

inline std::filesystem::path rank_checkpoint_file(const std::filesystem::path& dir, std::uint64_t step, int rank,
                                                  int ranks) {
    return dir / fmt::format("checkpoint_step{}_rank{}_of{}.h5", step, rank, ranks);
}


/// Writes every rank's state into `dir` (created), then the index `dir/checkpoint_index.txt`, and
/// removes the files of the previous checkpoint. Collective.
template <class Dem>
void write_checkpoint(const std::filesystem::path& dir, Dem& dem) {
    const Communicator& comm = dem.communicator();
    const std::uint64_t step = dem.step_count();
    on_every_rank(comm, "writing the checkpoint", [&] {
        std::filesystem::create_directories(dir);
        io::write_checkpoint(rank_checkpoint_file(dir, step, comm.rank(), comm.size()),
                             [&](io::StateWriter& w) { dem.visit_state(w); });
    });
    on_every_rank(comm, "writing the checkpoint index", [&] {
        if (comm.rank() == 0)
            io::write_text_atomically(dir / "checkpoint_index.txt", [&](std::ostream& os) {
                os << distributed_checkpoint_format << "\nranks " << comm.size() << "\nstep " << step << "\n";
            });
    });
    // The index names this step now: the older files of this rank can go.
    const std::string mine = fmt::format("_rank{}_of{}.h5", comm.rank(), comm.size());
    const std::string current = rank_checkpoint_file(dir, step, comm.rank(), comm.size()).filename().string();
    for (const auto& entry : std::filesystem::directory_iterator(dir)) {
        const std::string name = entry.path().filename().string();
        if (name.rfind("checkpoint_step", 0) == 0 && name.size() > mine.size() &&
            name.compare(name.size() - mine.size(), mine.size(), mine) == 0 && name != current)
            std::filesystem::remove(entry.path());
    }
}

/// Restores every rank's state from the checkpoint in `dir`, on the rank count that wrote it
/// (another count is refused, naming both). `dem` is built as for the run's start. Collective.
template <class Dem>
void read_checkpoint(const std::filesystem::path& dir, Dem& dem) {
    const Communicator& comm = dem.communicator();
    on_every_rank(comm, "restoring the checkpoint", [&] {
        std::ifstream in(dir / "checkpoint_index.txt");
        std::string format, key_ranks, key_step;
        int ranks = 0;
        std::uint64_t step = 0;
        std::getline(in, format);
        in >> key_ranks >> ranks >> key_step >> step;
        if (!in || format != distributed_checkpoint_format || key_ranks != "ranks" || key_step != "step")
            grainflow::detail::fail("{} is not the index of a grainflow MPI checkpoint (it should begin '{}'); give "
                                    "the folder an MPI run wrote its checkpoints to",
                                    (dir / "checkpoint_index.txt").string(), distributed_checkpoint_format);
        if (ranks != comm.size())
            grainflow::detail::fail("the checkpoint in {} was written by {} ranks, and this run has {}: restart it "
                                    "with mpirun -np {} (another rank count is not supported)",
                                    dir.string(), ranks, comm.size(), ranks);
        io::read_checkpoint(rank_checkpoint_file(dir, step, comm.rank(), comm.size()),
                            [&](io::StateReader& r) { dem.visit_state(r); });
    });
    dem.after_restore();
}

}  // namespace grainflow::parallel
