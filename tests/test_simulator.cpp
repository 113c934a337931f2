// SPDX-License-Identifier: BSD-3-Clause
// Scenario engine (docs/model.md §3-§5): conservation, independent integration, the Lyapunov
// property, LROE station keeping, control timing, reproducibility, failures.
#include <catch2/catch.hpp>
#include <Eigen/LU>

#include "touchless/attitude.hpp"
#include "touchless/detumble_model.hpp"
#include "touchless/simulator.hpp"

using namespace touchless;

namespace {
Scenario lead_follower(double hours) {
  Scenario s = preset("fig8-lf");
  s.hours = hours;
  return s;
}

// Independent fixed-step RK4 of the torque-free rigid body (quaternion + Euler).
void rk4_torque_free(const Eigen::Matrix3d& I, Quat& b, Eigen::Vector3d& w, double t_end, double h) {
  const Eigen::Matrix3d Ii = I.inverse();
  auto f = [&](const Quat& bb, const Eigen::Vector3d& ww, Quat& db, Eigen::Vector3d& dw) {
    db = quat_rate(bb, ww);
    dw = Ii * (-ww.cross(I * ww));
  };
  const long n = std::lround(t_end / h);
  for (long k = 0; k < n; ++k) {
    Quat k1b, k2b, k3b, k4b;
    Eigen::Vector3d k1w, k2w, k3w, k4w;
    f(b, w, k1b, k1w);
    f(b + 0.5 * h * k1b, w + 0.5 * h * k1w, k2b, k2w);
    f(b + 0.5 * h * k2b, w + 0.5 * h * k2w, k3b, k3w);
    f(b + h * k3b, w + h * k3w, k4b, k4w);
    b += h / 6 * (k1b + 2 * k2b + 2 * k3b + k4b);
    w += h / 6 * (k1w + 2 * k2w + 2 * k3w + k4w);
  }
}
}  // namespace

TEST_CASE("Potentials off: T and |H_N| conserved over 240 h, quaternion stays unit", "[simulator]") {
  {
    Scenario s = lead_follower(240);
    s.potentials_on = false;
    s.rtol = 1e-13;
    s.atol_quat = 1e-13;
    s.atol_omega_rad_s = 1e-16;
    const Result r = simulate(s);
    REQUIRE(r.completed);
    const double T0 = r.T_J[0], H0 = r.H_N.row(0).norm();
    double dT = 0, dH = 0, dq = 0;
    for (Eigen::Index k = 0; k < r.size(); ++k) {
      dT = std::max(dT, std::abs(r.T_J[k] / T0 - 1));
      dH = std::max(dH, (r.H_N.row(k) - r.H_N.row(0)).norm() / H0);
      dq = std::max(dq, std::abs(r.quat_BN.row(k).norm() - 1));
    }
    INFO(r.stats.integrator << ": max |dT/T| " << dT << ", max |dH_N|/|H| " << dH << ", max |q|-1 " << dq);
    CHECK(dT < 1e-9);
    CHECK(dH < 1e-9);  // the whole inertial vector, hence also |H_N|
    CHECK(dq < 1e-10);
    CHECK(r.size() == 240 * 60 + 1);
    CHECK(r.t_s[r.size() - 1] == 240 * 3600.0);
  }
}

TEST_CASE("Torque-free motion against an independent fixed-step RK4", "[simulator]") {
  Scenario s = lead_follower(1);
  s.potentials_on = false;
  s.rtol = 1e-12;
  s.atol_quat = 1e-14;
  s.atol_omega_rad_s = 1e-16;
  s.quat0_BN = normalized(Quat(0.9, 0.1, -0.3, 0.2));
  const Result r = simulate(s);
  Quat b = normalized(s.quat0_BN);
  Eigen::Vector3d w = s.omega0_BN_B_rad_s;
  rk4_torque_free(target_mass_properties(s).inertia_cm_B, b, w, 3600.0, 0.02);
  const Eigen::Index e = r.size() - 1;
  const double dq = (r.quat_BN.row(e).transpose() - b).norm();
  const double dw = (r.omega_BN_B.row(e).transpose() - w).norm() / w.norm();
  INFO("quaternion diff " << dq << ", relative omega diff " << dw);
  CHECK(dq < 1e-8);
  CHECK(dw < 1e-8);
}

