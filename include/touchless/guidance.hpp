// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The held guidance's planner (docs/model.md §10.5), a component of the event loop: on the
// current spin state it picks the direction in N of the largest reach (reach.hpp) at the hold
// distance. The event loop (simulator_impl.hpp) calls it at t = 0 and every replan_h, and the
// servicer slews there and is held by thrust (DetumbleModel::set_hold). Nothing here
// allocates per call beyond the planner's own work arrays, sized once.
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "touchless/attitude.hpp"
#include "touchless/control.hpp"
#include "touchless/orbit.hpp"
#include "touchless/reach.hpp"
#include "touchless/scenario.hpp"

namespace touchless {

//! n unit vectors spread evenly over the sphere (golden-angle spiral), as columns.
inline Eigen::Matrix3Xd fibonacci_sphere(int n) {
  Eigen::Matrix3Xd out(3, n);
  const double golden = kPi * (3.0 - std::sqrt(5.0));
  for (int k = 0; k < n; ++k) {
    const double i = k + 0.5, z = 1.0 - 2.0 * i / n, r = std::sqrt(1.0 - z * z), phi = golden * i;
    out.col(k) << r * std::cos(phi), r * std::sin(phi), z;
  }
  return out;
}

//! I_d / I_min = |H|^2 / (2 T I_min) of a rate: 1 for a pure minor-axis spin (NaN at rest).
inline double dynamic_inertia_ratio(const Eigen::Matrix3d& I, double I_min, const Eigen::Vector3d& w) {
  const Eigen::Vector3d H = I * w;
  const double two_T = w.dot(H);
  return two_T > 0 ? H.squaredNorm() / two_T / I_min : std::nan("");
}

//! The torque-free motion from (quat_BN, omega_BN_B) over window_s, sampled `samples` times at
//! t = k window_s / samples (k = 0 .. samples - 1): classical RK4 with steps of at most 1 s
//! (measured at 2 deg/s: the attitude is off by ~2e-8 rad after 30 min, T keeps 1e-10).
inline void torque_free_samples(const Eigen::Matrix3d& I, const Quat& quat0_BN, const Eigen::Vector3d& omega0_BN_B,
                                double window_s, int samples, Eigen::Matrix4Xd& quat_BN,
                                Eigen::Matrix3Xd& omega_BN_B) {
  quat_BN.resize(4, samples);
  omega_BN_B.resize(3, samples);
  const Eigen::Matrix3d I_inv = I.inverse();
  const double dt = window_s / samples;
  const int sub = std::max(1, int(std::ceil(dt / 1.0)));
  const double h = dt / sub;
  Quat b = normalized(quat0_BN);
  Eigen::Vector3d w = omega0_BN_B;
  const Eigen::Vector3d L0 = Eigen::Vector3d::Zero();
  for (int k = 0; k < samples; ++k) {
    quat_BN.col(k) = b;
    omega_BN_B.col(k) = w;
    for (int j = 0; j < sub; ++j) {
      const Quat kb1 = quat_rate(b, w);
      const Eigen::Vector3d kw1 = omega_rate(I, I_inv, w, L0);
      const Quat b2 = b + 0.5 * h * kb1;
      const Eigen::Vector3d w2 = w + 0.5 * h * kw1;
      const Quat kb2 = quat_rate(b2, w2);
      const Eigen::Vector3d kw2 = omega_rate(I, I_inv, w2, L0);
      const Quat b3 = b + 0.5 * h * kb2;
      const Eigen::Vector3d w3 = w + 0.5 * h * kw2;
      const Quat kb3 = quat_rate(b3, w3);
      const Eigen::Vector3d kw3 = omega_rate(I, I_inv, w3, L0);
      const Quat b4 = b + h * kb3;
      const Eigen::Vector3d w4 = w + h * kw3;
      b += h / 6.0 * (kb1 + 2 * kb2 + 2 * kb3 + quat_rate(b4, w4));
      w += h / 6.0 * (kw1 + 2 * kw2 + 2 * kw3 + omega_rate(I, I_inv, w4, L0));
      b = normalized(b);
    }
  }
}

//! What the planner decides at one re-plan.
struct HoldPlan {
  Eigen::Vector3d hold_N_m = Eigen::Vector3d::Zero();  //!< [m] the hold point in N (from the target CM)
  double reach_W = 0;    //!< [W] the mean energy rate the map gives there (positive: T falls)
  bool stalled = false;  //!< the state was a mostly minor-axis spin (I_d / I_min <= stall_ratio)
};

//! The held guidance's planner (docs/model.md §10.5). Settings from the Scenario:
//! hold_distance_m, hold_directions, hold_stall_ratio, phi_max_V, phi_T_V.
struct HoldPlanner {
  static constexpr double kWindow_s = 1800.0;  //!< [s] torque-free window of the reach map
  static constexpr int kSamples = 45;          //!< instants of the window averaged

