// SPDX-License-Identifier: BSD-3-Clause
// The N-body MSM (include/touchless/msm_nbody.hpp, docs/basilisk.md §1): against the two-body
// MsmInteraction, Basilisk's published unit-test truth values, conservation laws, frame
// covariance and its input errors.
#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "test_util.hpp"
#include "touchless/attitude.hpp"
#include "touchless/mass.hpp"
#include "touchless/msm_nbody.hpp"

using namespace touchless;
using touchless::test::random_target;

namespace {

using Set = SphereSet<Eigen::Dynamic>;

Set spheres(std::initializer_list<double> radii, std::initializer_list<Eigen::Vector3d> centres) {
  Eigen::VectorXd R(Eigen::Index(radii.size()));
  Eigen::Matrix3Xd p(3, Eigen::Index(centres.size()));
  Eigen::Index i = 0;
  for (double r : radii) R[i++] = r;
  i = 0;
  for (const auto& c : centres) p.col(i++) = c;
  return Set(R, p);
}

MsmCraft craft(const Set& s, const Eigen::Vector3d& r_BN_N, const Eigen::Matrix3d& dcm_BN, double phi_V) {
  MsmCraft k;
  k.spheres = s;
  k.r_BN_N = r_BN_N;
  k.dcm_BN = dcm_BN;
  k.phi_V = phi_V;
  return k;
}

double rel(const Eigen::VectorXd& a, const Eigen::VectorXd& b) { return (a - b).norm() / b.norm(); }

//! A random rotation [BN] (normalised random quaternion).
Eigen::Matrix3d random_dcm(std::mt19937& rng) {
  std::normal_distribution<double> g(0, 1);
  return dcm_BN(normalized(Quat(g(rng), g(rng), g(rng), g(rng))));
}

//! x agrees with a value published to 6 significant digits: within half a unit of the 6th.
bool six_digits(double x, double truth) {
  const double unit = std::pow(10.0, std::floor(std::log10(std::abs(truth))) - 5);
  return std::abs(x - truth) <= 0.5 * unit * (1 + 1e-9);
}

//! The three craft of Basilisk's msmForceTorque unit test (AVSLab/basilisk,
//! src/simulation/dynamics/msmForceTorque/_UnitTest/test_msmForceTorque.py).
std::vector<MsmCraft> basilisk_three_craft() {
  const Eigen::Vector3d p0(1, 2, 3), p1(4, 5, 6), p2(14, 5, 6);
  const Set two = spheres({1.0, 2.0}, {p0, p1}), three = spheres({1.0, 2.0, 1.5}, {p0, p1, p2});
  return {craft(two, {10, 2, 3}, dcm_BN_from_mrp({0.1, 0.2, 0.3}), 30e3),
          craft(three, {-10, -2, 3}, dcm_BN_from_mrp({-0.1, 0.2, 0.3}), -10e3),
          craft(two, {1, 1, 0}, dcm_BN_from_mrp({0.1, 0.2, -0.3}), 20e3)};
}

}  // namespace

TEST_CASE("MRP to [BN] equals the quaternion [BN] of the same rotation", "[nbody][attitude]") {
  std::mt19937 rng(7);
  std::normal_distribution<double> g(0, 1);
  std::uniform_real_distribution<double> angle(-3.0, 3.0);
  for (int t = 0; t < 20; ++t) {
    const Eigen::Vector3d e = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
    const double theta = angle(rng);
    const Quat beta(std::cos(theta / 2), e.x() * std::sin(theta / 2), e.y() * std::sin(theta / 2),
                    e.z() * std::sin(theta / 2));
    const Eigen::Vector3d sigma = e * std::tan(theta / 4);  // sigma = e tan(theta / 4)
    CHECK((dcm_BN_from_mrp(sigma) - dcm_BN(beta)).cwiseAbs().maxCoeff() < 1e-14);
    // the shadow set -sigma / |sigma|^2 is the same attitude
    CHECK((dcm_BN_from_mrp(-sigma / sigma.squaredNorm()) - dcm_BN(beta)).cwiseAbs().maxCoeff() < 1e-12);
  }
  CHECK_THROWS_AS(validate_mrp(Eigen::Vector3d(0, NAN, 0)), InvalidInput);
  CHECK_THROWS_AS(validate_mrp(Eigen::Vector3d(1e160, 0, 0)), InvalidInput);
  CHECK_NOTHROW(validate_mrp(Eigen::Vector3d(1e50, 0, 0)));
}

