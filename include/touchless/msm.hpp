// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Multi-Sphere Method electrostatics, docs/model.md §2, paper eqs (1)-(4).
//
// A servicer sphere set S (NS spheres) and a target sphere set T (NT spheres) form one
// conductor system with elastance matrix (eq 3)
//     S = [S_SS  S_ST]      S_kk = 1/R_k,  S_kl = 1/|p_k - p_l|.
//         [S_TS  S_TT]
// Both bodies are rigid, so S_SS and S_TT are constant; only the coupling block S_TS
// changes with the relative position. The model therefore factors S_TT once (checked
// Cholesky) and keeps M = S_TT^-1; every evaluation is a block elimination through the
// NS x NS Schur complement  Sigma = S_SS - S_ST M S_TS, which for one servicer sphere is
// a scalar. That keeps the per-step dependency chain short (one sqrt per target sphere,
// all independent, and one division) and the fixed-size path free of heap allocation.
//
// Charges are linear in the potentials (docs/model.md §2): q = phi_S a + phi_T b, so
//     L(phi_S, phi_T) = phi_S^2 L_SS + phi_S phi_T L_ST + phi_T^2 L_TT
// and the same for the force; one evaluation serves every candidate potential.
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <string>

#include "touchless/errors.hpp"

namespace touchless {

//! Default Coulomb constant [N m^2 / C^2] (the paper's value, docs/model.md §2).
inline constexpr double kCoulomb = 8.99e9;
//! Largest accepted |potential| [V]: far beyond any spacecraft, small enough that charges
//! and forces stay in double range.
inline constexpr double kPhiMaxAbs = 1e9;
//! Default smallest accepted reciprocal condition estimate of the elastance.
inline constexpr double kRcondMin = 1e-12;

template <int N>
using VectorN = Eigen::Matrix<double, N, 1>;
template <int N>
using Positions = Eigen::Matrix<double, 3, N>;

//! Immutable sphere set of one rigid body: radii [m] and centres [m] in that body's
//! frame, relative to the body's reference point (the CM for a target).
template <int N>
class SphereSet {
 public:
  static_assert(N == Eigen::Dynamic || N >= 1, "a sphere set has at least one sphere");
  SphereSet() = default;
  SphereSet(const VectorN<N>& radius_m, const Positions<N>& r_B_m, const std::string& name = "spheres")
      : radius_(radius_m), r_B_(r_B_m) {
    if (radius_.size() < 1) detail::fail(name + ".radius.size", 0, "need at least one sphere");
    if (r_B_.cols() != radius_.size())
      detail::fail(name + ".positions.cols", double(r_B_.cols()),
                   "must equal the number of radii (" + std::to_string(radius_.size()) + ")");
    for (Eigen::Index i = 0; i < radius_.size(); ++i)
      detail::require_positive(name + ".radius[" + std::to_string(i) + "]", radius_[i]);
    for (Eigen::Index i = 0; i < radius_.size(); ++i)  // 1/R enters the elastance
      if (!std::isfinite(1.0 / radius_[i]))
        detail::fail(name + ".radius[" + std::to_string(i) + "]", radius_[i], "too small: 1/R overflows");
    detail::require_finite_vec(name + ".positions", r_B_);
  }
  Eigen::Index size() const { return radius_.size(); }
  const VectorN<N>& radius() const { return radius_; }    //!< [m]
  const Positions<N>& r_B() const { return r_B_; }        //!< [m] centres in the body frame
  //! The same spheres with positions measured from another reference point c [m].
  SphereSet shifted(const Eigen::Vector3d& c_B) const {
    Positions<N> p = r_B_;
    p.colwise() -= c_B;
    return SphereSet(radius_, p);
  }

