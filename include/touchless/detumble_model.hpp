// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The coupled detumble dynamics (docs/model.md §3-§5) as right-hand sides for SUNDIALS,
// templated on the truth and control interaction types (the concept of interaction.hpp;
// MsmInteraction<N> is the model the engine uses, MsmDetumbleModel<NT, NC> below).
//
// State y (20): quat_BN (0..3), omega_BN_B (4..6), r_H (7..9), v_H (10..12), Delta-V (13),
// and the optional block of the target's absolute orbit (Scenario::target_orbit): its
// displacement from the reference circular orbit dr_N (14..16) and velocity dv_N (17..19), in
// N. Off, the block stays zero and the integrators see only the first 14 (Idx::core), with
// the arithmetic of the 14-state engine.
// The translational part, CW plus the LROE feedback (16)-(17), is linear in (r_H, v_H) and
// stiff: its Jacobian is exact (jac_implicit). The attitude block of the Jacobian omits the
// small electrostatic coupling (jac_explicit_approx); Newton converges regardless.
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <type_traits>
#include <utility>

#include "touchless/attitude.hpp"
#include "touchless/control.hpp"
#include "touchless/interaction.hpp"
#include "touchless/mass.hpp"
#include "touchless/msm.hpp"
#include "touchless/orbit.hpp"
#include "touchless/potential_law.hpp"
#include "touchless/scenario.hpp"

namespace touchless {

using State = Eigen::Matrix<double, 20, 1>;
using StateJac = Eigen::Matrix<double, 20, 20, Eigen::ColMajor>;

//! Block offsets in the state; core: the size without the target's orbit block.
struct Idx {
  static constexpr int quat = 0, omega = 4, r = 7, v = 10, dv = 13, core = 14, tr = 14, tv = 17, size = 20;
};

//! The size of the state the integrators carry for s: Idx::core, or Idx::size with the
//! target's orbit block on.
inline int active_state_size(const Scenario& s) { return s.target_orbit ? Idx::size : Idx::core; }

//! [m] Radius of the reference circular orbit of mean motion n [rad/s] (mu = kMuEarth_m3_s2).
inline double reference_orbit_radius_m(double n) { return std::cbrt(kMuEarth_m3_s2 / (n * n)); }

//! The target's absolute orbit from the state's block at t: r_N = R0 o_r(t) + dr_N and
//! v_N = R0 n o_theta(t) + dv_N (the reference circular orbit of mean motion n, radius R0).
inline void target_orbit_N(const State& y, double n, double t, Eigen::Vector3d& r_N, Eigen::Vector3d& v_N) {
  const double R0 = reference_orbit_radius_m(n);
  const Eigen::Matrix3d NH = dcm_NH(cos_sin(n * t));
  r_N = R0 * NH.col(0) + y.segment<3>(Idx::tr);
  v_N = R0 * n * NH.col(1) + y.segment<3>(Idx::tv);
}

//! [m] The target's osculating semimajor axis minus the reference radius R0, at t.
inline double target_delta_a_m(const State& y, double n, double t) {
  Eigen::Vector3d r, v;
  target_orbit_N(y, n, t, r, v);
  const double a = 1.0 / (2.0 / r.norm() - v.squaredNorm() / kMuEarth_m3_s2);
  return a - reference_orbit_radius_m(n);
}

//! The one-sphere servicer of the scenario (docs/model.md §1), its centre as reference point.
inline SphereSet<1> servicer_spheres(const Scenario& s) {
  return SphereSet<1>(VectorN<1>::Constant(s.servicer_radius_m), Positions<1>::Zero(), "servicer");
}

//! The MSM interaction of a target sphere set (relative to the CM it is used with) with the
//! scenario's servicer.
template <int N>
MsmInteraction<N> msm_interaction(const Scenario& s, const SphereSet<N>& target) {
  return MsmInteraction<N>(target, servicer_spheres(s), s.k_c, s.rcond_min);
}

//! The truth interaction with the scenario's servicer as servicer_spheres spheres on its
//! surface (docs/fields.md), for servicer_spheres > 1.
inline MsmInteraction<Eigen::Dynamic, Eigen::Dynamic> msm_interaction_multi_servicer(
    const Scenario& s, const SphereSet<Eigen::Dynamic>& target) {
  return MsmInteraction<Eigen::Dynamic, Eigen::Dynamic>(
      target, servicer_surface_model(s.servicer_radius_m, s.servicer_spheres), s.k_c, s.rcond_min);
}

//! True when the two interactions are the same model, so that the control model's force at
//! the same point equals the truth's (the feed-forward then reuses the truth evaluation).
//! Unknown pairs of types: false.
template <class A, class B>
bool same_interaction(const A&, const B&) {
  return false;
}
template <int NA, int NB, int NS>
bool same_interaction(const MsmInteraction<NA, NS>& a, const MsmInteraction<NB, NS>& b) {
  if (a.target().size() != b.target().size() || a.servicer().size() != b.servicer().size() ||
      a.k_c() != b.k_c() || a.rcond_min() != b.rcond_min())
    return false;
  for (Eigen::Index i = 0; i < a.target().size(); ++i) {
    if (a.target().radius()[i] != b.target().radius()[i]) return false;
    for (int d = 0; d < 3; ++d)
      if (a.target().r_B()(d, i) != b.target().r_B()(d, i)) return false;
  }
  for (Eigen::Index i = 0; i < a.servicer().size(); ++i) {
    if (a.servicer().radius()[i] != b.servicer().radius()[i]) return false;
    for (int d = 0; d < 3; ++d)
      if (a.servicer().r_B()(d, i) != b.servicer().r_B()(d, i)) return false;
  }
  return true;
}

//! Achieved potentials over one charging horizon (Scenario::charging, docs/charging.md "In the
//! engine"): node values at t0 + dt_s[k], linear in between, the last value held after it.
struct PotentialSchedule {
  static constexpr int kNodes = 48;  //!< node 0 at the start, then geometric up to the horizon
  bool on = false;
  double t0_s = 0;
  std::array<double, kNodes> dt_s{};
  std::array<Eigen::Vector2d, kNodes> phi_V{};  //!< (phi_S, phi_T) [V]
  Eigen::Vector2d at(double t) const {
    const double d = t - t0_s;
    if (!(d > 0)) return phi_V[0];
    if (d >= dt_s[kNodes - 1]) return phi_V[kNodes - 1];
    // The right-hand side asks at the stages of one step, close to the last time asked: walk
    // from the last interval (the same unique one a bisection finds, dt_s[lo] <= d < dt_s[lo + 1]).
    int lo = cursor_ < kNodes - 1 ? cursor_ : kNodes - 2;
    while (lo > 0 && dt_s[lo] > d) --lo;
    while (dt_s[lo + 1] <= d) ++lo;
    cursor_ = lo;
    const int hi = lo + 1;
    const double w = (d - dt_s[lo]) / (dt_s[hi] - dt_s[lo]);
    return (1 - w) * phi_V[lo] + w * phi_V[hi];
  }
  mutable int cursor_ = 0;  //!< interval of the last at(): a lookup cache, not state

