#pragma once
// Marginalisation of states leaving the sliding window into a linear prior (the Schur
// complement), as in OKVIS and VINS-Mono. The residual blocks touching the blocks to drop
// are linearised at the current estimate, in the tangent space of every block:
//   H = JᵀJ, b = Jᵀr;  H* = Hkk − Hkm Hmm⁻¹ Hmk,  b* = bk − Hkm Hmm⁻¹ bm
// and H* = J*ᵀJ*, r* = J*⁻ᵀ b* give the prior r(x) = r* + J* (x ⊟ x0) on the kept blocks.
#include <algorithm>
#include <map>
#include <vector>

#include <ceres/cost_function.h>
#include <ceres/manifold.h>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

namespace efio::backend {

struct LinearizedFactor {
  const ceres::CostFunction* cost;     ///< not owned
  std::vector<double*> blocks;         ///< its parameter blocks
};

class MarginalizationPrior final : public ceres::CostFunction {
 public:
  /// `blocks`: every block the factors touch, with its ambient size and manifold (nullptr:
  /// Euclidean); `drop`: which of them to marginalise. `local` marks dropped blocks that
  /// each factor touches at most one of (landmarks): they are eliminated one at a time
  /// first, so the cost grows with their number, not its cube.
  MarginalizationPrior(const std::vector<LinearizedFactor>& factors, const std::vector<double*>& blocks,
                       const std::vector<int>& sizes, const std::vector<const ceres::Manifold*>& manifolds,
                       const std::vector<bool>& drop, const std::vector<bool>& local = {}) {
    const auto isLocal = [&](std::size_t i) { return i < local.size() && local[i]; };
    // Tangent offsets of the dense blocks, dropped ones first; local blocks by themselves.
    std::map<double*, int> index;
    for (std::size_t i = 0; i < blocks.size(); ++i) index[blocks[i]] = static_cast<int>(i);
    std::vector<int> tangent(blocks.size()), offset(blocks.size(), -1);
    int nm = 0, nk = 0;
    for (std::size_t i = 0; i < blocks.size(); ++i) {
      tangent[i] = manifolds[i] ? manifolds[i]->TangentSize() : sizes[i];
      if (drop[i] && !isLocal(i)) {
        offset[i] = nm;
        nm += tangent[i];
      }
    }
    for (std::size_t i = 0; i < blocks.size(); ++i)
      if (!drop[i]) {
        offset[i] = nm + nk;
        nk += tangent[i];
      }
    const int n = nm + nk;
    struct Local {
      Eigen::MatrixXd Hll, Hdl;
      Eigen::VectorXd gl;
    };
    std::map<std::size_t, Local> locals;
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n);
    Eigen::VectorXd g = Eigen::VectorXd::Zero(n);
    for (const auto& f : factors) {
      const int m = f.cost->num_residuals();
      const auto& bs = f.cost->parameter_block_sizes();
      std::vector<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> J(bs.size());
      std::vector<double*> Jp;
      for (std::size_t b = 0; b < bs.size(); ++b) {
        J[b].resize(m, bs[b]);
        Jp.push_back(J[b].data());
      }
      Eigen::VectorXd r(m);
      f.cost->Evaluate(f.blocks.data(), r.data(), Jp.data());
      std::vector<Eigen::MatrixXd> Jt(bs.size());  // in the tangent spaces
      std::vector<std::size_t> which(bs.size());
      Local* loc = nullptr;
      std::size_t loc_b = 0;
      for (std::size_t b = 0; b < bs.size(); ++b) {
        which[b] = static_cast<std::size_t>(index.at(f.blocks[b]));
        Jt[b] = J[b] * plusJacobian(f.blocks[b], bs[b], manifolds[which[b]]);
        if (isLocal(which[b])) {
          auto& l = locals[which[b]];
          if (l.Hll.size() == 0) {
            l.Hll = Eigen::MatrixXd::Zero(tangent[which[b]], tangent[which[b]]);
            l.Hdl = Eigen::MatrixXd::Zero(n, tangent[which[b]]);
            l.gl = Eigen::VectorXd::Zero(tangent[which[b]]);
          }
          loc = &l;
          loc_b = b;
        }
      }
      for (std::size_t a = 0; a < bs.size(); ++a) {
        if (loc && a == loc_b) continue;
        const int oa = offset[which[a]], ta = tangent[which[a]];
        g.segment(oa, ta) += Jt[a].transpose() * r;
        for (std::size_t b = 0; b < bs.size(); ++b)
          if (!(loc && b == loc_b)) H.block(oa, offset[which[b]], ta, tangent[which[b]]) += Jt[a].transpose() * Jt[b];
        if (loc) loc->Hdl.middleRows(oa, ta) += Jt[a].transpose() * Jt[loc_b];
      }
      if (loc) {
        loc->Hll += Jt[loc_b].transpose() * Jt[loc_b];
        loc->gl += Jt[loc_b].transpose() * r;
      }
    }
    // The local blocks first, each by its own small Schur complement.
    for (const auto& [i, l] : locals) {
      const Eigen::MatrixXd inv = pseudoInverse(l.Hll);
      H -= l.Hdl * inv * l.Hdl.transpose();
      g -= l.Hdl * inv * l.gl;
    }
    // Schur complement onto the kept blocks.
    const Eigen::MatrixXd Hmm_inv = pseudoInverse(H.topLeftCorner(nm, nm));
    const Eigen::MatrixXd Hkm = H.bottomLeftCorner(nk, nm);
    const Eigen::MatrixXd Hs = H.bottomRightCorner(nk, nk) - Hkm * Hmm_inv * Hkm.transpose();
    const Eigen::VectorXd gs = g.tail(nk) - Hkm * Hmm_inv * g.head(nm);
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (Hs + Hs.transpose()));
    const Eigen::VectorXd lambda = (es.eigenvalues().array() > 1e-8).select(es.eigenvalues().array(), 0.0);
    const Eigen::VectorXd s = lambda.cwiseSqrt(), s_inv = (lambda.array() > 0).select(s.array().inverse(), 0.0);
    J_ = s.asDiagonal() * es.eigenvectors().transpose();
    r0_ = s_inv.asDiagonal() * es.eigenvectors().transpose() * gs;
    // The kept blocks, their linearisation points and manifolds.
    for (std::size_t i = 0; i < blocks.size(); ++i) {
      if (drop[i]) continue;
      kept_.push_back(blocks[i]);
      kept_size_.push_back(sizes[i]);
      kept_tangent_.push_back(tangent[i]);
      kept_manifold_.push_back(manifolds[i]);
      x0_.emplace_back(blocks[i], blocks[i] + sizes[i]);
      mutable_parameter_block_sizes()->push_back(sizes[i]);
    }
    set_num_residuals(nk);
  }

  /// The blocks the prior constrains, in the order of its parameters.
  const std::vector<double*>& blocks() const { return kept_; }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const int nk = num_residuals();
    Eigen::VectorXd delta(nk);
    int off = 0;
    for (std::size_t i = 0; i < kept_.size(); ++i) {
      const int t = kept_tangent_[i];
      if (kept_manifold_[i]) {
        kept_manifold_[i]->Minus(parameters[i], x0_[i].data(), delta.data() + off);
      } else {
        for (int k = 0; k < t; ++k) delta[off + k] = parameters[i][k] - x0_[i][static_cast<std::size_t>(k)];
      }
      off += t;
    }
    Eigen::Map<Eigen::VectorXd>(residuals, nk) = r0_ + J_ * delta;
    if (!jacobians) return true;
    off = 0;
    for (std::size_t i = 0; i < kept_.size(); ++i) {
      const int t = kept_tangent_[i];
      if (jacobians[i]) {
        // Ceres multiplies the ambient Jacobian by PlusJacobian; giving J_tangent · P⁺ makes
        // that product J_tangent (P has full column rank).
        const Eigen::MatrixXd P = plusJacobian(parameters[i], kept_size_[i], kept_manifold_[i]);
        const Eigen::MatrixXd P_pinv = (P.transpose() * P).inverse() * P.transpose();
        Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(jacobians[i], nk, kept_size_[i]) =
            J_.middleCols(off, t) * P_pinv;
      }
      off += t;
    }
    return true;
  }

 private:
  // The inverse on the range of a symmetric positive semi-definite matrix.
  static Eigen::MatrixXd pseudoInverse(const Eigen::MatrixXd& A) {
    if (A.size() == 0) return A;
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> e(0.5 * (A + A.transpose()));
    const double floor = 1e-12 * std::max(1.0, e.eigenvalues().maxCoeff());
    const Eigen::VectorXd inv = (e.eigenvalues().array() > floor).select(e.eigenvalues().array().inverse(), 0.0);
    return e.eigenvectors() * inv.asDiagonal() * e.eigenvectors().transpose();
  }

  static Eigen::MatrixXd plusJacobian(const double* x, int size, const ceres::Manifold* m) {
    if (!m) return Eigen::MatrixXd::Identity(size, size);
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> P(size, m->TangentSize());
    m->PlusJacobian(x, P.data());
    return P;
  }

  Eigen::MatrixXd J_;
  Eigen::VectorXd r0_;
  std::vector<double*> kept_;
  std::vector<int> kept_size_, kept_tangent_;
  std::vector<const ceres::Manifold*> kept_manifold_;
  std::vector<std::vector<double>> x0_;
};

}  // namespace efio::backend
