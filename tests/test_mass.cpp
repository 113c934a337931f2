// SPDX-License-Identifier: BSD-3-Clause
// Mass properties of the box-and-panel target against paper eqs (5), (6) and Table 2.
#include <catch2/catch.hpp>
#include <Eigen/Eigenvalues>
#include <thread>

#include "touchless/mass.hpp"

using namespace touchless;

TEST_CASE("Box-and-panel, offset mass in the bus: eq (5) and CM of Table 2", "[mass]") {
  const MassProperties mp = box_and_panel(OffsetMass::Bus);
  Eigen::Matrix3d I5;
  I5 << 21632.3, 0, 0, 0, 21183.5, -3407.57, 0, -3407.57, 4948.87;
  CHECK(mp.mass_kg == Approx(3000.0));
  CHECK((mp.cm_B_m - Eigen::Vector3d(0, 0.238, 0.9775)).cwiseAbs().maxCoeff() < 1e-3);
  CHECK((mp.inertia_cm_B - I5).cwiseAbs().maxCoeff() < 0.1);
  CHECK_NOTHROW(validate_inertia(mp.inertia_cm_B));
}

TEST_CASE("Box-and-panel, offset mass at the +x edge: eq (6) and the alternative CM", "[mass]") {
  const MassProperties mp = box_and_panel(OffsetMass::XEdge);
  Eigen::Matrix3d I6;
  I6 << 20132.3, 357.0, 1466.25, 357.0, 21183.5, -3407.57, 1466.25, -3407.57, 4948.87;
  CHECK(mp.mass_kg == Approx(3000.0));
  CHECK((mp.cm_B_m - Eigen::Vector3d(0.5, 0.238, 0.9775)).cwiseAbs().maxCoeff() < 1e-3);
  CHECK((mp.inertia_cm_B - I6).cwiseAbs().maxCoeff() < 0.1);
  CHECK_NOTHROW(validate_inertia(mp.inertia_cm_B));
}

TEST_CASE("Composition: parallel-axis theorem against a split box", "[mass]") {
  // One 2 x 1 x 1 box equals two 1 x 1 x 1 halves side by side.
  const MassProperties whole = compose({{2.0, {0.5, 0, 0}, {2, 1, 1}}});
  const MassProperties halves = compose({{1.0, {0, 0, 0}, {1, 1, 1}}, {1.0, {1, 0, 0}, {1, 1, 1}}});
  CHECK((whole.cm_B_m - halves.cm_B_m).norm() < 1e-15);
  CHECK((whole.inertia_cm_B - halves.inertia_cm_B).norm() < 1e-12);
  // Inertia positive definite, triangle inequality holds.
  const Eigen::Vector3d J = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(box_and_panel().inertia_cm_B).eigenvalues();
  CHECK(J.minCoeff() > 0);
  CHECK(J[0] + J[1] >= J[2]);
}

TEST_CASE("Table 3 MSM models relative to the CM", "[mass]") {
  const Eigen::Vector3d c = box_and_panel().cm_B_m;
  const SphereSet<3> s3 = msm_model<3>(c);
  CHECK(s3.radius()[0] == 2.039490);
  CHECK((s3.r_B().col(2) - (Eigen::Vector3d(0, 1.554560, 8.971854) - c)).norm() < 1e-15);
  CHECK(msm_model<2>(c).size() == 2);
  CHECK(msm_model<1>(c).r_B().col(0).isApprox(Eigen::Vector3d(0, 0.626, 2.914) - c));
  CHECK(msm_model<Eigen::Dynamic>(c, 3).size() == 3);
  CHECK_THROWS_AS(msm_model<2>(c, 3), InvalidInput);
  CHECK_THROWS_AS(msm_model_from_bus(4), InvalidInput);
}