  // Scenario::charging_transitions == "averaged" (docs/charging.md §10): while the window
  // [t0, t0 + horizon] is open the right-hand side takes, instead of phi(t) phi(t)^T, the
  // linear W(t) = W0 + W1 (t - t0) / horizon with the same mean and first moment over the
  // window. Force and torque of a linear conductor model are quadratic forms in
  // (phi_S, phi_T), so at any geometry they are sums over W's eigen-pairs (at most two
  // evaluations), and the ~10 ms transition need not be resolved by the integrator. Matching
  // the first moment places the transition's effect where it happens (near t0): with the
  // mean alone it acts half a dwell late, an error in T(240 h) five times the transitions'
  // own effect (measured, fig8 sunlit); what is left is second order in the window.
  bool window_open = false;
  Eigen::Matrix2d W0_V2 = Eigen::Matrix2d::Zero(), W1_V2 = Eigen::Matrix2d::Zero();  //!< [V^2]
  //! Sets W0, W1 from the table: exact moments of the piecewise-linear phi phi^T.
  void set_window_moments() {
    Eigen::Matrix2d m0 = Eigen::Matrix2d::Zero(), m1 = m0;  // int phi phi^T ds / H, int s phi phi^T ds / H^2
    for (int k = 1; k < kNodes; ++k) {
      const Eigen::Vector2d &a = phi_V[k - 1], &b = phi_V[k];
      const double h = dt_s[k] - dt_s[k - 1];
      const Eigen::Matrix2d aa = a * a.transpose(), bb = b * b.transpose(), ab = a * b.transpose() + b * a.transpose();
      // With phi = (1 - u) a + u b, s = s_a + h u: int_0^1 phi phi^T du and int_0^1 u phi phi^T du.
      const Eigen::Matrix2d I0 = (aa + bb) / 3.0 + ab / 6.0, I1 = aa / 12.0 + ab / 12.0 + bb / 4.0;
      m0 += h * I0;
      m1 += h * (dt_s[k - 1] * I0 + h * I1);
    }
    const double H = dt_s[kNodes - 1];
    m0 /= H, m1 /= H * H;
    // (1/H) int W = W0 + W1 / 2 = m0 and (1/H^2) int s W = W0 / 2 + W1 / 3 = m1.
    W1_V2 = 12.0 * m1 - 6.0 * m0;
    W0_V2 = 4.0 * m0 - 6.0 * m1;
  }
  //! W(t) as signed eigen-pairs: W = sum_k w_k p_k p_k^T, w_k = +-1; returns their number.
  int window_pairs(double t, std::array<Eigen::Vector2d, 2>& p_V, std::array<double, 2>& w) const {
    const Eigen::Matrix2d W = W0_V2 + W1_V2 * ((t - t0_s) / dt_s[kNodes - 1]);
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es;
    es.computeDirect(W);
    const double scale = es.eigenvalues().cwiseAbs().maxCoeff();
    int n = 0;
    for (int k = 0; k < 2; ++k) {
      const double l = es.eigenvalues()[k];
      if (!(std::abs(l) > 1e-15 * scale)) continue;  // below rounding: one evaluation saved
      p_V[n] = std::sqrt(std::abs(l)) * es.eigenvectors().col(k);
      w[n++] = l > 0 ? 1.0 : -1.0;
    }
    return n;
  }
};

//! Whether an interaction's Result carries the body charges q_S, q_T (the MSM does): then its
//! two-body capacitance is available to the charging dynamics.
template <class T, class = void>
struct has_body_charges : std::false_type {};
template <class T>
struct has_body_charges<T, std::void_t<decltype(std::declval<typename T::Result&>().q_T.sum() +
                                                std::declval<typename T::Result&>().q_S.sum())>>
    : std::true_type {};

//! Truth: the model that moves the bodies (needs F_S_B, L_T_B). Control: the model the
//! potential law and the feed-forward use (also needs L_ST_B). Both evaluated with the
//! servicer position relative to the CM each was built for (the control one: the believed CM).
template <class Truth, class Control>
class DetumbleModel {
  static_assert(check_interaction<Truth, false>(), "DetumbleModel: Truth must model the interaction concept");
  static_assert(check_interaction<Control, true>(),
                "DetumbleModel: Control must model the control interaction concept");

