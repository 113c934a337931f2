// SPDX-License-Identifier: BSD-3-Clause
// The held guidance inside the event loop (guidance.hpp, Scenario::guidance = "hold",
// docs/model.md §10.5): the planner's parts against independent formulas, the re-plan events
// against a fixed hold point, and the new fields' validation; the re-planned natural orbit
// (guidance "replan", OrbitPlanner) against dense samples of its orbits.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

#include "touchless/control.hpp"
#include "touchless/geometry.hpp"
#include "touchless/guidance.hpp"
#include "touchless/mass.hpp"
#include "touchless/reach.hpp"
#include "touchless/simulator.hpp"

using namespace touchless;
using Catch::Matchers::Contains;

namespace {
Eigen::Vector3d r_N_at(const Result& r, Eigen::Index k) {
  return dcm_NH(r.scenario.mean_motion_rad_s, r.t_s[k]) * r.r_H_m.row(k).transpose();
}
}  // namespace

TEST_CASE("Fibonacci directions are unit vectors that cover the sphere evenly", "[guidance]") {
  const Eigen::Matrix3Xd u = fibonacci_sphere(400);
  REQUIRE(u.cols() == 400);
  for (Eigen::Index j = 0; j < u.cols(); ++j) CHECK(u.col(j).norm() == Approx(1).epsilon(1e-14));
  // Even cover: the mean is near zero and the second moment near I/3.
  CHECK(u.rowwise().mean().norm() < 1e-2);
  const Eigen::Matrix3d M = u * u.transpose() / 400.0;
  CHECK((M - Eigen::Matrix3d::Identity() / 3.0).cwiseAbs().maxCoeff() < 1e-2);
}

TEST_CASE("The planner's torque-free motion keeps T and H_N and spins a principal axis uniformly", "[guidance]") {
  const Eigen::Matrix3d I = box_and_panel().inertia_cm_B;
  const Eigen::Vector3d w0 = Eigen::Vector3d(0.9, 1.7, -0.6) * kDeg;
  const Quat q0 = Quat(0.9, 0.1, -0.3, 0.2).normalized();
  Eigen::Matrix4Xd q;
  Eigen::Matrix3Xd w;
  torque_free_samples(I, q0, w0, 1800.0, 45, q, w);
  REQUIRE(q.cols() == 45);
  const double T0 = kinetic_energy(I, w0);
  const Eigen::Vector3d H0 = momentum_N(I, q0, w0);
  for (Eigen::Index k = 0; k < q.cols(); ++k) {
    CHECK(kinetic_energy(I, w.col(k)) == Approx(T0).epsilon(1e-10));
    CHECK((momentum_N(I, Quat(q.col(k)), w.col(k)) - H0).norm() < 1e-8 * H0.norm());
  }
  // A spin about a principal axis e at rate W: omega stays, the attitude turns by W t about e.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(I);
  const Eigen::Vector3d e = eig.eigenvectors().col(2);
  const double W = 2 * kDeg;
  torque_free_samples(I, Quat(1, 0, 0, 0), W * e, 1800.0, 45, q, w);
  for (Eigen::Index k = 0; k < q.cols(); ++k) {
    const double t = 40.0 * k;
    CHECK((w.col(k) - W * e).norm() < 1e-12);
    const Quat exact(std::cos(W * t / 2), std::sin(W * t / 2) * e.x(), std::sin(W * t / 2) * e.y(),
                     std::sin(W * t / 2) * e.z());
    CHECK((Quat(q.col(k)) - exact).norm() < 1e-7);  // RK4 at 1 s: ~2e-8 rad after 30 min at 2 deg/s
  }
}

