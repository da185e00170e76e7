#pragma once
// The MPI calls grainflow makes, on trivially copyable records: the exchanges of a domain
// decomposition and the reductions that feed the physics, the latter in a fixed order (gathered
// to rank 0 and summed in rank order) so that a run repeats bit for bit at a given rank count.
// Needs MPI (configure with -DGRAINFLOW_MPI=ON, link grainflow::mpi).
#include <grainflow/core/error.hpp>
#include <mpi.h>
#include <algorithm>
#include <array>
#include <climits>
#include <cstdio>
#include <cstring>
#include <numeric>
#include <span>
#include <string>
#include <string_view>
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

    /// sum_ordered of each of N sums (one gather for all).
    template <std::size_t N>
    std::array<double, N> sum_ordered(const std::array<double, N>& v) const {
        const std::vector<std::array<double, N>> all = all_gather(v);
        std::array<double, N> s{};
        for (const auto& x : all)
            for (std::size_t k = 0; k < N; ++k) s[k] += x[k];
        return s;
    }

    /// v[k] replaced by the sum over the ranks of their v[k], in rank order (every rank passes
    /// the same length), the same on every rank.
    void sum_ordered_in_place(std::span<double> v) const {
        const std::size_t n = v.size();
        summed_.resize(n * static_cast<std::size_t>(size_));
        MPI_Allgather(v.data(), byte_count(n * sizeof(double)), MPI_BYTE, summed_.data(),
                      byte_count(n * sizeof(double)), MPI_BYTE, comm_);
        for (std::size_t k = 0; k < n; ++k) {
            double s = 0.0;
            for (std::size_t q = 0; q < static_cast<std::size_t>(size_); ++q) s += summed_[q * n + k];
            v[k] = s;
        }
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

    /// Sends send[q] to rank q, for every q (this rank's own entry is not sent: keep those
    /// records yourself); puts what every other rank sent this one into `out`, concatenated in
    /// the senders' rank order (each sender's records in its order). With `counts_from`, the
    /// record count from each rank is written there. `out` and the message buffers keep their
    /// memory from call to call: a run's exchanges allocate nothing once they have grown.
    template <class T>
    void all_to_all(const std::vector<std::vector<T>>& send, std::vector<T>& out,
                    std::vector<int>* counts_from = nullptr) const {
        static_assert(std::is_trivially_copyable_v<T>);
        counts_.resize(2 * static_cast<std::size_t>(size_));
        int* send_counts = counts_.data();
        int* recv_counts = counts_.data() + size_;
        for (int q = 0; q < size_; ++q)
            send_counts[q] = q == rank_ ? 0 : byte_count(send[q].size() * sizeof(T)) / static_cast<int>(sizeof(T));
        MPI_Alltoall(send_counts, 1, MPI_INT, recv_counts, 1, MPI_INT, comm_);
        std::vector<int> from(recv_counts, recv_counts + size_);
        if (counts_from) *counts_from = from;
        all_to_all_known(send, from, out);
    }

    /// all_to_all when this rank knows how many records each rank sends it (`counts_from`, as
    /// the last exchange of the same lists returned): one collective instead of two.
    template <class T>
    void all_to_all_known(const std::vector<std::vector<T>>& send, const std::vector<int>& counts_from,
                          std::vector<T>& out) const {
        static_assert(std::is_trivially_copyable_v<T>);
        if (send.size() != static_cast<std::size_t>(size_) || counts_from.size() != static_cast<std::size_t>(size_))
            throw error("all_to_all needs one send buffer and one count per rank");
        const std::size_t n = static_cast<std::size_t>(size_);
        layout_.resize(4 * n);
        int* send_bytes = layout_.data();
        int* recv_bytes = send_bytes + n;
        int* send_at = recv_bytes + n;
        int* recv_at = send_at + n;
        std::size_t total_send = 0, total_recv = 0;
        for (int q = 0; q < size_; ++q) {
            const std::size_t sent = q == rank_ ? 0 : send[q].size();
            const std::size_t received = q == rank_ ? 0 : static_cast<std::size_t>(counts_from[q]);
            send_bytes[q] = byte_count(sent * sizeof(T));
            recv_bytes[q] = byte_count(received * sizeof(T));
            send_at[q] = byte_count(total_send);
            recv_at[q] = byte_count(total_recv);
            total_send += static_cast<std::size_t>(send_bytes[q]);
            total_recv += static_cast<std::size_t>(recv_bytes[q]);
        }
        packed_.resize(total_send);
        for (int q = 0; q < size_; ++q)
            if (send_bytes[q] > 0) std::memcpy(packed_.data() + send_at[q], send[q].data(), static_cast<std::size_t>(send_bytes[q]));
        out.resize(total_recv / sizeof(T));
        MPI_Alltoallv(packed_.data(), send_bytes, send_at, MPI_BYTE, static_cast<void*>(out.data()), recv_bytes, recv_at,
                      MPI_BYTE, comm_);
    }

    /// Rank 0's records on every rank.
    template <class T>
    void broadcast(std::vector<T>& v) const {
        static_assert(std::is_trivially_copyable_v<T>);
        unsigned long long n = v.size();
        MPI_Bcast(&n, 1, MPI_UNSIGNED_LONG_LONG, 0, comm_);
        v.resize(static_cast<std::size_t>(n));
        MPI_Bcast(v.data(), byte_count(v.size() * sizeof(T)), MPI_BYTE, 0, comm_);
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

    /// The halo exchange of slabs stacked in rank order: sends `to_below` to rank `below` and
    /// `to_above` to rank `above` (-1: no such rank), and receives into `from_above` what rank
    /// `above` sends down and into `from_below` what rank `below` sends up (a buffer with no
    /// rank to fill it is left as it is). Every rank passes the same sizes to its neighbours
    /// (empty spans for a direction not exchanged).
    template <class T>
    void shift_halo(std::span<const T> to_below, std::span<const T> to_above, std::span<T> from_below,
                    std::span<T> from_above, int below, int above) const {
        static_assert(std::is_trivially_copyable_v<T>);
        const int b = below < 0 ? MPI_PROC_NULL : below, a = above < 0 ? MPI_PROC_NULL : above;
        MPI_Sendrecv(to_below.data(), byte_count(to_below.size_bytes()), MPI_BYTE, b, 11, from_above.data(),
                     byte_count(from_above.size_bytes()), MPI_BYTE, a, 11, comm_, MPI_STATUS_IGNORE);
        MPI_Sendrecv(to_above.data(), byte_count(to_above.size_bytes()), MPI_BYTE, a, 12, from_below.data(),
                     byte_count(from_below.size_bytes()), MPI_BYTE, b, 12, comm_, MPI_STATUS_IGNORE);
    }

    /// Point to point, sizes known on both sides: send[q] to rank q and recv[q] from rank q, for
    /// every other rank q whose span is not empty (this rank's own entries are ignored). The spans
    /// may lie in one array as long as no two overlap.
    template <class T>
    void exchange_known(std::span<const std::span<const T>> send, std::span<const std::span<T>> recv) const {
        static_assert(std::is_trivially_copyable_v<T>);
        if (send.size() != static_cast<std::size_t>(size_) || recv.size() != static_cast<std::size_t>(size_))
            throw error("exchange_known needs one send and one receive span per rank");
        requests_.resize(2 * static_cast<std::size_t>(size_));
        int n = 0;
        for (int q = 0; q < size_; ++q)
            if (q != rank_ && !recv[q].empty())
                MPI_Irecv(static_cast<void*>(recv[q].data()), byte_count(recv[q].size_bytes()), MPI_BYTE, q, 13, comm_,
                          &requests_[n++]);
        for (int q = 0; q < size_; ++q)
            if (q != rank_ && !send[q].empty())
                MPI_Isend(static_cast<const void*>(send[q].data()), byte_count(send[q].size_bytes()), MPI_BYTE, q, 13,
                          comm_, &requests_[n++]);
        MPI_Waitall(n, requests_.data(), MPI_STATUSES_IGNORE);
    }

    /// gather_to_root into `out` (rank 0: the sum of `counts`, the records each rank sends, in
    /// rank order), without allocating: for the exchanges a solver repeats.
    template <class T>
    void gather_to_root(std::span<const T> mine, const std::vector<int>& counts, std::span<T> out) const {
        static_assert(std::is_trivially_copyable_v<T>);
        record_layout<T>(counts);
        MPI_Gatherv(mine.data(), byte_count(mine.size_bytes()), MPI_BYTE, out.data(), layout_.data(),
                    layout_.data() + size_, MPI_BYTE, 0, comm_);
    }
    /// The inverse: rank q receives its `counts[q]` records of rank 0's `all` (in rank order).
    template <class T>
    void scatter_from_root(std::span<const T> all, const std::vector<int>& counts, std::span<T> mine) const {
        static_assert(std::is_trivially_copyable_v<T>);
        record_layout<T>(counts);
        MPI_Scatterv(all.data(), layout_.data(), layout_.data() + size_, MPI_BYTE, mine.data(),
                     byte_count(mine.size_bytes()), MPI_BYTE, 0, comm_);
    }

private:
    /// Byte counts and offsets of `counts` records of T per rank, into layout_.
    template <class T>
    void record_layout(const std::vector<int>& counts) const {
        if (counts.size() != static_cast<std::size_t>(size_)) throw error("a gather or scatter needs one count per rank");
        layout_.resize(2 * static_cast<std::size_t>(size_));
        std::size_t at = 0;
        for (int q = 0; q < size_; ++q) {
            layout_[q] = byte_count(static_cast<std::size_t>(counts[q]) * sizeof(T));
            layout_[size_ + q] = byte_count(at);
            at += static_cast<std::size_t>(layout_[q]);
        }
    }

    static int byte_count(std::size_t bytes) {
        if (bytes > static_cast<std::size_t>(INT_MAX))
            grainflow::detail::fail("an MPI message of {} bytes exceeds MPI's int count ({}): use more ranks", bytes,
                                    INT_MAX);
        return static_cast<int>(bytes);
    }

    MPI_Comm comm_;
    int rank_ = 0, size_ = 1;
    // Message scratch, kept between exchanges (the run's buffers are its own, not shared).
    mutable std::vector<int> counts_, layout_;
    mutable std::vector<MPI_Request> requests_;
    mutable std::vector<double> summed_;
    mutable std::vector<unsigned char> packed_;
};

/// Runs f on every rank; if it threw on any, every rank throws (the thrower's message where it
/// was thrown, prefixed by `what`), so that no rank is left waiting in a collective call.
template <class F>
void on_every_rank(const Communicator& comm, std::string_view what, F&& f) {
    std::string problem;
    try {
        f();
    } catch (const std::exception& e) {
        problem = e.what();
    }
    if (!comm.any(!problem.empty())) return;
    // Every rank throws the lowest failing rank's message (cut at 1000 characters).
    struct Text {
        char text[1000];
    };
    Text mine{};
    std::strncpy(mine.text, problem.c_str(), sizeof mine.text - 1);
    const std::vector<Text> all = comm.all_gather(mine);
    for (std::size_t r = 0; r < all.size(); ++r)
        if (all[r].text[0] != '\0')
            throw error(r == static_cast<std::size_t>(comm.rank())
                            ? fmt::format("{}: {}", what, problem)
                            : fmt::format("{}: rank {}: {}", what, r, std::string(all[r].text)));
    throw error(fmt::format("{}: another rank failed", what));
}

/// Runs a program's body on every rank and returns its exit code, the same on every rank: 0,
/// or 2 when it threw on any rank, whose message (the lowest such rank's, cut at 1000
/// characters) rank 0 alone prints as `error: <message>`. For the errors every rank meets at
/// the same point (options, the decomposition's checks, a checkpoint's rank count): a rank that
/// throws while the others wait in a collective call would leave them waiting.
template <class F>
int run_on_ranks(const Communicator& comm, F&& body) {
    struct Failure {
        int code;
        char text[1000];
    };
    Failure mine{};
    try {
        mine.code = body();
    } catch (const std::exception& e) {
        mine.code = 2;
        std::strncpy(mine.text, e.what(), sizeof mine.text - 1);
    }
    const std::vector<Failure> all = comm.all_gather(mine);
    int code = 0;
    for (std::size_t r = 0; r < all.size(); ++r) {
        if (all[r].code == 0) continue;
        if (code == 0 && comm.rank() == 0 && all[r].text[0] != '\0')
            std::fprintf(stderr, "error: %s%s\n", r == 0 ? "" : fmt::format("rank {}: ", r).c_str(), all[r].text);
        code = std::max(code, all[r].code);
    }
    return code;
}

}  // namespace grainflow::parallel
