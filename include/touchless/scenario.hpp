// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Scenario: every parameter of docs/model.md with its default, and the paper's presets (§7).
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "touchless/attitude.hpp"
#include "touchless/fields.hpp"
#include "touchless/mass.hpp"
#include "touchless/orbit.hpp"

namespace touchless {

inline constexpr double kDeg = 0.017453292519943295;  //!< [rad/deg]
inline constexpr double kPi = 3.141592653589793;
inline constexpr double kMuEarth_m3_s2 = 3.986004418e14;  //!< [m^3/s^2] the Earth's GM (circular GEO orbits)

enum class OrbitKind { LeadFollower, Optimized, Custom };  //!< reference orbit X_r (docs/model.md §4, §6)
enum class ControlTiming { Continuous, Sampled };          //!< docs/model.md §5 timing
enum class RateSource { Hill, Inertial };                  //!< omega_hat = omega_B/H (default) or omega_B/N
enum class RelativeMotion { Orbit, FixedInertial };        //!< CW + LROE control, or deep-space fixed offset

//! Relative-orbit optimizer settings, docs/model.md §6.
struct OrbitOptimizerSettings {
  double r_star_m = 17.5;      //!< [m] minimum separation r*
  double upper_bound_m = 100;  //!< [m] bound on each LROE element (lower bound 0)
  int samples = 50;            //!< samples of one orbit, t_i = i P / samples
  int starts = 16;             //!< multi-start count (seeded, reproducible)
  unsigned seed = 1;
  double xtol_rel = 1e-10;
  int max_evals = 20000;       //!< per start
};

//! The fields of OrbitOptimizerSettings (fields.hpp): v(name, member, doc).
template <class V>
void visit_members(FieldTag<OrbitOptimizerSettings>, V&& v) {
  using S = OrbitOptimizerSettings;
  v("r_star_m", &S::r_star_m, "[m] minimum separation r* (Table 1: 17.5 m)");
  v("upper_bound_m", &S::upper_bound_m, "[m] upper bound on each LROE element");
  v("samples", &S::samples, "samples of one orbit, t_i = i P / samples (paper: 50)");
  v("starts", &S::starts, "multi-start count (seeded, reproducible)");
  v("seed", &S::seed, "multi-start seed");
  v("xtol_rel", &S::xtol_rel, "relative tolerance on X");
  v("max_evals", &S::max_evals, "reward evaluations per start");
}
// --- Issue 9: the target selection and explicit MSM models (types) ---
//! Which target body: the paper's box-and-panel (docs/model.md §1; frame B, origin O at the bus
//! centre) or the cylindrical rocket body (mass.hpp; origin O at the cylinder centre).
enum class TargetKind { BoxAndPanel, Cylinder };

//! An MSM sphere model given explicitly (a Table 3 model, a generated or a fitted one): radii
//! and centres in B measured from the target's origin O, as paper Table 3 gives them; the
//! engine shifts them to the CM the model is used with (true CM for the truth, the believed
//! one for the control model).
struct SphereModel {
  std::string name = "custom";
  Eigen::VectorXd radius_m;       //!< [m] one per sphere
  Eigen::Matrix3Xd position_O_m;  //!< [m] centres in B from O, one column per sphere
  std::string provenance;         //!< where the model comes from (paper table, fit, file)
  Eigen::Index size() const { return radius_m.size(); }
};

struct Scenario {
  std::string name = "custom";

  // --- Target (docs/model.md §1) ---
  OffsetMass offset_mass = OffsetMass::Bus;  //!< eq (5) or eq (6)
  int truth_spheres = 3;                     //!< 1..3: paper Table 3; other n: generated model
  int control_spheres = 3;                   //!< 1..3: paper Table 3
  std::optional<double> target_mass_kg;      //!< [kg] m_T in the relative dynamics; none: the mass model's
  std::optional<Eigen::Vector3d> believed_cm_B_m;  //!< [m] from O; default: the true CM

