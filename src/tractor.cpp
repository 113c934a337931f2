// SPDX-License-Identifier: BSD-3-Clause
// The electrostatic tractor run (include/touchless/tractor.hpp, docs/tractor.md §3).
//
// State: the target's absolute orbit (r_T_N, v_T_N) and the relative state (rho_N, rhodot_N),
// rho = r_T - r_S, integrated together with nonlinear relative dynamics: the relative
// acceleration is the exact difference of the two craft's accelerations, the gravity part
// through Battin's f(q) (relative_gravity), so nothing is linearised about a reference orbit
// that the tug moves away from (the chief's mean motion changes by 1 % over 300 km). Then
// the servicer mass and three running integrals (the servicer's thrust Delta-V, the target's
// electrostatic Delta-V, and the work per unit mass of every non-Keplerian force on the
// target, for the energy check). Integrated by CVODE's Adams method (non-stiff) with
// fixed-point iteration.
#include "touchless/tractor.hpp"

#include "touchless/attitude.hpp"
#include "touchless/charging.hpp"
#include "touchless/mass.hpp"
#include "touchless/msm.hpp"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include <chrono>
#include <exception>

namespace touchless::tractor {

namespace {
constexpr double kArcsec = 4.84813681109536e-6;  // [rad]
constexpr double kDegR = 0.017453292519943295;
constexpr double kObliquity = 23.43929111 * kDegR;

Vector3d ecliptic_to_equator(const Vector3d& e) {
  const double c = std::cos(kObliquity), s = std::sin(kObliquity);
  return {e.x(), c * e.y() - s * e.z(), s * e.y() + c * e.z()};
}
}  // namespace

Vector3d sun_position_N(double mjd) {
  const double T = (mjd - 51544.5) / 36525.0;  // Julian centuries from J2000
  const double M = (357.5256 + 35999.049 * T) * kDegR;
  const double lambda = (282.9400 * kDegR) + M + (6892 * std::sin(M) + 72 * std::sin(2 * M)) * kArcsec;
  const double r = (149.619 - 2.499 * std::cos(M) - 0.021 * std::cos(2 * M)) * 1e9;
  return ecliptic_to_equator({r * std::cos(lambda), r * std::sin(lambda), 0});
}

Vector3d moon_position_N(double mjd) {
  const double T = (mjd - 51544.5) / 36525.0;
  const double L0 = (218.31617 + 481267.88088 * T - 1.3972 * T) * kDegR;
  const double l = (134.96292 + 477198.86753 * T) * kDegR;
  const double lp = (357.52543 + 35999.04944 * T) * kDegR;
  const double F = (93.27283 + 483202.01873 * T) * kDegR;
  const double D = (297.85027 + 445267.11135 * T) * kDegR;
  const double lambda =
      L0 + (22640 * std::sin(l) + 769 * std::sin(2 * l) - 4586 * std::sin(l - 2 * D) + 2370 * std::sin(2 * D) -
            668 * std::sin(lp) - 412 * std::sin(2 * F) - 212 * std::sin(2 * l - 2 * D) -
            206 * std::sin(l + lp - 2 * D) + 192 * std::sin(l + 2 * D) - 165 * std::sin(lp - 2 * D) +
            148 * std::sin(l - lp) - 125 * std::sin(D) - 110 * std::sin(l + lp) - 55 * std::sin(2 * F - 2 * D)) *
               kArcsec;
  const double beta =
      (18520 * std::sin(F + lambda - L0 + (412 * std::sin(2 * F) + 541 * std::sin(lp)) * kArcsec) -
       526 * std::sin(F - 2 * D) + 44 * std::sin(l + F - 2 * D) - 31 * std::sin(-l + F - 2 * D) -
       25 * std::sin(-2 * l + F) - 23 * std::sin(lp + F - 2 * D) + 21 * std::sin(-l + F) +
       11 * std::sin(-lp + F - 2 * D)) *
      kArcsec;
  const double r = (385000 - 20905 * std::cos(l) - 3699 * std::cos(2 * D - l) - 2956 * std::cos(2 * D) -
                    570 * std::cos(2 * l) + 246 * std::cos(2 * l - 2 * D) - 205 * std::cos(lp - 2 * D) -
                    171 * std::cos(l + 2 * D) - 152 * std::cos(l + lp - 2 * D)) *
                   1e3;
  return ecliptic_to_equator(
      {r * std::cos(lambda) * std::cos(beta), r * std::sin(lambda) * std::cos(beta), r * std::sin(beta)});
}

TugChargingState charging_potentials(const TugSettings& s) {
  namespace ch = touchless::charging;
  ch::System sys;
  sys.plasma = ch::plasma_preset(s.plasma, "plasma");
  const double v = std::sqrt(s.mu_m3_s2 / s.a0_m);
  auto craft = [&](double R) {
    ch::Craft c;
    c.capacitance_F = ch::sphere_capacitance_F(R);  // the detumble's convention (the equilibrium does not depend on it)
    c.area_m2 = 4 * M_PI * R * R;
    c.sunlit_area_m2 = M_PI * R * R;
    c.speed_m_s = v;
    return c;
  };
  sys.tracking.on = true;
  sys.tracking.phi_S_cmd_V = s.phi_S_V;
  sys.tracking.phi_T_cmd_V = s.phi_T_V;
  sys.tracking.beam_energy_eV = s.beam_energy_eV;
  sys.tracking.beam_current_max_A = s.beam_current_max_A;
  sys.tracking.emitter_current_max_A = s.emitter_current_max_A;
  TugChargingState out;
  for (int lit = 0; lit < 2; ++lit) {
    sys.servicer = craft(s.servicer_radius_m);
    sys.target = craft(s.target_radius_m);
    if (!lit) sys.servicer.sunlit_area_m2 = sys.target.sunlit_area_m2 = 0;
    const ch::Equilibrium eq = ch::equilibrium(sys);
    if (!eq.found)
      throw InvalidInput("potentials", "charging", std::string(lit ? "in sunlight" : "in eclipse") + ": " + eq.reason);
    out.phi_S_V[lit] = eq.phi_V[0];
    out.phi_T_V[lit] = eq.phi_V[1];
    out.beam_power_W[lit] = ch::currents(sys, eq.phi_V[0], eq.phi_V[1]).beam_power_W;
  }
  return out;
}

TugSettings reference_scenario() {
  TugSettings s;
  s.name = "basilisk-reorbit";
  s.mu_m3_s2 = kMuBasilisk_m3_s2;
  s.k_c = 8.99e9;
  s.law = TugLaw::Reference;
  return s;
}

double target_bound_m(const TugSettings& s) {
  if (s.target_model == TugTarget::Sphere) return s.target_radius_m;
  const SphereSet<3> m = msm_model<3>(box_and_panel().cm_B_m);
  double R = 0;
  for (Eigen::Index i = 0; i < 3; ++i) R = std::max(R, m.r_B().col(i).norm() + m.radius()[i]);
  return R;
}

namespace {
//! require_tug: the potentials must have opposite signs (a tug run or a tug phase); a
//! detumble or transfer phase may use any potentials.
void validate_impl(const TugSettings& s, bool require_tug) {
  using detail::fail;
  using detail::require_finite;
  using detail::require_positive;
  require_positive("servicer_mass_kg", s.servicer_mass_kg);
  require_positive("target_mass_kg", s.target_mass_kg);
  require_positive("servicer_radius_m", s.servicer_radius_m);
  require_positive("target_radius_m", s.target_radius_m);
  require_finite("phi_S_V", s.phi_S_V);
  require_finite("phi_T_V", s.phi_T_V);
  if (require_tug && !(s.phi_S_V * s.phi_T_V < 0))
    throw InvalidInput("phi_T_V", detail::to_str(s.phi_T_V),
                       "a tug needs potentials of opposite signs (phi_S_V = " + detail::to_str(s.phi_S_V) + ")");
  require_positive("k_c", s.k_c);
  require_positive("mu_m3_s2", s.mu_m3_s2);
  require_positive("a0_m", s.a0_m);
  if (!(s.e0 >= 0 && s.e0 < 1)) fail("e0", s.e0, "must be in [0, 1) (an elliptic orbit)");
  if (!(s.a0_m * (1 - s.e0) > kEarthRadius_m)) fail("a0_m", s.a0_m, "the servicer's periapsis is inside the Earth");
  require_finite("epoch_mjd", s.epoch_mjd);
  // Angles beyond a turn carry no meaning and, far beyond it, no precision: sin(1e300 deg) is
  // noise, and the reference law's angle wrapping turns such values into a NaN thrust.
  for (const auto& [n, v] : {std::pair<const char*, double>{"i0_deg", s.i0_deg}, {"raan0_deg", s.raan0_deg},
                             {"argp0_deg", s.argp0_deg}, {"f0_deg", s.f0_deg}, {"theta_r_deg", s.theta_r_deg},
                             {"phi_r_deg", s.phi_r_deg}})
    if (!(std::abs(v) <= 360)) fail(n, v, "must be an angle in [-360, 360] deg");
  detail::require_finite_vec("rho0_H_m", s.rho0_H_m);
  const double contact = s.servicer_radius_m + target_bound_m(s);
  if (!(s.rho0_H_m.norm() > contact))
    fail("rho0_H_m", s.rho0_H_m.norm(), "the spheres overlap at the start (radii sum " + detail::to_str(contact) + " m)");
  require_positive("servicer_srp_area_m2", s.servicer_srp_area_m2);
  require_positive("target_srp_area_m2", s.target_srp_area_m2);
  if (!(s.srp_cr >= 1 && s.srp_cr <= 2)) fail("srp_cr", s.srp_cr, "must be in [1, 2]");
  for (int i = 0; i < 3; ++i) {
    require_positive("K_diag[" + std::to_string(i) + "]", s.K_diag[i]);
    require_positive("P_diag[" + std::to_string(i) + "]", s.P_diag[i]);
  }
  require_positive("L_r_m", s.L_r_m);
  if (!(s.keep_out_m >= 0) || !std::isfinite(s.keep_out_m)) fail("keep_out_m", s.keep_out_m, "must be finite and >= 0");
  if (s.keep_out_m > 0 && !(s.keep_out_m > contact))
    fail("keep_out_m", s.keep_out_m, "must exceed the radii sum " + detail::to_str(contact) + " m");
  if (!(s.L_r_m >= keep_out_distance_m(s)))
    fail("L_r_m", s.L_r_m, "the tug distance is inside the keep-out " + detail::to_str(keep_out_distance_m(s)) + " m");
  if (s.law == TugLaw::Reference && !(std::abs(s.phi_r_deg) < 90))
    fail("phi_r_deg", s.phi_r_deg, "the reference law is singular at |phi| = 90 deg");
  if (!(s.force_limit_N > 0)) fail("force_limit_N", s.force_limit_N, "must be > 0 (inf: no limit)");
  if (!(s.isp_s > 0)) fail("isp_s", s.isp_s, "must be > 0 (inf: no mass loss)");
  detail::require_finite_vec("omega0_BN_B_rad_s", s.omega0_BN_B_rad_s);
  validate_quaternion(s.quat0_BN, "quat0_BN");
  if (!(s.detumble_depth >= 0 && s.detumble_depth <= 1)) fail("detumble_depth", s.detumble_depth, "must be in [0, 1]");
  if (!(s.detumble_layer > 0 && s.detumble_layer <= 1)) fail("detumble_layer", s.detumble_layer, "must be in (0, 1]");
  if (!(s.detumble_ratio_target == 0 || (s.detumble_ratio_target >= 1e-12 && s.detumble_ratio_target < 1)))
    fail("detumble_ratio_target", s.detumble_ratio_target, "must be 0 (none) or in [1e-12, 1)");
  if (s.target_model == TugTarget::Sphere) {
    if (s.potential_law != TugPotential::Fixed)
      throw InvalidInput("potential_law", "detumble",
                         "a sphere target feels no torque: use target_model = 'box-and-panel'");
    if (s.omega0_BN_B_rad_s.norm() > 0)
      fail("omega0_BN_B_rad_s", s.omega0_BN_B_rad_s.norm(), "a sphere target has no attitude: use target_model = 'box-and-panel'");
  } else {
    const double m = box_and_panel().mass_kg;
    if (s.target_mass_kg != m)
      fail("target_mass_kg", s.target_mass_kg,
           "the box-and-panel target's mass is " + detail::to_str(m) + " kg (set it, or use target_model = 'sphere')");
    if (s.detumble_ratio_target > 0 && !(s.omega0_BN_B_rad_s.norm() > 0))
      fail("detumble_ratio_target", s.detumble_ratio_target, "the target does not tumble (omega0_BN_B_rad_s = 0)");
  }
  if (s.potentials == TugCharging::Charging) {
    if (s.target_model != TugTarget::Sphere)
      throw InvalidInput("potentials", "charging",
                         "charging potentials are built for sphere targets only (their sunlit area is fixed)");
    require_positive("beam_energy_eV", s.beam_energy_eV);
    require_positive("beam_current_max_A", s.beam_current_max_A);
    require_positive("emitter_current_max_A", s.emitter_current_max_A);
    touchless::charging::plasma_preset(s.plasma, "plasma");
  }
  // Physical ranges: outside them the run's numbers overflow (found by reasoning about the fuzz
  // target's raw values; each bound is orders of magnitude beyond any tug).
  auto within = [&](const char* field, double v, double lo, double hi) {
    if (!(v >= lo && v <= hi))
      fail(field, v, "outside the range [" + detail::to_str(lo) + ", " + detail::to_str(hi) + "] this model covers");
  };
  within("servicer_mass_kg", s.servicer_mass_kg, 1e-3, 1e9);
  within("target_mass_kg", s.target_mass_kg, 1e-3, 1e9);
  within("servicer_radius_m", s.servicer_radius_m, 1e-3, 1e3);
  within("target_radius_m", s.target_radius_m, 1e-3, 1e3);
  within("phi_S_V", std::abs(s.phi_S_V), 0, 1e7);
  within("phi_T_V", std::abs(s.phi_T_V), 0, 1e7);
  within("k_c", s.k_c, 1e8, 1e11);
  within("mu_m3_s2", s.mu_m3_s2, 1e10, 1e18);
  within("a0_m", s.a0_m, 1e5, 1e10);
  within("rho0_H_m", s.rho0_H_m.norm(), 0, 1e5);
  within("L_r_m", s.L_r_m, 0, 1e5);
  within("servicer_srp_area_m2", s.servicer_srp_area_m2, 0, 1e6);
  within("target_srp_area_m2", s.target_srp_area_m2, 0, 1e6);
  for (int i = 0; i < 3; ++i) {
    within(("K_diag[" + std::to_string(i) + "]").c_str(), s.K_diag[i], 0, 1.0);
    within(("P_diag[" + std::to_string(i) + "]").c_str(), s.P_diag[i], 0, 10.0);
  }
  within("omega0_BN_B_rad_s", s.omega0_BN_B_rad_s.norm(), 0, 1e3 * kDegR);
  within("beam_energy_eV", s.beam_energy_eV, 0, 1e7);
  within("beam_current_max_A", s.beam_current_max_A, 0, 10);
  within("emitter_current_max_A", s.emitter_current_max_A, 0, 10);
  require_positive("hours", s.hours);
  within("hours", s.hours, 0, 2.4e6);
  if (!(s.output_dt_s > 0) || !(s.hours * 3600.0 / s.output_dt_s <= 1e7))
    fail("output_dt_s", s.output_dt_s, "gives more than 1e7 samples over the horizon (hours = " + detail::to_str(s.hours) + ")");
  // A target below the resolution of the root functions is refused: found by fuzz_tractor,
  // delta_a_target_m = 4.9e-324 (subnormal) hung CVODE's root finder inside one CVode call.
  if (!(s.delta_a_target_m == 0 || (s.delta_a_target_m >= 1e-3 && std::isfinite(s.delta_a_target_m))))
    fail("delta_a_target_m", s.delta_a_target_m, "must be 0 (none) or finite and >= 1e-3 m");
  require_positive("output_dt_s", s.output_dt_s);
  if (!(s.rtol >= 1e-14 && s.rtol <= 1e-3)) fail("rtol", s.rtol, "must be in [1e-14, 1e-3]");
  if (!(s.max_step_s >= 0) || !std::isfinite(s.max_step_s)) fail("max_step_s", s.max_step_s, "must be finite and >= 0");
  if (!(s.max_wall_s >= 0) || !std::isfinite(s.max_wall_s)) fail("max_wall_s", s.max_wall_s, "must be finite and >= 0");
}

//! The settings of one phase: the mission's with the phase's guidance, potentials and exits.
TugSettings phase_settings(const TugSettings& base, const TugPhase& p) {
  TugSettings s = base;
  s.L_r_m = p.L_r_m;
  s.theta_r_deg = p.theta_r_deg;
  s.phi_r_deg = p.phi_r_deg;
  s.phi_S_V = p.phi_S_V;
  s.phi_T_V = p.phi_T_V;
  s.potential_law = p.potential_law;
  s.detumble_depth = p.detumble_depth;
  s.hours = p.max_hours;
  s.delta_a_target_m = p.delta_a_m;
  s.detumble_ratio_target = p.T_ratio;
  return s;
}

//! Validates a phase, naming its fields "phases[i].<field>".
void validate_phase(const TugSettings& base, const TugPhase& p, size_t i) {
  const std::string prefix = "phases[" + std::to_string(i) + "].";
  if (!(p.arc_step_deg == 0 || (p.arc_step_deg >= 1 && p.arc_step_deg <= 90)))
    detail::fail(prefix + "arc_step_deg", p.arc_step_deg, "must be 0 (the set-point at once) or in [1, 90] deg");
  if (p.arc_step_deg > 0 && base.law == TugLaw::Reference)
    detail::fail(prefix + "arc_step_deg", p.arc_step_deg,
                 "the walk may pass |phi| = 90 deg, where the reference law is singular: use law = 'engine'");
  try {
    validate_impl(phase_settings(base, p), p.kind == PhaseKind::Tug);
  } catch (const InvalidInput& e) {
    std::string field = e.field();
    if (field == "hours") field = "max_hours";
    if (field == "delta_a_target_m") field = "delta_a_m";
    if (field == "detumble_ratio_target") field = "T_ratio";
    const std::string rest = std::string(e.what()).substr(e.field().size() + 3);  // after " = "
    const auto colon = rest.find(": ");
    throw InvalidInput(prefix + field, rest.substr(0, colon), colon == std::string::npos ? "" : rest.substr(colon + 2));
  }
}
}  // namespace

void validate(const TugSettings& s) { validate_impl(s, true); }

namespace {

constexpr int kN = 23;  // state size
namespace Idx {
constexpr int rT = 0, vT = 3, rho = 6, rhod = 9, mS = 12, dvS = 13, dvT = 14, work = 15, quat = 16, omega = 20;
}
using State = Eigen::Matrix<double, kN, 1>;

struct Model {
  TugSettings s;  // the mission's settings with the current phase applied
  TugGains gains;
  double t0_mjd;