 private:
  VectorN<N> radius_;
  Positions<N> r_B_;
};

//! Result of one MSM evaluation. Frame: the target body frame B. Torques about the
//! target reference point (its CM).
template <int NT, int NS = 1>
struct MsmResult {
  VectorN<NS> q_S;             //!< [C] servicer sphere charges
  VectorN<NT> q_T;             //!< [C] target sphere charges
  Eigen::Vector3d F_T_B;       //!< [N] force on the target, eq (4a)
  Eigen::Vector3d L_T_B;       //!< [N m] torque on the target about its CM, eq (4b)
  Eigen::Vector3d F_S_B;       //!< [N] force on the servicer (= -F_T_B)
  // Potential decomposition: L = phiS^2 L_SS + phiS phiT L_ST + phiT^2 L_TT (same for F).
  Eigen::Vector3d L_SS_B, L_ST_B, L_TT_B;  //!< [N m / V^2]
  Eigen::Vector3d F_SS_B, F_ST_B, F_TT_B;  //!< [N / V^2] on the target
  double pivot_ratio = 0;                  //!< smallest Schur pivot / diagonal (condition guard)

  Eigen::Vector3d torque(double phi_S, double phi_T) const {
    return phi_S * phi_S * L_SS_B + phi_S * phi_T * L_ST_B + phi_T * phi_T * L_TT_B;
  }
  Eigen::Vector3d force_target(double phi_S, double phi_T) const {
    return phi_S * phi_S * F_SS_B + phi_S * phi_T * F_ST_B + phi_T * phi_T * F_TT_B;
  }
};

//! Electrostatic interaction of a servicer sphere set with a target sphere set.
//! NT, NS: sphere counts (fixed or Eigen::Dynamic). Construction validates and factors
//! the constant target block; evaluate() is the hot path.
template <int NT, int NS = 1>
class MsmInteraction {
 public:
  using Result = MsmResult<NT, NS>;
  using MatTT = Eigen::Matrix<double, NT, NT>;
  using MatSS = Eigen::Matrix<double, NS, NS>;
  using MatTS = Eigen::Matrix<double, NT, NS>;

  MsmInteraction() = default;
  //! target: spheres relative to the target CM, in B. servicer: sphere offsets from the
  //! servicer centre, taken in B (the servicer attitude is not modelled, docs/model.md §1).
  MsmInteraction(const SphereSet<NT>& target, const SphereSet<NS>& servicer, double k_c = kCoulomb,
                 double rcond_min = kRcondMin);

  //! Evaluates charges, forces, torque and the potential decomposition with the servicer
  //! centre at r_ST_B [m] (relative to the target CM, in B) and potentials [V].
  //! Throws InvalidInput on overlap or non-finite input, NumericalError if the elastance
  //! is ill-conditioned. No heap allocation for fixed NT, NS.
  void evaluate(const Eigen::Vector3d& r_ST_B, double phi_S, double phi_T, Result& out) const;
  Result evaluate(const Eigen::Vector3d& r_ST_B, double phi_S, double phi_T) const {
    Result out;
    resize(out);
    evaluate(r_ST_B, phi_S, phi_T, out);
    return out;
  }
  void resize(Result& out) const {
    out.q_S.resize(servicer_.size());
    out.q_T.resize(target_.size());
  }

  //! Full elastance S (servicer spheres first) at r_ST_B: for tests and diagnostics.
  Eigen::MatrixXd elastance(const Eigen::Vector3d& r_ST_B) const;

  const SphereSet<NT>& target() const { return target_; }
  const SphereSet<NS>& servicer() const { return servicer_; }
  double k_c() const { return k_c_; }
  double rcond_min() const { return rcond_min_; }
  double rcond_target() const { return rcond_TT_; }  //!< rcond estimate of S_TT
  //! [m] S_TT^-1 1: the target's charges at unit potential times k_c (isolated target).
  const VectorN<NT>& target_unit_charges() const { return w_; }

 private:
  SphereSet<NT> target_;
  SphereSet<NS> servicer_;
  double k_c_ = kCoulomb;
  double rcond_min_ = kRcondMin;
  double rcond_TT_ = 0;
  double inv_k_ = 1.0 / kCoulomb;  // 1 / k_c
  MatTT M_;       // S_TT^-1
  VectorN<NT> w_;  // S_TT^-1 * 1
  MatSS S_SS_;
  // Per-evaluation scratch (a fixed-size target with one servicer sphere keeps it in
  // registers instead). mutable: evaluate() is logically const but not reentrant on
  // one object from two threads; each Simulator owns its own interactions.
  mutable MatTS C_;   // S_TS coupling block (1/distance)
  mutable MatTS G_;   // M * S_TS
};

}  // namespace touchless

#include "touchless/msm.hxx"
#include "touchless/msm.txx"
