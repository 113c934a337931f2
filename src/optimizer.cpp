// Optimized relative orbit, MODEL.md §6, paper eq (18).
//
// J = sum_i -1000 ln(|r_i| - r* + 1) - 10 ln(|r_i . H_i| / (|r_i| |H_i|) + 1) is a reward to
// MAXIMISE subject to |r_i| >= r* (MODEL.md §6 FIX: the printed "cost" only agrees with the
// prose, smallest separation and r perpendicular to H, when maximised).
//
// Structure used below: r_i = M(t_i) X is linear in X (eq 12), so scaling X by k > 0 scales
// every |r_i| by k and leaves every cosine unchanged. Scaling a feasible X down until
// min_i |r_i| = r* therefore raises (18) strictly: the optimum lies on min_i |r_i| = r*, and
// any X != 0 is made feasible (or projected onto that surface) by one scale factor.
#include "touchless/optimizer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlopt.hpp>
#include <random>
#include <stdexcept>
#include <vector>
#include <cstdio>
#include <string>
#include <cstdlib> // DBG

#include "touchless/control.hpp"
#include "touchless/errors.hpp"

namespace touchless {

namespace {

using detail::fail;

using Matrix36 = Eigen::Matrix<double, 3, 6>;

constexpr double kWeightSeparation = 1000.0;  // eq (18)
constexpr double kWeightAngle = 10.0;         // eq (18)
// Relative margin above r* for projected points: keeps orbit_reward's strict |r_i| >= r*
// test true after rounding, and costs 1000 * 50 * 17.5e-12 ~ 1e-6 in J.
constexpr double kFeasibleMargin = 1e-12;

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
  mutable long evaluations = 0;

  SampledOrbit(const Eigen::Vector3d& H_N, double n, const OrbitOptimizerSettings& s)
      : M(s.samples), h(s.samples), r_star(s.r_star_m) {
    const double P = 2 * M_PI / n;
    const Eigen::Vector3d H_hat = H_N.normalized();
    for (int i = 0; i < s.samples; ++i) {
      const double t = i * P / s.samples;
      const double c = std::cos(n * t), sn = std::sin(n * t);
      // Columns: d r / d [A1, A2, x_off, y_off, B1, B2], identical to lroe_to_rv (eq 12).
      M[i] << c, -sn, 1, 0, 0, 0,                  //
          -2 * sn, -2 * c, -1.5 * n * t, 1, 0, 0,  //
          0, 0, 0, 0, c, -sn;
      h[i] = dcm_NH(n, t).transpose() * H_hat;
    }
  }

  int size() const { return static_cast<int>(M.size()); }
  Eigen::Vector3d r(int i, const Vector6d& X) const { return M[i] * X; }

  double min_separation(const Vector6d& X) const {
    double m = std::numeric_limits<double>::infinity();
    for (int i = 0; i < size(); ++i) m = std::min(m, r(i, X).norm());
    return m;
  }

  //! Eq (18). With `extended`, the infeasible branch |r_i| < r* uses the C1 continuation
  //! ln(1 + d) -> d for d < 0, so the optimizer sees finite values and slopes there (the
  //! constraints keep it out); otherwise -inf, as orbit_reward specifies.
  double reward(const Vector6d& X, bool extended, double* grad = nullptr) const {
    ++evaluations;
    double J = 0;
    Vector6d g = Vector6d::Zero();
    for (int i = 0; i < size(); ++i) {
      const Eigen::Vector3d ri = r(i, X);
      const double rn = ri.norm();
      const double d = rn - r_star;
      if (d < 0 && !extended) return -std::numeric_limits<double>::infinity();
      J -= kWeightSeparation * (d >= 0 ? std::log1p(d) : d);
      if (!(rn > 0)) continue;  // r = 0 only on the (constrained-out) extension
      const double cs = ri.dot(h[i]) / rn;
      J -= kWeightAngle * std::log1p(std::abs(cs));
      if (grad) {
        const Eigen::Vector3d dr_dn = ri / rn;                          // d|r|/dr
        const Eigen::Vector3d dcos = (h[i] - cs * dr_dn) / rn;          // d cos/dr
        const double sg = cs > 0 ? 1.0 : (cs < 0 ? -1.0 : 0.0);         // |cos| kink: a subgradient
        const Eigen::Vector3d dJ_dr = -kWeightSeparation * (d >= 0 ? 1 / (1 + d) : 1.0) * dr_dn -
                                      kWeightAngle * sg / (1 + std::abs(cs)) * dcos;
        g += M[i].transpose() * dJ_dr;
      }
    }
    if (grad) std::copy(g.data(), g.data() + 6, grad);
    return J;
  }

