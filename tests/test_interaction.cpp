// SPDX-License-Identifier: BSD-3-Clause
// The interaction seam (interaction.hpp): a second electrostatics model, two point charges,
// plugged into DetumbleModel and the unchanged simulator, checked against Coulomb's law,
// the rigid-body equations and conservation laws written out here independently.
#include <catch2/catch.hpp>
#include <cmath>

#include "touchless/simulator_impl.hpp"
#include "test_interactions.hpp"

using namespace touchless;
using touchless::test::PointChargeInteraction;

namespace {

struct TruthOnly {  // force and torque but no phi decomposition: truth yes, control no
  struct Result {
    Eigen::Vector3d F_S_B, L_T_B;
  };
  void resize(Result&) const {}
  void evaluate(const Eigen::Vector3d&, double, double, Result&) const {}
};
struct NoTorque {  // misses L_T_B
  struct Result {
    Eigen::Vector3d F_S_B;
  };
  void resize(Result&) const {}
  void evaluate(const Eigen::Vector3d&, double, double, Result&) const {}
};

Scenario fixed_inertial() {
  Scenario s;
  s.relative_motion = RelativeMotion::FixedInertial;
  s.fixed_offset_N_m = Eigen::Vector3d(3.0, 16.0, -5.0);
  s.phi_T_V = -1e5;
  s.phi_max_V = 1e5;
  s.hours = 6;
  s.rtol = 1e-10;
  s.atol_omega_rad_s = 1e-14;
  s.atol_quat = 1e-12;
  s.erk_handover_steps = 0;
  return s;
}

}  // namespace

TEST_CASE("The interaction concept accepts the MSM and test models and rejects incomplete ones", "[interaction]") {
  STATIC_REQUIRE(is_control_interaction_v<MsmInteraction<3>>);
  STATIC_REQUIRE(is_control_interaction_v<MsmInteraction<Eigen::Dynamic>>);
  STATIC_REQUIRE(is_control_interaction_v<PointChargeInteraction>);
  STATIC_REQUIRE(is_interaction_v<TruthOnly>);
  STATIC_REQUIRE_FALSE(is_control_interaction_v<TruthOnly>);
  STATIC_REQUIRE_FALSE(is_interaction_v<NoTorque>);
  STATIC_REQUIRE_FALSE(is_interaction_v<int>);
  STATIC_REQUIRE(std::is_same_v<DetumbleModel<TruthOnly, MsmInteraction<1>>::TruthInteraction, TruthOnly>);
}

TEST_CASE("Point charges: the RHS equals Euler's equations with Coulomb's torque and the CW translation",
          "[interaction]") {
  Scenario s;
  s.feedforward = false;
  s.orbit_control = false;
  s.phi_T_V = -3e4;
  s.phi_max_V = 2.5e4;
  s.X_r_m << 0, 0, 0, 17.5, 0, 0;
  const MassProperties mp = box_and_panel();
  const Eigen::Vector3d c_B(0.4, -1.0, 2.5);  // target charge, from the CM [m]
  const PointChargeInteraction truth{c_B, 3.0, s.servicer_radius_m, s.k_c};
  const PointChargeInteraction control{Eigen::Vector3d::Zero(), 3.0, s.servicer_radius_m, s.k_c};
  DetumbleModel<PointChargeInteraction, PointChargeInteraction> model(s, mp, truth, control, s.X_r_m);
  model.sign = -1.0;

  State y = State::Zero();
  const Quat q = Quat(0.8, 0.3, -0.4, 0.33).normalized();
  y.segment<4>(Idx::quat) = q;
  const Eigen::Vector3d w(0.01, -0.02, 0.015);
  y.segment<3>(Idx::omega) = w;
  const Eigen::Vector3d r_H(2.0, 17.0, -1.5), v_H(1e-3, -2e-3, 5e-4);
  y.segment<3>(Idx::r) = r_H;
  y.segment<3>(Idx::v) = v_H;
  const double t = 5000.0;
  State f;
  model.rhs(t, y, f);

  // Independent: [BH] = [BN][NH], Hill rotating at n about z; servicer at r_B from the CM.
  const double n = s.mean_motion_rad_s, ct = std::cos(n * t), st = std::sin(n * t);
  Eigen::Matrix3d NH;
  NH << ct, -st, 0, st, ct, 0, 0, 0, 1;
  const Eigen::Matrix3d BH = dcm_BN(q) * NH;
  const Eigen::Vector3d r_B = BH * r_H;
  const double phi_S = -s.phi_max_V;  // held sign -1, unsaturated
  const double q_S = phi_S * s.servicer_radius_m / s.k_c, q_T = s.phi_T_V * 3.0 / s.k_c;
  const Eigen::Vector3d d = c_B - r_B;  // servicer -> target charge
  const Eigen::Vector3d F_T = s.k_c * q_S * q_T * d / std::pow(d.norm(), 3);
  const Eigen::Vector3d L = c_B.cross(F_T);
  const Eigen::Matrix3d& I = mp.inertia_cm_B;
  const Eigen::Vector3d wdot = I.inverse() * (L - w.cross(I * w));
  CHECK((f.segment<3>(Idx::omega) - wdot).norm() < 1e-12 * wdot.norm());
  CHECK(L.norm() > 1e-4);  // the check above is not a torque-free one

  const Eigen::Vector3d a_es = -(BH.transpose() * F_T) * (1 / s.servicer_mass_kg + 1 / mp.mass_kg);
  const Eigen::Vector3d a_cw(3 * n * n * r_H.x() + 2 * n * v_H.y(), -2 * n * v_H.x(), -n * n * r_H.z());
  CHECK((f.segment<3>(Idx::r) - v_H).norm() == 0.0);
  CHECK((f.segment<3>(Idx::v) - (a_cw + a_es)).norm() < 1e-12 * (a_cw + a_es).norm());
  CHECK(a_es.norm() > 1e-2 * a_cw.norm());  // the electrostatic part is not negligible here
}

