// SPDX-License-Identifier: BSD-3-Clause
// The potential-law seam (potential_law.hpp, docs/model.md §10): the laws' switching vectors
// against finite differences of their Lyapunov functions, the guards of V_p, the hysteresis
// in the event loop, and the new scenario fields' validation.
#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "test_util.hpp"
#include "touchless/control.hpp"
#include "touchless/potential_law.hpp"
#include "touchless/reach.hpp"
#include "touchless/simulator.hpp"

using namespace touchless;

namespace {
//! V_p = |H|^(2(1-p)) (2T)^p of docs/model.md §10.2.
double V_p(const Eigen::Matrix3d& I, const Eigen::Vector3d& w, double p) {
  const Eigen::Vector3d H = I * w;
  return std::pow(H.squaredNorm(), 1.0 - p) * std::pow(w.dot(H), p);
}
}  // namespace

TEST_CASE("V_p's switching vector is the direction of its rate: dV/dt = c w_p . L, c > 0", "[law]") {
  // dV/dt under a torque L: omega_dot = I^-1 (L - omega x I omega); the gyroscopic part keeps
  // |H| and T, so the rate is (dV/d omega) . I^-1 L, which must be c w_p . L with one c > 0
  // for every L (checked by central differences along I^-1 L for random L).
  std::mt19937 rng(19);
  std::normal_distribution<double> g(0, 1);
  const Eigen::Matrix3d I = box_and_panel().inertia_cm_B;
  const Eigen::Vector3d Ip = principal_moments(I);
  for (double p : {1.0, 2.0, 8.0}) {
    MomentumEnergyLaw law{p, std::numeric_limits<double>::infinity()};
    for (int k = 0; k < 50; ++k) {
      const Eigen::Vector3d w = Eigen::Vector3d(g(rng), g(rng), g(rng)) * 0.02;
      LawInput in;
      in.omega_B = w;
      in.inertia_B = &I;
      in.T0_J = 1e9;  // far below any cap
      in.principal_kg_m2 = Ip;
      const Eigen::Vector3d H = I * w;
      const double I_d = H.squaredNorm() / w.dot(H);
      if (I_d > Ip[1] - MomentumEnergyLaw::kBandId * (Ip[1] - Ip[0])) continue;  // the guard's band: p < law.p
      const Eigen::Vector3d wp = law.switching_vector_B(in);
      double c_ref = 0;
      for (int j = 0; j < 3; ++j) {
        const Eigen::Vector3d L(g(rng), g(rng), g(rng));
        const Eigen::Vector3d dw = I.inverse() * L;
        const double h = 1e-6 * w.norm() / dw.norm();
        const double dV = (V_p(I, w + h * dw, p) - V_p(I, w - h * dw, p)) / (2 * h);
        const double c = dV / wp.dot(L);
        CHECK(c > 0);
        if (j == 0) c_ref = c;
        else CHECK(c == Approx(c_ref).epsilon(1e-5));
      }
    }
  }
}

