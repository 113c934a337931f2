// SPDX-License-Identifier: BSD-3-Clause
// The Lawson-Dormand-Prince 5(4) integrator (integrator.hpp, docs/model.md §8).
//
// The translational state x = (r, v) is integrated as its deviation d = x - x_ref(t) from the
// unforced motion (the reference orbit, DetumbleModel::reference_motion), about which the
// dynamics is linear: d' = L d + N(t, y). L is the translational Jacobian (CW plus the LROE
// feedback, eqs (12)-(17), stiff at about -11 1/s), frozen at t_ref and refreshed every
// kRefresh_s of simulated time; N is the rest (the electrostatic residual a_es - a_ff, the
// slow drift of L), small and non-stiff. (Without the shift the feedback's large affine term
// P K X_r would sit in N, where Lawson's method loses its order: measured, 0.25 s steps.) The Dormand-Prince pair is applied in Lawson's direct form,
//   Y_i = E(c_i h) y_n + h sum_j a_ij E((c_i - c_j) h) K_j,   K_j = N(t_n + c_j h, Y_j),
// with E(tau) = exp(tau L) acting on (r, v) only, so the translational part is exact for the
// linear block and the step is set by the attitude's accuracy, not by the feedback's
// stability limit. All c_i are multiples of 1/90: the 13 distinct exponentials are powers of
// exp(h L / 90), cached per step size (steps are quantised to 2^(k/8) so that consecutive
// steps share them; the dwell length is one fixed size in the sliding phase).
#include <Eigen/LU>
#include <array>
#include <cmath>
#include <limits>

#include "touchless/integrator.hpp"

