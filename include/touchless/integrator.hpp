// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The time integrator of the detumble state (docs/model.md §8), separate from the event loop
// (simulator_impl.hpp) that drives it.
//
// Two integrators implement Integrator (Scenario::integrator picks one, make_integrator):
//
// "lawson-dp5" (lawson.cpp): Dormand-Prince 5(4) in Lawson's form with the linear
// translational block exp(h L) exact, so the step follows the attitude's accuracy.
//
// "cvode-bdf+erk", HybridIntegrator: owns its back ends -- CVODE BDF (Newton, dense, exact translational
// Jacobian) for the long smooth stretches and, optionally, ARKODE's explicit Runge-Kutta
// method (ERKStep) that carries the run through the short segments after a switch -- the
// stop-time cache, and the restart rule (which back end continues after a discontinuity of
// the right-hand side, and when the explicit one hands back to CVODE).
//
// The event loop's contract (what a new kind of event, e.g. a potential schedule, needs):
//   set_event_time(t)   the integrator must not step past t (dwell end, control sample, a
//                       scheduled potential change); +inf: none. Cached: repeated calls with
//                       the same t cost nothing.
//   advance(tout, ...)  integrate towards tout (or the pending event, whichever the caller
//                       passes); returns Reached / Stopped (at the event time) / Root (the
//                       switching function crossed zero) / Failed.
//   exact_state(t, y)   before the loop changes the right-hand side at a returned time t
//                       (Root, or an event where it switches): y may be the dense output
//                       there; an integrator may replace it by a state of its full order,
//                       computed with the right-hand side as it still is (both keep their
//                       interpolants today: lawson.cpp says why).
//   restart(t, y)       the right-hand side jumps at t (any discontinuity: a switch, a new
//                       scheduled potential): continue from (t, y); y's quaternion is
//                       renormalised in place.
//   quiet_point(t, y)   the loop reached an output time with no event pending: the place
//                       where the explicit back end may hand back to CVODE.
#include <cmath>
#include <exception>
#include <memory>
#include <string>

#include "touchless/detumble_model.hpp"
#include "touchless/scenario.hpp"
#include "touchless/simulator.hpp"

namespace touchless {
namespace sim {

enum class Advance { Reached, Stopped, Root, Failed };

//! [m], [m/s] Absolute tolerances of the target's orbit block (Scenario::target_orbit): its
//! displacement grows to km and its dynamics is the day-long orbit, far slower than a step.
inline constexpr double kTargetOrbitAtol_m = 1e-4, kTargetOrbitAtol_m_s = 1e-8;

//! The factor on every tolerance of a run with the target's orbit block: a norm over 20
//! entries divides by 20, so with tolerances times sqrt(14/20) the 14 of the detumble keep
//! the error test they have without the block (its own, near-zero errors do not dilute it).
inline double tolerance_factor(const Scenario& s) {
  return active_state_size(s) == Idx::core ? 1.0 : std::sqrt(double(Idx::core) / double(Idx::size));
}

//! The absolute tolerance of every state entry (the scenario's per block, the target orbit's
//! kTargetOrbitAtol_*), times tolerance_factor: one list for every integrator.
inline State state_atol(const Scenario& s) {
  State a;
  a.segment<4>(Idx::quat).setConstant(s.atol_quat);
  a.segment<3>(Idx::omega).setConstant(s.atol_omega_rad_s);
  a.segment<3>(Idx::r).setConstant(s.atol_r_m);
  a.segment<3>(Idx::v).setConstant(s.atol_v_m_s);
  a[Idx::dv] = s.atol_dv_m_s;
  a.segment<3>(Idx::tr).setConstant(kTargetOrbitAtol_m);
  a.segment<3>(Idx::tv).setConstant(kTargetOrbitAtol_m_s);
  return a * tolerance_factor(s);  // 1 without the block: exact
}

//! Model callbacks the back ends call (type-erased through SUNDIALS' user data).
struct Callbacks {
  virtual ~Callbacks() = default;
  virtual void f_full(double t, const State& y, State& f) = 0;
  virtual void jac_full(double t, const State& y, StateJac& J) = 0;
  //! Switching root function; a root is a fall through zero.
  virtual double root(double t, const State& y) = 0;
  //! The unforced translational motion (r, v) and its rate: the right-hand side's (r, v)
  //! block is affine in the deviation from it (DetumbleModel::reference_motion).
  virtual void reference_motion(double t, Vector6d& x, Vector6d& xdot) = 0;
  std::exception_ptr error;  // exception thrown inside a SUNDIALS callback
};

//! One SUNDIALS back end (integrator.cpp: CVODE BDF, ARKODE ERKStep).
class Backend {
 public:
  virtual ~Backend() = default;
  virtual void set_stop_time(double t) = 0;
  virtual Advance advance(double tout, State& y, double& t, int& flag) = 0;
  virtual void restart(double t, const State& y) = 0;
  virtual void add_stats(RunStats& s) = 0;  //!< adds this back end's counters
  virtual long steps() = 0;
  virtual std::string flag_name(int flag) = 0;
  //! The back end's own message about its last error ("" if none).
  const std::string& message() const { return message_; }

