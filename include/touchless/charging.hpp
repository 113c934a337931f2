// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Charging dynamics of the servicer (S) and the target (T), docs/charging.md.
//
// Currents (positive when they raise the body's potential): plasma electrons and ions, photo-
// electrons, the electron beam S -> T and a servicer emitter into the ambient plasma. The body
// charges Q = (Q_S, Q_T) are the states, dQ/dt = I(phi), and the potentials follow from the
// two-body capacitance matrix C (Q = C phi): diagonal (self-capacitance only, the reference
// simulator's model) or the MSM one at the current geometry (mutual term included).
//
// The system is stiff (time constants of 1-40 us in sunlight or at the beam cut-off against
// 0.01-0.1 s plasma charging), so it is integrated by an L-stable implicit method with error
// control (propagate); explicit steps at ordinary task rates are unstable (docs/charging.md §4).
// Everything here works on fixed-size Eigen types and allocates nothing after validation.
#include <Eigen/Core>
#include <chrono>
#include <string>

#include "touchless/errors.hpp"
#include "touchless/fields.hpp"
#include "touchless/msm.hpp"

namespace touchless::charging {

inline constexpr double kElementaryCharge_C = 1.602176634e-19;  //!< [C] (exact, SI 2019)
inline constexpr double kElectronMass_kg = 9.1093837015e-31;    //!< [kg] CODATA 2018
inline constexpr double kProtonMass_kg = 1.6726219e-27;         //!< [kg] the reference simulator's value
inline constexpr double kEpsilon0_F_m = 8.8541878128e-12;       //!< [F/m] vacuum permittivity, CODATA 2018

//! [F] Self-capacitance 4 pi eps0 R of an isolated sphere of radius R [m]: the one convention of
//! the charging model's self-capacitances (the detumble's and the tug's).
inline double sphere_capacitance_F(double radius_m) { return 4 * 3.141592653589793 * kEpsilon0_F_m * radius_m; }
//! [V] energy scale of the beam's soft cut-off 1 - exp(-(E_b - Delta)/scale) (the reference's 20 V).
inline constexpr double kBeamCutoffScale_V = 20.0;

//! Ambient plasma and sunlight, shared by both craft. Temperatures in eV act as kT/e in volts.
struct Plasma {
  double n_e_m3 = 1e6;                //!< [m^-3] electron density
  double T_e_eV = 1e3;                //!< [eV] electron temperature
  double n_i_m3 = 1e6;                //!< [m^-3] ion (proton) density
  double T_i_eV = 5e2;                //!< [eV] ion temperature
  double ion_bulk_speed_m_s = 0.0;    //!< [m/s] ion bulk speed (a speed, as in the reference)
  double photo_current_A_m2 = 2e-5;   //!< [A/m^2] photoelectron current density at the sunlit area
  double T_photo_eV = 2.0;            //!< [eV] photoelectron temperature
};

//! One craft as the current laws see it (areas may change with attitude and light).
struct Craft {
  double capacitance_F = 2.2253e-10;  //!< [F] self-capacitance (used by the self-capacitance model)
  double area_m2 = 50.27;             //!< [m^2] total collecting area
  double sunlit_area_m2 = 12.57;      //!< [m^2] projected sunlit area (0 in eclipse)
  double speed_m_s = 3074.66;         //!< [m/s] inertial speed |v|
};

//! Electron beam from the servicer to the target.
struct Beam {
  double energy_eV = 0.0;   //!< [eV] beam energy E_b
  double current_A = 0.0;   //!< [A] emitted beam current I_b
  double alpha = 1.0;       //!< fraction of the beam landing on the target, in [0, 1]
};

//! Servicer emitter into the ambient plasma (ion or electron gun): signed current, positive when
//! it raises phi_S (electrons emitted), negative when it lowers it (ions emitted). The emitted
//! particles escape only with energy above the servicer's potential barrier (soft cut-off as the beam).
struct Emitter {
  double current_A = 0.0;   //!< [A] commanded emitter current (signed)
  double energy_eV = 3e4;   //!< [eV] energy of the emitted particles
};

//! Which ion law: the reference simulator's (thermal OML, or a ram current on the *sunlit* area
//! when the drift exceeds the thermal speed, a jump in the inputs), or the drifting-Maxwellian
//! collection by a sphere of the same area (continuous in the drift, no sunlit area; docs §2).
enum class IonLaw { Reference, Drifting };

//! Options of the current laws.
struct Laws {
  IonLaw ion = IonLaw::Reference;
  double beam_cutoff_scale_V = kBeamCutoffScale_V;  //!< [V]
};

//! The currents on one craft [A]; positive raises its potential.
struct Currents {
  double plasma_electron_A = 0, plasma_ion_A = 0, photoelectric_A = 0, electron_beam_A = 0, emitter_A = 0;
  double total_A() const { return plasma_electron_A + plasma_ion_A + photoelectric_A + electron_beam_A + emitter_A; }
};

//! A local loop that commands beam and emitter currents (within limits) so that the potentials
//! follow (phi_S_cmd_V, phi_T_cmd_V) with time constant tau_s; off: the Beam/Emitter are used as given.
struct Tracking {
  bool on = false;
  double phi_S_cmd_V = 0.0;            //!< [V] commanded servicer potential
  double phi_T_cmd_V = -20e3;          //!< [V] target set-point
  double beam_energy_eV = 4.5e4;       //!< [eV] beam energy used by the loop
  double beam_current_max_A = 1e-3;    //!< [A] beam current limit I_max
  double emitter_current_max_A = 1e-3; //!< [A] emitter current limit (either sign)
  double tau_s = 1e-3;                 //!< [s] closed-loop time constant
};

//! One charging system: environment, the two craft, the actuators, the law options and the
//! capacitance matrix C [F] (Q = C phi; diagonal = self-capacitance model).
struct System {
  Plasma plasma;
  Craft servicer, target;
  Beam beam;
  Emitter emitter;
  Laws laws;
  Tracking tracking;
  Eigen::Matrix2d C_F = Eigen::Matrix2d::Zero();  //!< zero: diag(servicer.C, target.C)
};

//! The fields of the parameter structs (fields.hpp).
template <class V>
void visit_members(FieldTag<Plasma>, V&& v) {
  using S = Plasma;
  v("n_e_m3", &S::n_e_m3, "[m^-3] electron density");
  v("T_e_eV", &S::T_e_eV, "[eV] electron temperature");
  v("n_i_m3", &S::n_i_m3, "[m^-3] ion (proton) density");
  v("T_i_eV", &S::T_i_eV, "[eV] ion temperature");
  v("ion_bulk_speed_m_s", &S::ion_bulk_speed_m_s, "[m/s] ion bulk speed");
  v("photo_current_A_m2", &S::photo_current_A_m2, "[A/m^2] photoelectron current density");
  v("T_photo_eV", &S::T_photo_eV, "[eV] photoelectron temperature");
}
template <class V>
void visit_members(FieldTag<Craft>, V&& v) {
  using S = Craft;
  v("capacitance_F", &S::capacitance_F, "[F] self-capacitance");
  v("area_m2", &S::area_m2, "[m^2] total collecting area");
  v("sunlit_area_m2", &S::sunlit_area_m2, "[m^2] projected sunlit area (0 in eclipse)");
  v("speed_m_s", &S::speed_m_s, "[m/s] inertial speed");
}
template <class V>
void visit_members(FieldTag<Beam>, V&& v) {
  using S = Beam;
  v("energy_eV", &S::energy_eV, "[eV] beam energy");
  v("current_A", &S::current_A, "[A] beam current");
  v("alpha", &S::alpha, "fraction of the beam landing on the target, [0, 1]");
}
template <class V>
void visit_members(FieldTag<Emitter>, V&& v) {
  using S = Emitter;
  v("current_A", &S::current_A, "[A] signed emitter current (> 0 raises phi_S)");
  v("energy_eV", &S::energy_eV, "[eV] energy of the emitted particles");
}
template <class V>
void visit_members(FieldTag<Tracking>, V&& v) {
  using S = Tracking;
  v("on", &S::on, "potential tracking loop on (commands beam and emitter currents)");
  v("phi_S_cmd_V", &S::phi_S_cmd_V, "[V] commanded servicer potential");
  v("phi_T_cmd_V", &S::phi_T_cmd_V, "[V] target potential set-point");
  v("beam_energy_eV", &S::beam_energy_eV, "[eV] beam energy used by the loop");
  v("beam_current_max_A", &S::beam_current_max_A, "[A] beam current limit");
  v("emitter_current_max_A", &S::emitter_current_max_A, "[A] emitter current limit (either sign)");
  v("tau_s", &S::tau_s, "[s] closed-loop time constant");
}

//! GEO plasma preset 'quiet', 'disturbed' or 'severe' (docs/charging.md §6, as
//! touchless.charging.PRESETS); InvalidInput naming `field` for another name.
Plasma plasma_preset(const std::string& name, const std::string& field = "plasma");

//! Throw InvalidInput naming `name.field` and the value (the reference silently takes |x|).
void validate(const Plasma& p, const std::string& name = "plasma");
void validate(const Craft& c, const std::string& name);
void validate(const Beam& b, const std::string& name = "beam");
void validate(const Emitter& e, const std::string& name = "emitter");
void validate(const Tracking& k, const std::string& name = "tracking");
void validate(const System& sys);

// --- Current laws (docs/charging.md §2), each a pure function of the potential ---
double plasma_electron_current_A(const Plasma& p, double area_m2, double phi_V);
double plasma_ion_current_A(const Plasma& p, const Craft& c, double phi_V, IonLaw law = IonLaw::Reference);
double photoelectric_current_A(const Plasma& p, double sunlit_area_m2, double phi_V);
//! Beam gate g = 1 - exp(-(E_b - Delta)/scale) for E_b > Delta = phi_S - phi_T, else 0 (blocked).
double beam_gate(double energy_eV, double phi_S_V, double phi_T_V, double scale_V = kBeamCutoffScale_V);
//! Escape fraction of emitter particles: barrier phi_S for electrons (current > 0), -phi_S for ions.
double emitter_gate(const Emitter& e, double phi_S_V, double scale_V = kBeamCutoffScale_V);

//! Both craft's currents at the potentials (the tracking loop, if on, sets beam and emitter).
struct CurrentSet {
  Currents servicer, target;
  double I_beam_cmd_A = 0;     //!< [A] emitted beam current (before the gate)
  double I_emitter_cmd_A = 0;  //!< [A] commanded emitter current (before the gate)
  double beam_energy_eV = 0;   //!< [eV] beam energy in use
  Eigen::Vector2d total_A() const { return {servicer.total_A(), target.total_A()}; }
  //! [W] beam power I_b E_b plus emitter power |I_em| E_em (the guns' output power).
  double beam_power_W = 0, emitter_power_W = 0;
};
CurrentSet currents(const System& sys, double phi_S_V, double phi_T_V);

//! The capacitance matrix in use (C_F, or diag of the self-capacitances when C_F is zero).
Eigen::Matrix2d capacitance_matrix(const System& sys);

//! Two-body capacitance matrix [F] of an MSM interaction at r_ST_B: column j holds the body
//! charges (sums of the sphere charges) at unit potential on body j and zero on the other.
template <int NT, int NS>
Eigen::Matrix2d msm_capacitance_F(const MsmInteraction<NT, NS>& msm, const Eigen::Vector3d& r_ST_B) {
  typename MsmInteraction<NT, NS>::Result r;
  msm.resize(r);
  Eigen::Matrix2d C;
  msm.evaluate(r_ST_B, 1.0, 0.0, r);
  C(0, 0) = r.q_S.sum(), C(1, 0) = r.q_T.sum();
  msm.evaluate(r_ST_B, 0.0, 1.0, r);
  C(0, 1) = r.q_S.sum(), C(1, 1) = r.q_T.sum();
  return C;
}

//! Settings of the implicit integrator (2-stage L-stable SDIRK, order 2; step doubling for the error).
struct StepSettings {
  double rtol = 1e-10;
  double atol_V = 1e-9;   //!< [V] absolute tolerance, applied to the potentials
  double h0_s = 0.0;      //!< [s] first step (0: from the stiffest time constant)
  double max_step_s = 0;  //!< [s] (0: none)
  long max_steps = 10000000;
  //! Wall-clock deadline (checked every 256 steps; NumericalError past it): a run's
  //! Scenario::max_wall_s also bounds its propagations (found by fuzz_simulate: a stiff
  //! loop took millions of steps in the propagation at t = 0, outside the run's budget).
  std::chrono::steady_clock::time_point deadline = std::chrono::steady_clock::time_point::max();
};

//! Statistics and integrals of one propagation.
struct PropagationStats {
  long steps = 0, rejected = 0, newton_iters = 0;
  double beam_energy_J = 0, emitter_energy_J = 0;  //!< [J] integrals of the gun powers
  double beam_power_peak_W = 0, emitter_power_peak_W = 0;
};

//! Propagates the charges Q = C phi0 from t = 0 over the increasing output times t_s (>= 0) at a
//! fixed capacitance matrix; returns the potentials (rows: times; cols: phi_S, phi_T).
//! Throws NumericalError if the step budget runs out.
Eigen::Matrix<double, Eigen::Dynamic, 2> propagate(const System& sys, double phi0_S_V, double phi0_T_V,
                                                   const Eigen::VectorXd& t_s, const StepSettings& st = {},
                                                   PropagationStats* stats = nullptr);

//! Fixed-size propagator, for the event loop: advances (phi_S, phi_T) from t0 to t1 in place.
class Propagator {
 public:
  Propagator() = default;
  explicit Propagator(const StepSettings& st) : st_(st) {}
  //! Advances phi over [0, dt_s]; the capacitance matrix of sys is held fixed. Adds to stats.
  //! No heap allocation.
  void advance(const System& sys, Eigen::Vector2d& phi_V, double dt_s, PropagationStats& stats);
  double last_step_s() const { return h_; }

