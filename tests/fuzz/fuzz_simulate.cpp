// SPDX-License-Identifier: BSD-3-Clause
// libFuzzer target: validate(Scenario) and a short simulate() (<= 60 s simulated, wall budget
// Scenario::max_wall_s = 0.1 s) from a byte-decoded scenario: a preset (or the defaults), then a
// sequence of (field, value) changes. The outcome must be a Result with finite arrays or an
// InvalidInput / SimulationError (whose partial result is finite too): never a crash, a
// hang past the wall budget, a NaN or another exception type.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <functional>
#include <initializer_list>
#include <string>
#include <vector>

#include "fuzz_common.hpp"
#include "touchless/simulator.hpp"

using namespace touchless;
using touchless::fuzz::dump;
using touchless::fuzz::value;
using touchless::fuzz::violated;

namespace {

// 0.1 s: an execution that reaches the budget only integrates on (tight tolerances, tiny
// steps); at 0.5 s those were 77 % of the CPU time of a corpus replay. At 0.1 s the same 600
// corpus inputs replay 2.2x faster and reach the same coverage (cov 8,728 against 8,709).
constexpr double kWallBudget_s = 0.1;
// The budget is checked every 256 right-hand-side calls and on the output grid; the set-up
// before the integration (optimizer, a generated truth model built for validate, the geometry
// check and the run) is not budgeted. A hang is judged on the process's CPU time, not the
// wall clock: on a loaded machine (the campaign runs at nice 19) a 1 s CPU execution took
// 6.9 s of wall time and was reported as a hang (corpus: slow-setup-on-a-loaded-machine). A
// hang that burns no CPU is caught by libFuzzer's -timeout.
constexpr double kCpuSlack_s = 4.5;
constexpr double kMinHorizon_s = 0.05, kMaxHorizon_s = 60.0;

bool finite(const Result& r) {
  return r.t_s.allFinite() && r.omega_BN_B.allFinite() && r.quat_BN.allFinite() && r.H_N.allFinite() &&
         r.T_J.allFinite() && r.r_H_m.allFinite() && r.v_H_m_s.allFinite() && r.phi_S_V.allFinite() &&
         r.dV_m_s.allFinite() && r.X_m.allFinite() && r.target_delta_a_m.allFinite() &&
         r.target_dr_N_m.allFinite() && r.target_dv_N_m_s.allFinite();
}

void check_result(const Result& r, const Scenario& s, bool partial) {
  if (!finite(r)) {
    std::fprintf(stderr, "non-finite arrays (t omega quat H T r v phi dV X: %d%d%d%d%d%d%d%d%d%d) after: %s\n",
                 r.t_s.allFinite(), r.omega_BN_B.allFinite(), r.quat_BN.allFinite(), r.H_N.allFinite(),
                 r.T_J.allFinite(), r.r_H_m.allFinite(), r.v_H_m_s.allFinite(), r.phi_S_V.allFinite(),
                 r.dV_m_s.allFinite(), r.X_m.allFinite(), r.error.c_str());
    violated(partial ? "partial result finite" : "result finite");
  }
  const Eigen::Index n = r.size();
  if (!partial && (!r.completed || n < 2)) violated("completed result with samples", double(n));
  if (partial && r.error.empty()) violated("partial result names its error");
  for (Eigen::Index i = 1; i < n; ++i)
    if (!(r.t_s[i] > r.t_s[i - 1])) violated("output times increase", r.t_s[i - 1], r.t_s[i]);
  if (n > 0 && r.t_s[n - 1] > s.hours * 3600 * (1 + 1e-12)) violated("output within the run", r.t_s[n - 1]);
}

using Set = std::function<void(Scenario&, FuzzedDataProvider&)>;

std::string pick(FuzzedDataProvider& p, std::initializer_list<const char*> names) {
  return *(names.begin() + p.ConsumeIntegralInRange<std::size_t>(0, names.size() - 1));
}

Eigen::Vector3d vec3(FuzzedDataProvider& p, double lo, double hi) {
  return {value(p, lo, hi), value(p, lo, hi), value(p, lo, hi)};
}

const std::vector<Set>& setters() {
  static const std::vector<Set> table = {
      [](Scenario& s, FuzzedDataProvider& p) { s.offset_mass = p.ConsumeBool() ? OffsetMass::XEdge : OffsetMass::Bus; },
      [](Scenario& s, FuzzedDataProvider& p) { s.truth_spheres = p.ConsumeIntegralInRange(-2, 45); },
      [](Scenario& s, FuzzedDataProvider& p) { s.control_spheres = p.ConsumeIntegralInRange(-1, 5); },
      [](Scenario& s, FuzzedDataProvider& p) { s.target_mass_kg = value(p, 1e-4, 1e13); },
      [](Scenario& s, FuzzedDataProvider& p) {
        if (p.ConsumeBool()) s.believed_cm_B_m = vec3(p, -3, 3);
        else s.believed_cm_B_m.reset();
      },
      [](Scenario& s, FuzzedDataProvider& p) { s.servicer_radius_m = value(p, 1e-3, 20); },
      [](Scenario& s, FuzzedDataProvider& p) { s.servicer_mass_kg = value(p, 1e-4, 1e13); },
      [](Scenario& s, FuzzedDataProvider& p) { s.k_c = value(p, 1e6, 1e12); },
      [](Scenario& s, FuzzedDataProvider& p) { s.rcond_min = value(p, 0, 1); },
      [](Scenario& s, FuzzedDataProvider& p) { s.potentials_on = p.ConsumeBool(); },
      [](Scenario& s, FuzzedDataProvider& p) { s.phi_T_V = value(p, -1e6, 1e6); },
      [](Scenario& s, FuzzedDataProvider& p) { s.phi_max_V = value(p, 1e-7, 1e10); },
      [](Scenario& s, FuzzedDataProvider& p) { s.saturated = p.ConsumeBool(); },
      [](Scenario& s, FuzzedDataProvider& p) { s.saturation_eps = value(p, 0, 1.5); },
      [](Scenario& s, FuzzedDataProvider& p) { s.omega_sat_rad_s = value(p, 0, 1); },
      [](Scenario& s, FuzzedDataProvider& p) { s.rate_source = p.ConsumeBool() ? RateSource::Inertial : RateSource::Hill; },
      [](Scenario& s, FuzzedDataProvider& p) {
        s.timing = p.ConsumeBool() ? ControlTiming::Sampled : ControlTiming::Continuous;
      },
      [](Scenario& s, FuzzedDataProvider& p) { s.control_period_s = value(p, 1e-3, 100); },
      [](Scenario& s, FuzzedDataProvider& p) { s.dwell_s = value(p, 0, 20); },
      [](Scenario& s, FuzzedDataProvider& p) {
        s.relative_motion = p.ConsumeBool() ? RelativeMotion::FixedInertial : RelativeMotion::Orbit;
      },
      [](Scenario& s, FuzzedDataProvider& p) { s.mean_motion_rad_s = value(p, 1e-7, 1e-2); },
      [](Scenario& s, FuzzedDataProvider& p) { s.orbit = OrbitKind(p.ConsumeIntegralInRange(0, 2)); },
      [](Scenario& s, FuzzedDataProvider& p) {
        for (int i = 0; i < 6; ++i) s.X_r_m[i] = value(p, -60, 60);
      },
      [](Scenario& s, FuzzedDataProvider& p) { s.lroe_gain_scale = value(p, 0, 1e6); },
      [](Scenario& s, FuzzedDataProvider& p) { s.feedforward = p.ConsumeBool(); },
      [](Scenario& s, FuzzedDataProvider& p) { s.orbit_control = p.ConsumeBool(); },
      [](Scenario& s, FuzzedDataProvider& p) { s.fixed_offset_N_m = vec3(p, -40, 40); },
      [](Scenario& s, FuzzedDataProvider& p) { s.optimizer.r_star_m = value(p, 1, 60); },
      [](Scenario& s, FuzzedDataProvider& p) { s.optimizer.upper_bound_m = value(p, 1, 200); },
      [](Scenario& s, FuzzedDataProvider& p) { s.optimizer.samples = p.ConsumeIntegralInRange(-1, 60); },
      [](Scenario& s, FuzzedDataProvider& p) { s.optimizer.seed = p.ConsumeIntegral<unsigned>(); },
      [](Scenario& s, FuzzedDataProvider& p) { s.optimizer.xtol_rel = value(p, 1e-14, 1); },
      [](Scenario& s, FuzzedDataProvider& p) { s.omega0_BN_B_rad_s = vec3(p, -0.6, 0.6); },
      [](Scenario& s, FuzzedDataProvider& p) {
        s.quat0_BN = Quat(value(p, -1, 1), value(p, -1, 1), value(p, -1, 1), value(p, -1, 1));
      },
      [](Scenario& s, FuzzedDataProvider& p) { s.hours = value(p, 1e-5, 60.0 / 3600); },
      [](Scenario& s, FuzzedDataProvider& p) { s.output_dt_s = value(p, 1e-3, 70); },
      [](Scenario& s, FuzzedDataProvider& p) { s.rtol = value(p, 1e-15, 1e-1); },
      [](Scenario& s, FuzzedDataProvider& p) { s.atol_quat = value(p, 1e-16, 1); },
      [](Scenario& s, FuzzedDataProvider& p) { s.atol_omega_rad_s = value(p, 1e-16, 1); },
      [](Scenario& s, FuzzedDataProvider& p) { s.atol_r_m = value(p, 1e-16, 1); },
      [](Scenario& s, FuzzedDataProvider& p) { s.atol_v_m_s = value(p, 1e-16, 1); },
      [](Scenario& s, FuzzedDataProvider& p) { s.atol_dv_m_s = value(p, 1e-16, 1); },
      [](Scenario& s, FuzzedDataProvider& p) { s.max_step_s = value(p, 0, 100); },
      [](Scenario& s, FuzzedDataProvider& p) { s.quat_norm_gain_per_s = value(p, 0, 2); },
      [](Scenario& s, FuzzedDataProvider& p) { s.erk_handover_steps = p.ConsumeIntegralInRange(-1, 50); },
      [](Scenario& s, FuzzedDataProvider& p) { s.max_steps = p.ConsumeIntegralInRange<long>(-1, 200000); },
  };
  return table;
}

//! The fields added after the corpus was first grown (integrator choice, the polarisable
//! servicer, charging in the loop, sensing): a second table, applied after the first, so
//! that the committed corpus keeps its decoding of the first (measured with
//! tests/fuzz/coverage.sh: without it charging.cpp was 2 % covered).
const std::vector<Set>& extension_setters() {
  static const std::vector<Set> table = {
      [](Scenario& s, FuzzedDataProvider& p) {
        s.integrator = pick(p, {"lawson-dp5", "cvode-bdf+erk", "rk4"});
      },
      [](Scenario& s, FuzzedDataProvider& p) { s.servicer_spheres = p.ConsumeIntegralInRange(-1, 40); },
      [](Scenario& s, FuzzedDataProvider& p) { s.charging = p.ConsumeBool(); },
      [](Scenario& s, FuzzedDataProvider& p) {
        s.charging_plasma = pick(p, {"quiet", "disturbed", "severe", "stormy"});
      },
      [](Scenario& s, FuzzedDataProvider& p) { s.charging_I_beam_max_A = value(p, 0, 1e-1); },
      [](Scenario& s, FuzzedDataProvider& p) { s.charging_beam_energy_eV = value(p, 0, 1e6); },
      [](Scenario& s, FuzzedDataProvider& p) { s.charging_alpha = value(p, -0.5, 1.5); },
      [](Scenario& s, FuzzedDataProvider& p) { s.charging_I_emitter_max_A = value(p, 0, 1e-1); },
      [](Scenario& s, FuzzedDataProvider& p) { s.charging_tau_s = value(p, 0, 1); },
      [](Scenario& s, FuzzedDataProvider& p) { s.charging_sunlit_area_S_m2 = value(p, 0, 100); },
      [](Scenario& s, FuzzedDataProvider& p) { s.charging_sunlit_area_T_m2 = value(p, 0, 200); },
      [](Scenario& s, FuzzedDataProvider& p) { s.charging_area_T_m2 = value(p, 0, 500); },
      [](Scenario& s, FuzzedDataProvider& p) {
        if (p.ConsumeBool()) s.charging_sun_N = vec3(p, -1, 1);
        else s.charging_sun_N.reset();
      },
      [](Scenario& s, FuzzedDataProvider& p) { s.charging_eclipse = p.ConsumeBool(); },
      [](Scenario& s, FuzzedDataProvider& p) { s.charging_rtol = value(p, 1e-12, 1); },
      [](Scenario& s, FuzzedDataProvider& p) { s.charging_reuse_rtol = value(p, 0, 0.1); },
      [](Scenario& s, FuzzedDataProvider& p) {
        s.charging_transitions = pick(p, {"averaged", "resolved", "smoothed"});
      },
      [](Scenario& s, FuzzedDataProvider& p) { s.sensing_bias = value(p, -1, 1); },
      [](Scenario& s, FuzzedDataProvider& p) { s.sensing_gm_std = value(p, 0, 1); },
      [](Scenario& s, FuzzedDataProvider& p) { s.sensing_gm_tau_s = value(p, 0, 1e4); },
      [](Scenario& s, FuzzedDataProvider& p) { s.sensing_white_std = value(p, 0, 1); },
      [](Scenario& s, FuzzedDataProvider& p) { s.sensing_seed = p.ConsumeIntegral<int>(); },
  };
  return table;
}

//! The potential-law fields (issue 19): a third table, after the second, for the same reason.
const std::vector<Set>& law_setters() {
  static const std::vector<Set> table = {
      [](Scenario& s, FuzzedDataProvider& p) {
        s.potential_law = pick(p, {"energy", "momentum-energy", "minor-axis-energy", "greedy"});
      },
      [](Scenario& s, FuzzedDataProvider& p) { s.law_transverse_weight = value(p, -0.5, 1.5); },
      [](Scenario& s, FuzzedDataProvider& p) {
        if (p.ConsumeBool()) s.hold_N_m = vec3(p, -40, 40);
        else s.hold_N_m.reset();
      },
      [](Scenario& s, FuzzedDataProvider& p) { s.hold_slew_h = value(p, -1, 2000); },
      [](Scenario& s, FuzzedDataProvider& p) { s.hold_bandwidth_n = value(p, 0, 2000); },
      [](Scenario& s, FuzzedDataProvider& p) {
        if (p.ConsumeBool()) s.r0_H_m = vec3(p, -40, 40);
        else s.r0_H_m.reset();
      },
      [](Scenario& s, FuzzedDataProvider& p) {
        if (p.ConsumeBool()) s.v0_H_m_s = vec3(p, -0.1, 0.1);
        else s.v0_H_m_s.reset();
      },
      [](Scenario& s, FuzzedDataProvider& p) { s.keep_out_m = value(p, -1, 40); },
      [](Scenario& s, FuzzedDataProvider& p) { s.law_p = value(p, -1, 60); },
      [](Scenario& s, FuzzedDataProvider& p) { s.law_energy_cap = value(p, -1, 200); },
      [](Scenario& s, FuzzedDataProvider& p) { s.switch_hysteresis = value(p, -0.1, 1); },
  };
  return table;
}

//! The re-planned guidances' fields (guidance.hpp): a fourth table, after the third, so that the
//! committed corpus keeps decoding as before.
const std::vector<Set>& guidance_setters() {
  static const std::vector<Set> table = {
      // "replan": its planners check max_wall_s (reach.hpp's PlanDeadline; a tiny run with it
      // took 44 s under the fuzzer, past max_wall_s = 0.1 s, before they did).
      [](Scenario& s, FuzzedDataProvider& p) { s.guidance = pick(p, {"orbit", "hold", "teleport", "replan"}); },
      [](Scenario& s, FuzzedDataProvider& p) { s.replan_h = value(p, -1, 300); },
      [](Scenario& s, FuzzedDataProvider& p) { s.replan_when = pick(p, {"always", "stall", "never"}); },
      [](Scenario& s, FuzzedDataProvider& p) { s.hold_distance_m = value(p, -1, 60); },
      [](Scenario& s, FuzzedDataProvider& p) { s.hold_directions = p.ConsumeIntegralInRange<int>(-2, 30000); },
      [](Scenario& s, FuzzedDataProvider& p) { s.hold_stall_ratio = value(p, 0, 2000); },
      [](Scenario& s, FuzzedDataProvider& p) { s.hold_barrier_n = value(p, -1, 2e4); },
      [](Scenario& s, FuzzedDataProvider& p) { s.hold_barrier_band_m = value(p, -1, 200); },
  };
  return table;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  FuzzedDataProvider p(data, size);
  const std::vector<std::string> names = preset_names();
  const unsigned pick = p.ConsumeIntegral<unsigned char>() % (names.size() + 1);
  Scenario s = pick < names.size() ? preset(names[pick]) : Scenario();
  // Short runs by default: the horizon log-uniform on [0.05, 60] s (two in three inputs under
  // 5 s: switching, dwell, sampling and the ERK handover all act in the first seconds; the
  // cost of an execution is the integration), a coarse output grid; the optimizer cheap (one
  // or two starts, few evaluations). The bytes read are those of the earlier [1, 60] s draw,
  // so the committed corpus decodes to the same field changes.
  s.hours = kMinHorizon_s * std::pow(kMaxHorizon_s / kMinHorizon_s, (p.ConsumeFloatingPointInRange(1.0, 60.0) - 1) / 59) / 3600;
  s.output_dt_s = p.ConsumeFloatingPointInRange(1.0, 60.0);
  s.optimizer.starts = 1 + p.ConsumeIntegral<unsigned char>() % 2;
  s.optimizer.max_evals = 10 + p.ConsumeIntegral<unsigned char>() % 200;
  const int changes = p.ConsumeIntegral<unsigned char>() % 12;
  const auto& table = setters();
  for (int c = 0; c < changes && p.remaining_bytes() > 0; ++c)
    table[p.ConsumeIntegral<unsigned char>() % table.size()](s, p);
  const auto& more = extension_setters();
  const int more_changes = p.remaining_bytes() > 0 ? p.ConsumeIntegral<unsigned char>() % 10 : 0;
  for (int c = 0; c < more_changes && p.remaining_bytes() > 0; ++c)
    more[p.ConsumeIntegral<unsigned char>() % more.size()](s, p);
  const auto& laws = law_setters();
  const int law_changes = p.remaining_bytes() > 0 ? p.ConsumeIntegral<unsigned char>() % 8 : 0;
  for (int c = 0; c < law_changes && p.remaining_bytes() > 0; ++c)
    laws[p.ConsumeIntegral<unsigned char>() % laws.size()](s, p);
  const auto& guides = guidance_setters();
  const int guide_changes = p.remaining_bytes() > 0 ? p.ConsumeIntegral<unsigned char>() % 6 : 0;
  for (int c = 0; c < guide_changes && p.remaining_bytes() > 0; ++c)
    guides[p.ConsumeIntegral<unsigned char>() % guides.size()](s, p);
  // A removal's exit (Scenario::stop_T_ratio), read after the tables above so that the
  // committed corpus decodes as before: out of range, subnormal, or one that ends the run.
  if (p.remaining_bytes() > 0 && p.ConsumeBool())
    s.stop_T_ratio = p.ConsumeBool() ? value(p, -0.5, 1.5) : std::ldexp(1.0, -p.ConsumeIntegralInRange<int>(0, 1074));
  // The target's orbit block (Scenario::target_orbit), read last for the same reason.
  if (p.remaining_bytes() > 0) s.target_orbit = p.ConsumeBool();
  s.max_wall_s = kWallBudget_s;
  if (std::getenv("TOUCHLESS_FUZZ_DUMP")) dump(s);  // the decoded scenario, to reproduce a finding

  try {
    validate(s);
  } catch (const InvalidInput&) {
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "validate: unexpected exception type: %s\n", e.what());
    std::abort();
  } catch (...) {
    violated("validate: non-std exception");
  }
  // Long or large scenarios are validated only (the run would exceed the fuzzing budget).
  if (s.hours * 3600 > 60.0 || s.truth_spheres > 40 || s.optimizer.samples > 60) return 0;
  const std::clock_t c0 = std::clock();
  const auto cpu = [&] { return double(std::clock() - c0) / CLOCKS_PER_SEC; };
  try {
    const Result r = simulate(s);
    check_result(r, s, false);
  } catch (const InvalidInput&) {
  } catch (const SimulationError& e) {
    check_result(e.partial(), s, true);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "simulate: unexpected exception type: %s\n", e.what());
    std::abort();
  } catch (...) {
    violated("simulate: non-std exception");
  }
  if (cpu() > kWallBudget_s + kCpuSlack_s) violated("hang past the wall budget (CPU s)", cpu(), kWallBudget_s);
  return 0;
}
