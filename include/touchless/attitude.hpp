// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Rigid-body attitude, docs/model.md §3. Quaternions are Euler parameters, scalar first,
// beta_BN = (b0, b1, b2, b3), Schaub & Junkins convention: [BN] maps N components to B.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>

#include "touchless/errors.hpp"

namespace touchless {

using Quat = Eigen::Vector4d;  //!< Euler parameters, scalar first

//! Throws InvalidInput unless beta is finite and not (near) zero.
inline void validate_quaternion(const Quat& beta, const std::string& field = "quat_BN") {
  detail::require_finite_vec(field, beta);
  const double n = beta.norm();
  if (!(n > 1e-12)) detail::fail(field + ".norm", n, "quaternion must be non-zero");
}

inline Quat normalized(const Quat& beta) { return beta / beta.norm(); }

//! Direction cosine matrix [BN] (N components -> B components).
inline Eigen::Matrix3d dcm_BN(const Quat& b) {
  const double b0 = b[0], b1 = b[1], b2 = b[2], b3 = b[3];
  Eigen::Matrix3d C;
  C << b0 * b0 + b1 * b1 - b2 * b2 - b3 * b3, 2 * (b1 * b2 + b0 * b3), 2 * (b1 * b3 - b0 * b2),
      2 * (b1 * b2 - b0 * b3), b0 * b0 - b1 * b1 + b2 * b2 - b3 * b3, 2 * (b2 * b3 + b0 * b1),
      2 * (b1 * b3 + b0 * b2), 2 * (b2 * b3 - b0 * b1), b0 * b0 - b1 * b1 - b2 * b2 + b3 * b3;
  return C;
}

//! Euler parameters (scalar first, b0 >= 0) of a direction cosine matrix [BN] (Sheppard's
//! method: the largest of the four squares first, so no division by a small number).
inline Quat quat_from_dcm(const Eigen::Matrix3d& C) {
  const double tr = C.trace();
  const Eigen::Vector4d b2((1 + tr) / 4, (1 + 2 * C(0, 0) - tr) / 4, (1 + 2 * C(1, 1) - tr) / 4,
                           (1 + 2 * C(2, 2) - tr) / 4);
  Eigen::Index i;
  b2.maxCoeff(&i);
  const double bi = std::sqrt(b2[i]), k = 1 / (4 * bi);
  const double s12 = C(1, 2) - C(2, 1), s20 = C(2, 0) - C(0, 2), s01 = C(0, 1) - C(1, 0);
  const double p01 = C(0, 1) + C(1, 0), p20 = C(2, 0) + C(0, 2), p12 = C(1, 2) + C(2, 1);
  Quat b;
  if (i == 0) b << bi, s12 * k, s20 * k, s01 * k;
  if (i == 1) b << s12 * k, bi, p01 * k, p20 * k;
  if (i == 2) b << s20 * k, p01 * k, bi, p12 * k;
  if (i == 3) b << s01 * k, p20 * k, p12 * k, bi;
  return b[0] < 0 ? Quat(-b) : b;
}

//! Throws InvalidInput unless the modified Rodrigues parameters sigma are finite and small
//! enough that (1 + |sigma|^2)^2 stays in double range.
inline void validate_mrp(const Eigen::Vector3d& sigma, const std::string& field = "sigma_BN") {
  detail::require_finite_vec(field, sigma);
  const double s2 = sigma.squaredNorm();
  if (!std::isfinite((1.0 + s2) * (1.0 + s2))) detail::fail(field + ".norm", std::sqrt(s2), "too large");
}

//! Direction cosine matrix [BN] of the modified Rodrigues parameters sigma_BN (Schaub &
//! Junkins eq 3.153): [BN] = I + (8 [s~]^2 - 4 (1 - s^2) [s~]) / (1 + s^2)^2. Any finite
//! sigma (|sigma| > 1 is the shadow set of the same attitude); Basilisk's attitude convention.
inline Eigen::Matrix3d dcm_BN_from_mrp(const Eigen::Vector3d& sigma_BN) {
  const double s2 = sigma_BN.squaredNorm();
  Eigen::Matrix3d t;  // [s~]: t v = sigma x v
  t << 0, -sigma_BN.z(), sigma_BN.y(), sigma_BN.z(), 0, -sigma_BN.x(), -sigma_BN.y(), sigma_BN.x(), 0;
  return Eigen::Matrix3d::Identity() + (8.0 * t * t - 4.0 * (1.0 - s2) * t) / ((1.0 + s2) * (1.0 + s2));
}

//! Kinematics beta_dot = 1/2 beta (x) (0, omega_BN_B)  (omega in B components).
inline Quat quat_rate(const Quat& b, const Eigen::Vector3d& w) {
  return 0.5 * Quat(-b[1] * w[0] - b[2] * w[1] - b[3] * w[2], b[0] * w[0] - b[3] * w[1] + b[2] * w[2],
                    b[3] * w[0] + b[0] * w[1] - b[1] * w[2], -b[2] * w[0] + b[1] * w[1] + b[0] * w[2]);
}

//! Euler's equations I w_dot = -w x I w + L, with full inertia (I_inv precomputed).
inline Eigen::Vector3d omega_rate(const Eigen::Matrix3d& I, const Eigen::Matrix3d& I_inv,
                                  const Eigen::Vector3d& w, const Eigen::Vector3d& L_B) {
  return I_inv * (L_B - w.cross(I * w));
}

//! Rotational kinetic energy T = 1/2 w^T I w [J].
inline double kinetic_energy(const Eigen::Matrix3d& I, const Eigen::Vector3d& w) {
  return 0.5 * w.dot(I * w);
}

//! Inertial angular momentum H_N = [NB] I w [N m s].
inline Eigen::Vector3d momentum_N(const Eigen::Matrix3d& I, const Quat& beta, const Eigen::Vector3d& w) {
  return dcm_BN(beta).transpose() * (I * w);
}

}  // namespace touchless
