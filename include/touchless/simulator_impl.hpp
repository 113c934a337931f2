// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The scenario runner's event loop (switching, dwell, sampling, output grid) as a template
// over the interaction types, docs/model.md §3-§5, §8. simulate() (simulator.cpp) instantiates
// it for the MSM models; simulate_model() runs it for any pair of interaction types
// (interaction.hpp), e.g. a tabulated field model or a test model. The loop only decides
// events; the Integrator (integrator.hpp) owns the back ends and the restart rule.
#include <chrono>
#include <cstdint>
#include <random>
#include <cmath>
#include <exception>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "touchless/charging.hpp"
#include "touchless/sensing.hpp"
#include "touchless/detumble_model.hpp"
#include "touchless/geometry.hpp"
#include "touchless/guidance.hpp"
#include "touchless/integrator.hpp"
#include "touchless/simulator.hpp"

namespace touchless {
namespace sim {

using Clock = std::chrono::steady_clock;
inline double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

//! The event loop over one DetumbleModel<Truth, Control>: the integrator is reached only
//! through Integrator, so a new interaction type needs no change here.
template <class Truth, class Control>
class Simulator final : public Callbacks {
 public:
  Simulator(const Scenario& s, const Vector6d& X_r, Truth truth, Control control, const MassProperties& mp)
      : s_(s), X_r_(X_r), model_(s_, mp, std::move(truth), std::move(control), X_r) {
    model_.set_keep_out_m(keep_out_distance_m(s_));
    charging_ = s_.charging && s_.potentials_on;
    averaged_ = charging_ && s_.charging_transitions == "averaged";
    if (charging_) setup_charging();
    if (s_.guidance == "hold" || s_.guidance == "replan") {
      if constexpr (is_reach_interaction_v<Control>) {
        // The stall test of replan_when "stall" is the hold planner's for both guidances.
        planner_.emplace(model_.inertia(), hold_guidance_distance_m(s_), s_.hold_directions, s_.hold_stall_ratio,
                         s_.phi_max_V, s_.phi_T_V);
        if (s_.guidance == "replan")
          orbit_planner_.emplace(model_.inertia(), s_.mean_motion_rad_s, keep_out_distance_m(s_), s_.phi_max_V,
                                 s_.phi_T_V);
      } else {
        throw InvalidInput("guidance", s_.guidance,
                           "the re-planned guidances' reach map needs a control interaction with the whole torque "
                           "decomposition (L_SS_B, L_TT_B)");
      }
    }
  }

  void f_full(double t, const State& y, State& f) override {
    // The wall budget also holds inside one integrator call (found by fuzz_simulate: with a
    // tiny max_step_s one CVode call ran 1e6 steps, far past max_wall_s): every 256th
    // right-hand side checks the clock; the throw ends the run as a SimulationError.
    if (s_.max_wall_s > 0 && ++rhs_since_clock_ >= 256) {
      rhs_since_clock_ = 0;
      const double wall = seconds_since(wall0_);
      if (wall > s_.max_wall_s)
        throw NumericalError("wall-time budget exceeded at t = " + detail::to_str(t) + " s: " + detail::to_str(wall) +
                             " s > max_wall_s = " + detail::to_str(s_.max_wall_s));
    }
    model_.rhs(t, y, f);
  }
  void jac_full(double t, const State& y, StateJac& J) override {
    model_.jac_implicit(t, J);
    model_.jac_explicit_approx(y, J);
  }
  void reference_motion(double t, Vector6d& x, Vector6d& xdot) override { model_.reference_motion(t, x, xdot); }
  double root(double t, const State& y) override {
    if (in_dwell_) return 1.0;  // masked: the held sign may not change before the dwell ends
    return model_.switch_margin(t, y);
  }