TEST_CASE("The planner picks the reach map's maximum at the hold distance", "[guidance]") {
  const MassProperties mp = box_and_panel();
  const MsmInteraction<3> msm(msm_model<3>(mp.cm_B_m), SphereSet<1>(VectorN<1>::Constant(2.0), Positions<1>::Zero()));
  HoldPlanner planner(mp.inertia_cm_B, 12.75, 60, 2.0, 20e3, 20e3);
  const Quat q = Quat(0.9, 0.1, -0.3, 0.2).normalized();
  const Eigen::Vector3d w = Eigen::Vector3d(0.9, 1.7, -0.6) * kDeg;
  const HoldPlan p = planner.plan(msm, q, w);
  CHECK(p.hold_N_m.norm() == Approx(12.75).epsilon(1e-12));
  CHECK_FALSE(p.stalled);
  // The same map, written out: no direction of the grid does better.
  Eigen::Matrix4Xd qs;
  Eigen::Matrix3Xd ws;
  torque_free_samples(mp.inertia_cm_B, q, w, HoldPlanner::kWindow_s, HoldPlanner::kSamples, qs, ws);
  const Eigen::Matrix3Xd dirs = fibonacci_sphere(60);
  const Eigen::MatrixXd R = reach_map(msm, qs, ws, dirs, Eigen::VectorXd::Constant(1, 12.75), 20e3, 20e3);
  CHECK(p.reach_W == Approx(R.maxCoeff()).epsilon(1e-12));
  CHECK(p.reach_W > 0);
  // A pure minor-axis spin is stalled (I_d / I_min = 1).
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(mp.inertia_cm_B);
  CHECK(planner.stalled(2 * kDeg * eig.eigenvectors().col(0)));
  CHECK_FALSE(planner.stalled(2 * kDeg * eig.eigenvectors().col(2)));
}

TEST_CASE("Guidance hold: one plan at t = 0 flies exactly the fixed hold point it chose", "[guidance][simulator]") {
  Scenario s = preset("fig8-lf");
  s.hours = 3;  // shorter than replan_h: the plan at t = 0 only
  s.guidance = "hold";
  s.hold_slew_h = 1;
  s.output_dt_s = 300;
  const Result held = simulate(s);
  REQUIRE(held.completed);
  CHECK(held.stats.replans == 1);
  const Eigen::Vector3d p = held.hold_N_m.row(0).transpose();
  CHECK(p.norm() == Approx(1.02 * keep_out_distance_m(s)).epsilon(1e-12));
  for (Eigen::Index k = 0; k < held.size(); ++k) CHECK((held.hold_N_m.row(k).transpose() - p).norm() == 0.0);
  Scenario fixed = preset("fig8-lf");
  fixed.hours = 3;
  fixed.hold_slew_h = 1;
  fixed.output_dt_s = 300;
  fixed.hold_N_m = p;
  const Result ref = simulate(fixed);
  REQUIRE(ref.size() == held.size());
  for (Eigen::Index k = 0; k < ref.size(); ++k) {
    CHECK(held.T_J[k] == ref.T_J[k]);
    CHECK((held.r_H_m.row(k) - ref.r_H_m.row(k)).norm() == 0.0);
  }
}

TEST_CASE("Guidance hold: a re-plan every replan_h, each point reached and held outside the keep-out",
          "[guidance][simulator]") {
  Scenario s = preset("fig8-lf");
  s.hours = 12;
  s.guidance = "hold";
  s.replan_h = 4;
  s.hold_slew_h = 1.5;
  s.potential_law = "minor-axis-energy";
  const Result r = simulate(s);
  REQUIRE(r.completed);
  CHECK(r.stats.replans == 3);  // t = 0, 4 h, 8 h (none at the final time)
  CHECK(r.stats.min_separation_m >= 12.5);
  int changes = 0;
  for (Eigen::Index k = 1; k < r.size(); ++k) {
    if ((r.hold_N_m.row(k) - r.hold_N_m.row(k - 1)).norm() > 0) {
      ++changes;
      CHECK(std::fmod(r.t_s[k - 1], 4 * 3600.0) == 0.0);  // the change is seen at the sample after a re-plan
    }
    // From 3 h after each re-plan on, the servicer is at its hold point, fixed in N.
    if (std::fmod(r.t_s[k], 4 * 3600.0) >= 3 * 3600.0)
      CHECK((r_N_at(r, k) - r.hold_N_m.row(k).transpose()).norm() < 0.05);
  }
  CHECK(changes <= 2);
  CHECK(r.T_J[r.size() - 1] < r.T_J[0]);  // it drains
}

