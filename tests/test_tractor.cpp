// SPDX-License-Identifier: BSD-3-Clause
// The electrostatic tractor's building blocks (include/touchless/tractor.hpp, docs/tractor.md):
// orbit utilities against their definitions, the reference law against the reference
// simulator's published unit-test values, the engine law's closed loop, and the run's checks.
#include <catch2/catch.hpp>
#include <random>

#include "touchless/tractor.hpp"

using namespace touchless;
using namespace touchless::tractor;

TEST_CASE("elements_to_rv: energy, angular momentum and the node line", "[tractor]") {
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(0, 1);
  const double mu = 3.986004418e14;
  for (int k = 0; k < 100; ++k) {
    Elements el{7e6 + 4e7 * u(rng), 0.6 * u(rng), 3.0 * u(rng), 6.2 * u(rng), 6.2 * u(rng), 6.2 * u(rng)};
    Vector3d r, v;
    elements_to_rv(mu, el, r, v);
    CHECK(semimajor_axis(mu, r, v) == Approx(el.a_m).epsilon(1e-12));
    double e, i;
    ecc_incl(mu, r, v, e, i);
    CHECK(e == Approx(el.e).margin(1e-11));
    CHECK(i == Approx(el.i_rad).margin(1e-11));
    const Vector3d h = r.cross(v);
    // the node line n = z x h lies at the RAAN
    CHECK(std::atan2(h.x(), -h.y()) == Approx(std::remainder(el.raan_rad, 2 * M_PI)).margin(1e-9));
    const HillFrame H = hill_frame(r, v);
    CHECK((H.HN * H.HN.transpose() - Matrix3d::Identity()).norm() < 1e-14);
    CHECK(H.HN.determinant() == Approx(1.0));
  }
}

TEST_CASE("dcm_BN_from_mrp is a rotation of angle 4 atan|sigma| about sigma", "[tractor]") {
  const Vector3d s(0.1, -0.2, 0.3);
  const double angle = 4 * std::atan(s.norm());
  const Matrix3d BN = touchless::dcm_BN_from_mrp(s);
  const Matrix3d expected = Eigen::AngleAxisd(-angle, s.normalized()).toRotationMatrix();  // frame rotation
  CHECK((BN - expected).norm() < 1e-14);
}

TEST_CASE("the reference law reproduces its unit test's published thrust", "[tractor]") {
  // The reference simulator's etSphericalControl unit test (bsk 2.12.1,
  // src/fswAlgorithms/formationFlying/etSphericalControl/_UnitTest/test_etSphericalControl.py).
  TugInput in;
  in.mu_m3_s2 = 3.986004418e14;
  Elements el{42164e3, 0.0, 10 * kDeg, 20 * kDeg, 30 * kDeg, 40 * kDeg};
  elements_to_rv(in.mu_m3_s2, el, in.r_S_N, in.v_S_N);
  const Vector3d rho(2, -20, -3);
  in.r_T_N = in.r_S_N + rho;
  in.v_T_N = in.v_S_N;
  const double R_T = 2, R_D = 3, V_T = 25000, V_D = -25000, kc = 8.9875517923e9, L = rho.norm();
  const double q_T = L * (L * R_T * V_T - R_T * R_D * V_D) / (kc * (L * L - R_T * R_D));
  const double q_D = L * (L * R_D * V_D - R_T * R_D * V_T) / (kc * (L * L - R_T * R_D));
  in.F_es_S_N = kc * q_T * q_D / (L * L) * (-rho / L);
  // the same charges from the engine's 2 x 2 MSM
  double qs, qt;
  two_sphere_force(kc, R_T, R_D, V_T, V_D, rho, qs, qt);
  CHECK(qs == Approx(q_T).epsilon(1e-13));
  CHECK(qt == Approx(q_D).epsilon(1e-13));
  const Eigen::Quaterniond beta(0.972960339471760, 0.107600839071972, -0.0289291519077161, 0.202319898714648);
  in.sigma_BN = beta.vec() / (1 + beta.w());
  const TugOutput out = et_spherical_reference(in, TugGains{});
  const Vector3d T_N(-7.14223893615245e-3, 2.67752848271998e-3, 8.83681113161883e-4);
  const Vector3d T_B(-5.41988234898216e-3, 5.42736415350300e-3, 3.60862543207430e-4);
  CHECK((out.thrust_N - T_N).cwiseAbs().maxCoeff() < 3e-12);
  CHECK((out.thrust_B - T_B).cwiseAbs().maxCoeff() < 3e-12);
}

