// SPDX-License-Identifier: BSD-3-Clause
// Numerical edge cases (issue 6): near-touching and overlapping spheres, an ill-conditioned
// target elastance, a run whose servicer passes through the target, tumble rates of 0 and
// 30 deg/s, a 30-day run, and the step and wall-time budgets.
#include <catch2/catch.hpp>
#include <Eigen/LU>
#include <chrono>
#include <cmath>
#include <limits>

#include "touchless/mass.hpp"
#include "touchless/msm.hpp"
#include "touchless/orbit.hpp"
#include "touchless/simulator.hpp"

using namespace touchless;
using Catch::Matchers::Contains;

namespace {

SphereSet<1> one(double R, const Eigen::Vector3d& c = Eigen::Vector3d::Zero()) {
  Positions<1> p = c;
  return SphereSet<1>(VectorN<1>::Constant(R), p);
}

Scenario lead_follower(double hours) {
  Scenario s = preset("fig8-lf");
  s.hours = hours;
  return s;
}

bool all_finite(const Result& r) {
  return r.t_s.allFinite() && r.omega_BN_B.allFinite() && r.quat_BN.allFinite() && r.H_N.allFinite() &&
         r.T_J.allFinite() && r.r_H_m.allFinite() && r.v_H_m_s.allFinite() && r.phi_S_V.allFinite() &&
         r.dV_m_s.allFinite() && r.X_m.allFinite();
}

// The in-plane LROE (z = 0) whose path is at r0 (Hill x, y) at t = 0 and at r1 at t1:
// eq (12) is linear in (A1, A2, x_off, y_off).
Vector6d lroe_through(const Eigen::Vector2d& r0, const Eigen::Vector2d& r1, double t1, double n = kMeanMotionGEO) {
  const double c = std::cos(n * t1), s = std::sin(n * t1);
  Eigen::Matrix4d M;
  M << 1, 0, 1, 0,              //
      0, -2, 0, 1,              //
      c, -s, 1, 0,              //
      -2 * s, -2 * c, -1.5 * n * t1, 1;
  const Eigen::Vector4d a = M.lu().solve(Eigen::Vector4d(r0.x(), r0.y(), r1.x(), r1.y()));
  Vector6d X;
  X << a[0], a[1], a[2], a[3], 0, 0;
  return X;
}

// Smallest distance [m] of the reference path from the target CM over [0, t_end].
double min_reference_distance(const Vector6d& X, double t_end, double n = kMeanMotionGEO) {
  double best = std::numeric_limits<double>::infinity();
  for (int k = 0; k <= 20000; ++k) {
    Eigen::Vector3d r, v;
    lroe_to_rv(X, n, t_end * k / 20000.0, r, v);
    best = std::min(best, r.norm());
  }
  return best;
}

// Radius [m] of the smallest ball about the target CM that contains every target sphere
// grown by the servicer radius: outside it no attitude can bring them into contact.
double contact_reach(const Scenario& s) {
  const SphereSet<3> t = msm_model<3>(target_mass_properties(s).cm_B_m);
  double reach = 0;
  for (Eigen::Index i = 0; i < t.size(); ++i) reach = std::max(reach, t.r_B().col(i).norm() + t.radius()[i]);
  return reach + s.servicer_radius_m;
}

}  // namespace

