// SPDX-License-Identifier: BSD-3-Clause
// Runs a preset and prints throughput and the integrator breakdown.
//
//   build/benchmarks/touchless_run_preset fig8 [--hours 240] [--truth-spheres 3]
//       [--control-spheres 3] [--sampled DT] [--dwell S] [--rtol R] [--erk-handover N] [--repeat K]
//       [--integrator cvode-bdf+erk|lawson-dp5] [--charging eclipse|sunlit] [--charging-transitions averaged|resolved]
// (--charging: the charging dynamics in the loop, quiet plasma, 1 mA beam; sunlit: target
//  24 m^2 and servicer pi R_S^2 in the Sun, as docs/charging.md §10)
// (--erk-handover 0: restart CVODE itself at every switch, for comparison)
// Prints, per run: simulated hours per wall second, steps, RHS evaluations, restarts,
// switches, and the cost of restarts (re-initialisation wall time, and the extra steps
// relative to the same run without electrostatics).
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "touchless/simulator.hpp"

using namespace touchless;

static std::string st_name(const Result& r) { return r.stats.integrator; }

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s PRESET [--hours H] [--truth-spheres N] [--control-spheres N] "
                         "[--sampled DT] [--dwell S] [--rtol R] [--erk-handover N] [--repeat K] [--integrator NAME]\n", argv[0]);
    return 2;
  }
  try {
    Scenario s = preset(argv[1]);
    int repeat = 3;
    for (int i = 2; i + 1 < argc; i += 2) {
      const std::string k = argv[i];
      const double v = std::atof(argv[i + 1]);
      if (k == "--hours") s.hours = v;
      else if (k == "--truth-spheres") s.truth_spheres = int(v);
      else if (k == "--control-spheres") s.control_spheres = int(v);
      else if (k == "--sampled") s.timing = ControlTiming::Sampled, s.control_period_s = v;
      else if (k == "--dwell") s.dwell_s = v;
      else if (k == "--rtol") s.rtol = v;
      else if (k == "--charging-rtol") s.charging_rtol = v;
      else if (k == "--charging-reuse") s.charging_reuse_rtol = v;
      else if (k == "--repeat") repeat = std::max(1, int(v));
      else if (k == "--erk-handover") s.erk_handover_steps = int(v);
      else if (k == "--integrator") s.integrator = argv[i + 1];
      else if (k == "--charging-transitions") s.charging_transitions = argv[i + 1];
      else if (k == "--charging") {
        const std::string light = argv[i + 1];
        if (light != "eclipse" && light != "sunlit") throw InvalidInput("--charging", light, "expected eclipse or sunlit");
        s.charging = true;
        s.charging_sunlit_area_T_m2 = light == "sunlit" ? 24.0 : 0.0;
        s.charging_sunlit_area_S_m2 = light == "sunlit" ? 3.141592653589793 * s.servicer_radius_m * s.servicer_radius_m : 0.0;
      }
      else throw InvalidInput("argument", k, "unknown option");
    }
    s.X_r_m = resolve_reference_orbit(s);  // the optimizer is not part of the timing
    s.orbit = OrbitKind::Custom;
    Scenario quiet = s;
    quiet.potentials_on = false;
    quiet.charging = false;
    const Result base = simulate(quiet);
    std::vector<double> walls;
    Result r;
    for (int k = 0; k < repeat; ++k) {
      r = simulate(s);
      walls.push_back(r.stats.wall_s);
    }
    std::sort(walls.begin(), walls.end());
    const double wall = walls[walls.size() / 2];
    const RunStats& st = r.stats;
    const double per_step = wall / double(st.steps);
    const double extra_steps = double(st.steps - base.stats.steps) / std::max(1L, st.restarts);
    std::printf("%s: %.0f h, truth %d / control %d spheres, %s control, %s\n", s.name.c_str(), s.hours,
                s.truth_spheres, s.control_spheres, s.timing == ControlTiming::Continuous ? "continuous" : "sampled",
                st_name(r).c_str());
    std::printf("  wall (median of %d)     %.3f s   -> %.1f simulated h per wall s\n", repeat, wall, s.hours / wall);
    std::printf("  steps %ld, RHS evals %ld, Jacobians %ld, Newton iters %ld, error-test fails %ld\n", st.steps,
                st.rhs_evals, st.jac_evals, st.nonlin_iters, st.err_test_fails);
    std::printf("  switches %ld (dwell-deferred %ld), restarts %ld, root-function evals %ld\n", st.switches,
                st.dwell_holds, st.restarts, st.root_evals);
    std::printf("  without electrostatics: %ld steps, %.3f s\n", base.stats.steps, base.stats.wall_s);
    std::printf("  per restart: re-init %.2f us, %.1f extra steps (~%.1f us)\n",
                1e6 * st.restart_wall_s / std::max(1L, st.restarts), extra_steps, 1e6 * extra_steps * per_step);
    if (s.charging)
      std::printf("  charging: %.3f s for %ld transitions (%.1f us each; %ld reused), %ld steps, %ld Newton iterations\n",
                  st.charging_wall_s, st.switches + 1, 1e6 * st.charging_wall_s / double(st.switches + 1),
                  st.charging_reused, st.charging_steps, st.charging_newton_iters);
    std::printf("  T: %.4e J -> %.10e J (ratio %.3e), final |omega| %.4f deg/s, dV %.4f m/s\n", r.T_J[0],
                r.T_J[r.size() - 1], r.T_J[r.size() - 1] / r.T_J[0], r.omega_BN_B.row(r.size() - 1).norm() / kDeg,
                r.dV_m_s[r.size() - 1]);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}