 public:
  using TruthInteraction = Truth;
  using ControlInteraction = Control;

  DetumbleModel(const Scenario& s, const MassProperties& truth_mp, Truth truth, Control control,
                const Vector6d& X_r)
      : s_(s),
        I_(truth_mp.inertia_cm_B),
        I_inv_(truth_mp.inertia_cm_B.inverse()),
        X_r_(X_r),
        n_(s.mean_motion_rad_s),
        K_(lroe_gain_diag(s.mean_motion_rad_s) * (s.lroe_gain_scale / 1e4)),
        mass_factor_(1.0 / s.servicer_mass_kg + 1.0 / s.target_mass_kg.value_or(truth_mp.mass_kg)),
        m_T_kg_(s.target_mass_kg.value_or(truth_mp.mass_kg)),
        R0_m_(reference_orbit_radius_m(s.mean_motion_rad_s)),
        truth_(std::move(truth)),
        control_(std::move(control)) {
    truth_.resize(truth_res_);
    control_.resize(control_res_);
    // The controller's servicer position is relative to the CM it believes in.
    cm_error_B_ = s.believed_cm_B_m ? Eigen::Vector3d(truth_mp.cm_B_m - *s.believed_cm_B_m)
                                    : Eigen::Vector3d::Zero();
    feedforward_is_truth_ = cm_error_B_.isZero(0.0) && same_interaction(truth_, control_) && !sensing_on();
    // One eigen-decomposition for the law's principal moments and axes (outside the hot path).
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> principal(I_);
    principal_ = principal.eigenvalues();
    const MomentumEnergyLaw me{s.law_p, s.law_energy_cap > 0 ? s.law_energy_cap : std::numeric_limits<double>::infinity()};
    if (s.potential_law == "momentum-energy") {
      law_ = ScenarioLaw(ScenarioLaw::Kind::MomentumEnergy, me);
    } else if (s.potential_law == "minor-axis-energy") {
      law_ = ScenarioLaw(ScenarioLaw::Kind::MinorAxisEnergy, me,
                         MinorAxisEnergyLaw{s.law_transverse_weight, principal.eigenvectors()});
    }
    if (s.hold_N_m && s.relative_motion == RelativeMotion::Orbit) {
      Eigen::Vector3d r, v;
      lroe_to_rv(X_r_, n_, 0.0, r, v);
      set_hold(0.0, s.r0_H_m ? *s.r0_H_m : r, *s.hold_N_m);  // H = N at t = 0
    }
  }