TEST_CASE("Near-touching spheres give finite charges, a stronger force and F_S = -F_T", "[edge][msm]") {
  // Two unit spheres: touching at a centre distance of 2 m.
  const MsmInteraction<1> msm(one(1.0), one(1.0));
  for (const double phi_T : {1e4, -1e4}) {
    const auto far = msm.evaluate(Eigen::Vector3d(4.0, 0, 0), 1e4, phi_T);  // 2x touching
    for (const double f : {1.0001, 1.01}) {
      INFO("phi_T " << phi_T << ", distance " << f << " x touching");
      const auto r = msm.evaluate(Eigen::Vector3d(2.0 * f, 0, 0), 1e4, phi_T);
      CHECK(r.q_S.allFinite());
      CHECK(r.q_T.allFinite());
      CHECK(r.F_T_B.allFinite());
      CHECK(r.L_T_B.allFinite());
      CHECK(r.pivot_ratio > 0.5);  // well conditioned: sigma R_S = 1 - 1/d^2 ~ 0.75
      CHECK(r.F_T_B.norm() > far.F_T_B.norm());
      CHECK((r.F_S_B + r.F_T_B).norm() <= 1e-14 * r.F_T_B.norm());
      // Like potentials repel (target pushed to -x), unlike attract (to +x).
      CHECK(r.F_T_B.x() * phi_T < 0);
      CHECK(r.q_S[0] > 0);
      CHECK(r.q_T[0] * phi_T > 0);
    }
  }

  // The paper's servicer near the box-and-panel bus sphere (sphere 0), approaching along -z.
  const SphereSet<3> target = msm_model<3>(box_and_panel().cm_B_m);
  const MsmInteraction<3> bp(target, one(2.0));
  const Eigen::Vector3d rho0 = target.r_B().col(0);
  const double touch = target.radius()[0] + 2.0;
  const auto far = bp.evaluate(rho0 + Eigen::Vector3d(0, 0, -2 * touch), 2e4, -2e4);
  for (const double f : {1.0001, 1.01}) {
    INFO("bus sphere, distance " << f << " x touching");
    const auto r = bp.evaluate(rho0 + Eigen::Vector3d(0, 0, -f * touch), 2e4, -2e4);
    CHECK(r.q_S.allFinite());
    CHECK(r.q_T.allFinite());
    CHECK(r.L_T_B.allFinite());
    CHECK(r.F_T_B.norm() > far.F_T_B.norm());
    CHECK((r.F_S_B + r.F_T_B).norm() <= 1e-13 * r.F_T_B.norm());
    CHECK(r.torque(2e4, -2e4).isApprox(r.L_T_B, 1e-12));
  }
}

TEST_CASE("Exactly touching or overlapping spheres are InvalidInput naming r_ST_B", "[edge][msm][errors]") {
  const MsmInteraction<1> msm(one(1.0), one(1.0));
  for (const double d : {2.0, 1.999999, 1.0, 0.0}) {
    INFO("centre distance " << d);
    try {
      msm.evaluate(Eigen::Vector3d(d, 0, 0), 1e4, -1e4);
      FAIL("no exception at centre distance " << d);
    } catch (const InvalidInput& e) {
      INFO(e.what());
      CHECK(e.field() == "r_ST_B");
      CHECK_THAT(std::string(e.what()), Contains("overlaps target sphere 0"));
    }
  }
  // Overlap with the second sphere of a set names that sphere.
  Positions<2> p;
  p << 0, 10, 0, 0, 0, 0;
  const MsmInteraction<2> two(SphereSet<2>(VectorN<2>(1, 1), p), one(1.0));
  CHECK_THROWS_WITH(two.evaluate(Eigen::Vector3d(11.5, 0, 0), 1e4, 1e4), Contains("overlaps target sphere 1"));
}

TEST_CASE("Almost coincident target spheres: InvalidInput naming target.elastance.rcond", "[edge][msm][errors]") {
  // S_TT = [[1, 1/d], [1/d, 1]]: indefinite for d < 1, rcond ~ (d - 1)/2 just above.
  for (const double d : {1e-9, 0.5, 1.0, 1.0 + 1e-14}) {
    INFO("centre distance " << d);
    Positions<2> p;
    p << 0, d, 0, 0, 0, 0;
    try {
      MsmInteraction<2>(SphereSet<2>(VectorN<2>(1, 1), p), one(1.0));
      FAIL("no exception at centre distance " << d);
    } catch (const InvalidInput& e) {
      INFO(e.what());
      CHECK(e.field() == "target.elastance.rcond");
      CHECK_THAT(std::string(e.what()), Contains("ill-conditioned"));
    }
  }
  // Comfortably apart it is accepted, with the rcond it reports.
  Positions<2> p;
  p << 0, 1.5, 0, 0, 0, 0;
  const MsmInteraction<2> ok(SphereSet<2>(VectorN<2>(1, 1), p), one(1.0));
  CHECK(ok.rcond_target() > 1e-3);
  CHECK(ok.rcond_target() < 1);
}

