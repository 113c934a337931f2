// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Multi-Sphere Method of any number of rigid craft (docs/basilisk.md §1), each with its own
// sphere set, pose and potential: the form of Basilisk's msmForceTorque module.
//
// All spheres of all craft form one conductor system. Sphere k of craft c sits at
//     r_k_N = r_BN_N(c) + [BN](c)^T r_SB_B(k)                       [m], inertial frame N,
// its elastance entries are E_kk = 1/R_k, E_kl = 1/|r_k - r_l| [1/m] (paper eq 3 over every
// sphere), and each sphere carries its craft's potential, so k_c E q = phi (eqs 1-2). A
// craft's own block does not depend on its pose (distances are frame-free): it is the
// detail::self_elastance of its body-frame sphere set, the same as MsmInteraction's.
//
// The force on craft c is the sum of Coulomb forces on its spheres from the spheres of the
// OTHER craft (its own spheres' mutual forces cancel in a rigid body):
//     F_c_N = sum_{k in c} f_k_N,   f_k_N = sum_{l not in c} k_c q_k q_l (r_k - r_l) / |r_k - r_l|^3,
// the torque is about a stated point p_B of craft c (torque_point_B, from its body origin,
// in its body frame):
//     L_c_B = sum_{k in c} (r_SB_B(k) - p_B) x ([BN](c) f_k_N).
// Basilisk takes it about the body origin (p_B = 0, the default); touchless's two-body
// MsmInteraction about the target CM (p_B = the CM when the positions are from another
// origin). Not on the detumble hot path: dynamic sizes, one Cholesky per evaluation.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "touchless/msm.hpp"

namespace touchless {

//! One craft of an N-body MSM system.
struct MsmCraft {
  //! Radii [m] and centres r_SB_B [m] from the body origin, in the craft's body frame B.
  SphereSet<Eigen::Dynamic> spheres;
  Eigen::Vector3d r_BN_N = Eigen::Vector3d::Zero();       //!< [m] body origin in the inertial frame N
  Eigen::Matrix3d dcm_BN = Eigen::Matrix3d::Identity();  //!< [BN]: N components -> B components
  double phi_V = 0.0;                                     //!< [V] potential of every sphere of the craft
  Eigen::Vector3d torque_point_B = Eigen::Vector3d::Zero();  //!< [m] torque reference point, from the origin, in B
};

//! Result of one N-body evaluation; column / entry c belongs to craft c.
struct MsmNBodyResult {
  std::vector<Eigen::VectorXd> q;  //!< [C] sphere charges of each craft, in its sphere order
  Eigen::Matrix3Xd F_N;            //!< [N] force on each craft from the others, inertial frame N
  Eigen::Matrix3Xd L_B;            //!< [N m] torque on each craft about its torque point, its frame B
  Eigen::Matrix3Xd r_SN_N;         //!< [m] every sphere centre in N, craft by craft
  double rcond = 0.0;              //!< reciprocal condition estimate of the full elastance
};

//! Charges, forces and torques of any number of craft (at least one). Throws InvalidInput
//! naming the field (craft[c].spheres..., craft[c].r_BN_N, craft[c].dcm_BN, craft[c].phi_V,
//! craft[c].torque_point_B, k_c, rcond_min) for an empty or invalid sphere set, a non-finite
//! or non-rotation pose, |phi| > 1e9 V, spheres of two craft that touch or overlap, or an
//! elastance whose rcond estimate is below rcond_min; NumericalError if the result overflows.
MsmNBodyResult msm_nbody(const std::vector<MsmCraft>& craft, double k_c = kCoulomb, double rcond_min = kRcondMin);

//! [1/m] the full elastance E (without k_c) of the craft's spheres, craft by craft: for tests.
Eigen::MatrixXd msm_nbody_elastance(const std::vector<MsmCraft>& craft);

}  // namespace touchless
