// SPDX-License-Identifier: BSD-3-Clause
// Charging in the event loop (Scenario::charging, docs/charging.md "In the engine"): off is
// the engine as before, a strong loop reproduces the ideal potentials, a weak beam in sunlight
// cannot hold the target (the quasi-static study's numbers, docs/charging.md §9).
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>

#include "touchless/charging.hpp"
#include "touchless/detumble_model.hpp"
#include "touchless/mass.hpp"
#include "touchless/msm.hpp"
#include "touchless/simulator.hpp"

using namespace touchless;

namespace {
Scenario fig8_lf_1h() {
  Scenario s = preset("fig8-lf");  // 17.5 m along-track, the study's capacitance geometry
  s.hours = 1.0;
  return s;
}
Scenario sunlit(Scenario s, double I_beam_max_A) {
  s.charging = true;
  s.charging_plasma = "quiet";
  s.charging_sunlit_area_S_m2 = 3.141592653589793 * 4.0;  // pi R_S^2, as the study
  s.charging_sunlit_area_T_m2 = 24.0;
  s.charging_I_beam_max_A = I_beam_max_A;
  return s;
}
//! Mean over the samples after t = 0 (the craft start uncharged).
double mean(const Eigen::VectorXd& v) { return v.tail(v.size() - 1).mean(); }
}  // namespace

TEST_CASE("Charging off: the run is the engine's as before, bit for bit", "[charging_loop]") {
  const Scenario s = fig8_lf_1h();
  const Result a = simulate(s);
  // fig8-lf over 1 h from the engine before the charging coupling (commit c232102, Release
  // -O3 build): T(1 h) and a weighted sum of omega_1 over the samples, bit for bit.
  CHECK(a.T_J[a.size() - 1] == 0x1.a7a5e84b6b6fap+3);
  double h = 0;
  for (Eigen::Index i = 0; i < a.size(); ++i) h += a.omega_BN_B(i, 0) * double(i + 1);
  CHECK(h == -0x1.53bbadec3c9ddp+1);
  CHECK(a.stats.switches == 40);
  Scenario b = s;  // the charging parameters alone change nothing while charging is off
  b.charging_I_beam_max_A = 1e-9, b.charging_sunlit_area_T_m2 = 50, b.charging_plasma = "severe";
  const Result r = simulate(b);
  CHECK(r.T_J == a.T_J);
  CHECK(r.omega_BN_B == a.omega_BN_B);
  CHECK(r.phi_S_achieved_V == r.phi_S_V);
  CHECK((r.phi_T_achieved_V.array() == s.phi_T_V).all());
  CHECK(r.charging_transition_s.size() == 0);
  CHECK(r.stats.charging_beam_energy_J == 0);
}

TEST_CASE("Charging on with a strong loop: the ideal run within 1e-3", "[charging_loop]") {
  const Scenario s = fig8_lf_1h();
  const Result ideal = simulate(s);
  Scenario c = s;
  c.charging = true;  // eclipse, quiet plasma
  c.charging_I_beam_max_A = 1.0, c.charging_I_emitter_max_A = 1.0;
  const Result r = simulate(c);
  REQUIRE(r.completed);
  const double T0 = ideal.T_J[0], Ti = ideal.T_J[ideal.size() - 1], Tc = r.T_J[r.size() - 1];
  std::printf("strong loop: T(1 h) ideal %.12g charging %.12g rel %.3g; dT rel %.3g; switches %ld/%ld; "
              "transition max %.3g s; beam %.4g J emitter %.4g J; wall %.3g/%.3g s\n",
              Ti, Tc, (Tc - Ti) / Ti, (Tc - Ti) / (Ti - T0), r.stats.switches, ideal.stats.switches,
              r.stats.charging_transition_max_s, r.stats.charging_beam_energy_J, r.stats.charging_emitter_energy_J,
              r.stats.wall_s, ideal.stats.wall_s);
  CHECK(std::abs(Tc - Ti) < 1e-3 * Ti);
  CHECK(std::abs(Tc - Ti) < 2e-2 * std::abs(Ti - T0));  // the detumble itself, not only T
  CHECK(r.stats.charging_unsettled == 0);
  CHECK(r.charging_transition_s.size() == r.stats.switches + 1);
  CHECK(r.stats.charging_transition_max_s < 0.05);
  CHECK(r.stats.charging_beam_energy_J > 0);
  // Achieved potentials at the samples after t = 0 (uncharged craft): the commands, to 1 % of the swing.
  const Eigen::Index n = r.size() - 1;
  CHECK(r.phi_S_achieved_V[0] == 0.0);
  CHECK((r.phi_T_achieved_V.tail(n).array() - s.phi_T_V).abs().maxCoeff() < 400.0);
  CHECK((r.phi_S_achieved_V.tail(n) - r.phi_S_V.tail(n)).cwiseAbs().maxCoeff() < 400.0);
}

