// SPDX-License-Identifier: BSD-3-Clause
// The integrator back ends and the hybrid integrator that owns them (integrator.hpp,
// docs/model.md §8): CVODE BDF for the smooth stretches, ARKODE ERKStep after switches.
#include "touchless/integrator.hpp"

#include <arkode/arkode_erkstep.h>
#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <memory>

namespace touchless {
namespace sim {
namespace {

// The back ends carry the active part of the state (active_state_size: the first 14 without
// the target's orbit block, all 20 with it); the callbacks see the whole State, the rest zero.
Eigen::Map<Eigen::VectorXd> as_vector(N_Vector v) {
  return Eigen::Map<Eigen::VectorXd>(N_VGetArrayPointer(v), Eigen::Index(N_VGetLength(v)));
}
State as_state(N_Vector v) {
  State y = State::Zero();
  y.head(Eigen::Index(N_VGetLength(v))) = as_vector(v);
  return y;
}
void set_vector(N_Vector v, const State& y) { as_vector(v) = y.head(Eigen::Index(N_VGetLength(v))); }

template <class F>
int guarded(Callbacks* cb, F&& f) {
  try {
    f();
    return 0;
  } catch (...) {
    cb->error = std::current_exception();
    return -1;  // unrecoverable: the integrator stops and we rethrow
  }
}

int cb_full(double t, N_Vector y, N_Vector f, void* ud) {
  auto* cb = static_cast<Callbacks*>(ud);
  return guarded(cb, [&] {
    State fs;
    cb->f_full(t, as_state(y), fs);
    set_vector(f, fs);
  });
}
int cb_jac_full(double t, N_Vector y, N_Vector, SUNMatrix J, void* ud, N_Vector, N_Vector, N_Vector) {
  auto* cb = static_cast<Callbacks*>(ud);
  return guarded(cb, [&] {
    StateJac Js;
    cb->jac_full(t, as_state(y), Js);
    const Eigen::Index n = Eigen::Index(SUNDenseMatrix_Rows(J));
    Eigen::Map<Eigen::MatrixXd>(SUNDenseMatrix_Data(J), n, n) = Js.topLeftCorner(n, n);  // column-major
  });
}
int cb_root(double t, N_Vector y, double* g, void* ud) {
  auto* cb = static_cast<Callbacks*>(ud);
  return guarded(cb, [&] { g[0] = cb->root(t, as_state(y)); });
}

struct SundialsContext {
  SUNContext ctx = nullptr;
  SundialsContext() {
    if (SUNContext_Create(nullptr, &ctx) != 0) throw NumericalError("SUNContext_Create failed");
  }
  ~SundialsContext() { SUNContext_Free(&ctx); }
};

//! SUNDIALS' GetReturnFlagName functions return a malloc'ed string the caller frees.
std::string owned_name(char* p) {
  std::string name = p ? p : "unknown flag";
  std::free(p);
  return name;
}

//! SUNDIALS' default error handler prints "[CVODE ERROR] ..." to stderr. The failure reaches
//! the caller through SimulationError, so the handler only keeps the last message for it.
void keep_message(int error_code, const char* module, const char* function, char* msg, void* eh_data) {
  const std::string text = std::string(module ? module : "SUNDIALS") + " " + (function ? function : "") + ": " +
                           (msg ? msg : "");
  if (error_code < 0) *static_cast<std::string*>(eh_data) = text;  // warnings are dropped too
}

void check(int flag, const char* what) {
  if (flag < 0) throw NumericalError(std::string(what) + " failed with flag " + std::to_string(flag));
}


void fill_atol(const Scenario& s, N_Vector v) { set_vector(v, state_atol(s)); }

//! CVODE BDF with Newton iteration and a dense linear solver (the translational feedback
//! is stiff, docs/model.md §4), root finding on the switching function, stop times at events.
class CvodeBackend final : public Backend {
 public:
  CvodeBackend(const Scenario& s, Callbacks* cb, const State& y0, bool roots)
      : y_(N_VNew_Serial(active_state_size(s), ctx_.ctx)), roots_(roots) {
    set_vector(y_, y0);
    N_VEnableFusedOps_Serial(y_, SUNTRUE);  // one pass per fused vector operation (clones inherit it)
    mem_ = CVodeCreate(CV_BDF, ctx_.ctx);
    if (!mem_) throw NumericalError("CVodeCreate failed");
    check(CVodeSetErrHandlerFn(mem_, keep_message, &message_), "CVodeSetErrHandlerFn");
    check(CVodeInit(mem_, cb_full, 0.0, y_), "CVodeInit");
    atol_ = N_VNew_Serial(active_state_size(s), ctx_.ctx);
    fill_atol(s, atol_);
    check(CVodeSVtolerances(mem_, s.rtol * tolerance_factor(s), atol_), "CVodeSVtolerances");
    check(CVodeSetUserData(mem_, cb), "CVodeSetUserData");
    A_ = SUNDenseMatrix(active_state_size(s), active_state_size(s), ctx_.ctx);
    LS_ = SUNLinSol_Dense(y_, A_, ctx_.ctx);
    check(CVodeSetLinearSolver(mem_, LS_, A_), "CVodeSetLinearSolver");
    check(CVodeSetJacFn(mem_, cb_jac_full), "CVodeSetJacFn");
    check(CVodeSetMaxNumSteps(mem_, 1000000), "CVodeSetMaxNumSteps");
    if (s.max_step_s > 0) check(CVodeSetMaxStep(mem_, s.max_step_s), "CVodeSetMaxStep");
    check(CVodeSetStabLimDet(mem_, SUNTRUE), "CVodeSetStabLimDet");
    if (roots) {
      check(CVodeRootInit(mem_, 1, cb_root), "CVodeRootInit");
      int dir = -1;  // g = -sign * s falls through zero when the held sign stops being optimal
      check(CVodeSetRootDirection(mem_, &dir), "CVodeSetRootDirection");
      check(CVodeSetNoInactiveRootWarn(mem_), "CVodeSetNoInactiveRootWarn");
    }
  }
  ~CvodeBackend() override {
    CVodeFree(&mem_);
    SUNLinSolFree(LS_);
    SUNMatDestroy(A_);
    N_VDestroy(y_);
    N_VDestroy(atol_);
  }
  void set_stop_time(double t) override { check(CVodeSetStopTime(mem_, t), "CVodeSetStopTime"); }
  Advance advance(double tout, State& y, double& t, int& flag) override {
    flag = CVode(mem_, tout, y_, &t, CV_NORMAL);
    y = as_state(y_);
    if (flag == CV_SUCCESS) return Advance::Reached;
    if (flag == CV_TSTOP_RETURN) return Advance::Stopped;
    if (flag == CV_ROOT_RETURN) return Advance::Root;
    return Advance::Failed;
  }
  void restart(double t, const State& y) override {
    accumulate();
    last_ = RunStats{};  // CVodeReInit zeroes the library's counters
    ++reinits_;
    set_vector(y_, y);
    check(CVodeReInit(mem_, t, y_), "CVodeReInit");
  }
  void add_stats(RunStats& s) override {
    accumulate();
    s.steps += acc_.steps;
    s.rhs_evals += acc_.rhs_evals;
    s.jac_evals += acc_.jac_evals;
    s.lin_setups += acc_.lin_setups;
    s.nonlin_iters += acc_.nonlin_iters;
    s.err_test_fails += acc_.err_test_fails;
    s.nonlin_conv_fails += acc_.nonlin_conv_fails;
    s.root_evals += acc_.root_evals;
    s.cvode_reinits += reinits_;
  }
  long steps() override {
    accumulate();
    return acc_.steps;
  }
  std::string flag_name(int flag) override { return owned_name(CVodeGetReturnFlagName(flag)); }

