// SPDX-License-Identifier: BSD-3-Clause
// A removal (include/touchless/mission.hpp, docs/tractor.md §3.3): the detumble engine's exit,
// the hand-over of its state to the tug engine against independent relations (the frames'
// transport theorem, the target's momentum, the circular orbit), the phases' bookkeeping,
// the walk around the target, and the checks that name the field.
#include <catch2/catch.hpp>
#include <cmath>

#include "touchless/attitude.hpp"
#include "touchless/mission.hpp"
#include "touchless/scenario.hpp"
#include "touchless/simulator.hpp"

using namespace touchless;
using namespace touchless::tractor;

namespace {
//! The detumble of a removal: fig8 with the held guidance, short and coarse.
Scenario detumble_scenario(double T_ratio, double hours) {
  Scenario d = preset("fig8");
  d.guidance = "hold";
  d.hold_slew_h = 3.0;
  d.stop_T_ratio = T_ratio;
  d.hours = hours;
  d.output_dt_s = 600;
  return d;
}

TugSettings removal_settings() {
  TugSettings s;
  s.target_model = TugTarget::BoxAndPanel;
  s.target_mass_kg = 3000;
  s.servicer_radius_m = 2;
  s.isp_s = 3000;
  s.output_dt_s = 3600;
  return s;
}

std::vector<TugPhase> transfer_and_tug(double tug_days) {
  std::vector<TugPhase> ph(2);
  ph[0].name = "transfer", ph[0].kind = PhaseKind::Transfer, ph[0].L_r_m = 15, ph[0].phi_S_V = 0, ph[0].phi_T_V = 0;
  ph[0].max_hours = 24 * 1, ph[0].arc_step_deg = 20;
  ph[1].name = "tug", ph[1].kind = PhaseKind::Tug, ph[1].L_r_m = 15, ph[1].phi_S_V = 25e3, ph[1].phi_T_V = -25e3;
  ph[1].max_hours = 24 * tug_days, ph[1].requires_detumbled = true;
  return ph;
}
}  // namespace

TEST_CASE("stop_T_ratio ends the run at the first sample at or below it, the samples unchanged", "[mission]") {
  Scenario d = detumble_scenario(0.0, 30);
  d.guidance = "orbit";  // the paper's: its T history is what the exit must not change
  const Result full = simulate(d);
  const double ratio = 0.5 * (1 + full.T_J[full.size() - 1] / full.T_J[0]);  // reached inside the run
  d.stop_T_ratio = ratio;
  const Result cut = simulate(d);
  REQUIRE(cut.completed);
  CHECK(cut.stats.exit == "T-ratio");
  CHECK(full.stats.exit == "time");
  const Eigen::Index n = cut.size();
  REQUIRE(n < full.size());
  CHECK(cut.T_J[n - 1] <= ratio * cut.T_J[0]);
  CHECK(cut.T_J[n - 2] > ratio * cut.T_J[0]);
  for (Eigen::Index i = 0; i < n; ++i) CHECK(cut.T_J[i] == full.T_J[i]);  // bit-identical up to the exit
  d.stop_T_ratio = 1.0;
  CHECK_THROWS_WITH(validate(d), Catch::Contains("stop_T_ratio"));
}