TEST_CASE("Lyapunov property in deep space: T does not increase between samples", "[simulator]") {
  Scenario s = preset("fig8");
  s.relative_motion = RelativeMotion::FixedInertial;
  s.fixed_offset_N_m = Eigen::Vector3d(0, 17.5, 0);
  s.rate_source = RateSource::Inertial;
  s.hours = 24;
  s.dwell_s = 0.05;
  s.rtol = 1e-10;
  const Result r = simulate(s);
  REQUIRE(r.completed);
  double worst = 0;
  int increases = 0;
  for (Eigen::Index k = 1; k < r.size(); ++k) {
    const double rel = (r.T_J[k] - r.T_J[k - 1]) / r.T_J[0];
    worst = std::max(worst, rel);
    increases += rel > 1e-9;
  }
  INFO("largest relative T increase between samples " << worst << "; T end/T0 " << r.T_J[r.size() - 1] / r.T_J[0]);
  CHECK(increases == 0);
  CHECK(r.T_J[r.size() - 1] < r.T_J[0]);
}

namespace {
// Largest distance [m] of the servicer from its reference orbit over the run.
double max_reference_deviation(const Result& r) {
  double worst = 0;
  for (Eigen::Index k = 0; k < r.size(); ++k) {
    Eigen::Vector3d rr, vr;
    lroe_to_rv(r.X_r_m, r.scenario.mean_motion_rad_s, r.t_s[k], rr, vr);
    worst = std::max(worst, (r.r_H_m.row(k).transpose() - rr).norm());
  }
  return worst;
}
}  // namespace

TEST_CASE("LROE control with feed-forward holds the servicer within 1% of 17.5 m over 240 h", "[simulator]") {
  // With the control model equal to the truth the feed-forward cancels the electrostatic
  // acceleration exactly; with the 2-sphere control model a residual remains.
  Scenario s = lead_follower(240);
  s.control_spheres = 2;
  const Result r = simulate(s);
  REQUIRE(r.completed);
  const double worst = max_reference_deviation(r);
  INFO("largest deviation from the reference " << worst << " m");
  CHECK(worst < 0.01 * 17.5);
  CHECK(worst > 0);
  CHECK(max_reference_deviation(simulate(lead_follower(24))) < 1e-6);  // cancellation up to rounding
}

TEST_CASE("LROE feedback alone (feed-forward off) holds the 1% box over the first 12 h", "[simulator]") {
  Scenario s = lead_follower(12);
  s.feedforward = false;
  const Result r = simulate(s);
  const double worst = max_reference_deviation(r);
  INFO("largest deviation from the reference " << worst << " m");
  CHECK(worst < 0.01 * 17.5);
  CHECK(worst > 1e-3);  // the electrostatic force does perturb it
}

// The paper's claim that the gain alone gives a 1% bounding box is NOT reproduced over
// 240 h: the mean electrostatic attraction is a steady disturbance that drifts the servicer
// along track (about 3.3 m at its worst). Kept as an expected failure so that it is visible
// in every run and flags if the model changes; see the issue note.
TEST_CASE("Paper claim: feedback alone keeps the 1% box over 240 h (not reproduced)", "[simulator][!shouldfail]") {
  Scenario s = lead_follower(240);
  s.feedforward = false;
  const Result r = simulate(s);
  const double worst = max_reference_deviation(r);
  INFO("largest deviation from the reference " << worst << " m");
  CHECK(worst < 0.01 * 17.5);
}

TEST_CASE("Sampled control converges to continuous control as the period shrinks", "[simulator]") {
  Scenario c = lead_follower(2);
  c.dwell_s = 1e-3;
  c.rtol = 1e-10;
  const Result rc = simulate(c);
  double prev = 1e300, first = 0;
  for (double dt : {20.0, 5.0, 1.0, 0.2}) {
    Scenario s = c;
    s.timing = ControlTiming::Sampled;
    s.control_period_s = dt;
    const Result rs = simulate(s);
    const double err = (rs.omega_BN_B - rc.omega_BN_B).rowwise().norm().maxCoeff();
    INFO("control period " << dt << " s: max |omega_sampled - omega_continuous| " << err);
    CHECK(err < prev);
    if (dt == 20.0) first = err;
    prev = err;
  }
  // A zero-order hold shifts each switch by O(dt_c): the error should fall about linearly.
  CHECK(prev < first / 30);
}

TEST_CASE("The same input gives bit-identical output", "[simulator]") {
  const Scenario s = lead_follower(6);
  const Result a = simulate(s), b = simulate(s);
  CHECK(a.omega_BN_B == b.omega_BN_B);
  CHECK(a.quat_BN == b.quat_BN);
  CHECK(a.r_H_m == b.r_H_m);
  CHECK(a.dV_m_s == b.dV_m_s);
  CHECK(a.phi_S_V == b.phi_S_V);
  CHECK(a.stats.steps == b.stats.steps);
  CHECK(a.stats.switches == b.stats.switches);
}

