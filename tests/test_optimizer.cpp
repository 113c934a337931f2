// SPDX-License-Identifier: BSD-3-Clause
// Optimized relative orbit, docs/model.md §6, paper eq (18): reward, constraint, optimizer.
#include <catch2/catch.hpp>
#include <cmath>
#include <functional>
#include <limits>
#include <random>

#include "touchless/control.hpp"
#include "touchless/mass.hpp"
#include "touchless/optimizer.hpp"

using namespace touchless;
using Catch::Matchers::Contains;

namespace {
const double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();
const double n = kMeanMotionGEO;
const double kPi = 3.14159265358979323846;

//! Initial inertial momentum H_N = [NB] I omega0 with B = N at t = 0 (docs/model.md §6).
Eigen::Vector3d initial_momentum(const Eigen::Vector3d& omega0_deg_s) {
  return box_and_panel(OffsetMass::Bus).inertia_cm_B * (omega0_deg_s * kDeg);
}
const Eigen::Vector3d kOmegaFig6(-1.374, 0.5, 1.374), kOmegaFig8(0.9, 1.7, -0.6);

//! docs/model.md §6 good start, A1 = 8.75, B1 = sqrt(3) A1; `scale` lifts it off the rounding edge.
Vector6d good_start(double scale = 1 + 1e-12) {
  Vector6d X = Vector6d::Zero();
  X[0] = 8.75;
  X[4] = std::sqrt(3.0) * 8.75;
  return X * scale;
}

//! Samples t_i = i P / N of one orbit: positions r_i and H_i in H, straight from the headers.
struct Samples {
  std::vector<Eigen::Vector3d> r, H;
};
Samples sample(const Vector6d& X, const Eigen::Vector3d& H_N, int N = 50) {
  Samples s;
  const double P = 2 * kPi / n;
  for (int i = 0; i < N; ++i) {
    const double t = i * P / N;
    Eigen::Vector3d r, v;
    lroe_to_rv(X, n, t, r, v);
    s.r.push_back(r);
    s.H.push_back(dcm_NH(n, t).transpose() * H_N);
  }
  return s;
}

//! Eq (18) written out: sum_i -1000 ln(|r_i| - r* + 1) - 10 ln(|r_i.H_i|/(|r_i||H_i|) + 1).
double reward_by_hand(const Vector6d& X, const Eigen::Vector3d& H_N, double r_star = 17.5) {
  const Samples s = sample(X, H_N);
  double J = 0;
  for (size_t i = 0; i < s.r.size(); ++i) {
    if (s.r[i].norm() < r_star) return -kInf;
    J += -1000 * std::log(s.r[i].norm() - r_star + 1) -
         10 * std::log(std::abs(s.r[i].dot(s.H[i])) / (s.r[i].norm() * s.H[i].norm()) + 1);
  }
  return J;
}

double min_separation(const Vector6d& X, const Eigen::Vector3d& H_N) {
  double m = kInf;
  for (const auto& r : sample(X, H_N).r) m = std::min(m, r.norm());
  return m;
}
double max_separation(const Vector6d& X, const Eigen::Vector3d& H_N) {
  double m = 0;
  for (const auto& r : sample(X, H_N).r) m = std::max(m, r.norm());
  return m;
}
double mean_abs_cos(const Vector6d& X, const Eigen::Vector3d& H_N) {
  const Samples s = sample(X, H_N);
  double c = 0;
  for (size_t i = 0; i < s.r.size(); ++i) c += std::abs(s.r[i].normalized().dot(s.H[i].normalized()));
  return c / s.r.size();
}

//! Random point of [0, ub]^6 scaled up just onto min |r_i| = r* (feasible by construction;
//! scaling is allowed because r is linear in X). Redrawn if the scaling leaves the bounds.
Vector6d random_feasible(std::mt19937& rng, const Eigen::Vector3d& H_N, double ub = 100, double r_star = 17.5) {
  std::uniform_real_distribution<double> u(0, ub);
  for (;;) {
    Vector6d X;
    for (int k = 0; k < 6; ++k) X[k] = u(rng);
    const double m = min_separation(X, H_N);
    if (m < r_star) X *= r_star * (1 + 1e-9) / m;
    if (X.maxCoeff() <= ub) return X;
  }
}

//! `what` is "field = value" as InvalidInput formats it.
void expect_invalid(const std::function<void()>& f, const std::string& what) {
  try {
    f();
    FAIL("no exception; expected one naming " << what);
  } catch (const InvalidInput& e) {
    INFO(e.what());
    CHECK_THAT(std::string(e.what()), Contains(what));
  }
}

//! One optimisation per tumble, shared by the test cases (about 0.1 s each).
const OrbitOptimum& optimum(const Eigen::Vector3d& omega_deg_s) {
  static const OrbitOptimum fig6 = optimize_orbit(initial_momentum(kOmegaFig6), n, OrbitOptimizerSettings{});
  static const OrbitOptimum fig8 = optimize_orbit(initial_momentum(kOmegaFig8), n, OrbitOptimizerSettings{});
  return omega_deg_s == kOmegaFig6 ? fig6 : fig8;
}
}  // namespace