  //! The event loop: from t = 0 to the horizon, integrating to the next output time or event
  //! (a dwell end, a control sample, an averaged window's end, a re-plan) or switching root,
  //! handling it, and recording on the output grid. A failure keeps the samples so far.
  Result run(const ProgressFn& progress) {
    wall0_ = Clock::now();
    if (s_.max_wall_s > 0) {  // the planners' searches stop at the run's wall budget too
      const auto at = wall0_ + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s_.max_wall_s));
      if (planner_) planner_->deadline.at = at;
      if (orbit_planner_) orbit_planner_->deadline.at = at;
    }
    loop_ = Loop{};
    loop_.tf = s_.hours * 3600.0;
    const long n_out = static_cast<long>(std::floor(loop_.tf / s_.output_dt_s + 1e-9)) + 1;
    const bool end_on_grid = std::abs((n_out - 1) * s_.output_dt_s - loop_.tf) < 1e-9 * loop_.tf;
    loop_.n_samples = end_on_grid ? n_out : n_out + 1;
    Result res;
    res.scenario = s_;
    res.X_r_m = X_r_;
    allocate(res, loop_.n_samples);
    State y = start(res);
    // Scenario::integrator: Lawson-DP5, or CVODE with ERK restarts (integrator.hpp).
    integ_ = make_integrator(s_, this, y, loop_.continuous);
    Loop& L = loop_;
    record(res, L.k++, 0.0, y);
    L.next_sample = L.sampled ? s_.control_period_s : kInf;
    L.next_replan = planner_ && s_.replan_h * 3600.0 < L.tf * (1 - 1e-12) ? s_.replan_h * 3600.0 : kInf;
    L.last_progress = Clock::now();
    // Any error of the model inside the loop (the switching function's MSM evaluation at a
    // dwell end or a sample, outside the integrator's own guard) ends the run as a failure
    // with the samples computed so far, not as a bare exception.
    try {
      while (L.k < L.n_samples) {
        // The wall budget also between output samples: a loop of events that do not advance
        // time (found by fuzz_simulate) must not outlive it.
        if ((++L.iterations & 1023) == 0) check_wall(res);
        const double tout = std::min(double(L.k) * s_.output_dt_s, L.tf);
        // An averaged charging window ends at the dwell end or the next sample (the same instant),
        // or, for the one opened at t = 0, at its own end.
        const double t_event = std::min({in_dwell_ ? L.dwell_end : L.next_sample, window_end_, L.next_replan});
        // Events and output times closer than eps are one instant: asking the integrator for
        // a time a few ulps past where it stopped fails (CV_TOO_CLOSE).
        const double eps = 1e-9 * std::max(1.0, std::abs(tout));
        const bool event_first = t_event <= tout + eps;
        const Advance a = advance(res, y, event_first ? t_event : tout, event_first && t_event <= L.t + eps, t_event);
        if (a == Advance::Root) {
          switch_now(res, L.t, y);
          continue;
        }
        if (L.t >= tout - eps) {
          record(res, L.k++, tout, y);
          if (!in_dwell_ && a == Advance::Reached && integ_->quiet_point(L.t, y)) ++res.stats.handovers;
          // The exit of a detumble phase: checked on the output grid, so t(exit) is a sample time.
          if (s_.stop_T_ratio > 0 && res.T_J[L.k - 1] <= s_.stop_T_ratio * res.T_J[0]) {
            res.stats.exit = "T-ratio";
            break;
          }
        }
        if (event_first && L.t >= t_event - eps) on_events(res, y, eps);
        // Budgets and progress, checked on the output grid.
        if ((a == Advance::Reached || L.k == L.n_samples) && !budgets(res, progress)) return res;
      }
    } catch (const SimulationError&) {
      throw;
    } catch (const std::exception& e) {
      fail(res, "at t = " + detail::to_str(L.t) + " s: " + e.what());
    }
    finish(res, L.k, *integ_, wall0_);
    res.completed = true;
    return res;
  }

 private:
  //! The loop's clock, its pending events and its sample counter (run()).
  struct Loop {
    double t = 0, tf = 0;                  // [s] now, the horizon
    double next_sample = kInf;             // [s] the next control sample (timing "sampled")
    double dwell_end = -1;                 // [s] the end of the current dwell
    double next_replan = kInf;             // [s] the next re-plan (guidances "hold", "replan")
    long k = 0, n_samples = 0, iterations = 0;
    bool continuous = false, sampled = false;
    Clock::time_point last_progress;
  };

  //! t = 0: the first plan, the readings, the law's start and first sign, the charging from
  //! uncharged craft. A failure here ends the run with an empty partial result.
  State start(Result& res) {
    auto fail0 = [&](const std::string& why) {
      truncate(res, 0);
      res.error = why;
      throw SimulationError(why, std::move(res));
    };
    // Guidance "replan" with the servicer not yet placed: the first natural orbit is planned
    // on the initial spin state and the run starts on it.
    try {
      if (orbit_planner_ && !s_.r0_H_m && (s_.replan_when == "always" || planner_->stalled(s_.omega0_BN_B_rad_s)))
        first_orbit(res);
    } catch (const std::exception& e) {
      fail0(std::string("at t = 0, the first orbit: ") + e.what());
    }
    State y = initial_state();
    try {
      if (model_.sensing_on()) {
        readings_ = ReadingErrors(s_);
        model_.sensing_error = readings_.read(0.0);
      }
      model_.start(y);
      if (planner_ && !(orbit_planner_ && res.stats.replans > 0)) replan(0.0, y, res);
      model_.sign = s_.potentials_on ? model_.optimal_sign(0.0, y) : 1.0;
    } catch (const std::exception& e) {
      // The first evaluation of the control model (found by fuzz_simulate: a reference orbit
      // 1e308 m away overflowed the MSM here and the NumericalError escaped the run).
      fail0(std::string("at t = 0: ") + e.what());
    }
    loop_.continuous = s_.timing == ControlTiming::Continuous && s_.potentials_on;
    loop_.sampled = s_.timing == ControlTiming::Sampled && s_.potentials_on;
    // Charging horizon: the dwell (continuous) or the control period (sampled).
    horizon_s_ = loop_.continuous ? s_.dwell_s : s_.control_period_s;
    if (charging_) {
      transitions_.clear();
      try {
        propagate_charging(0.0, y, Eigen::Vector2d::Zero(), res);  // uncharged craft at t = 0
      } catch (const std::exception& e) {
        // No sample yet: the partial result is empty (found by fuzz_simulate: it kept the
        // allocated, unwritten arrays).
        fail0(std::string("charging at t = 0: ") + e.what());
      }
    }
    return y;
  }

