// SPDX-License-Identifier: BSD-3-Clause
// libFuzzer target: MsmInteraction for fixed (1, 2, 3) and dynamic target sizes (and a
// dynamic servicer) from raw bytes: radii, positions, potentials, k_c, rcond_min.
// Whenever no exception is thrown: charges, forces and torques finite; F_S = -F_T;
// k_c S q = phi (the charges solve eq 3); the force and torque equal the Coulomb sums
// over the charges, F_T = sum F_i and L = sum rho_i x F_i (eq 4). Only InvalidInput and
// NumericalError may be thrown.
#include <cmath>

#include "fuzz_common.hpp"
#include "touchless/msm.hpp"

using namespace touchless;
using touchless::fuzz::value;
using touchless::fuzz::violated;

namespace {

template <int N>
SphereSet<N> spheres(FuzzedDataProvider& p, int n, double spread) {
  VectorN<N> R(n);
  Positions<N> r(3, n);
  for (int i = 0; i < n; ++i) {
    R[i] = value(p, 1e-3, 5.0);
    for (int a = 0; a < 3; ++a) r(a, i) = value(p, -spread, spread);
  }
  return SphereSet<N>(R, r);
}

template <int NT, int NS>
void check(const MsmInteraction<NT, NS>& msm, const Eigen::Vector3d& r_ST, double phi_S, double phi_T,
           const MsmResult<NT, NS>& out) {
  const auto finite = [](const auto& v) { return v.allFinite(); };
  // On a violation the case is printed first (the numbers are what a regression test needs).
  const auto describe = [&] {
    std::fprintf(stderr, "k_c %.17g rcond_min %.17g phi_S %.17g phi_T %.17g r_ST [%.17g %.17g %.17g]\n", msm.k_c(),
                 msm.rcond_min(), phi_S, phi_T, r_ST.x(), r_ST.y(), r_ST.z());
    for (Eigen::Index i = 0; i < msm.target().size(); ++i)
      std::fprintf(stderr, "target %ld: R %.17g at [%.17g %.17g %.17g] q %.17g\n", long(i), msm.target().radius()[i],
                   msm.target().r_B()(0, i), msm.target().r_B()(1, i), msm.target().r_B()(2, i), out.q_T[i]);
    for (Eigen::Index j = 0; j < msm.servicer().size(); ++j)
      std::fprintf(stderr, "servicer %ld: R %.17g at [%.17g %.17g %.17g] q %.17g\n", long(j),
                   msm.servicer().radius()[j], msm.servicer().r_B()(0, j), msm.servicer().r_B()(1, j),
                   msm.servicer().r_B()(2, j), out.q_S[j]);
    std::fprintf(stderr, "pivot_ratio %.17g\n", out.pivot_ratio);
  };
  const auto violated = [&](const char* what, double a = 0, double b = 0) {
    describe();
    fuzz::violated(what, a, b);
  };
  if (!finite(out.q_S) || !finite(out.q_T)) violated("charges finite");
  if (!finite(out.F_T_B) || !finite(out.L_T_B) || !finite(out.F_S_B)) violated("force/torque finite");
  if (!finite(out.L_SS_B) || !finite(out.L_ST_B) || !finite(out.L_TT_B) || !finite(out.F_SS_B) ||
      !finite(out.F_ST_B) || !finite(out.F_TT_B))
    violated("decomposition finite");
  if ((out.F_S_B + out.F_T_B).norm() > 1e-12 * out.F_T_B.norm()) violated("F_S = -F_T", out.F_S_B.x(), out.F_T_B.x());

  const auto& T = msm.target();
  const auto& S = msm.servicer();
  // The accuracy checks below hold where no intermediate product under- or overflows and
  // positions are not rounded away: scales within 1e+-20 (radii, |positions|, k_c, nonzero
  // potentials). Outside (denormal potentials with 1e-148 m radii and k_c = 1e-200, or
  // 1e83 m spheres) only the checks above apply: the engine accepts such inputs and may
  // return an underflowed 0 for a 1e-270 C charge, or a force rounded to nothing.
  const auto sane = [](double v) { return v == 0 || (std::abs(v) >= 1e-20 && std::abs(v) <= 1e20); };
  bool in_range = sane(msm.k_c()) && msm.k_c() != 0 && sane(phi_S) && sane(phi_T) && sane(r_ST.norm());
  for (Eigen::Index i = 0; i < T.size(); ++i) in_range = in_range && sane(T.radius()[i]) && sane(T.r_B().col(i).norm());
  for (Eigen::Index j = 0; j < S.size(); ++j) in_range = in_range && sane(S.radius()[j]) && sane(S.r_B().col(j).norm());
  if (!in_range) return;
  const double k = msm.k_c();
  const Eigen::Index nT = T.size(), nS = S.size();
  // Sphere centres in B: servicer spheres at r_ST + s_j, target spheres at rho_i.
  Eigen::Matrix3Xd pS = S.r_B();
  pS.colwise() += r_ST;
  // Charges solve k S q = phi (eq 3) to a normwise backward-stable residual:
  // |k S q - phi|_inf <= tol (|k S|_inf |q|_inf + |phi|_inf). (Row by row is not guaranteed:
  // a 1e-277 C charge next to 1e148 C ones may come out as 0.)
  double res = 0, KS = 0, qmax = 0;
  for (Eigen::Index a = 0; a < nS + nT; ++a) {
    const Eigen::Vector3d pa = a < nS ? Eigen::Vector3d(pS.col(a)) : Eigen::Vector3d(T.r_B().col(a - nS));
    const double Ra = a < nS ? S.radius()[a] : T.radius()[a - nS];
    double sum = 0, row = 0;
    for (Eigen::Index b = 0; b < nS + nT; ++b) {
      const Eigen::Vector3d pb = b < nS ? Eigen::Vector3d(pS.col(b)) : Eigen::Vector3d(T.r_B().col(b - nS));
      const double qb = b < nS ? out.q_S[b] : out.q_T[b - nS];
      // Within a body from its own offsets (|r_ST| = 1e45 m would round them away).
      const Eigen::Vector3d dab = a < nS && b < nS ? Eigen::Vector3d(S.r_B().col(a) - S.r_B().col(b))
                                  : a >= nS && b >= nS ? Eigen::Vector3d(T.r_B().col(a - nS) - T.r_B().col(b - nS))
                                                       : Eigen::Vector3d(pa - pb);
      const double s = a == b ? 1.0 / Ra : 1.0 / dab.norm();
      sum += k * s * qb;
      row += std::abs(k * s);
    }
    res = std::max(res, std::abs(sum - (a < nS ? phi_S : phi_T)));
    KS = std::max(KS, row);
    qmax = std::max(qmax, std::abs(a < nS ? out.q_S[a] : out.q_T[a - nS]));
  }
  // Charges are representable to about 1e-300 C absolute only (phi = 1e-315 V gives q = 0).
  const double scale = KS * (qmax + 1e-300) + std::max(std::abs(phi_S), std::abs(phi_T));
  const double worst = scale > 0 ? res / scale : 0;
  // The Schur elimination is guarded by rcond_min: the residual may grow by 1/pivot.
  const double tol = 1e-10 / std::max(out.pivot_ratio, 1e-6);
  if (worst > tol) violated("k S q = phi", worst, tol);
  // Coulomb forces of the servicer charges on each target sphere (intra-target forces
  // cancel in the total force and torque).
  Eigen::Vector3d F = Eigen::Vector3d::Zero(), L = Eigen::Vector3d::Zero();
  double Fmag = 0, Lmag = 0;
  for (Eigen::Index i = 0; i < nT; ++i) {
    const Eigen::Vector3d rho = T.r_B().col(i);
    Eigen::Vector3d Fi = Eigen::Vector3d::Zero();
    for (Eigen::Index j = 0; j < nS; ++j) {
      const Eigen::Vector3d d = rho - pS.col(j);
      Fi += k * out.q_T[i] * out.q_S[j] * d / std::pow(d.norm(), 3);
    }
    F += Fi;
    L += rho.cross(Fi);
    Fmag += Fi.norm();
    Lmag += rho.norm() * Fi.norm();
  }
  // Decomposition terms cancel in phi^2 sums: the tolerance scales with their magnitudes.
  const double Fscale = Fmag + phi_S * phi_S * out.F_SS_B.norm() + std::abs(phi_S * phi_T) * out.F_ST_B.norm() +
                        phi_T * phi_T * out.F_TT_B.norm();
  const double Lscale = Lmag + phi_S * phi_S * out.L_SS_B.norm() + std::abs(phi_S * phi_T) * out.L_ST_B.norm() +
                        phi_T * phi_T * out.L_TT_B.norm();
  if ((F - out.F_T_B).norm() > tol * 1e2 * Fscale + 1e-300) violated("F_T = sum F_i", (F - out.F_T_B).norm(), Fscale);
  if ((L - out.L_T_B).norm() > tol * 1e2 * Lscale + 1e-300)
    violated("L = sum rho x F", (L - out.L_T_B).norm(), Lscale);
}

template <int NT, int NS>
void run(FuzzedDataProvider& p, int nT, int nS) {
  const double spread = p.ConsumeBool() ? 20.0 : 3.0;
  const SphereSet<NT> target = spheres<NT>(p, nT, spread);
  const SphereSet<NS> servicer = spheres<NS>(p, nS, 1.0);
  const double k_c = p.ConsumeBool() ? kCoulomb : value(p, 1e6, 1e12);
  const double rcond_min = p.ConsumeBool() ? kRcondMin : value(p, 0.0, 0.5);
  const MsmInteraction<NT, NS> msm(target, servicer, k_c, rcond_min);
  typename MsmInteraction<NT, NS>::Result out;
  msm.resize(out);
  const int evaluations = 1 + p.ConsumeIntegral<unsigned char>() % 4;  // the scratch is reused
  for (int e = 0; e < evaluations && p.remaining_bytes() > 0; ++e) {
    Eigen::Vector3d r;
    for (int a = 0; a < 3; ++a) r[a] = value(p, -40.0, 40.0);
    const double phi_S = value(p, -1e5, 1e5), phi_T = value(p, -1e5, 1e5);
    try {
      msm.evaluate(r, phi_S, phi_T, out);
    } catch (const InvalidInput&) {
      continue;
    } catch (const NumericalError&) {
      continue;
    }
    check(msm, r, phi_S, phi_T, out);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  FuzzedDataProvider p(data, size);
  const unsigned kind = p.ConsumeIntegral<unsigned char>() % 5;
  try {
    switch (kind) {
      case 0: run<1, 1>(p, 1, 1); break;
      case 1: run<2, 1>(p, 2, 1); break;
      case 2: run<3, 1>(p, 3, 1); break;
      case 3: run<Eigen::Dynamic, 1>(p, 1 + p.ConsumeIntegral<unsigned char>() % 16, 1); break;
      default:
        run<Eigen::Dynamic, Eigen::Dynamic>(p, 1 + p.ConsumeIntegral<unsigned char>() % 8,
                                            1 + p.ConsumeIntegral<unsigned char>() % 3);
    }
  } catch (const InvalidInput&) {
  } catch (const NumericalError&) {
  } catch (const std::exception& e) {
    std::fprintf(stderr, "unexpected exception type: %s\n", e.what());
    std::abort();
  } catch (...) {
    std::fprintf(stderr, "unexpected non-std exception\n");
    std::abort();
  }
  return 0;
}