 private:
  // CVodeReInit zeroes the counters: fold them into the running totals first.
  void accumulate() {
    long v = 0;
    CVodeGetNumSteps(mem_, &v), acc_.steps += v - last_.steps, last_.steps = v;
    CVodeGetNumRhsEvals(mem_, &v), acc_.rhs_evals += v - last_.rhs_evals, last_.rhs_evals = v;
    CVodeGetNumJacEvals(mem_, &v), acc_.jac_evals += v - last_.jac_evals, last_.jac_evals = v;
    CVodeGetNumLinSolvSetups(mem_, &v), acc_.lin_setups += v - last_.lin_setups, last_.lin_setups = v;
    CVodeGetNumNonlinSolvIters(mem_, &v), acc_.nonlin_iters += v - last_.nonlin_iters, last_.nonlin_iters = v;
    CVodeGetNumErrTestFails(mem_, &v), acc_.err_test_fails += v - last_.err_test_fails, last_.err_test_fails = v;
    CVodeGetNumNonlinSolvConvFails(mem_, &v), acc_.nonlin_conv_fails += v - last_.nonlin_conv_fails,
        last_.nonlin_conv_fails = v;
    if (roots_) CVodeGetNumGEvals(mem_, &v), acc_.root_evals += v - last_.root_evals, last_.root_evals = v;
  }
  SundialsContext ctx_;
  N_Vector y_ = nullptr, atol_ = nullptr;
  void* mem_ = nullptr;
  SUNMatrix A_ = nullptr;
  SUNLinearSolver LS_ = nullptr;
  RunStats acc_, last_;
  long reinits_ = 0;
  bool roots_;
};

//! ARKODE explicit Runge-Kutta (ERKStep, order 4): the one-step method that carries the
//! run through the short segments between switches. ERKStepReset keeps the step size, so a
//! restart costs nothing; CVODE takes over again once a segment grows long (see run()).
class ErkBackend final : public Backend {
 public:
  ErkBackend(const Scenario& s, Callbacks* cb, const State& y0, bool roots)
      : y_(N_VNew_Serial(active_state_size(s), ctx_.ctx)), roots_(roots) {
    set_vector(y_, y0);
    N_VEnableFusedOps_Serial(y_, SUNTRUE);
    mem_ = ERKStepCreate(cb_full, 0.0, y_, ctx_.ctx);
    if (!mem_) throw NumericalError("ERKStepCreate failed");
    check(ERKStepSetErrHandlerFn(mem_, keep_message, &message_), "ERKStepSetErrHandlerFn");
    atol_ = N_VNew_Serial(active_state_size(s), ctx_.ctx);
    fill_atol(s, atol_);
    check(ERKStepSVtolerances(mem_, s.rtol * tolerance_factor(s), atol_), "ERKStepSVtolerances");
    check(ERKStepSetUserData(mem_, cb), "ERKStepSetUserData");
    check(ERKStepSetMaxNumSteps(mem_, 1000000), "ERKStepSetMaxNumSteps");
    if (s.max_step_s > 0) check(ERKStepSetMaxStep(mem_, s.max_step_s), "ERKStepSetMaxStep");
    if (roots) {
      check(ERKStepRootInit(mem_, 1, cb_root), "ERKStepRootInit");
      int dir = -1;
      check(ERKStepSetRootDirection(mem_, &dir), "ERKStepSetRootDirection");
      check(ERKStepSetNoInactiveRootWarn(mem_), "ERKStepSetNoInactiveRootWarn");
    }
  }
  ~ErkBackend() override {
    ERKStepFree(&mem_);
    N_VDestroy(y_);
    N_VDestroy(atol_);
  }
  void set_stop_time(double t) override { check(ERKStepSetStopTime(mem_, t), "ERKStepSetStopTime"); }
  Advance advance(double tout, State& y, double& t, int& flag) override {
    flag = ERKStepEvolve(mem_, tout, y_, &t, ARK_NORMAL);
    y = as_state(y_);
    if (flag == ARK_SUCCESS) return Advance::Reached;
    if (flag == ARK_TSTOP_RETURN) return Advance::Stopped;
    if (flag == ARK_ROOT_RETURN) return Advance::Root;
    return Advance::Failed;
  }
  void restart(double t, const State& y) override {
    set_vector(y_, y);
    check(ERKStepReset(mem_, t, y_), "ERKStepReset");  // keeps the step size and counters
  }
  void add_stats(RunStats& s) override {
    long v = 0;
    ERKStepGetNumSteps(mem_, &v), s.steps += v, s.erk_steps += v;
    ERKStepGetNumRhsEvals(mem_, &v), s.rhs_evals += v;
    ERKStepGetNumErrTestFails(mem_, &v), s.err_test_fails += v;
    if (roots_) ERKStepGetNumGEvals(mem_, &v), s.root_evals += v;
  }
  long steps() override {
    long v = 0;
    ERKStepGetNumSteps(mem_, &v);
    return v;
  }
  std::string flag_name(int flag) override { return owned_name(ERKStepGetReturnFlagName(flag)); }

