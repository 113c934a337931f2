// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Straightforward full-system MSM solvers for comparison with the Schur-complement path of
// MsmInteraction (docs/model.md §2): build the whole (n+1) x (n+1) elastance every evaluation
// (the constant target block copied from a precomputed matrix) and factor it with
// Eigen::LLT, Eigen::PartialPivLU or an explicit inverse. Same checks as the engine
// (finite input, overlap, a pivot-ratio conditioning guard) and the same outputs (charges,
// F, L and the SS/ST/TT decomposition), written into a preallocated MsmResult.
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/LU>
#include <cmath>

#include "touchless/msm.hpp"
#include "touchless/tabulated.hpp"

namespace touchless::bench {

enum class Solve { LLT, LU, Inverse };

template <int NT>
class FullMsm {
 public:
  static constexpr int NA = NT == Eigen::Dynamic ? Eigen::Dynamic : NT + 1;
  using MatA = Eigen::Matrix<double, NA, NA>;
  using VecA = Eigen::Matrix<double, NA, 1>;
  using Result = MsmResult<NT, 1>;

  FullMsm(const SphereSet<NT>& target, const SphereSet<1>& servicer, double k_c = kCoulomb,
          double rcond_min = kRcondMin)
      : rho_(target.r_B()), R_T_(target.radius()), R_S_(servicer.radius()[0]), k_c_(k_c), rcond_min_(rcond_min) {
    const Eigen::Index n = target.size();
    S_.resize(n + 1, n + 1);
    S_.setZero();
    S_(0, 0) = 1.0 / R_S_;
    S_.bottomRightCorner(n, n) = detail::self_elastance(target);
    diag_ = S_.diagonal();
    e0_ = VecA::Zero(n + 1);
    e0_[0] = 1.0;
    e1_ = VecA::Ones(n + 1) - e0_;
  }

  void resize(Result& out) const {
    out.q_S.resize(1);
    out.q_T.resize(rho_.cols());
  }