TEST_CASE("the hand-over keeps the pair's relative state, the target's momentum and its circular orbit", "[mission]") {
  const Scenario d = detumble_scenario(0.0, 5);
  const Result r = simulate(d);
  const TugSettings s = removal_settings();
  const Handover h = handover_state(r, s);
  const Eigen::Index i = r.size() - 1;
  const double n = d.mean_motion_rad_s, t = r.t_s[i];
  CHECK(h.t_s == t);
  // The target on the circular orbit of mean motion n: n^2 a^3 = mu, v = n a, phase n t.
  const double a = h.r_T_N.norm();
  CHECK(n * n * a * a * a == Approx(s.mu_m3_s2).epsilon(1e-13));
  CHECK(h.v_T_N.norm() == Approx(n * a).epsilon(1e-13));
  CHECK(std::atan2(h.r_T_N.y(), h.r_T_N.x()) == Approx(std::remainder(n * t, 2 * M_PI)).margin(1e-12));
  CHECK(std::abs(h.r_T_N.dot(h.v_T_N)) < 1e-9 * a * n * a);
  // Back to the rotating frame: r_H = -[HN] rho, v_H = -[HN] rho_dot - omega_HN x r_H.
  const Eigen::Vector3d x_hat = h.r_T_N / a, z_hat(0, 0, 1), y_hat = z_hat.cross(x_hat);
  Eigen::Matrix3d HN;
  HN.row(0) = x_hat.transpose(), HN.row(1) = y_hat.transpose(), HN.row(2) = z_hat.transpose();
  const Eigen::Vector3d r_H = -(HN * h.rho_N);
  const Eigen::Vector3d v_H = -(HN * h.rhod_N) - Eigen::Vector3d(0, 0, n).cross(r_H);
  for (int k = 0; k < 3; ++k) {
    CHECK(r_H[k] == Approx(r.r_H_m(i, k)).margin(1e-9));
    CHECK(v_H[k] == Approx(r.v_H_m_s(i, k)).margin(1e-12));
  }
  // The target's inertial angular momentum [NB] I omega from the handed-over attitude and rate.
  const Eigen::Matrix3d I = box_and_panel().inertia_cm_B;
  const Eigen::Vector3d H_N = dcm_BN(Quat(h.quat_BN)).transpose() * (I * h.omega_BN_B);
  for (int k = 0; k < 3; ++k) CHECK(H_N[k] == Approx(r.H_N(i, k)).epsilon(1e-12).margin(1e-12));
  // The rocket equation for the mass the detumble used.
  CHECK(h.m_S_kg == Approx(s.servicer_mass_kg * std::exp(-r.dV_m_s[i] / (s.isp_s * kG0_m_s2))).epsilon(1e-15));
  CHECK(h.T0_J == r.T_J[0]);
  CHECK_FALSE(h.detumbled);
}

TEST_CASE("a removal: the detumble phase is the detumble engine's run, the tug continues from its end", "[mission]") {
  const Scenario d = detumble_scenario(0.9, 48);
  const TugSettings s = removal_settings();
  const RemovalResult r = run_removal(d, s, transfer_and_tug(0.5));
  const Result plain = simulate(d);
  REQUIRE(r.detumble.size() == plain.size());
  for (Eigen::Index i = 0; i < plain.size(); ++i) CHECK(r.detumble.T_J[i] == plain.T_J[i]);
  REQUIRE(r.mission.phases.size() == 3);
  const auto& p0 = r.mission.phases[0];
  CHECK(p0.kind == "detumble");
  CHECK(p0.exit == "detumbled");
  CHECK(p0.T_ratio_end <= 0.9);
  CHECK(p0.switches == plain.stats.switches);
  CHECK(r.mission.phases[1].exit == "time");
  CHECK(r.mission.phases[2].exit == "time");
  CHECK(r.mission.phases[1].t_start_s == p0.t_end_s);
  CHECK(r.mission.status == "completed");
  // The tug engine's first sample is the hand-over: the same separation, energy and Delta-V.
  const auto row0 = r.mission.samples.row(0);
  const Eigen::Index last = plain.size() - 1;
  CHECK(row0[tug_column("t_s")] == plain.t_s[last]);
  CHECK(row0[tug_column("separation_m")] == Approx(plain.r_H_m.row(last).norm()).epsilon(1e-12));
  CHECK(row0[tug_column("T_rot_J")] == Approx(plain.T_J[last]).epsilon(1e-12));
  CHECK(row0[tug_column("dv_S_m_s")] == plain.dV_m_s[last]);
  CHECK(row0[tug_column("phase")] == 1.0);
  CHECK(r.mission.samples(r.mission.samples.rows() - 1, tug_column("phase")) == 2.0);
  // Delta-V and propellant add up over the phases.
  double dv = 0, prop = 0;
  for (const auto& p : r.mission.phases) dv += p.dv_S_m_s, prop += p.propellant_kg;
  CHECK(dv == Approx(r.mission.dv_S_m_s).epsilon(1e-9));
  CHECK(prop == Approx(r.mission.propellant_kg).epsilon(1e-9));
  // The walk keeps the servicer near the 15 m sphere: never closer than the keep-out.
  CHECK(r.mission.phases[1].separation_min_m > 12.5);
  CHECK(r.mission.min_separation_m > 12.5);
}

