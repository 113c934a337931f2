// SPDX-License-Identifier: BSD-3-Clause
// The paper presets over 240 h (docs/model.md §7) and the qualitative claims the model is asked
// to reproduce. Claims the model does not reproduce are kept as expected failures
// ([!shouldfail]) with their numbers in the message, so that a change of the model that
// makes them pass (or a reproduced claim that stops holding) is seen at once.
#include <catch2/catch.hpp>
#include <cmath>
#include <map>

#include "touchless/simulator.hpp"

using namespace touchless;

namespace {
const Result& run240(const std::string& name) {
  static std::map<std::string, Result> cache;
  auto it = cache.find(name);
  if (it == cache.end()) it = cache.emplace(name, simulate(preset(name))).first;
  return it->second;
}
double T_ratio(const std::string& name, double hours = 240) {
  const Result& r = run240(name);
  const Eigen::Index k = std::min<Eigen::Index>(r.size() - 1, Eigen::Index(std::lround(hours * 60)));
  return r.T_J[k] / r.T_J[0];
}
// Fraction of the output intervals in the first `hours` over which T increased.
double injecting_fraction(const std::string& name, double hours) {
  const Result& r = run240(name);
  int up = 0, n = 0;
  for (Eigen::Index k = 1; k < r.size() && r.t_s[k] <= hours * 3600; ++k, ++n) up += r.T_J[k] > r.T_J[k - 1];
  return double(up) / n;
}
}  // namespace

TEST_CASE("Every preset runs 240 h without error, the sliding phase included", "[paper]") {
  for (const std::string& name : preset_names()) {
    INFO(name);
    const Result& r = run240(name);
    CHECK(r.completed);
    CHECK(r.size() == 240 * 60 + 1);
    CHECK(r.T_J.allFinite());
    CHECK(r.T_J[r.size() - 1] < r.T_J[0]);
  }
  CHECK(run240("fig8").stats.dwell_holds > 10000);  // fig8 does reach the sliding phase
}

TEST_CASE("fig8, 3-sphere control, optimized orbit: T falls by at least 100x in 240 h", "[paper]") {
  INFO("T(240 h)/T0 = " << T_ratio("fig8") << ", T(120 h)/T0 = " << T_ratio("fig8", 120));
  CHECK(T_ratio("fig8") < 1e-2);
  CHECK(T_ratio("fig8", 120) < 2e-2);  // "near-complete detumble of 2 deg/s in as little as 5 days"
}

TEST_CASE("3- and 2-sphere control detumble with little difference", "[paper]") {
  const double lr = std::log10(T_ratio("fig10") / T_ratio("fig8"));
  INFO("log10(T_end fig10 / T_end fig8) = " << lr);
  CHECK(std::abs(lr) < 0.5);
  CHECK(std::abs(std::log10(T_ratio("fig10", 120) / T_ratio("fig8", 120))) < 0.5);
}

TEST_CASE("The x-offset mass case reaches lower energy than nominal", "[paper]") {
  const double lr = std::log10(T_ratio("fig14") / T_ratio("fig8"));
  INFO("log10(T_end fig14 / T_end fig8) = " << lr << " (paper: about -0.5)");
  CHECK(lr < -0.3);
}

TEST_CASE("Optimized orbit speeds up the primary detumble of the flat cone (fig8)", "[paper]") {
  INFO("T(120 h)/T0: optimized " << T_ratio("fig8", 120) << ", lead-follower " << T_ratio("fig8-lf", 120));
  CHECK(T_ratio("fig8", 120) < 0.1 * T_ratio("fig8-lf", 120));
}

TEST_CASE("fig6: no distinct advantage between the optimized and the lead-follower orbit", "[paper]") {
  const double lr = std::log10(T_ratio("fig6") / T_ratio("fig6-lf"));
  INFO("log10(T_end optimized / T_end lead-follower) = " << lr);
  CHECK(std::abs(lr) < 0.5);
}

// Not reproduced: with this model the 1-sphere control model detumbles almost as well as
// the 3-sphere one (its sphere is on the panel side of the CM, where the dominant torque
// arm lies, so the switching sign is mostly right). See the issue note.
TEST_CASE("Paper claim: 1-sphere control does not detumble (not reproduced)", "[paper][!shouldfail]") {
  INFO("T_end/T0: fig12 " << T_ratio("fig12") << ", fig8 " << T_ratio("fig8") << "; T-increasing intervals in "
                         << "0-24 h: fig12 " << injecting_fraction("fig12", 24));
  CHECK(T_ratio("fig12") > 10 * T_ratio("fig8"));
  CHECK(injecting_fraction("fig12", 24) > 0.2);
}