TEST_CASE("A weak beam in sunlight cannot hold the target; the detumble collapses", "[charging_loop]") {
  const Scenario s = fig8_lf_1h();
  const Result ideal = simulate(s);
  const double dTi = ideal.T_J[0] - ideal.T_J[ideal.size() - 1];
  // Study (docs/charging.md §9, quiet, sunlit): phi_T held +1 V at 250 uA, -980 V at 500 uA,
  // -19 285 V at 600 uA, -20 000 V at >= 750 uA.
  struct Case {
    double I_A, phi_T_study_V, tol_V;
  };
  for (const Case& k : {Case{250e-6, 1.0, 1.0}, Case{500e-6, -980.0, 20.0}, Case{600e-6, -19285.0, 50.0},
                        Case{1e-3, -20000.0, 1.0}}) {
    const Result r = simulate(sunlit(s, k.I_A));
    REQUIRE(r.completed);
    const double dT = r.T_J[0] - r.T_J[r.size() - 1];
    std::printf("sunlit %4.0f uA: mean phi_T %.6g V (study %.6g), phi_S in [%.6g, %.6g] V, dT/dT_ideal %.4g, "
                "unsettled %ld of %ld, beam %.4g J, emitter %.4g J\n",
                k.I_A * 1e6, mean(r.phi_T_achieved_V), k.phi_T_study_V, r.phi_S_achieved_V.minCoeff(),
                r.phi_S_achieved_V.maxCoeff(), dT / dTi, r.stats.charging_unsettled,
                long(r.charging_transition_s.size()), r.stats.charging_beam_energy_J,
                r.stats.charging_emitter_energy_J);
    CHECK(std::abs(mean(r.phi_T_achieved_V) - k.phi_T_study_V) < k.tol_V);
    if (k.I_A < 550e-6) {  // the target is not held: no transition settles, the detumble is < 10 %
      CHECK(r.stats.charging_unsettled == long(r.charging_transition_s.size()));
      CHECK(std::abs(dT) < 0.1 * dTi);
    }
    if (k.I_A < 400e-6) CHECK(std::abs(dT) < 1e-3 * dTi);
    if (k.I_A >= 1e-3) {
      CHECK(r.stats.charging_unsettled == 0);
      CHECK(std::abs(dT - dTi) < 2e-2 * dTi);
    }
  }
}

TEST_CASE("Charging fields are validated by name", "[charging_loop][errors]") {
  Scenario s = fig8_lf_1h();
  s.charging_plasma = "stormy";
  CHECK_THROWS_WITH(simulate(s), Catch::Matchers::Contains("charging_plasma"));
  s = fig8_lf_1h();
  s.charging_alpha = 1.5;
  CHECK_THROWS_WITH(simulate(s), Catch::Matchers::Contains("charging_alpha"));
  s = fig8_lf_1h();
  s.charging_tau_s = 0;
  CHECK_THROWS_WITH(simulate(s), Catch::Matchers::Contains("charging_tau_s"));
  s = fig8_lf_1h();
  s.charging_sunlit_area_T_m2 = 200;
  CHECK_THROWS_WITH(simulate(s), Catch::Matchers::Contains("charging_sunlit_area_T_m2"));
  s = fig8_lf_1h();
  s.charging_I_beam_max_A = -1;
  CHECK_THROWS_AS(simulate(s), InvalidInput);
}

