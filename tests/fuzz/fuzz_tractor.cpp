// SPDX-License-Identifier: BSD-3-Clause
// libFuzzer target: validate(TugSettings) and a short run_tug / run_mission / run_removal (<= 0.05 d simulated,
// wall budget 0.1 s) from byte-decoded settings: the defaults or the reference scenario, then a
// sequence of (field, value) changes, then optionally a few phases. The outcome must be a result
// with finite samples (a failed run included) or an InvalidInput: never a crash, a NaN sample, a
// hang or another exception type.
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "fuzz_common.hpp"
#include "touchless/mission.hpp"
#include "touchless/scenario.hpp"
#include "touchless/tractor.hpp"

using namespace touchless;
using namespace touchless::tractor;
using touchless::fuzz::dump;
using touchless::fuzz::value;
using touchless::fuzz::violated;

namespace {

void set_field(TugSettings& s, FuzzedDataProvider& p) {
  switch (p.ConsumeIntegralInRange<int>(0, 27)) {
    case 0: s.servicer_mass_kg = value(p, 10, 5000); break;
    case 1: s.target_mass_kg = p.ConsumeBool() ? 3000.0 : value(p, 10, 10000); break;
    case 2: s.servicer_radius_m = value(p, 0.1, 8); break;
    case 3: s.target_radius_m = value(p, 0.1, 8); break;
    case 4: s.phi_S_V = value(p, -5e4, 5e4); break;
    case 5: s.phi_T_V = value(p, -5e4, 5e4); break;
    case 6: s.a0_m = value(p, 6.5e6, 5e7); break;
    case 7: s.e0 = value(p, 0, 0.99); break;
    case 8: s.i0_deg = value(p, -180, 180); break;
    case 9: s.f0_deg = value(p, -360, 360); break;
    case 10: s.rho0_H_m = Vector3d(value(p, -60, 60), value(p, -60, 60), value(p, -60, 60)); break;
    case 11: s.j2 = p.ConsumeBool(); break;
    case 12: s.sun = p.ConsumeBool(); s.moon = p.ConsumeBool(); break;
    case 13: s.srp = p.ConsumeBool(); break;
    case 14: s.law = p.ConsumeBool() ? TugLaw::Engine : TugLaw::Reference; break;
    case 15: s.K_diag = Vector3d(value(p, 0, 1e-5), value(p, 0, 1e-5), value(p, 0, 1e-5)); break;
    case 16: s.P_diag = Vector3d(value(p, 0, 1e-2), value(p, 0, 1e-2), value(p, 0, 1e-2)); break;
    case 17: s.L_r_m = value(p, 5, 60); break;
    case 18: s.theta_r_deg = value(p, -360, 360); s.phi_r_deg = value(p, -100, 100); break;
    case 19: s.force_limit_N = value(p, 1e-5, 1); break;
    case 20: s.isp_s = value(p, 1, 1e4); break;
    case 21: s.target_model = p.ConsumeBool() ? TugTarget::BoxAndPanel : TugTarget::Sphere; break;
    case 22: s.omega0_BN_B_rad_s = Vector3d(value(p, -5, 5), value(p, -5, 5), value(p, -5, 5)) * (kPi / 180); break;  // [deg/s] decoded
    case 23: s.potential_law = TugPotential(p.ConsumeIntegralInRange<int>(0, 1)); break;
    case 24: s.detumble_depth = value(p, 0, 1); s.detumble_layer = value(p, 0, 1); break;
    case 25: s.delta_a_target_m = value(p, 0, 100); s.detumble_ratio_target = value(p, 0, 1); break;
    case 26: s.output_dt_s = value(p, 1, 3600); break;
    default: s.rtol = value(p, 1e-12, 1e-4); break;
  }
}

void check(const TugResult& r) {
  if (r.samples.rows() < 1) violated("a result has samples");
  if (!r.samples.allFinite()) {
    std::fprintf(stderr, "non-finite samples, status %s: %s\nnon-finite columns:", r.status.c_str(), r.message.c_str());
    for (size_t c = 0; c < tug_columns().size(); ++c)
      if (!r.samples.col(Eigen::Index(c)).allFinite()) std::fprintf(stderr, " %s", tug_columns()[c].c_str());
    std::fprintf(stderr, "\n");
    violated("samples finite");
  }
  if (r.status == "failed" && r.message.empty()) violated("a failed run names its cause");
  for (Eigen::Index i = 1; i < r.samples.rows(); ++i)
    if (r.samples(i, 0) < r.samples(i - 1, 0)) violated("sample times increase", r.samples(i - 1, 0), r.samples(i, 0));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  FuzzedDataProvider p(data, size);
  TugSettings s = p.ConsumeBool() ? reference_scenario() : TugSettings{};
  s.hours = 24 * p.ConsumeFloatingPointInRange(1e-4, 0.05);
  s.max_wall_s = 0.1;
  const int n = p.ConsumeIntegralInRange<int>(0, 12);
  for (int i = 0; i < n; ++i) set_field(s, p);
  s.hours = std::min(s.hours, 24 * 0.05);  // keep every execution short
  if (std::getenv("TOUCHLESS_FUZZ_DUMP")) dump(s);  // the decoded settings, to reproduce a finding
  try {
    if (p.ConsumeBool()) {
      check(run_tug(s));
    } else {
      std::vector<TugPhase> phases(p.ConsumeIntegralInRange<int>(0, 3));
      for (auto& ph : phases) {
        ph.kind = PhaseKind(p.ConsumeIntegralInRange<int>(0, 1));
        ph.L_r_m = value(p, 5, 60);
        ph.phi_S_V = value(p, -3e4, 3e4);
        ph.phi_T_V = value(p, -3e4, 3e4);
        ph.potential_law = TugPotential(p.ConsumeIntegralInRange<int>(0, 1));
        ph.max_hours = 24 * p.ConsumeFloatingPointInRange(1e-4, 0.02);
        ph.T_ratio = value(p, 0, 1);
        ph.requires_detumbled = p.ConsumeBool();
        ph.arc_step_deg = p.ConsumeBool() ? value(p, -10, 120) : 0.0;
      }
      if (p.remaining_bytes() > 0 && p.ConsumeBool()) {
        // A removal (mission.hpp): fig8's detumble for a few seconds, then the phases; the
        // craft made to match the tug's settings most of the time, so the run goes past the
        // checks of validate_removal.
        Scenario d = preset("fig8");
        d.hours = p.ConsumeFloatingPointInRange(2e-4, 2e-3);
        d.output_dt_s = 0.25;
        d.stop_T_ratio = value(p, -0.1, 1.1);
        if (p.ConsumeBool()) d.guidance = "hold", d.replan_h = 1e-4, d.hold_directions = 8;
        if (p.ConsumeBool()) {
          s.target_model = TugTarget::BoxAndPanel, s.target_mass_kg = 3000;
          s.servicer_radius_m = d.servicer_radius_m, s.servicer_mass_kg = d.servicer_mass_kg, s.k_c = d.k_c;
        }
        const RemovalResult r = run_removal(d, s, phases);
        if (r.mission.phases.empty() || r.mission.phases[0].kind != "detumble") violated("a removal's phase 0 is its detumble");
        if (r.mission.phases[0].exit == "failed") {
          if (r.mission.status != "failed" || r.mission.message.empty()) violated("a failed detumble fails the removal");
        } else {
          check(r.mission);
          if (!(r.detumble.size() > 0) || r.mission.samples(0, 0) != r.detumble.t_s[r.detumble.size() - 1])
            violated("the tug starts where the detumble ended");
        }
      } else {
        check(run_mission(s, phases));
      }
    }
  } catch (const InvalidInput&) {
    // refused, naming the field: fine
  }
  return 0;
}