  HoldPlanner(const Eigen::Matrix3d& inertia_B, double distance_m, int directions, double stall_ratio,
              double phi_S_V, double phi_T_V)
      : I_(inertia_B), dirs_N_(fibonacci_sphere(directions)), d_m_(Eigen::VectorXd::Constant(1, distance_m)),
        stall_ratio_(stall_ratio), phi_S_(phi_S_V), phi_T_(phi_T_V) {
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(I_);
    I_min_ = eig.eigenvalues()[0];
    e_minor_B_ = eig.eigenvectors().col(0);
  }

  //! Whether the rate is a mostly minor-axis spin (I_d / I_min <= stall_ratio).
  bool stalled(const Eigen::Vector3d& omega_BN_B) const {
    return dynamic_inertia_ratio(I_, I_min_, omega_BN_B) <= stall_ratio_;
  }

  //! Plans on the state (quat_BN, omega_BN_B) with the control interaction (about the CM the
  //! controller believes in). A mostly minor-axis spin is aimed at by its minor-axis part: the
  //! transverse rates left are small and drained anywhere; aimed at, they are only re-excited.
  template <class Control>
  HoldPlan plan(const Control& control, const Quat& quat_BN, const Eigen::Vector3d& omega_BN_B) {
    HoldPlan p;
    Eigen::Vector3d w = omega_BN_B;
    p.stalled = stalled(w);
    if (p.stalled) w = w.dot(e_minor_B_) * e_minor_B_;
    torque_free_samples(I_, quat_BN, w, kWindow_s, kSamples, quats_, omegas_);
    const Eigen::MatrixXd reach = reach_map(control, quats_, omegas_, dirs_N_, d_m_, phi_S_, phi_T_, &deadline);
    Eigen::Index j = 0;
    p.reach_W = reach.row(0).maxCoeff(&j);
    p.hold_N_m = d_m_[0] * dirs_N_.col(j);
    return p;
  }

  PlanDeadline deadline;  //!< the run's wall budget (the event loop sets it)

 private:
  Eigen::Matrix3d I_;
  Eigen::Matrix3Xd dirs_N_;
  Eigen::VectorXd d_m_;
  double stall_ratio_, phi_S_, phi_T_, I_min_ = 0;
  Eigen::Vector3d e_minor_B_;
  Eigen::Matrix4Xd quats_;
  Eigen::Matrix3Xd omegas_;
};


//! What the orbit planner decides at one re-plan (guidance "replan").
struct OrbitPlan {
  Vector6d X_r_m = Vector6d::Zero();  //!< [m] the natural orbit's LROE (eq 12, time origin t = 0)
  double reach_W = -std::numeric_limits<double>::infinity();  //!< [W] its mean reach over one orbit
  double min_separation_m = 0, max_separation_m = 0;          //!< [m] over the sampled orbit
  bool impulse = false;                     //!< the servicer's velocity jumps to v_new_H_m_s
  Eigen::Vector3d v_new_H_m_s = Eigen::Vector3d::Zero();      //!< [m/s] velocity after the impulse
  double dv_m_s = 0;                        //!< [m/s] |the impulse|
};

//! The re-planned natural orbit's planner (guidance "replan", docs/model.md §10.4): drift-free
//! natural CW orbits (x_off = 0) chosen for their mean reach over one orbit. At the first plan
//! (t = 0, the servicer not yet placed) the best orbit scaled to come no closer than
//! 1.02 x the keep-out; at every later re-plan one impulse onto the best orbit through the
//! servicer's current position that stays >= 1.01 x the keep-out over its whole orbit (passively
//! safe: without further impulses it never enters the keep-out). The objective: a reach map
//! (reach.hpp) at distances d0 (1, 1.5, 2.25, 3.375) on a Fibonacci grid in N, linear in log
//! distance between them at the nearest direction, d0's value below d0, falling as 1/d^4 beyond
//! the last, averaged over the orbit's samples. Random candidates, then a shrinking local
//! search; the random stream is seeded per plan, so a run is reproducible.
class OrbitPlanner {
 public:
  static constexpr double kWindow_s = 1800.0;  //!< [s] torque-free window of the reach maps
  OrbitPlanner(const Eigen::Matrix3d& inertia_B, double n_rad_s, double keep_out_m, double phi_S_V, double phi_T_V)
      : I_(inertia_B), n_(n_rad_s), keep_out_m_(keep_out_m), phi_S_(phi_S_V), phi_T_(phi_T_V) {}

