// SPDX-License-Identifier: BSD-3-Clause
// A removal: the detumble engine's run, then the tractor engine from its last state
// (include/touchless/mission.hpp, docs/tractor.md §3.3).
#include "touchless/mission.hpp"

#include <chrono>
#include <cmath>
#include <limits>

#include "touchless/control.hpp"
#include "touchless/errors.hpp"
#include "touchless/mass.hpp"

namespace touchless {

namespace {
const char* kScenario = "phases[0].scenario.";

void require_same(const std::string& field, double scenario_value, double tug_value, const char* tug_field) {
  if (scenario_value != tug_value)
    detail::fail(kScenario + field, scenario_value,
                 std::string("differs from the tug's ") + tug_field + " = " + detail::to_str(tug_value) +
                     " (one craft for the whole removal)");
}
}  // namespace

void validate_removal(const Scenario& d, const tractor::TugSettings& base) {
  using tractor::TugTarget;
  if (base.target_model != TugTarget::BoxAndPanel)
    throw InvalidInput("target_model", "sphere", "a removal's target tumbles: use target_model = 'box-and-panel'");
  if (d.relative_motion != RelativeMotion::Orbit)
    throw InvalidInput(std::string(kScenario) + "relative_motion", "fixed-inertial",
                       "a removal flies a relative orbit: use relative_motion = 'orbit'");
  require_same("servicer_radius_m", d.servicer_radius_m, base.servicer_radius_m, "servicer_radius_m");
  require_same("servicer_mass_kg", d.servicer_mass_kg, base.servicer_mass_kg, "servicer_mass_kg");
  require_same("k_c", d.k_c, base.k_c, "k_c");
  // The target's orbit block is integrated with the engine's GM; the tug continues from it.
  if (d.target_orbit && base.mu_m3_s2 != kMuEarth_m3_s2)
    detail::fail("mu_m3_s2", base.mu_m3_s2,
                 "the detumble phase's target_orbit uses the Earth's GM " + detail::to_str(kMuEarth_m3_s2) +
                     " m^3/s^2: the tug must continue with the same");
  const MassProperties mp = target_mass_properties(d), bp = box_and_panel();
  require_same("target_mass_kg", mp.mass_kg, bp.mass_kg, "box-and-panel mass");
  if (!((mp.inertia_cm_B - bp.inertia_cm_B).norm() <= 1e-9 * bp.inertia_cm_B.norm()) ||
      !((mp.cm_B_m - bp.cm_B_m).norm() <= 1e-9))
    throw InvalidInput(std::string(kScenario) + "offset_mass", "(mass properties)",
                       "the detumble target's inertia or CM differs from the tug's box-and-panel (eq 5)");
  for (const auto& [n, v] : {std::pair<const char*, double>{"e0", base.e0}, {"i0_deg", base.i0_deg},
                             {"raan0_deg", base.raan0_deg}, {"argp0_deg", base.argp0_deg}, {"f0_deg", base.f0_deg}})
    if (v != 0) detail::fail(n, v, "a removal flies the detumble phase's circular equatorial orbit: must be 0");
}

tractor::Handover handover_state(const Result& r, const tractor::TugSettings& base) {
  if (r.size() == 0) throw InvalidInput("detumble", "no samples", "nothing to hand over");
  const Eigen::Index i = r.size() - 1;
  const Scenario& s = r.scenario;
  const double n = s.mean_motion_rad_s, t = r.t_s[i];
  const double a = std::cbrt(base.mu_m3_s2 / (n * n));
  const CosSin nt = cos_sin(n * t);
  const Eigen::Matrix3d NH = dcm_NH(nt);
  tractor::Handover h;
  h.t_s = t;
  h.r_T_N = a * Eigen::Vector3d(nt.c, nt.s, 0);
  h.v_T_N = a * n * Eigen::Vector3d(-nt.s, nt.c, 0);
  // Scenario::target_orbit: where the electrostatic reaction moved the target (else zero).
  h.r_T_N += r.target_dr_N_m.row(i).transpose();
  h.v_T_N += r.target_dv_N_m_s.row(i).transpose();
  const Eigen::Vector3d r_H = r.r_H_m.row(i).transpose(), v_H = r.v_H_m_s.row(i).transpose();
  // r_H = r_S - r_T in the rotating H; rho = r_T - r_S; its inertial rate by the transport theorem.
  h.rho_N = -(NH * r_H);
  h.rhod_N = -(NH * (v_H + Eigen::Vector3d(0, 0, n).cross(r_H)));
  h.quat_BN = r.quat_BN.row(i).transpose().normalized();  // the engine's is unit to its tolerance
  h.omega_BN_B = r.omega_BN_B.row(i).transpose();
  h.dv_S_m_s = r.dV_m_s[i];
  h.m_S_kg = std::isfinite(base.isp_s) ? base.servicer_mass_kg * std::exp(-h.dv_S_m_s / (base.isp_s * tractor::kG0_m_s2))
                                       : base.servicer_mass_kg;
  h.T0_J = r.T_J[0];
  h.detumbled = r.completed && r.stats.exit == "T-ratio";
  h.phase_index = 1;
  return h;
}

RemovalResult run_removal(const Scenario& detumble, const tractor::TugSettings& base,
                          const std::vector<tractor::TugPhase>& phases) {
  const auto wall0 = std::chrono::steady_clock::now();
  validate(detumble);
  if (!(detumble.stop_T_ratio > 0))
    detail::fail(std::string(kScenario) + "stop_T_ratio", detumble.stop_T_ratio,
                 "a removal's detumble phase needs its exit T_ratio (> 0)");
  validate_removal(detumble, base);
  tractor::validate_mission(base, phases, 1, true);

  RemovalResult out;
  tractor::PhaseSummary sum;
  sum.name = detumble.name;
  sum.kind = "detumble";
  try {
    out.detumble = simulate(detumble);
    sum.exit = out.detumble.stats.exit == "T-ratio" ? "detumbled" : "time";
  } catch (const SimulationError& e) {
    out.detumble = e.partial();
    sum.exit = "failed";
    out.mission.status = "failed";
    out.mission.message = "phase '" + detumble.name + "': " + e.what();
  }
  const Result& d = out.detumble;
  if (d.size() > 0) {
    const Eigen::Index last = d.size() - 1;
    sum.t_end_s = d.t_s[last];
    sum.dv_S_m_s = d.dV_m_s[last];
    sum.T_ratio_end = d.T_J[0] > 0 ? d.T_J[last] / d.T_J[0] : 0.0;
    sum.separation_min_m = d.stats.min_separation_m;
    sum.separation_max_m = d.r_H_m.rowwise().norm().maxCoeff();
    sum.delta_a_m = d.target_delta_a_m[last];  // 0 without Scenario::target_orbit
  }
  sum.switches = d.stats.switches;
  sum.beam_energy_J = d.stats.charging_beam_energy_J;
  const double m0 = base.servicer_mass_kg;
  if (sum.exit == "failed" || d.size() == 0) {
    tractor::TugResult& m = out.mission;
    m.samples.resize(0, Eigen::Index(tractor::tug_columns().size()));
    m.t_end_s = sum.t_end_s;
    m.dv_S_m_s = sum.dv_S_m_s;
    m.delta_a_m = sum.delta_a_m;
    m.min_separation_m = sum.separation_min_m;
    m.max_separation_m = sum.separation_max_m;
    m.T_rot_ratio = sum.T_ratio_end;
    m.phases.push_back(sum);
    for (const auto& p : phases) {
      tractor::PhaseSummary q;
      q.name = p.name;
      q.kind = tractor::phase_kind_name(p.kind);
      q.exit = "not-started";
      q.t_start_s = q.t_end_s = sum.t_end_s;
      m.phases.push_back(q);
    }
  } else {
    const tractor::Handover h = handover_state(d, base);
    sum.propellant_kg = m0 - h.m_S_kg;
    out.mission = tractor::run_mission_from(base, phases, h, 1);
    tractor::TugResult& m = out.mission;
    m.phases.insert(m.phases.begin(), sum);
    m.delta_a_m += sum.delta_a_m;  // the whole removal's rise, the detumble's included
    m.min_separation_m = std::min(m.min_separation_m, sum.separation_min_m);
    m.max_separation_m = std::max(m.max_separation_m, sum.separation_max_m);
    m.steps += d.stats.steps;
    m.rhs_evals += d.stats.rhs_evals;
  }
  out.mission.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return out;
}

}  // namespace touchless