  //! Ends the run as a failure that keeps the samples so far.
  [[noreturn]] void fail(Result& res, const std::string& why) {
    finish(res, loop_.k, *integ_, wall0_);
    res.error = why;
    throw SimulationError(why, std::move(res));
  }

  void check_wall(Result& res) {
    if (s_.max_wall_s > 0 && seconds_since(wall0_) > s_.max_wall_s)
      fail(res, "wall-time budget exceeded at t = " + detail::to_str(loop_.t) + " s: " +
                    detail::to_str(seconds_since(wall0_)) + " s > max_wall_s = " + detail::to_str(s_.max_wall_s));
  }

  //! Integrates to `to` (an output time, or the pending event at t_event); at_event: already
  //! there. Sets loop_.t; a failure ends the run.
  Advance advance(Result& res, State& y, double to, bool at_event, double t_event) {
    integ_->set_event_time(t_event);
    int flag = 0;
    double t_ret = loop_.t;
    Advance a = Advance::Stopped;  // at_event: already at the event
    if (!at_event) {
      try {
        a = integ_->advance(to, y, t_ret, flag);
      } catch (...) {
        a = Advance::Failed;
      }
    }
    if (a == Advance::Failed) {
      std::string why;
      if (error) {
        try {
          std::rethrow_exception(error);
        } catch (const std::exception& e) {
          why = e.what();
        }
        error = nullptr;
      }
      fail(res, "integration failed at t = " + detail::to_str(t_ret) + " s (" + detail::to_str(t_ret / 3600.0) +
                    " h): " + integ_->failure(flag, why));
    }
    loop_.t = t_ret;
    return a;
  }

  //! The servicer's sign changes at ts (a root, a dwell end or a control sample).
  void switch_now(Result& res, double ts, State& ys) {
    integ_->exact_state(ts, ys);  // with the sign still held: ys may be dense output
    note_separation(res, ys);
    model_.sign = -model_.sign;
    ++res.stats.switches;
    if (charging_) {
      try {
        propagate_charging(ts, ys, model_.achieved.at(ts), res);
      } catch (const std::exception& e) {
        fail(res, "charging at t = " + detail::to_str(ts) + " s: " + e.what());
      }
    }
    if (model_.sensing_on()) model_.sensing_error = readings_.read(ts);  // a new reading per decision
    const auto r0 = Clock::now();
    integ_->restart(ts, ys);
    // The transition's settling time (or the loop's time constant if it does not settle):
    // a step kept from before the switch would be rejected again and again across it
    // (measured: ~10 error-test failures per switch, and a 2e-6 relative error in T(24 h)).
    if (charging_ && !averaged_)
      integ_->limit_next_step(transitions_.back() > 0 ? transitions_.back() : s_.charging_tau_s);
    res.stats.restart_wall_s += seconds_since(r0);
    ++res.stats.restarts;
    if (loop_.continuous) {
      in_dwell_ = true;
      loop_.dwell_end = ts + s_.dwell_s;
    }
  }