  //! Scale X onto min_i |r_i| = r* (1 + margin): the best point on its ray (see top).
  Vector6d project(const Vector6d& X) const {
    const double m = min_separation(X);
    return m > 0 ? Vector6d(X * (r_star * (1 + kFeasibleMargin) / m)) : X;
  }
};

//! A point counts as feasible when it lies in the bounds and satisfies the hard constraint.
bool feasible(const SampledOrbit& orbit, const Vector6d& X, double ub) {
  return (X.array() >= 0).all() && (X.array() <= ub).all() && orbit.min_separation(X) >= orbit.r_star;
}

//! Portable uniform [0, 1) from mt19937 (std::uniform_real_distribution is implementation-
//! defined, and the starts must be reproducible for a seed on any standard library).
double uniform01(std::mt19937& rng) { return (static_cast<double>(rng()) + 0.5) / 4294967296.0; }

struct Local {
  Vector6d X;
  double J;
};

//! One local solve from a feasible X0. COBYLA (derivative-free, handles the 50 inequality
//! constraints |r_i| >= r* and the bounds directly, tolerant of the |cos| kinks of (18)).
Local local_solve(const SampledOrbit& orbit, const Vector6d& X0, const OrbitOptimizerSettings& s) {
  const char* alg = std::getenv("OPTALG");
  const bool slsqp = alg && std::string(alg) == "slsqp";
  const std::string a = alg ? alg : "";
  if (a == "bobyqa" || a == "nm" || a == "sbplx" || a == "pcobyla" || a == "praxis") {
    nlopt::opt opt(a == "bobyqa" ? nlopt::LN_BOBYQA : a == "nm" ? nlopt::LN_NELDERMEAD : a == "sbplx" ? nlopt::LN_SBPLX : a == "praxis" ? nlopt::LN_PRAXIS : nlopt::LN_COBYLA, 6);
    opt.set_lower_bounds(std::vector<double>(6, 0.0));
    opt.set_upper_bounds(std::vector<double>(6, s.upper_bound_m));
    opt.set_max_objective(
      [](unsigned, const double* x, double*, void* data) {
        const auto* o = static_cast<const SampledOrbit*>(data);
        const Vector6d X = o->project(Eigen::Map<const Vector6d>(x));
        const double J = o->reward(X, false);
        return std::isfinite(J) ? J : -1e30;
      },
      const_cast<SampledOrbit*>(&orbit));
    opt.set_xtol_rel(s.xtol_rel);
    opt.set_maxeval(s.max_evals);
    if (a != "praxis") opt.set_initial_step(std::vector<double>(6, 0.05 * s.r_star_m));
    std::vector<double> x(X0.data(), X0.data() + 6);
    double f = 0;
    try { opt.optimize(x, f); } catch (const nlopt::roundoff_limited&) {} catch (const std::runtime_error& e) { std::fprintf(stderr, "fail %s\n", e.what()); }
    Vector6d X = orbit.project(Eigen::Map<const Vector6d>(x.data()));
    if (!feasible(orbit, X, s.upper_bound_m)) return {X0, orbit.reward(X0, false)};
    return {X, orbit.reward(X, false)};
  }
  nlopt::opt opt(slsqp ? nlopt::LD_SLSQP : nlopt::LN_COBYLA, 6);
  opt.set_lower_bounds(std::vector<double>(6, 0.0));
  opt.set_upper_bounds(std::vector<double>(6, s.upper_bound_m));
  opt.set_max_objective(
      [](unsigned, const double* x, double* grad, void* data) {
        return static_cast<const SampledOrbit*>(data)->reward(Eigen::Map<const Vector6d>(x), true, grad);
      },
      const_cast<SampledOrbit*>(&orbit));
  // c_i = r* - |r_i| <= 0, in metres: the constraint scale matches the tolerance.
  opt.add_inequality_mconstraint(
      [](unsigned m, double* c, unsigned, const double* x, double* grad, void* data) {
        const auto* o = static_cast<const SampledOrbit*>(data);
        const Eigen::Map<const Vector6d> X(x);
        for (unsigned i = 0; i < m; ++i) {
          const Eigen::Vector3d ri = o->r(static_cast<int>(i), X);
          c[i] = o->r_star - ri.norm();
          if (grad) {
            const Eigen::Matrix<double, 1, 6> gi = -(ri / std::max(ri.norm(), 1e-300)).transpose() * o->M[i];
            for (int k = 0; k < 6; ++k) grad[i * 6 + k] = gi[k];
          }
        }
      },
      const_cast<SampledOrbit*>(&orbit), std::vector<double>(orbit.size(), 1e-9));
  opt.set_xtol_rel(s.xtol_rel);
  opt.set_maxeval(s.max_evals);
  // Initial simplex ~ 5% of the orbit size: large enough to leave the start's basin edge,
  // small enough not to jump across the positive orthant.
  opt.set_initial_step(std::vector<double>(6, 0.05 * s.r_star_m));

  std::vector<double> x(X0.data(), X0.data() + 6);
  double f = 0;
  try {
    opt.optimize(x, f);
  } catch (const nlopt::roundoff_limited&) {
    // x holds the best point found; it is checked below like any other.
  } catch (const std::runtime_error&) {
    return {X0, orbit.reward(X0, false)};
  }
  // Project onto min |r_i| = r*: removes COBYLA's constraint tolerance and, by the scaling
  // argument at the top, can only raise (18). Then clip to the bounds and re-check.
  Vector6d X = orbit.project(Eigen::Map<const Vector6d>(x.data()));
  X = X.cwiseMax(0.0).cwiseMin(s.upper_bound_m);
  if (!feasible(orbit, X, s.upper_bound_m)) return {X0, orbit.reward(X0, false)};
  const double J = orbit.reward(X, false);
  const double J0 = orbit.reward(X0, false);
  return J >= J0 ? Local{X, J} : Local{X0, J0};
}

}  // namespace

