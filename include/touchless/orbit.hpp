// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Relative orbit, docs/model.md §4, paper eqs (12)-(17): Clohessy-Wiltshire dynamics in the
// Hill frame H = {o_r, o_theta, o_h} and Linearized Relative Orbit Elements (LROE)
// X = [A1, A2, x_off, y_off, B1, B2] [m].
#include <Eigen/Core>
#include <Eigen/LU>
#include <cmath>

#include "touchless/errors.hpp"

namespace touchless {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix63d = Eigen::Matrix<double, 6, 3>;
using Matrix36d = Eigen::Matrix<double, 3, 6>;

//! cos and sin of one angle, computed once and shared by the functions below that take it
//! (the engine's right-hand side evaluates them once per call, docs/model.md §8).
struct CosSin {
  double c, s;
};
inline CosSin cos_sin(double angle) { return {std::cos(angle), std::sin(angle)}; }

//! Default GEO mean motion [rad/s] (docs/model.md §1).
inline constexpr double kMeanMotionGEO = 7.2921159e-5;

//! [m] The Earth's equatorial radius (EGM96, the radius its J2 is defined with): the one value
//! the engine uses, for J2, the shadow and the periapsis check.
inline constexpr double kEarthRadius_m = 6378136.3;

//! [m] The cylindrical Earth shadow's signed function at r_N [m] from the Earth's centre, for the
//! unit Sun direction sun_N: positive in sunlight, negative in the shadow (behind the Earth and
//! within kEarthRadius_m of the Sun line), zero on its boundary. Continuous, for root finding.
inline double earth_shadow_function_m(const Eigen::Vector3d& r_N_m, const Eigen::Vector3d& sun_N) {
  const double along = r_N_m.dot(sun_N);
  return along < 0 ? (r_N_m - along * sun_N).norm() - kEarthRadius_m : r_N_m.norm();
}

//! g(r_T) - g(r_S) for point-mass gravity, with r_S = r_T - rho, without the cancellation of
//! the direct difference (Battin's f(q)): exact to rounding for |rho| << |r|.
inline Eigen::Vector3d relative_gravity(double mu, const Eigen::Vector3d& r_T_N, const Eigen::Vector3d& rho_N) {
  // g(r_T) - g(r_S) = -mu [r_T/|r_T|^3 - r_S/|r_S|^3], r_S = r_T + d, d = -rho.
  const Eigen::Vector3d d = -rho_N;
  const Eigen::Vector3d r_S = r_T_N + d;
  const double rT2 = r_T_N.squaredNorm();
  const double q = d.dot(2 * r_T_N + d) / rT2;  // |r_S|^2/|r_T|^2 - 1
  const double s = std::pow(1 + q, 1.5);        // (|r_S|/|r_T|)^3
  const double f = q * (3 + 3 * q + q * q) / (1 + s);  // (|r_S|/|r_T|)^3 - 1
  const double rS3 = std::pow(r_S.squaredNorm(), 1.5);
  // r_T/|r_T|^3 - r_S/|r_S|^3 = (r_T (|r_S|^3/|r_T|^3) - r_S)/|r_S|^3 = (f r_T - d)/|r_S|^3
  return -mu * (f * r_T_N - d) / rS3;
}

//! True in the cylindrical shadow (earth_shadow_function_m < 0).
inline bool in_earth_shadow(const Eigen::Vector3d& r_N_m, const Eigen::Vector3d& sun_N) {
  return earth_shadow_function_m(r_N_m, sun_N) < 0;
}

//! CW acceleration (without forcing) of the servicer relative to the target, in H.
inline Eigen::Vector3d cw_acceleration(double n, const Eigen::Vector3d& r_H, const Eigen::Vector3d& v_H) {
  return {2 * n * v_H.y() + 3 * n * n * r_H.x(), -2 * n * v_H.x(), -n * n * r_H.z()};
}

//! Eq (12) and its time derivative: LROE -> (r_H [m], v_H [m/s]) at time t [s].
//! With c = cos(nt), s = sin(nt) given.
inline void lroe_to_rv(const Vector6d& X, double n, double c, double s, double t, Eigen::Vector3d& r_H,
                       Eigen::Vector3d& v_H) {
  const double A1 = X[0], A2 = X[1], xo = X[2], yo = X[3], B1 = X[4], B2 = X[5];
  r_H = {A1 * c - A2 * s + xo, -2 * A1 * s - 2 * A2 * c - 1.5 * n * t * xo + yo, B1 * c - B2 * s};
  v_H = {-n * A1 * s - n * A2 * c, -2 * n * A1 * c + 2 * n * A2 * s - 1.5 * n * xo, -n * B1 * s - n * B2 * c};
}

//! Eq (12): LROE -> (r_H [m], v_H [m/s]) at time t [s].
inline void lroe_to_rv(const Vector6d& X, double n, double t, Eigen::Vector3d& r_H, Eigen::Vector3d& v_H) {
  lroe_to_rv(X, n, std::cos(n * t), std::sin(n * t), t, r_H, v_H);
}

//! Inverse of eq (12) (docs/model.md §4) with c = cos(nt), s = sin(nt) given.
inline Vector6d rv_to_lroe(const Eigen::Vector3d& r, const Eigen::Vector3d& v, double n, double c, double s,
                           double t) {
  const double xo = 4 * r.x() + 2 * v.y() / n;
  const double A1 = c * (r.x() - xo) - s * v.x() / n;
  const double A2 = -s * (r.x() - xo) - c * v.x() / n;
  const double yo = r.y() + 2 * A1 * s + 2 * A2 * c + 1.5 * n * t * xo;
  const double B1 = c * r.z() - s * v.z() / n;
  const double B2 = -s * r.z() - c * v.z() / n;
  Vector6d X;
  X << A1, A2, xo, yo, B1, B2;
  return X;
}

//! Inverse of eq (12) (docs/model.md §4): (r_H, v_H) at time t -> LROE.
inline Vector6d rv_to_lroe(const Eigen::Vector3d& r, const Eigen::Vector3d& v, double n, double t) {
  return rv_to_lroe(r, v, n, std::cos(n * t), std::sin(n * t), t);
}

//! Eq (14) with c = cos(nt), s = sin(nt) given.
inline Matrix63d lroe_B(double n, double c, double s, double t) {
  Matrix63d B;
  B << -s, -2 * c, 0,  //
      -c, 2 * s, 0,    //
      0, 2, 0,         //
      -2, 3 * n * t, 0,  //
      0, 0, -s,        //
      0, 0, -c;
  return B / n;
}

//! Eq (14): X_dot = B(t) a_H, B = dX/dv of the inverse map (includes the 1/n factor).
inline Matrix63d lroe_B(double n, double t) { return lroe_B(n, std::cos(n * t), std::sin(n * t), t); }

//! dX/dr of the inverse map (the position Jacobian; with lroe_B it linearises X(r, v)).
inline Matrix63d lroe_dX_dr(double n, double t) {
  const double c = std::cos(n * t), s = std::sin(n * t);
  // x_off = 4x + 2 vy/n; x - x_off = -3x - 2vy/n.
  Matrix63d D;
  D << -3 * c, 0, 0,  //
      3 * s, 0, 0,    //
      4, 0, 0,        //
      6 * n * t, 1, 0,  // 2s(-3c) + 2c(3s) + 1.5nt*4
      0, 0, c,        //
      0, 0, -s;
  return D;
}

//! Eq (17): K = n 1e4 diag(1, 1, 30, 1, 1, 1).
inline Vector6d lroe_gain_diag(double n) {
  Vector6d k;
  k << 1, 1, 30, 1, 1, 1;
  return n * 1e4 * k;
}

//! Pseudo-inverse feedback matrix P = (B^T B)^-1 B^T (3x6) of eq (16).
inline Matrix36d lroe_pinv(const Matrix63d& B) {
  const Eigen::Matrix3d BtB = B.transpose() * B;
  return BtB.inverse() * B.transpose();  // 3x3 SPD, well conditioned for n t of days
}

//! The same P = (B^T B)^-1 B^T in closed form, c = cos(nt), s = sin(nt) given (the engine's;
//! a test checks it against the general one). With B = B0 / n (eq 14), B0^T B0 =
//! [[5, -6 tau, 0], [-6 tau, 8 + 9 tau^2, 0], [0, 0, 1]], tau = n t, whose 2x2 block has the
//! determinant 40 + 9 tau^2 > 0, so P = n (B0^T B0)^-1 B0^T.
inline Matrix36d lroe_pinv(double n, double c, double s, double t) {
  const double tau = n * t, inv_det = n / (40.0 + 9.0 * tau * tau);
  const double g00 = (8.0 + 9.0 * tau * tau) * inv_det, g01 = 6.0 * tau * inv_det, g11 = 5.0 * inv_det;
  // Rows of B0^T: (-s, -c, 0, -2, 0, 0), (-2c, 2s, 2, 3 tau, 0, 0), (0, 0, 0, 0, -s, -c).
  Matrix36d P;
  P << -g00 * s - 2 * g01 * c, -g00 * c + 2 * g01 * s, 2 * g01, -2 * g00 + 3 * tau * g01, 0, 0,  //
      -g01 * s - 2 * g11 * c, -g01 * c + 2 * g11 * s, 2 * g11, -2 * g01 + 3 * tau * g11, 0, 0,    //
      0, 0, 0, 0, -n * s, -n * c;
  return P;
}

//! Eq (16) with c = cos(nt), s = sin(nt) given: u = -(B^T B)^-1 B^T K (X - X_r) [m/s^2].
inline Eigen::Vector3d lroe_feedback(const Vector6d& X, const Vector6d& X_r, double n, double c, double s, double t,
                                     const Vector6d& K_diag) {
  return -lroe_pinv(n, c, s, t) * (K_diag.asDiagonal() * (X - X_r));
}

//! Eq (16): u = -(B^T B)^-1 B^T K (X - X_r) [m/s^2], K diagonal.
inline Eigen::Vector3d lroe_feedback(const Vector6d& X, const Vector6d& X_r, double n, double t,
                                     const Vector6d& K_diag) {
  return lroe_feedback(X, X_r, n, std::cos(n * t), std::sin(n * t), t, K_diag);
}

}  // namespace touchless