 protected:
  std::string message_;
};

//! What the event loop drives (the contract at the top of this header).
class Integrator {
 public:
  virtual ~Integrator() = default;
  virtual void set_event_time(double t) = 0;
  virtual Advance advance(double tout, State& y, double& t, int& flag) = 0;
  virtual void restart(double t, State& y) = 0;
  //! After a restart: the right-hand side varies on the time scale h [s] from there (a charging
  //! transition), so the next step should not be longer. Default: ignored.
  virtual void limit_next_step(double /*h*/) {}
  virtual void exact_state(double t, State& y) = 0;
  //! Returns true when the integrator changed its back end there (a hand-over).
  virtual bool quiet_point(double t, const State& y) = 0;
  virtual void add_stats(RunStats& s) const = 0;  //!< adds the counters of all back ends
  virtual long steps() const = 0;
  //! The failure description for flag: "NAME (flag F): why [the back end's message]".
  virtual std::string failure(int flag, const std::string& why) const = 0;
  //! Scenario::integrator's name of the method ("cvode-bdf" without the ERK restarts).
  virtual const char* name() const = 0;
};

//! The integrator Scenario::integrator names: "cvode-bdf+erk" (HybridIntegrator; without ERK
//! restarts when erk_handover_steps = 0) or "lawson-dp5" (lawson.cpp).
std::unique_ptr<Integrator> make_integrator(const Scenario& s, Callbacks* cb, const State& y0, bool roots);

//! The Lawson-Dormand-Prince 5(4) method with the linear translational block exact
//! (lawson.cpp, docs/model.md §8).
std::unique_ptr<Integrator> make_lawson_dp5(const Scenario& s, Callbacks* cb, const State& y0, bool roots);

//! CVODE BDF with ARKODE ERK restarts (docs/model.md §8 "Cheap restarts").
class HybridIntegrator final : public Integrator {
 public:
  //! roots: locate the switching function's zeros; erk: use the explicit back end after
  //! restarts (Scenario::erk_handover_steps > 0).
  HybridIntegrator(const Scenario& s, Callbacks* cb, const State& y0, bool roots, bool erk);
  ~HybridIntegrator() override;
  HybridIntegrator(const HybridIntegrator&) = delete;
  HybridIntegrator& operator=(const HybridIntegrator&) = delete;

  void set_event_time(double t) override;
  Advance advance(double tout, State& y, double& t, int& flag) override;
  void restart(double t, State& y) override;
  //! CVODE's and ERKStep's own interpolants are kept (their root returns are interpolated).
  void exact_state(double, State&) override {}
  //! Hands a long quiet ERK segment back to CVODE.
  bool quiet_point(double t, const State& y) override;
  void add_stats(RunStats& s) const override;
  long steps() const override;
  std::string failure(int flag, const std::string& why) const override;
  const char* name() const override { return erk_ ? "cvode-bdf+erk" : "cvode-bdf"; }

 private:
  int handover_steps_;
  std::unique_ptr<Backend> cvode_, erk_;
  Backend* active_;
  long erk_steps_at_restart_ = 0;
  double stop_set_;              // the stop time the active back end holds (NaN: none)
};

}  // namespace sim
}  // namespace touchless