 private:
  StepSettings st_;
  double h_ = 0;
};

//! Equilibrium: the potentials at which both total currents vanish, or none.
struct Equilibrium {
  bool found = false;
  Eigen::Vector2d phi_V = Eigen::Vector2d::Zero();  //!< [V] (phi_S, phi_T)
  std::string reason;                                //!< why none, when !found
};
//! Nested bisection on the monotone currents (each craft's current decreases with its own
//! potential, and the coupling is cooperative, docs/charging.md §3); searches |phi| <= bound_V.
Equilibrium equilibrium(const System& sys, double bound_V = 1e8);

//! [m^2] Projected area seen from the Sun of boxes (face-area sums A_x, A_y, A_z per axis)
//! along the unit direction u: sum_k |u_k| A_k (docs/charging.md §6; mutual shadowing of the
//! boxes is ignored, a bound). The largest value over all directions is |A|.
double projected_area_m2(const Eigen::Vector3d& face_areas_m2, const Eigen::Vector3d& u);
//! [m^2] Face-area sums (A_x, A_y, A_z) of the box-and-panel target (bus cube and panel).
Eigen::Vector3d box_and_panel_face_areas_m2();
//! [m^2] Projected area of a closed right circular cylinder (axis z) along the unit u.
double cylinder_projected_area_m2(double diameter_m, double length_m, const Eigen::Vector3d& u);
// The Earth's shadow: touchless::in_earth_shadow (orbit.hpp), the one shadow model.

}  // namespace touchless::charging
