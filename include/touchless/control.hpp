// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Lyapunov-optimal potential control, docs/model.md §5, paper eqs (9)-(11).
#include <Eigen/Core>
#include <cmath>

#include "touchless/attitude.hpp"
#include "touchless/errors.hpp"
#include "touchless/orbit.hpp"

namespace touchless {

//! Switching function s = phi_T * omega_hat^T L_ST_hat [V N m rad/s / V^2 ...]; the
//! V_dot term it controls is phi_S * s (docs/model.md §5).
inline double switching_function(const Eigen::Vector3d& omega_hat_B, const Eigen::Vector3d& L_ST_hat_B,
                                  double phi_T) {
  return phi_T * omega_hat_B.dot(L_ST_hat_B);
}

//! Lyapunov-optimal potential phi_S = -C_phi sign(s) (eq 11). At s == 0 both choices give
//! the same V_dot; the previous sign is kept (no chattering on an exact tie).
inline double lyapunov_potential(double s, double C_phi, double previous_sign = 1.0) {
  const double sg = s > 0 ? 1.0 : (s < 0 ? -1.0 : (previous_sign < 0 ? 1.0 : -1.0));
  return -C_phi * sg;
}

//! Potential coefficient C_phi [V]: bang-bang (phi_max), or the saturated ("tangent
//! saturation") law phi_max max(eps, (2/pi) atan(|omega_hat| / omega_sat)), docs/model.md §5.
inline double potential_coefficient(double phi_max, bool saturated, double omega_hat_norm, double eps,
                                    double omega_sat) {
  if (!saturated) return phi_max;
  constexpr double two_over_pi = 0.63661977236758134308;
  return phi_max * std::max(eps, two_over_pi * std::atan(omega_hat_norm / omega_sat));
}

//! Hill-frame rate omega_H/N = n o_h expressed in B: [BN][NH] n o_h with H = N at t = 0
//! rotating about o_h = n_3, so [NH] n o_h = n n_3 in N.
inline Eigen::Vector3d omega_HN_B(const Eigen::Matrix3d& dcm_BN, double n) { return n * dcm_BN.col(2); }

//! [NH] for the Hill-frame angle n t given as its cos and sin: columns o_r, o_theta, o_h in N.
inline Eigen::Matrix3d dcm_NH(const CosSin& nt) {
  Eigen::Matrix3d C;
  C << nt.c, -nt.s, 0, nt.s, nt.c, 0, 0, 0, 1;
  return C;
}

//! [NH] at time t: columns o_r, o_theta, o_h in N.
inline Eigen::Matrix3d dcm_NH(double n, double t) { return dcm_NH(cos_sin(n * t)); }

}  // namespace touchless