TEST_CASE("Guidance hold: replan_when stall flies the orbit while the tumble is not stalled", "[guidance][simulator]") {
  Scenario s = preset("fig8-lf");
  s.hours = 8;
  s.guidance = "hold";
  s.replan_when = "stall";
  s.hold_stall_ratio = 1.0;  // no state but a pure minor-axis spin is stalled
  s.output_dt_s = 600;
  const Result r = simulate(s);
  CHECK(r.stats.replans == 0);
  for (Eigen::Index k = 0; k < r.size(); ++k) CHECK(r.hold_N_m.row(k).norm() == 0.0);
  Scenario orbit = s;
  orbit.guidance = "orbit";
  const Result o = simulate(orbit);
  // The same run as the paper's guidance (the integrator only stops at the re-plan times).
  CHECK(o.T_J[o.size() - 1] == Approx(r.T_J[r.size() - 1]).epsilon(1e-7));
}

TEST_CASE("Guidance hold: bad settings are refused naming the field", "[guidance][errors]") {
  Scenario s = preset("fig8-lf");
  s.guidance = "teleport";
  CHECK_THROWS_WITH(validate(s), Contains("guidance") && Contains("teleport"));
  s = preset("fig8-lf");
  s.guidance = "hold";
  s.replan_h = 0;
  CHECK_THROWS_WITH(validate(s), Contains("replan_h"));
  s.replan_h = -std::nan("");
  CHECK_THROWS_WITH(validate(s), Contains("replan_h"));
  s = preset("fig8-lf");
  s.guidance = "hold";
  s.replan_when = "sometimes";
  CHECK_THROWS_WITH(validate(s), Contains("replan_when"));
  s = preset("fig8-lf");
  s.guidance = "hold";
  s.hold_N_m = Eigen::Vector3d(0, 15, 0);
  CHECK_THROWS_WITH(validate(s), Contains("hold_N_m"));
  s = preset("fig8-lf");
  s.guidance = "hold";
  s.hold_distance_m = 12.0;  // inside the 12.5 m keep-out
  CHECK_THROWS_WITH(simulate(s), Contains("hold_distance_m") && Contains("keep-out"));
  s.hold_distance_m = 0;
  s.hold_directions = 0;
  CHECK_THROWS_WITH(validate(s), Contains("hold_directions"));
  s = preset("fig8-lf");
  s.guidance = "hold";
  s.relative_motion = RelativeMotion::FixedInertial;
  CHECK_THROWS_WITH(validate(s), Contains("guidance") && Contains("relative_motion"));
}

namespace {
//! [m] min |r_H| over one period from t0 of the natural orbit X, densely sampled (eq 12).
double orbit_min_m(const Vector6d& X, double n, double t0, int samples = 20000) {
  double m = std::numeric_limits<double>::infinity();
  for (int j = 0; j <= samples; ++j) {
    Eigen::Vector3d r, v;
    lroe_to_rv(X, n, t0 + j * (2 * kPi / n) / samples, r, v);
    m = std::min(m, r.norm());
  }
  return m;
}
}  // namespace

