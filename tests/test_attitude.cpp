// SPDX-License-Identifier: BSD-3-Clause
// Attitude kinematics and dynamics (docs/model.md §3).
#include <catch2/catch.hpp>
#include <vector>
#include <Eigen/Geometry>
#include <random>

#include "touchless/attitude.hpp"
#include "touchless/mass.hpp"

using namespace touchless;

TEST_CASE("DCM is orthonormal and matches Eigen's quaternion (passive N->B)", "[attitude]") {
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0, 1);
  for (int k = 0; k < 100; ++k) {
    const Quat b = normalized(Quat(g(rng), g(rng), g(rng), g(rng)));
    const Eigen::Matrix3d C = dcm_BN(b);
    CHECK((C * C.transpose() - Eigen::Matrix3d::Identity()).norm() < 1e-14);
    CHECK(C.determinant() == Approx(1.0));
    // Eigen's rotation matrix is the active rotation [NB]; [BN] is its transpose.
    const Eigen::Quaterniond e(b[0], b[1], b[2], b[3]);
    CHECK((C - e.toRotationMatrix().transpose()).norm() < 1e-14);
  }
}

TEST_CASE("Quaternion rate: finite-difference against the DCM rate C_dot = -[w~] C", "[attitude]") {
  const Quat b = normalized(Quat(0.3, -0.2, 0.9, 0.1));
  const Eigen::Vector3d w(0.01, -0.02, 0.03);
  const double h = 1e-3;  // C is quadratic in beta: central differences are exact but for rounding
  const Eigen::Matrix3d Cdot = (dcm_BN(b + h * quat_rate(b, w)) - dcm_BN(b - h * quat_rate(b, w))) / (2 * h);
  Eigen::Matrix3d wx;
  wx << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  CHECK((Cdot + wx * dcm_BN(b)).norm() < 1e-10);
  CHECK(std::abs(b.dot(quat_rate(b, w))) < 1e-17);  // preserves the norm
}

TEST_CASE("Euler's equations: torque-free motion conserves T and |H|; dT/dt = w.L", "[attitude]") {
  const Eigen::Matrix3d I = box_and_panel().inertia_cm_B;
  const Eigen::Matrix3d Ii = I.inverse();
  const Eigen::Vector3d w(0.02, -0.01, 0.03);
  const Eigen::Vector3d wd = omega_rate(I, Ii, w, Eigen::Vector3d::Zero());
  CHECK(std::abs(w.dot(I * wd)) < 1e-15 * kinetic_energy(I, w));     // T_dot = 0
  CHECK(std::abs((I * w).dot(I * wd)) < 1e-12 * (I * w).squaredNorm() * 1e-3);  // |H|^2_dot = 0
  const Eigen::Vector3d L(0.1, 0.2, -0.3);
  CHECK(w.dot(I * omega_rate(I, Ii, w, L)) == Approx(w.dot(L)).epsilon(1e-12));  // eq (10)
  CHECK(kinetic_energy(I, w) == Approx(0.5 * w.dot(I * w)));
  const Quat b = normalized(Quat(1, 2, 3, 4));
  CHECK((momentum_N(I, b, w) - dcm_BN(b).transpose() * I * w).norm() < 1e-12);
}

TEST_CASE("quat_from_dcm inverts dcm_BN in every branch of Sheppard's method", "[attitude]") {
  // Rotations near each branch: about no axis (b0 largest) and by ~180 deg about each axis.
  std::vector<Quat> qs = {normalized(Quat(1, 0.1, -0.2, 0.05)), normalized(Quat(0.05, 1, 0.1, -0.2)),
                          normalized(Quat(0.02, -0.1, 1, 0.3)), normalized(Quat(0.01, 0.2, -0.3, 1)),
                          normalized(Quat(-0.7, 0.1, 0.5, -0.5))};
  for (const Quat& b : qs) {
    const Quat c = quat_from_dcm(dcm_BN(b));
    CHECK(c[0] >= 0);
    const Quat expect = b[0] < 0 ? Quat(-b) : b;  // the same rotation, scalar part >= 0
    CHECK((c - expect).norm() < 1e-14);
    CHECK((dcm_BN(c) - dcm_BN(b)).norm() < 1e-14);
  }
}