TEST_CASE("Reused transitions: the same run within 1e-9, fewer propagations", "[charging_loop]") {
  // fig8-lf over 2 h in sunlight with the 1 mA beam: 81 transitions, of which the ones that
  // repeat an earlier start, command and capacitance (within charging_reuse_rtol) are reused.
  Scenario s = sunlit(fig8_lf_1h(), 1e-3);
  s.hours = 2.0;
  s.charging_reuse_rtol = 0.0;
  const Result fresh = simulate(s);
  s.charging_reuse_rtol = 1e-4;
  const Result reused = simulate(s);
  REQUIRE(fresh.completed);
  REQUIRE(reused.completed);
  const double Tf = fresh.T_J[fresh.size() - 1], Tr = reused.T_J[reused.size() - 1];
  std::printf("reuse: T(2 h) fresh %.12g reused %.12g rel %.3g; %ld of %ld transitions reused; steps %ld -> %ld\n",
              Tf, Tr, std::abs(Tr - Tf) / Tf, reused.stats.charging_reused, reused.stats.switches + 1,
              fresh.stats.charging_steps, reused.stats.charging_steps);
  CHECK(fresh.stats.charging_reused == 0);
  CHECK(reused.stats.charging_reused > 0);
  CHECK(reused.stats.charging_steps < fresh.stats.charging_steps);
  CHECK(std::abs(Tr - Tf) <= 1e-9 * Tf);
  CHECK(reused.charging_transition_s.size() == fresh.charging_transition_s.size());
  CHECK(reused.stats.charging_beam_energy_J == Approx(fresh.stats.charging_beam_energy_J).epsilon(1e-3));
}