  //! The events due at loop_.t: an averaged window's end, a dwell end or a control sample (a
  //! deferred or sampled switch), a re-plan; one restart if the right-hand side changed.
  void on_events(Result& res, State& y, double eps) {
    Loop& L = loop_;
    // Closing an averaged window changes the right-hand side from the mean to the held
    // potentials: a restart, unless a switch below restarts anyway.
    const bool window_closed = averaged_ && L.t >= window_end_ - eps;
    const long restarts0 = res.stats.restarts;
    if (window_closed) model_.achieved.window_open = false, window_end_ = kInf;
    if (in_dwell_ && L.t >= L.dwell_end - eps) {
      in_dwell_ = false;
      if (model_.decided_sign(L.t, y) != model_.sign) {
        ++res.stats.dwell_holds;
        switch_now(res, L.t, y);
      }
    } else if (L.sampled && L.t >= L.next_sample - eps) {
      L.next_sample += s_.control_period_s;
      if (model_.decided_sign(L.t, y) != model_.sign) switch_now(res, L.t, y);
    }
    // A re-plan changes the reference (and so the right-hand side).
    const bool replanned = L.t >= L.next_replan - eps && replan(L.t, y, res);
    if (L.t >= L.next_replan - eps) {
      L.next_replan += s_.replan_h * 3600.0;
      if (L.next_replan >= L.tf * (1 - 1e-12)) L.next_replan = kInf;  // none at the final time
      // A plan is the loop's costliest event; re-plans closer than the output grid (found by
      // fuzz_simulate: replan_h of seconds) must not outlive the budget between two samples.
      check_wall(res);
    }
    if ((window_closed || replanned) && res.stats.restarts == restarts0) {
      const auto r0 = Clock::now();
      integ_->restart(L.t, y);
      res.stats.restart_wall_s += seconds_since(r0);
      ++res.stats.restarts;
      if (window_closed) ++res.stats.charging_window_restarts;
    }
  }

  //! The step and wall budgets and the progress callback, on the output grid; false: cancelled
  //! (the result keeps its samples).
  bool budgets(Result& res, const ProgressFn& progress) {
    Loop& L = loop_;
    if (s_.max_steps > 0) {
      const long steps = integ_->steps();
      if (steps > s_.max_steps)
        fail(res, "step budget exceeded at t = " + detail::to_str(L.t) + " s: " + std::to_string(steps) +
                      " steps > max_steps = " + std::to_string(s_.max_steps));
    }
    check_wall(res);
    if (progress && (seconds_since(L.last_progress) > 0.1 || L.k == L.n_samples)) {
      L.last_progress = Clock::now();
      if (!progress(L.t, L.tf)) {
        finish(res, L.k, *integ_, wall0_);
        res.error = "cancelled at t = " + detail::to_str(L.t) + " s";
        return false;
      }
    }
    return true;
  }

 public:
  //! Guidance "hold" at (t, y): plans on the current spin state and slews from the current
  //! position to the new hold point; with replan_when "stall" only once the spin is stalled.
  //! False when it left the reference as it was.
  //! Guidance "replan" at (t, y): one impulse onto the best passively safe natural orbit
  //! through the servicer's position (OrbitPlanner::impulse); y's velocity and Delta-V change.
  bool replan(double t, State& y, Result& res) {
    if constexpr (!is_reach_interaction_v<Control>) {
      (void)t, (void)y, (void)res;
      return false;  // refused at construction
    } else {
    const Quat q = normalized(Quat(y.segment<4>(Idx::quat)));
    const Eigen::Vector3d w = y.segment<3>(Idx::omega);
    if (s_.replan_when == "stall" && !planner_->stalled(w)) return false;
    if (orbit_planner_) {
      const Eigen::Vector3d r = y.segment<3>(Idx::r), v = y.segment<3>(Idx::v);
      const OrbitPlan p = orbit_planner_->impulse(model_.control(), q, w, t, r, v, uint64_t(res.stats.replans));
      if (!p.impulse) return false;
      y.segment<3>(Idx::v) = p.v_new_H_m_s;
      y[Idx::dv] += p.dv_m_s;
      res.stats.impulse_dv_m_s += p.dv_m_s;
      model_.set_reference(p.X_r_m);
      ++res.stats.replans;
      return true;
    }
    const HoldPlan p = planner_->plan(model_.control(), q, w);
    const Eigen::Vector3d p0_N = dcm_NH(cos_sin(s_.mean_motion_rad_s * t)) * y.segment<3>(Idx::r);
    model_.set_hold(t, p0_N, p.hold_N_m);
    ++res.stats.replans;
    return true;
    }
  }

  //! Guidance "replan" at t = 0: the natural orbit of the largest mean reach at 1.02 x the
  //! keep-out (OrbitPlanner::first) becomes the reference the run starts on.
  void first_orbit(Result& res) {
    if constexpr (is_reach_interaction_v<Control>) {
      const OrbitPlan p = orbit_planner_->first(model_.control(), normalized(s_.quat0_BN), s_.omega0_BN_B_rad_s, 0);
      X_r_ = p.X_r_m;
      model_.set_reference(X_r_);
      res.X_r_m = X_r_;
      res.scenario.X_r_m = X_r_;
      ++res.stats.replans;
    } else {
      (void)res;
    }
  }