TEST_CASE("Generated high-sphere-count models: size, symmetry, capacitance", "[mass]") {
  const double C3 = self_capacitance(msm_model_from_bus(3));
  for (int n : {10, 30, 100}) {
    const SphereSet<Eigen::Dynamic> g = generated_msm_model_from_bus(n);
    CHECK(g.size() == n);
    // Mirror symmetry in x, like the body: every sphere has its mirror image.
    for (Eigen::Index i = 0; i < n; ++i) {
      Eigen::Vector3d m = g.r_B().col(i);
      m.x() = -m.x();
      double best = 1e9;
      for (Eigen::Index j = 0; j < n; ++j) best = std::min(best, (g.r_B().col(j) - m).norm());
      CHECK(best < 1e-12);
    }
    const double C = self_capacitance(g);
    INFO("n = " << n << ": capacitance " << C << " F vs 3-sphere " << C3 << " F");
    CHECK(std::abs(C / C3 - 1) < 0.25);
  }
  CHECK_THROWS_AS(generated_msm_model_from_bus(5), InvalidInput);
}

// --- The cylindrical rocket body (issue 9) ---

TEST_CASE("Cylinder shell inertia equals a numerical surface integration", "[mass][cylinder]") {
  // Independent: sum many small surface elements of one areal density (midpoint rule in
  // angle and length on the tube, in angle and radius on the two discs).
  const double m = 2000.0, D = 3.0, L = 9.0, R = D / 2;
  const double sigma = m / (2 * M_PI * R * L + 2 * M_PI * R * R);
  const int na = 720, nz = 900, nr = 600;
  double M = 0;
  Eigen::Vector3d first = Eigen::Vector3d::Zero();
  Eigen::Matrix3d J = Eigen::Matrix3d::Zero();
  auto add = [&](const Eigen::Vector3d& p, double dm) {
    M += dm;
    first += dm * p;
    J += dm * (p.squaredNorm() * Eigen::Matrix3d::Identity() - p * p.transpose());
  };
  for (int i = 0; i < na; ++i) {
    const double th = (i + 0.5) * 2 * M_PI / na;
    for (int k = 0; k < nz; ++k)
      add({R * std::cos(th), R * std::sin(th), -L / 2 + (k + 0.5) * L / nz}, sigma * R * (2 * M_PI / na) * (L / nz));
    for (int k = 0; k < nr; ++k) {
      const double r = (k + 0.5) * R / nr, dA = r * (R / nr) * (2 * M_PI / na);
      add({r * std::cos(th), r * std::sin(th), L / 2}, sigma * dA);
      add({r * std::cos(th), r * std::sin(th), -L / 2}, sigma * dA);
    }
  }
  const MassProperties mp = cylinder_shell(m, D, L);
  CHECK(mp.mass_kg == m);
  CHECK(M == Approx(m).epsilon(1e-5));
  CHECK(mp.cm_B_m.norm() == 0.0);
  CHECK((first / M).norm() < 1e-9);
  CHECK((mp.inertia_cm_B - J).norm() < 1e-4 * J.norm());
  CHECK(mp.inertia_cm_B(0, 0) == Approx(mp.inertia_cm_B(1, 1)));
  CHECK(mp.inertia_cm_B(2, 2) < mp.inertia_cm_B(0, 0));  // slender: smallest moment about the axis
  CHECK_NOTHROW(validate_inertia(mp.inertia_cm_B));
  CHECK_THROWS_WITH(cylinder_shell(m, -1.0, L), Catch::Contains("cylinder.diameter_m"));
}