  //! Holds the servicer at p1_N [m] (in N, from the target CM) from t0_s [s] on, slewing from
  //! p0_N over hold_slew_h (Scenario::hold_N_m at t = 0; guidance "hold" at every re-plan).
  //! The right-hand side changes: the event loop restarts the integrator after it.
  void set_hold(double t0_s, const Eigen::Vector3d& p0_N, const Eigen::Vector3d& p1_N) {
    hold_ = true;
    hold_t0_s_ = t0_s;
    hold_p0_N_ = p0_N;
    hold_p1_N_ = p1_N;
    hold_T_s_ = s_.hold_slew_h * 3600.0;
    const double wc = s_.hold_bandwidth_n * n_;
    hold_kp_ = wc * wc, hold_kd_ = 2.0 * wc;
    const double wb = s_.hold_barrier_n * n_;
    barrier_k_ = wb * wb, barrier_c_ = 2.0 * wb;
  }
  //! The keep-out distance [m] the hold's barrier keeps (geometry.hpp keep_out_distance_m; the
  //! event loop sets it; unset, the barrier is off).
  void set_keep_out_m(double keep_out_m) { barrier_d_m_ = keep_out_m + s_.hold_barrier_band_m; }
  //! [m/s^2] The keep-out barrier of the hold feedback at (r, v) [m, m/s] in H: zero outside the
  //! band; inside, k (d_b - |r|) outward plus a damping c |r_dot| outward while approaching. A
  //! force-model error Delta-a that pushes the held servicer in then stops within about
  //! Delta-a / k of d_b (k = (hold_barrier_n n)^2: 2 mm for the 1.5e-5 m/s^2 that carried it
  //! 0.3 m in under the PD alone).
  Eigen::Vector3d keep_out_barrier(const Eigen::Vector3d& r, const Eigen::Vector3d& v) const {
    const double d = r.norm(), pen = barrier_d_m_ - d;
    if (!(pen > 0) || !(d > 0)) return Eigen::Vector3d::Zero();
    const Eigen::Vector3d u = r / d;
    const double d_dot = u.dot(v);
    return (barrier_k_ * pen - (d_dot < 0 ? barrier_c_ * d_dot : 0.0)) * u;
  }
  //! Flies the natural orbit X [m] (LROE, eq 12) from now on (guidance "replan"). The
  //! right-hand side changes: the event loop restarts the integrator after it.
  void set_reference(const Vector6d& X) { X_r_ = X; }
  //! The hold point in N [m] the servicer is flown to (zero: none, the reference orbit).
  Eigen::Vector3d hold_point_N() const { return hold_ ? hold_p1_N_ : Eigen::Vector3d::Zero(); }
  //! The control interaction (about the CM the controller believes in), for the planner.
  const Control& control() const { return control_; }

  //! The hold reference in H at t (Scenario::hold_N_m): the point p_N(t) slewing from the
  //! start to the hold point (smoothstep in time; direction along the great circle, distance
  //! linear), seen from the rotating Hill frame. Velocity and acceleration by central
  //! differences over 10 s (the path varies over hours: relative error ~1e-6; the feedback
  //! absorbs it).
  void hold_reference(double t, Eigen::Vector3d& r, Eigen::Vector3d& v, Eigen::Vector3d& a) const {
    const auto at = [&](double tt) -> Eigen::Vector3d {
      double x = std::clamp((tt - hold_t0_s_) / hold_T_s_, 0.0, 1.0);
      x = x * x * (3 - 2 * x);
      const double r0 = hold_p0_N_.norm(), r1 = hold_p1_N_.norm();
      const Eigen::Vector3d u0 = hold_p0_N_ / r0, u1 = hold_p1_N_ / r1;
      const double ang = std::atan2(u0.cross(u1).norm(), u0.dot(u1));
      Eigen::Vector3d u = u1;
      if (ang > 1e-9) u = (std::sin((1 - x) * ang) * u0 + std::sin(x * ang) * u1) / std::sin(ang);
      const Eigen::Vector3d p_N = ((1 - x) * r0 + x * r1) * u;
      return dcm_NH(cos_sin(n_ * tt)).transpose() * p_N;
    };
    constexpr double h = 10.0;
    const Eigen::Vector3d rm = at(t - h), rp = at(t + h);
    r = at(t);
    v = (rp - rm) / (2 * h);
    a = (rp - 2 * r + rm) / (h * h);
  }

