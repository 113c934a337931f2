// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The reach map (docs/model.md §10.4): the mean energy rate the greedy sign of the paper's law
// extracts, with a control interaction, for the servicer held at each direction in N and
// each distance while the target turns through given attitudes and rates (its torque-free
// motion). The rate at one instant, positive when T falls:
//
//   -omega . (phi_S^2 L_SS + phi_T^2 L_TT) + |phi_S phi_T| |omega . L_ST|
//
// from the decomposition L = phi_S^2 L_SS + phi_S phi_T L_ST + phi_T^2 L_TT (docs/model.md §2).
#include <Eigen/Core>
#include <chrono>
#include <cmath>

#include "touchless/attitude.hpp"
#include "touchless/errors.hpp"
#include "touchless/interaction.hpp"

namespace touchless {

//! The wall-clock deadline a planner's search must not outlive (the run's max_wall_s): its
//! loops check it every few hundred candidates and throw NumericalError past it, which the
//! event loop turns into a failed run that keeps its samples.
struct PlanDeadline {
  using Clock = std::chrono::steady_clock;
  Clock::time_point at = Clock::time_point::max();
  void check() const {
    if (at != Clock::time_point::max() && Clock::now() > at)
      throw NumericalError("wall-time budget max_wall_s ran out in a guidance's plan");
  }
};

//! [W] reach(a, j) for the distances d_m[a] and the unit directions dirs_N.col(j), averaged
//! over the K instants (quat_BN.col(k), omega_BN_B.col(k)). Control must model the control
//! interaction concept with the L_SS_B, L_TT_B terms too (MsmInteraction does). A deadline is
//! checked at every instant (a large control model makes one map cost seconds).
template <class Control>
Eigen::MatrixXd reach_map(const Control& control, const Eigen::Matrix4Xd& quat_BN, const Eigen::Matrix3Xd& omega_BN_B,
                          const Eigen::Matrix3Xd& dirs_N, const Eigen::VectorXd& d_m, double phi_S, double phi_T,
                          const PlanDeadline* deadline = nullptr) {
  static_assert(check_interaction<Control, true>(), "reach_map: Control must model the control interaction concept");
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(d_m.size(), dirs_N.cols());
  typename Control::Result res;
  control.resize(res);
  const double fS = phi_S * phi_S, fT = phi_T * phi_T, fST = std::abs(phi_S * phi_T);
  for (Eigen::Index k = 0; k < quat_BN.cols(); ++k) {
    if (deadline) deadline->check();
    const Eigen::Matrix3d C_BN = dcm_BN(normalized(Quat(quat_BN.col(k))));
    const Eigen::Vector3d w = omega_BN_B.col(k);
    for (Eigen::Index j = 0; j < dirs_N.cols(); ++j) {
      const Eigen::Vector3d u_B = C_BN * dirs_N.col(j).normalized();
      for (Eigen::Index a = 0; a < d_m.size(); ++a) {
        control.evaluate(d_m[a] * u_B, phi_S, phi_T, res);
        out(a, j) += -w.dot(fS * res.L_SS_B + fT * res.L_TT_B) + fST * std::abs(w.dot(res.L_ST_B));
      }
    }
  }
  if (quat_BN.cols() > 0) out /= double(quat_BN.cols());
  return out;
}

}  // namespace touchless