  bool body = false;  // box-and-panel: MSM torque and attitude integrated
  bool charged = false;  // potentials from the charging model
  TugChargingState cs;
  int lit = 1;  // lighting of the current integration segment (flipped at shadow roots)
  MsmInteraction<3, 1> msm;
  Matrix3d I = Matrix3d::Identity(), I_inv = Matrix3d::Identity();

  explicit Model(const TugSettings& set) : s(set), t0_mjd(set.epoch_mjd) {
    if (s.target_model == TugTarget::BoxAndPanel) {
      body = true;
      const MassProperties mp = box_and_panel();
      I = mp.inertia_cm_B;
      I_inv = I.inverse();
      msm = MsmInteraction<3, 1>(msm_model<3>(mp.cm_B_m),
                                 SphereSet<1>(VectorN<1>::Constant(s.servicer_radius_m), Positions<1>::Zero(), "servicer"),
                                 s.k_c);
    }
    gains.K = s.K_diag.asDiagonal();
    gains.P = s.P_diag.asDiagonal();
    apply(set);
  }

  void set_point() {
    gains.L_r_m = s.L_r_m;
    gains.theta_r_rad = s.theta_r_deg * kDegR;
    gains.phi_r_rad = s.phi_r_deg * kDegR;
  }

  void apply(const TugSettings& phase) {
    s = phase;
    set_point();
    charged = s.potentials == TugCharging::Charging;
    if (charged) cs = charging_potentials(s);
  }

