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

}  // namespace detail

template <int NT, int NS>
MsmInteraction<NT, NS>::MsmInteraction(const SphereSet<NT>& target, const SphereSet<NS>& servicer,
                                       double k_c, double rcond_min)
    : target_(target), servicer_(servicer), k_c_(k_c), rcond_min_(rcond_min) {
  detail::require_positive("k_c", k_c);
  if (!(rcond_min >= 0.0 && rcond_min < 1.0)) detail::fail("rcond_min", rcond_min, "must be in [0, 1)");
  if (target.size() < 1) detail::fail("target.size", 0, "need at least one target sphere");
  if (servicer.size() < 1) detail::fail("servicer.size", 0, "need at least one servicer sphere");

  const MatTT S_TT = detail::self_elastance(target_);
  if (!S_TT.allFinite())
    throw InvalidInput("target.elastance", "non-finite", "two target spheres share a centre");
  Eigen::LLT<MatTT> llt(S_TT);
  rcond_TT_ = llt.info() == Eigen::Success ? llt.rcond() : 0.0;
  if (llt.info() != Eigen::Success || !(rcond_TT_ >= rcond_min_))
    detail::fail("target.elastance.rcond", rcond_TT_,
                 "target elastance S_TT is not positive definite or is ill-conditioned "
                 "(spheres overlap too much); need rcond >= " + detail::to_str(rcond_min_));
  M_ = llt.solve(MatTT::Identity(S_TT.rows(), S_TT.cols()));
  w_ = M_ * VectorN<NT>::Ones(S_TT.rows());

  S_SS_ = detail::self_elastance(servicer_);
  if (!S_SS_.allFinite())
    throw InvalidInput("servicer.elastance", "non-finite", "two servicer spheres share a centre");
  Eigen::LLT<MatSS> llt_s(S_SS_);
  if (llt_s.info() != Eigen::Success || !(llt_s.rcond() >= rcond_min_))
    detail::fail("servicer.elastance.rcond", llt_s.info() == Eigen::Success ? llt_s.rcond() : 0.0,
                 "servicer elastance is not positive definite or is ill-conditioned");
  C_.resize(target_.size(), servicer_.size());
  G_.resize(target_.size(), servicer_.size());
}

template <int NT, int NS>
void MsmInteraction<NT, NS>::evaluate(const Eigen::Vector3d& r_ST_B, double phi_S, double phi_T,
                                      Result& out) const {
  if (!r_ST_B.allFinite()) {
    detail::require_finite_vec("r_ST_B", r_ST_B);
  }
  if (!std::isfinite(phi_S)) detail::fail("phi_S", phi_S, "must be finite");
  if (!std::isfinite(phi_T)) detail::fail("phi_T", phi_T, "must be finite");
  const auto& rho = target_.r_B();
  const auto& R_T = target_.radius();
  const auto& R_S = servicer_.radius();
  const Eigen::Index nT = rho.cols(), nS = servicer_.size();

  // Coupling block S_TS: independent sqrt per pair (short dependency chains).
  for (Eigen::Index j = 0; j < nS; ++j) {
    const Eigen::Vector3d p_j = r_ST_B + servicer_.r_B().col(j);
    for (Eigen::Index i = 0; i < nT; ++i) {
      const double d2 = (rho.col(i) - p_j).squaredNorm();
      const double touch = R_T[i] + R_S[j];
      if (!(d2 > touch * touch))
        throw InvalidInput("r_ST_B", detail::to_str(r_ST_B.transpose()),
                           "servicer sphere " + std::to_string(j) + " overlaps target sphere " +
                               std::to_string(i) + " (centre distance " + detail::to_str(std::sqrt(d2)) +
                               " m <= " + detail::to_str(touch) + " m)");
      C_(i, j) = 1.0 / std::sqrt(d2);
    }
  }
  G_.noalias() = M_ * C_;

  // Block elimination through the Schur complement Sigma = S_SS - C^T G.
  //   x_a = S^-1 [1; 0]:  Sigma xa_S = 1,        xa_T = -G xa_S
  //   x_b = S^-1 [0; 1]:  Sigma xb_S = -C^T w,   xb_T = w - G xb_S
  // charges q = (phi_S x_a + phi_T x_b) / k_c.
  VectorN<NS> xa_S, xb_S;
  if constexpr (NS == 1) {
    const double sigma = S_SS_(0, 0) - C_.col(0).dot(G_.col(0));
    out.pivot_ratio = sigma * R_S[0];
    if (!(out.pivot_ratio > rcond_min_))
      throw NumericalError("MSM elastance ill-conditioned at r_ST_B = [" +
                           detail::to_str(r_ST_B.transpose()) + "] m: Schur pivot ratio " +
                           detail::to_str(out.pivot_ratio) + " <= rcond_min " + detail::to_str(rcond_min_));
    const double inv_sigma = 1.0 / sigma;
    xa_S(0) = inv_sigma;
    xb_S(0) = -C_.col(0).dot(w_) * inv_sigma;
  } else {
    const MatSS Sigma = S_SS_ - C_.transpose() * G_;
    const Eigen::LLT<MatSS> llt(Sigma);
    double ratio = 0;
    if (llt.info() == Eigen::Success) {
      const auto Ld = llt.matrixLLT().diagonal();
      ratio = (Ld.array().square() * R_S.array()).minCoeff();
    }
    out.pivot_ratio = ratio;
    if (!(ratio > rcond_min_))
      throw NumericalError("MSM elastance ill-conditioned at r_ST_B = [" +
                           detail::to_str(r_ST_B.transpose()) + "] m: Schur pivot ratio " +
                           detail::to_str(ratio) + " <= rcond_min " + detail::to_str(rcond_min_));
    xa_S = llt.solve(VectorN<NS>::Ones(nS));
    xb_S = llt.solve(-C_.transpose() * w_);
  }

  const double inv_k = 1.0 / k_c_;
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
  out.F_T_B = out.force_target(phi_S, phi_T);
  out.L_T_B = out.torque(phi_S, phi_T);
  out.F_S_B = -out.F_T_B;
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