TEST_CASE("Two craft agree with the two-body MsmInteraction to 1e-12", "[nbody][msm]") {
  std::mt19937 rng(11);
  for (int n : {1, 3, 8}) {
    const Set target = n == 3 ? msm_model<Eigen::Dynamic>(box_and_panel().cm_B_m, 3) : random_target(rng, n);
    for (int t = 0; t < 5; ++t) {
      const Eigen::Vector3d r_ST_B = 1.5 * test::random_servicer_position(rng);  // clear of the set
      const double phi_S = 25e3, phi_T = -12e3;
      // One servicer sphere (the engine's form)...
      const Set servicer1 = spheres({2.0}, {Eigen::Vector3d::Zero()});
      const auto ref = MsmInteraction<Eigen::Dynamic, 1>(target, SphereSet<1>(servicer1.radius(), servicer1.r_B()))
                           .evaluate(r_ST_B, phi_S, phi_T);
      // ...as two craft: the target at the origin of N = B, the servicer at r_ST_B.
      const auto I = Eigen::Matrix3d::Identity();
      const MsmNBodyResult nb = msm_nbody({craft(target, Eigen::Vector3d::Zero(), I, phi_T),
                                           craft(servicer1, r_ST_B, I, phi_S)});
      CHECK(rel(nb.F_N.col(0), ref.F_T_B) < 1e-12);
      CHECK(rel(nb.L_B.col(0), ref.L_T_B) < 1e-12);  // about the target CM = its body origin
      CHECK(rel(nb.F_N.col(1), ref.F_S_B) < 1e-12);
      CHECK(rel(nb.q[0], ref.q_T) < 1e-12);
      CHECK(rel(nb.q[1], ref.q_S) < 1e-12);

      // A servicer of several spheres (MsmInteraction<Dynamic, Dynamic>, the MsmSystem).
      const Set servicer3 = spheres({0.8, 0.6, 0.7}, {{0.9, 0, 0}, {-0.5, 0.8, 0}, {-0.4, -0.7, 0.3}});
      const auto ref3 = MsmInteraction<Eigen::Dynamic, Eigen::Dynamic>(target, servicer3).evaluate(r_ST_B, phi_S, phi_T);
      const MsmNBodyResult nb3 = msm_nbody({craft(target, Eigen::Vector3d::Zero(), I, phi_T),
                                            craft(servicer3, r_ST_B, I, phi_S)});
      CHECK(rel(nb3.F_N.col(0), ref3.F_T_B) < 1e-12);
      CHECK(rel(nb3.L_B.col(0), ref3.L_T_B) < 1e-12);
      CHECK(rel(nb3.q[0], ref3.q_T) < 1e-12);
      CHECK(rel(nb3.q[1], ref3.q_S) < 1e-12);
    }
  }
}

TEST_CASE("Torque about the CM with positions from another origin: torque_point_B", "[nbody][msm]") {
  // Table 3 positions from the bus centre O, torque about the CM: equals MsmInteraction's
  // torque with positions from the CM.
  const Eigen::Vector3d cm = box_and_panel().cm_B_m;
  const Set from_O = msm_model_from_bus(3), from_cm = msm_model<Eigen::Dynamic>(cm, 3);
  const Eigen::Vector3d r_ST_B(3, 14, -6);  // servicer from the CM
  const auto ref = MsmInteraction<Eigen::Dynamic, 1>(from_cm, SphereSet<1>(VectorN<1>::Constant(2.0), Positions<1>::Zero()))
                       .evaluate(r_ST_B, 20e3, -20e3);
  const auto I = Eigen::Matrix3d::Identity();
  MsmCraft target = craft(from_O, -cm, I, -20e3);  // body origin O at -cm so that the CM is at 0
  target.torque_point_B = cm;
  const auto nb = msm_nbody({target, craft(spheres({2.0}, {Eigen::Vector3d::Zero()}), r_ST_B, I, 20e3)});
  CHECK(rel(nb.F_N.col(0), ref.F_T_B) < 1e-12);
  CHECK(rel(nb.L_B.col(0), ref.L_T_B) < 1e-12);
  // About the origin O instead: L_O = L_cm + cm x F.
  target.torque_point_B.setZero();
  const auto nb_O = msm_nbody({target, craft(spheres({2.0}, {Eigen::Vector3d::Zero()}), r_ST_B, I, 20e3)});
  CHECK(rel(nb_O.L_B.col(0), ref.L_T_B + cm.cross(ref.F_T_B)) < 1e-12);
}

