// SPDX-License-Identifier: BSD-3-Clause
// Lyapunov-optimal potential selection (docs/model.md §5, eq 11).
#include <catch2/catch.hpp>
#include <random>

#include "test_util.hpp"
#include "touchless/control.hpp"
#include "touchless/mass.hpp"
#include "touchless/msm.hpp"

using namespace touchless;

TEST_CASE("Chosen potential never gives a larger w^T L than the other admissible one", "[control]") {
  std::mt19937 rng(11);
  std::normal_distribution<double> g(0, 1);
  const MassProperties mp = box_and_panel();
  const MsmInteraction<3> msm(msm_model<3>(mp.cm_B_m), SphereSet<1>(VectorN<1>::Constant(2.0), Positions<1>::Zero()));
  const double C = 2e4;
  int strictly_better = 0;
  for (double phi_T : {-2e4, 2e4, -5e3}) {
    for (int k = 0; k < 500; ++k) {
      const Eigen::Vector3d r = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized() * 17.5;
      const Eigen::Vector3d w(g(rng), g(rng), g(rng));
      const auto res = msm.evaluate(r, C, phi_T);
      const double s = switching_function(w, res.L_ST_B, phi_T);
      const double chosen = lyapunov_potential(s, C);
      const double other = -chosen;
      // Compare the full V_dot = w^T L(phi_S, phi_T) of both candidates.
      const double vd_chosen = w.dot(res.torque(chosen, phi_T));
      const double vd_other = w.dot(res.torque(other, phi_T));
      CHECK(vd_chosen <= vd_other + 1e-12 * std::abs(vd_other));
      if (vd_chosen < vd_other) ++strictly_better;
      CHECK(std::abs(chosen) == C);
    }
  }
  CHECK(strictly_better > 1400);
}

TEST_CASE("Tie keeps the previous sign; saturated coefficient is bounded and monotone", "[control]") {
  CHECK(lyapunov_potential(0.0, 1.0, +1.0) == 1.0);
  CHECK(lyapunov_potential(0.0, 1.0, -1.0) == -1.0);
  CHECK(lyapunov_potential(2.0, 5.0) == -5.0);
  CHECK(lyapunov_potential(-2.0, 5.0) == 5.0);
  const double phi_max = 2e4, eps = 0.05, wsat = 0.5 * M_PI / 180;
  CHECK(potential_coefficient(phi_max, false, 0.0, eps, wsat) == phi_max);
  CHECK(potential_coefficient(phi_max, true, 0.0, eps, wsat) == Approx(eps * phi_max));
  CHECK(potential_coefficient(phi_max, true, wsat, eps, wsat) == Approx(0.5 * phi_max));
  CHECK(potential_coefficient(phi_max, true, 1e3, eps, wsat) < phi_max);
  double prev = 0;
  for (double w = 0; w < 0.1; w += 1e-3) {
    const double c = potential_coefficient(phi_max, true, w, eps, wsat);
    CHECK(c >= prev);
    CHECK(c > 0);
    prev = c;
  }
}

TEST_CASE("Hill-frame rate in B", "[control]") {
  const double n = 7.2921159e-5;
  CHECK((omega_HN_B(Eigen::Matrix3d::Identity(), n) - Eigen::Vector3d(0, 0, n)).norm() == 0.0);
  const Eigen::Matrix3d NH = dcm_NH(n, 1000.0);
  CHECK((NH * NH.transpose() - Eigen::Matrix3d::Identity()).norm() < 1e-15);
  CHECK(NH.col(2) == Eigen::Vector3d(0, 0, 1));
}