TEST_CASE("Reward (18) equals a straightforward recomputation", "[optimizer]") {
  const OrbitOptimizerSettings s;
  for (const Eigen::Vector3d& w : {kOmegaFig6, kOmegaFig8}) {
    const Eigen::Vector3d H = initial_momentum(w);
    const double J = orbit_reward(good_start(), H, n, s);
    REQUIRE(std::isfinite(J));
    CHECK(J == Approx(reward_by_hand(good_start(), H)).epsilon(1e-12));
    // The good start is a circularly projected orbit: |r| = r* all round, so (18) is the
    // angle term alone, between 0 and -10 ln 2 per sample.
    CHECK(max_separation(good_start(), H) - 17.5 < 1e-9);
    CHECK(J < 0);
    CHECK(J > -50 * 10 * std::log(2.0));
    std::mt19937 rng(42);
    for (int k = 0; k < 20; ++k) {
      const Vector6d X = random_feasible(rng, H);
      CHECK(orbit_reward(X, H, n, s) == Approx(reward_by_hand(X, H)).epsilon(1e-12));
    }
  }
}

TEST_CASE("Reward (18) is -inf inside the minimum separation", "[optimizer]") {
  const OrbitOptimizerSettings s;
  const Eigen::Vector3d H = initial_momentum(kOmegaFig8);
  CHECK(orbit_reward(good_start(0.999), H, n, s) == -kInf);
  // docs/model.md §6: B1 rounded down (15.1554 < sqrt(3) 8.75 = 15.15544...) dips below r*.
  Vector6d X = good_start(1.0);
  X[4] = 15.1554;
  CHECK(min_separation(X, H) < 17.5);
  CHECK(orbit_reward(X, H, n, s) == -kInf);
  // A lead-follower orbit 17 m behind the target, and the origin itself.
  CHECK(orbit_reward((Vector6d() << 0, 0, 0, 17, 0, 0).finished(), H, n, s) == -kInf);
  CHECK(orbit_reward(Vector6d::Zero(), H, n, s) == -kInf);
  // ... while the lead-follower at r* exactly is feasible (and has zero separation cost).
  CHECK(std::isfinite(orbit_reward((Vector6d() << 0, 0, 0, 17.5, 0, 0).finished(), H, n, s)));
}

TEST_CASE("Optimum is feasible, in bounds, consistent and beats the good start and random orbits",
          "[optimizer]") {
  const OrbitOptimizerSettings s;
  for (const Eigen::Vector3d& w : {kOmegaFig6, kOmegaFig8}) {
    INFO("omega0 [deg/s] = " << w.transpose());
    const Eigen::Vector3d H = initial_momentum(w);
    const OrbitOptimum& o = optimum(w);
    INFO("X_r = " << o.X_r_m.transpose() << ", J = " << o.J);
    CHECK(o.X_r_m.minCoeff() >= 0);
    CHECK(o.X_r_m.maxCoeff() <= s.upper_bound_m);
    CHECK(min_separation(o.X_r_m, H) >= s.r_star_m - 1e-6);
    CHECK(o.min_separation_m == Approx(min_separation(o.X_r_m, H)).epsilon(1e-12));
    REQUIRE(std::isfinite(o.J));
    CHECK(o.J == Approx(reward_by_hand(o.X_r_m, H)).epsilon(1e-12));
    CHECK(o.starts == s.starts);
    CHECK(o.evaluations > o.starts);
    CHECK(o.J >= orbit_reward(good_start(), H, n, s));
    std::mt19937 rng(2024);
    for (int k = 0; k < 200; ++k) {
      const Vector6d X = random_feasible(rng, H);
      CHECK(o.J >= reward_by_hand(X, H));
    }
  }
}

