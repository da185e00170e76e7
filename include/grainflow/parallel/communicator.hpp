#pragma once
// The MPI calls grainflow makes, on trivially copyable records: the exchanges of a domain
// decomposition and the reductions that feed the physics, the latter in a fixed order (gathered
// to rank 0 and summed in rank order) so that a run repeats bit for bit at a given rank count.
// Needs MPI (configure with -DGRAINFLOW_MPI=ON, link grainflow::mpi).
#include <grainflow/core/error.hpp>
#include <mpi.h>
#include <climits>
#include <cstring>
#include <numeric>
#include <type_traits>
#include <vector>

namespace grainflow::parallel {

/// MPI_Init_thread / MPI_Finalize for a program's main: the OpenMP threads of a rank never call
/// MPI themselves (MPI_THREAD_FUNNELED).
class MpiSession {
public:
    MpiSession(int& argc, char**& argv) {
        int provided = 0;
        MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
        if (provided < MPI_THREAD_FUNNELED) {
            MPI_Finalize();
            throw error("this MPI library does not support MPI_THREAD_FUNNELED, which OpenMP inside a rank needs");
        }
    }
    ~MpiSession() { MPI_Finalize(); }
    MpiSession(const MpiSession&) = delete;
    MpiSession& operator=(const MpiSession&) = delete;
};

class Communicator {
public:
    explicit Communicator(MPI_Comm comm = MPI_COMM_WORLD) : comm_(comm) {
        MPI_Comm_rank(comm_, &rank_);
        MPI_Comm_size(comm_, &size_);
    }
    int rank() const { return rank_; }
    int size() const { return size_; }
    MPI_Comm handle() const { return comm_; }
    void barrier() const { MPI_Barrier(comm_); }

    /// The largest value over the ranks (exact, so in any order).
    double max(double v) const {
        double out = v;
        MPI_Allreduce(&v, &out, 1, MPI_DOUBLE, MPI_MAX, comm_);
        return out;
    }
    bool any(bool v) const {
        int in = v ? 1 : 0, out = 0;
        MPI_Allreduce(&in, &out, 1, MPI_INT, MPI_LOR, comm_);
        return out != 0;
    }

    /// The sum over the ranks in rank order (0 + 1 + 2 ...), the same on every rank: a
    /// reduction tree's order would depend on the MPI library and the rank count's layout.
    template <class T>
    T sum_ordered(T v) const {
        static_assert(std::is_arithmetic_v<T>);
        const std::vector<T> all = all_gather(v);
        T s{};
        for (const T& x : all) s += x;
        return s;
    }

    /// Every rank's value, in rank order, on every rank.
    template <class T>
    std::vector<T> all_gather(const T& v) const {
        static_assert(std::is_trivially_copyable_v<T>);
        std::vector<T> out(static_cast<std::size_t>(size_));
        MPI_Allgather(&v, static_cast<int>(sizeof(T)), MPI_BYTE, out.data(), static_cast<int>(sizeof(T)), MPI_BYTE,
                      comm_);
        return out;
    }

    /// Sends send[q] to rank q, for every q; returns what every rank sent this one,
    /// concatenated in the senders' rank order (each sender's records in its order). With
    /// `counts_from`, the record count from each rank is written there.
    template <class T>
    std::vector<T> all_to_all(const std::vector<std::vector<T>>& send, std::vector<int>* counts_from = nullptr) const {
        static_assert(std::is_trivially_copyable_v<T>);
        std::vector<int> send_counts(size_), recv_counts(size_);
        for (int q = 0; q < size_; ++q) send_counts[q] = byte_count(send[q].size() * sizeof(T)) / static_cast<int>(sizeof(T));
        MPI_Alltoall(send_counts.data(), 1, MPI_INT, recv_counts.data(), 1, MPI_INT, comm_);
        if (counts_from) *counts_from = recv_counts;
        return all_to_all_known(send, recv_counts);
    }

    /// all_to_all when this rank knows how many records each rank sends it (`counts_from`, as
    /// the last exchange of the same lists returned): one collective instead of two.
    template <class T>
    std::vector<T> all_to_all_known(const std::vector<std::vector<T>>& send, const std::vector<int>& counts_from) const {
        static_assert(std::is_trivially_copyable_v<T>);
        if (send.size() != static_cast<std::size_t>(size_) || counts_from.size() != static_cast<std::size_t>(size_))
            throw error("all_to_all needs one send buffer and one count per rank");
        std::vector<int> send_bytes(size_), recv_bytes(size_), send_at(size_, 0), recv_at(size_, 0);
        std::size_t total_send = 0, total_recv = 0;
        for (int q = 0; q < size_; ++q) {
            send_bytes[q] = byte_count(send[q].size() * sizeof(T));
            recv_bytes[q] = byte_count(static_cast<std::size_t>(counts_from[q]) * sizeof(T));
            send_at[q] = byte_count(total_send);
            recv_at[q] = byte_count(total_recv);
            total_send += static_cast<std::size_t>(send_bytes[q]);
            total_recv += static_cast<std::size_t>(recv_bytes[q]);
        }
        std::vector<unsigned char> packed(total_send), out_bytes(total_recv);
        for (int q = 0; q < size_; ++q)
            if (!send[q].empty()) std::memcpy(packed.data() + send_at[q], send[q].data(), send[q].size() * sizeof(T));
        MPI_Alltoallv(packed.data(), send_bytes.data(), send_at.data(), MPI_BYTE, out_bytes.data(), recv_bytes.data(),
                      recv_at.data(), MPI_BYTE, comm_);
        std::vector<T> out(total_recv / sizeof(T));
        if (!out.empty()) std::memcpy(out.data(), out_bytes.data(), total_recv);
        return out;
    }

    /// Every rank's records on rank 0, concatenated in rank order (empty on the others).
    template <class T>
    std::vector<T> gather_to_root(const std::vector<T>& mine) const {
        static_assert(std::is_trivially_copyable_v<T>);
        const int bytes = byte_count(mine.size() * sizeof(T));
        std::vector<int> counts(size_), at(size_, 0);
        MPI_Gather(&bytes, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, comm_);
        std::size_t total = 0;
        for (int q = 0; q < size_ && rank_ == 0; ++q) {
            at[q] = byte_count(total);
            total += static_cast<std::size_t>(counts[q]);
        }
        std::vector<T> out(rank_ == 0 ? total / sizeof(T) : 0);
        MPI_Gatherv(mine.data(), bytes, MPI_BYTE, out.data(), counts.data(), at.data(), MPI_BYTE, 0, comm_);
        return out;
    }

private:
    static int byte_count(std::size_t bytes) {
        if (bytes > static_cast<std::size_t>(INT_MAX))
            grainflow::detail::fail("an MPI message of {} bytes exceeds MPI's int count ({}): use more ranks", bytes,
                                    INT_MAX);
        return static_cast<int>(bytes);
    }

    MPI_Comm comm_;
    int rank_ = 0, size_ = 1;
};

}  // namespace grainflow::parallel
