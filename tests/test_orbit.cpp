// SPDX-License-Identifier: BSD-3-Clause
// LROE map, B(t) and the CW equations (docs/model.md §4, paper eqs 12-17).
#include <catch2/catch.hpp>
#include <random>

#include "touchless/orbit.hpp"

using namespace touchless;

namespace {
Vector6d random_X(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-30, 30);
  Vector6d X;
  for (int i = 0; i < 6; ++i) X[i] = u(rng);
  return X;
}
}  // namespace

TEST_CASE("LROE round trip X -> (r, v) -> X", "[orbit]") {
  std::mt19937 rng(5);
  const double n = kMeanMotionGEO;
  for (int k = 0; k < 200; ++k) {
    const Vector6d X = random_X(rng);
    const double t = std::uniform_real_distribution<double>(0, 864000)(rng);
    Eigen::Vector3d r, v;
    lroe_to_rv(X, n, t, r, v);
    CHECK((rv_to_lroe(r, v, n, t) - X).cwiseAbs().maxCoeff() < 1e-9);
  }
}

TEST_CASE("B(t) is the velocity Jacobian of the inverse map; dX/dr its position Jacobian", "[orbit]") {
  const double n = kMeanMotionGEO, t = 37000.0, h = 1e-7;
  const Eigen::Vector3d r(3, 17.5, -4), v(1e-3, -2e-3, 5e-4);
  const Matrix63d B = lroe_B(n, t), D = lroe_dX_dr(n, t);
  for (int j = 0; j < 3; ++j) {
    const Eigen::Vector3d e = Eigen::Vector3d::Unit(j);
    const Vector6d fdv = (rv_to_lroe(r, v + h * e, n, t) - rv_to_lroe(r, v - h * e, n, t)) / (2 * h);
    const Vector6d fdr = (rv_to_lroe(r + 1e-3 * e, v, n, t) - rv_to_lroe(r - 1e-3 * e, v, n, t)) / 2e-3;
    CHECK((fdv - B.col(j)).norm() < 1e-6 * B.col(j).norm() + 1e-6);
    CHECK((fdr - D.col(j)).norm() < 1e-8 * (1 + D.col(j).norm()));
  }
}

TEST_CASE("Eq (12) satisfies the CW equations; X is constant without forcing", "[orbit]") {
  std::mt19937 rng(6);
  const double n = kMeanMotionGEO, h = 10.0;
  for (int k = 0; k < 20; ++k) {
    const Vector6d X = random_X(rng);
    const double t = std::uniform_real_distribution<double>(100, 864000)(rng);
    Eigen::Vector3d r0, v0, rp, vp, rm, vm;
    lroe_to_rv(X, n, t, r0, v0);
    lroe_to_rv(X, n, t + h, rp, vp);
    lroe_to_rv(X, n, t - h, rm, vm);
    const Eigen::Vector3d acc_fd = (vp - vm) / (2 * h);
    const Eigen::Vector3d vel_fd = (rp - rm) / (2 * h);
    const Eigen::Vector3d acc = cw_acceleration(n, r0, v0);
    CHECK((vel_fd - v0).norm() < 1e-9 * (1 + v0.norm()));
    CHECK((acc_fd - acc).norm() < 1e-6 * acc.norm() + 1e-13);
  }
}

TEST_CASE("Feedback (16) drives X toward X_r and vanishes at it", "[orbit]") {
  const double n = kMeanMotionGEO, t = 5000;
  const Vector6d K = lroe_gain_diag(n);
  Vector6d Xr;
  Xr << 0, 0, 0, 17.5, 0, 0;
  CHECK(lroe_feedback(Xr, Xr, n, t, K).norm() == 0.0);
  Vector6d X = Xr;
  X[3] += 0.1;
  const Eigen::Vector3d u = lroe_feedback(X, Xr, n, t, K);
  // d/dt (1/2 dX^T dX) = dX^T B u < 0: the error decreases.
  CHECK((X - Xr).dot(lroe_B(n, t) * u) < 0);
  CHECK(K[2] == Approx(30 * n * 1e4));
  const Matrix36d P = lroe_pinv(lroe_B(n, t));
  CHECK((P * lroe_B(n, t) - Eigen::Matrix3d::Identity()).norm() < 1e-10);
  // The closed form the engine uses equals the general pseudo-inverse, early and late.
  for (const double tt : {0.0, 1234.5, t, 86400.0 * 10}) {
    const Matrix36d Pg = lroe_pinv(lroe_B(n, tt));
    const Matrix36d Pc = lroe_pinv(n, std::cos(n * tt), std::sin(n * tt), tt);
    INFO("t = " << tt);
    CHECK((Pc - Pg).norm() <= 1e-12 * Pg.norm());
  }
}