TEST_CASE("Basilisk msmForceTorque unit test: its published truth values", "[nbody][msm][basilisk]") {
  // Truth values of AVSLab/basilisk src/simulation/dynamics/msmForceTorque/_UnitTest/
  // test_msmForceTorque.py (6 significant digits; that test checks them to 1e-4 relative).
  // Basilisk's force is inertial, its torque in the body frame about the body origin, and
  // its k_c is 8.99e9 (touchless's default).
  const double F_truth[3][3] = {{6.48179e-05, 0.00147205, 0.000924806},
                                {0.00107182, -0.000240543, 0.000110224},
                                {-0.00113664, -0.00123151, -0.00103503}};
  const double L_truth[3][3] = {{-0.00268192, 0.00295288, -0.000603687},
                                {0.00688387, -0.00209438, -0.00647544},
                                {0.00581629, 0.007876, -0.00986612}};
  const std::vector<std::vector<double>> q_truth = {
      {1.99932e-6, 5.73861e-6}, {-1.06715e-6, -2.51072e-6, -1.94044e-6}, {1.30148e-6, 3.23131e-6}};
  const MsmNBodyResult r = msm_nbody(basilisk_three_craft(), 8.99e9);
  for (int c = 0; c < 3; ++c) {
    for (int a = 0; a < 3; ++a) {
      INFO("craft " << c << " axis " << a << ": F " << r.F_N(a, c) << ", L " << r.L_B(a, c));
      CHECK(six_digits(r.F_N(a, c), F_truth[c][a]));
      CHECK(six_digits(r.L_B(a, c), L_truth[c][a]));
    }
    REQUIRE(r.q[c].size() == Eigen::Index(q_truth[c].size()));
    for (Eigen::Index s = 0; s < r.q[c].size(); ++s) {
      INFO("craft " << c << " sphere " << s << ": q " << r.q[c][s]);
      CHECK(six_digits(r.q[c][s], q_truth[c][s]));
    }
  }
}

TEST_CASE("N craft: k_c E q = phi, Newton's third law, zero total angular momentum rate", "[nbody][msm]") {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> phi(-30e3, 30e3);
  for (int trial = 0; trial < 10; ++trial) {
    std::vector<MsmCraft> cs;
    const int m = 2 + trial % 4;
    for (int c = 0; c < m; ++c) {
      // craft spaced 25 m apart along a line, then shuffled off it (no overlap: sets span < 11 m)
      const Eigen::Vector3d r(25.0 * c, 3.0 * std::sin(c + trial), -2.0 * c);
      MsmCraft k = craft(random_target(rng, 1 + (c + trial) % 5), r, random_dcm(rng), phi(rng));
      k.torque_point_B = Eigen::Vector3d(0.3 * c, -0.1, 0.2);
      cs.push_back(k);
    }
    const double k_c = 8.99e9;
    const MsmNBodyResult r = msm_nbody(cs, k_c);
    const Eigen::MatrixXd E = msm_nbody_elastance(cs);
    Eigen::VectorXd q(E.rows()), phi_all(E.rows());
    Eigen::Index i = 0;
    for (int c = 0; c < m; ++c)
      for (Eigen::Index s = 0; s < r.q[c].size(); ++s, ++i) {
        q[i] = r.q[c][s];
        phi_all[i] = cs[c].phi_V;
      }
    CHECK((k_c * E * q - phi_all).cwiseAbs().maxCoeff() < 1e-9 * phi_all.cwiseAbs().maxCoeff());
    // Internal Coulomb forces: the sum of forces and of moments about N's origin vanish.
    Eigen::Vector3d F = Eigen::Vector3d::Zero(), H_dot = F;
    double scale_F = 0, scale_L = 0;
    for (int c = 0; c < m; ++c) {
      const Eigen::Vector3d p_N = cs[c].r_BN_N + cs[c].dcm_BN.transpose() * cs[c].torque_point_B;
      F += r.F_N.col(c);
      H_dot += p_N.cross(r.F_N.col(c)) + cs[c].dcm_BN.transpose() * r.L_B.col(c);
      scale_F = std::max(scale_F, r.F_N.col(c).norm());
      scale_L = std::max(scale_L, (p_N.norm() + 10) * r.F_N.col(c).norm());
    }
    CHECK(F.norm() < 1e-12 * scale_F);
    CHECK(H_dot.norm() < 1e-12 * scale_L);
  }
}

TEST_CASE("N craft: a change of inertial frame rotates the forces and leaves charges and torques", "[nbody][msm]") {
  std::mt19937 rng(3);
  const std::vector<MsmCraft> cs = basilisk_three_craft();
  const MsmNBodyResult r = msm_nbody(cs);
  for (int t = 0; t < 5; ++t) {
    const Eigen::Matrix3d R_MN = random_dcm(rng);  // N components -> M components
    std::vector<MsmCraft> rot = cs;
    for (auto& k : rot) {
      k.r_BN_N = R_MN * k.r_BN_N;
      k.dcm_BN = k.dcm_BN * R_MN.transpose();  // [BM] = [BN][NM]
    }
    const MsmNBodyResult s = msm_nbody(rot);
    for (int c = 0; c < 3; ++c) {
      CHECK(rel(s.F_N.col(c), R_MN * r.F_N.col(c)) < 1e-12);
      CHECK(rel(s.L_B.col(c), r.L_B.col(c)) < 1e-12);
      CHECK(rel(s.q[c], r.q[c]) < 1e-12);
    }
  }
}