TEST_CASE("Sunlight from the attitude: projected areas, the Earth's shadow, and a run", "[charging_loop]") {
  using namespace charging;
  // Projected areas against closed forms: the box-and-panel's face sums, the cylinder's side and cap.
  const Eigen::Vector3d A = box_and_panel_face_areas_m2();
  CHECK(A.x() == Approx(9.0 + 0.2 * 8.5));  // bus 3 x 3 + panel 0.2 x 8.5, seen along x
  CHECK(A.y() == Approx(9.0 + 3.0 * 8.5));
  CHECK(A.z() == Approx(9.0 + 3.0 * 0.2));
  CHECK(projected_area_m2(A, Eigen::Vector3d(0, 1, 0)) == Approx(34.5));
  const Eigen::Vector3d d = Eigen::Vector3d(1, -2, 2) / 3.0;
  CHECK(projected_area_m2(A, d) == Approx((A.x() + 2 * A.y() + 2 * A.z()) / 3.0));
  CHECK(cylinder_projected_area_m2(3.0, 9.0, Eigen::Vector3d(0, 0, 1)) == Approx(3.141592653589793 * 2.25));
  CHECK(cylinder_projected_area_m2(3.0, 9.0, Eigen::Vector3d(1, 0, 0)) == Approx(27.0));
  // The Earth's shadow at GEO: behind the Earth on the Sun line, not beside it, not in front.
  const double R = 4.2164e7;
  const Eigen::Vector3d sun(1, 0, 0);
  CHECK(in_earth_shadow(Eigen::Vector3d(-R, 0, 0), sun));
  CHECK(!in_earth_shadow(Eigen::Vector3d(R, 0, 0), sun));
  CHECK(in_earth_shadow(Eigen::Vector3d(-R, 0.99 * kEarthRadius_m, 0), sun));
  CHECK(!in_earth_shadow(Eigen::Vector3d(-R, 1.01 * kEarthRadius_m, 0), sun));
  // Its signed function (the tractor's shadow root): zero on the cylinder, continuous across it.
  CHECK(earth_shadow_function_m(Eigen::Vector3d(-R, kEarthRadius_m, 0), sun) == Approx(0.0).margin(1e-6));
  CHECK(earth_shadow_function_m(Eigen::Vector3d(-R, 0, 0), sun) == Approx(-kEarthRadius_m));
  CHECK(earth_shadow_function_m(Eigen::Vector3d(-R, 0.5 * kEarthRadius_m, 0), sun) == Approx(-0.5 * kEarthRadius_m));
  CHECK(earth_shadow_function_m(Eigen::Vector3d(-1e3, 2 * kEarthRadius_m, 0), sun) == Approx(kEarthRadius_m));

  // A run: with the Sun set, the areas follow the attitude. At the equinox (Sun in the orbit
  // plane) the target enters the shadow once a day; along the orbit plane's normal never.
  Scenario s = sunlit(fig8_lf_1h(), 1e-3);
  s.charging_sunlit_area_S_m2 = 0, s.charging_sunlit_area_T_m2 = 0;
  s.charging_sun_N = Eigen::Vector3d(0, 0, 1);  // the orbit normal: always lit, no shadow
  const Result lit = simulate(s);
  REQUIRE(lit.completed);
  s.charging_sun_N = Eigen::Vector3d(-1, 0, 0);  // at t = 0 the target (Hill x along N x) is behind the Earth
  const Result shadow = simulate(s);
  REQUIRE(shadow.completed);
  Scenario dark = sunlit(fig8_lf_1h(), 1e-3);
  dark.charging_sunlit_area_S_m2 = 0, dark.charging_sunlit_area_T_m2 = 0;  // eclipse by the fixed areas
  const Result eclipse = simulate(dark);
  // In the shadow the first transitions are the fixed-area eclipse run's (the target leaves the
  // shadow within the hour: the shadow spans 2 asin(R_E / r) = 17.4 deg of the orbit, 1.16 h,
  // centred on t = 0, so the first ~0.58 h are dark).
  CHECK(shadow.phi_T_achieved_V[1] == eclipse.phi_T_achieved_V[1]);
  CHECK(shadow.charging_transition_s[0] == eclipse.charging_transition_s[0]);
  CHECK(shadow.stats.charging_beam_energy_J != lit.stats.charging_beam_energy_J);
  // Sunlit: more beam power to hold the target (its photoemission); mean beam power above the eclipse run's.
  std::printf("sunlight from the attitude: beam energy over 1 h lit %.4g J, shadow start %.4g J, eclipse %.4g J\n",
              lit.stats.charging_beam_energy_J, shadow.stats.charging_beam_energy_J,
              eclipse.stats.charging_beam_energy_J);
  CHECK(lit.stats.charging_beam_energy_J > 2 * eclipse.stats.charging_beam_energy_J);
  // Two sources for one quantity are refused.
  Scenario both = s;
  both.charging_sunlit_area_T_m2 = 24.0;
  CHECK_THROWS_WITH(validate(both), Catch::Contains("charging_sunlit_area_T_m2"));
}

namespace {
//! A synthetic switch transition on the engine's node grid: phi_S +20 kV -> -20 kV in ~5 ms,
//! phi_T pulled 800 V off its -20 kV set-point and back.
PotentialSchedule synthetic_transition(double t0_s, double H_s) {
  PotentialSchedule p;
  constexpr int N = PotentialSchedule::kNodes;
  const double ratio = std::pow(1e7, 1.0 / (N - 2));
  p.on = true, p.t0_s = t0_s;
  for (int k = 0; k < N; ++k) {
    p.dt_s[k] = k == 0 ? 0.0 : k == N - 1 ? H_s : H_s * 1e-7 * std::pow(ratio, k - 1);
    const double d = p.dt_s[k];
    p.phi_V[k] = Eigen::Vector2d(20e3 - 40e3 * (1 - std::exp(-d / 2e-3)), -20e3 + 800 * (d / 1e-3) * std::exp(-d / 1e-3));
  }
  return p;
}
}  // namespace