  //! Fixes the law's reference energy T0 from the initial state (the event loop calls it at t = 0).
  void start(const State& y0) {
    const Eigen::Matrix3d C_BN = dcm_BN(normalized(Quat(y0.segment<4>(Idx::quat))));
    T0_J_ = kinetic_energy(I_, omega_hat(y0, C_BN));
  }

  //! True when the control model is the truth at the same CM: the feed-forward force is the
  //! truth's own, one evaluation per right-hand side (docs/model.md §8).
  bool feedforward_is_truth() const { return feedforward_is_truth_; }

  //! Sign of the servicer potential currently held (+1 / -1).
  double sign = 1.0;

  const Eigen::Matrix3d& inertia() const { return I_; }
  double mean_motion() const { return n_; }

  //! Servicer position relative to the target CM, in B [m], [BN] and [BH] at time t.
  void geometry(double t, const State& y, Eigen::Matrix3d& C_BN, Eigen::Matrix3d& C_BH,
                Eigen::Vector3d& r_B) const {
    const Quat beta = y.segment<4>(Idx::quat);
    C_BN = dcm_BN(beta / beta.norm());
    if (s_.relative_motion == RelativeMotion::FixedInertial) {
      C_BH = C_BN;  // H = N in deep space
      r_B = C_BH * s_.fixed_offset_N_m;
      return;
    }
    C_BH = C_BN * dcm_NH(cos_sin(n_ * t));
    r_B = C_BH * y.segment<3>(Idx::r);
  }

  //! omega_hat: the rate the controller sees (docs/model.md §5), omega_B/N - omega_H/N.
  Eigen::Vector3d omega_hat(const State& y, const Eigen::Matrix3d& C_BN) const {
    const Eigen::Vector3d w = y.segment<3>(Idx::omega);
    if (s_.rate_source == RateSource::Inertial || s_.relative_motion == RelativeMotion::FixedInertial) return w;
    return w - omega_HN_B(C_BN, n_);
  }

  double potential_magnitude(const Eigen::Vector3d& w_hat) const {
    return potential_coefficient(s_.phi_max_V, s_.saturated, w_hat.norm(), s_.saturation_eps, s_.omega_sat_rad_s);
  }

  //! The switching function s = phi_T w^T L_ST with the control model and the law's w
  //! (potential_law.hpp; the paper's law: w = omega_hat, eq 11), and the largest |s| the
  //! geometry allows, |phi_T| |w| |L_ST|, the scale of the hysteresis.
  struct Switching {
    double s = 1.0, scale = 0.0;
  };
  Switching switching_value(double t, const State& y) const {
    if (!s_.potentials_on) return {};
    Eigen::Matrix3d C_BN, C_BH;
    Eigen::Vector3d r_B;
    geometry(t, y, C_BN, C_BH, r_B);
    const double phi_T = sensing_on() ? sensed_phi_T(t) : s_.phi_T_V;  // what the controller reads
    control_.evaluate(r_B + cm_error_B_, s_.phi_max_V, phi_T, control_res_);
    LawInput in;
    in.omega_B = omega_hat(y, C_BN);
    in.inertia_B = &I_;
    in.T0_J = T0_J_;
    in.principal_kg_m2 = principal_;
    const Eigen::Vector3d w = law_.switching_vector_B(in);
    return {switching_function(w, control_res_.L_ST_B, phi_T), std::abs(phi_T) * w.norm() * control_res_.L_ST_B.norm()};
  }
  double switching(double t, const State& y) const { return switching_value(t, y).s; }

  //! The event function of the held sign: positive while it is right (or wrong by less than
  //! the hysteresis band), zero where a switch is due.
  double switch_margin(double t, const State& y) const {
    const Switching v = switching_value(t, y);
    return -sign * v.s + s_.switch_hysteresis * v.scale;
  }

  //! Lyapunov-optimal sign at (t, y): -sign(s), ties keep the current sign (eq 11).
  double optimal_sign(double t, const State& y) const { return lyapunov_potential(switching(t, y), 1.0, sign); }
  //! The sign to hold after a decision point (a dwell end, a sample): the held one unless it
  //! is wrong beyond the hysteresis band.
  double decided_sign(double t, const State& y) const { return switch_margin(t, y) < 0 ? -sign : sign; }

  //! Commanded servicer potential [V] at (t, y) with the held sign.
  double phi_S(double t, const State& y) const {
    if (!s_.potentials_on) return 0.0;
    Eigen::Matrix3d C_BN, C_BH;
    Eigen::Vector3d r_B;
    geometry(t, y, C_BN, C_BH, r_B);
    return sign * potential_magnitude(omega_hat(y, C_BN));
  }

