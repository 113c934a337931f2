// SPDX-License-Identifier: BSD-3-Clause
// Optimized relative orbit, docs/model.md §6, paper eq (18).
//
// J = sum_i -1000 ln(|r_i| - r* + 1) - 10 ln(|r_i . H_i| / (|r_i| |H_i|) + 1)      (18)
// is a reward to MAXIMISE subject to |r_i| >= r* (docs/model.md §6 FIX: the printed "cost" only
// agrees with the prose, smallest separation and r perpendicular to H, when maximised).
//
// Two facts shape the method:
// 1. r_i = M(t_i) X is linear in X (eq 12), so scaling X by k > 0 scales every |r_i| by k and
//    leaves every cosine in (18) unchanged. Scaling a feasible X down until min_i |r_i| = r*
//    raises (18) strictly, so the optimum lies on min_i |r_i| = r*, and the hard constraint
//    is met exactly by searching over rays: X = P(u) = u r* / min_i |M_i u|.
// 2. The 1000-weighted separation term dominates: the best orbits keep |r_i| = r* at every
//    sample (circularly projected orbits, B = sqrt(3) A, a curve of phases), and (18) falls
//    off that curve about 1e3-1e4 times faster than it varies along it. All 50 constraints
//    are active there at once. COBYLA on the constrained form and SLSQP/AUGLAG stall on
//    this sharp ridge at whatever phase they reach it (measured: none of 200 COBYLA starts
//    reached the best phase for the fig6 tumble). So each local solve is Nelder-Mead on the
//    ray parametrisation, in coordinates whitened by the Gauss-Newton matrix of the
//    separation residuals |r_i| - r* (stiff directions shrunk, ridge directions stretched),
//    restarted with a fresh metric from its own result until it stops improving.
#include "touchless/optimizer.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <limits>
#include <nlopt.hpp>
#include <random>
#include <stdexcept>
#include <vector>

#include "touchless/control.hpp"
#include "touchless/errors.hpp"

namespace touchless {

namespace {

using detail::fail;

using Matrix36 = Eigen::Matrix<double, 3, 6>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Matrix65 = Eigen::Matrix<double, 6, 5>;
using Vector5d = Eigen::Matrix<double, 5, 1>;

constexpr double kPi = 3.14159265358979323846;
constexpr double kWeightSeparation = 1000.0;  // eq (18)
constexpr double kWeightAngle = 10.0;         // eq (18)
// Relative margin above r* for projected points: keeps orbit_reward's |r_i| >= r* test true
// after rounding, at a cost of 1000 * 50 * 17.5e-12 ~ 1e-6 in J.
constexpr double kFeasibleMargin = 1e-12;
// Metric floor relative to the stiffest direction: ridge directions get up to 1/kMetricFloor
// longer steps. With the initial step below, the best of floors 0.1..0.001 and steps
// 0.01..0.2 r* measured on the fig6/fig8 tumbles (~90% of starts that reach the ridge then
// reach its best phase).
constexpr double kMetricFloor = 3e-2;
constexpr double kInitialStep = 0.2;  // Nelder-Mead initial step [r*] in whitened coordinates
constexpr int kMaxRounds = 50;  // metric refreshes per start (typically 3-8 are used)
constexpr double kInfeasible = -1e300;  // finite stand-in for -inf inside Nelder-Mead

void validate_settings(const OrbitOptimizerSettings& s) {
  // Field names as in validate(Scenario) (src/scenario.cpp), where these settings are `optimizer`.
  detail::require_positive("optimizer.r_star_m", s.r_star_m);
  if (!(s.upper_bound_m > s.r_star_m / 2) || !std::isfinite(s.upper_bound_m))
    fail("optimizer.upper_bound_m", s.upper_bound_m, "must be finite and > r_star_m / 2");
  if (s.samples < 3) fail("optimizer.samples", s.samples, "must be >= 3");
  if (s.starts < 1) fail("optimizer.starts", s.starts, "must be >= 1");
  detail::require_positive("optimizer.xtol_rel", s.xtol_rel);
  if (s.max_evals < 10) fail("optimizer.max_evals", s.max_evals, "must be >= 10");
}

void validate_problem(const Eigen::Vector3d& H_N, double n) {
  detail::require_finite_vec("H_N", H_N);
  if (!(H_N.norm() > 0)) fail("H_N.norm", H_N.norm(), "must be > 0: eq (18) needs a momentum direction");
  detail::require_positive("n_rad_s", n);
}

//! The sampled orbit of eq (18): r_i = M_i X (eq 12 at t_i) and the unit H_i in H.
struct SampledOrbit {
  std::vector<Matrix36> M;
  std::vector<Eigen::Vector3d> h;  // unit H_i = [HN](t_i) H_N / |H_N|
  double r_star;
  double upper;
  mutable long evaluations = 0;

