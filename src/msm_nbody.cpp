// SPDX-License-Identifier: BSD-3-Clause
// The N-body MSM (include/touchless/msm_nbody.hpp, docs/basilisk.md §1).
#include "touchless/msm_nbody.hpp"

#include <Eigen/Cholesky>
#include <cmath>

namespace touchless {

namespace {

std::string craft_field(std::size_t c, const std::string& member) {
  return "craft[" + std::to_string(c) + "]." + member;
}

//! Pose, potential and sphere-set checks of one craft (the SphereSet constructor has
//! already checked radii and finiteness of its own positions).
void validate_craft(const MsmCraft& k, std::size_t c) {
  if (k.spheres.size() < 1) detail::fail(craft_field(c, "spheres.size"), 0, "need at least one sphere");
  detail::require_finite_vec(craft_field(c, "r_BN_N"), k.r_BN_N);
  detail::require_finite_vec(craft_field(c, "dcm_BN"), k.dcm_BN);
  // A rotation, not any matrix: the torque and positions assume [BN]^T = [BN]^-1.
  const double orth = (k.dcm_BN * k.dcm_BN.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (!(orth <= 1e-9))
    detail::fail(craft_field(c, "dcm_BN"), orth, "not orthonormal: max |[BN][BN]^T - I| must be <= 1e-9");
  const double det = k.dcm_BN.determinant();
  if (!(det > 0)) detail::fail(craft_field(c, "dcm_BN"), det, "determinant must be +1 (a rotation, not a reflection)");
  if (!(std::abs(k.phi_V) <= kPhiMaxAbs))
    detail::fail(craft_field(c, "phi_V"), k.phi_V, "must be finite with |phi| <= 1e9 V");
  detail::require_finite_vec(craft_field(c, "torque_point_B"), k.torque_point_B);
}

//! Validates every craft and returns the sphere centres in N, craft by craft; `first`
//! receives each craft's first sphere index (and the total at the end).
Eigen::Matrix3Xd inertial_centres(const std::vector<MsmCraft>& craft, std::vector<Eigen::Index>& first) {
  if (craft.empty()) detail::fail("craft.size", 0, "need at least one craft");
  first.assign(1, 0);
  for (std::size_t c = 0; c < craft.size(); ++c) {
    validate_craft(craft[c], c);
    first.push_back(first.back() + craft[c].spheres.size());
  }
  Eigen::Matrix3Xd r_N(3, first.back());
  for (std::size_t c = 0; c < craft.size(); ++c) {
    const MsmCraft& k = craft[c];
    // r_k_N = r_BN_N + [NB] r_SB_B, [NB] = [BN]^T
    r_N.middleCols(first[c], k.spheres.size()) =
        (k.dcm_BN.transpose() * k.spheres.r_B()).colwise() + k.r_BN_N;
  }
  if (!r_N.allFinite())  // finite inputs whose sum overflows
    detail::fail("craft.r_BN_N", r_N.cwiseAbs().maxCoeff(), "sphere centres leave the double range");
  return r_N;
}

//! The full elastance [1/m]; each craft's own block also factored alone, so that a bad
//! sphere set is named by its craft. Spheres of different craft must not touch.
Eigen::MatrixXd elastance(const std::vector<MsmCraft>& craft, const Eigen::Matrix3Xd& r_N,
                          const std::vector<Eigen::Index>& first, double rcond_min) {
  const Eigen::Index n = first.back();
  Eigen::MatrixXd E(n, n);
  for (std::size_t c = 0; c < craft.size(); ++c) {
    const Eigen::MatrixXd E_c = detail::self_elastance(craft[c].spheres);  // frame-free distances
    if (!E_c.allFinite())
      throw InvalidInput(craft_field(c, "spheres.positions"), "non-finite elastance",
                         "two spheres of craft " + std::to_string(c) + " share a centre");
    detail::factor_elastance(E_c, craft_field(c, "spheres.elastance.rcond"), rcond_min,
                             "the craft's own elastance is not positive definite or is ill-conditioned "
                             "(its spheres overlap too much); need rcond >= " + detail::to_str(rcond_min));
    E.block(first[c], first[c], E_c.rows(), E_c.cols()) = E_c;
  }
  for (std::size_t c = 0; c < craft.size(); ++c)
    for (std::size_t d = 0; d < c; ++d)
      for (Eigen::Index k = first[c]; k < first[c + 1]; ++k)
        for (Eigen::Index l = first[d]; l < first[d + 1]; ++l) {
          const double dist = (r_N.col(k) - r_N.col(l)).norm();
          const double touch = craft[c].spheres.radius()[k - first[c]] + craft[d].spheres.radius()[l - first[d]];
          if (!(dist > touch))
            throw InvalidInput(craft_field(c, "r_BN_N"), detail::to_str(craft[c].r_BN_N.transpose()),
                               "sphere " + std::to_string(k - first[c]) + " of craft " + std::to_string(c) +
                                   " touches or overlaps sphere " + std::to_string(l - first[d]) + " of craft " +
                                   std::to_string(d) + " (centre distance " + detail::to_str(dist) +
                                   " m <= " + detail::to_str(touch) + " m)");
          E(k, l) = E(l, k) = 1.0 / dist;
        }
  return E;
}

void validate_constants(double k_c, double rcond_min) {
  detail::require_positive("k_c", k_c);
  if (!std::isfinite(1.0 / k_c)) detail::fail("k_c", k_c, "too small: 1/k_c overflows");
  if (!(rcond_min >= 0.0 && rcond_min < 1.0)) detail::fail("rcond_min", rcond_min, "must be in [0, 1)");
}

}  // namespace

Eigen::MatrixXd msm_nbody_elastance(const std::vector<MsmCraft>& craft) {
  std::vector<Eigen::Index> first;
  const Eigen::Matrix3Xd r_N = inertial_centres(craft, first);
  return elastance(craft, r_N, first, 0.0);
}

MsmNBodyResult msm_nbody(const std::vector<MsmCraft>& craft, double k_c, double rcond_min) {
  validate_constants(k_c, rcond_min);
  std::vector<Eigen::Index> first;
  MsmNBodyResult out;
  out.r_SN_N = inertial_centres(craft, first);
  const Eigen::MatrixXd E = elastance(craft, out.r_SN_N, first, rcond_min);
  const Eigen::LLT<Eigen::MatrixXd> llt = detail::factor_elastance(
      E, "craft.elastance.rcond", rcond_min,
      "the elastance of all spheres is not positive definite or is ill-conditioned (spheres of "
      "different craft nearly touching); need rcond >= " + detail::to_str(rcond_min),
      &out.rcond);

  const Eigen::Index n = first.back();
  const std::size_t m = craft.size();
  Eigen::VectorXd phi(n);
  for (std::size_t c = 0; c < m; ++c) phi.segment(first[c], first[c + 1] - first[c]).setConstant(craft[c].phi_V);
  const Eigen::VectorXd q = llt.solve(phi) / k_c;  // k_c E q = phi  (eqs 1-2)

  out.q.resize(m);
  out.F_N.setZero(3, Eigen::Index(m));
  out.L_B.setZero(3, Eigen::Index(m));
  for (std::size_t c = 0; c < m; ++c) {
    const MsmCraft& k = craft[c];
    out.q[c] = q.segment(first[c], first[c + 1] - first[c]);
    for (Eigen::Index s = first[c]; s < first[c + 1]; ++s) {
      Eigen::Vector3d f_N = Eigen::Vector3d::Zero();  // [N] on sphere s from the other craft's spheres
      for (Eigen::Index l = 0; l < n; ++l) {
        if (l >= first[c] && l < first[c + 1]) continue;  // own spheres: internal forces cancel
        const Eigen::Vector3d d_N = out.r_SN_N.col(s) - out.r_SN_N.col(l);
        const double inv = E(s, l);  // 1/|d|, already computed
        f_N += (k_c * q[s] * q[l] * inv * inv * inv) * d_N;
      }
      out.F_N.col(Eigen::Index(c)) += f_N;
      out.L_B.col(Eigen::Index(c)) += (k.spheres.r_B().col(s - first[c]) - k.torque_point_B).cross(k.dcm_BN * f_N);
    }
  }
  if (!(out.F_N.allFinite() && out.L_B.allFinite() && q.allFinite()))
    throw NumericalError("N-body MSM result not finite (double overflow) with k_c = " + detail::to_str(k_c) +
                         ": radii, positions, potentials or k_c outside the range the model supports");
  return out;
}

}  // namespace touchless
