// SPDX-License-Identifier: BSD-3-Clause
// Scenario: explicit sphere models (truth_model / control_model) and the target selection
// (issue 9), their validation and their dispatch onto fixed and dynamic sphere counts.
#include <catch2/catch.hpp>

#include "touchless/simulator.hpp"

using namespace touchless;

namespace {

SphereModel model_of(const SphereSet<Eigen::Dynamic>& s, const std::string& name) {
  SphereModel m;
  m.name = name;
  m.radius_m = s.radius();
  m.position_O_m = s.r_B();
  m.provenance = "test";
  return m;
}

Scenario short_fig8(double hours = 1.0) {
  Scenario s = preset("fig8");
  s.orbit = OrbitKind::Custom;  // skip the optimizer: the orbit does not matter here
  s.X_r_m << 0, 0, 0, 17.5, 0, 0;
  s.hours = hours;
  return s;
}

}  // namespace

TEST_CASE("truth_model = Table 3's 3-sphere model is bit-identical to truth_spheres = 3", "[scenario][model]") {
  Scenario a = short_fig8();
  Scenario b = a;
  b.truth_model = model_of(msm_model_from_bus(3), "table3-3");
  b.control_model = model_of(msm_model_from_bus(2), "table3-2");
  a.control_spheres = 2;
  const Result ra = simulate(a), rb = simulate(b);
  REQUIRE(ra.size() == rb.size());
  CHECK(ra.omega_BN_B == rb.omega_BN_B);
  CHECK(ra.r_H_m == rb.r_H_m);
  CHECK(ra.phi_S_V == rb.phi_S_V);
  CHECK(ra.stats.steps == rb.stats.steps);
}

TEST_CASE("Explicit models of other sizes run on the dynamic path", "[scenario][model]") {
  Scenario s = short_fig8(0.5);
  // A 5-sphere model: Table 3's 3 spheres plus two small ones on the panel (a made-up model).
  SphereSet<Eigen::Dynamic> t3 = msm_model_from_bus(3);
  Eigen::VectorXd R(5);
  R << t3.radius(), 0.5, 0.5;
  Eigen::Matrix3Xd P(3, 5);
  P << t3.r_B(), Eigen::Vector3d(1.0, 1.4, 6.0), Eigen::Vector3d(-1.0, 1.4, 6.0);
  SphereModel m5;
  m5.name = "five";
  m5.radius_m = R;
  m5.position_O_m = P;
  s.truth_model = m5;
  s.control_model = m5;  // a dynamic-size control model too
  CHECK(truth_sphere_count(s) == 5);
  CHECK(control_sphere_count(s) == 5);
  const Result r = simulate(s);
  CHECK(r.completed);
  CHECK(r.stats.switches > 0);
  // The two extra spheres change the run (the model really is the 5-sphere one).
  Scenario s3 = short_fig8(0.5);
  const Result r3 = simulate(s3);
  CHECK(r.omega_BN_B != r3.omega_BN_B);
}

TEST_CASE("Bad sphere models are InvalidInput naming the field", "[scenario][model]") {
  Scenario s = short_fig8();
  SphereModel m = model_of(msm_model_from_bus(3), "bad");
  auto expect = [&](const SphereModel& bad, const std::string& what) {
    Scenario t = s;
    t.truth_model = bad;
    CHECK_THROWS_WITH(validate(t), Catch::Contains(what));
    t.truth_model.reset();
    t.control_model = bad;
    std::string w = what;
    w.replace(0, 5, "control");
    CHECK_THROWS_WITH(validate(t), Catch::Contains(w));
  };
  SphereModel a = m;
  a.radius_m[2] = -1.0;
  expect(a, "truth_model.radius_m[2]");
  a = m;
  a.position_O_m(1, 1) = std::nan("");
  expect(a, "truth_model.position_O_m[1][1]");
  a = m;
  a.position_O_m.conservativeResize(3, 2);
  expect(a, "truth_model.position_O_m.rows");
  a = m;
  a.radius_m.resize(0);
  a.position_O_m.resize(3, 0);
  expect(a, "truth_model.radius_m.size");
  a = m;
  a.position_O_m.col(2) = a.position_O_m.col(0);
  expect(a, "truth_model.position_O_m[2]");
  a = m;
  a.position_O_m.col(1) = a.position_O_m.col(0) + Eigen::Vector3d(0, 0, 1e-3);  // nearly coincident, big spheres
  expect(a, "truth_model.target.elastance");
}

TEST_CASE("The cylinder target: mass model, default MSM models and its preset", "[scenario][cylinder]") {
  Scenario s = preset("cylinder");
  CHECK(s.target == TargetKind::Cylinder);
  CHECK(!s.target_mass_kg);  // the mass model's own mass
  CHECK(target_mass_properties(s).mass_kg == Approx(kCylinderMassKg).epsilon(1e-14));
  CHECK(s.omega0_BN_B_rad_s == preset("fig8").omega0_BN_B_rad_s);
  CHECK(s.orbit == OrbitKind::Optimized);
  const MassProperties mp = target_mass_properties(s);
  CHECK(mp.inertia_cm_B == cylinder_shell().inertia_cm_B);
  CHECK(initial_momentum_N(s) == momentum_N(mp.inertia_cm_B, Quat(1, 0, 0, 0), s.omega0_BN_B_rad_s));
  CHECK(truth_spheres_from_O(s).r_B() == cylinder_msm_model_from_center(3).r_B());
  s.control_spheres = 1;
  CHECK(control_spheres_from_O(s).radius() == cylinder_msm_model_from_center(1).radius());
  s.truth_spheres = 30;
  CHECK_THROWS_WITH(validate(s), Catch::Contains("truth_spheres"));
  s.truth_spheres = 3;
  s.offset_mass = OffsetMass::XEdge;
  CHECK_THROWS_WITH(validate(s), Catch::Contains("offset_mass"));

  Scenario run = preset("cylinder");
  run.hours = 2;
  // Exactly axisymmetric models, for the axial-momentum check below (the fitted defaults
  // carry millimetre off-axis offsets from the faceted mesh).
  for (auto* m : {&run.truth_model, &run.control_model}) {
    const SphereSet<Eigen::Dynamic> eq = cylinder_equal_sphere_model_from_center(3);
    *m = SphereModel{"cylinder-equal", eq.radius(), eq.r_B(), "test"};
  }
  const Result r = simulate(run);  // optimized orbit for the cylinder's momentum
  REQUIRE(r.completed);
  CHECK(r.stats.switches > 0);
  CHECK(r.T_J[0] == Approx(kinetic_energy(mp.inertia_cm_B, run.omega0_BN_B_rad_s)));
  // Spheres on the axis exert no torque about it: the axial momentum component in B is
  // I_zz w_z; with an axisymmetric body dw_z/dt = L_z / I_zz = 0, so w_z stays constant.
  const Eigen::Index e = r.size() - 1;
  CHECK(r.omega_BN_B(e, 2) == Approx(r.omega_BN_B(0, 2)).epsilon(1e-6));
  CHECK(r.T_J[e] < r.T_J[0]);  // it detumbles (the transverse part)
}
