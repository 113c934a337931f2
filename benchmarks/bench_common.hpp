// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Shared fixtures of the benchmarks: the box-and-panel MSM models (paper Table 3,
// docs/model.md §1-2), a 2 m servicer sphere, a deterministic ring of servicer positions at
// 17.5 m, and generated non-overlapping N-sphere targets for the scaling series.
#include <benchmark/benchmark.h>

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>

#include "touchless/mass.hpp"
#include "touchless/msm.hpp"

namespace touchless::bench {

inline constexpr double kServicerRadius = 2.0;    //!< [m]
inline constexpr double kSeparation = 17.5;       //!< [m] servicer centre from the target CM
inline constexpr double kPhiS = 2.0e4;            //!< [V]
inline constexpr double kPhiT = -2.0e4;           //!< [V]
inline constexpr std::size_t kRing = 64;          //!< positions in the ring (power of two)

//! The servicer: one 2 m sphere at its centre.
inline SphereSet<1> servicer() {
  return SphereSet<1>(VectorN<1>::Constant(kServicerRadius), Positions<1>::Zero(), "servicer");
}

//! CM of the box-and-panel target (offset mass concentric with the bus, eq 5).
inline Eigen::Vector3d target_cm() { return box_and_panel().cm_B_m; }

//! Paper Table 3 model with n_spheres (1, 2, 3) relative to the CM, fixed or dynamic size.
template <int N>
SphereSet<N> paper_target(int n_spheres = N) {
  return msm_model<N>(target_cm(), n_spheres);
}

//! Servicer positions on the 17.5 m sphere about the CM (Fibonacci lattice): every
//! iteration of a benchmark takes the next one, so nothing can be hoisted out of the loop.
inline const std::array<Eigen::Vector3d, kRing>& ring() {
  static const std::array<Eigen::Vector3d, kRing> r = [] {
    std::array<Eigen::Vector3d, kRing> a;
    const double golden = 3.14159265358979323846 * (3.0 - std::sqrt(5.0));  // golden angle
    for (std::size_t k = 0; k < kRing; ++k) {
      const double z = 1.0 - (2.0 * double(k) + 1.0) / double(kRing);
      const double s = std::sqrt(1.0 - z * z);
      a[k] = kSeparation * Eigen::Vector3d(s * std::cos(golden * double(k)), s * std::sin(golden * double(k)), z);
    }
    return a;
  }();
  return r;
}

//! Deterministic non-overlapping n-sphere target for timing only: half of the spheres on
//! a grid filling the 3 x 3 x 3 m bus cube, the rest on a grid over the 3 x 8.5 m panel
//! plate (centre (0, 1.4, 5.75) m from the bus centre, docs/model.md §1), radii 0.4 of the
//! grid pitch, positions relative to the CM. n = 1, 2, 3 give the paper models.
//! The timed loop of the MSM benchmarks: one evaluation per iteration at the next ring
//! position, the result kept alive (any model with evaluate(r, phi_S, phi_T, res)).
template <class Msm, class Result>
void evaluate_on_ring(benchmark::State& state, const Msm& msm, Result& res) {
  const auto& pos = ring();
  std::size_t k = 0;
  for (auto _ : state) {
    msm.evaluate(pos[k], kPhiS, kPhiT, res);
    benchmark::DoNotOptimize(res);
    k = (k + 1) & (kRing - 1);
  }
}

inline SphereSet<Eigen::Dynamic> generated_target(int n) {
  if (n <= 3) return paper_target<Eigen::Dynamic>(n);
  const int n_bus = n / 2, n_panel = n - n_bus;
  Eigen::VectorXd R(n);
  Eigen::Matrix3Xd p(3, n);
  int k = 0;
  {
    const int g = int(std::ceil(std::cbrt(double(n_bus)) - 1e-9));
    const double pitch = 3.0 / g;
    for (int i = 0; i < g && k < n_bus; ++i)
      for (int j = 0; j < g && k < n_bus; ++j)
        for (int l = 0; l < g && k < n_bus; ++l, ++k) {
          p.col(k) = Eigen::Vector3d(-1.5 + (i + 0.5) * pitch, -1.5 + (j + 0.5) * pitch, -1.5 + (l + 0.5) * pitch);
          R[k] = 0.4 * pitch;
        }
  }
  {
    const int a = std::max(1, int(std::lround(std::sqrt(n_panel * 3.0 / 8.5))));
    const int b = (n_panel + a - 1) / a;
    const double pitch = std::min(3.0 / a, 8.5 / b);
    for (int i = 0; i < a && k < n; ++i)
      for (int j = 0; j < b && k < n; ++j, ++k) {
        p.col(k) = Eigen::Vector3d(-1.5 + (i + 0.5) * 3.0 / a, 1.4, 1.5 + (j + 0.5) * 8.5 / b);
        R[k] = 0.4 * pitch;
      }
  }
  p.colwise() -= target_cm();
  return SphereSet<Eigen::Dynamic>(R, p, "generated_target");
}

}  // namespace touchless::bench