  //! Positive in sunlight, negative in the cylindrical shadow, zero on its boundary.
  double shadow_function(double t, const Vector3d& r_N) const {
    return earth_shadow_function_m(r_N, sun_position_N(t0_mjd + t / 86400.0).normalized());
  }

  //! Everything at (t, y): accelerations, thrust, force, charges.
  struct Eval {
    Vector3d r_S, v_S, F_es_S, thrust, a_T, a_S_grav_free, rho_dd;
    Vector3d a_T_pert;  // every non-Keplerian acceleration of the target
    double q_S = 0, q_T = 0, mdot = 0, phi_S = 0, phi_T = 0;
    Vector3d L_T_B = Vector3d::Zero();  // [N m] torque on the target about its CM
    TugOutput law;
  };

  //! The target potential of the detumble law: its magnitude in [(1 - depth), 1] |phi_T_V|
  //! (sign kept), pushed by a smooth switch toward the end that lowers d(T_rot)/dt =
  //! omega . L, L = phi_S^2 L_SS + phi_S phi_T L_ST + phi_T^2 L_TT (docs/tractor.md §2.3).
  double detumble_potential(const Vector3d& w, const Vector3d& L_ST, const Vector3d& L_TT) const {
    const double phi_max = std::abs(s.phi_T_V), sgn = s.phi_T_V < 0 ? -1.0 : 1.0;
    const double mid = sgn * phi_max * (1 - 0.5 * s.detumble_depth), half = 0.5 * phi_max * s.detumble_depth;
    const double slope = s.phi_S_V * w.dot(L_ST) + 2 * mid * w.dot(L_TT);  // d(omega . L)/d(phi_T) at mid
    const double scale = w.norm() * (std::abs(s.phi_S_V) * L_ST.norm() + 2 * std::abs(mid) * L_TT.norm());
    if (!(scale > 0)) return mid;
    return mid - half * std::tanh(slope / (s.detumble_layer * scale));
  }

