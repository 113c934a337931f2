// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Definitions of msm.hpp (included from it). Explicit instantiations in src/msm.cpp.
#include "touchless/msm.hpp"

namespace touchless {
namespace detail {

template <int N>
Eigen::Matrix<double, N, N> self_elastance(const SphereSet<N>& s) {
  const Eigen::Index n = s.size();
  Eigen::Matrix<double, N, N> E(n, n);
  for (Eigen::Index k = 0; k < n; ++k) {
    E(k, k) = 1.0 / s.radius()[k];
    for (Eigen::Index l = k + 1; l < n; ++l) {
      const double d = (s.r_B().col(k) - s.r_B().col(l)).norm();
      E(k, l) = E(l, k) = 1.0 / d;  // d == 0 gives inf and fails the factorisation check
    }
  }
  return E;
}

//! Checked Cholesky factorisation of an elastance block: its reciprocal condition estimate
//! goes to *rcond (0 when S is not positive definite); below rcond_min it throws
//! InvalidInput(field, rcond, why). Shared by MsmInteraction and msm_nbody.
template <class Mat>
Eigen::LLT<Mat> factor_elastance(const Mat& S, const std::string& field, double rcond_min, const std::string& why,
                                 double* rcond = nullptr) {
  Eigen::LLT<Mat> llt(S);
  const double rc = llt.info() == Eigen::Success ? llt.rcond() : 0.0;
  if (rcond) *rcond = rc;
  if (llt.info() != Eigen::Success || !(rc >= rcond_min)) fail(field, rc, why);
  return llt;
}

// Error paths of MsmInteraction::evaluate, out of line and cold so that the hot path stays
// small. Messages name the field and the offending value (docs/guide.md §9, "Errors").
[[noreturn]] [[gnu::cold]] [[gnu::noinline]] inline void throw_nonfinite_input(const Eigen::Vector3d& r_ST_B,
                                                                              double phi_S, double phi_T) {
  require_finite_vec("r_ST_B", r_ST_B);
  if (!(std::abs(phi_S) <= kPhiMaxAbs)) fail("phi_S", phi_S, "must be finite with |phi| <= 1e9 V");
  fail("phi_T", phi_T, "must be finite with |phi| <= 1e9 V");
}

//! The first target sphere (in index order) that servicer sphere j at p touches.
template <class Rho, class Radii>
[[noreturn]] [[gnu::cold]] [[gnu::noinline]] void throw_overlap(const Eigen::Vector3d& r_ST_B,
                                                               const Eigen::Vector3d& p, const Rho& rho,
                                                               const Radii& R_T, double R_S, Eigen::Index j = 0) {
  Eigen::Index i = 0;
  double d2 = 0, touch = 0;
  for (; i < rho.cols(); ++i) {
    d2 = (rho.col(i) - p).squaredNorm();
    touch = R_T[i] + R_S;
    if (!(d2 > touch * touch)) break;
  }
  throw InvalidInput("r_ST_B", to_str(r_ST_B.transpose()),
                     "servicer sphere " + std::to_string(j) + " overlaps target sphere " + std::to_string(i) +
                         " (centre distance " + to_str(std::sqrt(d2)) + " m <= " + to_str(touch) + " m)");
}

[[noreturn]] [[gnu::cold]] [[gnu::noinline]] inline void throw_nonfinite(const Eigen::Vector3d& r_ST_B, double phi_S,
                                                                        double phi_T, double k_c) {
  throw NumericalError("MSM result not finite (double overflow) at r_ST_B = [" + to_str(r_ST_B.transpose()) +
                       "] m, phi_S = " + to_str(phi_S) + " V, phi_T = " + to_str(phi_T) + " V, k_c = " +
                       to_str(k_c) + ": radii, positions, potentials or k_c outside the range the model supports");
}

[[noreturn]] [[gnu::cold]] [[gnu::noinline]] inline void throw_pivot(const Eigen::Vector3d& r_ST_B, double ratio,
                                                                    double rcond_min) {
  throw NumericalError("MSM elastance ill-conditioned at r_ST_B = [" + to_str(r_ST_B.transpose()) +
                       "] m: Schur pivot ratio " + to_str(ratio) + " <= rcond_min " + to_str(rcond_min));
}

}  // namespace detail

template <int NT, int NS>
MsmInteraction<NT, NS>::MsmInteraction(const SphereSet<NT>& target, const SphereSet<NS>& servicer,
                                       double k_c, double rcond_min)
    : target_(target), servicer_(servicer), k_c_(k_c), rcond_min_(rcond_min) {
  detail::require_positive("k_c", k_c);
  if (!std::isfinite(1.0 / k_c)) detail::fail("k_c", k_c, "too small: 1/k_c overflows");
  if (!(rcond_min >= 0.0 && rcond_min < 1.0)) detail::fail("rcond_min", rcond_min, "must be in [0, 1)");
  if (target.size() < 1) detail::fail("target.size", 0, "need at least one target sphere");
  if (servicer.size() < 1) detail::fail("servicer.size", 0, "need at least one servicer sphere");

  const MatTT S_TT = detail::self_elastance(target_);
  if (!S_TT.allFinite())
    throw InvalidInput("target.elastance", "non-finite", "two target spheres share a centre");
  const Eigen::LLT<MatTT> llt = detail::factor_elastance(
      S_TT, "target.elastance.rcond", rcond_min_,
      "target elastance S_TT is not positive definite or is ill-conditioned "
      "(spheres overlap too much); need rcond >= " + detail::to_str(rcond_min_),
      &rcond_TT_);
  M_ = llt.solve(MatTT::Identity(S_TT.rows(), S_TT.cols()));
  w_ = M_ * VectorN<NT>::Ones(S_TT.rows());

  S_SS_ = detail::self_elastance(servicer_);
  if (!S_SS_.allFinite())
    throw InvalidInput("servicer.elastance", "non-finite", "two servicer spheres share a centre");
  detail::factor_elastance(S_SS_, "servicer.elastance.rcond", rcond_min_,
                           "servicer elastance is not positive definite or is ill-conditioned");
  inv_k_ = 1.0 / k_c_;
  C_.resize(target_.size(), servicer_.size());
  G_.resize(target_.size(), servicer_.size());
}

template <int NT, int NS>
void MsmInteraction<NT, NS>::evaluate(const Eigen::Vector3d& r_ST_B, double phi_S, double phi_T,
                                      Result& out) const {
  if (!(r_ST_B.allFinite() && std::abs(phi_S) <= kPhiMaxAbs && std::abs(phi_T) <= kPhiMaxAbs))
    detail::throw_nonfinite_input(r_ST_B, phi_S, phi_T);
  const auto& rho = target_.r_B();
  const auto& R_T = target_.radius();
  const auto& R_S = servicer_.radius();
  const Eigen::Index nT = rho.cols(), nS = servicer_.size();
  const double inv_k = inv_k_;

  if constexpr (NS == 1) {
    // One servicer sphere at p. Block elimination with the scalar Schur complement
    //   sigma = S_SS - c^T g,   c = S_TS (1/distance),  g = M c,  u = c^T w,  s = 1/sigma:
    //   x_a = S^-1 [1; 0] = [s; -g s],   x_b = S^-1 [0; 1] = [-u s; w + g u s].
    // Every force F_i = x_S x_i d_i c_i^3 / k (d_i = rho_i - p) is then a combination of
    //   A = sum g_i c_i^3 d_i   and   B = sum w_i c_i^3 d_i,
    // which do not depend on s, so they are summed while the division for s is in flight:
    //   F_SS = -s^2 A / k,  F_ST = s (B + 2 u s A) / k,  F_TT = -u s (B + u s A) / k.
    // Torque (eq 4b): rho_i x d_i = p x rho_i, hence sum rho_i x (a_i d_i) = p x sum a_i rho_i:
    // the same combinations of P_A = sum g_i c_i^3 rho_i and P_B = sum w_i c_i^3 rho_i,
    // crossed with p once.
    // Scratch: registers for fixed NT, the preallocated members for a dynamic NT.
    MatTS c_fixed, g_fixed;
    MatTS& c = NT == Eigen::Dynamic ? C_ : c_fixed;
    MatTS& g = NT == Eigen::Dynamic ? G_ : g_fixed;
    const Eigen::Vector3d p = r_ST_B + servicer_.r_B().col(0);
    const double R_S0 = R_S[0];
    bool overlap = false;
    for (Eigen::Index i = 0; i < nT; ++i) {
      const double d2 = (rho.col(i) - p).squaredNorm();
      const double touch = R_T[i] + R_S0;
      overlap |= !(d2 > touch * touch);
      c[i] = d2;
    }
    if (overlap) detail::throw_overlap(r_ST_B, p, rho, R_T, R_S0);
    for (Eigen::Index i = 0; i < nT; ++i) c[i] = 1.0 / std::sqrt(c[i]);  // independent sqrt
    if (NT == Eigen::Dynamic && nT <= 4) {
      // Few spheres in a dynamic set: an inline product beats the general GEMV call.
      for (Eigen::Index i = 0; i < nT; ++i) g[i] = M_(i, 0) * c[0];
      for (Eigen::Index j = 1; j < nT; ++j)
        for (Eigen::Index i = 0; i < nT; ++i) g[i] += M_(i, j) * c[j];
    } else {
      g.noalias() = M_ * c;
    }
    const double sigma = S_SS_(0, 0) - c.dot(g);
    const double u = c.dot(w_);
    out.pivot_ratio = sigma * R_S0;
    if (!(out.pivot_ratio > rcond_min_)) detail::throw_pivot(r_ST_B, out.pivot_ratio, rcond_min_);
    const double s = 1.0 / sigma;

    Eigen::Vector3d A = Eigen::Vector3d::Zero(), B = A, P_A = A, P_B = A;
    for (Eigen::Index i = 0; i < nT; ++i) {
      const Eigen::Vector3d rho_i = rho.col(i);
      const double c3 = c[i] * c[i] * c[i];
      const double ga = g[i] * c3, wb = w_[i] * c3;
      const Eigen::Vector3d d = rho_i - p;
      A += ga * d;
      B += wb * d;
      P_A += ga * rho_i;
      P_B += wb * rho_i;
    }
    const double us = u * s;
    const double xa_S = s, xb_S = -us;
    out.q_S[0] = (phi_S * xa_S + phi_T * xb_S) * inv_k;
    for (Eigen::Index i = 0; i < nT; ++i) {
      const double xa_i = -g[i] * s, xb_i = w_[i] + g[i] * us;
      out.q_T[i] = (phi_S * xa_i + phi_T * xb_i) * inv_k;
    }
    const double k_SS = -s * s * inv_k, k_ST = s * inv_k, k_TT = -us * inv_k;
    const Eigen::Vector3d L_A = p.cross(P_A), L_B = p.cross(P_B);
    out.F_SS_B = k_SS * A;
    out.F_ST_B = k_ST * (B + (2.0 * us) * A);
    out.F_TT_B = k_TT * (B + us * A);
    out.L_SS_B = k_SS * L_A;
    out.L_ST_B = k_ST * (L_B + (2.0 * us) * L_A);
    out.L_TT_B = k_TT * (L_B + us * L_A);
  } else {
    // Coupling block S_TS: independent sqrt per pair (short dependency chains).
    for (Eigen::Index j = 0; j < nS; ++j) {
      const Eigen::Vector3d p_j = r_ST_B + servicer_.r_B().col(j);
      for (Eigen::Index i = 0; i < nT; ++i) {
        const double d2 = (rho.col(i) - p_j).squaredNorm();
        const double touch = R_T[i] + R_S[j];
        if (!(d2 > touch * touch)) detail::throw_overlap(r_ST_B, p_j, rho, R_T, R_S[j], j);
        C_(i, j) = 1.0 / std::sqrt(d2);
      }
    }
    G_.noalias() = M_ * C_;

    // Block elimination through the Schur complement Sigma = S_SS - C^T G.
    //   x_a = S^-1 [1; 0]:  Sigma xa_S = 1,        xa_T = -G xa_S
    //   x_b = S^-1 [0; 1]:  Sigma xb_S = -C^T w,   xb_T = w - G xb_S
    // charges q = (phi_S x_a + phi_T x_b) / k_c.
    const MatSS Sigma = S_SS_ - C_.transpose() * G_;
    const Eigen::LLT<MatSS> llt(Sigma);
    double ratio = 0;
    if (llt.info() == Eigen::Success) {
      const auto Ld = llt.matrixLLT().diagonal();
      ratio = (Ld.array().square() * R_S.array()).minCoeff();
    }
    out.pivot_ratio = ratio;
    if (!(ratio > rcond_min_)) detail::throw_pivot(r_ST_B, ratio, rcond_min_);
    const VectorN<NS> xa_S = llt.solve(VectorN<NS>::Ones(nS));
    const VectorN<NS> xb_S = llt.solve(-C_.transpose() * w_);
    out.q_S = (phi_S * xa_S + phi_T * xb_S) * inv_k;

    Eigen::Vector3d F_SS = Eigen::Vector3d::Zero(), F_ST = F_SS, F_TT = F_SS;
    Eigen::Vector3d L_SS = F_SS, L_ST = F_SS, L_TT = F_SS;
    for (Eigen::Index i = 0; i < nT; ++i) {
      const double xa_i = -G_.row(i).dot(xa_S);
      const double xb_i = w_[i] - G_.row(i).dot(xb_S);
      out.q_T[i] = (phi_S * xa_i + phi_T * xb_i) * inv_k;
      Eigen::Vector3d f_SS = Eigen::Vector3d::Zero(), f_ST = f_SS, f_TT = f_SS;
      for (Eigen::Index j = 0; j < nS; ++j) {
        // Eq (4a) per pair: F = k q_j q_i d / |d|^3 with q = x / k  ->  x_j x_i d / (k |d|^3).
        const Eigen::Vector3d d = rho.col(i) - (r_ST_B + servicer_.r_B().col(j));
        const double c = C_(i, j);
        const Eigen::Vector3d f = d * (c * c * c * inv_k);
        f_SS += (xa_S[j] * xa_i) * f;
        f_ST += (xa_S[j] * xb_i + xb_S[j] * xa_i) * f;
        f_TT += (xb_S[j] * xb_i) * f;
      }
      F_SS += f_SS;
      F_ST += f_ST;
      F_TT += f_TT;
      const Eigen::Vector3d rho_i = rho.col(i);
      L_SS += rho_i.cross(f_SS);  // eq (4b): torque about the target CM
      L_ST += rho_i.cross(f_ST);
      L_TT += rho_i.cross(f_TT);
    }
    out.F_SS_B = F_SS;
    out.F_ST_B = F_ST;
    out.F_TT_B = F_TT;
    out.L_SS_B = L_SS;
    out.L_ST_B = L_ST;
    out.L_TT_B = L_TT;
  }
  out.F_T_B = out.force_target(phi_S, phi_T);
  out.L_T_B = out.torque(phi_S, phi_T);
  out.F_S_B = -out.F_T_B;
  // Extreme radii, positions, potentials or k_c leave the double range (charges ~ R phi / k,
  // forces per V^2 ~ R^2 / (k d^2); 0 V times an infinite term is NaN): never returned.
  // One sum is finite iff every term is (found by fuzzing, tests/fuzz/fuzz_msm.cpp). The
  // decomposition needs no check of its own: F_T and L_T are its combinations with the
  // weights phi^2, phi_S phi_T, which turn any inf in it into inf or NaN (0 * inf). Summed
  // as a tree: a left-to-right chain of 30 additions was on the latency path.
  const Eigen::Vector3d FL = out.F_T_B + out.L_T_B;
  const double all = (out.q_S.sum() + out.q_T.sum()) + ((FL.x() + FL.y()) + FL.z());
  if (!std::isfinite(all)) detail::throw_nonfinite(r_ST_B, phi_S, phi_T, k_c_);
}

template <int NT, int NS>
Eigen::MatrixXd MsmInteraction<NT, NS>::elastance(const Eigen::Vector3d& r_ST_B) const {
  const Eigen::Index nS = servicer_.size(), nT = target_.size();
  Eigen::MatrixXd S(nS + nT, nS + nT);
  S.topLeftCorner(nS, nS) = S_SS_;
  S.bottomRightCorner(nT, nT) = detail::self_elastance(target_);
  for (Eigen::Index j = 0; j < nS; ++j)
    for (Eigen::Index i = 0; i < nT; ++i) {
      const double d = (target_.r_B().col(i) - r_ST_B - servicer_.r_B().col(j)).norm();
      S(nS + i, j) = S(j, nS + i) = 1.0 / d;
    }
  return S;
}

}  // namespace touchless