namespace touchless {
namespace sim {
namespace {

using Mat6 = Eigen::Matrix<double, 6, 6>;
using Vec6 = Eigen::Matrix<double, 6, 1>;

constexpr int kStages = 7;
constexpr int kT = Idx::r;  // first translational index; (r, v) are kT .. kT + 5
constexpr double kRefresh_s = 60.0;  // [s] L is re-frozen this often (its drift, ~n|L|, goes into N)

// Dormand-Prince 5(4): nodes in units of 1/90, the tableau (row 7 = b, FSAL), e = b - b_hat.
constexpr int kC90[kStages] = {0, 18, 27, 72, 80, 90, 90};
constexpr double kA[kStages][kStages] = {
    {0, 0, 0, 0, 0, 0, 0},
    {1.0 / 5, 0, 0, 0, 0, 0, 0},
    {3.0 / 40, 9.0 / 40, 0, 0, 0, 0, 0},
    {44.0 / 45, -56.0 / 15, 32.0 / 9, 0, 0, 0, 0},
    {19372.0 / 6561, -25360.0 / 2187, 64448.0 / 6561, -212.0 / 729, 0, 0, 0},
    {9017.0 / 3168, -355.0 / 33, 46732.0 / 5247, 49.0 / 176, -5103.0 / 18656, 0, 0},
    {35.0 / 384, 0, 500.0 / 1113, 125.0 / 192, -2187.0 / 6784, 11.0 / 84, 0}};
// Shampine's continuous extension of order 4 (the d_i of Hairer's DOPRI5).
constexpr double kD[kStages] = {-12715105075.0 / 11282082432, 0, 87487479700.0 / 32700410799,
                                -10690763975.0 / 1880347072, 701980252875.0 / 199316789632,
                                -1453857185.0 / 822651844, 69997945.0 / 29380423};
constexpr double kE[kStages] = {71.0 / 57600, 0, -71.0 / 16695, 71.0 / 1920, -17253.0 / 339200, 22.0 / 525, -1.0 / 40};

//! exp(A) for a 6x6 matrix: scaling and squaring with the [6/6] Pade approximant (its error
//! at |A| <= 1/2 is below 1e-16). Fixed size: no heap.
Mat6 expm6(const Mat6& A0) {
  const double norm = A0.cwiseAbs().rowwise().sum().maxCoeff();
  int s = 0;
  if (norm > 0.5) s = std::max(0, int(std::ceil(std::log2(norm / 0.5))));
  const Mat6 A = A0 / std::ldexp(1.0, s);
  const Mat6 I = Mat6::Identity(), A2 = A * A, A4 = A2 * A2, A6 = A4 * A2;
  constexpr double c1 = 1.0 / 2, c2 = 5.0 / 44, c3 = 1.0 / 66, c4 = 1.0 / 792, c5 = 1.0 / 15840, c6 = 1.0 / 665280;
  const Mat6 U = A * (c1 * I + c3 * A2 + c5 * A4);
  const Mat6 V = I + c2 * A2 + c4 * A4 + c6 * A6;
  Mat6 E = Eigen::PartialPivLU<Mat6>(V - U).solve(V + U);
  for (int k = 0; k < s; ++k) E = E * E;
  return E;
}

//! The offsets k (in units of h/90) whose exp(k h L / 90) a step needs: the stage nodes c_i
//! (acting on d0) and the differences c_i - c_j of nonzero a_ij and of the b/error rows.
constexpr std::array<bool, 91> needed_offsets() {
  std::array<bool, 91> need{};
  for (int i = 1; i < kStages; ++i) {
    need[kC90[i]] = true;
    for (int j = 0; j < i; ++j)
      if (kA[i][j] != 0) need[kC90[i] - kC90[j]] = true;
  }
  for (int j = 0; j < kStages; ++j)
    if (kE[j] != 0) need[90 - kC90[j]] = true;
  need[0] = false;  // the identity is never multiplied
  return need;
}

//! An addition chain over the needed offsets: E[k] = E[a] E[b], in order, from E[1]. 15
//! products where binary powers take 35 (6 squarings and 29 products).
struct ChainLink {
  int k, a, b;
};
constexpr ChainLink kChain[] = {{2, 1, 1},    {4, 2, 2},    {8, 4, 4},    {9, 8, 1},    {10, 9, 1},
                                {18, 9, 9},   {27, 18, 9},  {45, 27, 18}, {53, 45, 8},  {54, 27, 27},
                                {62, 54, 8},  {63, 54, 9},  {72, 63, 9},  {80, 72, 8},  {90, 80, 10}};

//! True when the chain is well ordered and yields every needed offset (checked at compile time).
constexpr bool chain_covers_needed() {
  std::array<bool, 91> have{};
  have[1] = true;
  for (const ChainLink& l : kChain) {
    if (l.a + l.b != l.k || !have[l.a] || !have[l.b]) return false;
    have[l.k] = true;
  }
  const std::array<bool, 91> need = needed_offsets();
  for (int k = 0; k < 91; ++k)
    if (need[k] && !have[k]) return false;
  return true;
}
static_assert(chain_covers_needed(), "the exponential chain misses an offset the tableau needs");

//! The exponentials exp(k h L / 90) a step of size h needs (only the needed k are set).
struct ExpSet {
  double h = std::numeric_limits<double>::quiet_NaN();
  long version = -1;
  std::array<Mat6, 91> E;
  void compute(double h_, long version_, const Mat6& L) {
    h = h_, version = version_;
    E[0].setIdentity();
    E[1] = expm6(L * (h / 90.0));
    for (const ChainLink& l : kChain) E[l.k].noalias() = E[l.a] * E[l.b];
  }
};

class LawsonDp5 final : public Integrator {
 public:
  LawsonDp5(const Scenario& s, Callbacks* cb, const State& y0, bool roots)
      : cb_(cb), roots_(roots), full_(active_state_size(s) == Idx::size), rtol_(s.rtol * tolerance_factor(s)),
        max_step_(s.max_step_s > 0 ? s.max_step_s : 1e30), atol_(state_atol(s)) {
    restart_state(0.0, y0);
  }
  void set_event_time(double t) override { stop_ = std::isfinite(t) ? t : std::numeric_limits<double>::infinity(); }
  Advance advance(double tout, State& y, double& t, int& flag) override {
    flag = 0;
    try {
      return advance_impl(tout, y, t, flag);
    } catch (...) {
      cb_->error = std::current_exception();
      flag = kRhsFail;
      y = y_, t = t_;
      return Advance::Failed;
    }
  }
  void restart(double t, State& y) override {
    y.segment<4>(Idx::quat).normalize();
    restart_state(t, y);  // the right-hand side jumped: f_ is stale; the step size is kept
  }
  void limit_next_step(double h) override {
    if (h > 0 && (!(h_ > 0) || h < h_)) h_ = quantize(h);
  }
  bool quiet_point(double, const State&) override { return false; }
  //! The dense output is kept at switches: its order-4 error is of the size of the step's
  //! local error. (A full-order DP5 step from the step's start to the switch was measured:
  //! T at 24 h and 120 h of every preset unchanged within the tests' resolution, 1e-6
  //! relative, for 60% more right-hand sides on fig8 over 240 h.)
  void exact_state(double, State&) override {}
  void add_stats(RunStats& s) const override {
    s.steps += steps_;
    s.rhs_evals += rhs_;
    s.err_test_fails += fails_;
    s.root_evals += g_evals_;
    s.jac_evals += lin_refreshes_;
    s.lin_setups += exp_setups_;
  }
  long steps() const override { return steps_; }
  std::string failure(int flag, const std::string& why) const override {
    const char* name = flag == kRhsFail ? "RHS_FAIL" : flag == kTooSmall ? "STEP_TOO_SMALL" : "UNKNOWN";
    return std::string(name) + " (flag " + std::to_string(flag) + ")" + (why.empty() ? "" : ": " + why);
  }
  const char* name() const override { return "lawson-dp5"; }

