// SPDX-License-Identifier: BSD-3-Clause
// The controller's potential readings (Scenario::sensing_*, docs/charging.md §11): the error
// process against its analytic statistics, and its effect in a run (off: the run as before;
// a bias: the feed-forward's mismatch; a seed: the same run again).
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <vector>

#include "touchless/sensing.hpp"
#include "touchless/simulator.hpp"

using namespace touchless;

TEST_CASE("Reading errors: bias, stationary Gauss-Markov and white noise have their statistics", "[sensing]") {
  Scenario s;
  s.sensing_bias = 0.02, s.sensing_gm_std = 0.05, s.sensing_gm_tau_s = 60.0, s.sensing_white_std = 0.0;
  ReadingErrors e(s);
  const int n = 200000;
  const double dt = 30.0;  // lag correlation exp(-dt/tau) = exp(-1/2)
  std::vector<double> x(n);
  for (int k = 0; k < n; ++k) x[k] = e.read(k * dt)[0];
  double mean = 0, var = 0, lag = 0;
  for (double v : x) mean += v;
  mean /= n;
  for (int k = 0; k < n; ++k) var += (x[k] - mean) * (x[k] - mean);
  var /= n;
  for (int k = 0; k + 1 < n; ++k) lag += (x[k] - mean) * (x[k + 1] - mean);
  lag /= (n - 1) * var;
  std::printf("GM: mean %.5f (bias 0.02), std %.5f (0.05), lag-1 correlation %.4f (exp(-1/2) = %.4f)\n", mean,
              std::sqrt(var), lag, std::exp(-0.5));
  // Standard errors at n = 2e5 correlated samples: ~3e-4 on the mean, ~1 % on the std.
  CHECK(std::abs(mean - 0.02) < 2e-3);
  CHECK(std::sqrt(var) == Approx(0.05).epsilon(0.03));
  CHECK(lag == Approx(std::exp(-0.5)).epsilon(0.02));

  Scenario w;
  w.sensing_white_std = 0.1;
  ReadingErrors ew(w);
  double m2 = 0, c01 = 0, l1 = 0, prev = 0;
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector2d r = ew.read(k * 1.0);
    m2 += r[0] * r[0], c01 += r[0] * r[1], l1 += r[0] * prev, prev = r[0];
  }
  std::printf("white: std %.5f (0.1), S-T correlation %.4f, lag-1 %.4f\n", std::sqrt(m2 / n), c01 / m2, l1 / m2);
  CHECK(std::sqrt(m2 / n) == Approx(0.1).epsilon(0.01));
  CHECK(std::abs(c01 / m2) < 0.01);  // the two sensors are independent
  CHECK(std::abs(l1 / m2) < 0.01);   // and white in time
  // The same seed, the same errors; another seed, others.
  ReadingErrors a(w), b(w);
  w.sensing_seed = 7;
  ReadingErrors c(w);
  const Eigen::Vector2d ra = a.read(1.0), rb = b.read(1.0), rc = c.read(1.0);
  CHECK(ra == rb);
  CHECK(ra != rc);
}

namespace {
Scenario fig8_lf(double hours) {
  Scenario s = preset("fig8-lf");
  s.hours = hours;
  return s;
}
double T_end(const Result& r) { return r.T_J[r.size() - 1]; }
double max_track_error_m(const Result& r) {
  double e = 0;
  for (Eigen::Index k = 0; k < r.size(); ++k) e = std::max(e, (r.X_m.row(k).transpose() - r.X_r_m).norm());
  return e;
}
}  // namespace

TEST_CASE("Sensing in a run: exact readings change nothing, a bias mis-sizes the feed-forward", "[sensing]") {
  const Scenario s = fig8_lf(2.0);
  const Result exact = simulate(s);
  Scenario zero = s;
  zero.sensing_gm_tau_s = 5.0, zero.sensing_seed = 3;  // no error amplitudes: still exact
  const Result z = simulate(zero);
  CHECK(z.T_J == exact.T_J);
  CHECK(z.X_m == exact.X_m);

  // Control = truth: with a relative bias b the feed-forward is (1 + b)^2 the truth's force,
  // so the feedback must fight -(2b + b^2) F: the tracking error grows, the detumble barely moves.
  Scenario biased = s;
  biased.sensing_bias = 0.1;
  const Result b = simulate(biased);
  REQUIRE(b.completed);
  const double e0 = max_track_error_m(exact), e1 = max_track_error_m(b);
  const double dT = std::abs(T_end(b) - T_end(exact)) / (exact.T_J[0] - T_end(exact));
  std::printf("bias 10%%: LROE tracking error %.3e -> %.3e m, dV %.6f -> %.6f m/s, Delta T change %.2e\n", e0, e1,
              exact.dV_m_s[exact.size() - 1], b.dV_m_s[b.size() - 1], dT);
  CHECK(e0 < 1e-9);  // exact readings: the feed-forward cancels the truth's force exactly
  CHECK(e1 > 1e-3);
  CHECK(b.dV_m_s[b.size() - 1] != exact.dV_m_s[exact.size() - 1]);
  CHECK(dT < 1e-2);
  // The readings in the result: exact ones are the achieved potentials; a bias alone (no
  // noise) reads every potential 10 % high, at every sample.
  CHECK(exact.phi_S_read_V == exact.phi_S_achieved_V);
  CHECK(exact.phi_T_read_V == exact.phi_T_achieved_V);
  CHECK((b.phi_S_read_V - 1.1 * b.phi_S_achieved_V).cwiseAbs().maxCoeff() <= 1e-12 * b.phi_S_achieved_V.cwiseAbs().maxCoeff());
  CHECK((b.phi_T_read_V - 1.1 * b.phi_T_achieved_V).cwiseAbs().maxCoeff() <= 1e-12 * std::abs(s.phi_T_V));

  // Noise: the same seed gives the same run, bit for bit; another seed another run.
  Scenario noisy = s;
  noisy.sensing_gm_std = 0.05, noisy.sensing_white_std = 0.05;
  const Result n1 = simulate(noisy), n2 = simulate(noisy);
  CHECK(n1.T_J == n2.T_J);
  CHECK(n1.X_m == n2.X_m);
  noisy.sensing_seed = 1;
  const Result n3 = simulate(noisy);
  CHECK(n3.X_m != n1.X_m);
  // Noisy readings: a new error per decision, so the relative reading error varies over the
  // samples, with about the size of the two error terms (std 0.05 each).
  const Eigen::ArrayXd e = (n1.phi_T_read_V.tail(n1.size() - 1).array() / n1.phi_T_achieved_V.tail(n1.size() - 1).array()) - 1.0;
  const double sd = std::sqrt((e - e.mean()).square().mean());
  CHECK(sd > 0.02);
  CHECK(sd < 0.15);
}

TEST_CASE("Sensing fields out of range are refused by name", "[sensing]") {
  auto refused = [](auto set, const char* field) {
    Scenario s = preset("fig8-lf");
    set(s);
    try {
      validate(s);
      FAIL("accepted");
    } catch (const InvalidInput& e) {
      CHECK(std::string(e.what()).find(field) != std::string::npos);
    }
  };
  refused([](Scenario& s) { s.sensing_bias = 0.6; }, "sensing_bias");
  refused([](Scenario& s) { s.sensing_gm_std = -0.1; }, "sensing_gm_std");
  refused([](Scenario& s) { s.sensing_white_std = std::nan(""); }, "sensing_white_std");
  refused([](Scenario& s) { s.sensing_gm_tau_s = 0.0; }, "sensing_gm_tau_s");
}