  // --- Issue 9: target selection and explicit MSM models (fields) ---
  TargetKind target = TargetKind::BoxAndPanel;  //!< target body; its mass model and default MSM models
  std::optional<SphereModel> truth_model;       //!< if given, overrides truth_spheres (any size)
  std::optional<SphereModel> control_model;     //!< if given, overrides control_spheres (any size)
  // --- end of issue 9 fields ---

  // --- Servicer ---
  double servicer_radius_m = 2.0;
  double servicer_mass_kg = 500.0;
  int servicer_spheres = 1;  //!< spheres of the truth's servicer: 1 (the paper) or n on its surface
  // --- Issue 20: tabulated truth (tabulated.hpp) ---
  //! Table file of the truth interaction (built from truth_model and the servicer); empty: direct.
  //! Checked (file and key) when a run starts, not by validate(): a saved result stays loadable
  //! without its table.
  std::string truth_table;
  // --- end of issue 20 fields ---

  // --- Electrostatics (§2) and potential control (§5) ---
  double k_c = kCoulomb;        //!< [N m^2/C^2]
  double rcond_min = kRcondMin;
  bool potentials_on = true;    //!< false: no electrostatics at all (conservation tests)
  double phi_T_V = -20e3;       //!< [V] target potential
  double phi_max_V = 20e3;      //!< [V] servicer potential magnitude
  bool saturated = false;       //!< tangent saturation of C_phi
  double saturation_eps = 0.05;
  double omega_sat_rad_s = 0.5 * kDeg;
  RateSource rate_source = RateSource::Hill;
  ControlTiming timing = ControlTiming::Continuous;
  double control_period_s = 5.0;  //!< [s] sampled mode
  double dwell_s = 1.0;           //!< [s] minimum dwell after a switch (continuous mode)
  // --- Issue 19: the potential law (potential_law.hpp, docs/model.md §10) ---
  //! "energy" (DEFAULT, the paper's eqs 9-11) or "momentum-energy" (V_p, potential_law.hpp).
  std::string potential_law = "energy";
  double law_p = 8.0;             //!< exponent p of V_p = |H|^2 / I_d^p ("momentum-energy")
  double law_energy_cap = 1.5;    //!< T / T0 above which V_p returns to p = 1 (0: no cap)
  double law_transverse_weight = 0.1;  //!< kappa of "minor-axis-energy": the transverse axes' weight
  //! Switching hysteresis: switch only when the held sign is wrong by this fraction of the
  //! largest |s| the geometry allows, |phi_T| |w| |L_ST| (0: switch at s = 0, the paper).
  double switch_hysteresis = 0.0;

  // --- Relative orbit (§4, §6) ---
  RelativeMotion relative_motion = RelativeMotion::Orbit;
  double mean_motion_rad_s = kMeanMotionGEO;
  OrbitKind orbit = OrbitKind::Optimized;
  //! [m] reference LROE for OrbitKind::Custom. LeadFollower is (0, 0, 0, r*, 0, 0) with
  //! r* = optimizer.r_star_m; Optimized comes from the optimizer (docs/model.md §4, §6).
  Vector6d X_r_m = (Vector6d() << 0, 0, 0, 17.5, 0, 0).finished();
  double lroe_gain_scale = 1e4;   //!< K = n * scale * diag(1, 1, 30, 1, 1, 1), eq (17)
  bool feedforward = true;        //!< cancel the control-model electrostatic acceleration
  bool orbit_control = true;      //!< LROE feedback on
  Eigen::Vector3d fixed_offset_N_m = Eigen::Vector3d(0, 17.5, 0);  //!< FixedInertial servicer position
  OrbitOptimizerSettings optimizer;

