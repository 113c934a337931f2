// SPDX-License-Identifier: BSD-3-Clause
// The electrostatic tractor's cost (docs/tractor.md §5): one evaluation of each tug law, and
// whole reorbit runs (Basilisk's five-orbit scenario; a 300 km rise with the ideal
// potentials, point-mass gravity and with every perturbation on).
//
//   build/ci/benchmarks/bench_tractor --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include "touchless/mission.hpp"
#include "touchless/tractor.hpp"

namespace {
using namespace touchless;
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
  s.hours = 24 * 200;
  s.output_dt_s = 3600;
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
void BM_Reorbit300kmCharging5mA(benchmark::State& st) {
  TugSettings s = reorbit_300km();
  s.potentials = TugCharging::Charging;
  s.beam_current_max_A = s.emitter_current_max_A = 5e-3;
  s.hours = 24 * 400;
  run(st, s);
}
BENCHMARK(BM_Reorbit300kmCharging5mA)->Unit(benchmark::kMillisecond);

//! The shipped fig8-removal mission (python/touchless/data/missions/fig8-removal.toml): the
//! held detumble on the detumble engine, then the transfer around the target and the tug.
void BM_Fig8RemovalMission(benchmark::State& st) {
  TugSettings s;
  s.target_model = TugTarget::BoxAndPanel;
  s.target_mass_kg = 3000;
  s.servicer_radius_m = 2;
  s.omega0_BN_B_rad_s = Vector3d(0.9, 1.7, -0.6) * (kPi / 180);
  s.rho0_H_m = Vector3d(0, -15, 0);
  s.isp_s = 3000;
  s.output_dt_s = 3600;
  Scenario d = preset("fig8");
  d.guidance = "hold";
  d.hold_slew_h = 3.0;
  d.stop_T_ratio = 0.01;
  d.hours = 30 * 24;
  d.output_dt_s = 600;
  std::vector<TugPhase> ph(2);
  ph[0].name = "transfer", ph[0].kind = PhaseKind::Transfer, ph[0].L_r_m = 15, ph[0].phi_S_V = 0, ph[0].phi_T_V = 0;
  ph[0].max_hours = 24 * 2, ph[0].arc_step_deg = 20;
  ph[1].name = "tug", ph[1].kind = PhaseKind::Tug, ph[1].L_r_m = 15, ph[1].phi_S_V = 25e3, ph[1].phi_T_V = -25e3;
  ph[1].delta_a_m = 300e3, ph[1].max_hours = 24 * 400, ph[1].requires_detumbled = true;
  double days = 0;
  for (auto _ : st) {
    const RemovalResult r = run_removal(d, s, ph);
    days = r.mission.t_end_s / 86400;
    benchmark::DoNotOptimize(r.mission.delta_a_m);
  }
  st.counters["days"] = days;
}
BENCHMARK(BM_Fig8RemovalMission)->Unit(benchmark::kMillisecond)->Iterations(1);
}  // namespace

BENCHMARK_MAIN();