  //! The charging System of the scenario (docs/charging.md "In the engine"): plasma preset,
  //! the servicer sphere and the target's areas, the tracking loop's limits.
  void setup_charging() {
    const double speed = std::cbrt(kMuEarth_m3_s2 * s_.mean_motion_rad_s);  // circular-orbit speed [m/s]
    csys_.plasma = charging::plasma_preset(s_.charging_plasma, "charging_plasma");
    csys_.servicer.area_m2 = 4 * kPi * s_.servicer_radius_m * s_.servicer_radius_m;
    csys_.servicer.capacitance_F = charging::sphere_capacitance_F(s_.servicer_radius_m);
    csys_.servicer.sunlit_area_m2 = s_.charging_sunlit_area_S_m2;
    csys_.servicer.speed_m_s = speed;
    csys_.target.area_m2 = s_.charging_area_T_m2;
    // Self-capacitance only if the truth has no body charges: the sphere of equal area.
    csys_.target.capacitance_F = charging::sphere_capacitance_F(std::sqrt(s_.charging_area_T_m2 / (4 * kPi)));
    csys_.target.sunlit_area_m2 = s_.charging_sunlit_area_T_m2;
    csys_.target.speed_m_s = speed;
    csys_.beam = charging::Beam{s_.charging_beam_energy_eV, 0.0, s_.charging_alpha};
    csys_.tracking.on = true;
    csys_.tracking.phi_T_cmd_V = s_.phi_T_V;
    csys_.tracking.beam_energy_eV = s_.charging_beam_energy_eV;
    csys_.tracking.beam_current_max_A = s_.charging_I_beam_max_A;
    csys_.tracking.emitter_current_max_A = s_.charging_I_emitter_max_A;
    csys_.tracking.tau_s = s_.charging_tau_s;
    charging::validate(csys_);
  }

