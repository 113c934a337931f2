// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The electrostatic tractor (docs/tractor.md): the servicer S flies ahead of the target T,
// the two are charged to opposite signs, and S's thrusters hold the separation while the
// attraction drags T to a higher orbit.
//
// Names: S = the servicer (the tug; Basilisk's "servicer"/"T"), T = the target (the debris;
// Basilisk's "debris"/"D"). rho = r_TS_N = r_T_N - r_S_N, the target relative to the
// servicer, and H is the Hill frame of the *servicer* (x radial, y along-track, z orbit
// normal). Spherical coordinates of rho in H (Hogan & Schaub, JGCD 2013):
//   L = |rho|, theta = atan2(x, -y), phi = asin(-z / L),
//   rho_H = L (cos(phi) sin(theta), -cos(phi) cos(theta), -sin(phi)),
// so (L_r, 0, 0) puts the target L_r behind the servicer along-track.
//
// Two tug laws (docs/tractor.md §2):
//   et_spherical_reference  the reference simulator's etSphericalControl, quirks included
//                           (CW dynamics with n from the osculating a, no angle wrapping,
//                           1/cos(phi) singularity, no checks): for case-by-case comparison;
//   tug_thrust              the engine's default: the same gains acting on the Cartesian
//                           error resolved in the reference's spherical directions, with the
//                           exact (nonlinear) relative dynamics fed forward: no angle, no
//                           singularity, exact for eccentric orbits; inputs are checked.
//
// run_tug propagates the target's absolute orbit and the relative state together (src/tractor.cpp).
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "touchless/attitude.hpp"  // dcm_BN_from_mrp
#include "touchless/errors.hpp"
#include "touchless/fields.hpp"
#include "touchless/geometry.hpp"  // kKeepOutMargin_m, the detumble's keep-out margin
#include "touchless/orbit.hpp"  // kEarthRadius_m, the shadow