TEST_CASE("One craft: no force, the isolated charges; one sphere: q = R phi / k_c", "[nbody][msm]") {
  const Set s = spheres({1.5}, {{1, 2, 3}});
  const auto r = msm_nbody({craft(s, {4, 5, 6}, dcm_BN_from_mrp({0.2, -0.1, 0.4}), 12e3)}, 9e9);
  CHECK(r.F_N.col(0).norm() == 0.0);
  CHECK(r.L_B.col(0).norm() == 0.0);
  CHECK(r.q[0][0] == Approx(1.5 * 12e3 / 9e9).epsilon(1e-14));
  // Two far-apart single spheres: Coulomb's law with the solved charges, repulsive.
  const auto I = Eigen::Matrix3d::Identity();
  const auto two = msm_nbody({craft(spheres({0.1}, {{0, 0, 0}}), {0, 0, 0}, I, 1e4),
                              craft(spheres({0.1}, {{0, 0, 0}}), {100, 0, 0}, I, 2e4)});
  CHECK(two.F_N(0, 0) == Approx(-kCoulomb * two.q[0][0] * two.q[1][0] / 1e4).epsilon(1e-13));
  CHECK(two.F_N(0, 0) < 0);
}

TEST_CASE("N craft input errors name the field", "[nbody][errors]") {
  using Catch::Matchers::Contains;
  const auto I = Eigen::Matrix3d::Identity();
  const Set a = spheres({1.0, 0.5}, {{0, 0, 0}, {2, 0, 0}});
  auto field_of = [](auto&& f) -> std::string {
    try {
      f();
    } catch (const InvalidInput& e) {
      return e.field();
    }
    return "no error";
  };
  CHECK(field_of([&] { msm_nbody({}); }) == "craft.size");
  CHECK(field_of([&] { msm_nbody({craft(a, {0, 0, 0}, I, 1), MsmCraft{}}); }) == "craft[1].spheres.size");
  // spheres of two craft that touch: sphere 1 of craft 0 at x = 2 (R 0.5), craft 1's sphere R 1 at x = 3.5
  CHECK(field_of([&] { msm_nbody({craft(a, {0, 0, 0}, I, 1), craft(spheres({1.0}, {{0, 0, 0}}), {3.5, 0, 0}, I, 1)}); }) ==
        "craft[1].r_BN_N");
  try {
    msm_nbody({craft(a, {0, 0, 0}, I, 1), craft(spheres({1.0}, {{0, 0, 0}}), {3.4, 0, 0}, I, 1)});
    FAIL("overlap accepted");
  } catch (const InvalidInput& e) {
    CHECK_THAT(std::string(e.what()), Contains("sphere 0 of craft 1 touches or overlaps sphere 1 of craft 0"));
  }
  Eigen::Matrix3d not_rotation = I;
  not_rotation(0, 0) = 1.1;
  CHECK(field_of([&] { msm_nbody({craft(a, {0, 0, 0}, not_rotation, 1)}); }) == "craft[0].dcm_BN");
  CHECK(field_of([&] { msm_nbody({craft(a, {0, 0, 0}, -I, 1)}); }) == "craft[0].dcm_BN");  // a reflection
  CHECK(field_of([&] { msm_nbody({craft(a, {0, NAN, 0}, I, 1)}); }) == "craft[0].r_BN_N[1]");
  CHECK(field_of([&] { msm_nbody({craft(a, {0, 0, 0}, I, 2e9)}); }) == "craft[0].phi_V");
  CHECK(field_of([&] { msm_nbody({craft(a, {0, 0, 0}, I, NAN)}); }) == "craft[0].phi_V");
  MsmCraft bad_point = craft(a, {0, 0, 0}, I, 1);
  bad_point.torque_point_B.x() = INFINITY;
  CHECK(field_of([&] { msm_nbody({bad_point}); }) == "craft[0].torque_point_B[0]");
  CHECK(field_of([&] { msm_nbody({craft(a, {0, 0, 0}, I, 1)}, 0.0); }) == "k_c");
  CHECK(field_of([&] { msm_nbody({craft(a, {0, 0, 0}, I, 1)}, kCoulomb, 1.0); }) == "rcond_min");
  const Set coincident = spheres({1.0, 0.5}, {{1, 1, 1}, {1, 1, 1}});
  CHECK(field_of([&] { msm_nbody({craft(coincident, {0, 0, 0}, I, 1)}); }) == "craft[0].spheres.positions");
  const Set nearly = spheres({1.0, 1.0}, {{0, 0, 0}, {1e-9, 0, 0}});
  CHECK(field_of([&] { msm_nbody({craft(a, {9, 0, 0}, I, 1), craft(nearly, {0, 0, 0}, I, 1)}); }) ==
        "craft[1].spheres.elastance.rcond");
}