TEST_CASE("Averaged transitions: W has the table's mean and first moment, its pairs rebuild it", "[charging_loop]") {
  const double t0 = 7.0, H = 1.0;
  PotentialSchedule p = synthetic_transition(t0, H);
  p.set_window_moments();
  // Independent moments: Simpson's rule on each segment is exact for phi phi^T (quadratic in
  // time there) and for s phi phi^T (cubic).
  Eigen::Matrix2d m0 = Eigen::Matrix2d::Zero(), m1 = m0;
  for (int k = 1; k < PotentialSchedule::kNodes; ++k) {
    const double a = p.dt_s[k - 1], b = p.dt_s[k], h = b - a;
    for (const auto& [s_, w] : {std::pair<double, double>{a, 1.0}, {0.5 * (a + b), 4.0}, {b, 1.0}}) {
      const Eigen::Vector2d phi = p.at(t0 + s_);
      m0 += (h * w / 6.0) * phi * phi.transpose();
      m1 += (h * w / 6.0) * s_ * phi * phi.transpose();
    }
  }
  // int_0^H W = H (W0 + W1 / 2), int_0^H s W = H^2 (W0 / 2 + W1 / 3).
  const Eigen::Matrix2d i0 = H * (p.W0_V2 + p.W1_V2 / 2.0), i1 = H * H * (p.W0_V2 / 2.0 + p.W1_V2 / 3.0);
  std::printf("averaged window: mean %.6g %.6g %.6g V^2, rel errors %.2g, %.2g\n", m0(0, 0), m0(0, 1), m0(1, 1),
              (i0 - m0).norm() / m0.norm(), (i1 - m1).norm() / m1.norm());
  CHECK((i0 - m0).norm() < 1e-12 * m0.norm());
  CHECK((i1 - m1).norm() < 1e-12 * m1.norm());
  // The ~5 ms sign change shows in the window's mean of phi_S phi_T: 0.4 % below the held value.
  CHECK(m0(0, 1) / H < 0.997 * p.phi_V.back()[0] * p.phi_V.back()[1]);
  for (double s_ : {0.0, 0.003, 0.5, 1.0}) {
    std::array<Eigen::Vector2d, 2> q;
    std::array<double, 2> w;
    const int n = p.window_pairs(t0 + s_, q, w);
    Eigen::Matrix2d W = Eigen::Matrix2d::Zero();
    for (int k = 0; k < n; ++k) W += w[k] * q[k] * q[k].transpose();
    const Eigen::Matrix2d W_ref = p.W0_V2 + p.W1_V2 * (s_ / H);
    CHECK(n >= 1);
    CHECK((W - W_ref).norm() < 1e-12 * W_ref.norm());
  }
  // A held potential: W is phi phi^T at every time, one pair.
  PotentialSchedule c = p;
  c.phi_V.fill(Eigen::Vector2d(-20e3, -20e3));
  c.set_window_moments();
  const Eigen::Matrix2d P = Eigen::Vector2d(-20e3, -20e3) * Eigen::Vector2d(-20e3, -20e3).transpose();
  CHECK((c.W0_V2 - P).norm() < 1e-12 * P.norm());
  CHECK(c.W1_V2.norm() < 1e-12 * P.norm());
  std::array<Eigen::Vector2d, 2> q;
  std::array<double, 2> w;
  CHECK(c.window_pairs(t0 + 0.4, q, w) == 1);
}