TEST_CASE("A failing run reports the time and cause and keeps its history", "[simulator]") {
  Scenario s = lead_follower(24);
  s.max_steps = 2000;
  try {
    simulate(s);
    FAIL("expected a SimulationError");
  } catch (const SimulationError& e) {
    INFO(e.what());
    CHECK_THAT(std::string(e.what()), Catch::Matchers::Contains("step budget exceeded at t = "));
    CHECK(e.partial().size() > 10);
    CHECK_FALSE(e.partial().completed);
    CHECK(e.partial().t_s[e.partial().size() - 1] < 24 * 3600.0);
    CHECK(e.partial().T_J.allFinite());
  }
  // A progress callback that says stop ends the run cleanly.
  const Result r = simulate(lead_follower(24), [](double t, double) { return t < 3600.0; });
  CHECK_FALSE(r.completed);
  CHECK_THAT(r.error, Catch::Matchers::Contains("cancelled"));
  CHECK(r.size() > 0);
}

TEST_CASE("Invalid scenarios are rejected before running", "[simulator][errors]") {
  Scenario s = lead_follower(1);
  s.dwell_s = 0;
  CHECK_THROWS_WITH(simulate(s), Catch::Matchers::Contains("dwell_s = 0"));
  s = lead_follower(1);
  s.hours = -1;
  CHECK_THROWS_WITH(simulate(s), Catch::Matchers::Contains("hours = -1"));
  s = lead_follower(1);
  s.control_spheres = 4;
  CHECK_THROWS_AS(simulate(s), InvalidInput);
  CHECK_THROWS_WITH(preset("fig99"), Catch::Matchers::Contains("fig99"));
}

TEST_CASE("A believed CM moves the controller's torque reference point, not the geometry", "[simulator]") {
  // Torque about a shifted point: L_c' = L_c - (c' - c) x F (independent of the engine's
  // placement of the control spheres).
  Scenario s = lead_follower(1);
  const MassProperties mp = target_mass_properties(s);
  const Eigen::Vector3d delta(0.3, -0.2, 0.4);
  s.believed_cm_B_m = mp.cm_B_m + delta;
  const SphereSet<3> truth = msm_model<3>(mp.cm_B_m);
  const SphereSet<3> believed = msm_model<3>(*s.believed_cm_B_m);
  auto model = make_msm_detumble_model(s, mp, truth, believed, s.X_r_m);
  State y = State::Zero();
  y.segment<4>(Idx::quat) = Quat(0.9, 0.1, -0.3, 0.2).normalized();
  y.segment<3>(Idx::omega) = Eigen::Vector3d(0.01, -0.02, 0.015);
  y.segment<3>(Idx::r) = Eigen::Vector3d(3, 17, -2);
  const double t = 500.0;
  // Independent: the true-CM model, servicer at its true place.
  Eigen::Matrix3d C_BN, C_BH;
  Eigen::Vector3d r_B;
  model.geometry(t, y, C_BN, C_BH, r_B);
  const MsmInteraction<3> about_cm(truth, SphereSet<1>(VectorN<1>::Constant(s.servicer_radius_m), Positions<1>::Zero()));
  const auto res = about_cm.evaluate(r_B, s.phi_max_V, s.phi_T_V);
  const Eigen::Vector3d L_ST_shifted = res.L_ST_B - delta.cross(res.F_ST_B);
  const double expected = switching_function(model.omega_hat(y, C_BN), L_ST_shifted, s.phi_T_V);
  CHECK(model.switching(t, y) == Approx(expected).epsilon(1e-10));
  // And it differs from the true-CM switching function (the error is visible).
  CHECK(std::abs(expected - switching_function(model.omega_hat(y, C_BN), res.L_ST_B, s.phi_T_V)) >
        1e-3 * std::abs(expected));
}

TEST_CASE("Output times a few ulps before a control sample are one instant (no CV_TOO_CLOSE)", "[simulator]") {
  // Found by fuzzing: output_dt = 60 - 1ulp with a 5 s zero-order hold put an output time
  // 1e-14 s before a sample time, and the integrator was asked to step by 1e-14 s.
  Scenario s = lead_follower(0.5);
  s.timing = ControlTiming::Sampled;
  s.control_period_s = 5.0;
  s.output_dt_s = 59.99999999999999;
  const Result r = simulate(s);
  CHECK(r.completed);
  CHECK(r.size() == 31);  // 0, 60 - 1ulp, ..., 30 (60 - 1ulp) = 1800 s within the merge tolerance
  CHECK(r.T_J.allFinite());
}

