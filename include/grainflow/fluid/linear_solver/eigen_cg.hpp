#pragma once
#include <grainflow/core/execution.hpp>
#include <grainflow/fluid/linear_solver/stencil.hpp>
#include <Eigen/IterativeLinearSolvers>
#include <Eigen/Sparse>
#include <cmath>
#include <memory>
#include <span>
#include <string_view>
#include <vector>

namespace grainflow::fluid::solvers {

/// Eigen's ConjugateGradient with its diagonal (Jacobi) preconditioner, on the open cells only:
/// the reference the multigrid is measured against. Stops at the same ||r||_2 <= tol * scale.
class EigenCG {
public:
    static constexpr std::string_view name() { return "eigen-jacobi-cg"; }
    /// The threads of its own residual products. Eigen's conjugate gradient on a lower-triangle
    /// matrix runs serially whatever the context.
    void set_execution(const ExecutionContext& e) { threads_ = e.thread_count(); }

    void setup(const StencilSystem& a) {
        fine_ = &a;
        const Index n = a.size();
        map_.assign(static_cast<std::size_t>(n), -1);
        Index m = 0;
        for (Index i = 0; i < n; ++i)
            if (a.active[i]) map_[i] = m++;
        std::vector<Eigen::Triplet<double>> t;
        t.reserve(static_cast<std::size_t>(7 * m));
        const Index sy = a.nx, sz = static_cast<Index>(a.nx) * a.ny;
        for (int k = 0; k < a.nz; ++k)
            for (int j = 0; j < a.ny; ++j)
                for (int i = 0; i < a.nx; ++i) {
                    const Index c = i + sy * j + sz * k;
                    if (map_[c] < 0) continue;
                    t.emplace_back(map_[c], map_[c], a.diag[c]);
                    auto couple = [&](Index o, double v) {
                        if (map_[o] < 0 || v == 0.0) return;
                        t.emplace_back(map_[c], map_[o], -v);
                        t.emplace_back(map_[o], map_[c], -v);
                    };
                    if (i + 1 < a.nx) couple(c + 1, a.cx[c]);
                    if (j + 1 < a.ny) couple(c + sy, a.cy[c]);
                    if (k + 1 < a.nz) couple(c + sz, a.cz[c]);
                }
        mat_.resize(m, m);
        mat_.setFromTriplets(t.begin(), t.end());
        if (!cg_) cg_ = std::make_unique<Cg>();
        cg_->compute(mat_);
        b_.resize(m);
        x_.resize(m);
    }

    SolveStats solve(const StencilSystem& a, std::span<const double> b, std::span<double> x, const SolveControl& c) {
        if (fine_ != &a) setup(a);
        for (Index i = 0; i < a.size(); ++i)
            if (map_[i] >= 0) b_[map_[i]] = b[i], x_[map_[i]] = x[i];
        SolveStats st;
        const double r0 = residual(a, b, x);
        st.initial_residual = r0 / c.scale;
        const double bn = b_.norm();
        if (r0 <= c.tolerance * c.scale || bn == 0.0) {
            st.converged = true;
            st.final_residual = st.initial_residual;
            return st;
        }
        cg_->setTolerance(std::max(c.tolerance * c.scale, c.relative_tolerance * r0) / bn);
        cg_->setMaxIterations(c.max_iterations);
        x_ = cg_->solveWithGuess(b_, x_);
        for (Index i = 0; i < a.size(); ++i)
            if (map_[i] >= 0) x[i] = x_[map_[i]];
        st.iterations = static_cast<int>(cg_->iterations());
        st.final_residual = residual(a, b, x) / c.scale;
        st.converged = st.final_residual * c.scale <= 1.0000001 * std::max(c.tolerance * c.scale, c.relative_tolerance * r0);
        return st;
    }

private:
    std::vector<double> ax_;
    double residual(const StencilSystem& a, std::span<const double> b, std::span<const double> x) {
        ax_.resize(b.size());
        a.apply(x, ax_, threads_);
        double rr = 0.0;
        for (std::size_t i = 0; i < b.size(); ++i)
            if (a.active[i]) rr += (b[i] - ax_[i]) * (b[i] - ax_[i]);
        return std::sqrt(rr);
    }
    const StencilSystem* fine_ = nullptr;
    int threads_ = ExecutionContext{}.thread_count();
    std::vector<Index> map_;
    Eigen::SparseMatrix<double, Eigen::RowMajor> mat_;
    using Cg = Eigen::ConjugateGradient<Eigen::SparseMatrix<double, Eigen::RowMajor>, Eigen::Lower | Eigen::Upper>;
    std::unique_ptr<Cg> cg_;  // Eigen's solvers are not movable
    Eigen::VectorXd b_, x_;
};

}  // namespace grainflow::fluid::solvers