TEST_CASE("V_1 is the paper's law, and V_p returns to p = 1 past I_mid and above the energy cap", "[law]") {
  const Eigen::Matrix3d I = box_and_panel().inertia_cm_B;
  const Eigen::Vector3d Ip = principal_moments(I);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(I);
  const Eigen::Vector3d e_min = es.eigenvectors().col(0), e_max = es.eigenvectors().col(2);
  LawInput in;
  in.inertia_B = &I;
  in.principal_kg_m2 = Ip;
  // Near a minor-axis spin with a little nutation: p = 8 pumps the transverse rate (the
  // component of w_p along it has the opposite sign of omega's), p = 1 damps it.
  in.omega_B = 0.03 * e_min + 0.003 * e_max;
  in.T0_J = kinetic_energy(I, in.omega_B);
  const Eigen::Vector3d w1 = MomentumEnergyLaw{1.0, 1.5}.switching_vector_B(in);
  CHECK(w1.normalized().dot(in.omega_B.normalized()) == Approx(1.0).epsilon(1e-12));
  const Eigen::Vector3d w8 = MomentumEnergyLaw{8.0, 1.5}.switching_vector_B(in);
  CHECK(w8.dot(e_max) * in.omega_B.dot(e_max) < 0);
  CHECK(w8.dot(e_min) * in.omega_B.dot(e_min) > 0);
  // Energy above the cap: back to p = 1.
  LawInput hot = in;
  hot.T0_J = kinetic_energy(I, in.omega_B) / 2.0;  // T = 2 T0 > 1.5 T0
  CHECK(MomentumEnergyLaw{8.0, 1.5}.effective_p(hot, 0.0, 2 * kinetic_energy(I, in.omega_B)) == 1.0);
  // Past I_mid (a major-axis spin): back to p = 1, so the major-axis rate is damped.
  in.omega_B = 0.03 * e_max + 0.003 * e_min;
  const Eigen::Vector3d wM = MomentumEnergyLaw{8.0, 1.5}.switching_vector_B(in);
  CHECK(wM.normalized().dot(in.omega_B.normalized()) == Approx(1.0).epsilon(1e-12));
  // ScenarioLaw dispatches to both.
  CHECK(ScenarioLaw().switching_vector_B(in) == in.omega_B);
}

TEST_CASE("The minor-axis weighted energy law: kappa = 1 is the paper's law, kappa = 0 the minor-axis rate alone",
          "[law]") {
  const Eigen::Matrix3d I = box_and_panel().inertia_cm_B;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(I);
  LawInput in;
  in.inertia_B = &I;
  in.omega_B = Eigen::Vector3d(0.01, -0.02, 0.015);
  CHECK((MinorAxisEnergyLaw{1.0, es.eigenvectors()}.switching_vector_B(in) - in.omega_B).norm() < 1e-15);
  const Eigen::Vector3d e1 = es.eigenvectors().col(0);
  const Eigen::Vector3d w0 = MinorAxisEnergyLaw{0.0, es.eigenvectors()}.switching_vector_B(in);
  CHECK((w0 - in.omega_B.dot(e1) * e1).norm() < 1e-15);
  // V = 1/2 omega^T C I omega (C = diag(1, kappa, kappa) in principal axes, commuting with I):
  // the torque's part of dV/dt, (C I omega) . (I^-1 L), is w . L.
  const double kappa = 0.3;
  const Eigen::Vector3d wk = MinorAxisEnergyLaw{kappa, es.eigenvectors()}.switching_vector_B(in);
  const Eigen::Vector3d c(1, kappa, kappa);
  const Eigen::Matrix3d Cw = es.eigenvectors() * c.asDiagonal() * es.eigenvectors().transpose();
  const Eigen::Vector3d L(1e-4, -2e-4, 3e-4);
  const Eigen::Vector3d dw = I.inverse() * L;  // the torque's part of omega_dot
  const double V_dot = (Cw * I * in.omega_B).dot(dw);  // d/dt 1/2 omega^T (C I) omega, C and I commuting
  CHECK(V_dot == Approx(wk.dot(L)).epsilon(1e-12));
}

TEST_CASE("Switching hysteresis: fig8 keeps its T(240 h) with a few % of the switches", "[law][simulator]") {
  Scenario s = preset("fig8");  // 240 h: the sliding phase, where the paper's law chatters, comes late
  const Result paper = simulate(s);
  s.switch_hysteresis = 0.05;
  const Result hyst = simulate(s);
  REQUIRE(paper.completed);
  REQUIRE(hyst.completed);
  // Measured: 136,773 switches -> 2,782; T(240 h) 8.47e-3 J -> 7.47e-3 J.
  CHECK(hyst.stats.switches < paper.stats.switches / 10);
  CHECK(hyst.T_J[hyst.size() - 1] <= 1.05 * paper.T_J[paper.size() - 1]);
  CHECK(hyst.T_J[hyst.size() - 1] < 1e-3 * hyst.T_J[0]);
  // The default (0) is the paper's law exactly: the same run as before the seam.
  s.switch_hysteresis = 0;
  const Result again = simulate(s);
  CHECK(again.T_J[again.size() - 1] == paper.T_J[paper.size() - 1]);
  CHECK(again.stats.switches == paper.stats.switches);
}

