// SPDX-License-Identifier: BSD-3-Clause
// Google Benchmark cases of the scenario engine (docs/model.md §3-§5): one right-hand-side
// evaluation, and 24 simulated hours of fig8 against the truth sphere count.
//
//   build/benchmarks/bench_scenario --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include "touchless/detumble_model.hpp"
#include "touchless/simulator.hpp"

using namespace touchless;

namespace {

// fig8 with its optimized orbit solved once, so that the cases time the simulation only.
const Scenario& fig8() {
  static const Scenario s = [] {
    Scenario f = preset("fig8");
    f.X_r_m = resolve_reference_orbit(f);
    f.orbit = OrbitKind::Custom;
    return f;
  }();
  return s;
}

template <int NT, int NC>
void BM_Rhs(benchmark::State& state) {
  Scenario s = fig8();
  const int n_truth = NT == Eigen::Dynamic ? int(state.range(0)) : NT;
  s.truth_spheres = n_truth;
  const MassProperties mp = target_mass_properties(s);
  auto model = make_msm_detumble_model(s, mp, msm_model<NT>(mp.cm_B_m, n_truth), msm_model<NC>(mp.cm_B_m, NC), s.X_r_m);
  State y = State::Zero();
  y.segment<4>(Idx::quat) = Quat(0.9, 0.1, -0.3, 0.2).normalized();
  y.segment<3>(Idx::omega) = s.omega0_BN_B_rad_s;
  Eigen::Vector3d r, v;
  lroe_to_rv(s.X_r_m, s.mean_motion_rad_s, 1000.0, r, v);
  y.segment<3>(Idx::r) = r;
  y.segment<3>(Idx::v) = v;
  State f;
  double t = 1000.0;
  for (auto _ : state) {
    model.rhs(t, y, f);
    benchmark::DoNotOptimize(f);
    t += 0.5;  // a new time each call: the Hill-frame rotation changes the geometry
  }
}
BENCHMARK_TEMPLATE(BM_Rhs, 3, 3)->Name("rhs/truth3_control3");
BENCHMARK_TEMPLATE(BM_Rhs, Eigen::Dynamic, 3)->Name("rhs/truthN_control3")->Arg(10)->Arg(30)->Arg(100);

void BM_Fig8_24h(benchmark::State& state) {
  Scenario s = fig8();
  s.hours = 24;
  s.truth_spheres = int(state.range(0));
  Result r;
  for (auto _ : state) {
    r = simulate(s);
    benchmark::DoNotOptimize(r.T_J.data());
  }
  state.counters["steps"] = double(r.stats.steps);
  state.counters["rhs"] = double(r.stats.rhs_evals);
  state.counters["switches"] = double(r.stats.switches);
  state.counters["sim_h_per_wall_s"] = benchmark::Counter(24.0 * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Fig8_24h)->Name("fig8_24h/truth")->Arg(3)->Arg(10)->Arg(30)->Arg(100)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