TEST_CASE("Averaged transitions: the MSM force and torque are quadratic forms in the potentials", "[charging_loop]") {
  // What the averaged window relies on: sum_k w_k F(p_k) = A : W with A from three
  // evaluations (polarisation identity), for the engine's 3-sphere model.
  const MsmInteraction<3> msm(msm_model<3>(box_and_panel().cm_B_m, 3),
                              SphereSet<1>(VectorN<1>::Constant(2.0), Positions<1>::Zero()));
  PotentialSchedule p = synthetic_transition(0.0, 1.0);
  p.set_window_moments();
  for (const Eigen::Vector3d& r : {Eigen::Vector3d(17.5, 0, 0), Eigen::Vector3d(3, -12, 9)}) {
    const auto f = [&](double a, double b) {
      const auto res = msm.evaluate(r, a, b);
      Eigen::Matrix<double, 6, 1> v;
      v << res.F_S_B, res.L_T_B;
      return v;
    };
    const auto Fss = f(1, 0), Ftt = f(0, 1), Fst = ((f(1, 1) - Fss - Ftt) / 2).eval();
    for (double s_ : {0.001, 0.6}) {
      std::array<Eigen::Vector2d, 2> q;
      std::array<double, 2> w;
      const int n = p.window_pairs(s_, q, w);
      Eigen::Matrix<double, 6, 1> sum = Eigen::Matrix<double, 6, 1>::Zero();
      for (int k = 0; k < n; ++k) sum += w[k] * f(q[k][0], q[k][1]);
      const Eigen::Matrix2d W = p.W0_V2 + p.W1_V2 * s_;
      const Eigen::Matrix<double, 6, 1> ref = W(0, 0) * Fss + 2 * W(0, 1) * Fst + W(1, 1) * Ftt;
      CHECK((sum - ref).norm() < 1e-9 * ref.norm());
    }
  }
}

TEST_CASE("Averaged transitions: the resolved runs' detumble, without resolving the transitions", "[charging_loop]") {
  // fig8-lf over 1 h: sunlight with the 600 uA beam (transitions of ~0.1-1 s, the detumble 4 %
  // short of the ideal one) and with the 1 mA beam (~10 ms transitions).
  const Scenario s = fig8_lf_1h();
  const Result ideal = simulate(s);
  const double dTi = ideal.T_J[0] - ideal.T_J[ideal.size() - 1];
  for (double I_A : {600e-6, 1e-3}) {
    Scenario c = sunlit(s, I_A);
    c.charging_transitions = "resolved";
    const Result res = simulate(c);
    c.charging_transitions = "averaged";
    const Result avg = simulate(c);
    REQUIRE(res.completed);
    REQUIRE(avg.completed);
    const double dTr = res.T_J[0] - res.T_J[res.size() - 1], dTa = avg.T_J[0] - avg.T_J[avg.size() - 1];
    std::printf("averaged %4.0f uA: dT/dT_ideal resolved %.8f averaged %.8f (diff %.2g of dT); steps %ld -> %ld, "
                "switches %ld / %ld, window restarts %ld\n",
                I_A * 1e6, dTr / dTi, dTa / dTi, (dTa - dTr) / dTr, res.stats.steps, avg.stats.steps,
                res.stats.switches, avg.stats.switches, avg.stats.charging_window_restarts);
    CHECK(std::abs(dTa - dTr) < 1e-4 * dTr);
    CHECK(avg.stats.steps < res.stats.steps);
    CHECK(avg.stats.switches == res.stats.switches);
    CHECK(res.stats.charging_window_restarts == 0);
    // The same transitions and energies: only how the dynamics see them differs.
    CHECK(avg.stats.charging_beam_energy_J == Approx(res.stats.charging_beam_energy_J).epsilon(1e-6));
  }
  Scenario bad = sunlit(s, 1e-3);
  bad.charging_transitions = "smoothed";
  CHECK_THROWS_WITH(simulate(bad), Catch::Matchers::Contains("charging_transitions"));
}