  SampledOrbit(const Eigen::Vector3d& H_N, double n, const OrbitOptimizerSettings& s)
      : M(s.samples), h(s.samples), r_star(s.r_star_m), upper(s.upper_bound_m) {
    const double P = 2 * kPi / n;  // one orbit
    const Eigen::Vector3d H_hat = H_N.normalized();
    for (int i = 0; i < s.samples; ++i) {
      const double t = i * P / s.samples;
      const double c = std::cos(n * t), sn = std::sin(n * t);
      // Columns d r / d [A1, A2, x_off, y_off, B1, B2]: eq (12) exactly as lroe_to_rv.
      M[i] << c, -sn, 1, 0, 0, 0,                  //
          -2 * sn, -2 * c, -1.5 * n * t, 1, 0, 0,  //
          0, 0, 0, 0, c, -sn;
      h[i] = dcm_NH(n, t).transpose() * H_hat;  // [HN] = [NH]^T
    }
  }

  int size() const { return static_cast<int>(M.size()); }

  double min_separation(const Vector6d& X) const {
    double m = std::numeric_limits<double>::infinity();
    for (int i = 0; i < size(); ++i) m = std::min(m, (M[i] * X).norm());
    return m;
  }

  //! Eq (18); -inf where some |r_i| < r*.
  double reward(const Vector6d& X) const {
    ++evaluations;
    double J = 0;
    for (int i = 0; i < size(); ++i) {
      const Eigen::Vector3d r = M[i] * X;
      const double rn = r.norm();
      if (!(rn >= r_star)) return -std::numeric_limits<double>::infinity();
      J -= kWeightSeparation * std::log1p(rn - r_star) + kWeightAngle * std::log1p(std::abs(r.dot(h[i])) / rn);
    }
    return J;
  }

  //! The ray map P(u): the best point of u's ray, on min_i |r_i| = r* (1 + margin).
  Vector6d project(const Vector6d& u) const {
    const double m = min_separation(u);
    return m > 0 ? Vector6d(u * (r_star * (1 + kFeasibleMargin) / m)) : u;
  }

  bool feasible(const Vector6d& X) const {
    return (X.array() >= 0).all() && (X.array() <= upper).all() && min_separation(X) >= r_star;
  }

  //! Reward of the ray through u within the bounds (the search objective).
  double ray_reward(const Vector6d& u) const {
    const Vector6d X = project(u.cwiseMax(0.0).cwiseMin(upper));
    if (!feasible(X)) {
      ++evaluations;
      return kInfeasible;
    }
    return reward(X);
  }

