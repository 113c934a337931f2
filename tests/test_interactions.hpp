// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Test models of the interaction concept (include/touchless/interaction.hpp).
#include <Eigen/Core>
#include <cmath>

namespace touchless::test {

//! Two point charges: the target's at c_B (from its CM, in B), the servicer's at its centre,
//! each the charge of an isolated sphere, q = phi R / k_c (no mutual induction). Coulomb's
//! law; the torque about the CM is c_B x F_T. Analytic, allocation-free.
struct PointChargeInteraction {
  struct Result {
    Eigen::Vector3d F_S_B = Eigen::Vector3d::Zero();   //!< [N]
    Eigen::Vector3d L_T_B = Eigen::Vector3d::Zero();   //!< [N m]
    Eigen::Vector3d L_ST_B = Eigen::Vector3d::Zero();  //!< [N m / V^2]
  };
  Eigen::Vector3d c_B = Eigen::Vector3d::Zero();  //!< [m]
  double R_T = 1.0, R_S = 1.0;                     //!< [m] capacitance radii
  double k_c = 8.99e9;

  void resize(Result&) const {}
  void evaluate(const Eigen::Vector3d& r_ST_B, double phi_S, double phi_T, Result& out) const {
    const Eigen::Vector3d d = c_B - r_ST_B;
    const double dn = d.norm();
    // F_T per unit phi_S phi_T: k_c (R_S / k_c)(R_T / k_c) d / |d|^3.
    const Eigen::Vector3d F_unit = (R_S * R_T / k_c / (dn * dn * dn)) * d;
    out.F_S_B = -(phi_S * phi_T) * F_unit;
    out.L_ST_B = c_B.cross(F_unit);
    out.L_T_B = (phi_S * phi_T) * out.L_ST_B;
  }
};

}  // namespace touchless::test