  //! Non-Keplerian, non-electrostatic acceleration of a craft of mass m, area A at r.
  Vector3d perturbation(const Vector3d& r, double m, double area, const Vector3d& sun, const Vector3d& moon) const {
    Vector3d a = Vector3d::Zero();
    if (s.j2) a += j2_acceleration(s.mu_m3_s2, r);
    if (s.sun) a += third_body_acceleration(kMuSun_m3_s2, sun, r);
    if (s.moon) a += third_body_acceleration(kMuMoon_m3_s2, moon, r);
    if (s.srp) {
      const Vector3d d = r - sun;  // from the Sun to the craft
      const double dn = d.norm();
      a += sunlight(r, sun) * kSolarPressure_N_m2 * (kAU_m / dn) * (kAU_m / dn) * s.srp_cr * area / m * d / dn;
    }
    return a;
  }

  //! charges: the sphere charges at the potentials applied (one more MSM solve when the
  //! detumble law moved phi_T; the right-hand side does not need them).
  void eval(double t, const State& y, Eval& e, bool charges = false) const {
    const Vector3d r_T = y.segment<3>(Idx::rT), v_T = y.segment<3>(Idx::vT);
    const Vector3d rho = y.segment<3>(Idx::rho), rhod = y.segment<3>(Idx::rhod);
    const double m_S = y[Idx::mS];
    e.r_S = r_T - rho;
    e.v_S = v_T - rhod;
    e.phi_S = charged ? cs.phi_S_V[lit] : s.phi_S_V;
    e.phi_T = charged ? cs.phi_T_V[lit] : s.phi_T_V;
    if (body) {
      const Quat beta = y.segment<4>(Idx::quat) / y.segment<4>(Idx::quat).norm();
      const Matrix3d BN = dcm_BN(beta);
      const Vector3d w = y.segment<3>(Idx::omega);
      typename MsmInteraction<3, 1>::Result m;
      msm.resize(m);
      msm.evaluate(BN * (-rho), s.phi_S_V, s.phi_T_V, m);  // servicer from the target CM, in B
      if (s.potential_law == TugPotential::Detumble) e.phi_T = detumble_potential(w, m.L_ST_B, m.L_TT_B);
      e.L_T_B = m.torque(e.phi_S, e.phi_T);
      e.F_es_S = -(BN.transpose() * m.force_target(e.phi_S, e.phi_T));
      if (charges && (e.phi_T != s.phi_T_V || e.phi_S != s.phi_S_V)) msm.evaluate(BN * (-rho), e.phi_S, e.phi_T, m);
      e.q_S = m.q_S.sum();
      e.q_T = m.q_T.sum();
    } else {
      e.F_es_S = two_sphere_force(s.k_c, s.servicer_radius_m, s.target_radius_m, e.phi_S, e.phi_T, rho, e.q_S, e.q_T);
    }
    Vector3d sun = Vector3d::Zero(), moon = Vector3d::Zero();
    const double mjd = t0_mjd + t / 86400.0;
    if (s.sun || s.srp) sun = sun_position_N(mjd);
    if (s.moon) moon = moon_position_N(mjd);
    const Vector3d p_T = perturbation(r_T, s.target_mass_kg, s.target_srp_area_m2, sun, moon);
    const Vector3d p_S = perturbation(e.r_S, m_S, s.servicer_srp_area_m2, sun, moon);
    TugInput in;
    in.r_S_N = e.r_S;
    in.v_S_N = e.v_S;
    in.r_T_N = r_T;
    in.v_T_N = v_T;
    in.F_es_S_N = e.F_es_S;
    in.m_S_kg = m_S;
    in.m_T_kg = s.target_mass_kg;
    in.mu_m3_s2 = s.mu_m3_s2;
    in.a_diff_N = p_T - p_S;
    e.law = s.law == TugLaw::Reference ? et_spherical_reference(in, gains) : tug_thrust(in, gains);
    e.thrust = e.law.thrust_N;
    const double T = e.thrust.norm();
    if (T > s.force_limit_N) e.thrust *= s.force_limit_N / T;
    e.mdot = std::isfinite(s.isp_s) ? -e.thrust.norm() / (s.isp_s * kG0_m_s2) : 0.0;
    e.a_T_pert = p_T - e.F_es_S / s.target_mass_kg;
    const double r = r_T.norm();
    e.a_T = -s.mu_m3_s2 * r_T / (r * r * r) + e.a_T_pert;
    e.rho_dd = relative_gravity(s.mu_m3_s2, r_T, rho) + p_T - p_S - e.F_es_S / s.target_mass_kg -
               (e.F_es_S + e.thrust) / m_S;
  }