 private:
  SundialsContext ctx_;
  N_Vector y_ = nullptr, atol_ = nullptr;
  void* mem_ = nullptr;
  bool roots_;
};


}  // namespace

std::unique_ptr<Integrator> make_integrator(const Scenario& s, Callbacks* cb, const State& y0, bool roots) {
  if (s.integrator == "lawson-dp5") return make_lawson_dp5(s, cb, y0, roots);
  return std::make_unique<HybridIntegrator>(s, cb, y0, roots, s.potentials_on && s.erk_handover_steps > 0);
}

HybridIntegrator::HybridIntegrator(const Scenario& s, Callbacks* cb, const State& y0, bool roots, bool erk)
    : handover_steps_(s.erk_handover_steps),
      cvode_(std::make_unique<CvodeBackend>(s, cb, y0, roots)),
      erk_(erk ? std::make_unique<ErkBackend>(s, cb, y0, roots) : nullptr),
      active_(cvode_.get()),
      stop_set_(std::numeric_limits<double>::quiet_NaN()) {}

HybridIntegrator::~HybridIntegrator() = default;

void HybridIntegrator::set_event_time(double t) {
  // The back end must not step past a pending event, even while it only interpolates to an
  // earlier output time; setting the same stop time again would cost a library call.
  if (std::isfinite(t) && t != stop_set_) {
    active_->set_stop_time(t);
    stop_set_ = t;
  }
}

Advance HybridIntegrator::advance(double tout, State& y, double& t, int& flag) {
  return active_->advance(tout, y, t, flag);
}

void HybridIntegrator::restart(double t, State& y) {
  // After a jump of the right-hand side a multistep method restarts at order 1 with a small
  // step; the one-step ERK method keeps its step size (docs/model.md §8).
  y.segment<4>(Idx::quat).normalize();
  active_ = erk_ ? erk_.get() : cvode_.get();
  active_->restart(t, y);
  if (erk_) erk_steps_at_restart_ = erk_->steps();
  stop_set_ = std::numeric_limits<double>::quiet_NaN();  // the stop time belonged to the old state
}

bool HybridIntegrator::quiet_point(double t, const State& y) {
  // A long quiet ERK segment: hand over to CVODE, whose high order pays there.
  if (!erk_ || active_ != erk_.get() || erk_->steps() - erk_steps_at_restart_ <= handover_steps_)
    return false;
  State yh = y;
  yh.segment<4>(Idx::quat).normalize();
  cvode_->restart(t, yh);
  active_ = cvode_.get();
  stop_set_ = std::numeric_limits<double>::quiet_NaN();
  return true;
}

void HybridIntegrator::add_stats(RunStats& s) const {
  cvode_->add_stats(s);
  if (erk_) erk_->add_stats(s);
}

long HybridIntegrator::steps() const {
  RunStats st;
  add_stats(st);
  return st.steps;
}

std::string HybridIntegrator::failure(int flag, const std::string& why) const {
  return active_->flag_name(flag) + " (flag " + std::to_string(flag) + ")" + (why.empty() ? "" : ": " + why) +
         (active_->message().empty() ? "" : " [" + active_->message() + "]");
}

}  // namespace sim
}  // namespace touchless