double orbit_reward(const Vector6d& X_m, const Eigen::Vector3d& H_N, double n_rad_s,
                    const OrbitOptimizerSettings& settings) {
  validate_settings(settings);
  validate_problem(H_N, n_rad_s);
  detail::require_finite_vec("X_m", X_m);
  return SampledOrbit(H_N, n_rad_s, settings).reward(X_m, false);
}

OrbitOptimum optimize_orbit(const Eigen::Vector3d& H_N, double n_rad_s, const OrbitOptimizerSettings& settings) {
  validate_settings(settings);
  validate_problem(H_N, n_rad_s);
  const SampledOrbit orbit(H_N, n_rad_s, settings);
  const double ub = settings.upper_bound_m;

  // Starts: MODEL.md §6's good start, a circularly projected orbit A1 = r*/2, B1 = sqrt(3) A1
  // with |r| = r* (projected so rounding leaves it feasible), then seeded random rays of the
  // positive orthant, each projected onto min |r_i| = r*. Infeasible draws (outside the bounds
  // after projection) are redrawn; the good start is skipped if the bounds exclude it.
  std::vector<Vector6d> starts;
  Vector6d good = Vector6d::Zero();
  good[0] = settings.r_star_m / 2;
  good[4] = std::sqrt(3.0) * good[0];
  good = orbit.project(good);
  if (feasible(orbit, good, ub)) starts.push_back(good);
  std::mt19937 rng(settings.seed);
  const long max_draws = 1000L * settings.starts;
  for (long draw = 0; static_cast<int>(starts.size()) < settings.starts && draw < max_draws; ++draw) {
    Vector6d X;
    for (int k = 0; k < 6; ++k) X[k] = ub * uniform01(rng);
    X = orbit.project(X);
    if (feasible(orbit, X, ub)) starts.push_back(X);
  }
  if (starts.empty())
    fail("optimizer.upper_bound_m", ub, "admits no orbit with min |r_i| >= r_star_m within [0, upper_bound_m]^6");

  OrbitOptimum best;
  best.J = -std::numeric_limits<double>::infinity();
  for (const Vector6d& X0 : starts) {
    const long e0 = orbit.evaluations;
    const Local l = local_solve(orbit, X0, settings);
    if (std::getenv("OPTDBG")) std::fprintf(stderr, "start J0=%.4f -> J=%.6f evals=%ld X=%.4f %.4f %.4f %.4f %.4f %.4f\n", orbit.reward(X0,false), l.J, orbit.evaluations-e0, l.X[0], l.X[1], l.X[2], l.X[3], l.X[4], l.X[5]);
    if (l.J > best.J) {
      best.X_r_m = l.X;
      best.J = l.J;
    }
  }
  best.min_separation_m = orbit.min_separation(best.X_r_m);
  best.starts = static_cast<int>(starts.size());
  best.evaluations = static_cast<int>(orbit.evaluations);
  return best;
}

}  // namespace touchless