  //! Propagates the potentials from phi0 at ts over the horizon at the frozen geometry of ys
  //! (truth capacitance, commanded phi_S of the new sign, target set-point) into the model's
  //! schedule; books the guns' energy (transition, then the holding power until the next call).
  void propagate_charging(double ts, const State& ys, const Eigen::Vector2d& phi0, Result& res) {
    const auto wall0 = std::chrono::steady_clock::now();
    if (model_.achieved.on) book_hold_energy(ts, res);
    csys_.C_F = model_.truth_capacitance_F(ts, ys);
    if (s_.charging_sun_N) set_sunlight(ts, ys);
    csys_.tracking.phi_S_cmd_V = model_.phi_S(ts, ys);
    PotentialSchedule& p = model_.achieved;
    constexpr int N = PotentialSchedule::kNodes;
    // Geometric nodes from 1e-7 horizon to the horizon: the us-ms transients and the slow tail.
    const double ratio = std::pow(1e7, 1.0 / (N - 2));
    p.t0_s = ts;
    p.dt_s[0] = 0;
    p.phi_V[0] = phi0;
    const Eigen::Vector2d cmd(csys_.tracking.phi_S_cmd_V, s_.phi_T_V);
    if (reuse_transition(phi0, cmd, p, res)) {
      p.t0_s = ts, p.phi_V[0] = phi0;
      open_window(ts, false);
      hold_from_s_ = ts + horizon_s_;
      res.stats.charging_wall_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
      return;
    }
    // rtol charging_rtol, atol 1 mV (docs/charging.md §10: the tolerance against T).
    // A transition takes 60-3,000 steps; a loop that chatters at the beam's energy cut-off
    // (found by fuzz_simulate: alpha = 0 in sunlight) would take millions: it fails instead.
    charging::StepSettings settings{s_.charging_rtol, kChargingAtol_V, 0.0, 0.0, 1000000};
    if (s_.max_wall_s > 0)  // the run's wall budget bounds its propagations too
      settings.deadline = wall0_ + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s_.max_wall_s));
    charging::Propagator prop(settings);
    charging::PropagationStats st;
    Eigen::Vector2d phi = phi0;
    const Eigen::Matrix2d P = charging::capacitance_matrix(csys_).inverse();  // dphi/dt = P I(phi)
    bool settled = false;
    for (int k = 1; k < N; ++k) {
      p.dt_s[k] = k == N - 1 ? horizon_s_ : horizon_s_ * 1e-7 * std::pow(ratio, k - 1);
      if (!settled) prop.advance(csys_, phi, p.dt_s[k] - p.dt_s[k - 1], st);
      if (!phi.allFinite()) throw NumericalError("non-finite potentials");
      p.phi_V[k] = phi;
      // Settled: at the present rate the rest of the horizon moves neither potential by a
      // tenth of the propagation's atol; the approach to an equilibrium only slows, so the
      // remaining nodes hold phi (6 % of the steps on fig8 at rtol 1e-6).
      if (!settled && k < N - 1) {
        const Eigen::Vector2d rate = P * charging::currents(csys_, phi[0], phi[1]).total_A();
        settled = (rate.cwiseAbs() * (horizon_s_ - p.dt_s[k])).maxCoeff() <= 0.1 * kChargingAtol_V;
      }
    }
    p.on = true;
    open_window(ts);
    res.stats.charging_steps += st.steps;
    res.stats.charging_newton_iters += st.newton_iters;
    res.stats.charging_wall_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    res.stats.charging_beam_energy_J += st.beam_energy_J;
    res.stats.charging_emitter_energy_J += st.emitter_energy_J;
    const charging::CurrentSet held = charging::currents(csys_, phi[0], phi[1]);
    hold_beam_W_ = held.beam_power_W, hold_emitter_W_ = held.emitter_power_W;
    hold_from_s_ = ts + horizon_s_;
    // Transition: first node after which both stay within 1 % of the swing 2 phi_max of the command.
    const double tol = 0.02 * s_.phi_max_V;
    int last_off = -1;
    for (int k = 0; k < N; ++k)
      if ((p.phi_V[k] - cmd).cwiseAbs().maxCoeff() > tol) last_off = k;
    double tr = -1;
    if (last_off < N - 1) {
      tr = p.dt_s[last_off + 1];
      res.stats.charging_transition_max_s = std::max(res.stats.charging_transition_max_s, tr);
    } else {
      ++res.stats.charging_unsettled;
    }
    transitions_.push_back(tr);  // one per switch, amortised; not the right-hand side
    if (s_.charging_reuse_rtol > 0) {
      // A stale entry of the same transition (its capacitance drifted) is replaced; else the
      // older slot, so that the two transitions of the sliding phase keep one slot each.
      int slot = -1;
      for (int i = 0; i < int(memo_.size()); ++i)
        if (same_transition(memo_[i], phi0, cmd)) slot = i;
      if (slot < 0) slot = memo_next_, memo_next_ = (memo_next_ + 1) % int(memo_.size());
      TransitionMemo& m = memo_[slot];
      m = TransitionMemo{true, phi0, cmd, csys_.C_F, sunlit_m2(), p.dt_s, p.phi_V, p.W0_V2, p.W1_V2,
                         st.beam_energy_J, st.emitter_energy_J, hold_beam_W_, hold_emitter_W_, tr};
    }
  }

  //! charging_transitions "averaged": the window [ts, ts + horizon] of the schedule just set.
  void open_window(double ts, bool fresh = true) {
    if (!averaged_) return;
    if (fresh) model_.achieved.set_window_moments();  // else reuse_transition copied them
    model_.achieved.window_open = true;
    window_end_ = ts + horizon_s_;
  }

  //! A transition already propagated from the same start to the same command at a capacitance
  //! within charging_reuse_rtol (the sliding phase repeats two transitions at slowly drifting
  //! geometry): its table, energies and settling time are used again. Starts and commands must
  //! agree to the propagation's atol. The potentials then differ from a fresh propagation by
  //! about the rtol times the swing (the transition's time scale is C / I).
  bool reuse_transition(const Eigen::Vector2d& phi0, const Eigen::Vector2d& cmd, PotentialSchedule& p, Result& res) {
    if (!(s_.charging_reuse_rtol > 0)) return false;
    const double C_scale = csys_.C_F.cwiseAbs().maxCoeff();
    for (const TransitionMemo& m : memo_) {
      if (!same_transition(m, phi0, cmd) ||
          (m.C_F - csys_.C_F).cwiseAbs().maxCoeff() > s_.charging_reuse_rtol * C_scale ||
          (m.sunlit_m2 - sunlit_m2()).cwiseAbs().maxCoeff() > s_.charging_reuse_rtol * s_.charging_area_T_m2)
        continue;
      p.dt_s = m.dt_s, p.phi_V = m.phi_V;
      p.W0_V2 = m.W0_V2, p.W1_V2 = m.W1_V2;
      p.on = true;
      res.stats.charging_beam_energy_J += m.beam_J;
      res.stats.charging_emitter_energy_J += m.emitter_J;
      hold_beam_W_ = m.hold_beam_W, hold_emitter_W_ = m.hold_emitter_W;
      if (m.transition_s >= 0)
        res.stats.charging_transition_max_s = std::max(res.stats.charging_transition_max_s, m.transition_s);
      else
        ++res.stats.charging_unsettled;
      transitions_.push_back(m.transition_s);
      ++res.stats.charging_reused;
      return true;
    }
    return false;
  }
  //! The sunlit areas at (t, y) from the Sun direction, the attitude and the orbit
  //! (Scenario::charging_sun_N, docs/charging.md §6), frozen over the horizon like the geometry.
  void set_sunlight(double t, const State& y) {
    const Eigen::Vector3d sun_N = s_.charging_sun_N->normalized();
    bool lit = true;
    if (s_.charging_eclipse) {
      // The target on its circular orbit of radius (mu / n^2)^(1/3): along the Hill frame's x at t.
      const double n = s_.mean_motion_rad_s;
      const double r_orbit_m = reference_orbit_radius_m(n);
      lit = !in_earth_shadow(r_orbit_m * dcm_NH(cos_sin(n * t)).col(0), sun_N);
    }
    double A_T = 0, A_S = 0;
    if (lit) {
      const Eigen::Vector3d sun_B = dcm_BN(normalized(Quat(y.segment<4>(Idx::quat)))) * sun_N;
      A_T = s_.target == TargetKind::Cylinder
                ? charging::cylinder_projected_area_m2(kCylinderDiameterM, kCylinderLengthM, sun_B)
                : charging::projected_area_m2(bp_face_areas_m2_, sun_B);
      A_S = kPi * s_.servicer_radius_m * s_.servicer_radius_m;
    }
    csys_.target.sunlit_area_m2 = A_T;
    csys_.servicer.sunlit_area_m2 = A_S;
  }
  Eigen::Vector2d sunlit_m2() const { return {csys_.servicer.sunlit_area_m2, csys_.target.sunlit_area_m2}; }
  void book_hold_energy(double t, Result& res) {
    if (t > hold_from_s_) {
      res.stats.charging_beam_energy_J += hold_beam_W_ * (t - hold_from_s_);
      res.stats.charging_emitter_energy_J += hold_emitter_W_ * (t - hold_from_s_);
    }
    hold_from_s_ = std::max(hold_from_s_, t);
  }

 private:
  State initial_state() const {
    State y = State::Zero();
    y.segment<4>(Idx::quat) = normalized(s_.quat0_BN);
    y.segment<3>(Idx::omega) = s_.omega0_BN_B_rad_s;
    if (s_.relative_motion == RelativeMotion::Orbit) {
      Eigen::Vector3d r, v;
      lroe_to_rv(X_r_, s_.mean_motion_rad_s, 0.0, r, v);  // start on the reference orbit
      y.segment<3>(Idx::r) = s_.r0_H_m ? *s_.r0_H_m : r;  // or where a previous segment ended
      y.segment<3>(Idx::v) = s_.v0_H_m_s ? *s_.v0_H_m_s : v;
    }
    return y;
  }
  //! Every per-sample array of visit_arrays sized to n rows (conservatively: truncate keeps
  //! the rows written so far).
  static void resize_samples(Result& r, long n, bool keep) {
    visit_arrays([&](const char*, const char*, auto pm, ArrayRows rows, auto&&...) {
      if (rows != ArrayRows::Samples) return;
      auto& a = r.*pm;
      using A = std::decay_t<decltype(a)>;
      if constexpr (A::RowsAtCompileTime != Eigen::Dynamic) {
        (void)a;  // a fixed-size array (X_r): one per run
      } else if constexpr (A::ColsAtCompileTime == 1) {
        keep ? a.conservativeResize(n) : a.resize(n);
      } else {
        keep ? a.conservativeResize(n, A::ColsAtCompileTime) : a.resize(n, A::ColsAtCompileTime);
      }
    });
  }
  static void allocate(Result& r, long n) { resize_samples(r, n, false); }
  static void truncate(Result& r, long n) { resize_samples(r, n, true); }
  void note_separation(Result& r, const State& y) const {
    const double d = s_.relative_motion == RelativeMotion::FixedInertial ? s_.fixed_offset_N_m.norm()
                                                                         : y.segment<3>(Idx::r).norm();
    if (!(d >= r.stats.min_separation_m)) r.stats.min_separation_m = d;
  }
  void record(Result& r, long k, double t, const State& y) const {
    if (k == 0) r.stats.min_separation_m = std::numeric_limits<double>::infinity();
    note_separation(r, y);
    const Quat b = y.segment<4>(Idx::quat);
    const Eigen::Vector3d w = y.segment<3>(Idx::omega);
    const Eigen::Matrix3d& I = model_.inertia();
    r.t_s[k] = t;
    r.quat_BN.row(k) = b.transpose();
    r.omega_BN_B.row(k) = w.transpose();
    r.H_N.row(k) = momentum_N(I, b.normalized(), w).transpose();
    r.T_J[k] = kinetic_energy(I, w);
    Eigen::Vector3d rH = y.segment<3>(Idx::r), vH = y.segment<3>(Idx::v);
    if (s_.relative_motion == RelativeMotion::FixedInertial) rH = s_.fixed_offset_N_m;
    r.r_H_m.row(k) = rH.transpose();
    r.v_H_m_s.row(k) = vH.transpose();
    r.phi_S_V[k] = model_.phi_S(t, y);
    if (charging_) {
      const Eigen::Vector2d p = model_.achieved.at(t);
      r.phi_S_achieved_V[k] = p[0], r.phi_T_achieved_V[k] = p[1];
    } else {
      r.phi_S_achieved_V[k] = r.phi_S_V[k], r.phi_T_achieved_V[k] = s_.potentials_on ? s_.phi_T_V : 0.0;
    }
    // sensing_error stays zero without sensing: the readings are then the achieved values.
    r.phi_S_read_V[k] = r.phi_S_achieved_V[k] * (1.0 + model_.sensing_error[0]);
    r.phi_T_read_V[k] = r.phi_T_achieved_V[k] * (1.0 + model_.sensing_error[1]);
    r.dV_m_s[k] = y[Idx::dv];
    r.X_m.row(k) = rv_to_lroe(rH, vH, model_.mean_motion(), t).transpose();
    r.hold_N_m.row(k) = model_.hold_point_N().transpose();
    r.target_dr_N_m.row(k) = y.segment<3>(Idx::tr).transpose();
    r.target_dv_N_m_s.row(k) = y.segment<3>(Idx::tv).transpose();
    r.target_delta_a_m[k] = s_.target_orbit ? target_delta_a_m(y, model_.mean_motion(), t) : 0.0;
  }
  void finish(Result& r, long k, const Integrator& integ, Clock::time_point wall0) {
    if (charging_ && model_.achieved.on && k > 0) book_hold_energy(r.t_s[k - 1], r);
    r.charging_transition_s = Eigen::Map<const Eigen::VectorXd>(transitions_.data(), Eigen::Index(transitions_.size()));
    truncate(r, k);
    integ.add_stats(r.stats);
    r.stats.integrator = integ.name();
    r.stats.wall_s = seconds_since(wall0);
  }

  Scenario s_;
  Vector6d X_r_;
  DetumbleModel<Truth, Control> model_;
  Loop loop_;
  std::unique_ptr<Integrator> integ_;
  bool in_dwell_ = false;
  ReadingErrors readings_;
  std::optional<HoldPlanner> planner_;         // guidances "hold" and "replan" (its stall test)
  std::optional<OrbitPlanner> orbit_planner_;  // guidance "replan"

  // Charging in the loop (Scenario::charging).
  static constexpr double kChargingAtol_V = 1e-3;  // [V] absolute tolerance of the propagations
  const Eigen::Vector3d bp_face_areas_m2_ = charging::box_and_panel_face_areas_m2();
  struct TransitionMemo {
    bool valid = false;
    Eigen::Vector2d phi0, cmd;  // [V] start and command
    Eigen::Matrix2d C_F;        // [F] the frozen capacitance
    Eigen::Vector2d sunlit_m2;  // [m^2] the sunlit areas (servicer, target)
    std::array<double, PotentialSchedule::kNodes> dt_s;
    std::array<Eigen::Vector2d, PotentialSchedule::kNodes> phi_V;
    Eigen::Matrix2d W0_V2, W1_V2;  // the averaged window's moments (charging_transitions "averaged")
    double beam_J, emitter_J, hold_beam_W, hold_emitter_W, transition_s;
  };
  //! The memo holds a transition from the same start to the same command (to the atol).
  static bool same_transition(const TransitionMemo& m, const Eigen::Vector2d& phi0, const Eigen::Vector2d& cmd) {
    return m.valid && (m.phi0 - phi0).cwiseAbs().maxCoeff() <= kChargingAtol_V &&
           (m.cmd - cmd).cwiseAbs().maxCoeff() <= kChargingAtol_V;
  }
  std::array<TransitionMemo, 2> memo_{};  // the two transitions of the sliding phase
  int memo_next_ = 0;
  bool charging_ = false;
  bool averaged_ = false;  // charging_transitions == "averaged"
  static constexpr double kInf = std::numeric_limits<double>::infinity();
  double window_end_ = kInf;  // [s] end of the open averaged window
  charging::System csys_;
  std::vector<double> transitions_;
  double horizon_s_ = 1.0, hold_beam_W_ = 0, hold_emitter_W_ = 0, hold_from_s_ = 0;
  Clock::time_point wall0_ = Clock::now();
  int rhs_since_clock_ = 0;
};

}  // namespace sim

//! Runs an already validated scenario with the given truth and control interactions (truth
//! relative to the true CM of mp, control to the CM the controller believes in) from the
//! reference orbit X_r. Failure: SimulationError with the partial result.
template <class Truth, class Control>
Result simulate_model(const Scenario& s, const MassProperties& mp, Truth truth, Control control, const Vector6d& X_r,
                      const ProgressFn& progress = {}) {
  sim::Simulator<Truth, Control> sim(s, X_r, std::move(truth), std::move(control), mp);
  return sim.run(progress);
}

}  // namespace touchless
