// SPDX-License-Identifier: BSD-3-Clause
// MSM property suite (docs/model.md §2), run for every instantiated sphere count.
#include <catch2/catch.hpp>
#include <Eigen/Eigenvalues>
#include <random>

#include "test_util.hpp"
#include "touchless/msm.hpp"

using namespace touchless;
using touchless::test::rel_err;

namespace {
template <int N, int Count>
struct Case {
  static constexpr int fixed = N;
  static constexpr int count = Count;
};
}  // namespace

TEST_CASE("Coulomb limit: two small spheres far apart", "[msm]") {
  const double R = 0.1, phi1 = 2e4, phi2 = -1.5e4;
  for (double d : {10.0, 100.0, 1000.0}) {
    SphereSet<1> tgt(VectorN<1>::Constant(R), Positions<1>::Zero());
    SphereSet<1> svc(VectorN<1>::Constant(R), Positions<1>::Zero());
    MsmInteraction<1> msm(tgt, svc);
    const Eigen::Vector3d r_ST(d, 0, 0);  // servicer at +x: target pushed to -x when like-charged
    const auto res = msm.evaluate(r_ST, phi1, phi2);
    // Charges approach the isolated-sphere values phi R / k to O(R/d).
    CHECK(std::abs(res.q_S[0] - phi1 * R / kCoulomb) <= 2 * (R / d) * std::abs(phi1 * R / kCoulomb) + 1e-18);
    CHECK(std::abs(res.q_T[0] - phi2 * R / kCoulomb) <= 2 * (R / d) * std::abs(phi1 * R / kCoulomb) + 1e-18);
    // With the solved charges the force is exactly Coulomb's law...
    const double F_coulomb = kCoulomb * res.q_S[0] * res.q_T[0] / (d * d);
    CHECK(res.F_T_B.x() == Approx(-F_coulomb).epsilon(1e-12));
    // ...and it tends to phi1 phi2 R^2 / (k d^2).
    const double F_far = phi1 * phi2 * R * R / (kCoulomb * d * d);
    CHECK(std::abs(-res.F_T_B.x() - F_far) <= 4 * (R / d) * std::abs(F_far));
    CHECK(res.F_T_B.y() == 0.0);
    CHECK(res.L_T_B.norm() == 0.0);  // sphere at the target reference point
  }
  // Like charges repel: the target force points away from the servicer.
  SphereSet<1> one(VectorN<1>::Constant(1.0), Positions<1>::Zero());
  MsmInteraction<1> msm(one, one);
  CHECK(msm.evaluate(Eigen::Vector3d(20, 0, 0), 1e4, 1e4).F_T_B.x() < 0);
  CHECK(msm.evaluate(Eigen::Vector3d(20, 0, 0), 1e4, -1e4).F_T_B.x() > 0);
}