TEST_CASE("Cylinder capacitance estimate: the disc limit and the equal-sphere MSM model matches it",
          "[mass][cylinder]") {
  const double k_c = kCoulomb, eps0 = 1 / (4 * M_PI * k_c);
  // L -> 0: the thin disc, C = 8 eps0 a exactly.
  CHECK(cylinder_capacitance_estimate(3.0, 1e-12, k_c) == Approx(8 * eps0 * 1.5).epsilon(1e-6));
  const double C = cylinder_capacitance_estimate(3.0, 9.0, k_c);
  // Bounded by the inscribed (R = 1.5 m) and circumscribed (R = sqrt(1.5^2 + 4.5^2) m) spheres.
  CHECK(C > 4 * M_PI * eps0 * 1.5);
  CHECK(C < 4 * M_PI * eps0 * std::hypot(1.5, 4.5));
  for (int n = 1; n <= 3; ++n) {
    const SphereSet<Eigen::Dynamic> s = cylinder_equal_sphere_model_from_center(n, k_c);
    REQUIRE(s.size() == n);
    CHECK(self_capacitance(s, k_c) == Approx(C).epsilon(1e-10));
    CHECK(s.r_B().row(0).norm() == 0.0);
    CHECK(s.r_B().row(1).norm() == 0.0);
    CHECK(s.radius().maxCoeff() == s.radius().minCoeff());
  }
  const SphereSet<Eigen::Dynamic> s3 = cylinder_equal_sphere_model_from_center(3, k_c);
  CHECK(s3.r_B()(2, 0) == Approx(-3.0));
  CHECK(s3.r_B()(2, 1) == Approx(0.0).margin(1e-15));
  CHECK(s3.r_B()(2, 2) == Approx(3.0));
  CHECK(cylinder_equal_sphere_model_from_center(1, k_c).radius()[0] == Approx(k_c * C));  // equal-capacitance sphere
  CHECK_THROWS_WITH(cylinder_equal_sphere_model_from_center(4, k_c), Catch::Contains("n_spheres"));
}

TEST_CASE("The cylinder's fitted default models: field self-capacitance, inside the body's span",
          "[mass][cylinder]") {
  // The boundary-element self-capacitance of the 3 m x 9 m cylinder (docs/fields.md,
  // extrapolated, error estimate 0.07 %); the fits were to force and torque, not to C, so
  // agreement within 0.5 % is a check on them. The empirical formula is only 2 % close.
  const double C_bem = 3.1822e-10;
  for (int n : {1, 2, 3, 5}) {
    const SphereSet<Eigen::Dynamic> s = cylinder_msm_model_from_center(n);
    REQUIRE(s.size() == n);
    CHECK(self_capacitance(s, kCoulomb) == Approx(C_bem).epsilon(5e-3));
    CHECK(s.r_B().row(2).cwiseAbs().maxCoeff() < kCylinderLengthM / 2 + 1.0);
    CHECK(s.r_B().topRows(2).colwise().norm().maxCoeff() < kCylinderDiameterM / 2);
  }
  CHECK_THROWS_WITH(cylinder_msm_model_from_center(4), Catch::Contains("n_spheres"));
  CHECK_THROWS_WITH(cylinder_msm_model_from_center(0), Catch::Contains("n_spheres"));
}

TEST_CASE("Generated models are kept: a repeated build, an evicted one and concurrent ones are identical",
          "[mass][generated]") {
  // The memo (mass.cpp) must be invisible: the same (n, k_c) gives the same spheres bit for
  // bit whether kept, rebuilt after eviction (more than 8 other keys) or built by two threads
  // at once; a different k_c is its own entry.
  const auto same = [](const SphereSet<Eigen::Dynamic>& a, const SphereSet<Eigen::Dynamic>& b) {
    return a.size() == b.size() && a.radius() == b.radius() && a.r_B() == b.r_B();
  };
  const SphereSet<Eigen::Dynamic> first = generated_msm_model_from_bus(24);
  CHECK(same(generated_msm_model_from_bus(24), first));
  for (int n = 30; n < 40; ++n) REQUIRE(generated_msm_model_from_bus(n).size() == n);  // evicts 24
  CHECK(same(generated_msm_model_from_bus(24), first));
  const SphereSet<Eigen::Dynamic> other_k = generated_msm_model_from_bus(24, 2 * kCoulomb);
  CHECK(other_k.size() == 24);
  CHECK(other_k.radius().isApprox(first.radius(), 1e-12));  // the capacitance match does not depend on k_c
  SphereSet<Eigen::Dynamic> a, b;
  std::thread ta([&] { a = generated_msm_model_from_bus(41); });
  std::thread tb([&] { b = generated_msm_model_from_bus(41); });
  ta.join();
  tb.join();
  CHECK(same(a, b));
  CHECK(same(generated_msm_model_from_bus(41), a));
}