  // --- Initial state and run ---
  Eigen::Vector3d omega0_BN_B_rad_s = Eigen::Vector3d(0.9, 1.7, -0.6) * kDeg;
  Quat quat0_BN = Quat(1, 0, 0, 0);  //!< B = N = H at t = 0
  //! [m], [m/s] initial servicer position and velocity in H, each replacing the reference
  //! orbit's at t = 0 (none: on X_r); the LROE feedback then flies the transfer to X_r.
  std::optional<Eigen::Vector3d> r0_H_m, v0_H_m_s;
  //! [m] Hold point in N (from the target CM): the servicer is flown to it (a slew of
  //! hold_slew_h along the sphere, from where it starts) and held there by thrust, tracking
  //! the inertially fixed point in the rotating Hill frame; none: the reference orbit X_r.
  std::optional<Eigen::Vector3d> hold_N_m;
  double hold_slew_h = 6.0;       //!< [h] duration of the slew to the hold point
  double hold_bandwidth_n = 100.0;  //!< closed-loop natural frequency of the hold feedback [multiples of n]
  //! The keep-out barrier of the hold feedback (docs/model.md §10.5): within hold_barrier_band_m
  //! of the keep-out an outward push of natural frequency hold_barrier_n x n (critically damped
  //! against approach), so that a force-model error cannot carry the held servicer through the
  //! keep-out; 0: off.
  double hold_barrier_n = 1000.0;
  double hold_barrier_band_m = 0.2;  //!< [m] the barrier acts where |r| < keep-out + this
  //! "orbit" (DEFAULT): the reference orbit X_r flown by the LROE feedback, or the fixed hold_N_m;
  //! "hold": held by thrust at the reach map's maximum at hold_distance_m, re-planned by the
  //! event loop at t = 0 and every replan_h on the current state (guidance.hpp, docs/model.md §10.5);
  //! "replan": natural drift-free orbits, the first planned at t = 0, then every replan_h one
  //! impulse onto the best passively safe one through the servicer's position (OrbitPlanner).
  std::string guidance = "orbit";
  double replan_h = 4.0;               //!< [h] re-plan period of guidances "hold" and "replan"
  //! "always": every re-plan; "stall": fly X_r until I_d / I_min <= hold_stall_ratio, then hold.
  std::string replan_when = "always";
  double hold_distance_m = 0.0;        //!< [m] hold distance of guidance "hold" (0: 1.02 x the keep-out)
  int hold_directions = 200;           //!< directions of the reach map (Fibonacci sphere in N)
  double hold_stall_ratio = 2.0;       //!< I_d / I_min at or below which the spin counts as stalled
  double keep_out_m = 0.0;  //!< [m] smallest allowed separation, > contact (0: contact + 1.28 m, geometry.hpp)
  double hours = 240.0;
  //! Exit: the run ends at the first output sample where T/T(0) <= stop_T_ratio (0: none);
  //! RunStats::exit then says "T-ratio" (a mission's detumble phase, docs/tractor.md §3.2).
  double stop_T_ratio = 0.0;
  double output_dt_s = 60.0;
  //! Integrate the target's absolute orbit under the electrostatic reaction -F_S (from the
  //! reference circular orbit at t = 0): Result.target_delta_a_m, the orbit raised or lowered
  //! while detumbling, and the exact orbit a removal's tug continues from (detumble_model.hpp).
  bool target_orbit = false;

  // --- Integrator (docs/model.md §8; tolerances per state block) ---
  //! "lawson-dp5" (default): Dormand-Prince 5(4) with the linear translational block exact;
  //! "cvode-bdf+erk": CVODE BDF with ERK restarts, the previous default (integrator.hpp).
  std::string integrator = "lawson-dp5";
  double rtol = 1e-8;
  double atol_quat = 1e-10;
  double atol_omega_rad_s = 1e-12;
  double atol_r_m = 1e-6;
  double atol_v_m_s = 1e-9;
  double atol_dv_m_s = 1e-6;
  double max_step_s = 0.0;       //!< 0: no limit
  double quat_norm_gain_per_s = 0.01;  //!< [1/s] quaternion norm stabilisation (0: off)
  //! Restarts at switches with the one-step ERK method, handing back to CVODE after this
  //! many ERK steps without an event (0: restart CVODE itself at every switch).
  int erk_handover_steps = 5;
  long max_steps = 50000000;     //!< step budget for the whole run (0: none)
  double max_wall_s = 0.0;       //!< wall-time budget (0: none)

