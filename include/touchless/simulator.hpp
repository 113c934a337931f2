// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Coupled attitude/relative-orbit detumble simulation (docs/model.md §3-§5), integrated by
// Lawson-DP5 or CVODE BDF with ARKODE ERK restarts (Scenario::integrator, integrator.hpp,
// §8). State (detumble_model.hpp): quat_BN (4), omega_BN_B (3), r_H (3), v_H (3), Delta-V (1),
// and with Scenario::target_orbit the target's orbit displacement dr_N (3), dv_N (3).
#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "touchless/errors.hpp"
#include "touchless/scenario.hpp"

namespace touchless {

using Series3 = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
using Series4 = Eigen::Matrix<double, Eigen::Dynamic, 4, Eigen::RowMajor>;
using Series6 = Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor>;

struct RunStats {
  long steps = 0;             //!< integrator steps
  long rhs_evals = 0;         //!< right-hand-side evaluations (all parts)
  long jac_evals = 0;         //!< Jacobian evaluations (lawson-dp5: refreshes of L)
  long lin_setups = 0;        //!< linear solver setups (lawson-dp5: exponential sets exp(c h L))
  long nonlin_iters = 0;      //!< Newton iterations
  long err_test_fails = 0;
  long nonlin_conv_fails = 0;
  long root_evals = 0;        //!< switching-function evaluations by the root finder
  long restarts = 0;          //!< restarts at switches (ERK resets, or CVODE re-inits)
  long cvode_reinits = 0;     //!< CVODE re-initialisations (switch restarts and hand-overs)
  long erk_steps = 0;         //!< of the steps, those taken by the one-step ERK method
  long handovers = 0;         //!< ERK -> CVODE hand-overs after a long quiet segment
  long switches = 0;          //!< potential sign changes
  long dwell_holds = 0;       //!< switches deferred by the minimum dwell
  double wall_s = 0;          //!< [s] wall time of the run
  double restart_wall_s = 0;  //!< [s] wall time spent in re-initialisations
  std::string integrator;     //!< "lawson-dp5", "cvode-bdf+erk" or "cvode-bdf"
  // Charging in the loop (Scenario::charging; docs/charging.md "In the engine").
  double charging_beam_energy_J = 0;     //!< [J] beam gun energy over the run
  double charging_emitter_energy_J = 0;  //!< [J] emitter energy over the run
  double charging_transition_max_s = 0;  //!< [s] longest settled switch transition
  long charging_unsettled = 0;           //!< transitions not within 1 % of the swing by the horizon's end
  long charging_steps = 0;               //!< accepted steps of the charging propagations
  long charging_newton_iters = 0;        //!< Newton iterations of the charging propagations
  double charging_wall_s = 0;            //!< [s] wall time of the charging propagations
  long charging_reused = 0;              //!< switch transitions reused (Scenario::charging_reuse_rtol)
  long charging_window_restarts = 0;     //!< restarts where an averaged window closed without a switch
  double min_separation_m = 0;           //!< [m] smallest |r| on the output grid and at the switches
  long replans = 0;                      //!< hold points chosen by guidance "hold", orbits by "replan"
  double impulse_dv_m_s = 0;             //!< [m/s] of dV, the impulses of guidance "replan"
  std::string exit = "time";             //!< how a completed run ended: "time" or "T-ratio" (stop_T_ratio)
};

//! The fields of RunStats (fields.hpp): v(name, member, doc); Result.stats in Python.
template <class V>
void visit_members(FieldTag<RunStats>, V&& v) {
  using S = RunStats;
  v("steps", &S::steps, "integrator steps");
  v("rhs_evals", &S::rhs_evals, "right-hand-side evaluations (all parts)");
  v("jac_evals", &S::jac_evals, "Jacobian evaluations (lawson-dp5: refreshes of the frozen L)");
  v("lin_setups", &S::lin_setups, "linear solver setups (lawson-dp5: sets of exponentials exp(c h L))");
  v("nonlin_iters", &S::nonlin_iters, "Newton iterations");
  v("err_test_fails", &S::err_test_fails, "error-test failures");
  v("nonlin_conv_fails", &S::nonlin_conv_fails, "Newton convergence failures");
  v("root_evals", &S::root_evals, "switching-function evaluations by the root finder");
  v("restarts", &S::restarts, "restarts at switches (ERK resets, or CVODE re-inits)");
  v("cvode_reinits", &S::cvode_reinits, "CVODE re-initialisations (switch restarts and hand-overs)");
  v("erk_steps", &S::erk_steps, "of the steps, those taken by the one-step ERK method");
  v("handovers", &S::handovers, "ERK -> CVODE hand-overs after a long quiet segment");
  v("switches", &S::switches, "potential sign changes");
  v("dwell_holds", &S::dwell_holds, "switches deferred by the minimum dwell");
  v("wall_s", &S::wall_s, "[s] wall time of the run");
  v("restart_wall_s", &S::restart_wall_s, "[s] wall time spent in re-initialisations");
  v("integrator", &S::integrator, "'lawson-dp5', 'cvode-bdf+erk' or 'cvode-bdf'");
  v("charging_beam_energy_J", &S::charging_beam_energy_J, "[J] electron beam energy used (charging on)");
  v("charging_emitter_energy_J", &S::charging_emitter_energy_J, "[J] emitter energy used (charging on)");
  v("charging_transition_max_s", &S::charging_transition_max_s,
    "[s] longest switch transition that settled within 1 % of the swing (charging on)");
  v("charging_unsettled", &S::charging_unsettled,
    "switch transitions that did not settle within 1 % of the swing by the horizon's end (charging on)");
  v("charging_steps", &S::charging_steps, "accepted steps of the charging propagations (charging on)");
  v("charging_newton_iters", &S::charging_newton_iters, "Newton iterations of the charging propagations (charging on)");
  v("charging_wall_s", &S::charging_wall_s, "[s] wall time of the charging propagations (charging on)");
  v("charging_reused", &S::charging_reused,
    "switch transitions taken from an earlier identical one within charging_reuse_rtol (charging on)");
  v("charging_window_restarts", &S::charging_window_restarts,
    "restarts where an averaged transition window closed without a switch (charging_transitions 'averaged')");
  v("min_separation_m", &S::min_separation_m,
    "[m] smallest servicer-to-target-CM distance on the output grid and at the switches (compare keep_out_m)");
  v("replans", &S::replans,
    "hold points chosen by guidance 'hold' (t = 0 and the re-plans that moved it), orbits adopted by 'replan'");
  v("impulse_dv_m_s", &S::impulse_dv_m_s, "[m/s] of the Delta-V, the impulses onto the orbits of guidance 'replan'");
  v("exit", &S::exit, "how a completed run ended: 'time' (its hours) or 'T-ratio' (Scenario stop_T_ratio reached)");
}

//! Time histories on the output grid (docs/model.md §3-§4) and run statistics.
struct Result {
  Scenario scenario;       //!< the scenario that was run (X_r_m filled in)
  Vector6d X_r_m;          //!< [m] reference LROE used
  Eigen::VectorXd t_s;     //!< [s]
  Series3 omega_BN_B;      //!< [rad/s]
  Series4 quat_BN;         //!< Euler parameters, scalar first
  Series3 H_N;             //!< [N m s] inertial angular momentum
  Eigen::VectorXd T_J;     //!< [J] rotational kinetic energy
  Series3 r_H_m;           //!< [m] servicer relative to the target CM, Hill frame
  Series3 v_H_m_s;         //!< [m/s]
  Eigen::VectorXd phi_S_V; //!< [V] commanded servicer potential (held value)
  Eigen::VectorXd dV_m_s;  //!< [m/s] accumulated thrust Delta-V
  Series6 X_m;             //!< [m] osculating LROE
  //! [V] achieved potentials (charging on; else the ideal phi_S_V and phi_T_V).
  Eigen::VectorXd phi_S_achieved_V, phi_T_achieved_V;
  //! [V] the potentials the controller read (Scenario::sensing_*): the achieved ones times
  //! 1 + the relative error of the last reading before the sample; exact readings: achieved.
  Eigen::VectorXd phi_S_read_V, phi_T_read_V;
  //! [m] the hold point in N the servicer is flown to (hold_N_m or guidance "hold"); zero: none.
  Series3 hold_N_m;
  //! The target's orbit (Scenario::target_orbit; zero without it): [m] its osculating semimajor
  //! axis minus the reference radius, [m, m/s] its displacement from the reference circular
  //! orbit in N.
  Eigen::VectorXd target_delta_a_m;
  Series3 target_dr_N_m, target_dv_N_m_s;
  //! [s] transition time of each charging propagation (start and every switch; charging on):
  //! first time after which both potentials stay within 1 % of the swing; -1: not settled.
  Eigen::VectorXd charging_transition_s;
  RunStats stats;
  bool completed = false;
  std::string error;       //!< empty when completed
  //! Warnings about the run, e.g. a close but possible contact geometry (geometry.hpp).
  std::vector<std::string> warnings;
  Eigen::Index size() const { return t_s.size(); }
};

//! How many rows an array of a Result has: one per output sample, one in all (X_r), or one
//! per charging transition.
enum class ArrayRows { Samples, Once, Transitions };

//! The arrays of a Result, listed once: v(name, cpp_name, &Result::member, rows, columns,
//! unit, description) with the short name of Python and the files, the member's C++ name
//! (unit suffixed), the column labels of a matrix ("" for a vector) and the unit ("1":
//! dimensionless). The bindings generate Result's array properties and
//! touchless.result.ARRAYS (HDF5 and CSV columns, their units and descriptions) from it.
template <class V>
void visit_arrays(V&& v) {
  using R = Result;
  using A = ArrayRows;
  v("t", "t_s", &R::t_s, A::Samples, "", "s", "output time");
  v("omega_BN_B", "omega_BN_B", &R::omega_BN_B, A::Samples, "x y z", "rad/s", "body rate omega_B/N in B components");
  v("quat_BN", "quat_BN", &R::quat_BN, A::Samples, "0 1 2 3", "1", "Euler parameters beta_BN, scalar first");
  v("H_N", "H_N", &R::H_N, A::Samples, "x y z", "N m s", "inertial angular momentum [NB] I omega");
  v("T", "T_J", &R::T_J, A::Samples, "", "J", "rotational kinetic energy 1/2 omega^T I omega (eq 9)");
  v("r_H", "r_H_m", &R::r_H_m, A::Samples, "x y z", "m", "servicer position relative to the target CM, Hill frame");
  v("v_H", "v_H_m_s", &R::v_H_m_s, A::Samples, "x y z", "m/s",
    "servicer velocity relative to the target CM, Hill frame");
  v("phi_S", "phi_S_V", &R::phi_S_V, A::Samples, "", "V", "servicer potential (held value)");
  v("phi_S_achieved", "phi_S_achieved_V", &R::phi_S_achieved_V, A::Samples, "", "V",
    "servicer potential achieved by the charging dynamics (charging off: phi_S)");
  v("phi_T_achieved", "phi_T_achieved_V", &R::phi_T_achieved_V, A::Samples, "", "V",
    "target potential achieved by the charging dynamics (charging off: phi_T_V)");
  v("phi_S_read", "phi_S_read_V", &R::phi_S_read_V, A::Samples, "", "V",
    "servicer potential as the controller read it (sensing_*; exact: phi_S_achieved)");
  v("phi_T_read", "phi_T_read_V", &R::phi_T_read_V, A::Samples, "", "V",
    "target potential as the controller read it (sensing_*; exact: phi_T_achieved)");
  v("dV", "dV_m_s", &R::dV_m_s, A::Samples, "", "m/s", "accumulated thrust Delta-V");
  v("hold_N", "hold_N_m", &R::hold_N_m, A::Samples, "x y z", "m",
    "hold point in N the servicer is flown to (hold_N_m or guidance 'hold'; zero: the reference orbit)");
  v("X", "X_m", &R::X_m, A::Samples, "A1 A2 x_off y_off B1 B2", "m",
    "osculating LROE [A1, A2, x_off, y_off, B1, B2] (eq 13)");
  v("target_delta_a", "target_delta_a_m", &R::target_delta_a_m, A::Samples, "", "m",
    "target's osculating semimajor axis minus the reference orbit's radius (target_orbit; else 0)");
  v("target_dr_N", "target_dr_N_m", &R::target_dr_N_m, A::Samples, "x y z", "m",
    "target's displacement from the reference circular orbit, N (target_orbit; else 0)");
  v("target_dv_N", "target_dv_N_m_s", &R::target_dv_N_m_s, A::Samples, "x y z", "m/s",
    "target's velocity relative to the reference circular orbit's, N (target_orbit; else 0)");
  v("X_r", "X_r_m", &R::X_r_m, A::Once, "A1 A2 x_off y_off B1 B2", "m", "reference LROE (eq 13)");
  v("charging_transition", "charging_transition_s", &R::charging_transition_s, A::Transitions, "", "s",
    "settling time of each charging transition, the start and every switch (charging on; -1: not settled)");
}

//! A run that failed: the message names the time and the cause; partial() holds the
//! history up to the failure.
class SimulationError : public NumericalError {
 public:
  SimulationError(const std::string& what, Result partial)
      : NumericalError(what), partial_(std::move(partial)) {}
  const Result& partial() const noexcept { return partial_; }

 private:
  Result partial_;
};

//! Progress callback: (t [s], t_final [s]) -> keep going? Returning false stops the run
//! cleanly with completed = false and error = "cancelled".
using ProgressFn = std::function<bool(double, double)>;

//! Runs the scenario: validates it, resolves the reference orbit (optimizing it for
//! OrbitKind::Optimized), dispatches to the fixed-size simulator for the sphere counts.
//! Throws InvalidInput for bad parameters, SimulationError (with partial result) on failure.
Result simulate(const Scenario& s, const ProgressFn& progress = {});

//! The reference orbit X_r the scenario uses (runs the optimizer for Optimized).
Vector6d resolve_reference_orbit(const Scenario& s);

}  // namespace touchless
