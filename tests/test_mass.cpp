// Mass properties of the box-and-panel target against paper eqs (5), (6) and Table 2.
#include <catch2/catch.hpp>
#include <Eigen/Eigenvalues>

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