  void rhs(double t, const State& y, State& f) const {
    Eval e;
    eval(t, y, e);
    f.segment<3>(Idx::rT) = y.segment<3>(Idx::vT);
    f.segment<3>(Idx::vT) = e.a_T;
    f.segment<3>(Idx::rho) = y.segment<3>(Idx::rhod);
    f.segment<3>(Idx::rhod) = e.rho_dd;
    f[Idx::mS] = e.mdot;
    f[Idx::dvS] = e.thrust.norm() / y[Idx::mS];
    f[Idx::dvT] = e.F_es_S.norm() / s.target_mass_kg;
    // J2 is conservative and counted in the energy; every other non-Keplerian force does work.
    Vector3d a_work = e.a_T_pert;
    if (s.j2) a_work -= j2_acceleration(s.mu_m3_s2, y.segment<3>(Idx::rT));
    f[Idx::work] = y.segment<3>(Idx::vT).dot(a_work);
    if (body) {
      const Vector3d w = y.segment<3>(Idx::omega);
      f.segment<4>(Idx::quat) = quat_rate(y.segment<4>(Idx::quat), w);
      f.segment<3>(Idx::omega) = omega_rate(I, I_inv, w, e.L_T_B);
    } else {
      f.segment<7>(Idx::quat).setZero();
    }
  }

  double T_rot(const State& y) const { return body ? kinetic_energy(I, y.segment<3>(Idx::omega)) : 0.0; }