TEST_CASE("min_separation_m is the smallest |r| of the run", "[law][simulator]") {
  Scenario s = preset("fig8-lf");
  s.hours = 2;
  const Result r = simulate(s);
  double d = std::numeric_limits<double>::infinity();
  for (Eigen::Index k = 0; k < r.size(); ++k) d = std::min(d, r.r_H_m.row(k).norm());
  CHECK(r.stats.min_separation_m <= d);
  CHECK(r.stats.min_separation_m == Approx(d).epsilon(1e-3));
  CHECK(r.stats.min_separation_m == Approx(17.5).epsilon(1e-3));
}

TEST_CASE("An initial relative state starts the servicer there; the LROE feedback flies it to X_r", "[law][simulator]") {
  Scenario s = preset("fig8-lf");
  s.hours = 48;
  s.potentials_on = false;
  s.r0_H_m = Eigen::Vector3d(0, 25, 0);
  s.v0_H_m_s = Eigen::Vector3d::Zero();
  const Result r = simulate(s);
  CHECK((r.r_H_m.row(0).transpose() - *s.r0_H_m).norm() == 0.0);
  // The feedback moves the along-track offset y_off from 25 m toward 17.5 m. It does so with
  // an in-plane oscillation of a few metres (the A elements are excited; measured: |r| dips
  // to 5.6 m at 48 h): the paper's feedback is no safe transfer law (docs/model.md §10.4).
  const double y_off_end = r.X_m(r.size() - 1, 3);
  CHECK(std::abs(y_off_end - 17.5) < 1.5);
  CHECK(r.dV_m_s[r.size() - 1] > 0);
}

TEST_CASE("The new fields are validated, naming the field", "[law][errors]") {
  const auto field_of = [](const Scenario& s) {
    try {
      validate(s);
    } catch (const InvalidInput& e) {
      return e.field();
    }
    return std::string();
  };
  Scenario s = preset("fig8");
  CHECK(field_of(s).empty());
  s.potential_law = "greedy";
  CHECK(field_of(s) == "potential_law");
  s = preset("fig8");
  s.law_p = 0.5;
  CHECK(field_of(s) == "law_p");
  s = preset("fig8");
  s.law_energy_cap = 0.5;
  CHECK(field_of(s) == "law_energy_cap");
  s = preset("fig8");
  s.switch_hysteresis = 0.6;
  CHECK(field_of(s) == "switch_hysteresis");
  s = preset("fig8");
  s.keep_out_m = 11.0;  // contact: 9.22 m bounding sphere + 2 m servicer
  CHECK(field_of(s) == "keep_out_m");
  s = preset("fig8");
  s.r0_H_m = Eigen::Vector3d(0, 20, 0);
  CHECK(field_of(s).empty());
  s.relative_motion = RelativeMotion::FixedInertial;
  CHECK(field_of(s) == "r0_H_m");
  s.relative_motion = RelativeMotion::Orbit;
  s.r0_H_m = Eigen::Vector3d(0, 5, 0);
  CHECK(field_of(s) == "r0_H_m");
}

