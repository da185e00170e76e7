#pragma once
// Numerical minimum fluidization velocity by tangent intersection on the dP-Us curve.
#include <grainflow/analysis/csv.hpp>
#include <grainflow/concepts/analyser.hpp>
#include <grainflow/core/error.hpp>
#include <algorithm>
#include <array>
#include <utility>
#include <cmath>
#include <limits>
#include <optional>
#include <vector>

namespace grainflow::analysis {

/// Minimum fluidization velocity from (Us, dP) points: the intersection of the fixed-bed line
/// (the rising branch) with the fluidized plateau.
///
/// - Points are sorted by Us. The first k points form the fixed-bed branch, the others the
///   fluidized branch. The fixed-bed line is a least-squares fit dP = a Us (through the origin,
///   default: no flow, no pressure drop) or dP = a Us + b. The plateau is the mean dP of its
///   points (horizontal, default) or a least-squares line.
/// - k is given (`fixed_bed_points`) or chosen: every split with enough points on each branch
///   (1 per fitted parameter) is fitted, and the split with the smallest total squared residual
///   among those whose intersection lies between the last fixed-bed point and the first fluidized
///   point (the split is then self-consistent) wins; if no split is self-consistent, the smallest
///   residual wins and `consistent` is false.
class TangentIntersectionUmf {
public:
    static constexpr std::string_view name = "umf_tangent";

    struct Params {
        bool fixed_bed_through_origin = true;
        bool horizontal_plateau = true;
        std::optional<std::size_t> fixed_bed_points{};
    };
    struct Result {
        double umf = std::numeric_limits<double>::quiet_NaN();
        double pressure_drop = std::numeric_limits<double>::quiet_NaN();  ///< dP at the intersection
        double fixed_slope = 0.0, fixed_intercept = 0.0;
        double plateau_slope = 0.0, plateau_intercept = 0.0;
        std::size_t fixed_bed_points = 0, fluidized_points = 0;
        double residual = 0.0;  ///< total squared residual of both fits, Pa^2
        bool consistent = false;
    };

    TangentIntersectionUmf() : TangentIntersectionUmf(Params{}) {}
    explicit TangentIntersectionUmf(Params p) : p_(p) {}

    void add(double us, double dp) {
        if (!(std::isfinite(us) && std::isfinite(dp)))
            grainflow::detail::fail("Umf tangent intersection: point (Us = {}, dP = {}) is not finite", us, dp);
        points_.push_back({us, dp});
    }
    const std::vector<std::pair<double, double>>& points() const { return points_; }

    Result compute() const {
        auto pts = points_;
        std::sort(pts.begin(), pts.end());
        const std::size_t n = pts.size();
        const std::size_t min_fixed = p_.fixed_bed_through_origin ? 1 : 2;
        const std::size_t min_fluid = p_.horizontal_plateau ? 1 : 2;
        if (n < min_fixed + min_fluid)
            grainflow::detail::fail("Umf tangent intersection needs at least {} (Us, dP) points, got {}",
                                    min_fixed + min_fluid, n);
        std::size_t k_lo = min_fixed, k_hi = n - min_fluid;
        if (p_.fixed_bed_points) {
            const std::size_t k = *p_.fixed_bed_points;
            if (k < min_fixed || k > n - min_fluid)
                grainflow::detail::fail("Umf tangent intersection: fixed_bed_points = {} is out of range [{}, {}] for {} "
                                        "points", k, min_fixed, n - min_fluid, n);
            k_lo = k_hi = k;
        }
        Result best;
        bool have = false;
        for (std::size_t k = k_lo; k <= k_hi; ++k) {
            Result r = fit(pts, k);
            const bool better = !have || (r.consistent && !best.consistent) ||
                                (r.consistent == best.consistent && r.residual < best.residual);
            if (better) {
                best = r;
                have = true;
            }
        }
        return best;
    }

    /// The points (us_m_s, pressure_drop_pa, branch) followed by nothing else; the result is a
    /// scalar pair best put in a summary (umf, pressure_drop).
    void write_csv(const std::filesystem::path& path) const {
        const Result r = compute();
        auto pts = points_;
        std::sort(pts.begin(), pts.end());
        detail::CsvFile f(path, "us_m_s,pressure_drop_pa,branch,umf_m_s,fixed_slope_pa_s_m,fixed_intercept_pa,"
                                "plateau_slope_pa_s_m,plateau_intercept_pa");
        for (std::size_t i = 0; i < pts.size(); ++i)
            f << pts[i].first << ',' << pts[i].second << ',' << (i < r.fixed_bed_points ? "fixed" : "fluidized") << ','
              << r.umf << ',' << r.fixed_slope << ',' << r.fixed_intercept << ',' << r.plateau_slope << ','
              << r.plateau_intercept << '\n';
        f.close();
    }

    /// Restart state (core/state.hpp): the (Us, dP) points added so far (a sweep adds one per
    /// velocity step); the result is computed from them.
    template <class V>
    void visit_state(V&& v) {
        v("points", points_);
    }

private:
    // Least-squares line y = a x + b over [first, last); through the origin when `origin`,
    // horizontal when `flat`. Returns (a, b, squared residual).
    static std::array<double, 3> line(const std::vector<std::pair<double, double>>& pts, std::size_t first,
                                      std::size_t last, bool origin, bool flat) {
        double sx = 0, sy = 0, sxx = 0, sxy = 0;
        const double m = static_cast<double>(last - first);
        for (std::size_t i = first; i < last; ++i) {
            const auto [x, y] = pts[i];
            sx += x; sy += y; sxx += x * x; sxy += x * y;
        }
        double a = 0.0, b = 0.0;
        if (flat) {
            b = sy / m;
        } else if (origin) {
            a = sxx > 0.0 ? sxy / sxx : 0.0;
        } else {
            const double det = m * sxx - sx * sx;
            a = det > 0.0 ? (m * sxy - sx * sy) / det : 0.0;
            b = (sy - a * sx) / m;
        }
        double res = 0.0;
        for (std::size_t i = first; i < last; ++i) {
            const double e = pts[i].second - (a * pts[i].first + b);
            res += e * e;
        }
        return {a, b, res};
    }

    Result fit(const std::vector<std::pair<double, double>>& pts, std::size_t k) const {
        Result r;
        r.fixed_bed_points = k;
        r.fluidized_points = pts.size() - k;
        const auto f = line(pts, 0, k, p_.fixed_bed_through_origin, false);
        const auto g = line(pts, k, pts.size(), false, p_.horizontal_plateau);
        r.fixed_slope = f[0];
        r.fixed_intercept = f[1];
        r.plateau_slope = g[0];
        r.plateau_intercept = g[1];
        r.residual = f[2] + g[2];
        const double ds = r.fixed_slope - r.plateau_slope;
        if (ds > 0.0) {
            r.umf = (r.plateau_intercept - r.fixed_intercept) / ds;
            r.pressure_drop = r.fixed_slope * r.umf + r.fixed_intercept;
            r.consistent = r.umf >= pts[k - 1].first && r.umf <= pts[k].first;
        }
        return r;
    }

    Params p_;
    std::vector<std::pair<double, double>> points_;
};

static_assert(Analyser<TangentIntersectionUmf>);

}  // namespace grainflow::analysis