TEST_CASE("Point charges through the simulator: T + U is conserved with a fixed potential pair",
          "[interaction]") {
  // Control model with its charge at the CM: L_ST = 0, the switching function vanishes and
  // the held sign never changes, so phi_S, phi_T are constant and the field is conservative:
  // T + U = const with U = k_c q_S q_T / |r_B - c_B| (charges of isolated spheres).
  const Scenario s = fixed_inertial();
  validate(s);
  const MassProperties mp = box_and_panel();
  const Eigen::Vector3d c_B(0.0, 1.0, 4.0);
  const double R_T = 3.0;
  const PointChargeInteraction truth{c_B, R_T, s.servicer_radius_m, s.k_c};
  const PointChargeInteraction control{Eigen::Vector3d::Zero(), R_T, s.servicer_radius_m, s.k_c};
  const Result r = simulate_model(s, mp, truth, control, s.X_r_m);
  REQUIRE(r.completed);
  CHECK(r.stats.switches == 0);
  const double sign = r.phi_S_V[0] > 0 ? 1.0 : -1.0;
  const double q_S = sign * s.phi_max_V * s.servicer_radius_m / s.k_c, q_T = s.phi_T_V * R_T / s.k_c;
  double dT_max = 0, drift_max = 0;
  double E0 = 0;
  for (Eigen::Index k = 0; k < r.size(); ++k) {
    const Quat q = r.quat_BN.row(k).transpose();
    const Eigen::Vector3d r_B = dcm_BN(q.normalized()) * s.fixed_offset_N_m;
    const double U = s.k_c * q_S * q_T / (r_B - c_B).norm();
    const double E = r.T_J[k] + U;
    if (k == 0) E0 = E;
    dT_max = std::max(dT_max, std::abs(r.T_J[k] - r.T_J[0]));
    drift_max = std::max(drift_max, std::abs(E - E0));
    CHECK(r.phi_S_V[k] == r.phi_S_V[0]);
  }
  INFO("max |T - T0| = " << dT_max << " J, max |E - E0| = " << drift_max << " J");
  CHECK(dT_max > 1e-3);                 // energy really is exchanged
  CHECK(drift_max < 1e-5 * dT_max);     // and conserved
}

TEST_CASE("A torque-free truth with MSM control: T and H_N are conserved through the switches", "[interaction]") {
  // The truth charge at the CM exerts no torque, whatever the controller (MSM, which switches)
  // commands: Euler's torque-free motion conserves T and the inertial H_N.
  Scenario s = fixed_inertial();
  s.phi_T_V = -2e4;
  s.phi_max_V = 2e4;
  s.hours = 4;
  s.erk_handover_steps = 5;
  const MassProperties mp = box_and_panel();
  const PointChargeInteraction truth{Eigen::Vector3d::Zero(), 3.0, s.servicer_radius_m, s.k_c};
  const Result r = simulate_model(s, mp, truth, msm_interaction(s, msm_model<3>(mp.cm_B_m)), s.X_r_m);
  REQUIRE(r.completed);
  CHECK(r.stats.switches > 10);
  const Eigen::Index e = r.size() - 1;
  CHECK(std::abs(r.T_J[e] / r.T_J[0] - 1) < 1e-6);
  CHECK((r.H_N.row(e) - r.H_N.row(0)).norm() < 1e-6 * r.H_N.row(0).norm());
}
