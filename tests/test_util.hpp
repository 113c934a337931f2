// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Shared helpers for the tests: seeded random geometries and an independent MSM solve.
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <random>

#include "touchless/msm.hpp"

namespace touchless::test {

//! Random non-overlapping target sphere set (dynamic), centres in a 10 m cube.
inline SphereSet<Eigen::Dynamic> random_target(std::mt19937& rng, int n) {
  std::uniform_real_distribution<double> pos(-5.0, 5.0), rad(0.2, 1.5);
  Eigen::VectorXd R(n);
  Eigen::Matrix3Xd p(3, n);
  for (int i = 0; i < n; ++i) {
    for (int tries = 0;; ++tries) {
      R[i] = rad(rng) / (1.0 + 0.2 * n);
      p.col(i) = Eigen::Vector3d(pos(rng), pos(rng), pos(rng));
      bool ok = true;
      for (int j = 0; j < i; ++j) ok = ok && (p.col(i) - p.col(j)).norm() > 1.05 * (R[i] + R[j]);
      if (ok) break;
    }
  }
  return SphereSet<Eigen::Dynamic>(R, p);
}

//! Random servicer centre 9..30 m from the target reference point.
inline Eigen::Vector3d random_servicer_position(std::mt19937& rng) {
  std::normal_distribution<double> g(0, 1);
  std::uniform_real_distribution<double> dist(9.0, 30.0);
  Eigen::Vector3d u(g(rng), g(rng), g(rng));
  return u.normalized() * dist(rng);
}

//! Independent reference: full elastance, Cholesky, direct charges, eq (4) sums.
struct DirectMsm {
  Eigen::VectorXd q;
  Eigen::Vector3d F_T, L_T;
};

inline DirectMsm direct_msm(const Eigen::VectorXd& R_all, const Eigen::Matrix3Xd& p_all, int nS,
                            const Eigen::VectorXd& phi, double k_c) {
  const int n = int(R_all.size());
  Eigen::MatrixXd S(n, n);
  for (int k = 0; k < n; ++k)
    for (int l = 0; l < n; ++l) S(k, l) = k == l ? 1.0 / R_all[k] : 1.0 / (p_all.col(k) - p_all.col(l)).norm();
  DirectMsm out;
  out.q = (k_c * S).llt().solve(phi);
  out.F_T.setZero();
  out.L_T.setZero();
  for (int i = nS; i < n; ++i)
    for (int j = 0; j < nS; ++j) {
      const Eigen::Vector3d d = p_all.col(i) - p_all.col(j);
      const Eigen::Vector3d F = k_c * out.q[j] * out.q[i] * d / std::pow(d.norm(), 3);
      out.F_T += F;
      out.L_T += p_all.col(i).cross(F);
    }
  return out;
}

inline double rel_err(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  return (a - b).norm() / std::max(b.norm(), 1e-300);
}

}  // namespace touchless::test
