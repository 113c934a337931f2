// SPDX-License-Identifier: BSD-3-Clause
// Scenario validation and the paper presets (docs/model.md §7).
#include "touchless/scenario.hpp"

#include <algorithm>
#include <cmath>

#include "touchless/charging.hpp"
#include "touchless/geometry.hpp"

namespace touchless {

namespace {
constexpr double kMinMeanMotion_rad_s = 1e-8, kMaxMeanMotion_rad_s = 0.1;
}  // namespace


using detail::fail;
using detail::require_finite;
using detail::require_nonnegative;
using detail::require_positive;

namespace {
//! Largest explicit model accepted (the dense elastance is factored once: n^3 / 3 flops).
constexpr Eigen::Index kMaxModelSpheres = 5000;
}  // namespace

void validate_sphere_model(const SphereModel& m, const std::string& field, double k_c, double rcond_min) {
  const Eigen::Index n = m.radius_m.size();
  if (n < 1) fail(field + ".radius_m.size", 0, "a sphere model needs at least one sphere");
  if (n > kMaxModelSpheres)
    fail(field + ".radius_m.size", double(n), "more than " + std::to_string(kMaxModelSpheres) + " spheres");
  if (m.position_O_m.cols() != n)
    fail(field + ".position_O_m.rows", double(m.position_O_m.cols()),
         "must equal the number of radii (" + std::to_string(n) + "), one [x, y, z] per sphere");
  for (Eigen::Index i = 0; i < n; ++i) {
    const std::string f = field + ".radius_m[" + std::to_string(i) + "]";
    require_positive(f, m.radius_m[i]);
    if (!std::isfinite(1.0 / m.radius_m[i])) fail(f, m.radius_m[i], "too small: 1/R overflows");
    for (int a = 0; a < 3; ++a)
      require_finite(field + ".position_O_m[" + std::to_string(i) + "][" + std::to_string(a) + "]",
                     m.position_O_m(a, i));
  }
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = i + 1; j < n; ++j)
      if ((m.position_O_m.col(i) - m.position_O_m.col(j)).squaredNorm() == 0.0)
        fail(field + ".position_O_m[" + std::to_string(j) + "]", double(j),
             "shares its centre with sphere " + std::to_string(i));
  // The target elastance must be positive definite and well conditioned (as the engine needs).
  try {
    const SphereSet<Eigen::Dynamic> set(m.radius_m, m.position_O_m, field);
    const MsmInteraction<Eigen::Dynamic> check(set, SphereSet<1>(VectorN<1>::Ones(), Positions<1>::Zero()), k_c,
                                               rcond_min);
  } catch (const InvalidInput& e) {
    throw InvalidInput(field + "." + e.field(), "model '" + m.name + "'", e.what());
  }
}

int truth_sphere_count(const Scenario& s) {
  return s.truth_model ? int(s.truth_model->size()) : s.truth_spheres;
}
int control_sphere_count(const Scenario& s) {
  return s.control_model ? int(s.control_model->size()) : s.control_spheres;
}

namespace {
SphereSet<Eigen::Dynamic> default_spheres_from_O(const Scenario& s, int n) {
  if (s.target == TargetKind::Cylinder) return cylinder_msm_model_from_center(n);
  return n > 3 ? generated_msm_model_from_bus(n) : msm_model_from_bus(n);
}
SphereSet<Eigen::Dynamic> model_spheres(const SphereModel& m, const std::string& field) {
  return SphereSet<Eigen::Dynamic>(m.radius_m, m.position_O_m, field);
}
}  // namespace

SphereSet<Eigen::Dynamic> truth_spheres_from_O(const Scenario& s) {
  return s.truth_model ? model_spheres(*s.truth_model, "truth_model") : default_spheres_from_O(s, s.truth_spheres);
}
SphereSet<Eigen::Dynamic> control_spheres_from_O(const Scenario& s) {
  return s.control_model ? model_spheres(*s.control_model, "control_model")
                         : default_spheres_from_O(s, s.control_spheres);
}

