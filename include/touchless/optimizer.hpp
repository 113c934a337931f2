// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Optimized relative orbit, docs/model.md §6, paper eq (18) (FIX: J is a reward to maximise
// subject to |r_i| >= r*).
#include <Eigen/Core>

#include "touchless/orbit.hpp"
#include "touchless/scenario.hpp"

namespace touchless {

struct OrbitOptimum {
  Vector6d X_r_m;         //!< [m] optimal LROE set
  double J = 0;           //!< reward (18) at the optimum
  double min_separation_m = 0;  //!< min_i |r_i| (>= r* up to tolerance)
  int starts = 0;         //!< multi-starts run
  int evaluations = 0;    //!< reward evaluations in all
};

//! Reward (18): sum_i -1000 ln(|r_i| - r* + 1) - 10 ln(|r_i . H_i| / (|r_i||H_i|) + 1) over
//! the samples t_i = i P / samples of the reference orbit X, with H_i the inertial momentum
//! H_N expressed in H at t_i. Returns -inf where some |r_i| < r*.
double orbit_reward(const Vector6d& X_m, const Eigen::Vector3d& H_N, double n_rad_s,
                    const OrbitOptimizerSettings& settings);

//! Maximises (18) over 0 <= X <= upper bound with |r_i| >= r* (multi-start, NLopt).
OrbitOptimum optimize_orbit(const Eigen::Vector3d& H_N, double n_rad_s, const OrbitOptimizerSettings& settings);

}  // namespace touchless