TEST_CASE("A reference orbit through the target is refused before the run, with the numbers", "[edge][simulator]") {
  Scenario s = lead_follower(1.5);
  s.orbit = OrbitKind::Custom;
  // From (0, 20) m to the target CM in one hour.
  s.X_r_m = lroe_through({0, 20}, {0, 0}, 3600.0);
  const double reach = contact_reach(s);
  INFO("contact reach " << reach << " m; reference closest approach " << min_reference_distance(s.X_r_m, 5400.0));
  // Within this distance of the CM the servicer overlaps the bus sphere for any attitude.
  REQUIRE(min_reference_distance(s.X_r_m, 5400.0) < 1.0);
  for (const bool run : {false, true}) {
    try {
      if (run) simulate(s);
      else validate(s);
      FAIL("expected an InvalidInput");
    } catch (const InvalidInput& e) {
      const std::string what = e.what();
      INFO(what);
      CHECK(e.field() == "X_r_m, servicer_radius_m");
      CHECK_THAT(what, Contains("can touch the target"));
      CHECK_THAT(what, Contains("contact distance = target bounding sphere"));
      CHECK_THAT(what, Contains(detail::to_str(reach)));
    }
  }

  // A pass just outside the reach of every target sphere completes.
  s.X_r_m = lroe_through({0, 20}, {12, 0}, 3600.0);
  const double closest = min_reference_distance(s.X_r_m, 5400.0);
  INFO("close pass: closest approach " << closest << " m, reach " << reach << " m");
  REQUIRE(closest > reach);
  REQUIRE(closest < reach + 0.5);
  const Result r = simulate(s);
  CHECK(r.completed);
  CHECK(all_finite(r));
  CHECK(r.r_H_m.rowwise().norm().minCoeff() < 12.0);
  // Possible, but close: the run warns.
  REQUIRE(r.warnings.size() == 1);
  CHECK_THAT(r.warnings[0], Contains("close geometry (X_r_m)"));
}

TEST_CASE("Zero tumble: runs, T stays near zero, the potential stays bang-bang", "[edge][simulator]") {
  for (const RateSource src : {RateSource::Hill, RateSource::Inertial}) {
    Scenario s = lead_follower(6);
    s.omega0_BN_B_rad_s.setZero();
    s.rate_source = src;
    const Result r = simulate(s);
    INFO((src == RateSource::Hill ? "hill" : "inertial") << ": max T " << r.T_J.maxCoeff() << " J, switches "
                                                         << r.stats.switches);
    REQUIRE(r.completed);
    CHECK(all_finite(r));
    CHECK(r.T_J[0] == 0.0);
    // A detumbling target (fig8) starts with T ~ 5 J; the electrostatic torque can only
    // stir a target at rest by the small amount the dwell lets through.
    const double T_fig8 = 0.5 * lead_follower(1).omega0_BN_B_rad_s.dot(
                                    target_mass_properties(s).inertia_cm_B * lead_follower(1).omega0_BN_B_rad_s);
    CHECK(r.T_J.maxCoeff() < 1e-2 * T_fig8);
    CHECK((r.phi_S_V.array().abs() == s.phi_max_V).all());
    CHECK(r.stats.switches <= long(s.hours * 3600 / s.dwell_s) + 1);
  }
}