  //! Achieved potentials when Scenario::charging is on (set by the event loop).
  PotentialSchedule achieved;

  //! Whether the controller reads the potentials with errors (Scenario::sensing_*).
  bool sensing_on() const {
    return s_.potentials_on && (s_.sensing_bias != 0 || s_.sensing_gm_std > 0 || s_.sensing_white_std > 0);
  }
  //! Relative reading errors (servicer, target) of the last reading (set by the event loop).
  Eigen::Vector2d sensing_error = Eigen::Vector2d::Zero();
  //! The target potential the controller reads at t [V]: the true one (achieved with
  //! charging on, else the set-point) times (1 + the reading error).
  double sensed_phi_T(double t) const {
    return (achieved.on ? achieved.at(t)[1] : s_.phi_T_V) * (1.0 + sensing_error[1]);
  }

  //! Two-body capacitance matrix [F] (Q = C phi, rows/cols: servicer, target) of the truth at
  //! (t, y), or zero if the truth's type has no body charges (then self-capacitances are used).
  Eigen::Matrix2d truth_capacitance_F(double t, const State& y) const {
    Eigen::Matrix2d C = Eigen::Matrix2d::Zero();
    if constexpr (has_body_charges<Truth>::value) {
      Eigen::Matrix3d C_BN, C_BH;
      Eigen::Vector3d r_B;
      geometry(t, y, C_BN, C_BH, r_B);
      truth_.evaluate(r_B, 1.0, 0.0, truth_res_);
      C(0, 0) = truth_res_.q_S.sum(), C(1, 0) = truth_res_.q_T.sum();
      truth_.evaluate(r_B, 0.0, 1.0, truth_res_);
      C(0, 1) = truth_res_.q_S.sum(), C(1, 1) = truth_res_.q_T.sum();
    }
    return C;
  }

  //! Full right-hand side f = f_E + f_I, sharing the trigonometry, the geometry and the
  //! feedback between the parts (the hot path of the integrators).
  void rhs(double t, const State& y, State& f) {
    const Quat beta = y.segment<4>(Idx::quat);
    const Eigen::Vector3d w = y.segment<3>(Idx::omega);
    const bool orbit = s_.relative_motion == RelativeMotion::Orbit;
    const CosSin nt = trig(t);
    const Eigen::Matrix3d C_BN = dcm_BN(beta / beta.norm());
    Eigen::Matrix3d C_BH = C_BN;
    Eigen::Vector3d r_B;
    if (orbit) {
      C_BH = C_BN * dcm_NH(nt);
      r_B = C_BH * y.segment<3>(Idx::r);
    } else {
      r_B = C_BH * s_.fixed_offset_N_m;
    }
    Eigen::Vector3d L_B = Eigen::Vector3d::Zero(), a_es_H = L_B, a_ff_H = L_B, F_S_B = L_B;
    // Adds w times the truth's torque and acceleration and the feed-forward at one potential pair.
    const auto electrostatics = [&](double phi_S, double phi_T, double w) {
      truth_.evaluate(r_B, phi_S, phi_T, truth_res_);
      L_B += w * truth_res_.L_T_B;
      if (target_orbit_) F_S_B += w * truth_res_.F_S_B;
      const Eigen::Vector3d a_H = C_BH.transpose() * (w * truth_res_.F_S_B) * mass_factor_;
      a_es_H += a_H;
      if (s_.feedforward && orbit && feedforward_is_truth_) {
        a_ff_H += a_H;  // the same model at the same point: the same force
      } else if (s_.feedforward && orbit) {
        // The feed-forward uses what the controller reads (exact without sensing errors).
        const double fS = phi_S * (1.0 + sensing_error[0]), fT = phi_T * (1.0 + sensing_error[1]);
        control_.evaluate(r_B + cm_error_B_, fS, fT, control_res_);
        a_ff_H += C_BH.transpose() * (w * control_res_.F_S_B) * mass_factor_;
      }
    };
    if (s_.potentials_on) {
      if (achieved.on && achieved.window_open) {  // charging_transitions "averaged": W(t)
        std::array<Eigen::Vector2d, 2> p;
        std::array<double, 2> w;
        const int n = achieved.window_pairs(t, p, w);
        for (int k = 0; k < n; ++k) electrostatics(p[k][0], p[k][1], w[k]);
      } else if (achieved.on) {  // achieved potentials; the feed-forward knows them (no sensing error)
        const Eigen::Vector2d p = achieved.at(t);
        electrostatics(p[0], p[1], 1.0);
      } else {
        electrostatics(sign * potential_magnitude(omega_hat(y, C_BN)), s_.phi_T_V, 1.0);
      }
    }
    f.segment<4>(Idx::quat) = quat_rate(beta, w) - s_.quat_norm_gain_per_s * (beta.squaredNorm() - 1.0) * beta;
    f.segment<3>(Idx::omega) = omega_rate(I_, I_inv_, w, L_B);
    if (target_orbit_) {
      // The target's orbit under the electrostatic reaction F_T = -F_S, as its displacement from
      // the reference circular orbit (Keplerian, mu / R0^3 = n^2): the gravity difference
      // without cancellation (relative_gravity, Battin's f(q)), exact for any displacement.
      const Eigen::Vector3d dr = y.segment<3>(Idx::tr), R_N = R0_m_ * dcm_NH(nt).col(0);
      f.segment<3>(Idx::tr) = y.segment<3>(Idx::tv);
      f.segment<3>(Idx::tv) = -relative_gravity(kMuEarth_m3_s2, R_N, -dr) - C_BN.transpose() * F_S_B / m_T_kg_;
    } else {
      f.segment<6>(Idx::tr).setZero();
    }
    if (!orbit) {
      f.segment<7>(Idx::r).setZero();
      return;
    }
    const Eigen::Vector3d r = y.segment<3>(Idx::r), v = y.segment<3>(Idx::v);
    Eigen::Vector3d u_fb = Eigen::Vector3d::Zero();
    if (hold_ && s_.orbit_control) {
      Eigen::Vector3d rr, vr, ar;
      hold_reference(t, rr, vr, ar);
      u_fb = ar - cw_acceleration(n_, rr, vr) - hold_kp_ * (r - rr) - hold_kd_ * (v - vr);
      if (barrier_k_ > 0) u_fb += keep_out_barrier(r, v);
    } else if (s_.orbit_control) {
      u_fb = lroe_feedback(rv_to_lroe(r, v, n_, nt.c, nt.s, t), X_r_, n_, nt.c, nt.s, t, K_);
    }
    const Eigen::Vector3d u = u_fb - a_ff_H;  // eq (16) with the feed-forward
    f.segment<3>(Idx::r) = v;
    // (a_es - a_ff) first: with control model = truth the two cancel exactly.
    f.segment<3>(Idx::v) = cw_acceleration(n_, r, v) + (a_es_H - a_ff_H) + u_fb;
    f[Idx::dv] = u.norm();
  }