void validate(const Scenario& s) {
  const bool cylinder = s.target == TargetKind::Cylinder;
  if (s.target != TargetKind::BoxAndPanel && !cylinder) fail("target", double(int(s.target)), "unknown target");
  if (cylinder && s.offset_mass != OffsetMass::Bus)
    throw InvalidInput("offset_mass", "x-edge", "the offset mass belongs to the box-and-panel target, not the cylinder");
  if (s.truth_model) {
    validate_sphere_model(*s.truth_model, "truth_model", s.k_c, s.rcond_min);
  } else if (cylinder) {
    if (s.truth_spheres < 1 || s.truth_spheres > 5 || s.truth_spheres == 4)
      fail("truth_spheres", s.truth_spheres,
           "the cylinder's fitted models have 1, 2, 3 or 5 spheres; give truth_model for others");
  } else if (s.truth_spheres < 1 || s.truth_spheres > 400 || (s.truth_spheres > 3 && s.truth_spheres < 10)) {
    fail("truth_spheres", s.truth_spheres, "must be 1..3 (paper Table 3) or 10..400 (generated model)");
  }
  if (s.control_model) validate_sphere_model(*s.control_model, "control_model", s.k_c, s.rcond_min);
  else if (cylinder ? (s.control_spheres < 1 || s.control_spheres > 5 || s.control_spheres == 4)
                    : (s.control_spheres < 1 || s.control_spheres > 3))
    fail("control_spheres", s.control_spheres,
         cylinder ? "must be 1, 2, 3 or 5 (the cylinder's fitted models); give control_model for others"
                  : "must be 1, 2 or 3 (paper Table 3); give control_model for others");
  if (s.target_mass_kg && !(*s.target_mass_kg >= 1e-3 && *s.target_mass_kg <= 1e12))
    fail("target_mass_kg", *s.target_mass_kg, "must be in [1e-3, 1e12] kg (or None: the target's mass model)");
  if (s.believed_cm_B_m) detail::require_finite_vec("believed_cm_B_m", *s.believed_cm_B_m);
  require_positive("servicer_radius_m", s.servicer_radius_m);
  if (s.servicer_spheres < 1 || s.servicer_spheres > 400)
    fail("servicer_spheres", s.servicer_spheres, "must be in 1..400");
  if (!(s.servicer_mass_kg >= 1e-3 && s.servicer_mass_kg <= 1e12))
    fail("servicer_mass_kg", s.servicer_mass_kg, "must be in [1e-3, 1e12] kg");
  require_positive("k_c", s.k_c);
  // SI only (found by fuzz_simulate: k_c = 9e-307 passed and the MSM overflowed in the run).
  if (!(s.k_c >= 1e-3 * kCoulomb && s.k_c <= 1e3 * kCoulomb))
    fail("k_c", s.k_c, "must be within a factor 1e3 of 8.99e9 N m^2/C^2 (SI units)");
  if (!(s.rcond_min >= 0 && s.rcond_min < 1)) fail("rcond_min", s.rcond_min, "must be in [0, 1)");
  if (!(std::abs(s.phi_T_V) <= kPhiMaxAbs)) fail("phi_T_V", s.phi_T_V, "must be finite with |phi| <= 1e9 V");
  // Below a microvolt the switching function underflows to noise; 0 is allowed (no control).
  if (s.phi_T_V != 0 && std::abs(s.phi_T_V) < 1e-6)
    fail("phi_T_V", s.phi_T_V, "must be 0 or at least 1e-6 V in magnitude");
  if (s.phi_max_V < 1e-6) fail("phi_max_V", s.phi_max_V, "must be at least 1e-6 V");
  if (!(s.phi_max_V > 0 && s.phi_max_V <= kPhiMaxAbs)) fail("phi_max_V", s.phi_max_V, "must be in (0, 1e9] V");
  if (!(s.saturation_eps > 0 && s.saturation_eps <= 1)) fail("saturation_eps", s.saturation_eps, "must be in (0, 1]");
  require_positive("omega_sat_rad_s", s.omega_sat_rad_s);
  require_positive("control_period_s", s.control_period_s);
  require_nonnegative("dwell_s", s.dwell_s);
  if (s.timing == ControlTiming::Continuous && s.dwell_s == 0.0)
    fail("dwell_s", s.dwell_s,
         "continuous control needs a minimum dwell > 0: the ideal law slides and switches without bound (docs/model.md §5)");
  if (s.r0_H_m) detail::require_finite_vec("r0_H_m", *s.r0_H_m);
  if (s.v0_H_m_s) detail::require_finite_vec("v0_H_m_s", *s.v0_H_m_s);
  if ((s.r0_H_m || s.v0_H_m_s) && s.relative_motion != RelativeMotion::Orbit)
    throw InvalidInput(s.r0_H_m ? "r0_H_m" : "v0_H_m_s", "given", "an initial relative state needs relative_motion = 'orbit'");
  require_nonnegative("keep_out_m", s.keep_out_m);
  if (s.hold_N_m) {
    detail::require_finite_vec("hold_N_m", *s.hold_N_m);
    if (s.relative_motion != RelativeMotion::Orbit)
      throw InvalidInput("hold_N_m", "given", "a hold point needs relative_motion = 'orbit'");
  }
  if (!(s.hold_slew_h > 0 && s.hold_slew_h <= 1000)) fail("hold_slew_h", s.hold_slew_h, "must be in (0, 1000] h");
  if (!(s.hold_bandwidth_n >= 1 && s.hold_bandwidth_n <= 1000))
    fail("hold_bandwidth_n", s.hold_bandwidth_n, "must be in [1, 1000]");
  if (!(s.hold_barrier_n == 0 || (s.hold_barrier_n >= 10 && s.hold_barrier_n <= 1e4)))
    fail("hold_barrier_n", s.hold_barrier_n, "must be 0 (off) or in [10, 1e4]");
  if (!(s.hold_barrier_band_m > 0 && s.hold_barrier_band_m <= 100))
    fail("hold_barrier_band_m", s.hold_barrier_band_m, "must be in (0, 100] m");
  if (s.guidance != "orbit" && s.guidance != "hold" && s.guidance != "replan")
    throw InvalidInput("guidance", s.guidance, "must be 'orbit', 'hold' or 'replan'");
  if (!(s.replan_h > 0 && s.replan_h <= 1e4)) fail("replan_h", s.replan_h, "must be in (0, 1e4] h");
  if (s.replan_when != "always" && s.replan_when != "stall")
    throw InvalidInput("replan_when", s.replan_when, "must be 'always' or 'stall'");
  if (!(s.hold_distance_m >= 0 && s.hold_distance_m <= 1e7))
    fail("hold_distance_m", s.hold_distance_m, "must be 0 (1.02 x the keep-out) or a distance in (0, 1e7] m");
  if (s.hold_directions < 1 || s.hold_directions > 20000)
    fail("hold_directions", s.hold_directions, "must be in [1, 20000]");
  if (!(s.hold_stall_ratio >= 1 && s.hold_stall_ratio <= 1e3))
    fail("hold_stall_ratio", s.hold_stall_ratio, "must be in [1, 1e3]");
  if (s.guidance == "hold" || s.guidance == "replan") {
    if (s.relative_motion != RelativeMotion::Orbit)
      throw InvalidInput("guidance", s.guidance, "guidance '" + s.guidance + "' needs relative_motion = 'orbit'");
    if (s.hold_N_m)
      throw InvalidInput("hold_N_m", "given", "guidance '" + s.guidance + "' plans itself: hold_N_m must be None");
  }
  if (s.potential_law != "energy" && s.potential_law != "momentum-energy" && s.potential_law != "minor-axis-energy")
    throw InvalidInput("potential_law", s.potential_law, "must be 'energy', 'momentum-energy' or 'minor-axis-energy'");
  if (!(s.law_transverse_weight >= 0 && s.law_transverse_weight <= 1))
    fail("law_transverse_weight", s.law_transverse_weight, "must be in [0, 1]");
  if (!(s.law_p >= 1 && s.law_p <= 50)) fail("law_p", s.law_p, "must be in [1, 50]");
  if (!(s.law_energy_cap == 0 || (s.law_energy_cap >= 1 && s.law_energy_cap <= 100)))
    fail("law_energy_cap", s.law_energy_cap, "must be 0 (no cap) or in [1, 100] (a multiple of T0)");
  if (!(s.switch_hysteresis >= 0 && s.switch_hysteresis <= 0.5))
    fail("switch_hysteresis", s.switch_hysteresis, "must be in [0, 0.5]");
  require_positive("mean_motion_rad_s", s.mean_motion_rad_s);
  // Found by fuzz_simulate: n = 2.9e-319 (subnormal) passed, and the LROE of the partial
  // result (which divide by n) were inf and NaN.
  if (!(s.mean_motion_rad_s >= kMinMeanMotion_rad_s && s.mean_motion_rad_s <= kMaxMeanMotion_rad_s))
    fail("mean_motion_rad_s", s.mean_motion_rad_s,
         "must be within [1e-8, 0.1] rad/s (orbital periods from 63 s to 20 years)");
  detail::require_finite_vec("X_r_m", s.X_r_m);
  require_nonnegative("lroe_gain_scale", s.lroe_gain_scale);
  detail::require_finite_vec("fixed_offset_N_m", s.fixed_offset_N_m);
  require_positive("optimizer.r_star_m", s.optimizer.r_star_m);
  if (!(s.optimizer.upper_bound_m > s.optimizer.r_star_m / 2) || !std::isfinite(s.optimizer.upper_bound_m))
    fail("optimizer.upper_bound_m", s.optimizer.upper_bound_m, "must be finite and > r_star_m / 2");
  if (s.optimizer.samples < 3) fail("optimizer.samples", s.optimizer.samples, "must be >= 3");
  if (s.optimizer.starts < 1) fail("optimizer.starts", s.optimizer.starts, "must be >= 1");
  require_positive("optimizer.xtol_rel", s.optimizer.xtol_rel);
  if (s.optimizer.max_evals < 10) fail("optimizer.max_evals", s.optimizer.max_evals, "must be >= 10");
  detail::require_finite_vec("omega0_BN_B_rad_s", s.omega0_BN_B_rad_s);
  if (s.omega0_BN_B_rad_s.norm() > 1.0)
    fail("omega0_BN_B_rad_s.norm", s.omega0_BN_B_rad_s.norm(), "tumble above 1 rad/s (57 deg/s) is outside the model");
  validate_quaternion(s.quat0_BN, "quat0_BN");
  if (!(s.hours > 0) || !std::isfinite(s.hours) || s.hours > 24.0 * 366)
    fail("hours", s.hours, "must be in (0, 8784]");
  if (!(s.stop_T_ratio == 0 || (s.stop_T_ratio >= 1e-12 && s.stop_T_ratio < 1)))
    fail("stop_T_ratio", s.stop_T_ratio, "must be 0 (none) or in [1e-12, 1)");
  if (s.target_orbit && s.relative_motion == RelativeMotion::FixedInertial)
    throw InvalidInput("target_orbit", "true",
                       "the fixed inertial offset has no orbit (relative_motion = 'fixed-inertial'): use 'orbit'");
  require_positive("output_dt_s", s.output_dt_s);
  if (s.output_dt_s > s.hours * 3600) fail("output_dt_s", s.output_dt_s, "exceeds the run duration");
  if (s.hours * 3600 / s.output_dt_s > 5e7)
    fail("output_dt_s", s.output_dt_s, "gives more than 5e7 output samples");
  // The event loop merges instants closer than 1e-9 t; a dwell or control period near that
  // spins it without advancing time (found by fuzz_simulate: a hang past the wall budget).
  const double min_event_s = std::max(1e-3, 1e-8 * s.hours * 3600);
  if (s.timing == ControlTiming::Sampled && s.control_period_s < min_event_s)
    fail("control_period_s", s.control_period_s,
         "must be at least " + detail::to_str(min_event_s) + " s (1 ms, and 1e-8 of the run duration)");
  if (s.dwell_s > 0 && s.dwell_s < min_event_s)
    fail("dwell_s", s.dwell_s,
         "must be 0 or at least " + detail::to_str(min_event_s) + " s (1 ms, and 1e-8 of the run duration)");
  if (!(s.rtol >= 1e-14 && s.rtol <= 1e-2)) fail("rtol", s.rtol, "must be in [1e-14, 1e-2]");
  require_positive("atol_quat", s.atol_quat);
  require_positive("atol_omega_rad_s", s.atol_omega_rad_s);
  require_positive("atol_r_m", s.atol_r_m);
  require_positive("atol_v_m_s", s.atol_v_m_s);
  require_positive("atol_dv_m_s", s.atol_dv_m_s);
  require_nonnegative("max_step_s", s.max_step_s);
  if (s.integrator != "cvode-bdf+erk" && s.integrator != "lawson-dp5")
    throw InvalidInput("integrator", s.integrator, "unknown integrator; known: cvode-bdf+erk, lawson-dp5");
  if (s.erk_handover_steps < 0) fail("erk_handover_steps", s.erk_handover_steps, "must be >= 0");
  if (!(s.quat_norm_gain_per_s >= 0 && s.quat_norm_gain_per_s <= 1))
    fail("quat_norm_gain_per_s", s.quat_norm_gain_per_s, "must be in [0, 1] 1/s");
  if (s.max_steps < 0) fail("max_steps", double(s.max_steps), "must be >= 0 (0: no budget)");
  require_nonnegative("max_wall_s", s.max_wall_s);
  // Charging in the loop (docs/charging.md "In the engine").
  charging::plasma_preset(s.charging_plasma, "charging_plasma");
  require_nonnegative("charging_I_beam_max_A", s.charging_I_beam_max_A);
  require_positive("charging_beam_energy_eV", s.charging_beam_energy_eV);
  if (!(s.charging_alpha >= 0 && s.charging_alpha <= 1)) fail("charging_alpha", s.charging_alpha, "must be in [0, 1]");
  require_nonnegative("charging_I_emitter_max_A", s.charging_I_emitter_max_A);
  require_positive("charging_tau_s", s.charging_tau_s);
  require_positive("charging_area_T_m2", s.charging_area_T_m2);
  if (s.charging_sun_N) {
    detail::require_finite_vec("charging_sun_N", *s.charging_sun_N);
    if (!(s.charging_sun_N->norm() > 0)) fail("charging_sun_N", 0.0, "must be a non-zero direction");
    if (s.charging_sunlit_area_S_m2 != 0 || s.charging_sunlit_area_T_m2 != 0)
      fail("charging_sunlit_area_T_m2", s.charging_sunlit_area_T_m2,
           "must be 0 (with charging_sunlit_area_S_m2) when charging_sun_N sets the sunlit areas");
    // The largest projected area over all directions: |A| for boxes, hypot(D L, pi R^2) for the cylinder.
    const double A_max = s.target == TargetKind::Cylinder
                             ? std::hypot(kCylinderDiameterM * kCylinderLengthM,
                                          kPi * 0.25 * kCylinderDiameterM * kCylinderDiameterM)
                             : charging::box_and_panel_face_areas_m2().norm();
    if (A_max > s.charging_area_T_m2)
      fail("charging_area_T_m2", s.charging_area_T_m2,
           "is below the target's largest projected area " + detail::to_str(A_max) + " m^2 (charging_sun_N)");
  }
  if (!(s.charging_rtol >= 1e-10 && s.charging_rtol <= 1e-2))
    fail("charging_rtol", s.charging_rtol, "must be in [1e-10, 1e-2]");
  if (!(std::abs(s.sensing_bias) <= 0.5)) fail("sensing_bias", s.sensing_bias, "must be in [-0.5, 0.5]");
  if (!(s.sensing_gm_std >= 0 && s.sensing_gm_std <= 0.5))
    fail("sensing_gm_std", s.sensing_gm_std, "must be in [0, 0.5]");
  if (!(s.sensing_white_std >= 0 && s.sensing_white_std <= 0.5))
    fail("sensing_white_std", s.sensing_white_std, "must be in [0, 0.5]");
  require_positive("sensing_gm_tau_s", s.sensing_gm_tau_s);
  if (!(s.charging_reuse_rtol >= 0 && s.charging_reuse_rtol <= 1e-2))
    fail("charging_reuse_rtol", s.charging_reuse_rtol, "must be in [0, 1e-2]");
  if (s.charging_transitions != "averaged" && s.charging_transitions != "resolved")
    throw InvalidInput("charging_transitions", s.charging_transitions, "unknown mode; known: averaged, resolved");
  require_nonnegative("charging_sunlit_area_S_m2", s.charging_sunlit_area_S_m2);
  require_nonnegative("charging_sunlit_area_T_m2", s.charging_sunlit_area_T_m2);
  if (s.charging_sunlit_area_T_m2 > s.charging_area_T_m2)
    fail("charging_sunlit_area_T_m2", s.charging_sunlit_area_T_m2, "exceeds the collecting area charging_area_T_m2");
  if (s.charging_sunlit_area_S_m2 > 4 * kPi * s.servicer_radius_m * s.servicer_radius_m)
    fail("charging_sunlit_area_S_m2", s.charging_sunlit_area_S_m2, "exceeds the servicer's area 4 pi R_S^2");
  // Last: needs the validated sphere counts, orbit and duration (src/geometry.cpp).
  check_geometry(s);
}