TEST_CASE("A 30 deg/s tumble runs for 3 h within a sane budget", "[edge][simulator]") {
  Scenario s = lead_follower(3);
  s.omega0_BN_B_rad_s = Eigen::Vector3d(1, 1, 1).normalized() * (30 * kDeg);
  s.max_steps = 2000000;
  s.max_wall_s = 60;
  const Result r = simulate(s);
  INFO("steps " << r.stats.steps << ", switches " << r.stats.switches << ", wall " << r.stats.wall_s << " s, T end/T0 "
                << r.T_J[r.size() - 1] / r.T_J[0]);
  REQUIRE(r.completed);
  CHECK(all_finite(r));
  CHECK(r.T_J[r.size() - 1] < r.T_J[0]);
  CHECK(r.T_J.maxCoeff() <= r.T_J[0] * (1 + 1e-6));
  double dq = 0;
  for (Eigen::Index k = 0; k < r.size(); ++k) dq = std::max(dq, std::abs(r.quat_BN.row(k).norm() - 1));
  CHECK(dq < 1e-6);
}

TEST_CASE("A 30-day lead-follower run completes with T finite and decreasing", "[edge][simulator][long]") {
  Scenario s = lead_follower(720);
  s.output_dt_s = 600;
  const auto w0 = std::chrono::steady_clock::now();
  const Result r = simulate(s);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
  const Eigen::Index n = r.size();
  INFO("30 days: wall " << wall << " s, steps " << r.stats.steps << ", switches " << r.stats.switches
                        << ", T end/T0 " << r.T_J[n - 1] / r.T_J[0]);
  REQUIRE(r.completed);
  CHECK(n == 720 * 6 + 1);
  CHECK(all_finite(r));
  // Decreasing overall: every 5-day block ends below where it started until T reaches
  // the residual level (1% of T0, where the dwell-limited switching keeps stirring it by
  // a few percent of that level), and it stays there to the end.
  const double T0 = r.T_J[0];
  const Eigen::Index block = 5 * 24 * 6;
  for (Eigen::Index k = 0; k + block < n; k += block) {
    INFO("block from day " << k / (24 * 6) << ": T/T0 " << r.T_J[k] / T0 << " -> " << r.T_J[k + block] / T0);
    if (r.T_J[k] > 1e-2 * T0) CHECK(r.T_J[k + block] < r.T_J[k]);
  }
  CHECK(r.T_J.tail(10 * 24 * 6).maxCoeff() < 1e-2 * T0);
  CHECK(r.T_J[n - 1] < 1e-2 * T0);
}

TEST_CASE("Step and wall-time budgets stop the run, name the budget and keep the history", "[edge][simulator]") {
  SECTION("step budget") {
    Scenario s = lead_follower(24);
    s.max_steps = 5000;
    try {
      simulate(s);
      FAIL("expected a SimulationError");
    } catch (const SimulationError& e) {
      INFO(e.what());
      CHECK_THAT(std::string(e.what()), Contains("step budget exceeded at t = "));
      CHECK_THAT(std::string(e.what()), Contains("max_steps = 5000"));
      const Result& r = e.partial();
      CHECK_FALSE(r.completed);
      CHECK(r.size() > 10);
      CHECK(r.t_s[r.size() - 1] < 24 * 3600.0);
      CHECK(r.stats.steps > 5000);
      CHECK(all_finite(r));
    }
  }
  SECTION("wall-time budget") {
    Scenario s = lead_follower(240);  // about 4 s of work
    s.max_wall_s = 0.05;
    const auto w0 = std::chrono::steady_clock::now();
    try {
      simulate(s);
      FAIL("expected a SimulationError");
    } catch (const SimulationError& e) {
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
      INFO(e.what() << "; wall " << wall << " s");
      CHECK_THAT(std::string(e.what()), Contains("wall-time budget exceeded at t = "));
      CHECK_THAT(std::string(e.what()), Contains("max_wall_s = 0.05"));
      CHECK(wall < 10.0);  // stopped promptly, not at the end of the ~4 s run (generous: shared machines)
      const Result& r = e.partial();
      CHECK_FALSE(r.completed);
      CHECK(r.error == e.what());
      CHECK(r.size() > 1);
      CHECK(r.t_s[r.size() - 1] < 240 * 3600.0);
      CHECK(r.stats.wall_s >= 0.05);
      CHECK(all_finite(r));
    }
  }
}
