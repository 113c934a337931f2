// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The controller's potential readings (Scenario::sensing_*, docs/charging.md §11).
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>

#include "touchless/scenario.hpp"

namespace touchless {

//! The controller's relative reading errors of (phi_S, phi_T), as the reference simulator's
//! simpleVoltEstimator: bias + first-order Gauss-Markov (exact discretisation between
//! readings, stationary start) + white, one independent process per potential; seeded.
struct ReadingErrors {
  ReadingErrors() = default;
  explicit ReadingErrors(const Scenario& s)
      : bias(s.sensing_bias), gm_std(s.sensing_gm_std), tau_s(s.sensing_gm_tau_s), white_std(s.sensing_white_std),
        rng(std::uint64_t(std::uint32_t(s.sensing_seed))) {
    gm = gm_std * pair();
  }
  //! The errors of a reading at t [s] (t non-decreasing): relative, phi_read = phi (1 + e).
  Eigen::Vector2d read(double t) {
    if (t > t_last) {
      const double a = std::exp(-(t - t_last) / tau_s);
      const double q = gm_std * std::sqrt(std::max(0.0, 1.0 - a * a));
      gm = a * gm + q * pair();
    }
    t_last = std::max(t_last, t);
    return Eigen::Vector2d::Constant(bias) + gm + white_std * pair();
  }
  //! Two draws, in order (the order of constructor arguments is unspecified).
  Eigen::Vector2d pair() {
    const double a = normal();
    const double b = normal();
    return {a, b};
  }
  //! A standard normal draw by Box-Muller on the 53-bit uniforms of mt19937_64 (the same
  //! numbers on every platform, unlike std::normal_distribution).
  double normal() {
    if (have_spare) {
      have_spare = false;
      return spare;
    }
    const double u1 = (double(rng() >> 11) + 0.5) * 0x1p-53, u2 = double(rng() >> 11) * 0x1p-53;
    const double r = std::sqrt(-2.0 * std::log(u1)), a = 2.0 * 3.141592653589793 * u2;
    spare = r * std::sin(a), have_spare = true;
    return r * std::cos(a);
  }
  double bias = 0, gm_std = 0, tau_s = 1, white_std = 0, t_last = 0, spare = 0;
  bool have_spare = false;
  Eigen::Vector2d gm = Eigen::Vector2d::Zero();
  std::mt19937_64 rng;
};

}  // namespace touchless