  //! The first plan, from the spin state (quat_BN, omega_BN_B) at t = 0: 160 directions,
  //! 4000 random LROE directions then 40 rounds of 64 local trials, 72 samples per orbit.
  template <class Control>
  OrbitPlan first(const Control& control, const Quat& quat_BN, const Eigen::Vector3d& omega_BN_B, uint64_t seed) {
    const double d0 = 1.02 * keep_out_m_;
    setup(control, quat_BN, omega_BN_B, d0, 160, 72, 60, 0.0);
    Rng rng(seed);
    const int candidates = 4000;
    auto scaled = [&](const Eigen::Matrix<double, 5, 1>& u, Vector6d& X, Eval& e) {
      X << u[0], u[1], 0.0, u[2], u[3], u[4];
      e = eval(X);
      if (!(e.dmin > 0)) return e.J = -std::numeric_limits<double>::infinity(), void();
      X *= d0 / e.dmin;
      e = eval(X);
    };
    Eigen::Matrix<double, 5, 1> u, best_u;
    Vector6d X;
    Eval e, best{};
    best.J = -std::numeric_limits<double>::infinity();
    for (int c = 0; c < candidates; ++c) {
      if ((c & 255) == 0) deadline.check();
      for (int i = 0; i < 5; ++i) u[i] = rng.normal();
      scaled(u, X, e);
      if (e.J > best.J) best = e, best_u = u;
    }
    // No finite objective (a reach map of NaN from a broken control model): no orbit to fly.
    if (!(best.J > -std::numeric_limits<double>::infinity()))
      throw NumericalError("guidance 'replan': no candidate orbit has a finite mean reach at t = 0");
    double step = 0.3;
    for (int round = 0; round < 40; ++round) {
      deadline.check();
      bool better = false;
      Eigen::Matrix<double, 5, 1> round_u = best_u;
      Eval round_best = best;
      const double scale = step * best_u.norm();
      for (int k = 0; k < 64; ++k) {
        for (int i = 0; i < 5; ++i) u[i] = best_u[i] + scale * rng.normal();
        scaled(u, X, e);
        if (e.J > round_best.J) round_best = e, round_u = u, better = true;
      }
      if (better)
        best = round_best, best_u = round_u;
      else
        step *= 0.7;
    }
    OrbitPlan p;
    scaled(best_u, p.X_r_m, e);
    p.reach_W = e.J, p.min_separation_m = e.dmin, p.max_separation_m = e.dmax;
    return p;
  }

  //! A re-plan at t [s] with the servicer at (r_H_m, v_H_m_s): 120 directions, the current
  //! orbit without its drift and 3000 random velocities (v_x, -2 n x, v_z) within
  //! +-2 n max(|r|, keep) of zero, then 25 rounds of 48 local trials, 144 samples per orbit.
  //! No candidate safe (not even the current orbit's): the orbit is kept (impulse = false).
  template <class Control>
  OrbitPlan impulse(const Control& control, const Quat& quat_BN, const Eigen::Vector3d& omega_BN_B, double t,
                    const Eigen::Vector3d& r_H_m, const Eigen::Vector3d& v_H_m_s, uint64_t seed) {
    const double keep = 1.01 * keep_out_m_;
    setup(control, quat_BN, omega_BN_B, keep_out_m_, 120, 144, 45, t);
    Rng rng(seed);
    const CosSin cs = cos_sin(n_ * t);
    const double scale = n_ * std::max(r_H_m.norm(), keep) * 2.0, vy = -2 * n_ * r_H_m.x();
    auto orbit = [&](const Eigen::Vector3d& v) { return rv_to_lroe(r_H_m, v, n_, cs.c, cs.s, t); };
    Eigen::Vector3d v(v_H_m_s.x(), vy, v_H_m_s.z()), best_v = v;
    Eval best{};
    best.J = -std::numeric_limits<double>::infinity();
    bool any = false;
    for (int c = 0; c <= 3000; ++c) {
      if ((c & 255) == 0) deadline.check();
      if (c > 0) v = {rng.uniform(-scale, scale), vy, rng.uniform(-scale, scale)};
      const Eval e = eval(orbit(v));
      if (e.dmin >= keep && (!any || e.J > best.J)) best = e, best_v = v, any = true;
    }
    OrbitPlan p;
    if (!any) {  // not even the current orbit: keep it (the feedback holds it)
      const Eval e = eval(rv_to_lroe(r_H_m, v_H_m_s, n_, cs.c, cs.s, t));
      p.X_r_m = rv_to_lroe(r_H_m, v_H_m_s, n_, cs.c, cs.s, t);
      p.min_separation_m = e.dmin, p.max_separation_m = e.dmax;
      return p;
    }
    double step = 0.2 * scale;
    for (int round = 0; round < 25; ++round) {
      deadline.check();
      bool better = false;
      Eigen::Vector3d round_v = best_v;
      Eval round_best = best;
      for (int k = 0; k < 48; ++k) {
        v = {best_v.x() + step * rng.normal(), vy, best_v.z() + step * rng.normal()};
        const Eval e = eval(orbit(v));
        if (e.dmin >= keep && e.J > round_best.J) round_best = e, round_v = v, better = true;
      }
      if (better)
        best = round_best, best_v = round_v;
      else
        step *= 0.7;
    }
    p.X_r_m = orbit(best_v);
    p.reach_W = best.J, p.min_separation_m = best.dmin, p.max_separation_m = best.dmax;
    p.impulse = true;
    p.v_new_H_m_s = best_v;
    p.dv_m_s = (best_v - v_H_m_s).norm();
    return p;
  }