TEST_CASE("Optimum is a local maximum: no nearby feasible orbit in bounds is better", "[optimizer]") {
  for (const Eigen::Vector3d& w : {kOmegaFig6, kOmegaFig8}) {
    INFO("omega0 [deg/s] = " << w.transpose());
    const Eigen::Vector3d H = initial_momentum(w);
    const OrbitOptimum& o = optimum(w);
    std::mt19937 rng(7);
    std::normal_distribution<double> g(0, 1);
    for (double size : {1e-4, 1e-3, 1e-2, 1e-1}) {
      for (int k = 0; k < 100; ++k) {
        Vector6d X = o.X_r_m;
        for (int j = 0; j < 6; ++j) X[j] = std::max(0.0, X[j] + size * g(rng));
        X *= 17.5 * (1 + 1e-12) / min_separation(X, H);  // best point of its ray (r linear in X)
        INFO("perturbation " << size << " m: X = " << X.transpose());
        CHECK(reward_by_hand(X, H) <= o.J + 1e-9);
      }
    }
  }
}

TEST_CASE("Optimum keeps r* all round and r nearly perpendicular to H (fig6, fig8 tumbles)", "[optimizer]") {
  for (const Eigen::Vector3d& w : {kOmegaFig6, kOmegaFig8}) {
    INFO("omega0 [deg/s] = " << w.transpose());
    const Eigen::Vector3d H = initial_momentum(w);
    const OrbitOptimum& o = optimum(w);
    INFO("X_r = " << o.X_r_m.transpose() << ", J = " << o.J);
    // Smallest separation: the minimum sits on r* (scaling X down otherwise raises (18)),
    // and the 1000-weighted term keeps the whole orbit there: a circularly projected orbit,
    // no along-track drift (x_off = 0), centred on the target (y_off = 0), B = sqrt(3) A.
    CHECK(o.min_separation_m == Approx(17.5).epsilon(1e-9));
    CHECK(max_separation(o.X_r_m, H) - 17.5 < 1e-3);
    CHECK(std::abs(o.X_r_m[2]) < 1e-4);
    CHECK(std::abs(o.X_r_m[3]) < 1e-4);
    CHECK(o.X_r_m[4] == Approx(std::sqrt(3.0) * o.X_r_m[0]).margin(1e-3));
    CHECK(o.X_r_m[5] == Approx(std::sqrt(3.0) * o.X_r_m[1]).margin(1e-3));
    // Perpendicularity: an isotropic direction has mean |cos| = 1/2. The optimum is at 0.205
    // (fig6) and 0.175 (fig8), i.e. r within about 12 and 10 deg of the plane normal to H on
    // average; a circularly projected orbit is planar and H turns once per orbit in H, so
    // exact perpendicularity is out of reach, and X >= 0 confines the orbit's phase (fig6's
    // optimum sits on the bound A1 = B1 = 0).
    const double c_opt = mean_abs_cos(o.X_r_m, H), c_good = mean_abs_cos(good_start(), H);
    INFO("mean |cos(r, H)|: optimum " << c_opt << ", good start " << c_good);
    CHECK(c_opt < 0.25);
    CHECK(c_opt < 0.6 * c_good);
  }
}

TEST_CASE("Optimum is the best phase of the circularly projected family within X >= 0", "[optimizer]") {
  // Independent 1-D check: A = 8.75 (cos p, sin p), B = sqrt(3) A, p in [0, 90] deg.
  const OrbitOptimizerSettings s;
  for (const Eigen::Vector3d& w : {kOmegaFig6, kOmegaFig8}) {
    INFO("omega0 [deg/s] = " << w.transpose());
    const Eigen::Vector3d H = initial_momentum(w);
    double best = -kInf;
    for (int k = 0; k <= 9000; ++k) {
      const double p = k * 0.01 * kDeg;
      Vector6d X;
      X << 8.75 * std::cos(p), 8.75 * std::sin(p), 0, 0, std::sqrt(3.0) * 8.75 * std::cos(p),
          std::sqrt(3.0) * 8.75 * std::sin(p);
      best = std::max(best, orbit_reward(X * (1 + 1e-12), H, n, s));
    }
    CHECK(optimum(w).J >= best - 1e-6);
  }
}

