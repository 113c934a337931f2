// SPDX-License-Identifier: BSD-3-Clause
// Bad input raises an exception that names the field and the value.
#include <catch2/catch.hpp>
#include <functional>
#include <limits>

#include "touchless/attitude.hpp"
#include "touchless/mass.hpp"
#include "touchless/msm.hpp"

using namespace touchless;
using Catch::Matchers::Contains;

namespace {
const double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();

template <class E = InvalidInput>
void expect_error(const std::function<void()>& f, const std::string& field, const std::string& value) {
  try {
    f();
    FAIL("no exception; expected one naming " << field);
  } catch (const E& e) {
    INFO(e.what());
    CHECK_THAT(std::string(e.what()), Contains(field));
    CHECK_THAT(std::string(e.what()), Contains(value));
  }
}

SphereSet<1> one(double R, double x = 0) {
  Positions<1> p;
  p << x, 0, 0;
  return SphereSet<1>(VectorN<1>::Constant(R), p);
}
MsmInteraction<3> box_panel_msm() {
  return MsmInteraction<3>(msm_model<3>(box_and_panel().cm_B_m), one(2.0));
}
}  // namespace

TEST_CASE("Sphere sets reject bad radii and positions", "[errors]") {
  expect_error([] { one(0.0); }, "spheres.radius[0]", "0");
  expect_error([] { one(-1.5); }, "spheres.radius[0]", "-1.5");
  expect_error([] { one(kNaN); }, "spheres.radius[0]", "nan");
  expect_error([] { one(kInf); }, "spheres.radius[0]", "inf");
  expect_error([] { one(1.0, kNaN); }, "spheres.positions[0]", "nan");
  expect_error([] { SphereSet<Eigen::Dynamic>(Eigen::VectorXd::Ones(2), Eigen::Matrix3Xd::Zero(3, 3)); },
               "spheres.positions.cols", "3");
}

TEST_CASE("MSM interaction rejects bad potentials, positions and geometry", "[errors]") {
  const auto msm = box_panel_msm();
  expect_error([&] { msm.evaluate(Eigen::Vector3d(0, 0, 1.0), 2e4, -2e4); }, "r_ST_B", "overlaps target sphere 0");
  expect_error([&] { msm.evaluate(Eigen::Vector3d(kNaN, 17.5, 0), 2e4, -2e4); }, "r_ST_B[0]", "nan");
  expect_error([&] { msm.evaluate(Eigen::Vector3d(0, 17.5, 0), kNaN, -2e4); }, "phi_S", "nan");
  expect_error([&] { msm.evaluate(Eigen::Vector3d(0, 17.5, 0), 2e4, kInf); }, "phi_T", "inf");
  expect_error([] { MsmInteraction<1>(one(1.0), one(1.0), 0.0); }, "k_c", "0");
  expect_error([] { MsmInteraction<1>(one(1.0), one(1.0), -8.99e9); }, "k_c", "-8990000000");
  expect_error([] { MsmInteraction<1>(one(1.0), one(1.0), kCoulomb, 1.5); }, "rcond_min", "1.5");
  // Two big target spheres 0.5 m apart: S_TT = [[1, 2], [2, 1]] is indefinite.
  Positions<2> p;
  p << 0, 0, 0, 0, 0, 0.5;
  expect_error([&] { MsmInteraction<2>(SphereSet<2>(VectorN<2>(1, 1), p), one(1.0)); },
               "target.elastance.rcond", "0");
  Positions<2> same = Positions<2>::Zero();
  expect_error([&] { MsmInteraction<2>(SphereSet<2>(VectorN<2>(1, 1), same), one(1.0)); },
               "target.elastance", "share a centre");
  // A strict conditioning threshold turns a near-touching servicer into a NumericalError.
  const MsmInteraction<1> strict(one(1.0), one(1.0), kCoulomb, 0.9);
  expect_error<NumericalError>([&] { strict.evaluate(Eigen::Vector3d(2.05, 0, 0), 1e4, 1e4); },
                               "Schur pivot ratio", "rcond_min 0.9");
}

TEST_CASE("Inertia validation", "[errors]") {
  Eigen::Matrix3d I = Eigen::Vector3d(10, 20, 25).asDiagonal();
  CHECK_NOTHROW(validate_inertia(I));
  Eigen::Matrix3d A = I;
  A(0, 1) = 1.0;
  expect_error([&] { validate_inertia(A); }, "inertia[0][1]", "symmetric");
  expect_error([&] { validate_inertia(Eigen::Vector3d(10, -1, 12).asDiagonal().toDenseMatrix()); },
               "inertia.min_principal_moment", "-1");
  expect_error([&] { validate_inertia(Eigen::Vector3d(1, 1, 5).asDiagonal().toDenseMatrix()); },
               "inertia.principal_moments_sum", "2");
  Eigen::Matrix3d N = I;
  N(2, 2) = kNaN;
  expect_error([&] { validate_inertia(N, "truth_inertia"); }, "truth_inertia[2][2]", "nan");
}

TEST_CASE("Quaternions, bodies and model tables", "[errors]") {
  expect_error([] { validate_quaternion(Quat::Zero()); }, "quat_BN.norm", "0");
  expect_error([] { validate_quaternion(Quat(1, kNaN, 0, 0)); }, "quat_BN[1]", "nan");
  expect_error([] { compose({{-5.0, {0, 0, 0}, {1, 1, 1}}}); }, "boxes[0].mass_kg", "-5");
  expect_error([] { compose({{5.0, {0, 0, 0}, {1, 0, 1}}}); }, "boxes[0].size_m[1]", "0");
  expect_error([] { compose({}, {{1.0, {kInf, 0, 0}}}); }, "points[0].position_B_m[0]", "inf");
  expect_error([] { compose({}); }, "mass_kg", "0");
  expect_error([] { msm_model_from_bus(4); }, "n_spheres", "4");
}