TEST_CASE("Hold: an inertially fixed point costs the tidal acceleration, n^2 z on the orbit normal", "[law][simulator]") {
  // Held at (0, 0, 15) m in N from a start there at rest: the CW cross-track acceleration is
  // -n^2 z, so the thrust is n^2 z and the Delta-V over 24 h is n^2 z t (potentials off).
  Scenario s = preset("fig8-lf");
  s.hours = 24;
  s.potentials_on = false;
  s.r0_H_m = Eigen::Vector3d(0, 0, 15);
  s.v0_H_m_s = Eigen::Vector3d::Zero();
  s.hold_N_m = Eigen::Vector3d(0, 0, 15);
  const Result r = simulate(s);
  const double n = s.mean_motion_rad_s;
  CHECK(r.dV_m_s[r.size() - 1] == Approx(n * n * 15 * 24 * 3600).epsilon(1e-4));
  for (Eigen::Index k = 0; k < r.size(); ++k) CHECK((r.r_H_m.row(k).transpose() - Eigen::Vector3d(0, 0, 15)).norm() < 1e-4);
  CHECK(r.stats.min_separation_m == Approx(15).epsilon(1e-5));
}

TEST_CASE("Hold: the slew follows the sphere to the point and stays there, fixed in N", "[law][simulator]") {
  Scenario s = preset("fig8-lf");  // starts at (0, 17.5, 0) on the lead-follower orbit
  s.hours = 24;
  s.potentials_on = false;
  s.hold_N_m = Eigen::Vector3d(12.75, 0, 0);
  s.hold_slew_h = 3;
  const Result r = simulate(s);
  const double n = s.mean_motion_rad_s;
  // After the slew (and the feedback's settling, bandwidth 100 n), r_N = [NH] r_H is the point.
  for (Eigen::Index k = 0; k < r.size(); ++k) {
    if (r.t_s[k] < 6 * 3600) continue;
    const Eigen::Vector3d r_N = dcm_NH(n, r.t_s[k]) * r.r_H_m.row(k).transpose();
    CHECK((r_N - *s.hold_N_m).norm() < 0.05);
  }
  // The distance moves linearly between 17.5 and 12.75 m: the keep-out is never crossed.
  CHECK(r.stats.min_separation_m > 12.7);
  s.hold_N_m = Eigen::Vector3d(12, 0, 0);  // inside the 12.5 m keep-out
  CHECK_THROWS_AS(validate(s), InvalidInput);
}

TEST_CASE("The reach map is the mean greedy rate of the control model's decomposition", "[law][reach]") {
  const MassProperties mp = box_and_panel();
  const MsmInteraction<3> msm(msm_model<3>(mp.cm_B_m), SphereSet<1>(VectorN<1>::Constant(2.0), Positions<1>::Zero()));
  Eigen::Matrix4Xd q(4, 2);
  q.col(0) << 1, 0, 0, 0;
  q.col(1) = Quat(0.9, 0.1, -0.3, 0.2).normalized();
  Eigen::Matrix3Xd w(3, 2);
  w.col(0) << 0.01, 0.02, -0.01;
  w.col(1) << -0.02, 0.0, 0.015;
  Eigen::Matrix3Xd u(3, 2);
  u.col(0) << 0, 1, 0;
  u.col(1) << 0.6, 0, 0.8;
  Eigen::VectorXd d(2);
  d << 12.5, 20.0;
  const double phi_S = 2e4, phi_T = -2e4;
  const Eigen::MatrixXd R = reach_map(msm, q, w, u, d, phi_S, phi_T);
  for (int a = 0; a < 2; ++a)
    for (int j = 0; j < 2; ++j) {
      double sum = 0;
      for (int k = 0; k < 2; ++k) {
        const Eigen::Vector3d r_B = d[a] * (dcm_BN(Quat(q.col(k))) * u.col(j));
        // The better of the two signs, from the full torque (independent of the decomposition).
        const double Tdot_plus = w.col(k).dot(msm.evaluate(r_B, phi_S, phi_T).L_T_B);
        const double Tdot_minus = w.col(k).dot(msm.evaluate(r_B, -phi_S, phi_T).L_T_B);
        sum += -std::min(Tdot_plus, Tdot_minus);
      }
      CHECK(R(a, j) == Approx(sum / 2).epsilon(1e-10));
    }
}