 private:
  static constexpr int kRhsFail = -8, kTooSmall = -3;

  void restart_state(double t, const State& y) {
    t_ = t, y_ = y;
    t_ret_ = t, y_ret_ = y;
    f_valid_ = false;
    g_valid_ = false;
    have_step_ = false;
    root_pending_ = false;
  }
  void rhs(double t, const State& y, State& f) {
    cb_->f_full(t, y, f);
    ++rhs_;
  }
  void refresh_L(double t) {
    cb_->jac_full(t, y_, J_);
    L_ = J_.block<6, 6>(kT, kT);
    t_ref_ = t;
    ++version_;
    ++lin_refreshes_;
  }
  const ExpSet& exps(double h) {
    for (auto& c : cache_)
      if (c.h == h && c.version == version_) return c;
    ExpSet& c = cache_[next_slot_];
    next_slot_ = (next_slot_ + 1) % int(cache_.size());
    c.compute(h, version_, L_);
    ++exp_setups_;
    return c;
  }
  double wrms(const State& e, const State& a, const State& b) const {
    const State w = (rtol_ * a.cwiseAbs().cwiseMax(b.cwiseAbs()) + atol_).cwiseInverse();
    // Without the target's orbit the norm is the 14-state engine's, to the bit.
    if (!full_) return std::sqrt((e.head<Idx::core>().cwiseProduct(w.head<Idx::core>())).squaredNorm() / double(Idx::core));
    return std::sqrt((e.cwiseProduct(w)).squaredNorm() / double(Idx::size));
  }
  static double quantize(double h) { return std::exp2(std::floor(8.0 * std::log2(h)) / 8.0); }
  //! y += a x over the active entries (without the target's orbit block its six stay zero:
  //! the step's vector work is the 14-state engine's, measured 4 % of fig8's run otherwise).
  void axpy(State& y, double a, const State& x) const {
    if (full_)
      y += a * x;
    else
      y.head<Idx::core>() += a * x.head<Idx::core>();
  }

  //! One Lawson-DP5 attempt of size h from (t_, y_) with f_ = f(t_, y_): stage values and
  //! derivatives in K_ (N on (r, v), f elsewhere), the result in y1_, f1_; returns the error norm.
  double attempt(double h) {
    const ExpSet& X = exps(h);
    Vec6 xr, xr_dot;
    cb_->reference_motion(t_, xr, xr_dot);
    const Vec6 d0 = y_.segment<6>(kT) - xr;
    F_[0] = f_;
    N_[0] = f_.segment<6>(kT) - xr_dot - L_ * d0;
    State Y;
    for (int i = 1; i < kStages; ++i) {
      Y = y_;
      Vec6 x = X.E[kC90[i]] * d0;
      for (int j = 0; j < i; ++j) {
        if (kA[i][j] == 0) continue;
        const double ha = h * kA[i][j];
        axpy(Y, ha, F_[j]);  // non-translational parts; (r, v) are overwritten below
        const int k = kC90[i] - kC90[j];
        x += ha * (k == 0 ? N_[j] : Vec6(X.E[k] * N_[j]));
      }
      const double ti = kC90[i] == 90 ? t_end_ : t_ + h * kC90[i] / 90.0;
      cb_->reference_motion(ti, xr, xr_dot);
      Y.segment<6>(kT) = xr + x;
      rhs(ti, Y, F_[i]);
      N_[i] = F_[i].segment<6>(kT) - xr_dot - L_ * x;
    }
    y1_ = Y;  // FSAL: stage 7 is the solution
    f1_ = F_[kStages - 1];
    State e = State::Zero();
    Vec6 ex = Vec6::Zero();
    for (int j = 0; j < kStages; ++j) {
      if (kE[j] == 0) continue;
      axpy(e, h * kE[j], F_[j]);
      const int k = 90 - kC90[j];
      ex += (h * kE[j]) * (k == 0 ? N_[j] : Vec6(X.E[k] * N_[j]));
    }
    e.segment<6>(kT) = ex;
    return wrms(e, y_, y1_);
  }

