#pragma once
// Histograms read as probability density functions (contact-force, drag-force and
// coordination-number PDFs).
#include <grainflow/analysis/csv.hpp>
#include <grainflow/core/error.hpp>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

namespace grainflow::analysis {

/// A histogram of `bins` equal bins on [lo, hi): bin k holds lo + k w <= x < lo + (k+1) w,
/// w = (hi - lo) / bins; x == hi goes into the last bin (so a range taken from the data's maximum
/// holds it). Values below lo or above hi are counted as underflow / overflow, not in a bin.
///
/// The PDF is normalised over all values added (in range or not):
///     pdf_k = count_k / (total * w),   sum_k pdf_k w = (in-range count) / total,
/// which is 1 when every value lies in [lo, hi] (use `from_data`, or a range that covers the
/// data) and says how much lies outside otherwise. Non-finite values are counted as `rejected`
/// and excluded from `total`.
class Histogram {
public:
    Histogram() = default;
    Histogram(double lo, double hi, std::size_t bins) : lo_(lo), hi_(hi), counts_(bins, 0) {
        if (!(std::isfinite(lo) && std::isfinite(hi) && hi > lo))
            grainflow::detail::fail("histogram range [{}, {}] is empty or not finite; give lo < hi", lo, hi);
        if (bins == 0) grainflow::detail::fail("histogram needs at least 1 bin, got 0");
        width_ = (hi - lo) / static_cast<double>(bins);
    }

    /// A histogram of `bins` bins on [min(values), max(values)] holding all the (finite) values,
    /// so its PDF integrates to 1 (`from_zero`: the range starts at min(0, min)). A constant sample v
    /// gets the range [v - |v|/2, v + |v|/2] ([-0.5, 0.5] for v = 0).
    static Histogram from_data(std::span<const double> values, std::size_t bins, bool from_zero = false) {
        double lo = INFINITY, hi = -INFINITY;
        for (double v : values)
            if (std::isfinite(v)) {
                lo = std::min(lo, v);
                hi = std::max(hi, v);
            }
        if (!(lo <= hi)) grainflow::detail::fail("histogram from data: no finite value among {} given", values.size());
        if (from_zero) lo = std::min(lo, 0.0);
        if (hi == lo) {
            const double h = lo == 0.0 ? 0.5 : 0.5 * std::abs(lo);
            lo -= h;
            hi += h;
        }
        Histogram h(lo, hi, bins);
        h.add(values);
        return h;
    }

    void add(double x) {
        if (!std::isfinite(x)) {
            ++rejected_;
            return;
        }
        ++total_;
        if (x < lo_) {
            ++underflow_;
        } else if (x > hi_) {
            ++overflow_;
        } else {
            const auto k = std::min(static_cast<std::size_t>((x - lo_) / width_), counts_.size() - 1);
            ++counts_[k];
        }
    }
    void add(std::span<const double> xs) {
        for (double x : xs) add(x);
    }
    void clear() {
        std::fill(counts_.begin(), counts_.end(), 0);
        total_ = underflow_ = overflow_ = rejected_ = 0;
    }

    std::size_t bins() const { return counts_.size(); }
    double lo() const { return lo_; }
    double hi() const { return hi_; }
    double bin_width() const { return width_; }
    double bin_lo(std::size_t k) const { return lo_ + static_cast<double>(k) * width_; }
    double bin_centre(std::size_t k) const { return lo_ + (static_cast<double>(k) + 0.5) * width_; }
    std::uint64_t count(std::size_t k) const { return counts_[k]; }
    std::uint64_t total() const { return total_; }
    std::uint64_t underflow() const { return underflow_; }
    std::uint64_t overflow() const { return overflow_; }
    std::uint64_t rejected() const { return rejected_; }
    /// pdf_k = count_k / (total w); 0 when nothing was added.
    double pdf(std::size_t k) const {
        return total_ == 0 ? 0.0 : static_cast<double>(counts_[k]) / (static_cast<double>(total_) * width_);
    }
    std::vector<double> pdf() const {
        std::vector<double> p(bins());
        for (std::size_t k = 0; k < bins(); ++k) p[k] = pdf(k);
        return p;
    }
    /// Mean of the in-range values from the bin centres.
    double mean() const {
        double s = 0.0;
        std::uint64_t n = 0;
        for (std::size_t k = 0; k < bins(); ++k) {
            s += static_cast<double>(counts_[k]) * bin_centre(k);
            n += counts_[k];
        }
        return n == 0 ? 0.0 : s / static_cast<double>(n);
    }

    /// Restart state (core/state.hpp): the range, the bin counts and the tallies. The bin width
    /// is re-derived from them in `after_restore`.
    template <class V>
    void visit_state(V&& v) {
        v("lo", lo_);
        v("hi", hi_);
        v("counts", counts_);
        v("total", total_);
        v("underflow", underflow_);
        v("overflow", overflow_);
        v("rejected", rejected_);
    }
    /// After visit_state restored the state: checks the range and re-derives the bin width (the
    /// constructor's expression, so it is the same to the bit).
    void after_restore() {
        if (!(std::isfinite(lo_) && std::isfinite(hi_) && hi_ > lo_) || counts_.empty())
            grainflow::detail::fail("the restored histogram has the range [{}, {}] and {} bins: the checkpoint is "
                                    "damaged",
                                    lo_, hi_, counts_.size());
        width_ = (hi_ - lo_) / static_cast<double>(counts_.size());
    }

    /// Columns: bin_lo, bin_hi, bin_centre, count, pdf (units of the value, and 1/units for pdf).
    void write_csv(const std::filesystem::path& path, std::string_view value_name = "value") const {
        detail::CsvFile f(path, fmt::format("{0}_lo,{0}_hi,{0}_centre,count,pdf", value_name));
        for (std::size_t k = 0; k < bins(); ++k)
            f << bin_lo(k) << ',' << bin_lo(k) + width_ << ',' << bin_centre(k) << ',' << counts_[k] << ',' << pdf(k)
              << '\n';
        f.close();
    }

private:
    double lo_ = 0.0, hi_ = 1.0, width_ = 1.0;
    std::vector<std::uint64_t> counts_ = std::vector<std::uint64_t>(1, 0);
    std::uint64_t total_ = 0, underflow_ = 0, overflow_ = 0, rejected_ = 0;
};

/// Magnitudes |v| of a span of vectors into `out` (resized; reuse it between samples to avoid
/// allocation): the input of a contact-force or drag-force PDF.
template <class V>
void magnitudes(std::span<const V> vectors, std::vector<double>& out) {
    out.resize(vectors.size());
    for (std::size_t i = 0; i < vectors.size(); ++i) out[i] = vectors[i].norm();
}

}  // namespace grainflow::analysis