  template <Solve How>
  void evaluate(const Eigen::Vector3d& r, double phi_S, double phi_T, Result& out) const {
    if (!r.allFinite()) detail::require_finite_vec("r_ST_B", r);
    if (!std::isfinite(phi_S)) detail::fail("phi_S", phi_S, "must be finite");
    if (!std::isfinite(phi_T)) detail::fail("phi_T", phi_T, "must be finite");
    const Eigen::Index n = rho_.cols();
    for (Eigen::Index i = 0; i < n; ++i) {
      const double d2 = (rho_.col(i) - r).squaredNorm();
      const double touch = R_T_[i] + R_S_;
      if (!(d2 > touch * touch)) detail::fail("r_ST_B", std::sqrt(d2), "servicer overlaps a target sphere");
      S_(0, 1 + i) = S_(1 + i, 0) = 1.0 / std::sqrt(d2);
    }
    VecA xa, xb;
    double ratio = 0;
    if constexpr (How == Solve::LLT) {
      const Eigen::LLT<MatA> llt(S_);
      if (llt.info() == Eigen::Success)
        ratio = (llt.matrixLLT().diagonal().array().square() / diag_.array()).minCoeff();
      check(ratio);
      xa = llt.solve(e0_);
      xb = llt.solve(e1_);
    } else if constexpr (How == Solve::LU) {
      const Eigen::PartialPivLU<MatA> lu(S_);
      // |U_kk| against the largest diagonal entry: a cheap pivot guard (rows are permuted).
      ratio = lu.matrixLU().diagonal().cwiseAbs().minCoeff() / diag_.maxCoeff();
      check(ratio);
      xa = lu.solve(e0_);
      xb = lu.solve(e1_);
    } else {
      const MatA Sinv = S_.inverse();
      // (S^-1)_00 = 1 / Schur pivot of the servicer sphere: the engine's own guard.
      ratio = 1.0 / (Sinv(0, 0) * diag_[0]);
      check(ratio);
      xa = Sinv.col(0);
      xb = Sinv.rowwise().sum() - xa;
    }
    out.pivot_ratio = ratio;

    const double inv_k = 1.0 / k_c_;
    out.q_S[0] = (phi_S * xa[0] + phi_T * xb[0]) * inv_k;
    out.q_T = (phi_S * xa.tail(n) + phi_T * xb.tail(n)) * inv_k;
    Eigen::Vector3d F_SS = Eigen::Vector3d::Zero(), F_ST = F_SS, F_TT = F_SS, L_SS = F_SS, L_ST = F_SS,
                    L_TT = F_SS;
    for (Eigen::Index i = 0; i < n; ++i) {
      const Eigen::Vector3d d = rho_.col(i) - r;
      const double c = S_(0, 1 + i);
      const Eigen::Vector3d f = d * (c * c * c * inv_k);
      const Eigen::Vector3d f_SS = (xa[0] * xa[1 + i]) * f;
      const Eigen::Vector3d f_ST = (xa[0] * xb[1 + i] + xb[0] * xa[1 + i]) * f;
      const Eigen::Vector3d f_TT = (xb[0] * xb[1 + i]) * f;
      const Eigen::Vector3d rho_i = rho_.col(i);
      F_SS += f_SS;
      F_ST += f_ST;
      F_TT += f_TT;
      L_SS += rho_i.cross(f_SS);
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

 private:
  void check(double ratio) const {
    if (!(ratio > rcond_min_)) throw NumericalError("full MSM elastance ill-conditioned");
  }

  Positions<NT> rho_;
  VectorN<NT> R_T_;
  double R_S_, k_c_, rcond_min_;
  mutable MatA S_;
  VecA diag_, e0_, e1_;
};

//! The floor of the Schur path for what the reference simulator's update computes: charges,
//! F and L only, no SS/ST/TT decomposition (1 servicer sphere, 3 target spheres; the same
//! input, overlap, pivot and finiteness checks). Measures how much of an evaluation is the
//! decomposition and how much the dependent chain sqrt -> 1/d -> M c -> sigma -> 1/sigma.
class TotalsOnlyMsm3 {
 public:
  struct Result {
    Eigen::Vector3d F_T_B, L_T_B, F_S_B, q_T;
    double q_S = 0;
  };
  TotalsOnlyMsm3(const SphereSet<3>& target, const SphereSet<1>& servicer, double k_c = kCoulomb,
                 double rcond_min = kRcondMin)
      : rho_(target.r_B()), R_T_(target.radius()), R_S_(servicer.radius()[0]), inv_k_(1.0 / k_c), rcond_min_(rcond_min) {
    M_ = detail::self_elastance(target).inverse();
    w_ = M_ * Eigen::Vector3d::Ones();
  }
  void evaluate(const Eigen::Vector3d& r_ST_B, double phi_S, double phi_T, Result& o) const {
    if (!(r_ST_B.allFinite() && std::abs(phi_S) <= kPhiMaxAbs && std::abs(phi_T) <= kPhiMaxAbs))
      throw InvalidInput("r_ST_B, phi", "non-finite", "bad input");
    Eigen::Vector3d c;
    bool overlap = false;
    for (int i = 0; i < 3; ++i) {
      const double d2 = (rho_.col(i) - r_ST_B).squaredNorm(), t = R_T_[i] + R_S_;
      overlap |= !(d2 > t * t);
      c[i] = d2;
    }
    if (overlap) throw InvalidInput("r_ST_B", "overlap", "servicer overlaps the target");
    for (int i = 0; i < 3; ++i) c[i] = 1.0 / std::sqrt(c[i]);
    const Eigen::Vector3d g = M_ * c;
    const double sigma = 1.0 / R_S_ - c.dot(g), u = c.dot(w_);
    if (!(sigma * R_S_ > rcond_min_)) throw NumericalError("ill-conditioned");
    // k q_S = x_S, k q_i = x_i = phi_T w_i - g_i x_S; F_T = (x_S / k) sum x_i c_i^3 d_i.
    const double x_S = (phi_S - phi_T * u) / sigma;
    const Eigen::Vector3d x = phi_T * w_ - g * x_S;
    Eigen::Vector3d A = Eigen::Vector3d::Zero(), P = A;
    for (int i = 0; i < 3; ++i) {
      const double a = x[i] * c[i] * c[i] * c[i];
      A += a * (rho_.col(i) - r_ST_B);
      P += a * rho_.col(i);
    }
    o.q_S = x_S * inv_k_;
    o.q_T = x * inv_k_;
    o.F_T_B = o.q_S * A;
    o.L_T_B = o.q_S * r_ST_B.cross(P);  // rho_i x (rho_i - p) = p x rho_i
    o.F_S_B = -o.F_T_B;
    const Eigen::Vector3d FL = o.F_T_B + o.L_T_B;
    if (!std::isfinite((o.q_S + o.q_T.sum()) + ((FL.x() + FL.y()) + FL.z()))) throw NumericalError("not finite");
  }

 private:
  Eigen::Matrix3d rho_, M_;
  Eigen::Vector3d R_T_, w_;
  double R_S_, inv_k_, rcond_min_;
};

//! The tabulated interaction's evaluation on the double node values (TableData::values), as
//! the engine did before it read a single-precision copy: the same face, stencil and weights
//! (tabulated.cpp), double throughout. For BM_Tabulated_f64.
// The engine's stencil sum in double, compiled twice like the engine's (AVX2 and portable).
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(__SANITIZE_ADDRESS__)
__attribute__((target_clones("avx2", "default")))
#endif
static void double_stencil(const double* base, long step_a, long step_b, const double* wa, const double* wb,
                           const double* wr, double* acc) {
  for (int k = 0; k < kTableStride; ++k) acc[k] = 0.0;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      const double* p = base + i * step_a + j * step_b;
      const double w = wa[i] * wb[j];
      for (int k = 0; k < kTableStride; ++k)
        acc[k] += w * (wr[0] * p[k] + wr[1] * p[k + kTableStride] + wr[2] * p[k + 2 * kTableStride] +
                       wr[3] * p[k + 3 * kTableStride]);
    }
}

class DoubleTable {
 public:
  using Result = TabulatedResult;
  explicit DoubleTable(std::shared_ptr<const TableData> t) : t_(std::move(t)) {}
  void evaluate(const Eigen::Vector3d& r, double phi_S, double phi_T, Result& out) const {
    double c[kTableStride];
    coefficients(r, c);
    out.set(c, phi_S, phi_T);
  }
  void coefficients(const Eigen::Vector3d& r, double* out) const {
    const TableData& t = *t_;
    const TableGrid& g = t.grid;
    const double r2 = r.squaredNorm();
    if (!(r2 >= g.r_min_m * g.r_min_m && r2 <= g.r_max_m * g.r_max_m))
      throw InvalidInput("r_ST_B", detail::to_str(r.transpose()), "outside the table");
    constexpr double kQuarterPi = 0.78539816339744831, kHalfPi = 1.5707963267948966;
    const double inv_h = g.n_face / kHalfPi, s_min = g.s_min(), inv_k = g.n_radial / (1.0 - s_min);
    const Eigen::Vector3d a = r.cwiseAbs();
    int ax = 0;
    if (a[1] > a[ax]) ax = 1;
    if (a[2] > a[ax]) ax = 2;
    const int face = 2 * ax + (r[ax] < 0 ? 1 : 0), b = (ax + 1) % 3, c = (ax + 2) % 3;
    const double inv = 1.0 / a[ax], rn = std::sqrt(r2), u = g.r_min_m / rn;
    const double s = (g.r_min_m - g.focus_m()) / (rn - g.focus_m());
    const double ta = (std::atan(r[b] * inv) + kQuarterPi) * inv_h, tb = (std::atan(r[c] * inv) + kQuarterPi) * inv_h;
    const int ia = std::min(std::max(int(ta), 0), g.n_face - 1), ib = std::min(std::max(int(tb), 0), g.n_face - 1);
    const double tr = (s - s_min) * inv_k;
    const int ir = std::min(std::max(std::min(std::max(int(tr), 0), g.n_radial - 1) - 1, 0), g.n_radial - 3);
    double wa[4], wb[4], wr[4];
    lagrange4(ta - ia + 1, wa);
    lagrange4(tb - ib + 1, wb);
    lagrange4(tr - ir, wr);
    const long step_b = long(g.nr()) * kTableStride, step_a = long(g.na()) * step_b;
    double acc[kTableStride];
    double_stencil(t.values.data() + t.index(face, ia, ib, ir), step_a, step_b, wa, wb, wr, acc);
    for (int k = 0; k < 18; ++k) out[k] = acc[k] * u * u;
    out[TableChannel::C_SS] = acc[TableChannel::C_SS];
    out[TableChannel::C_ST] = acc[TableChannel::C_ST] * u;
    out[TableChannel::C_TT] = acc[TableChannel::C_TT];
  }

 private:
  static void lagrange4(double t, double* w) {
    const double t1 = t - 1, t2 = t - 2, t3 = t - 3;
    w[0] = -t1 * t2 * t3 * (1.0 / 6.0);
    w[1] = t * t2 * t3 * 0.5;
    w[2] = -t * t1 * t3 * 0.5;
    w[3] = t * t1 * t2 * (1.0 / 6.0);
  }
  std::shared_ptr<const TableData> t_;
};

}  // namespace touchless::bench