TEST_CASE("Optimizer is reproducible for a seed and respects a tighter bound", "[optimizer]") {
  const Eigen::Vector3d H = initial_momentum(kOmegaFig8);
  OrbitOptimizerSettings s;
  s.starts = 6;
  const OrbitOptimum a = optimize_orbit(H, n, s), b = optimize_orbit(H, n, s);
  CHECK(a.X_r_m == b.X_r_m);
  CHECK(a.J == b.J);
  CHECK(a.evaluations == b.evaluations);
  s.seed = 2;
  CHECK(optimize_orbit(H, n, s).evaluations != a.evaluations);  // the seed drives the starts

  // Upper bound 12 m excludes the good start (B1 = 15.155 m); circular orbits with both
  // phases A1, A2 > 0 still fit, so the optimum is feasible and in the box.
  s.upper_bound_m = 12;
  s.seed = 1;
  const OrbitOptimum c = optimize_orbit(H, n, s);
  CHECK(c.X_r_m.minCoeff() >= 0);
  CHECK(c.X_r_m.maxCoeff() <= 12);
  CHECK(c.min_separation_m >= 17.5 - 1e-6);
  CHECK(std::isfinite(c.J));
  CHECK(c.J <= a.J + 1e-9);  // a subset of the 100 m box

  // One start is the good start alone; the local solve can only improve on it.
  s = OrbitOptimizerSettings{};
  s.starts = 1;
  const OrbitOptimum d = optimize_orbit(H, n, s);
  CHECK(d.starts == 1);
  CHECK(d.J >= orbit_reward(good_start(), H, n, s));
}

TEST_CASE("Optimizer and reward reject bad inputs, naming the field", "[optimizer][errors]") {
  const Eigen::Vector3d H = initial_momentum(kOmegaFig8);
  const auto with = [](const std::function<void(OrbitOptimizerSettings&)>& edit) {
    OrbitOptimizerSettings s;
    edit(s);
    return s;
  };
  const std::vector<std::pair<OrbitOptimizerSettings, std::string>> bad = {
      {with([](auto& s) { s.r_star_m = 0; }), "r_star_m = 0"},
      {with([](auto& s) { s.r_star_m = kNaN; }), "r_star_m = nan"},
      {with([](auto& s) { s.upper_bound_m = kInf; }), "upper_bound_m = inf"},
      {with([](auto& s) { s.upper_bound_m = 8; }), "upper_bound_m = 8"},
      {with([](auto& s) { s.samples = 2; }), "samples = 2"},
      {with([](auto& s) { s.starts = 0; }), "starts = 0"},
      {with([](auto& s) { s.xtol_rel = 0; }), "xtol_rel = 0"},
      {with([](auto& s) { s.max_evals = 5; }), "max_evals = 5"},
  };
  for (const auto& [s, field] : bad) {
    expect_invalid([&] { optimize_orbit(H, n, s); }, field);
    expect_invalid([&] { orbit_reward(good_start(), H, n, s); }, field);
  }
  const OrbitOptimizerSettings s;
  expect_invalid([&] { optimize_orbit(Eigen::Vector3d::Zero(), n, s); }, "H_N.norm = 0");
  expect_invalid([&] { optimize_orbit(Eigen::Vector3d(kNaN, 0, 1), n, s); }, "H_N[0] = nan");
  expect_invalid([&] { orbit_reward(good_start(), Eigen::Vector3d(0, kInf, 1), n, s); }, "H_N[1] = inf");
  expect_invalid([&] { optimize_orbit(H, 0.0, s); }, "n_rad_s = 0");
  expect_invalid([&] { orbit_reward(good_start(), H, kNaN, s); }, "n_rad_s = nan");
  Vector6d X = good_start();
  X[3] = kNaN;
  expect_invalid([&] { orbit_reward(X, H, n, s); }, "X_m[3] = nan");
}

TEST_CASE("Multi-start reaches the best circular orbit for random momentum directions", "[optimizer]") {
  // The optimum of (18) within X >= 0 has been a circularly projected orbit for every
  // tumble tried; its phase is found by a fine 1-D scan, independently of the optimizer.
  // Within 0.1% of J: distinct local maxima on the ridge can differ by less near a bound
  // (one measured case: 0.047 of 177), while a solver that stalls on the ridge misses by
  // 0.2-2%.
  const OrbitOptimizerSettings s;
  std::mt19937 rng(99);
  std::normal_distribution<double> g(0, 1);
  for (int k = 0; k < 16; ++k) {
    const Eigen::Vector3d H(g(rng), g(rng), g(rng));
    INFO("H_N = " << H.transpose());
    double best = -kInf;
    for (int q = 0; q <= 1800; ++q) {
      const double p = q * 0.05 * kDeg;
      Vector6d X;
      X << 8.75 * std::cos(p), 8.75 * std::sin(p), 0, 0, std::sqrt(3.0) * 8.75 * std::cos(p),
          std::sqrt(3.0) * 8.75 * std::sin(p);
      best = std::max(best, orbit_reward(X * (1 + 1e-12), H, n, s));
    }
    CHECK(optimize_orbit(H, n, s).J >= best - 1e-3 * std::abs(best));
  }
}