  //! One accepted step; false if the step size underflowed.
  bool step(int& flag) {
    if (!f_valid_) {
      rhs(t_, y_, f_);
      f_valid_ = true;
    }
    if (!(std::abs(t_ - t_ref_) < kRefresh_s) || version_ < 0) refresh_L(t_);
    if (!(h_ > 0)) h_ = initial_step();
    for (;;) {
      const double h = std::min(h_, max_step_);
      t_end_ = t_ + h;
      const double err = attempt(h);
      if (err <= 1.0) {
        t0_ = t_, y0_ = y_, f0_ = f_;
        t_ = t_end_;
        y_ = y1_, f_ = f1_;
        ++steps_;
        have_step_ = true;
        const double fac = err > 0 ? std::min(5.0, 0.9 * std::pow(err, -0.2)) : 5.0;
        h_ = quantize(h * fac);
        return true;
      }
      ++fails_;
      const double fac = std::isfinite(err) ? std::max(0.2, 0.9 * std::pow(err, -0.2)) : 0.2;
      h_ = quantize(h * fac);
      // Written to be false for a NaN step too (a state out of the double range gives one:
      // the loop never ended, found by fuzz_simulate).
      if (!(h_ >= 1e-12 * std::max(1.0, std::abs(t_)))) {
        flag = kTooSmall;
        return false;
      }
    }
  }
  double initial_step() const {
    const State w = (rtol_ * y_.cwiseAbs() + atol_).cwiseInverse();
    const double d0 = full_ ? y_.cwiseProduct(w).norm() : y_.head<Idx::core>().cwiseProduct(w.head<Idx::core>()).norm();
    const double d1 = full_ ? f_.cwiseProduct(w).norm() : f_.head<Idx::core>().cwiseProduct(w.head<Idx::core>()).norm();
    double h = (d0 > 1e-5 && d1 > 1e-5) ? 0.01 * d0 / d1 : 1e-3;
    if (!(h > 0 && std::isfinite(h))) h = 1e-3;  // a non-finite state: the first attempt fails cleanly
    return quantize(std::min(h, std::min(max_step_, 1.0)));
  }
  //! The last step's dense output at t in [t0_, t_]: DOPRI5's order-4 extension for the
  //! attitude and Delta-V, the cubic Hermite one for (r, v) (their stages are Lawson's).
  State interpolate(double t) const {
    if (full_) return interpolate_n<Idx::size>(t);
    State y = State::Zero();  // the target's orbit block stays zero
    y.head<Idx::core>() = interpolate_n<Idx::core>(t);
    return y;
  }
  template <int N>
  Eigen::Matrix<double, N, 1> interpolate_n(double t) const {
    using V = Eigen::Matrix<double, N, 1>;
    const double h = t_ - t0_, th = (t - t0_) / h;
    const V y0 = y0_.head<N>(), yd = y_.head<N>() - y0, bs = h * f0_.head<N>() - yd, r4 = yd - h * f_.head<N>() - bs;
    V r5 = V::Zero();
    for (int i = 0; i < kStages; ++i)
      if (kD[i] != 0) r5 += (h * kD[i]) * F_[i].template head<N>();
    r5.template segment<6>(kT).setZero();
    return y0 + th * (yd + (1 - th) * (bs + th * (r4 + (1 - th) * r5)));
  }
  double g(double t, const State& y) {
    ++g_evals_;
    return cb_->root(t, y);
  }

