// The electrostatic tractor's cost (docs/tractor.md §5): one evaluation of each tug law, and
// whole reorbit runs (Basilisk's five-orbit scenario; a 300 km rise with the ideal
// potentials, point-mass gravity and with every perturbation on).
//
//   build/ci/benchmarks/bench_tractor --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include "touchless/tractor.hpp"

namespace {
using namespace touchless::tractor;

TugInput law_state() {
  TugInput in;
  Elements el{42164e3, 0.0, 0.17, 0.35, 0.52, 0.70};
  elements_to_rv(in.mu_m3_s2, el, in.r_S_N, in.v_S_N);
  in.r_T_N = in.r_S_N + Vector3d(2, -20, -3);
  in.v_T_N = in.v_S_N;
  in.F_es_S_N = Vector3d(1e-4, -2e-3, -3e-4);
  return in;
}

void BM_LawReference(benchmark::State& st) {
  const TugInput in = law_state();
  const TugGains g;
  for (auto _ : st) benchmark::DoNotOptimize(et_spherical_reference(in, g));
}
BENCHMARK(BM_LawReference);

void BM_LawEngine(benchmark::State& st) {
  const TugInput in = law_state();
  const TugGains g;
  for (auto _ : st) benchmark::DoNotOptimize(tug_thrust(in, g));
}
BENCHMARK(BM_LawEngine);

void run(benchmark::State& st, TugSettings s) {
  double days = 0;
  for (auto _ : st) {
    const TugResult r = run_tug(s);
    days = r.t_end_s / 86400;
    benchmark::DoNotOptimize(r.delta_a_m);
  }
  st.counters["days"] = days;
}

void BM_BasiliskReorbit5Orbits(benchmark::State& st) { run(st, reference_scenario()); }
BENCHMARK(BM_BasiliskReorbit5Orbits)->Unit(benchmark::kMillisecond);

TugSettings reorbit_300km() {
  TugSettings s;
  s.delta_a_target_m = 300e3;
  s.days = 200;
  s.output_step_s = 3600;
  return s;
}
void BM_Reorbit300km(benchmark::State& st) { run(st, reorbit_300km()); }
BENCHMARK(BM_Reorbit300km)->Unit(benchmark::kMillisecond);

void BM_Reorbit300kmAllPerturbations(benchmark::State& st) {
  TugSettings s = reorbit_300km();
  s.j2 = s.sun = s.moon = s.srp = true;
  run(st, s);
}
BENCHMARK(BM_Reorbit300kmAllPerturbations)->Unit(benchmark::kMillisecond);
}  // namespace

BENCHMARK_MAIN();