TEST_CASE("Guidance replan: the first orbit is drift-free at 1.02 x the keep-out, the impulses passively safe",
          "[guidance]") {
  const MassProperties mp = box_and_panel();
  const MsmInteraction<3> msm(msm_model<3>(mp.cm_B_m), SphereSet<1>(VectorN<1>::Constant(2.0), Positions<1>::Zero()));
  const double n = kMeanMotionGEO, keep = 12.5;
  OrbitPlanner planner(mp.inertia_cm_B, n, keep, 20e3, 20e3);
  const Quat q = Quat(0.9, 0.1, -0.3, 0.2).normalized();
  const Eigen::Vector3d w = Eigen::Vector3d(0.9, 1.7, -0.6) * kDeg;
  const OrbitPlan p = planner.first(msm, q, w, 0);
  CHECK(p.X_r_m[2] == 0.0);  // x_off = 0: no along-track drift
  CHECK(p.min_separation_m == Approx(1.02 * keep).epsilon(1e-12));  // scaled on its samples
  CHECK(orbit_min_m(p.X_r_m, n, 0.0) == Approx(1.02 * keep).epsilon(2e-3));
  CHECK(orbit_min_m(p.X_r_m, n, 0.0) >= keep);
  CHECK(p.reach_W > 0);
  CHECK_FALSE(p.impulse);
  // Reproducible from its seed; another seed searches another stream.
  CHECK(planner.first(msm, q, w, 0).X_r_m == p.X_r_m);
  CHECK(planner.first(msm, q, w, 1).X_r_m != p.X_r_m);

  // An impulse 5 h later from a point of that orbit: through the same position, drift-free,
  // never inside the keep-out over its whole orbit, and its Delta-V is the velocity jump.
  const double t = 5 * 3600.0;
  Eigen::Vector3d r, v;
  lroe_to_rv(p.X_r_m, n, t, r, v);
  const OrbitPlan i = planner.impulse(msm, q, w, t, r, v, 3);
  REQUIRE(i.impulse);
  Eigen::Vector3d r1, v1;
  lroe_to_rv(i.X_r_m, n, t, r1, v1);
  CHECK((r1 - r).norm() < 1e-9 * r.norm());
  CHECK((v1 - i.v_new_H_m_s).norm() < 1e-12);
  CHECK(std::abs(i.X_r_m[2]) < 1e-9 * i.X_r_m.norm());
  CHECK(orbit_min_m(i.X_r_m, n, t) >= keep);
  CHECK(i.dv_m_s == Approx((i.v_new_H_m_s - v).norm()).epsilon(1e-14));
  // At least as good as flying on: the current orbit (drift-free already) is a candidate.
  CHECK(i.reach_W >= p.reach_W * (1 - 1e-9) - 1e-12);
}

TEST_CASE("Guidance replan: the run starts on the planned orbit, each impulse in dV, never inside the keep-out",
          "[guidance][simulator]") {
  Scenario s = preset("fig8");
  s.hours = 12;
  s.guidance = "replan";
  s.replan_h = 4;
  s.output_dt_s = 600;
  const Result r = simulate(s);
  REQUIRE(r.completed);
  CHECK(r.stats.replans == 3);  // t = 0, 4 h, 8 h
  CHECK(r.X_r_m[2] == 0.0);
  CHECK(r.scenario.X_r_m == r.X_r_m);
  Eigen::Vector3d r0, v0;
  lroe_to_rv(r.X_r_m, s.mean_motion_rad_s, 0.0, r0, v0);
  CHECK((r.r_H_m.row(0).transpose() - r0).norm() < 1e-12);
  CHECK((r.v_H_m_s.row(0).transpose() - v0).norm() < 1e-15);
  CHECK(r.stats.min_separation_m >= keep_out_distance_m(s));
  CHECK(r.stats.impulse_dv_m_s > 0);
  CHECK(r.dV_m_s[r.size() - 1] >= r.stats.impulse_dv_m_s);
  for (Eigen::Index k = 1; k < r.size(); ++k) CHECK(r.dV_m_s[k] >= r.dV_m_s[k - 1]);
  // replan_when stall with no state stalled: the paper's run (only stops at the re-plan times).
  Scenario st = preset("fig8");
  st.hours = 8;
  st.output_dt_s = 600;
  const Result o = simulate(st);
  st.guidance = "replan";
  st.replan_when = "stall";
  st.hold_stall_ratio = 1.0;
  const Result rs = simulate(st);
  CHECK(rs.stats.replans == 0);
  CHECK(rs.X_r_m == o.X_r_m);
  CHECK(o.T_J[o.size() - 1] == Approx(rs.T_J[rs.size() - 1]).epsilon(1e-7));
  Scenario bad = preset("fig8");
  bad.guidance = "replan";
  bad.hold_N_m = Eigen::Vector3d(0, 15, 0);
  CHECK_THROWS_WITH(validate(bad), Contains("hold_N_m"));
  bad = preset("fig8");
  bad.guidance = "replan";
  bad.relative_motion = RelativeMotion::FixedInertial;
  CHECK_THROWS_WITH(validate(bad), Contains("guidance") && Contains("relative_motion"));
}