  double energy_T(const State& y) const {
    const Vector3d r = y.segment<3>(Idx::rT);
    double E = 0.5 * y.segment<3>(Idx::vT).squaredNorm() - s.mu_m3_s2 / r.norm();
    if (s.j2) E += j2_potential(s.mu_m3_s2, r);
    return E;
  }
};

struct UserData {
  const Model* model;
  long rhs_evals = 0;
  double a0_T = 0;
  double T0 = 0;  // [J] initial rotational energy
  double contact_m = 0;  // [m] servicer radius + target bound
  std::chrono::steady_clock::time_point wall0 = std::chrono::steady_clock::now();
  bool out_of_time = false;  // the wall budget ran out: every callback fails from then on
  std::exception_ptr error;
};

int cb_rhs(double t, N_Vector y, N_Vector f, void* ud) {
  auto* u = static_cast<UserData*>(ud);
  ++u->rhs_evals;
  try {
    // Once the budget ran out every call fails: CVODE may retry a step after one failed call
    // (fuzz_tractor found a run that kept going on the other 255 of every 256).
    const double budget = u->model->s.max_wall_s;
    if (u->out_of_time ||
        (budget > 0 && u->rhs_evals % 256 == 0 &&
         std::chrono::duration<double>(std::chrono::steady_clock::now() - u->wall0).count() > budget)) {
      if (!u->out_of_time)
        u->error = std::make_exception_ptr(NumericalError("the wall-time budget max_wall_s = " + detail::to_str(budget) +
                                                          " s ran out at t = " + detail::to_str(t) + " s"));
      u->out_of_time = true;
      return -1;
    }
    Eigen::Map<const State> Y(N_VGetArrayPointer(y));
    State F;
    u->model->rhs(t, Y, F);
    if (!F.allFinite()) return 1;  // recoverable: CVODE retries with a smaller step
    Eigen::Map<State>(N_VGetArrayPointer(f)) = F;
    return 0;
  } catch (...) {
    u->error = std::current_exception();
    return -1;
  }
}

int cb_root(double t, N_Vector y, double* g, void* ud) {
  auto* u = static_cast<UserData*>(ud);
  if (u->out_of_time) return -1;
  Eigen::Map<const State> Y(N_VGetArrayPointer(y));
  const TugSettings& s = u->model->s;
  const double a = semimajor_axis(s.mu_m3_s2, Y.segment<3>(Idx::rT), Y.segment<3>(Idx::vT));
  g[0] = s.delta_a_target_m > 0 ? a - u->a0_T - s.delta_a_target_m : -1.0;
  g[1] = Y.segment<3>(Idx::rho).norm() - u->contact_m;
  g[2] = s.detumble_ratio_target > 0 ? u->model->T_rot(Y) / u->T0 - s.detumble_ratio_target : 1.0;
  g[3] = u->model->charged ? u->model->shadow_function(t, Y.segment<3>(Idx::rT)) : 1.0;
  return 0;
}

void keep_message(int error_code, const char* module, const char* function, char* msg, void* eh_data) {
  if (error_code < 0)
    *static_cast<std::string*>(eh_data) =
        std::string(module ? module : "CVODE") + " " + (function ? function : "") + ": " + (msg ? msg : "");
}

void check(int flag, const char* what) {
  if (flag < 0) throw NumericalError(std::string("tug run: ") + what + " failed with flag " + std::to_string(flag));
}

//! RAII of the SUNDIALS objects of one run.
struct Cvode {
  SUNContext ctx = nullptr;
  N_Vector y = nullptr, atol = nullptr;
  SUNNonlinearSolver nls = nullptr;
  void* mem = nullptr;
  Cvode() {
    if (SUNContext_Create(nullptr, &ctx) != 0) throw NumericalError("SUNContext_Create failed");
  }
  ~Cvode() {
    if (mem) CVodeFree(&mem);
    if (nls) SUNNonlinSolFree(nls);
    if (y) N_VDestroy(y);
    if (atol) N_VDestroy(atol);
    SUNContext_Free(&ctx);
  }
};

}  // namespace

TugResult run_tug(const TugSettings& s) {
  validate(s);
  TugPhase p;
  p.name = s.name;
  p.kind = PhaseKind::Tug;
  p.L_r_m = s.L_r_m;
  p.theta_r_deg = s.theta_r_deg;
  p.phi_r_deg = s.phi_r_deg;
  p.phi_S_V = s.phi_S_V;
  p.phi_T_V = s.phi_T_V;
  p.potential_law = s.potential_law;
  p.detumble_depth = s.detumble_depth;
  p.max_hours = s.hours;
  p.delta_a_m = s.delta_a_target_m;
  p.T_ratio = s.detumble_ratio_target;
  TugResult r = run_mission(s, {p});
  // A plain run's status: how its one phase ended.
  const std::string& exit = r.phases.front().exit;
  r.status = exit == "time" ? "completed" : exit == "delta-a" ? "target-reached" : exit;
  return r;
}

namespace {
//! The set-points of a phase with arc_step_deg > 0 (TugPhase::arc_step_deg), from rho_H (the
//! target from the servicer, servicer Hill frame) at the phase's start: (L_r, theta, phi) out
//! (or in) to L_r at the start direction, then along the great circle to the phase's own.
std::vector<Vector3d> arc_set_points(const TugPhase& p, const Vector3d& rho_H) {
  const Vector3d goal(p.L_r_m, p.theta_r_deg * kDegR, p.phi_r_deg * kDegR);
  const Vector3d u0 = rho_H.normalized(), u1 = spherical_frame_SH(goal.y(), goal.z()).row(0).transpose();
  const double angle = std::atan2(u0.cross(u1).norm(), u0.dot(u1));
  const int k = int(std::ceil(angle / (p.arc_step_deg * kDegR) - 1e-9));
  Vector3d axis = u0.cross(u1);
  if (axis.norm() < 1e-9 * std::max(1.0, angle)) {  // (anti)parallel: any great circle through u0
    Eigen::Index i;
    u0.cwiseAbs().minCoeff(&i);
    axis = u0.cross(Vector3d::Unit(i));
  }
  axis.normalize();
  const auto spherical = [&](const Vector3d& u) {
    return Vector3d(p.L_r_m, std::atan2(u.x(), -u.y()), std::asin(std::clamp(-u.z(), -1.0, 1.0)));
  };
  std::vector<Vector3d> out{spherical(u0)};
  for (int j = 1; j < k; ++j) {
    const double a = angle * j / k;
    out.push_back(spherical(std::cos(a) * u0 + std::sin(a) * axis.cross(u0)));
  }
  if (k >= 1) out.push_back(goal);
  return out;
}
}  // namespace

void validate_mission(const TugSettings& base, const std::vector<TugPhase>& phases, size_t offset,
                      bool after_detumble) {
  if (phases.empty()) throw InvalidInput("phases", "[]", "a mission needs at least one phase");
  for (size_t i = 0; i < phases.size(); ++i) {
    validate_phase(base, phases[i], offset + i);
    if (phases[i].requires_detumbled && (phases[i].kind != PhaseKind::Tug || !after_detumble))
      throw InvalidInput("phases[" + std::to_string(offset + i) + "].requires_detumbled", "true",
                         phases[i].kind != PhaseKind::Tug
                             ? "only a tug phase waits for the detumble"
                             : "no detumble phase comes first (a removal's first phase, kind 'detumble'): the tug "
                               "could never start");
  }
}

namespace {
constexpr double kInfTime = std::numeric_limits<double>::infinity();

//! run_mission and run_mission_from: h null, the mission's own initial state; else from h.
TugResult run_mission_impl(const TugSettings& base, const std::vector<TugPhase>& phases, const Handover* h,
                           size_t offset) {
  validate_mission(base, phases, offset, h != nullptr);
  const auto wall0 = std::chrono::steady_clock::now();
  const TugSettings& s = base;
  Model model(phase_settings(base, phases.front()));
  State y0;
  const double t0 = h ? h->t_s : 0.0;
  if (h) {
    y0.segment<3>(Idx::rT) = h->r_T_N;
    y0.segment<3>(Idx::vT) = h->v_T_N;
    y0.segment<3>(Idx::rho) = h->rho_N;
    y0.segment<3>(Idx::rhod) = h->rhod_N;
    y0[Idx::mS] = h->m_S_kg;
    y0[Idx::dvS] = h->dv_S_m_s;
    y0[Idx::dvT] = y0[Idx::work] = 0;
    y0.segment<4>(Idx::quat) = h->quat_BN;
    y0.segment<3>(Idx::omega) = h->omega_BN_B;
    if (!y0.allFinite()) throw InvalidInput("handover", "non-finite", "the state handed over is not finite");
  } else {
    // The servicer on its elements; the target at rho0 (Hill) with the same velocity.
    Elements el{s.a0_m, s.e0, s.i0_deg * kDegR, s.raan0_deg * kDegR, s.argp0_deg * kDegR, s.f0_deg * kDegR};
    Vector3d r_S, v_S;
    elements_to_rv(s.mu_m3_s2, el, r_S, v_S);
    const Vector3d rho0 = hill_frame(r_S, v_S).HN.transpose() * s.rho0_H_m;
    y0.segment<3>(Idx::rT) = r_S + rho0;
    y0.segment<3>(Idx::vT) = v_S;
    y0.segment<3>(Idx::rho) = rho0;
    y0.segment<3>(Idx::rhod).setZero();
    y0[Idx::mS] = s.servicer_mass_kg;
    y0[Idx::dvS] = y0[Idx::dvT] = y0[Idx::work] = 0;
    y0.segment<4>(Idx::quat) = normalized(s.quat0_BN);
    y0.segment<3>(Idx::omega) = s.omega0_BN_B_rad_s;
  }

  model.lit = model.charged ? (model.shadow_function(t0, y0.segment<3>(Idx::rT)) > 0 ? 1 : 0) : 1;
  UserData ud;
  ud.model = &model;
  const double a0 = semimajor_axis(s.mu_m3_s2, y0.segment<3>(Idx::rT), y0.segment<3>(Idx::vT));
  ud.a0_T = a0;
  ud.T0 = h ? h->T0_J : model.T_rot(y0);
  ud.contact_m = s.servicer_radius_m + target_bound_m(s);
  const double E0 = model.energy_T(y0);

  TugResult res;
  const auto& cols = tug_columns();
  std::vector<Eigen::VectorXd> rows;
  double phase_index = h ? h->phase_index : 0.0;
  auto record = [&](double t, const State& y) {
    Model::Eval e;
    model.eval(t, y, e, true);
    Eigen::VectorXd row(cols.size());
    const Vector3d r_T = y.segment<3>(Idx::rT), v_T = y.segment<3>(Idx::vT);
    double ecc, inc;
    ecc_incl(s.mu_m3_s2, r_T, v_T, ecc, inc);
    const HillFrame HT = hill_frame(r_T, v_T);  // the target's
    const Quat q_BN = y.segment<4>(Idx::quat) / y.segment<4>(Idx::quat).norm();
    const Quat q_BH = quat_from_dcm(dcm_BN(q_BN) * HT.HN.transpose());
    const Vector3d w_B = y.segment<3>(Idx::omega);
    row << t, semimajor_axis(s.mu_m3_s2, r_T, v_T), ecc, inc / kDegR, semimajor_axis(s.mu_m3_s2, e.r_S, e.v_S),
        y.segment<3>(Idx::rho).norm(), e.law.X.x(), e.law.X.y() / kDegR, e.law.X.z() / kDegR, e.thrust.norm(),
        e.thrust.dot(e.v_S.normalized()), e.F_es_S.norm(), -e.F_es_S.dot(v_T.normalized()), y[Idx::mS], y[Idx::dvS],
        y[Idx::dvT], model.energy_T(y), y[Idx::work], e.q_S, e.q_T, e.phi_T, model.T_rot(y),
        y.segment<3>(Idx::omega).norm() / kDegR, e.phi_S, phase_index, double(model.lit),
        model.charged ? model.cs.beam_power_W[model.lit] : 0.0, q_BH, w_B / kDegR, HT.HN * (-y.segment<3>(Idx::rho));
    rows.push_back(row);
  };

  Cvode cv;
  cv.y = N_VNew_Serial(kN, cv.ctx);
  cv.atol = N_VNew_Serial(kN, cv.ctx);
  Eigen::Map<State>(N_VGetArrayPointer(cv.y)) = y0;
  {
    const double n0 = std::sqrt(s.mu_m3_s2 / (s.a0_m * s.a0_m * s.a0_m));
    double L = 0;
    for (const auto& p : phases) L = std::max(L, p.L_r_m);
    State scale;
    scale.segment<3>(Idx::rT).setConstant(s.a0_m);
    scale.segment<3>(Idx::vT).setConstant(n0 * s.a0_m);
    scale.segment<3>(Idx::rho).setConstant(L);
    scale.segment<3>(Idx::rhod).setConstant(n0 * L);
    scale[Idx::mS] = s.servicer_mass_kg;
    scale[Idx::dvS] = scale[Idx::dvT] = 1.0;
    scale[Idx::work] = std::abs(E0);
    scale.segment<4>(Idx::quat).setConstant(1.0);
    scale.segment<3>(Idx::omega).setConstant(std::max(s.omega0_BN_B_rad_s.norm(), 1e-6));
    Eigen::Map<State>(N_VGetArrayPointer(cv.atol)) = s.rtol * scale;
  }
  cv.mem = CVodeCreate(CV_ADAMS, cv.ctx);
  if (!cv.mem) throw NumericalError("CVodeCreate failed");
  std::string message;
  check(CVodeSetErrHandlerFn(cv.mem, keep_message, &message), "CVodeSetErrHandlerFn");
  check(CVodeInit(cv.mem, cb_rhs, t0, cv.y), "CVodeInit");
  check(CVodeSVtolerances(cv.mem, s.rtol, cv.atol), "CVodeSVtolerances");
  check(CVodeSetUserData(cv.mem, &ud), "CVodeSetUserData");
  cv.nls = SUNNonlinSol_FixedPoint(cv.y, 0, cv.ctx);
  check(CVodeSetNonlinearSolver(cv.mem, cv.nls), "CVodeSetNonlinearSolver");
  check(CVodeSetMaxNumSteps(cv.mem, 10000000), "CVodeSetMaxNumSteps");
  if (s.max_step_s > 0) check(CVodeSetMaxStep(cv.mem, s.max_step_s), "CVodeSetMaxStep");
  check(CVodeRootInit(cv.mem, 4, cb_root), "CVodeRootInit");
  int dir[4] = {1, -1, -1, 0};
  check(CVodeSetRootDirection(cv.mem, dir), "CVodeSetRootDirection");
  check(CVodeSetNoInactiveRootWarn(cv.mem), "CVodeSetNoInactiveRootWarn");

  record(t0, y0);
  double t = t0;
  bool detumbled = h && h->detumbled, stop = false;
  State y = y0;
  for (size_t ip = 0; ip < phases.size() && !stop; ++ip) {
    const TugPhase& ph = phases[ip];
    PhaseSummary sum;
    sum.name = ph.name;
    sum.kind = phase_kind_name(ph.kind);
    sum.t_start_s = t;
    if (ph.requires_detumbled && !detumbled) {
      sum.exit = "not-started";
      sum.t_end_s = t;
      res.phases.push_back(sum);
      res.status = "detumble-not-reached";
      res.message = "phase '" + ph.name + "' requires the detumble, which did not reach its T_ratio";
      break;
    }
    phase_index = (h ? h->phase_index : 0.0) + double(ip);
    const size_t first_row = rows.size();
    if (ip > 0) {
      model.apply(phase_settings(base, ph));
      check(CVodeReInit(cv.mem, t, cv.y), "CVodeReInit");  // the right-hand side jumps here
      record(t, y);
    }
    ud.a0_T = semimajor_axis(s.mu_m3_s2, y.segment<3>(Idx::rT), y.segment<3>(Idx::vT));
    const State y_start = y;
    const double t_end = t + ph.max_hours * 3600.0;
    check(CVodeSetStopTime(cv.mem, t_end), "CVodeSetStopTime");
    sum.exit = "time";
    // arc_step_deg: the set-points of the walk, each held for an equal share of the phase.
    std::vector<Vector3d> walk;
    if (ph.arc_step_deg > 0) {
      const Vector3d r_S = y.segment<3>(Idx::rT) - y.segment<3>(Idx::rho);
      const Vector3d v_S = y.segment<3>(Idx::vT) - y.segment<3>(Idx::rhod);
      walk = arc_set_points(ph, hill_frame(r_S, v_S).HN * y.segment<3>(Idx::rho));
    }
    size_t next_point = 0;
    double t_point = kInfTime;
    const auto take_point = [&]() {  // the walk's next set-point from now on
      const Vector3d& X = walk[next_point++];
      model.gains.L_r_m = X.x(), model.gains.theta_r_rad = X.y(), model.gains.phi_r_rad = X.z();
      t_point = next_point < walk.size() ? sum.t_start_s + double(next_point) * ph.max_hours * 3600.0 / double(walk.size())
                                         : kInfTime;
    };
    if (!walk.empty()) {
      take_point();
      check(CVodeReInit(cv.mem, t, cv.y), "CVodeReInit");
    }
    for (long k = 1;; ++k) {
      const double t_grid = std::min(sum.t_start_s + k * s.output_dt_s, t_end);
      const double tout = std::min(t_grid, t_point);
      const int flag = CVode(cv.mem, tout, cv.y, &t, CV_NORMAL);
      y = Eigen::Map<const State>(N_VGetArrayPointer(cv.y));
      if (flag < 0) {
        sum.exit = "failed";
        res.status = "failed";
        res.message = message.empty() ? "CVODE flag " + std::to_string(flag) : message;
        if (ud.error) {
          try {
            std::rethrow_exception(ud.error);
          } catch (const std::exception& ex) {
            res.message = ex.what();
          }
        }
        res.message = "phase '" + ph.name + "' at t = " + detail::to_str(t) + " s: " + res.message;
        stop = true;
        break;
      }
      record(t, y);
      if (flag != CV_ROOT_RETURN && t >= t_point) {
        take_point();  // the walk's next set-point: the right-hand side jumps here
        check(CVodeReInit(cv.mem, t, cv.y), "CVodeReInit");
        if (t < t_grid) --k;
        continue;
      }
      if (flag == CV_ROOT_RETURN) {
        int found[4] = {0, 0, 0, 0};
        CVodeGetRootInfo(cv.mem, found);
        if (found[3] && !found[0] && !found[1] && !found[2]) {
          // into or out of the shadow: the potentials jump; go on from here with the new ones
          model.lit = found[3] > 0 ? 1 : 0;
          check(CVodeReInit(cv.mem, t, cv.y), "CVodeReInit");
          --k;
          continue;
        }
        if (found[1]) {
          sum.exit = "contact";
          res.status = "contact";
          res.message = "the craft touched at t = " + detail::to_str(t) + " s, in phase '" + ph.name + "'";
          stop = true;
        } else {
          sum.exit = found[2] ? "detumbled" : "delta-a";
        }
        break;
      }
      if (t >= t_end) break;
    }
    if (sum.exit == "detumbled") detumbled = true;
    sum.t_end_s = t;
    sum.delta_a_m = semimajor_axis(s.mu_m3_s2, y.segment<3>(Idx::rT), y.segment<3>(Idx::vT)) - ud.a0_T;
    sum.dv_S_m_s = y[Idx::dvS] - y_start[Idx::dvS];
    sum.propellant_kg = y_start[Idx::mS] - y[Idx::mS];
    sum.T_ratio_end = ud.T0 > 0 ? model.T_rot(y) / ud.T0 : 0.0;
    const Eigen::Index sep = tug_column("separation_m");
    sum.separation_min_m = std::numeric_limits<double>::infinity();
    for (size_t r = first_row; r < rows.size(); ++r) {
      sum.separation_min_m = std::min(sum.separation_min_m, rows[r][sep]);
      sum.separation_max_m = std::max(sum.separation_max_m, rows[r][sep]);
    }
    res.phases.push_back(sum);
  }
  long steps = 0;
  CVodeGetNumSteps(cv.mem, &steps);
  res.steps = steps;
  res.rhs_evals = ud.rhs_evals;
  res.samples.resize(Eigen::Index(rows.size()), Eigen::Index(cols.size()));
  for (size_t i = 0; i < rows.size(); ++i) res.samples.row(Eigen::Index(i)) = rows[i].transpose();
  const auto last = res.samples.row(res.samples.rows() - 1);
  const auto at = [&](const char* name) { return last[tug_column(name)]; };
  res.t_end_s = at("t_s");
  res.delta_a_m = at("a_T_m") - a0;
  res.dv_S_m_s = at("dv_S_m_s");
  res.dv_T_m_s = at("dv_T_m_s");
  res.propellant_kg = s.servicer_mass_kg - at("m_S_kg");
  res.min_separation_m = res.samples.col(tug_column("separation_m")).minCoeff();
  res.max_separation_m = res.samples.col(tug_column("separation_m")).maxCoeff();
  res.T_rot_ratio = ud.T0 > 0 ? at("T_rot_J") / ud.T0 : 0.0;
  res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return res;
}

}  // namespace

TugResult run_mission(const TugSettings& base, const std::vector<TugPhase>& phases) {
  return run_mission_impl(base, phases, nullptr, 0);
}

TugResult run_mission_from(const TugSettings& base, const std::vector<TugPhase>& phases, const Handover& h,
                           size_t phase_offset) {
  return run_mission_impl(base, phases, &h, phase_offset);
}

}  // namespace touchless::tractor