  //! The translational motion without electrostatics, (r_H [m], v_H [m/s]) in x and its rate
  //! in xdot: the reference orbit X_r under CW (then the feedback is zero, eqs 12-16), or
  //! zero without the feedback or the orbit. The translational block is affine about it with
  //! the Jacobian of jac_implicit; the Lawson integrator integrates the deviation from it.
  void reference_motion(double t, Vector6d& x, Vector6d& xdot) const {
    x.setZero(), xdot.setZero();
    if (s_.relative_motion != RelativeMotion::Orbit || !s_.orbit_control) return;
    if (hold_) {
      Eigen::Vector3d rr, vr, ar;
      hold_reference(t, rr, vr, ar);
      x << rr, vr;
      xdot << vr, ar;
      return;
    }
    Eigen::Vector3d r, v;
    const CosSin nt = trig(t);
    lroe_to_rv(X_r_, n_, nt.c, nt.s, t, r, v);
    x << r, v;
    xdot << v, cw_acceleration(n_, r, v);
  }

  //! Jacobian of f_I (exact: f_I is linear in r, v).
  void jac_implicit(double t, StateJac& J) const {
    J.setZero();
    if (target_orbit_) J.block<3, 3>(Idx::tr, Idx::tv).setIdentity();  // its gravity gradient (~n^2) is left out
    if (s_.relative_motion != RelativeMotion::Orbit) return;
    J.block<3, 3>(Idx::r, Idx::v).setIdentity();
    Eigen::Matrix3d Ar = Eigen::Matrix3d::Zero(), Av = Ar;  // CW
    Ar(0, 0) = 3 * n_ * n_;
    Ar(2, 2) = -n_ * n_;
    Av(0, 1) = 2 * n_;
    Av(1, 0) = -2 * n_;
    if (hold_ && s_.orbit_control) {
      Ar -= hold_kp_ * Eigen::Matrix3d::Identity();
      Av -= hold_kd_ * Eigen::Matrix3d::Identity();
    } else if (s_.orbit_control) {
      const CosSin nt = trig(t);
      const Matrix63d B = lroe_B(n_, nt.c, nt.s, t);
      const Matrix36d PK = lroe_pinv(n_, nt.c, nt.s, t) * K_.asDiagonal();
      Ar -= PK * lroe_dX_dr(n_, t);
      Av -= PK * B;
    }
    J.block<3, 3>(Idx::v, Idx::r) = Ar;
    J.block<3, 3>(Idx::v, Idx::v) = Av;
  }