TEST_CASE("The hold's keep-out barrier: the analytic equilibrium inside its band, and the keep-out kept under "
          "force-model error",
          "[guidance][simulator]") {
  // No electrostatics, a fixed hold point 0.1 m inside the band: the servicer settles where
  // the PD's pull in and the barrier's push out balance, d* = (kp d_ref + kb d_b) / (kp + kb)
  // (the CW terms differ by 3 n^2 / kp ~ 3e-4 relative between the two ends: negligible here).
  Scenario s = preset("fig8");
  s.potentials_on = false;
  s.hours = 12;
  s.output_dt_s = 600;
  const double keep = keep_out_distance_m(s), d_b = keep + s.hold_barrier_band_m, d_ref = d_b - 0.1;
  s.hold_N_m = Eigen::Vector3d(0, d_ref, 0);
  s.r0_H_m = *s.hold_N_m;  // H = N at t = 0: start at the hold point
  s.v0_H_m_s = Eigen::Vector3d(-s.mean_motion_rad_s * d_ref, 0, 0);  // at rest in N
  const double kp = std::pow(s.hold_bandwidth_n * s.mean_motion_rad_s, 2);
  const double kb = std::pow(s.hold_barrier_n * s.mean_motion_rad_s, 2);
  const double d_star = (kp * d_ref + kb * d_b) / (kp + kb);
  const Result on = simulate(s);
  REQUIRE(on.completed);
  for (Eigen::Index k = on.size() / 2; k < on.size(); ++k)
    CHECK(on.r_H_m.row(k).norm() == Approx(d_star).margin(2e-5));
  s.hold_barrier_n = 0;  // off: the hold point itself
  const Result off = simulate(s);
  for (Eigen::Index k = off.size() / 2; k < off.size(); ++k)
    CHECK(off.r_H_m.row(k).norm() == Approx(d_ref).margin(2e-5));

  // The held guidance at the keep-out itself with a 1-sphere control model (its force error
  // pushes the servicer in): through the keep-out without the barrier, outside it with.
  Scenario g = preset("fig8");
  g.hours = 12;
  g.output_dt_s = 60;
  g.guidance = "hold";
  g.potential_law = "minor-axis-energy";
  g.law_transverse_weight = 0.1;
  g.hold_slew_h = 3;
  g.control_spheres = 1;
  g.hold_distance_m = keep_out_distance_m(g);
  const Result kept = simulate(g);
  REQUIRE(kept.completed);
  CHECK(kept.stats.min_separation_m >= keep_out_distance_m(g));
  g.hold_barrier_n = 0;
  const Result through = simulate(g);
  CHECK(through.stats.min_separation_m < keep_out_distance_m(g));

  Scenario bad = preset("fig8");
  bad.hold_barrier_n = 5;
  CHECK_THROWS_WITH(validate(bad), Contains("hold_barrier_n"));
  bad.hold_barrier_n = std::nan("");
  CHECK_THROWS_WITH(validate(bad), Contains("hold_barrier_n"));
  bad = preset("fig8");
  bad.hold_barrier_band_m = 0;
  CHECK_THROWS_WITH(validate(bad), Contains("hold_barrier_band_m"));
}

TEST_CASE("The planners stop at the run's wall budget: a failed run at the plan, not a plan past max_wall_s",
          "[guidance][simulator][errors]") {
  // A budget already spent when the first plan starts: only the planners' own deadline checks
  // (reach.hpp's PlanDeadline) can end it there; the loop's check_wall would come after the plan.
  for (const char* g : {"hold", "replan"}) {
    Scenario s = preset("fig8");
    s.hours = 1;
    s.guidance = g;
    s.max_wall_s = 1e-9;
    try {
      simulate(s);
      FAIL("the run did not fail on its wall budget");
    } catch (const SimulationError& e) {
      CHECK_THAT(std::string(e.what()), Contains("at t = 0") && Contains("in a guidance's plan"));
      CHECK(e.partial().size() == 0);
    }
  }
}