  PlanDeadline deadline;  //!< the run's wall budget (the event loop sets it)

 private:
  //! A reproducible stream: mt19937_64 with its own uniform and Box-Muller normal (the
  //! standard library's distributions are implementation-defined).
  struct Rng {
    explicit Rng(uint64_t seed) : g(seed) {}
    double uniform01() { return double(g() >> 11) * 0x1.0p-53; }
    double uniform(double a, double b) { return a + (b - a) * uniform01(); }
    double normal() {
      if (spare_) return spare_ = false, z1_;
      double u1 = uniform01();
      while (u1 <= 0) u1 = uniform01();
      const double u2 = uniform01(), r = std::sqrt(-2.0 * std::log(u1)), a = 2 * kPi * u2;
      z1_ = r * std::sin(a), spare_ = true;
      return r * std::cos(a);
    }
    std::mt19937_64 g;
    bool spare_ = false;
    double z1_ = 0;
  };
  struct Eval {
    double J = 0, dmin = 0, dmax = 0;
  };
  static constexpr double kFactors[4] = {1.0, 1.5, 2.25, 3.375};

  template <class Control>
  void setup(const Control& control, const Quat& quat_BN, const Eigen::Vector3d& omega_BN_B, double d0,
             int directions, int samples, int map_samples, double t0) {
    d0_ = d0;
    grid_N_ = fibonacci_sphere(directions);
    torque_free_samples(I_, quat_BN, omega_BN_B, kWindow_s, map_samples, quats_, omegas_);
    Eigen::VectorXd d(4);
    for (int a = 0; a < 4; ++a) d[a] = d0 * kFactors[a];
    R_ = reach_map(control, quats_, omegas_, grid_N_, d, phi_S_, phi_T_, &deadline);
    M_.resize(samples);
    NH_.resize(samples);
    const double period = 2 * kPi / n_;
    for (int j = 0; j < samples; ++j) {
      const double tj = t0 + j * period / samples;
      const CosSin cs = cos_sin(n_ * tj);
      // r_H(tj) = M_j X (eq 12)
      Eigen::Matrix<double, 3, 6>& M = M_[j];
      M.setZero();
      M(0, 0) = cs.c, M(0, 1) = -cs.s, M(0, 2) = 1.0;
      M(1, 0) = -2 * cs.s, M(1, 1) = -2 * cs.c, M(1, 2) = -1.5 * n_ * tj, M(1, 3) = 1.0;
      M(2, 4) = cs.c, M(2, 5) = -cs.s;
      NH_[j] = dcm_NH(cs);
    }
  }

  Eval eval(const Vector6d& X) const {
    Eval e;
    e.dmin = std::numeric_limits<double>::infinity();
    const double last = 3.0, log15 = std::log(1.5), d_last = d0_ * kFactors[3];
    for (size_t j = 0; j < M_.size(); ++j) {
      const Eigen::Vector3d r = M_[j] * X;
      const double d = r.norm();
      e.dmin = std::min(e.dmin, d), e.dmax = std::max(e.dmax, d);
      const Eigen::Vector3d u = NH_[j] * r / std::max(d, 1e-300);
      Eigen::Index k = 0;
      (grid_N_.transpose() * u).maxCoeff(&k);  // the nearest grid direction
      const double x = std::log(std::max(d, d0_) / d0_) / log15;
      double val;
      if (x > last) {
        val = R_(3, k) * std::pow(d_last / std::max(d, d_last), 4);
      } else {
        const int lo = int(std::floor(std::min(x, last - 1e-9)));
        const double f = std::min(x - lo, 1.0);
        val = (1 - f) * R_(lo, k) + f * R_(lo + 1, k);
      }
      e.J += val;
    }
    e.J /= double(M_.size());
    return e;
  }

  Eigen::Matrix3d I_;
  double n_, keep_out_m_, phi_S_, phi_T_, d0_ = 1;
  Eigen::Matrix3Xd grid_N_;
  Eigen::MatrixXd R_;
  std::vector<Eigen::Matrix<double, 3, 6>> M_;
  std::vector<Eigen::Matrix3d> NH_;
  Eigen::Matrix4Xd quats_;
  Eigen::Matrix3Xd omegas_;
};

}  // namespace touchless
