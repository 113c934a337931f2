// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The held guidance's planner (docs/model.md §10.5), a component of the event loop: on the
// current spin state it picks the direction in N of the largest reach (reach.hpp) at the hold
// distance. The event loop (simulator_impl.hpp) calls it at t = 0 and every replan_h, and the
// servicer slews there and is held by thrust (DetumbleModel::set_hold). Nothing here
// allocates per call beyond the planner's own work arrays, sized once.
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <cmath>

#include "touchless/attitude.hpp"
#include "touchless/reach.hpp"
#include "touchless/scenario.hpp"

namespace touchless {

//! n unit vectors spread evenly over the sphere (golden-angle spiral), as columns.
inline Eigen::Matrix3Xd fibonacci_sphere(int n) {
  Eigen::Matrix3Xd out(3, n);
  const double golden = kPi * (3.0 - std::sqrt(5.0));
  for (int k = 0; k < n; ++k) {
    const double i = k + 0.5, z = 1.0 - 2.0 * i / n, r = std::sqrt(1.0 - z * z), phi = golden * i;
    out.col(k) << r * std::cos(phi), r * std::sin(phi), z;
  }
  return out;
}

//! I_d / I_min = |H|^2 / (2 T I_min) of a rate: 1 for a pure minor-axis spin (NaN at rest).
inline double dynamic_inertia_ratio(const Eigen::Matrix3d& I, double I_min, const Eigen::Vector3d& w) {
  const Eigen::Vector3d H = I * w;
  const double two_T = w.dot(H);
  return two_T > 0 ? H.squaredNorm() / two_T / I_min : std::nan("");
}

//! The torque-free motion from (quat_BN, omega_BN_B) over window_s, sampled `samples` times at
//! t = k window_s / samples (k = 0 .. samples - 1): classical RK4 with steps of at most 1 s
//! (measured at 2 deg/s: the attitude is off by ~2e-8 rad after 30 min, T keeps 1e-10).
inline void torque_free_samples(const Eigen::Matrix3d& I, const Quat& quat0_BN, const Eigen::Vector3d& omega0_BN_B,
                                double window_s, int samples, Eigen::Matrix4Xd& quat_BN,
                                Eigen::Matrix3Xd& omega_BN_B) {
  quat_BN.resize(4, samples);
  omega_BN_B.resize(3, samples);
  const Eigen::Matrix3d I_inv = I.inverse();
  const double dt = window_s / samples;
  const int sub = std::max(1, int(std::ceil(dt / 1.0)));
  const double h = dt / sub;
  Quat b = normalized(quat0_BN);
  Eigen::Vector3d w = omega0_BN_B;
  const Eigen::Vector3d L0 = Eigen::Vector3d::Zero();
  for (int k = 0; k < samples; ++k) {
    quat_BN.col(k) = b;
    omega_BN_B.col(k) = w;
    for (int j = 0; j < sub; ++j) {
      const Quat kb1 = quat_rate(b, w);
      const Eigen::Vector3d kw1 = omega_rate(I, I_inv, w, L0);
      const Quat b2 = b + 0.5 * h * kb1;
      const Eigen::Vector3d w2 = w + 0.5 * h * kw1;
      const Quat kb2 = quat_rate(b2, w2);
      const Eigen::Vector3d kw2 = omega_rate(I, I_inv, w2, L0);
      const Quat b3 = b + 0.5 * h * kb2;
      const Eigen::Vector3d w3 = w + 0.5 * h * kw2;
      const Quat kb3 = quat_rate(b3, w3);
      const Eigen::Vector3d kw3 = omega_rate(I, I_inv, w3, L0);
      const Quat b4 = b + h * kb3;
      const Eigen::Vector3d w4 = w + h * kw3;
      b += h / 6.0 * (kb1 + 2 * kb2 + 2 * kb3 + quat_rate(b4, w4));
      w += h / 6.0 * (kw1 + 2 * kw2 + 2 * kw3 + omega_rate(I, I_inv, w4, L0));
      b = normalized(b);
    }
  }
}

//! What the planner decides at one re-plan.
struct HoldPlan {
  Eigen::Vector3d hold_N_m = Eigen::Vector3d::Zero();  //!< [m] the hold point in N (from the target CM)
  double reach_W = 0;    //!< [W] the mean energy rate the map gives there (positive: T falls)
  bool stalled = false;  //!< the state was a mostly minor-axis spin (I_d / I_min <= stall_ratio)
};

//! The held guidance's planner (docs/model.md §10.5). Settings from the Scenario:
//! hold_distance_m, hold_directions, hold_stall_ratio, phi_max_V, phi_T_V.
struct HoldPlanner {
  static constexpr double kWindow_s = 1800.0;  //!< [s] torque-free window of the reach map
  static constexpr int kSamples = 45;          //!< instants of the window averaged

  HoldPlanner(const Eigen::Matrix3d& inertia_B, double distance_m, int directions, double stall_ratio,
              double phi_S_V, double phi_T_V)
      : I_(inertia_B), dirs_N_(fibonacci_sphere(directions)), d_m_(Eigen::VectorXd::Constant(1, distance_m)),
        stall_ratio_(stall_ratio), phi_S_(phi_S_V), phi_T_(phi_T_V) {
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(I_);
    I_min_ = eig.eigenvalues()[0];
    e_minor_B_ = eig.eigenvectors().col(0);
  }

  //! Whether the rate is a mostly minor-axis spin (I_d / I_min <= stall_ratio).
  bool stalled(const Eigen::Vector3d& omega_BN_B) const {
    return dynamic_inertia_ratio(I_, I_min_, omega_BN_B) <= stall_ratio_;
  }

  //! Plans on the state (quat_BN, omega_BN_B) with the control interaction (about the CM the
  //! controller believes in). A mostly minor-axis spin is aimed at by its minor-axis part: the
  //! transverse rates left are small and drained anywhere; aimed at, they are only re-excited.
  template <class Control>
  HoldPlan plan(const Control& control, const Quat& quat_BN, const Eigen::Vector3d& omega_BN_B) {
    HoldPlan p;
    Eigen::Vector3d w = omega_BN_B;
    p.stalled = stalled(w);
    if (p.stalled) w = w.dot(e_minor_B_) * e_minor_B_;
    torque_free_samples(I_, quat_BN, w, kWindow_s, kSamples, quats_, omegas_);
    const Eigen::MatrixXd reach = reach_map(control, quats_, omegas_, dirs_N_, d_m_, phi_S_, phi_T_);
    Eigen::Index j = 0;
    p.reach_W = reach.row(0).maxCoeff(&j);
    p.hold_N_m = d_m_[0] * dirs_N_.col(j);
    return p;
  }

 private:
  Eigen::Matrix3d I_;
  Eigen::Matrix3Xd dirs_N_;
  Eigen::VectorXd d_m_;
  double stall_ratio_, phi_S_, phi_T_, I_min_ = 0;
  Eigen::Vector3d e_minor_B_;
  Eigen::Matrix4Xd quats_;
  Eigen::Matrix3Xd omegas_;
};

}  // namespace touchless