namespace touchless::tractor {

inline constexpr double kG0_m_s2 = 9.80665;              //!< [m/s^2] standard gravity (Isp -> exhaust speed)
inline constexpr double kJ2Earth = 1.08262668e-3;        //!< Earth J2 (EGM96)
inline constexpr double kMuSun_m3_s2 = 1.32712440018e20;  //!< [m^3/s^2]
inline constexpr double kMuMoon_m3_s2 = 4.9028000661e12;  //!< [m^3/s^2]
inline constexpr double kAU_m = 1.495978707e11;          //!< [m]
inline constexpr double kSolarPressure_N_m2 = 4.56e-6;   //!< [N/m^2] solar radiation pressure at 1 AU
inline constexpr double kMuBasilisk_m3_s2 = 3.98600436e14;  //!< the reference simulator's createEarth() GM

using Eigen::Matrix3d;
using Eigen::Vector3d;
using Vector6d = Eigen::Matrix<double, 6, 1>;

// ---------------------------------------------------------------------------------------
// Orbit utilities

//! Hill frame of a craft at (r_N, v_N): [HN] rows x = r/|r|, z = h/|h|, y = z x x, and the
//! frame's rate omega_HN_N = (r x v)/|r|^2 (exact for the osculating orbit).
struct HillFrame {
  Matrix3d HN;
  Vector3d omega_HN_N;
};
inline HillFrame hill_frame(const Vector3d& r_N, const Vector3d& v_N) {
  const Vector3d h = r_N.cross(v_N);
  HillFrame out;
  out.HN.row(0) = r_N.normalized().transpose();
  out.HN.row(2) = h.normalized().transpose();
  out.HN.row(1) = out.HN.row(2).cross(out.HN.row(0));
  out.omega_HN_N = h / r_N.squaredNorm();
  return out;
}

//! Classical orbit elements: a [m], e, i, raan, argument of periapsis, true anomaly [rad].
struct Elements {
  double a_m = 0, e = 0, i_rad = 0, raan_rad = 0, argp_rad = 0, f_rad = 0;
};

//! r, v [m, m/s] of an elliptic orbit from its elements.
inline void elements_to_rv(double mu, const Elements& el, Vector3d& r_N, Vector3d& v_N) {
  const double p = el.a_m * (1 - el.e * el.e);
  const double r = p / (1 + el.e * std::cos(el.f_rad));
  const double cO = std::cos(el.raan_rad), sO = std::sin(el.raan_rad);
  const double ci = std::cos(el.i_rad), si = std::sin(el.i_rad);
  const double u = el.argp_rad + el.f_rad, cu = std::cos(u), su = std::sin(u);
  r_N = r * Vector3d(cO * cu - sO * su * ci, sO * cu + cO * su * ci, su * si);
  const double k = -std::sqrt(mu / p);
  const double su_e = su + el.e * std::sin(el.argp_rad), cu_e = cu + el.e * std::cos(el.argp_rad);
  v_N = k * Vector3d(cO * su_e + sO * cu_e * ci, sO * su_e - cO * cu_e * ci, -cu_e * si);
}

//! Osculating semimajor axis [m] from the vis-viva energy (negative for escape orbits).
inline double semimajor_axis(double mu, const Vector3d& r_N, const Vector3d& v_N) {
  return 1.0 / (2.0 / r_N.norm() - v_N.squaredNorm() / mu);
}

//! Eccentricity and inclination [rad] of the osculating orbit.
inline void ecc_incl(double mu, const Vector3d& r_N, const Vector3d& v_N, double& e, double& i_rad) {
  const Vector3d h = r_N.cross(v_N);
  const Vector3d e_vec = v_N.cross(h) / mu - r_N.normalized();
  e = e_vec.norm();
  i_rad = std::acos(std::clamp(h.z() / h.norm(), -1.0, 1.0));
}

// ---------------------------------------------------------------------------------------
// Tug laws

//! What a tug law reads: both craft's inertial states, the servicer's attitude (for the body-
//! frame output), the electrostatic force on the servicer (the feed-forward estimate), the
//! masses and the gravitational parameter.
struct TugInput {
  Vector3d r_S_N = Vector3d::Zero(), v_S_N = Vector3d::Zero();  //!< [m, m/s] servicer
  Vector3d r_T_N = Vector3d::Zero(), v_T_N = Vector3d::Zero();  //!< [m, m/s] target
  Vector3d sigma_BN = Vector3d::Zero();                         //!< servicer attitude (MRP)
  Vector3d F_es_S_N = Vector3d::Zero();  //!< [N] electrostatic force on the servicer
  double m_S_kg = 500, m_T_kg = 2000;
  double mu_m3_s2 = 3.986004418e14;
  //! [m/s^2] known differential perturbation a_T - a_S (J2, third bodies, SRP) fed forward
  //! by tug_thrust (the reference law has none)
  Vector3d a_diff_N = Vector3d::Zero();
};

//! Gains and set-point: K [1/s^2], P [1/s] (3x3, acting on (L, theta, phi) in the reference
//! law, on the Cartesian error in the reference's (L, theta, phi) directions in tug_thrust),
//! the reference separation L_r [m] and angles theta_r, phi_r [rad].
struct TugGains {
  Matrix3d K = 4e-7 * Matrix3d::Identity();
  Matrix3d P = 1.85 * std::sqrt(4e-7) * Matrix3d::Identity();
  double L_r_m = 30.0, theta_r_rad = 0.0, phi_r_rad = 0.0;
};

struct TugOutput {
  Vector3d thrust_N = Vector3d::Zero();  //!< [N] thrust on the servicer, inertial
  Vector3d thrust_B = Vector3d::Zero();  //!< [N] the same in the servicer body frame
  Vector3d X = Vector3d::Zero();         //!< (L [m], theta [rad], phi [rad])
  Vector3d Xdot = Vector3d::Zero();      //!< their rates
};

//! Rows: the unit vectors of increasing L, theta and of -phi (the reference's [SH]) at (theta, phi).
inline Matrix3d spherical_frame_SH(double theta, double phi) {
  const double ct = std::cos(theta), st = std::sin(theta), cp = std::cos(phi), sp = std::sin(phi);
  Matrix3d SH;
  SH << cp * st, -ct * cp, -sp,  //
      ct, st, 0,                 //
      st * sp, -ct * sp, cp;
  return SH;
}

//! The reference simulator's etSphericalControl (bsk 2.12.1) for one state, quirks included
//! (header comment); no input is checked, as there. The closed loop it aims at is
//! Xdd + P Xd + K (X - X_r) = 0 under CW dynamics with n = sqrt(mu / a^3), a osculating.
inline TugOutput et_spherical_reference(const TugInput& in, const TugGains& g) {
  const HillFrame H = hill_frame(in.r_S_N, in.v_S_N);
  const Vector3d rho_N = in.r_T_N - in.r_S_N;
  const Vector3d rho_H = H.HN * rho_N;
  const Vector3d rhop_H = H.HN * (in.v_T_N - in.v_S_N - H.omega_HN_N.cross(rho_N));
  const double L = rho_H.norm();
  const double theta = std::atan2(rho_H.x(), -rho_H.y());
  const double phi = std::asin(std::clamp(-rho_H.z() / L, -1.0, 1.0));
  const double ct = std::cos(theta), st = std::sin(theta), cp = std::cos(phi);
  const Matrix3d SH = spherical_frame_SH(theta, phi);
  Matrix3d M = SH;  // Xdot = M rho'_H
  M.row(1) /= L * cp;
  M.row(2) /= -L;
  const Vector3d Xd = M * rhop_H;
  const double Ld = Xd.x(), thd = Xd.y(), phd = Xd.z();
  const double a = semimajor_axis(in.mu_m3_s2, in.r_S_N, in.v_S_N);
  const double n = std::sqrt(in.mu_m3_s2 / (a * a * a));
  // CW relative dynamics in (L, theta, phi): Xdd = F(X, Xd) + G u_S (Hogan & Schaub 2013).
  const Vector3d F(
      0.25 * L * (n * n * (-6 * std::cos(2 * theta) * cp * cp + 5 * std::cos(2 * phi) + 1) +
                  4 * thd * cp * cp * (2 * n + thd) + 4 * phd * phd),
      3 * n * n * st * ct + 2 * phd * std::tan(phi) * (n + thd) - 2 * Ld / L * (n + thd),
      0.25 * std::sin(2 * phi) * (n * n * (3 * std::cos(2 * theta) - 5) - 2 * thd * (2 * n + thd)) -
          2 * Ld / L * phd);
  const Vector3d X(L, theta, phi), Xr(g.L_r_m, g.theta_r_rad, g.phi_r_rad);
  const Vector3d v = -g.P * Xd - g.K * (X - Xr) - F;
  const Vector3d u_S(v.x(), L * cp * v.y(), -L * v.z());  // [G]^-1 v
  const Matrix3d SN = SH * H.HN;
  const Vector3d T_S = -in.m_S_kg * (u_S + (1 / in.m_S_kg + 1 / in.m_T_kg) * (SN * in.F_es_S_N));
  TugOutput out;
  out.thrust_N = SN.transpose() * T_S;
  out.thrust_B = dcm_BN_from_mrp(in.sigma_BN) * out.thrust_N;
  out.X = X;
  out.Xdot = Xd;
  return out;
}

//! Checks K, P: symmetric (to 1e-12 of their norm) and positive definite. Throws naming `field`.
inline void check_gain(const std::string& field, const Matrix3d& G) {
  for (int i = 0; i < 9; ++i) detail::require_finite(field + "[" + std::to_string(i) + "]", G.data()[i]);
  const double scale = G.norm();
  if (!((G - G.transpose()).norm() <= 1e-12 * scale))
    throw InvalidInput(field, detail::to_str(G(0, 1)) + " vs " + detail::to_str(G(1, 0)) + " ...",
                       "the gain matrix must be symmetric");
  const double lmin = Eigen::SelfAdjointEigenSolver<Matrix3d>(G, Eigen::EigenvaluesOnly).eigenvalues().minCoeff();
  if (!(lmin > 0)) detail::fail(field, lmin, "the gain matrix must be positive definite (smallest eigenvalue shown)");
}

//! The engine's tug law (header comment; docs/tractor.md §2.2). Checks its inputs: finite
//! states, mu > 0, a bound servicer orbit, craft not coincident, positive masses (the gains
//! are checked once, by validate(TugSettings)).
inline TugOutput tug_thrust(const TugInput& in, const TugGains& g) {
  detail::require_positive("mu_m3_s2", in.mu_m3_s2);
  detail::require_positive("servicer_mass_kg", in.m_S_kg);
  detail::require_positive("target_mass_kg", in.m_T_kg);
  detail::require_finite_vec("r_S_N", in.r_S_N);
  detail::require_finite_vec("v_S_N", in.v_S_N);
  detail::require_finite_vec("r_T_N", in.r_T_N);
  detail::require_finite_vec("v_T_N", in.v_T_N);
  detail::require_finite_vec("F_es_S_N", in.F_es_S_N);
  const double energy = 0.5 * in.v_S_N.squaredNorm() - in.mu_m3_s2 / in.r_S_N.norm();
  if (!(energy < 0)) detail::fail("servicer orbit energy [J/kg]", energy, "the tug law needs a bound orbit");
  const Vector3d rho = in.r_T_N - in.r_S_N;
  if (!(rho.norm() > 0)) detail::fail("separation [m]", rho.norm(), "the craft coincide");
  const HillFrame H = hill_frame(in.r_S_N, in.v_S_N);
  const Vector3d& w = H.omega_HN_N;
  // Keplerian frame acceleration: h constant, so d(omega)/dt = -2 (r.v)/|r|^2 omega.
  const Vector3d wdot = -2 * in.r_S_N.dot(in.v_S_N) / in.r_S_N.squaredNorm() * w;
  const Vector3d rhop_N = in.v_T_N - in.v_S_N - w.cross(rho);  // Hill-frame rate, N components
  const Matrix3d RH = spherical_frame_SH(g.theta_r_rad, g.phi_r_rad);
  const Matrix3d RN = RH * H.HN;  // reference spherical directions, from N
  const Vector3d rho_ref_N = RN.transpose() * Vector3d(g.L_r_m, 0, 0);
  const Vector3d a_des_R = -g.K * (RN * (rho - rho_ref_N)) - g.P * (RN * rhop_N);
  // rho'' (Hill-frame second derivative) = a_des  =>  inertial rho_dd:
  const Vector3d rho_dd = RN.transpose() * a_des_R + 2 * w.cross(rhop_N) + wdot.cross(rho) + w.cross(w.cross(rho));
  // rho_dd = dg + a_diff - F_es (1/m_T + 1/m_S) - T/m_S
  const Vector3d dg = relative_gravity(in.mu_m3_s2, in.r_T_N, rho);
  TugOutput out;
  out.thrust_N = in.m_S_kg * (dg + in.a_diff_N - (1 / in.m_T_kg + 1 / in.m_S_kg) * in.F_es_S_N - rho_dd);
  out.thrust_B = dcm_BN_from_mrp(in.sigma_BN) * out.thrust_N;
  const Vector3d rho_H = H.HN * rho;
  const double L = rho.norm();
  out.X = Vector3d(L, std::atan2(rho_H.x(), -rho_H.y()), std::asin(std::clamp(-rho_H.z() / L, -1.0, 1.0)));
  Matrix3d M = spherical_frame_SH(out.X.y(), out.X.z());
  M.row(1) /= L * std::cos(out.X.z());
  M.row(2) /= -L;
  out.Xdot = M * (H.HN * rhop_N);
  return out;
}

// ---------------------------------------------------------------------------------------
// Perturbations and ephemerides

//! [m] low-precision geocentric Sun position in the mean equator of J2000 at `mjd` (TT),
//! Montenbruck & Gill, Satellite Orbits §3.3.2 (~0.1 deg): enough for tidal and SRP terms.
Vector3d sun_position_N(double mjd);
//! [m] low-precision geocentric Moon position (same source, ~0.2 deg, ~500 km).
Vector3d moon_position_N(double mjd);

//! [m/s^2] J2 acceleration at r_N (the z axis is the Earth's pole).
inline Vector3d j2_acceleration(double mu, const Vector3d& r_N) {
  const double r2 = r_N.squaredNorm(), r = std::sqrt(r2);
  const double k = -1.5 * kJ2Earth * mu * kEarthRadius_m * kEarthRadius_m / (r2 * r2 * r);
  const double z2 = 5 * r_N.z() * r_N.z() / r2;
  return k * Vector3d(r_N.x() * (1 - z2), r_N.y() * (1 - z2), r_N.z() * (3 - z2));
}
//! [J/kg] the J2 term of the potential energy (with -mu/r: the energy whose gradient is -g).
inline double j2_potential(double mu, const Vector3d& r_N) {
  const double r2 = r_N.squaredNorm(), r = std::sqrt(r2);
  return 0.5 * mu * kJ2Earth * kEarthRadius_m * kEarthRadius_m / (r2 * r) * (3 * r_N.z() * r_N.z() / r2 - 1);
}
//! [m/s^2] third-body acceleration (direct + indirect) of a body of GM mu_b at s_N.
inline Vector3d third_body_acceleration(double mu_b, const Vector3d& s_N, const Vector3d& r_N) {
  const Vector3d d = s_N - r_N;
  return mu_b * (d / std::pow(d.squaredNorm(), 1.5) - s_N / std::pow(s_N.squaredNorm(), 1.5));
}
//! 1 in sunlight, 0 in the Earth's cylindrical shadow (orbit.hpp's one shadow model).
inline double sunlight(const Vector3d& r_N, const Vector3d& sun_N) {
  return in_earth_shadow(r_N, sun_N.normalized()) ? 0.0 : 1.0;
}

// ---------------------------------------------------------------------------------------
// The tug run

enum class TugLaw { Engine, Reference };  //!< tug_thrust (default) or et_spherical_reference
//! The target's electrostatic and mass model: one sphere (no torque, attitude frozen) or the
//! box-and-panel (Table 3 three-sphere MSM about its CM, its inertia; attitude integrated).
enum class TugTarget { Sphere, BoxAndPanel };
//! The potentials while tugging: fixed, or the target's magnitude modulated (sign kept) to
//! drain its spin while it is tugged (docs/tractor.md §2.3). The detumble before the tug is
//! the detumble engine's (a removal's first phase, include/touchless/mission.hpp), with its
//! potential laws (potential_law.hpp): this engine has no copy of eq (11).
enum class TugPotential { Fixed, Detumble };
//! Where the potentials come from: as set (ideal), or the charging model's equilibrium with
//! the beam and emitter tracking the set values, in sunlight or in eclipse (docs/tractor.md §2.4).
enum class TugCharging { Ideal, Charging };
//! What a phase of this engine is for (docs/tractor.md §3.2); a removal's detumble phase runs
//! on the detumble engine (mission.hpp).
enum class PhaseKind { Transfer, Tug };
//! The name of a kind in phase summaries and files.
inline const char* phase_kind_name(PhaseKind k) { return k == PhaseKind::Transfer ? "transfer" : "tug"; }

//! Every parameter of a tug run (docs/tractor.md §3), with Basilisk's reorbit scenario's values
//! as defaults except mu and k_c (the engine's; reference_scenario() sets Basilisk's).
struct TugSettings {
  std::string name = "tug";
  // craft
  double servicer_mass_kg = 500.0;   //!< [kg] initial servicer mass (falls as propellant is used)
  double target_mass_kg = 2000.0;    //!< [kg]
  double servicer_radius_m = 5.0;    //!< [m] servicer sphere
  double target_radius_m = 4.0;      //!< [m] target sphere
  double phi_S_V = 25e3;             //!< [V] servicer potential (fixed)
  double phi_T_V = -25e3;            //!< [V] target potential (fixed; opposite sign to phi_S)
  double k_c = 8.99e9;               //!< [N m^2/C^2] Coulomb constant
  // orbit: the servicer's initial elements; the target starts at rho0_H_m from it, same velocity
  double mu_m3_s2 = 3.986004418e14;  //!< [m^3/s^2]
  double a0_m = 42164e3;             //!< [m] servicer's initial semimajor axis
  double e0 = 0.0;
  double i0_deg = 0.0, raan0_deg = 0.0, argp0_deg = 0.0, f0_deg = 0.0;
  Vector3d rho0_H_m = Vector3d(0, -50, 0);  //!< [m] initial target position from the servicer, Hill frame
  double epoch_mjd = 61000.0;        //!< [d] start epoch (TT), for the Sun and Moon
  // perturbations (each acts on both craft)
  bool j2 = false, sun = false, moon = false, srp = false;
  double servicer_srp_area_m2 = 20.0, target_srp_area_m2 = 30.0;  //!< [m^2] cross-sections
  double srp_cr = 1.3;              //!< radiation-pressure coefficient
  // the tug law
  TugLaw law = TugLaw::Engine;
  Eigen::Vector3d K_diag = Eigen::Vector3d::Constant(4e-7);                 //!< [1/s^2] diagonal of K
  Eigen::Vector3d P_diag = Eigen::Vector3d::Constant(1.85 * 6.324555320336759e-4);  //!< [1/s] diagonal of P
  double L_r_m = 30.0;              //!< [m] tug distance
  double theta_r_deg = 0.0, phi_r_deg = 0.0;
  double force_limit_N = std::numeric_limits<double>::infinity();  //!< [N] thrust magnitude limit
  double isp_s = std::numeric_limits<double>::infinity();  //!< [s] specific impulse; inf: no mass loss
  double keep_out_m = 0.0;          //!< [m] minimum tug distance; 0: radii sum + 1.28 m
  // the target's attitude and detumble-while-tugging (docs/tractor.md §2.3)
  TugTarget target_model = TugTarget::Sphere;
  // The tumble, in the detumble Scenario's names and units (a removal hands them to it as they are).
  Vector3d omega0_BN_B_rad_s = Vector3d::Zero();                 //!< [rad/s] initial target rate omega_BN in B
  Eigen::Vector4d quat0_BN = Eigen::Vector4d(1, 0, 0, 0);        //!< initial target attitude q_BN, scalar first
  TugPotential potential_law = TugPotential::Fixed;
  double detumble_depth = 0.5;       //!< |phi_T| in [(1 - depth) |phi_T_V|, |phi_T_V|]
  double detumble_layer = 0.05;      //!< width of the law's smooth switch (tanh boundary layer)
  double detumble_ratio_target = 0;  //!< stop when T_rot/T_rot0 falls to this (0: none)
  // potentials from the charging model (docs/tractor.md §2.4)
  TugCharging potentials = TugCharging::Ideal;
  std::string plasma = "quiet";        //!< GEO plasma preset (quiet, disturbed, severe)
  double beam_energy_eV = 6e4;         //!< [eV] electron beam energy (must exceed phi_S - phi_T)
  double beam_current_max_A = 1e-3;    //!< [A] beam current limit
  double emitter_current_max_A = 1e-3; //!< [A] servicer emitter current limit
  // the run
  double hours = 5 * 0.99726968 * 24;  //!< [h] horizon (5 sidereal days)
  double delta_a_target_m = 0.0;    //!< [m] stop when the target's a rose by this much (0: none)
  double output_dt_s = 600.0;     //!< [s] sample spacing of the recorded series
  double rtol = 1e-11;
  double max_step_s = 0.0;          //!< [s] integrator step cap (0: none)
  double max_wall_s = 0.0;          //!< [s] wall-time budget; past it the run fails, keeping its samples (0: none)
};

template <class V>
void visit_members(FieldTag<TugSettings>, V&& v) {
  using S = TugSettings;
  v("name", &S::name, "run name");
  v("servicer_mass_kg", &S::servicer_mass_kg, "[kg] initial servicer (tug) mass");
  v("target_mass_kg", &S::target_mass_kg, "[kg] target (debris) mass");
  v("servicer_radius_m", &S::servicer_radius_m, "[m] servicer sphere radius");
  v("target_radius_m", &S::target_radius_m, "[m] target sphere radius");
  v("phi_S_V", &S::phi_S_V, "[V] servicer potential (fixed)");
  v("phi_T_V", &S::phi_T_V, "[V] target potential (fixed, opposite sign to phi_S_V)");
  v("k_c", &S::k_c, "[N m^2/C^2] Coulomb constant");
  v("mu_m3_s2", &S::mu_m3_s2, "[m^3/s^2] Earth's gravitational parameter");
  v("a0_m", &S::a0_m, "[m] servicer's initial semimajor axis");
  v("e0", &S::e0, "servicer's initial eccentricity");
  v("i0_deg", &S::i0_deg, "[deg] initial inclination");
  v("raan0_deg", &S::raan0_deg, "[deg] initial right ascension of the ascending node");
  v("argp0_deg", &S::argp0_deg, "[deg] initial argument of periapsis");
  v("f0_deg", &S::f0_deg, "[deg] initial true anomaly");
  v("rho0_H_m", &S::rho0_H_m, "[m] initial target position from the servicer, servicer Hill frame");
  v("epoch_mjd", &S::epoch_mjd, "[d] start epoch (MJD, TT) for the Sun and Moon");
  v("j2", &S::j2, "Earth J2 on both craft");
  v("sun", &S::sun, "the Sun's gravity (third body) on both craft");
  v("moon", &S::moon, "the Moon's gravity (third body) on both craft");
  v("srp", &S::srp, "solar radiation pressure (cylindrical shadow) on both craft");
  v("servicer_srp_area_m2", &S::servicer_srp_area_m2, "[m^2] servicer cross-section for SRP");
  v("target_srp_area_m2", &S::target_srp_area_m2, "[m^2] target cross-section for SRP");
  v("srp_cr", &S::srp_cr, "radiation-pressure coefficient C_r (1..2)");
  v("law", &S::law, "tug law: 'engine' (tug_thrust) or 'reference' (etSphericalControl form)");
  v("K_diag", &S::K_diag, "[1/s^2] diagonal of the position gain K");
  v("P_diag", &S::P_diag, "[1/s] diagonal of the rate gain P");
  v("L_r_m", &S::L_r_m, "[m] tug distance (reference separation)");
  v("theta_r_deg", &S::theta_r_deg, "[deg] reference in-plane angle");
  v("phi_r_deg", &S::phi_r_deg, "[deg] reference out-of-plane angle");
  v("force_limit_N", &S::force_limit_N, "[N] thrust magnitude limit (inf: none)");
  v("isp_s", &S::isp_s, "[s] thruster specific impulse (inf: the servicer's mass is held)");
  v("keep_out_m", &S::keep_out_m, "[m] smallest tug distance allowed (0: radii sum + 1.28 m)");
  v("target_model", &S::target_model, "target: 'sphere' (target_radius_m) or 'box-and-panel' (Table 3 MSM, its inertia)");
  v("omega0_BN_B_rad_s", &S::omega0_BN_B_rad_s, "[rad/s] initial target rate omega_BN in body axes (box-and-panel)");
  v("quat0_BN", &S::quat0_BN, "initial target attitude quaternion q_BN, scalar first (box-and-panel; normalised)");
  v("potential_law", &S::potential_law, "'fixed' potentials or 'detumble' (target magnitude modulated, sign kept)");
  v("detumble_depth", &S::detumble_depth, "detumble law: |phi_T| spans [(1 - depth), 1] x |phi_T_V|, depth in [0, 1]");
  v("detumble_layer", &S::detumble_layer, "detumble law: relative width of its smooth switch, (0, 1]");
  v("detumble_ratio_target", &S::detumble_ratio_target, "stop when T_rot/T_rot0 falls to this (0: none)");
  v("potentials", &S::potentials, "'ideal' (as set) or 'charging' (the charging model's equilibrium, sunlight/eclipse)");
  v("plasma", &S::plasma, "charging: GEO plasma preset (quiet, disturbed, severe)");
  v("beam_energy_eV", &S::beam_energy_eV, "charging: [eV] electron beam energy");
  v("beam_current_max_A", &S::beam_current_max_A, "charging: [A] beam current limit");
  v("emitter_current_max_A", &S::emitter_current_max_A, "charging: [A] servicer emitter current limit");
  v("hours", &S::hours, "[h] horizon");
  v("delta_a_target_m", &S::delta_a_target_m, "[m] stop when the target's semimajor axis rose this much (0: none)");
  v("output_dt_s", &S::output_dt_s, "[s] spacing of the recorded samples");
  v("rtol", &S::rtol, "integrator relative tolerance");
  v("max_step_s", &S::max_step_s, "[s] integrator step cap (0: none)");
  v("max_wall_s", &S::max_wall_s, "[s] wall-time budget: past it the run fails, keeping its samples (0: none)");
}

//! One phase of a mission (docs/tractor.md §3.2): the relative-position guidance (the tug law's
//! set-point), the potential law and the exit conditions; the craft, orbit, gains and
//! perturbations are the mission's TugSettings.
struct TugPhase {
  std::string name = "phase";
  PhaseKind kind = PhaseKind::Tug;
  double L_r_m = 30.0, theta_r_deg = 0.0, phi_r_deg = 0.0;  //!< set-point in the servicer's Hill frame
  double phi_S_V = 25e3, phi_T_V = -25e3;                   //!< [V] potentials (their bounds for the laws)
  TugPotential potential_law = TugPotential::Fixed;
  double detumble_depth = 0.5;                              //!< the 'detumble' law's depth
  double max_hours = 24.0;                                  //!< [h] the phase ends after this at the latest
  double delta_a_m = 0.0;                                   //!< [m] ends when a rose this much in the phase (0: none)
  double T_ratio = 0.0;                                     //!< ends when T_rot/T_rot0 (mission start) falls to this (0: none)
  bool requires_detumbled = false;  //!< a tug phase that may start only once the removal's detumble phase reached its T_ratio
  //! [deg] > 0: the set-point walks from the phase's start direction to its own along the great
  //! circle, first out (or in) to L_r_m, then in steps of at most this angle, each held for an
  //! equal share of max_hours, so that the path stays near L_r_m around the target; 0: the
  //! set-point at once (the PD's straight path, which may cross the target).
  double arc_step_deg = 0.0;
};

template <class V>
void visit_members(FieldTag<TugPhase>, V&& v) {
  using S = TugPhase;
  v("name", &S::name, "phase name");
  v("kind", &S::kind, "'transfer' or 'tug' (a removal's 'detumble' phase is the detumble engine's)");
  v("L_r_m", &S::L_r_m, "[m] set-point distance");
  v("theta_r_deg", &S::theta_r_deg, "[deg] set-point in-plane angle");
  v("phi_r_deg", &S::phi_r_deg, "[deg] set-point out-of-plane angle");
  v("phi_S_V", &S::phi_S_V, "[V] servicer potential");
  v("phi_T_V", &S::phi_T_V, "[V] target potential (the detumble law's largest magnitude)");
  v("potential_law", &S::potential_law, "'fixed' or 'detumble' (target magnitude modulated, sign kept)");
  v("detumble_depth", &S::detumble_depth, "the detumble law's depth in [0, 1]");
  v("max_hours", &S::max_hours, "[h] the longest the phase lasts");
  v("delta_a_m", &S::delta_a_m, "[m] exit when the target's a rose this much during the phase (0: none)");
  v("T_ratio", &S::T_ratio, "exit when T_rot/T_rot0 falls to this (0: none)");
  v("requires_detumbled", &S::requires_detumbled, "tug phase: start only after the removal's detumble phase reached its T_ratio");
  v("arc_step_deg", &S::arc_step_deg,
    "[deg] > 0: the set-point walks around the target along the great circle in steps of at most this (0: at once)");
}

//! What one phase did.
struct PhaseSummary {
  std::string name, kind, exit;  //!< exit: time | delta-a | detumbled | contact | failed | not-started
  double t_start_s = 0, t_end_s = 0, delta_a_m = 0, dv_S_m_s = 0, propellant_kg = 0, T_ratio_end = 0;
  double separation_min_m = 0, separation_max_m = 0;
  long switches = 0;      //!< servicer sign changes (a detumble phase; 0 in this engine's phases)
  double beam_energy_J = 0;  //!< [J] electron-beam energy (a detumble phase with charging on)
};

template <class V>
void visit_members(FieldTag<PhaseSummary>, V&& v) {
  using S = PhaseSummary;
  v("name", &S::name, "phase name");
  v("kind", &S::kind, "'detumble', 'transfer' or 'tug'");
  v("exit", &S::exit, "time | delta-a | detumbled | contact | failed | not-started");
  v("t_start_s", &S::t_start_s, "[s] start");
  v("t_end_s", &S::t_end_s, "[s] end");
  v("delta_a_m", &S::delta_a_m, "[m] rise of the target's osculating semimajor axis in the phase");
  v("dv_S_m_s", &S::dv_S_m_s, "[m/s] servicer thrust Delta-V in the phase");
  v("propellant_kg", &S::propellant_kg, "[kg] propellant used in the phase");
  v("T_ratio_end", &S::T_ratio_end, "T_rot/T_rot0 (mission start) at the phase's end");
  v("separation_min_m", &S::separation_min_m, "[m] smallest separation on the phase's samples");
  v("separation_max_m", &S::separation_max_m, "[m] largest separation on the phase's samples");
  v("switches", &S::switches, "servicer sign changes (beam transitions) in the phase");
  v("beam_energy_J", &S::beam_energy_J, "[J] electron-beam energy in the phase (charging on)");
}

//! The reference simulator's reorbit scenario (scenarioDebrisReorbitET of bsk 2.12.1):
//! Basilisk's GM and k_c, the tug law in its reference form.
TugSettings reference_scenario();

//! The potentials the charging model settles at for s's set-points, in sunlight and in eclipse,
//! with the beam power (docs/tractor.md §2.4). Throws InvalidInput naming "potentials" if the
//! charging model has no equilibrium.
struct TugChargingState {
  double phi_S_V[2] = {0, 0}, phi_T_V[2] = {0, 0}, beam_power_W[2] = {0, 0};  //!< [eclipse, sunlit]
};
TugChargingState charging_potentials(const TugSettings& s);

//! Throws InvalidInput naming the field for anything a run cannot start from.
void validate(const TugSettings& s);

//! [m] the target's bounding radius about its CM: target_radius_m for a sphere; for the
//! box-and-panel max_i (|rho_i| + R_i) of its Table 3 spheres (any attitude is possible).
double target_bound_m(const TugSettings& s);

//! [m] the smallest tug distance s allows: keep_out_m, or contact + 1.28 m as for the detumble.
inline double keep_out_distance_m(const TugSettings& s) {
  return s.keep_out_m > 0 ? s.keep_out_m : s.servicer_radius_m + target_bound_m(s) + kKeepOutMargin_m;
}

//! The columns of TugResult::samples, in order (the one list: the bindings name arrays from it).
inline const std::vector<std::string>& tug_columns() {
  static const std::vector<std::string> c = {
      "t_s",          // [s]
      "a_T_m",        // [m] target osculating semimajor axis
      "e_T",          // target eccentricity
      "i_T_deg",      // [deg] target inclination
      "a_S_m",        // [m] servicer osculating semimajor axis
      "separation_m", // [m] |rho|
      "L_m", "theta_deg", "phi_deg",  // spherical coordinates of rho in the servicer's Hill frame
      "thrust_N",     // [N] |thrust|
      "thrust_t_N",   // [N] thrust along the servicer's velocity
      "F_es_N",       // [N] |electrostatic force|
      "F_es_t_N",     // [N] electrostatic force on the target along its velocity
      "m_S_kg",       // [kg] servicer mass
      "dv_S_m_s",     // [m/s] servicer thrust Delta-V so far
      "dv_T_m_s",     // [m/s] Delta-V the electrostatic force gave the target so far
      "energy_T_J_kg",  // [J/kg] target orbit energy v^2/2 - mu/r (+ J2 term if on)
      "work_T_J_kg",    // [J/kg] work of every other force on the target, per unit mass, so far
      "q_S_C", "q_T_C",  // [C] charges (the target's: sum over its spheres)
      "phi_T_V",      // [V] target potential applied
      "T_rot_J",      // [J] target rotational kinetic energy
      "omega_deg_s",  // [deg/s] |omega_BN|
      "phi_S_V",      // [V] servicer potential applied
      "phase",        // index of the mission phase
      "sunlit",       // 1 in sunlight, 0 in the Earth's shadow (the target's position)
      "beam_power_W", // [W] electron-gun power (charging potentials; 0 when ideal)
      // The target's attitude relative to its own osculating Hill frame H_T (x radial, z orbit
      // normal), scalar first, its rate, and the servicer from the target CM in H_T: what the
      // viewer draws (touchless.viewer, a removal's tug phases beside its detumble).
      "q_BH_0", "q_BH_1", "q_BH_2", "q_BH_3",
      "omega_x_deg_s", "omega_y_deg_s", "omega_z_deg_s",  // [deg/s] omega_BN in B
      "r_H_x_m", "r_H_y_m", "r_H_z_m",  // [m] servicer - target CM, target's Hill frame
  };
  return c;
}

//! The index of a column of TugResult::samples; throws InvalidInput for an unknown name.
inline Eigen::Index tug_column(const std::string& name) {
  const auto& c = tug_columns();
  for (size_t i = 0; i < c.size(); ++i)
    if (c[i] == name) return Eigen::Index(i);
  throw InvalidInput("column", name, "not a tug result column");
}

struct TugResult {
  std::string status = "completed";  //!< completed | target-reached | detumbled | contact | failed
  std::string message;
  Eigen::MatrixXd samples;           //!< one row per sample, columns tug_columns()
  double t_end_s = 0;                //!< [s] where the run ended
  double delta_a_m = 0;              //!< [m] target's osculating a rise at the end
  double dv_S_m_s = 0, dv_T_m_s = 0, propellant_kg = 0;
  double min_separation_m = 0, max_separation_m = 0;
  double T_rot_ratio = 0;  //!< final / initial target rotational energy (0 for a sphere target)
  long steps = 0, rhs_evals = 0;
  double wall_s = 0;
  std::vector<PhaseSummary> phases;  //!< one per phase (a plain run has one)
};

//! Runs the tug (docs/tractor.md §3). Bad settings throw InvalidInput; a run that fails
//! keeps its samples and returns status "failed" with the message.
TugResult run_tug(const TugSettings& s);

//! Runs the phases in order in one integration (docs/tractor.md §3.2): each phase's set-point,
//! potentials and law replace the settings' own; `base` gives the craft, orbit, gains,
//! perturbations and the initial state (its days, delta_a_target_m, detumble_ratio_target
//! are not used). Throws InvalidInput naming "phases[i].field" for a phase that cannot run,
//! and for a sequence that cannot start.
TugResult run_mission(const TugSettings& base, const std::vector<TugPhase>& phases);

//! Throws InvalidInput naming "phases[offset + i].field" for a phase list that cannot run;
//! after_detumble: a removal's detumble phase comes first (a tug may require it).
void validate_mission(const TugSettings& base, const std::vector<TugPhase>& phases, size_t offset,
                      bool after_detumble);

//! Where an earlier phase (a removal's detumble, mission.hpp) left the pair: the state this
//! engine continues from, in its own variables.
struct Handover {
  double t_s = 0;                                   //!< [s] mission time
  Vector3d r_T_N = Vector3d::Zero(), v_T_N = Vector3d::Zero();  //!< [m, m/s] target orbit
  Vector3d rho_N = Vector3d::Zero(), rhod_N = Vector3d::Zero(); //!< [m, m/s] r_T - r_S and its inertial rate
  Eigen::Vector4d quat_BN = Eigen::Vector4d(1, 0, 0, 0);        //!< target attitude, scalar first
  Vector3d omega_BN_B = Vector3d::Zero();           //!< [rad/s] target rate
  double m_S_kg = 0, dv_S_m_s = 0;                  //!< [kg] servicer mass, [m/s] its Delta-V so far
  double T0_J = 0;           //!< [J] the target's rotational energy at the mission's start
  bool detumbled = false;    //!< the earlier phase reached its T_ratio (requires_detumbled)
  double phase_index = 0;    //!< the "phase" column of this engine's first phase
};

//! run_mission continuing from `h` (phase_offset phases ran before: the "phase" column and
//! the phases[i] of error messages count from it); base's initial orbit and state are unused.
TugResult run_mission_from(const TugSettings& base, const std::vector<TugPhase>& phases, const Handover& h,
                           size_t phase_offset);

//! Electrostatic force on the servicer [N] and the charges [C] of the two spheres at
//! separation rho = r_T - r_S (2 x 2 MSM: exact for two spheres, mutual capacitance included).
inline Vector3d two_sphere_force(double k_c, double R_S, double R_T, double phi_S, double phi_T,
                                 const Vector3d& rho_N, double& q_S, double& q_T) {
  const double d = rho_N.norm();
  // [1/R_S 1/d; 1/d 1/R_T] q k_c = phi
  const double a = 1 / R_S, b = 1 / d, c = 1 / R_T, det = k_c * (a * c - b * b);
  q_S = (c * phi_S - b * phi_T) / det;
  q_T = (a * phi_T - b * phi_S) / det;
  return -k_c * q_S * q_T * rho_N / (d * d * d);
}

}  // namespace touchless::tractor
