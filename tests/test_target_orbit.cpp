// SPDX-License-Identifier: BSD-3-Clause
// The target's absolute orbit block of the state (Scenario::target_orbit, detumble_model.hpp):
// against an independent Cartesian two-body integration with the same force, its zero
// without force, its independence from the rest of the run, and the removal's hand-over.
#include <catch2/catch.hpp>
#include <cmath>

#include "test_interactions.hpp"
#include "touchless/mission.hpp"
#include "touchless/simulator_impl.hpp"

using namespace touchless;
using Catch::Matchers::Contains;

namespace {

//! A constant force c_B [N] on the servicer (in B), no torque: with the target at rest in
//! N (B = N) the target feels exactly -c_B in N.
struct ConstantForce {
  struct Result {
    Eigen::Vector3d F_S_B = Eigen::Vector3d::Zero(), L_T_B = Eigen::Vector3d::Zero(), L_ST_B = Eigen::Vector3d::Zero();
  };
  Eigen::Vector3d c_B = Eigen::Vector3d::Zero();
  void resize(Result&) const {}
  void evaluate(const Eigen::Vector3d&, double, double, Result& out) const { out.F_S_B = c_B; }
};

//! Classical RK4 of r'' = -mu r / |r|^3 + a_N in Cartesian N coordinates, in long double
//! (its rounding over a day of 1 s steps stays below 1e-6 m; in double it reaches 1 mm):
//! independent of the engine's displacement form and of Battin's f(q).
using V3L = Eigen::Matrix<long double, 3, 1>;
void two_body_rk4(double mu, const Eigen::Vector3d& a_N, double h, int steps, V3L& r, V3L& v) {
  const long double m = mu, dt = h;
  const V3L a = a_N.cast<long double>();
  const auto acc = [&](const V3L& x) -> V3L { return -m * x / std::pow(x.norm(), 3.0L) + a; };
  for (int k = 0; k < steps; ++k) {
    const V3L k1r = v, k1v = acc(r);
    const V3L k2r = v + 0.5L * dt * k1v, k2v = acc(r + 0.5L * dt * k1r);
    const V3L k3r = v + 0.5L * dt * k2v, k3v = acc(r + 0.5L * dt * k2r);
    const V3L k4r = v + dt * k3v, k4v = acc(r + dt * k3r);
    r += dt / 6 * (k1r + 2 * k2r + 2 * k3r + k4r);
    v += dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
  }
}

Scenario at_rest(double hours) {
  Scenario s = preset("fig8-lf");
  s.hours = hours;
  s.output_dt_s = 3600;
  s.omega0_BN_B_rad_s.setZero();
  s.quat0_BN = Quat(1, 0, 0, 0);
  s.target_orbit = true;
  return s;
}

}  // namespace

TEST_CASE("Target orbit: under a constant inertial force it is the two-body motion integrated independently",
          "[target_orbit][simulator]") {
  Scenario s = at_rest(24);
  const MassProperties mp = box_and_panel();
  const ConstantForce f{Eigen::Vector3d(4e-3, -7e-3, 2e-3)};  // [N] on the servicer; -f on the target
  const Result r = simulate_model(s, mp, f, f, s.X_r_m);
  REQUIRE(r.completed);
  // The attitude stays at rest (no torque): B = N, the target's acceleration is -c / m_T.
  CHECK((r.quat_BN.bottomRows(1).transpose() - Eigen::Vector4d(1, 0, 0, 0)).norm() < 1e-12);
  const double n = s.mean_motion_rad_s, R0 = reference_orbit_radius_m(n), m_T = mp.mass_kg;
  V3L rr(R0, 0, 0), vv(0, R0 * n, 0);  // the reference circular orbit at t = 0 (H = N)
  double max_dr = 0;
  for (Eigen::Index k = 1; k < r.size(); ++k) {
    two_body_rk4(kMuEarth_m3_s2, -f.c_B / m_T, 1.0, 3600, rr, vv);  // one output interval in 1 s steps
    Eigen::Vector3d r_ref, v_ref;
    const Eigen::Matrix3d NH = dcm_NH(cos_sin(n * r.t_s[k]));
    r_ref = R0 * NH.col(0), v_ref = R0 * n * NH.col(1);
    const Eigen::Vector3d dr = (rr - r_ref.cast<long double>()).cast<double>();
    const Eigen::Vector3d dv = (vv - v_ref.cast<long double>()).cast<double>();
    // The engine's global error: its steps' local errors (each within the block's atol, 1e-4 m and
    // 1e-8 m/s, plus rtol 1e-8 of the displacement) summed over the day's steps.
    CHECK((r.target_dr_N_m.row(k).transpose() - dr).norm() < 1e-3 + 1e-6 * dr.norm());
    CHECK((r.target_dv_N_m_s.row(k).transpose() - dv).norm() < 1e-7 + 1e-6 * dv.norm());
    const double a = double(1.0L / (2.0L / rr.norm() - vv.squaredNorm() / (long double)kMuEarth_m3_s2));
    CHECK(r.target_delta_a_m[k] == Approx(a - R0).margin(1e-2));
    max_dr = std::max(max_dr, dr.norm());
  }
  CHECK(max_dr > 100.0);  // the force moved the target by more than the tolerances tested
  // Gauss's first-order rate for a circular orbit, da/dt = 2 a_t / n, averaged: the mean
  // along-track acceleration of a force fixed in N over whole orbits is zero, so is Delta-a
  // after one sidereal day to first order (here: a few m against an amplitude of hundreds).
  const double amp = 2 * (f.c_B.head<2>().norm() / m_T) / (n * n);
  CHECK(std::abs(r.target_delta_a_m.maxCoeff() - r.target_delta_a_m.minCoeff()) > 0.5 * amp);
}

TEST_CASE("Target orbit: no force keeps it on the reference orbit, and it leaves the rest of the run unchanged",
          "[target_orbit][simulator]") {
  Scenario s = at_rest(24);
  s.potentials_on = false;  // no force at all
  const Result z = simulate(s);
  REQUIRE(z.completed);
  CHECK(z.target_dr_N_m.cwiseAbs().maxCoeff() < 1e-6);
  CHECK(z.target_delta_a_m.cwiseAbs().maxCoeff() < 1e-6);
  // fig8 with the block on: the attitude, the relative motion and dV are those without it (the
  // block only observes the reaction), within the integrator's tolerance; without it, zero.
  Scenario a = preset("fig8");
  a.hours = 6;
  const Result off = simulate(a);
  a.target_orbit = true;
  const Result on = simulate(a);
  REQUIRE(on.size() == off.size());
  for (Eigen::Index k = 0; k < on.size(); ++k) {
    // (measured: the same steps and the same bits; the tolerance factor, integrator.hpp)
    CHECK(on.T_J[k] == Approx(off.T_J[k]).epsilon(1e-12));
    CHECK((on.r_H_m.row(k) - off.r_H_m.row(k)).norm() < 1e-9);
  }
  CHECK(off.target_delta_a_m.cwiseAbs().maxCoeff() == 0.0);
  CHECK(on.target_delta_a_m.cwiseAbs().maxCoeff() > 0.0);
  CHECK(std::isfinite(on.target_delta_a_m[on.size() - 1]));
  // The fixed inertial offset has no orbit: refused naming the field.
  Scenario bad = preset("fig8");
  bad.relative_motion = RelativeMotion::FixedInertial;
  bad.target_orbit = true;
  CHECK_THROWS_WITH(validate(bad), Contains("target_orbit") && Contains("fixed-inertial"));
}