  //! Approximate Jacobian of f_E: rigid-body terms without the electrostatic coupling.
  void jac_explicit_approx(const State& y, StateJac& J) const {
    const Quat b = y.segment<4>(Idx::quat);
    const Eigen::Vector3d w = y.segment<3>(Idx::omega);
    // d(beta_dot)/d(beta) = 1/2 Omega(w); d(beta_dot)/d(w) = 1/2 B(beta).
    Eigen::Matrix4d Om;
    Om << 0, -w[0], -w[1], -w[2], w[0], 0, w[2], -w[1], w[1], -w[2], 0, w[0], w[2], w[1], -w[0], 0;
    J.block<4, 4>(Idx::quat, Idx::quat) += 0.5 * Om - 2.0 * s_.quat_norm_gain_per_s * b * b.transpose();
    Eigen::Matrix<double, 4, 3> Bq;
    Bq << -b[1], -b[2], -b[3], b[0], -b[3], b[2], b[3], b[0], -b[1], -b[2], b[1], b[0];
    J.block<4, 3>(Idx::quat, Idx::omega) += 0.5 * Bq;
    // d(w_dot)/dw = I^-1 ([I w x] - [w x] I).
    const Eigen::Vector3d h = I_ * w;
    Eigen::Matrix3d hx, wx;
    hx << 0, -h.z(), h.y(), h.z(), 0, -h.x(), -h.y(), h.x(), 0;
    wx << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
    J.block<3, 3>(Idx::omega, Idx::omega) += I_inv_ * (hx - wx * I_);
  }

 private:
  //! cos, sin of n t, kept for the last t: the integrators ask for the reference motion and
  //! the right-hand side at the same stage times.
  CosSin trig(double t) const {
    if (!(t == trig_t_)) trig_t_ = t, trig_ = cos_sin(n_ * t);
    return trig_;
  }

  const Scenario& s_;
  mutable double trig_t_ = std::numeric_limits<double>::quiet_NaN();
  mutable CosSin trig_{1.0, 0.0};
  Eigen::Matrix3d I_, I_inv_;
  Vector6d X_r_;
  double n_;
  Vector6d K_;
  double mass_factor_;
  double m_T_kg_, R0_m_;  // [kg] target mass, [m] reference orbit radius (the target's orbit block)
  bool target_orbit_ = s_.target_orbit;  // Scenario::target_orbit
  Eigen::Vector3d cm_error_B_;
  bool feedforward_is_truth_ = false;
  bool hold_ = false;  // Scenario::hold_N_m, or guidance "hold" once planned
  Eigen::Vector3d hold_p0_N_ = Eigen::Vector3d::Zero(), hold_p1_N_ = Eigen::Vector3d::Zero();
  double hold_t0_s_ = 0, hold_T_s_ = 1.0, hold_kp_ = 0, hold_kd_ = 0;
  double barrier_k_ = 0, barrier_c_ = 0;  // the keep-out barrier's gains (set_hold)
  double barrier_d_m_ = std::numeric_limits<double>::quiet_NaN();  // [m] its band's edge (set_keep_out_m)
  ScenarioLaw law_;
  Eigen::Vector3d principal_ = Eigen::Vector3d::Zero();
  double T0_J_ = 0;
  Truth truth_;
  Control control_;
  mutable typename Truth::Result truth_res_;
  mutable typename Control::Result control_res_;
};

//! The engine's model: MSM truth and control with NT and NC target spheres.
template <int NT, int NC>
using MsmDetumbleModel = DetumbleModel<MsmInteraction<NT>, MsmInteraction<NC>>;

//! MsmDetumbleModel from the two sphere sets (each relative to the CM it is used with).
template <int NT, int NC>
MsmDetumbleModel<NT, NC> make_msm_detumble_model(const Scenario& s, const MassProperties& truth_mp,
                                                 const SphereSet<NT>& truth, const SphereSet<NC>& control,
                                                 const Vector6d& X_r) {
  return MsmDetumbleModel<NT, NC>(s, truth_mp, msm_interaction(s, truth), msm_interaction(s, control), X_r);
}

}  // namespace touchless
