// The marginalisation prior against the Schur complement computed by hand on a linear
// problem, and the one-landmark-at-a-time elimination against the dense one.
#include <ceres/autodiff_cost_function.h>

#include "efio/backend/marginalization.hpp"
#undef CHECK  // glog's CHECK, from Ceres

#include <catch2/catch.hpp>

#include <random>

namespace {

// r = A_x x + A_y y − c: a linear factor on two 3-vectors (or on one when A_y is zero-size).
struct Linear {
  Eigen::Matrix3d A, B;
  Eigen::Vector3d c;
  template <class T>
  bool operator()(const T* x, const T* y, T* r) const {
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> X(x), Y(y);
    Eigen::Map<Eigen::Matrix<T, 3, 1>> R(r);
    R = A.cast<T>() * X + B.cast<T>() * Y - c.cast<T>();
    return true;
  }
};

Eigen::Matrix3d randomMatrix(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Matrix3d m;
  for (int i = 0; i < 9; ++i) m.data()[i] = n(rng);
  return m;
}

}  // namespace

TEST_CASE("the marginalisation prior is the Schur complement, eliminating landmarks one at a time or densely", "[backend]") {
  std::mt19937_64 rng(11);
  // Two kept blocks a, b; one dropped "pose" p; three dropped "landmarks" l0..l2, each
  // linked to a, b and p by its own factors (as reprojections link a landmark to poses).
  std::array<double, 3> a{0.1, 0.2, 0.3}, b{-0.4, 0.5, 0.1}, p{0.3, -0.2, 0.7};
  std::array<std::array<double, 3>, 3> l{{{1, 2, 3}, {-1, 0.5, 2}, {0.2, 0.1, -0.3}}};
  std::vector<std::unique_ptr<ceres::CostFunction>> owned;
  std::vector<efio::backend::LinearizedFactor> factors;
  // The stacked linear system r = J x − c over x = [a b p l0 l1 l2], built alongside.
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(0, 18);
  Eigen::VectorXd c(0);
  auto add = [&](double* x, int xi, double* y, int yi) {
    Linear f{randomMatrix(rng), randomMatrix(rng), Eigen::Vector3d::Random()};
    owned.emplace_back(new ceres::AutoDiffCostFunction<Linear, 3, 3, 3>(new Linear(f)));
    factors.push_back({owned.back().get(), {x, y}});
    J.conservativeResize(J.rows() + 3, 18);
    c.conservativeResize(c.size() + 3);
    J.bottomRows(3).setZero();
    J.block(J.rows() - 3, 3 * xi, 3, 3) = f.A;
    J.block(J.rows() - 3, 3 * yi, 3, 3) = f.B;
    c.tail(3) = f.c;
  };
  add(a.data(), 0, p.data(), 2);
  add(b.data(), 1, p.data(), 2);
  for (int k = 0; k < 3; ++k) {
    add(a.data(), 0, l[k].data(), 3 + k);
    add(b.data(), 1, l[k].data(), 3 + k);
    add(p.data(), 2, l[k].data(), 3 + k);
  }
  std::vector<double*> blocks = {a.data(), b.data(), p.data(), l[0].data(), l[1].data(), l[2].data()};
  const std::vector<int> sizes(6, 3);
  const std::vector<const ceres::Manifold*> manifolds(6, nullptr);
  const std::vector<bool> drop = {false, false, true, true, true, true};

  // By hand: H = JᵀJ, g = Jᵀ(J x0 − c), H* = Hkk − Hkm Hmm⁻¹ Hmk, g* likewise; the prior's
  // cost ½|r|² must equal ½ δᵀH*δ + g*ᵀδ + const, i.e. its JᵀJ = H* and Jᵀr0 = g*.
  Eigen::VectorXd x0(18);
  for (int k = 0; k < 6; ++k) x0.segment<3>(3 * k) = Eigen::Map<Eigen::Vector3d>(blocks[static_cast<std::size_t>(k)]);
  const Eigen::MatrixXd H = J.transpose() * J;
  const Eigen::VectorXd g = J.transpose() * (J * x0 - c);
  const Eigen::MatrixXd Hmm = H.bottomRightCorner(12, 12), Hkm = H.topRightCorner(6, 12);
  const Eigen::MatrixXd H_star = H.topLeftCorner(6, 6) - Hkm * Hmm.inverse() * Hkm.transpose();
  const Eigen::VectorXd g_star = g.head(6) - Hkm * Hmm.inverse() * g.tail(12);

  for (const bool one_at_a_time : {false, true}) {
    const std::vector<bool> local = {false, false, false, one_at_a_time, one_at_a_time, one_at_a_time};
    const efio::backend::MarginalizationPrior prior(factors, blocks, sizes, manifolds, drop, local);
    REQUIRE(prior.num_residuals() == 6);
    REQUIRE(prior.blocks() == std::vector<double*>{a.data(), b.data()});
    Eigen::VectorXd r(6);
    Eigen::Matrix<double, 6, 3, Eigen::RowMajor> Ja, Jb;
    double* jacobians[2] = {Ja.data(), Jb.data()};
    const double* params[2] = {a.data(), b.data()};
    prior.Evaluate(params, r.data(), jacobians);
    Eigen::MatrixXd Jp(6, 6);
    Jp << Ja, Jb;
    INFO("one landmark at a time: " << one_at_a_time);
    CHECK((Jp.transpose() * Jp - H_star).norm() < 1e-9 * H_star.norm());
    CHECK((Jp.transpose() * r - g_star).norm() < 1e-9 * g_star.norm());
  }
}