TEST_CASE("a tug that requires the detumble does not start when the detumble ran out of time", "[mission]") {
  const Scenario d = detumble_scenario(1e-6, 2);
  const RemovalResult r = run_removal(d, removal_settings(), transfer_and_tug(1));
  CHECK(r.mission.phases[0].exit == "time");
  CHECK(r.mission.phases[2].exit == "not-started");
  CHECK(r.mission.status == "detumble-not-reached");
}

TEST_CASE("the walk goes around the target where the straight path goes through it", "[mission]") {
  TugSettings s;  // two spheres, 5 m and 4 m: contact at 9 m
  s.rho0_H_m = Eigen::Vector3d(0, 15, 0);  // the target ahead: the set-point (15, 0, 0) is behind
  s.output_dt_s = 300;
  TugPhase p;
  p.kind = PhaseKind::Transfer, p.L_r_m = 15, p.phi_S_V = 0, p.phi_T_V = 0, p.max_hours = 24 * 2;
  const TugResult straight = run_mission(s, {p});
  CHECK(straight.status == "contact");
  p.arc_step_deg = 20;
  const TugResult walk = run_mission(s, {p});
  CHECK(walk.status == "completed");
  CHECK(walk.min_separation_m > 14.0);
  const auto end = walk.samples.row(walk.samples.rows() - 1);
  CHECK(end[tug_column("L_m")] == Approx(15).margin(0.05));
  CHECK(std::abs(end[tug_column("theta_deg")]) < 0.5);
  CHECK(std::abs(end[tug_column("phi_deg")]) < 0.5);
}

TEST_CASE("a removal's inputs are checked before anything runs, naming the field", "[mission]") {
  const Scenario d = detumble_scenario(0.01, 48);
  TugSettings s = removal_settings();
  s.servicer_radius_m = 3;
  CHECK_THROWS_WITH(run_removal(d, s, transfer_and_tug(1)), Catch::Contains("phases[0].scenario.servicer_radius_m"));
  s = removal_settings();
  s.target_model = TugTarget::Sphere;
  s.target_mass_kg = 2000;
  CHECK_THROWS_WITH(run_removal(d, s, transfer_and_tug(1)), Catch::Contains("target_model"));
  s = removal_settings();
  s.i0_deg = 10;
  CHECK_THROWS_WITH(run_removal(d, s, transfer_and_tug(1)), Catch::Contains("i0_deg"));
  Scenario dt = d;  // the target's orbit block: the tug continues with the engine's GM
  dt.target_orbit = true;
  s = removal_settings();
  s.mu_m3_s2 = kMuBasilisk_m3_s2;
  CHECK_THROWS_WITH(run_removal(dt, s, transfer_and_tug(1)), Catch::Contains("mu_m3_s2"));
  Scenario e = d;
  e.stop_T_ratio = 0;
  CHECK_THROWS_WITH(run_removal(e, removal_settings(), transfer_and_tug(1)), Catch::Contains("stop_T_ratio"));
  auto ph = transfer_and_tug(1);
  ph[0].arc_step_deg = 0.5;
  CHECK_THROWS_WITH(run_removal(d, removal_settings(), ph), Catch::Contains("phases[1].arc_step_deg"));
  // Without a detumble phase a tug cannot require one.
  CHECK_THROWS_WITH(run_mission(removal_settings(), transfer_and_tug(1)), Catch::Contains("phases[1].requires_detumbled"));
}

TEST_CASE("a detumble that fails keeps its samples and ends the removal with its cause", "[mission]") {
  Scenario d = detumble_scenario(0.01, 48);
  d.max_steps = 200;  // the step budget runs out within the first hours
  const RemovalResult r = run_removal(d, removal_settings(), transfer_and_tug(1));
  REQUIRE(r.mission.phases.size() == 3);
  CHECK(r.mission.phases[0].exit == "failed");
  CHECK(r.mission.status == "failed");
  CHECK_THAT(r.mission.message, Catch::Contains("step budget"));
  CHECK(r.mission.phases[1].exit == "not-started");
  CHECK(r.mission.phases[2].exit == "not-started");
  CHECK(r.detumble.size() > 1);  // the partial history up to the failure
  CHECK_FALSE(r.detumble.completed);
  CHECK(r.mission.phases[0].t_end_s == r.detumble.t_s[r.detumble.size() - 1]);
  CHECK(r.mission.samples.rows() == 0);
}