std::vector<std::string> preset_names() {
  return {"fig6", "fig6-lf", "fig8", "fig8-lf", "fig10", "fig12", "fig14", "cylinder"};
}

Scenario preset(const std::string& name) {
  Scenario s;
  s.name = name;
  const Eigen::Vector3d w68(0.9, 1.7, -0.6);
  if (name == "fig6" || name == "fig6-lf") {
    s.omega0_BN_B_rad_s = Eigen::Vector3d(-1.374, 0.5, 1.374) * kDeg;
  } else if (name == "fig8" || name == "fig8-lf" || name == "fig10" || name == "fig12" || name == "fig14" ||
             name == "cylinder") {
    s.omega0_BN_B_rad_s = w68 * kDeg;
  } else {
    std::string known;
    for (const auto& p : preset_names()) known += (known.empty() ? "" : ", ") + p;
    throw InvalidInput("preset", name, "unknown preset; known: " + known);
  }
  s.orbit = (name == "fig6-lf" || name == "fig8-lf") ? OrbitKind::LeadFollower : OrbitKind::Optimized;
  if (name == "fig10") s.control_spheres = 2;
  if (name == "fig12") s.control_spheres = 1;
  if (name == "fig14") s.offset_mass = OffsetMass::XEdge;
  if (name == "cylinder") {  // fig8-like (optimized orbit, fig8 tumble and potentials), rocket body
    s.target = TargetKind::Cylinder;
  }
  return s;
}

MassProperties target_mass_properties(const Scenario& s) {
  return s.target == TargetKind::Cylinder ? cylinder_shell() : box_and_panel(s.offset_mass);
}

Eigen::Vector3d initial_momentum_N(const Scenario& s) {
  const MassProperties mp = target_mass_properties(s);
  return momentum_N(mp.inertia_cm_B, normalized(s.quat0_BN), s.omega0_BN_B_rad_s);
}

}  // namespace touchless
