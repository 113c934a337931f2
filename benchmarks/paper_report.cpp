// SPDX-License-Identifier: BSD-3-Clause
// Runs every paper preset (docs/model.md §7) and prints the table of the issue note and the
// evaluation of each qualitative claim of docs/model.md §7 with its numbers.
//
//   build/benchmarks/touchless_paper_report [--hours 240]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <string>

#include "touchless/simulator.hpp"

using namespace touchless;

namespace {
double T_at(const Result& r, double hours) {
  const Eigen::Index k = std::min<Eigen::Index>(r.size() - 1, Eigen::Index(std::lround(hours * 3600 / r.scenario.output_dt_s)));
  return r.T_J[k];
}
// Fraction of output intervals in [h0, h1] hours over which T increased.
double injecting_fraction(const Result& r, double h0, double h1) {
  int up = 0, n = 0;
  for (Eigen::Index k = 1; k < r.size(); ++k) {
    const double h = r.t_s[k] / 3600;
    if (h < h0 || h > h1) continue;
    ++n;
    up += r.T_J[k] > r.T_J[k - 1];
  }
  return n ? double(up) / n : 0.0;
}
}  // namespace

int main(int argc, char** argv) {
  double hours = 240;
  for (int i = 1; i + 1 < argc; i += 2)
    if (!std::strcmp(argv[i], "--hours")) hours = std::atof(argv[i + 1]);
  std::map<std::string, Result> runs;
  std::printf("%-8s %10s %10s %10s %10s %10s %9s %8s %8s %9s %7s\n", "preset", "T0 [J]", "T24", "T48", "T120",
              "T_end", "|w| d/s", "dV m/s", "switch", "steps", "wall s");
  for (const std::string& name : preset_names()) {
    Scenario s = preset(name);
    s.hours = hours;
    Result r = simulate(s);
    const Eigen::Index e = r.size() - 1;
    std::printf("%-8s %10.4e %10.4e %10.4e %10.4e %10.4e %9.4f %8.4f %8ld %9ld %7.2f\n", name.c_str(), r.T_J[0],
                T_at(r, 24), T_at(r, 48), T_at(r, 120), r.T_J[e], r.omega_BN_B.row(e).norm() / kDeg, r.dV_m_s[e],
                r.stats.switches, r.stats.steps, r.stats.wall_s);
    runs.emplace(name, std::move(r));
  }
  std::printf("\nreference orbits X_r [m] = [A1 A2 x_off y_off B1 B2]:\n");
  for (const char* n : {"fig6", "fig8", "fig14"}) {
    const Vector6d& X = runs.at(n).X_r_m;
    std::printf("  %-6s [%.4f %.4f %.4f %.4f %.4f %.4f]\n", n, X[0], X[1], X[2], X[3], X[4], X[5]);
  }
  auto end = [&](const char* n) { return runs.at(n).T_J[runs.at(n).size() - 1] / runs.at(n).T_J[0]; };
  std::printf("\ndocs/model.md §7 claims (T ratios are T_end / T0):\n");
  std::printf("  3- vs 2-sphere control, little difference: fig8 %.3e, fig10 %.3e, log10 ratio %+.2f\n", end("fig8"),
              end("fig10"), std::log10(end("fig10") / end("fig8")));
  std::printf("  1-sphere control does not detumble: fig12 %.3e (fig8 %.3e); T-increasing intervals in 0-24 h: "
              "fig12 %.0f%%, fig8 %.0f%%\n",
              end("fig12"), end("fig8"), 100 * injecting_fraction(runs.at("fig12"), 0, 24),
              100 * injecting_fraction(runs.at("fig8"), 0, 24));
  std::printf("  x-offset mass about half an order lower: fig14 %.3e vs fig8 %.3e, log10 ratio %+.2f (claim -0.5)\n",
              end("fig14"), end("fig8"), std::log10(end("fig14") / end("fig8")));
  std::printf("  fig6: optimized %.3e vs lead-follower %.3e (paper: no distinct advantage)\n", end("fig6"),
              end("fig6-lf"));
  std::printf("  fig8: optimized %.3e vs lead-follower %.3e (paper: optimized better suited)\n", end("fig8"),
              end("fig8-lf"));
  return 0;
}