TEST_CASE("the engine law's closed loop is the linear error dynamics it aims at", "[tractor]") {
  // With the law's thrust applied, the Hill-frame relative acceleration is -K e - P e'.
  TugInput in;
  Elements el{30000e3, 0.3, 0.4, 1.0, 2.0, 2.5};
  elements_to_rv(in.mu_m3_s2, el, in.r_S_N, in.v_S_N);
  const HillFrame H = hill_frame(in.r_S_N, in.v_S_N);
  const Vector3d rho_H(3, -25, 2), rhop_H(0.01, -0.02, 0.005);
  const Vector3d rho = H.HN.transpose() * rho_H;
  in.r_T_N = in.r_S_N + rho;
  in.v_T_N = in.v_S_N + H.omega_HN_N.cross(rho) + H.HN.transpose() * rhop_H;
  in.F_es_S_N = Vector3d(1e-3, 2e-3, -5e-4);
  TugGains g;
  g.K = Vector3d(4e-7, 6e-7, 3e-7).asDiagonal();
  const TugOutput out = tug_thrust(in, g);
  // Propagate both craft over a short time with the thrust held and compare rho'' by differences.
  const double mu = in.mu_m3_s2;
  auto grav = [mu](const Vector3d& r) { return Vector3d(-mu * r / std::pow(r.norm(), 3)); };
  const Vector3d a_S = grav(in.r_S_N) + (in.F_es_S_N + out.thrust_N) / in.m_S_kg;
  const Vector3d a_T = grav(in.r_T_N) - in.F_es_S_N / in.m_T_kg;
  const Vector3d rho_dd = a_T - a_S;
  // Hill-frame second derivative: rho'' = rho_dd - 2 w x rho' - wdot x rho - w x (w x rho)
  const Vector3d w = H.omega_HN_N;
  const Vector3d wdot = -2 * in.r_S_N.dot(in.v_S_N) / in.r_S_N.squaredNorm() * w;
  const Vector3d rhop_N = H.HN.transpose() * rhop_H;
  const Vector3d rho_pp_H =
      H.HN * (rho_dd - 2 * w.cross(rhop_N) - wdot.cross(rho) - w.cross(w.cross(rho)));
  const Matrix3d RH = spherical_frame_SH(0, 0);
  const Vector3d e = RH * (rho_H - Vector3d(0, -30, 0));
  const Vector3d expected = RH.transpose() * (-g.K * e - g.P * (RH * rhop_H));
  CHECK((rho_pp_H - expected).norm() < 1e-6 * expected.norm());
}

TEST_CASE("validate names the field", "[tractor]") {
  auto field_of = [](TugSettings s) -> std::string {
    try {
      validate(s);
    } catch (const InvalidInput& e) {
      return e.field();
    }
    return "";
  };
  TugSettings s;
  CHECK(field_of(s).empty());
  s.phi_T_V = 1e3;
  CHECK(field_of(s) == "phi_T_V");
  s = TugSettings{};
  s.L_r_m = 10;  // inside 5 + 4 + 1.28
  CHECK(field_of(s) == "L_r_m");
  s = TugSettings{};
  s.K_diag[2] = 0;
  CHECK(field_of(s) == "K_diag[2]");
  s = TugSettings{};
  s.a0_m = 6e6;
  CHECK(field_of(s) == "a0_m");
}

TEST_CASE("a run keeps its samples and reports a contact", "[tractor]") {
  TugSettings s;
  s.force_limit_N = 1e-4;  // too weak to hold the pair apart: they fall together
  s.hours = 24 * 3;
  const TugResult r = run_tug(s);
  CHECK(r.status == "contact");
  CHECK(r.samples.rows() > 2);
  CHECK(r.min_separation_m == Approx(9.0).epsilon(1e-6));
}

TEST_CASE("the wall budget stops a run that grinds at the reference law's pole", "[tractor][fuzz]") {
  // fuzz_tractor (corpus: wall-budget-at-the-pole): the target straight above the servicer is
  // phi = 90 deg, where the reference law is singular and CVODE shrinks its steps without end.
  // The budget used to fail one call in 256 and CVODE retried on the others.
  TugSettings s = reference_scenario();
  s.rho0_H_m = Vector3d(0, 0, 38.6);
  s.hours = 24 * 0.05;
  s.max_wall_s = 0.1;
  const TugResult r = run_tug(s);
  CHECK(r.status == "failed");
  CHECK(r.message.find("wall-time budget") != std::string::npos);
  CHECK(r.samples.allFinite());
  CHECK(r.wall_s < 5.0);  // a bound on the budget's overshoot, not a timing target
  s.law = TugLaw::Engine;  // the engine law is regular there
  CHECK(run_tug(s).status == "completed");
}