  // Events are soft: the method steps over them and returns the dense output there (the
  // right-hand side is unchanged at an event unless the loop then restarts it).
  Advance advance_impl(double tout, State& y, double& t, int& flag) {
    const double target = std::min(tout, stop_);
    const double eps = 1e-12 * std::max(1.0, std::abs(target));
    if (root_pending_) {  // found beyond an earlier target: returned once it is reached
      if (t_root_ <= target + eps) return root_return(y, t);
    } else if (roots_ && !g_valid_) {
      // The loop may have changed the masking at the last event: the bracket starts there,
      // and the part of the last step beyond it is searched first.
      t_g_ = t_ret_, g_ = g(t_ret_, y_ret_);
      g_valid_ = true;
      if (t_ > t_g_) {
        const double g1 = g(t_, y_);
        if (g_ > 0 && g1 <= 0 && locate_root(g1, target)) return root_return(y, t);
        t_g_ = t_, g_ = g1;
      }
    }
    while (t_ < target - eps && !root_pending_) {
      if (!step(flag)) {
        y = y_, t = t_;
        return Advance::Failed;
      }
      if (roots_) {
        const double g1 = g(t_, y_);
        if (g_ > 0 && g1 <= 0 && locate_root(g1, target)) return root_return(y, t);
        t_g_ = t_, g_ = g1;
      }
    }
    t_ret_ = target;
    y_ret_ = (have_step_ && target < t_ - eps) ? interpolate(target) : y_;
    y = y_ret_, t = target;
    if (stop_ <= tout + eps) {
      g_valid_ = root_pending_;  // (a pending root was found unmasked: nothing to recompute)
      return Advance::Stopped;
    }
    return Advance::Reached;
  }

  Advance root_return(State& y, double& t) {
    root_pending_ = false;
    t_ret_ = t_root_, y_ret_ = y_root_;
    y = y_root_, t = t_root_;
    g_valid_ = false;
    return Advance::Root;  // the loop makes the state exact (exact_state) and restarts
  }

  //! The switching function fell through zero in the last step: the root on the dense
  //! output (Illinois) into t_root_, y_root_. Returns true if it is not past target; else it
  //! stays pending until the loop asks for a time at or past it (as CVODE's roots do).
  bool locate_root(double g1, double target) {
    double ta = std::max(t0_, t_g_), ga = g_, tb = t_, gb = g1;
    const double ttol = 1e-12 * std::max(1.0, std::abs(t_)) + 1e-9 * (t_ - t0_);
    State yb = y_;
    int side = 0;  // Illinois: halve the retained end's value when it is kept twice
    double t_prev = std::numeric_limits<double>::quiet_NaN();
    for (int it = 0; it < 60 && tb - ta > ttol; ++it) {
      double tm = tb - gb * (tb - ta) / (gb - ga);
      if (!(tm > ta && tm < tb)) tm = 0.5 * (ta + tb);
      const State ym = interpolate(tm);
      const double gm = g(tm, ym);
      const bool converged = std::abs(tm - t_prev) < ttol;  // successive estimates agree
      t_prev = tm;
      if (gm <= 0) {
        tb = tm, gb = gm, yb = ym;
        if (converged) break;  // the upper end (g <= 0) is at the converged estimate
        if (side == -1) ga *= 0.5;
        side = -1;
      } else {
        ta = tm, ga = gm;
        if (side == 1) gb *= 0.5;
        side = 1;
      }
    }
    t_root_ = tb, y_root_ = yb;  // the upper bound: g <= 0 there
    root_pending_ = true;
    return tb <= target + 1e-12 * std::max(1.0, std::abs(target));
  }

  Callbacks* cb_;
  bool roots_;
  bool full_;  // the target's orbit block is integrated (Scenario::target_orbit)
  double rtol_, max_step_;
  State atol_;
  double t_ = 0, t0_ = 0, t_end_ = 0, t_ref_ = 0, h_ = 0, g_ = 1, t_g_ = 0, t_ret_ = 0;
  double stop_ = std::numeric_limits<double>::infinity();
  State y_, f_, y0_, f0_, y1_, f1_, y_ret_;
  std::array<State, kStages> F_;
  std::array<Vec6, kStages> N_;
  StateJac J_;
  Mat6 L_ = Mat6::Zero();
  long version_ = -1;
  std::array<ExpSet, 4> cache_;
  int next_slot_ = 0;
  bool f_valid_ = false, g_valid_ = false, have_step_ = false, root_pending_ = false;
  double t_root_ = 0;
  State y_root_;
  long steps_ = 0, rhs_ = 0, fails_ = 0, g_evals_ = 0, lin_refreshes_ = 0, exp_setups_ = 0;
};

}  // namespace

std::unique_ptr<Integrator> make_lawson_dp5(const Scenario& s, Callbacks* cb, const State& y0, bool roots) {
  return std::make_unique<LawsonDp5>(s, cb, y0, roots);
}

}  // namespace sim
}  // namespace touchless