  //! Search basis at X: 5 directions orthogonal to X (the ray direction is flat under P),
  //! whitened by the Gauss-Newton matrix sum_i D_i^T D_i, D_i = d|r_i|/dX.
  Matrix65 search_basis(const Vector6d& X) const {
    Matrix6d G = Matrix6d::Zero();
    for (int i = 0; i < size(); ++i) {
      const Eigen::Vector3d r = M[i] * X;
      const Eigen::Matrix<double, 1, 6> D = (r / r.norm()).transpose() * M[i];
      G += D.transpose() * D;
    }
    // Orthonormal complement of X: the last 5 columns of a full QR of X.
    const Matrix6d Q = Eigen::HouseholderQR<Vector6d>(X).householderQ() * Matrix6d::Identity();
    const Matrix65 C = Q.rightCols<5>();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 5, 5>> es(C.transpose() * G * C);
    const Vector5d s = es.eigenvalues().cwiseMax(0.0).cwiseSqrt();
    const double floor = kMetricFloor * std::max(s.maxCoeff(), 1e-300);
    // Unit step = the same first-order separation change in every stiff direction; ridge
    // directions (s ~ 0) get 1/kMetricFloor times longer steps.
    return C * es.eigenvectors() * (s.maxCoeff() / s.array().max(floor)).matrix().asDiagonal();
  }
};

//! Portable uniform [0, 1) from mt19937 (std::uniform_real_distribution is implementation-
//! defined, and the starts must be reproducible for a seed on any standard library).
double uniform01(std::mt19937& rng) { return (static_cast<double>(rng()) + 0.5) / 4294967296.0; }

struct Local {
  Vector6d X;
  double J;
};

//! One local solve from a feasible X0 (see the top of the file for the why).
Local local_solve(const SampledOrbit& orbit, const Vector6d& X0, const OrbitOptimizerSettings& s) {
  struct Round {
    const SampledOrbit* orbit;
    Vector6d Xc;
    Matrix65 T;
    Vector6d at(const double* y) const { return Xc + T * Eigen::Map<const Vector5d>(y); }
  };
  Local best{X0, orbit.reward(X0)};
  long budget = s.max_evals;
  for (int round = 0; round < kMaxRounds && budget > 0; ++round) {
    Round rd{&orbit, best.X, orbit.search_basis(best.X)};
    nlopt::opt opt(nlopt::LN_NELDERMEAD, 5);
    opt.set_max_objective(
        [](unsigned, const double* y, double*, void* data) {
          const auto* r = static_cast<const Round*>(data);
          return r->orbit->ray_reward(r->at(y));
        },
        &rd);
    // y is in metres along the stiffest direction; xtol_rel of the orbit size.
    opt.set_xtol_abs(s.xtol_rel * s.r_star_m);
    opt.set_maxeval(static_cast<int>(budget));
    opt.set_initial_step(kInitialStep * s.r_star_m);
    std::vector<double> y(5, 0.0);
    double f = 0;
    const long e0 = orbit.evaluations;
    try {
      opt.optimize(y, f);
    } catch (const nlopt::roundoff_limited&) {
      // y holds the best point found; it is checked below like any other.
    } catch (const std::runtime_error&) {
      break;  // keep the best so far
    }
    budget -= orbit.evaluations - e0;
    const Vector6d X = orbit.project(rd.at(y.data()).cwiseMax(0.0).cwiseMin(s.upper_bound_m));
    if (!orbit.feasible(X)) break;
    const double J = orbit.reward(X);
    if (!(J > best.J + 1e-12 * std::abs(best.J))) break;  // a fresh metric found nothing better
    best = {X, J};
  }
  return best;
}

}  // namespace

double orbit_reward(const Vector6d& X_m, const Eigen::Vector3d& H_N, double n_rad_s,
                    const OrbitOptimizerSettings& settings) {
  validate_settings(settings);
  validate_problem(H_N, n_rad_s);
  detail::require_finite_vec("X_m", X_m);
  return SampledOrbit(H_N, n_rad_s, settings).reward(X_m);
}

OrbitOptimum optimize_orbit(const Eigen::Vector3d& H_N, double n_rad_s, const OrbitOptimizerSettings& settings) {
  validate_settings(settings);
  validate_problem(H_N, n_rad_s);
  const SampledOrbit orbit(H_N, n_rad_s, settings);

  // Starts: docs/model.md §6's good start, the circularly projected orbit A1 = r*/2, B1 = sqrt(3) A1
  // with |r| = r* (projected so rounding leaves it feasible), then seeded random rays of the
  // positive orthant, each projected onto min |r_i| = r*. Draws outside the bounds after
  // projection are redrawn; the good start is skipped if the bounds exclude it.
  std::vector<Vector6d> starts;
  Vector6d good = Vector6d::Zero();
  good[0] = settings.r_star_m / 2;
  good[4] = std::sqrt(3.0) * good[0];
  good = orbit.project(good);
  if (orbit.feasible(good)) starts.push_back(good);
  std::mt19937 rng(settings.seed);
  const long max_draws = 1000L * settings.starts;
  for (long draw = 0; static_cast<int>(starts.size()) < settings.starts && draw < max_draws; ++draw) {
    Vector6d u;
    for (int k = 0; k < 6; ++k) u[k] = settings.upper_bound_m * uniform01(rng);
    const Vector6d X = orbit.project(u);
    if (orbit.feasible(X)) starts.push_back(X);
  }
  if (starts.empty())
    fail("optimizer.upper_bound_m", settings.upper_bound_m,
         "admits no orbit with min |r_i| >= r_star_m inside [0, upper_bound_m]^6");

  OrbitOptimum best;
  best.J = -std::numeric_limits<double>::infinity();
  for (const Vector6d& X0 : starts) {
    const Local l = local_solve(orbit, X0, settings);
    if (l.J > best.J) {
      best.X_r_m = l.X;
      best.J = l.J;
    }
  }
  best.min_separation_m = orbit.min_separation(best.X_r_m);
  best.starts = static_cast<int>(starts.size());
  best.evaluations = static_cast<int>(std::min<long>(orbit.evaluations, std::numeric_limits<int>::max()));
  return best;
}

}  // namespace touchless