TEMPLATE_TEST_CASE("MSM properties over random geometries", "[msm][property]", (Case<1, 1>), (Case<2, 2>),
                   (Case<3, 3>), (Case<Eigen::Dynamic, 1>), (Case<Eigen::Dynamic, 3>),
                   (Case<Eigen::Dynamic, 20>)) {
  constexpr int N = TestType::fixed;
  constexpr int n = TestType::count;
  std::mt19937 rng(1234 + n + (N == Eigen::Dynamic ? 7 : 0));
  const double k = kCoulomb;
  for (int trial = 0; trial < 50; ++trial) {
    const SphereSet<Eigen::Dynamic> dyn = test::random_target(rng, n);
    const SphereSet<N> tgt(VectorN<N>(dyn.radius()), Positions<N>(dyn.r_B()));
    const SphereSet<1> svc(VectorN<1>::Constant(std::uniform_real_distribution<double>(0.5, 3.0)(rng)),
                           Positions<1>::Zero());
    const MsmInteraction<N> msm(tgt, svc);
    const MsmInteraction<Eigen::Dynamic> msm_dyn(dyn, svc);
    const Eigen::Vector3d r = test::random_servicer_position(rng);
    const double phi_T = std::uniform_real_distribution<double>(-3e4, 3e4)(rng);
    const double phi_S = std::uniform_real_distribution<double>(1e3, 3e4)(rng);

    // S symmetric positive definite.
    const Eigen::MatrixXd S = msm.elastance(r);
    REQUIRE((S - S.transpose()).norm() == 0.0);
    REQUIRE(S.llt().info() == Eigen::Success);
    REQUIRE(S.selfadjointView<Eigen::Lower>().eigenvalues().minCoeff() > 0);

    for (double sgn : {+1.0, -1.0}) {
      const double pS = sgn * phi_S;
      const auto res = msm.evaluate(r, pS, phi_T);
      Eigen::VectorXd q(n + 1), phi(n + 1);
      q << res.q_S, res.q_T;
      phi.setConstant(phi_T);
      phi[0] = pS;
      // Residual of k S q = phi.
      CHECK((k * S * q - phi).norm() / phi.norm() < 1e-12);
      // Newton's third law.
      CHECK((res.F_S_B + res.F_T_B).norm() == 0.0);
      // L = sum rho x F_i from the returned charges (eq 4b), independently summed.
      Eigen::Vector3d L = Eigen::Vector3d::Zero(), F = L;
      for (int i = 0; i < n; ++i) {
        const Eigen::Vector3d d = dyn.r_B().col(i) - r;
        const Eigen::Vector3d Fi = k * res.q_S[0] * res.q_T[i] * d / std::pow(d.norm(), 3);
        F += Fi;
        L += dyn.r_B().col(i).cross(Fi);
      }
      CHECK(rel_err(res.L_T_B, L) < 1e-11);
      CHECK(rel_err(res.F_T_B, F) < 1e-11);
      // Decomposition against a direct full Cholesky solve of the whole system.
      Eigen::VectorXd R_all(n + 1);
      Eigen::Matrix3Xd p_all(3, n + 1);
      R_all << svc.radius(), dyn.radius();
      p_all << r, dyn.r_B();
      const auto ref = test::direct_msm(R_all, p_all, 1, phi, k);
      CHECK(rel_err(q, ref.q) < 1e-11);
      CHECK(rel_err(res.torque(pS, phi_T), ref.L_T) < 1e-10);
      CHECK(rel_err(res.force_target(pS, phi_T), ref.F_T) < 1e-10);
      CHECK(rel_err(res.L_T_B, ref.L_T) < 1e-10);
      // Fixed-size path equals the dynamic path.
      const auto rd = msm_dyn.evaluate(r, pS, phi_T);
      CHECK(rel_err(res.L_T_B, rd.L_T_B) < 1e-14);
      CHECK(rel_err(res.F_T_B, rd.F_T_B) < 1e-14);
      CHECK(rel_err(res.L_ST_B, rd.L_ST_B) < 1e-14);
      Eigen::VectorXd qd(n + 1);
      qd << rd.q_S, rd.q_T;
      CHECK(rel_err(q, qd) < 1e-14);
    }
  }
}

TEST_CASE("Two-sphere servicer against a direct solve", "[msm]") {
  std::mt19937 rng(99);
  for (int trial = 0; trial < 20; ++trial) {
    const SphereSet<Eigen::Dynamic> dyn = test::random_target(rng, 3);
    Positions<2> ps;
    ps << 0, 0, 0, 0, -1.5, 1.5;
    const SphereSet<2> svc(VectorN<2>(0.8, 0.6), ps);
    const MsmInteraction<3, 2> msm(SphereSet<3>(VectorN<3>(dyn.radius()), Positions<3>(dyn.r_B())), svc);
    const Eigen::Vector3d r = test::random_servicer_position(rng);
    const auto res = msm.evaluate(r, -2e4, 1e4);
    Eigen::VectorXd R_all(5), phi(5);
    Eigen::Matrix3Xd p_all(3, 5);
    R_all << svc.radius(), dyn.radius();
    p_all << (ps.colwise() + r), dyn.r_B();
    phi << -2e4, -2e4, 1e4, 1e4, 1e4;
    const auto ref = test::direct_msm(R_all, p_all, 2, phi, kCoulomb);
    Eigen::VectorXd q(5);
    q << res.q_S, res.q_T;
    CHECK(rel_err(q, ref.q) < 1e-11);
    CHECK(rel_err(res.L_T_B, ref.L_T) < 1e-10);
    CHECK(rel_err(res.F_T_B, ref.F_T) < 1e-10);
  }
}

TEST_CASE("Torque vanishes for a single sphere at the CM and flips with the servicer side", "[msm]") {
  // Symmetric dumbbell about the CM, servicer on the symmetry plane: no torque.
  Positions<2> p;
  p << 0, 0, 0, 0, -2, 2;
  const MsmInteraction<2> msm(SphereSet<2>(VectorN<2>(1, 1), p), SphereSet<1>(VectorN<1>::Constant(2), Positions<1>::Zero()));
  CHECK(msm.evaluate(Eigen::Vector3d(15, 0, 0), 2e4, -2e4).L_T_B.norm() < 1e-15);
  // Off the plane: torque about x, opposite for mirrored servicer positions.
  const auto a = msm.evaluate(Eigen::Vector3d(15, 0, 3), 2e4, -2e4).L_T_B;
  const auto b = msm.evaluate(Eigen::Vector3d(15, 0, -3), 2e4, -2e4).L_T_B;
  CHECK(a.norm() > 0);
  CHECK((a + b).norm() < 1e-12 * a.norm());
}