  // --- Issue 12: charging dynamics in the loop (docs/charging.md, "In the engine") ---
  bool charging = false;                   //!< off: ideal potentials (the paper presets)
  std::string charging_plasma = "quiet";   //!< GEO plasma preset: quiet, disturbed, severe
  double charging_I_beam_max_A = 1e-3;     //!< [A] beam current limit of the tracking loop
  double charging_beam_energy_eV = 45e3;   //!< [eV] beam energy
  double charging_alpha = 0.9;             //!< fraction of the beam landing on the target
  double charging_I_emitter_max_A = 2e-3;  //!< [A] servicer emitter current limit (either sign)
  double charging_tau_s = 1e-3;            //!< [s] closed-loop time constant of the tracking loop
  double charging_sunlit_area_S_m2 = 0.0;  //!< [m^2] servicer sunlit area (0: eclipse)
  double charging_sunlit_area_T_m2 = 0.0;  //!< [m^2] target sunlit area (0: eclipse)
  double charging_area_T_m2 = 108.4;       //!< [m^2] target collecting area (box-and-panel)
  std::optional<Eigen::Vector3d> charging_sun_N;  //!< Sun direction in N: sunlight from the attitude
  bool charging_eclipse = true;            //!< with charging_sun_N: the Earth's shadow over the orbit
  double charging_rtol = 1e-4;             //!< relative tolerance of the per-switch propagation
  // --- Issue 12: potential sensing (docs/charging.md §11); relative errors, 0: exact ---
  double sensing_bias = 0.0;       //!< relative bias of both potential sensors (fraction of |phi|)
  double sensing_gm_std = 0.0;     //!< relative std of the Gauss-Markov error (stationary)
  double sensing_gm_tau_s = 60.0;  //!< [s] correlation time of the Gauss-Markov error
  double sensing_white_std = 0.0;  //!< relative std of the white error, drawn at each reading
  int sensing_seed = 0;            //!< seed of the sensing errors (deterministic)
  double charging_reuse_rtol = 1e-3;       //!< reuse a transition when C agrees within this (0: never)
  //! "averaged": over each horizon the dynamics see the transition's mean of phi phi^T;
  //! "resolved": the integrator follows phi(t) through the transition (docs/charging.md §10).
  std::string charging_transitions = "averaged";
};

//! The fields of Scenario (fields.hpp): v(name, member, doc), the one list the Python
//! bindings, TOML files and sweeps use. Enums are spelled as strings in Python.
template <class V>
void visit_members(FieldTag<Scenario>, V&& v) {
  using S = Scenario;
  // Target, docs/model.md §1.
  v("name", &S::name, "run name (preset name or 'custom'); used for output files");
  v("offset_mass", &S::offset_mass,
    "'bus': 1000 kg concentric with the bus, inertia eq (5); 'x-edge': point mass at\n"
    "(1.5, 0, 0) m, inertia eq (6) (docs/model.md §1, Table 2)");
  v("truth_spheres", &S::truth_spheres,
    "spheres of the truth MSM model: 1, 2, 3 (paper Table 3; cylinder: its default model) or\n"
    "10..400 (generated box-and-panel model); truth_model overrides it");
  v("control_spheres", &S::control_spheres, "spheres of the control MSM model used by the potential law, 1, 2 or 3");
  v("target_mass_kg", &S::target_mass_kg,
    "[kg] m_T in the relative dynamics (docs/model.md §4); None: the target's own mass\n"
    "(3000 kg box-and-panel, 2000 kg cylinder)");
  v("believed_cm_B_m", &S::believed_cm_B_m,
    "[m] CM the controller believes in, from the bus centre O; None: the true CM (docs/model.md §5)");
  v("target", &S::target,
    "target body: 'box-and-panel' (docs/model.md §1, O at the bus centre) or 'cylinder' (3 m x 9 m\n"
    "rocket body, uniform shell, 2000 kg, O at its centre, axis along z)");
  v("truth_model", &S::truth_model,
    "explicit truth MSM model (overrides truth_spheres): None or a dict {name, radius_m (n),\n"
    "position_O_m (n x 3) [m] in B from the target origin O, provenance}; see touchless.models");
  v("control_model", &S::control_model,
    "explicit control MSM model (overrides control_spheres), as truth_model");
  // Servicer, docs/model.md §1.
  v("servicer_radius_m", &S::servicer_radius_m, "[m] servicer sphere radius R_S");
  v("servicer_mass_kg", &S::servicer_mass_kg, "[kg] servicer mass m_S");
  v("servicer_spheres", &S::servicer_spheres,
    "spheres of the servicer in the truth model: 1 (one sphere, the paper) or 2..400 equal\n"
    "spheres on its surface, capacitance-matched, so it polarises (docs/fields.md); the\n"
    "control model keeps one");
  // Tabulated truth, docs/fields.md "Tabulated interactions" (issue 20).
  v("truth_table", &S::truth_table,
    "path of a table file of the truth interaction (touchless.tables; truth_model =\n"
    "'tabulated:<model>' builds or finds it in the cache, 'tabulated:bem' the boundary-element\n"
    "table); it must have been built for this truth model (or target), servicer, k_c and CM;\n"
    "empty: the truth is evaluated directly");
  // Electrostatics (§2) and potential control (§5, eqs 9-11).
  v("k_c", &S::k_c, "[N m^2/C^2] Coulomb constant (eq 1)");
  v("rcond_min", &S::rcond_min, "smallest accepted reciprocal condition estimate of the elastance");
  v("potentials_on", &S::potentials_on, "False: no electrostatics at all (conservation tests)");
  v("phi_T_V", &S::phi_T_V, "[V] target potential phi_T (docs/model.md §5)");
  v("phi_max_V", &S::phi_max_V, "[V] servicer potential magnitude C_phi = phi_max (eq 11)");
  v("saturated", &S::saturated, "tangent saturation of C_phi (docs/model.md §5)");
  v("saturation_eps", &S::saturation_eps, "smallest C_phi / phi_max of the saturation");
  v("omega_sat_rad_s", &S::omega_sat_rad_s, "[rad/s] saturation rate omega_sat");
  v("rate_source", &S::rate_source, "rate the controller sees: 'hill' omega_B/H (default) or 'inertial' omega_B/N");
  v("timing", &S::timing, "'continuous': switch at the roots of omega^T L_ST; 'sampled': zero-order hold");
  v("control_period_s", &S::control_period_s, "[s] control period of the sampled mode");
  v("dwell_s", &S::dwell_s, "[s] minimum dwell after a switch (continuous mode, docs/model.md §5)");
  // The potential law, docs/model.md §10 (issue 19).
  v("potential_law", &S::potential_law,
    "'energy' (DEFAULT): the paper's V = T, eqs (9)-(11); 'momentum-energy': V_p = |H|^2 / I_d^p, which\n"
    "moves a minor-axis spin toward the major axis; 'minor-axis-energy': the energy with the transverse\n"
    "principal axes weighted by law_transverse_weight (docs/model.md §10)");
  v("law_p", &S::law_p, "exponent p of V_p ('momentum-energy'), in [1, 50]; p = 1 is the energy law");
  v("law_transverse_weight", &S::law_transverse_weight,
    "weight kappa of the transverse principal axes in 'minor-axis-energy', in [0, 1]; 1: the energy law");
  v("law_energy_cap", &S::law_energy_cap,
    "T / T0 above which V_p returns to p = 1 ('momentum-energy'), in [1, 100]; 0: no cap");
  v("switch_hysteresis", &S::switch_hysteresis,
    "switch only when the held sign is wrong by this fraction of |phi_T| |w| |L_ST|, in [0, 0.5]\n"
    "(0: at s = 0, the paper; docs/model.md §10)");
  // Relative orbit, docs/model.md §4, §6.
  v("relative_motion", &S::relative_motion,
    "'orbit': CW dynamics with LROE control (eqs 12-17); 'fixed-inertial': deep-space fixed offset");
  v("mean_motion_rad_s", &S::mean_motion_rad_s, "[rad/s] mean motion n of the target's orbit");
  v("orbit", &S::orbit,
    "reference orbit X_r: 'lead-follower' (0, 0, 0, r*, 0, 0), 'optimized' (eq 18, docs/model.md §6)\n"
    "or 'custom' (X_r_m)");
  v("X_r_m", &S::X_r_m, "[m] reference LROE [A1, A2, x_off, y_off, B1, B2] (eq 13) for 'custom'");
  v("lroe_gain_scale", &S::lroe_gain_scale, "K = n * scale * diag(1, 1, 30, 1, 1, 1), eq (17)");
  v("feedforward", &S::feedforward, "feed the control-model electrostatic acceleration forward");
  v("orbit_control", &S::orbit_control, "LROE feedback (16) on");
  v("fixed_offset_N_m", &S::fixed_offset_N_m, "[m] servicer position of 'fixed-inertial', in N");
  v("optimizer", &S::optimizer, "relative-orbit optimizer settings (docs/model.md §6)");
  // Initial state and run.
  v("omega0_BN_B_rad_s", &S::omega0_BN_B_rad_s, "[rad/s] initial body rate omega_B/N in B (see omega0_deg_s)");
  v("quat0_BN", &S::quat0_BN, "initial Euler parameters beta_BN, scalar first (B = N = H: 1, 0, 0, 0)");
  v("r0_H_m", &S::r0_H_m,
    "[m] initial servicer position in the Hill frame (from the target CM); None: the reference orbit's at\n"
    "t = 0. Given, the LROE feedback flies the transfer to X_r (docs/model.md §10)");
  v("v0_H_m_s", &S::v0_H_m_s, "[m/s] initial servicer velocity in the Hill frame; None: the reference orbit's at t = 0");
  v("hold_N_m", &S::hold_N_m,
    "[m] hold point in N (from the target CM): the servicer slews to it over hold_slew_h (direction along\n"
    "the great circle, distance linear) and is held there by thrust (PD feedback with the reference\n"
    "acceleration fed forward, Delta-V counted); None: the reference orbit X_r (docs/model.md §10.5)");
  v("hold_slew_h", &S::hold_slew_h, "[h] duration of the slew to hold_N_m, in (0, 1000]");
  v("hold_barrier_n", &S::hold_barrier_n,
    "natural frequency of the hold's keep-out barrier in multiples of n, 0 (off) or in [10, 1e4]; it pushes out\n"
    "(critically damped against approach) where |r| < keep-out + hold_barrier_band_m");
  v("hold_barrier_band_m", &S::hold_barrier_band_m, "[m] width of the keep-out barrier's band, in (0, 100]");
  v("hold_bandwidth_n", &S::hold_bandwidth_n,
    "natural frequency of the hold feedback in multiples of the mean motion n (critically damped), in [1, 1000]");
  v("guidance", &S::guidance,
    "'orbit' (DEFAULT): the reference orbit X_r flown by the LROE feedback (the paper), or the fixed hold_N_m;\n"
    "'hold': held by thrust at the direction of the largest reach at hold_distance_m, re-planned at t = 0 and\n"
    "every replan_h on the current spin state, slewing there over hold_slew_h (docs/model.md §10.5);\n"
    "'replan': natural drift-free orbits of the largest mean reach, the first planned at t = 0, then every\n"
    "replan_h one impulse onto the best passively safe orbit through the servicer's position (§10.4)");
  v("replan_h", &S::replan_h, "[h] re-plan period of guidances 'hold' and 'replan', in (0, 1e4]");
  v("replan_when", &S::replan_when,
    "'always' (DEFAULT): guidance 'hold' or 'replan' re-plans at every replan_h; 'stall': it flies X_r until the\n"
    "spin is mostly about the minor axis (I_d / I_min <= hold_stall_ratio at a re-plan time), then plans");
  v("hold_distance_m", &S::hold_distance_m,
    "[m] hold distance of guidance 'hold', at least the keep-out distance; 0 (DEFAULT): 1.02 x the keep-out");
  v("hold_directions", &S::hold_directions, "directions in N of guidance 'hold''s reach map, in [1, 20000]");
  v("hold_stall_ratio", &S::hold_stall_ratio,
    "I_d / I_min at or below which guidance 'hold' aims at the minor-axis part of the rate, in [1, 1e3]");
  v("keep_out_m", &S::keep_out_m,
    "[m] keep-out distance: the re-planned orbits keep |r| >= it; it must exceed the contact distance\n"
    "(target bounding sphere + servicer radius); 0 (DEFAULT): the contact distance + 1.28 m (12.5 m for the\n"
    "box-and-panel's Table 3 truth); RunStats.min_separation_m records the smallest |r|");
  v("hours", &S::hours, "[h] duration (DEFAULT 240)");
  v("stop_T_ratio", &S::stop_T_ratio,
    "end the run at the first output sample where T/T(0) <= this (0: none; else in [1e-12, 1))");
  v("output_dt_s", &S::output_dt_s, "[s] output grid spacing");
  v("target_orbit", &S::target_orbit,
    "integrate the target's absolute orbit under the electrostatic reaction (Result target_delta_a_m,\n"
    "target_dr_N, target_dv_N); DEFAULT false: the target stays on the reference circular orbit");
  // Integrator, docs/model.md §8.
  v("integrator", &S::integrator,
    "'lawson-dp5' (DEFAULT): Dormand-Prince 5(4) in Lawson's form, the linear translational block\n"
    "exact; 'cvode-bdf+erk': CVODE BDF with ERK restarts after switches (docs/model.md §8)");
  v("rtol", &S::rtol, "relative tolerance");
  v("atol_quat", &S::atol_quat, "absolute tolerance of the quaternion");
  v("atol_omega_rad_s", &S::atol_omega_rad_s, "[rad/s] absolute tolerance of the body rate");
  v("atol_r_m", &S::atol_r_m, "[m] absolute tolerance of the position");
  v("atol_v_m_s", &S::atol_v_m_s, "[m/s] absolute tolerance of the velocity");
  v("atol_dv_m_s", &S::atol_dv_m_s, "[m/s] absolute tolerance of the Delta-V");
  v("max_step_s", &S::max_step_s, "[s] largest integrator step (0: no limit)");
  v("quat_norm_gain_per_s", &S::quat_norm_gain_per_s, "[1/s] quaternion norm stabilisation");
  v("erk_handover_steps", &S::erk_handover_steps,
    "ERK steps without an event after which a switch restart hands back to CVODE (0: restart CVODE itself;\n"
    "cvode-bdf+erk only)");
  v("max_steps", &S::max_steps, "step budget for the whole run (0: none)");
  v("max_wall_s", &S::max_wall_s, "[s] wall-time budget (0: none)");
  // Charging dynamics in the loop, docs/charging.md "In the engine" (issue 12).
  v("charging", &S::charging,
    "True: the potentials follow the charging dynamics (tracking loop with beam and emitter) over\n"
    "each dwell at frozen geometry; phi_T_V is the target set-point (docs/charging.md)");
  v("charging_plasma", &S::charging_plasma, "GEO plasma preset: 'quiet', 'disturbed' or 'severe' (docs/charging.md §6)");
  v("charging_I_beam_max_A", &S::charging_I_beam_max_A, "[A] electron beam current limit I_max");
  v("charging_beam_energy_eV", &S::charging_beam_energy_eV, "[eV] electron beam energy E_b");
  v("charging_alpha", &S::charging_alpha, "fraction alpha of the beam landing on the target, [0, 1]");
  v("charging_I_emitter_max_A", &S::charging_I_emitter_max_A, "[A] servicer emitter current limit (either sign)");
  v("charging_tau_s", &S::charging_tau_s, "[s] closed-loop time constant of the potential tracking loop");
  v("charging_sunlit_area_S_m2", &S::charging_sunlit_area_S_m2, "[m^2] servicer projected sunlit area (0: eclipse)");
  v("charging_sunlit_area_T_m2", &S::charging_sunlit_area_T_m2, "[m^2] target projected sunlit area (0: eclipse)");
  v("charging_area_T_m2", &S::charging_area_T_m2, "[m^2] target collecting area (box-and-panel: 108.4)");
  v("charging_sun_N", &S::charging_sun_N,
    "direction to the Sun in N (any length): the sunlit areas follow the attitude at each switch (target: its\n"
    "projected area; servicer: pi R_S^2) instead of charging_sunlit_area_*_m2, which must then be 0;\n"
    "None: the fixed areas (docs/charging.md §6)");
  v("charging_eclipse", &S::charging_eclipse,
    "with charging_sun_N: no sunlight while the target is in the Earth's cylindrical shadow on its orbit");
  v("charging_rtol", &S::charging_rtol,
    "relative tolerance of the per-switch potential propagation, in [1e-10, 1e-2] (atol 1 mV; docs/charging.md §10)");
  v("sensing_bias", &S::sensing_bias,
    "relative bias of the controller's potential readings (fraction of |phi|), in [-0.5, 0.5]");
  v("sensing_gm_std", &S::sensing_gm_std, "relative std of the Gauss-Markov reading error, in [0, 0.5]");
  v("sensing_gm_tau_s", &S::sensing_gm_tau_s, "[s] correlation time of the Gauss-Markov reading error");
  v("sensing_white_std", &S::sensing_white_std, "relative std of the white reading error, in [0, 0.5]");
  v("sensing_seed", &S::sensing_seed, "seed of the reading errors (the same seed, the same run)");
  v("charging_reuse_rtol", &S::charging_reuse_rtol,
    "reuse an earlier switch transition with the same start and command (to 1 mV) when the capacitance\n"
    "matrix agrees within this relative tolerance, in [0, 1e-2]; 0: propagate every switch (docs/charging.md §10)");
  v("charging_transitions", &S::charging_transitions,
    "'averaged' (DEFAULT): over each dwell the torque and force are those of the transition's mean\n"
    "phi phi^T (exact for the frozen geometry; no ms steps); 'resolved': the integrator follows phi(t)\n"
    "through each transition (docs/charging.md §10)");
}

//! Throws InvalidInput naming the field and value for any parameter out of range.
void validate(const Scenario& s);

//! Names of the presets: the paper's (docs/model.md §7) fig6, fig6-lf, fig8, fig8-lf, fig10, fig12, fig14,
//! and cylinder (fig8's set-up for the cylindrical rocket body, issue 9).
std::vector<std::string> preset_names();
//! The preset scenario; throws InvalidInput for an unknown name.
Scenario preset(const std::string& name);

//! Mass properties of the scenario's target (box-and-panel: eq 5 or 6; cylinder: mass.hpp).
MassProperties target_mass_properties(const Scenario& s);

//! Throws InvalidInput naming `field` (e.g. truth_model.radius_m[4]) for a bad sphere model.
void validate_sphere_model(const SphereModel& m, const std::string& field, double k_c = kCoulomb,
                           double rcond_min = kRcondMin);

//! Sphere counts of the truth and control models the scenario uses.
int truth_sphere_count(const Scenario& s);
int control_sphere_count(const Scenario& s);

//! The truth / control MSM sphere sets, positions from the target origin O in B: the explicit
//! model if given, else the target's default (box-and-panel: Table 3 or generated; cylinder:
//! the provisional on-axis model).
SphereSet<Eigen::Dynamic> truth_spheres_from_O(const Scenario& s);
SphereSet<Eigen::Dynamic> control_spheres_from_O(const Scenario& s);

//! Initial inertial angular momentum H_N [N m s] of the scenario.
Eigen::Vector3d initial_momentum_N(const Scenario& s);

}  // namespace touchless
