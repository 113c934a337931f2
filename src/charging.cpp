// SPDX-License-Identifier: BSD-3-Clause
// Charging dynamics: current laws, implicit propagation, equilibria (docs/charging.md).
#include "touchless/charging.hpp"
#include "touchless/mass.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>

namespace touchless::charging {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kSqrtPi = 1.7724538509055160273;

void require_in_unit(const std::string& field, double v) {
  if (!std::isfinite(v) || v < 0.0 || v > 1.0) detail::fail(field, v, "must be in [0, 1]");
}

//! Mean thermal speed sqrt(8 q T / (pi m)) [m/s] of a species at T [eV].
double mean_speed_m_s(double T_eV, double mass_kg) {
  return std::sqrt(8.0 * kElementaryCharge_C * T_eV / (mass_kg * kPi));
}

//! Gate 1 - exp(-x/scale) for x > 0, else 0: the fraction of a soft-cut-off stream that passes.
double soft_gate(double x_V, double scale_V) { return x_V > 0.0 ? -std::expm1(-x_V / scale_V) : 0.0; }

}  // namespace

void validate(const Plasma& p, const std::string& n) {
  detail::require_nonnegative(n + ".n_e_m3", p.n_e_m3);
  detail::require_positive(n + ".T_e_eV", p.T_e_eV);
  detail::require_nonnegative(n + ".n_i_m3", p.n_i_m3);
  detail::require_positive(n + ".T_i_eV", p.T_i_eV);
  detail::require_nonnegative(n + ".ion_bulk_speed_m_s", p.ion_bulk_speed_m_s);
  detail::require_nonnegative(n + ".photo_current_A_m2", p.photo_current_A_m2);
  detail::require_positive(n + ".T_photo_eV", p.T_photo_eV);
}

void validate(const Craft& c, const std::string& n) {
  detail::require_positive(n + ".capacitance_F", c.capacitance_F);
  detail::require_nonnegative(n + ".area_m2", c.area_m2);
  detail::require_nonnegative(n + ".sunlit_area_m2", c.sunlit_area_m2);
  if (c.sunlit_area_m2 > c.area_m2)
    detail::fail(n + ".sunlit_area_m2", c.sunlit_area_m2,
                 "must not exceed area_m2 = " + detail::to_str(c.area_m2));
  detail::require_nonnegative(n + ".speed_m_s", c.speed_m_s);
}

void validate(const Beam& b, const std::string& n) {
  detail::require_nonnegative(n + ".energy_eV", b.energy_eV);
  detail::require_nonnegative(n + ".current_A", b.current_A);
  require_in_unit(n + ".alpha", b.alpha);
}

void validate(const Emitter& e, const std::string& n) {
  detail::require_finite(n + ".current_A", e.current_A);
  detail::require_nonnegative(n + ".energy_eV", e.energy_eV);
}

void validate(const Tracking& k, const std::string& n) {
  detail::require_finite(n + ".phi_S_cmd_V", k.phi_S_cmd_V);
  detail::require_finite(n + ".phi_T_cmd_V", k.phi_T_cmd_V);
  detail::require_nonnegative(n + ".beam_energy_eV", k.beam_energy_eV);
  detail::require_nonnegative(n + ".beam_current_max_A", k.beam_current_max_A);
  detail::require_nonnegative(n + ".emitter_current_max_A", k.emitter_current_max_A);
  detail::require_positive(n + ".tau_s", k.tau_s);
}

void validate(const System& sys) {
  validate(sys.plasma, "plasma");
  validate(sys.servicer, "servicer");
  validate(sys.target, "target");
  validate(sys.beam, "beam");
  validate(sys.emitter, "emitter");
  validate(sys.tracking, "tracking");
  detail::require_positive("laws.beam_cutoff_scale_V", sys.laws.beam_cutoff_scale_V);
  detail::require_finite_vec("C_F", sys.C_F);
  if (!sys.C_F.isZero(0.0)) {
    // A capacitance matrix is symmetric positive definite (and has C_ST <= 0).
    if (!(sys.C_F(0, 0) > 0) || !(sys.C_F(1, 1) > 0) || !(sys.C_F.determinant() > 0))
      detail::fail("C_F.determinant", sys.C_F.determinant(), "capacitance matrix must be positive definite");
  }
}

double plasma_electron_current_A(const Plasma& p, double area_m2, double phi_V) {
  const double I0 = 0.25 * area_m2 * kElementaryCharge_C * p.n_e_m3 * mean_speed_m_s(p.T_e_eV, kElectronMass_kg);
  // Repelled (Boltzmann) below zero, OML attraction of a sphere above.
  return phi_V <= 0.0 ? -I0 * std::exp(phi_V / p.T_e_eV) : -I0 * (1.0 + phi_V / p.T_e_eV);
}

double plasma_ion_current_A(const Plasma& p, const Craft& c, double phi_V, IonLaw law) {
  const double u = std::abs(c.speed_m_s - p.ion_bulk_speed_m_s);  // reference: a difference of speeds
  if (law == IonLaw::Reference) {
    const double w = mean_speed_m_s(p.T_i_eV, kProtonMass_kg);
    if (w >= u) {
      const double I0 = 0.25 * c.area_m2 * kElementaryCharge_C * p.n_i_m3 * w;
      return phi_V <= 0.0 ? I0 * (1.0 - phi_V / p.T_i_eV) : I0 * std::exp(-phi_V / p.T_i_eV);
    }
    return c.sunlit_area_m2 * kElementaryCharge_C * p.n_i_m3 * u;  // REFERENCE: sunlit area, no phi
  }
  // FIX (docs/charging.md §2): flux of a drifting Maxwellian onto a sphere of area A,
  //   I0 = A/4 q n v_t [(s + 1/(2s)) erf(s) + exp(-s^2)/sqrt(pi)],  v_t = sqrt(2 q T/m), s = u/v_t,
  // continuous from the thermal limit (A/4 q n w) to the ram limit (A/4 q n u); the potential
  // acts through the effective energy T + m u^2/(2q) (OML of a thermal and of a cold beam).
  const double vt = std::sqrt(2.0 * kElementaryCharge_C * p.T_i_eV / kProtonMass_kg);
  const double s = u / vt;
  const double f = s < 1e-4 ? 2.0 / kSqrtPi * (1.0 + s * s / 3.0)
                            : (s + 0.5 / s) * std::erf(s) + std::exp(-s * s) / kSqrtPi;
  const double I0 = 0.25 * c.area_m2 * kElementaryCharge_C * p.n_i_m3 * vt * f;
  const double E_eff = p.T_i_eV + 0.5 * kProtonMass_kg * u * u / kElementaryCharge_C;
  return phi_V <= 0.0 ? I0 * (1.0 - phi_V / E_eff) : I0 * std::exp(-phi_V / E_eff);
}

double photoelectric_current_A(const Plasma& p, double sunlit_area_m2, double phi_V) {
  const double I0 = p.photo_current_A_m2 * sunlit_area_m2;
  return phi_V <= 0.0 ? I0 : I0 * std::exp(-phi_V / p.T_photo_eV);
}

double beam_gate(double energy_eV, double phi_S_V, double phi_T_V, double scale_V) {
  // Written as the reference does: E_b > Delta, then 1 - exp(-(E_b - phi_S + phi_T)/scale).
  if (!(energy_eV > phi_S_V - phi_T_V)) return 0.0;
  return 1.0 - std::exp(-(energy_eV - phi_S_V + phi_T_V) / scale_V);
}

double emitter_gate(const Emitter& e, double phi_S_V, double scale_V) {
  // Electrons (current > 0) are held back by a positive servicer, ions by a negative one.
  const double barrier_V = e.current_A >= 0.0 ? std::max(phi_S_V, 0.0) : std::max(-phi_S_V, 0.0);
  return soft_gate(e.energy_eV - barrier_V, scale_V);
}

Eigen::Matrix2d capacitance_matrix(const System& sys) {
  if (!sys.C_F.isZero(0.0)) return sys.C_F;
  Eigen::Matrix2d C = Eigen::Matrix2d::Zero();
  C(0, 0) = sys.servicer.capacitance_F;
  C(1, 1) = sys.target.capacitance_F;
  return C;
}

CurrentSet currents(const System& sys, double phi_S_V, double phi_T_V) {
  const Plasma& p = sys.plasma;
  CurrentSet out;
  Currents& S = out.servicer;
  Currents& T = out.target;
  S.plasma_electron_A = plasma_electron_current_A(p, sys.servicer.area_m2, phi_S_V);
  T.plasma_electron_A = plasma_electron_current_A(p, sys.target.area_m2, phi_T_V);
  S.plasma_ion_A = plasma_ion_current_A(p, sys.servicer, phi_S_V, sys.laws.ion);
  T.plasma_ion_A = plasma_ion_current_A(p, sys.target, phi_T_V, sys.laws.ion);
  S.photoelectric_A = photoelectric_current_A(p, sys.servicer.sunlit_area_m2, phi_S_V);
  T.photoelectric_A = photoelectric_current_A(p, sys.target.sunlit_area_m2, phi_T_V);
  const double scale = sys.laws.beam_cutoff_scale_V;

  double E_b = sys.beam.energy_eV, I_b = sys.beam.current_A;
  Emitter em = sys.emitter;
  const double alpha = sys.beam.alpha;
  if (sys.tracking.on) {
    // Closed loop: demand dphi/dt = (phi_cmd - phi)/tau, i.e. the total currents C (phi_cmd - phi)/tau;
    // the beam serves the target (it can only lower phi_T), the emitter the rest of the servicer's.
    const Tracking& k = sys.tracking;
    E_b = k.beam_energy_eV;
    const Eigen::Matrix2d C = capacitance_matrix(sys);
    const Eigen::Vector2d rate(k.phi_S_cmd_V - phi_S_V, k.phi_T_cmd_V - phi_T_V);
    const Eigen::Vector2d D = C * rate / k.tau_s;
    const double g = beam_gate(E_b, phi_S_V, phi_T_V, scale);
    const double env_T = T.plasma_electron_A + T.plasma_ion_A + T.photoelectric_A;
    const double need_T = env_T - D(1);  // beam current the target must absorb
    const double land = alpha * g;
    I_b = land > 0 ? std::clamp(need_T / land, 0.0, k.beam_current_max_A) : (need_T > 0 ? k.beam_current_max_A : 0.0);
    // The servicer follows its own command whatever the target achieves: with P = C^-1,
    // dphi_S/dt = P_SS I_S + P_ST I_T, so it needs I_S = (rate_S/tau - P_ST I_T)/P_SS for the
    // target's actual current (equal to D_S when the beam is not saturated; without this a
    // saturated target would bias the servicer through the mutual term).
    const double I_T = env_T - alpha * I_b * g;
    const double det = C.determinant();
    const double P_SS = C(1, 1) / det, P_ST = -C(0, 1) / det;
    const double need_S = (rate(0) / k.tau_s - P_ST * I_T) / P_SS;
    const double env_S = S.plasma_electron_A + S.plasma_ion_A + S.photoelectric_A + I_b * g;
    const double want_S = need_S - env_S;
    em.current_A = want_S;  // sign picks the species, then the gate, then the limit
    const double ge = emitter_gate(em, phi_S_V, scale);
    em.current_A = ge > 0 ? std::clamp(want_S / ge, -k.emitter_current_max_A, k.emitter_current_max_A) : 0.0;
  }
  const double g = beam_gate(E_b, phi_S_V, phi_T_V, scale);
  // The reference writes I_b (1 - e) and -alpha I_b (1 - e); kept in that order for bit equality.
  S.electron_beam_A = I_b * g;
  T.electron_beam_A = -alpha * I_b * g;
  S.emitter_A = em.current_A * emitter_gate(em, phi_S_V, scale);
  out.I_beam_cmd_A = I_b;
  out.I_emitter_cmd_A = em.current_A;
  out.beam_energy_eV = E_b;
  out.beam_power_W = I_b * E_b;
  out.emitter_power_W = std::abs(em.current_A) * em.energy_eV;
  return out;
}

namespace {

//! dphi/dt = P I(phi) with P = C^-1 fixed.
struct Rhs {
  const System& sys;
  Eigen::Matrix2d P;
  Eigen::Vector2d operator()(const Eigen::Vector2d& phi) const { return P * currents(sys, phi(0), phi(1)).total_A(); }
  //! Forward-difference Jacobian of P I (the laws are piecewise smooth; Newton only needs a good one).
  Eigen::Matrix2d jac(const Eigen::Vector2d& phi, const Eigen::Vector2d& f0) const {
    Eigen::Matrix2d J;
    for (int j = 0; j < 2; ++j) {
      Eigen::Vector2d x = phi;
      const double d = 1e-7 * std::max(1.0, std::abs(phi(j)));
      x(j) += d;
      J.col(j) = ((*this)(x) - f0) / d;
    }
    return J;
  }
};

constexpr double kGamma = 0.29289321881345247560;  // 1 - 1/sqrt(2): L-stable 2-stage SDIRK

//! Solves Phi = base + h gamma f(Phi) by Newton from the guess; returns false if it fails.
//! Modified Newton: the iteration matrix I - h gamma J uses the step's Jacobian J (one per
//! attempt, shared by its stages); after kFrozenIters iterations without convergence J is
//! re-evaluated at the iterate (the gates are steep: a stale J can stall).
bool solve_stage(const Rhs& f, const Eigen::Vector2d& base, double hg, Eigen::Vector2d& Phi, Eigen::Vector2d& K,
                 Eigen::Matrix2d& J, long& iters, const StepSettings& st) {
  constexpr int kFrozenIters = 6;
  Eigen::PartialPivLU<Eigen::Matrix2d> lu(Eigen::Matrix2d::Identity() - hg * J);
  K = f(Phi);
  for (int it = 0; it < 30; ++it) {
    ++iters;
    if (it == kFrozenIters) {
      J = f.jac(Phi, K);
      lu.compute(Eigen::Matrix2d::Identity() - hg * J);
    }
    const Eigen::Vector2d G = Phi - base - hg * K;
    const Eigen::Vector2d dx = lu.solve(-G);
    if (!dx.allFinite()) return false;
    Phi += dx;
    K = f(Phi);
    const double scale0 = st.atol_V + 1e-3 * st.rtol * std::max(std::abs(Phi(0)), std::abs(base(0)));
    const double scale1 = st.atol_V + 1e-3 * st.rtol * std::max(std::abs(Phi(1)), std::abs(base(1)));
    if (std::abs(dx(0)) <= scale0 && std::abs(dx(1)) <= scale1) return true;
  }
  return false;
}

//! One SDIRK step of size h from phi into out with the Jacobian J; false on Newton failure.
bool sdirk_step(const Rhs& f, const Eigen::Vector2d& phi, double h, Eigen::Vector2d& out, Eigen::Matrix2d& J,
                long& iters, const StepSettings& st) {
  const double hg = h * kGamma;
  Eigen::Vector2d Y1 = phi, K1, K2;
  if (!solve_stage(f, phi, hg, Y1, K1, J, iters, st)) return false;
  const Eigen::Vector2d base2 = phi + h * (1.0 - kGamma) * K1;
  Eigen::Vector2d Y2 = Y1 + h * (1.0 - 2.0 * kGamma) * K1;
  if (!solve_stage(f, base2, hg, Y2, K2, J, iters, st)) return false;
  out = Y2;  // stiffly accurate: the last stage is the solution
  return true;
}

//! One attempted step of size h by step doubling: the two half steps are the solution, their
//! difference from the full step over 2^2 - 1 estimates its local error (order h^3, so the step
//! grows as tol^(1/3)). Both are L-stable, so settled stiff components do not inflate it.
//! Returns the weighted error norm (inf on Newton failure).
double try_step(const Rhs& f, const Eigen::Vector2d& phi, double h, Eigen::Vector2d& phi_new, long& iters,
                const StepSettings& st) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  Eigen::Matrix2d J = f.jac(phi, f(phi));
  Eigen::Vector2d full, mid;
  if (!sdirk_step(f, phi, h, full, J, iters, st)) return kInf;
  if (!sdirk_step(f, phi, 0.5 * h, mid, J, iters, st)) return kInf;
  if (!sdirk_step(f, mid, 0.5 * h, phi_new, J, iters, st)) return kInf;
  double e = 0;
  for (int i = 0; i < 2; ++i) {
    const double sc = st.atol_V + st.rtol * std::max(std::abs(phi(i)), std::abs(phi_new(i)));
    e = std::max(e, std::abs(phi_new(i) - full(i)) / (3.0 * sc));
  }
  return std::isfinite(e) ? e : kInf;
}

double stiff_time_s(const Rhs& f, const Eigen::Vector2d& phi) {
  const Eigen::Matrix2d J = f.jac(phi, f(phi));
  const double lam = std::max({std::abs(J(0, 0)) + std::abs(J(0, 1)), std::abs(J(1, 0)) + std::abs(J(1, 1)), 1e-12});
  return 1.0 / lam;
}

void add_power(const System& sys, const Eigen::Vector2d& a, const Eigen::Vector2d& b, double h, PropagationStats& s) {
  const CurrentSet ca = currents(sys, a(0), a(1)), cb = currents(sys, b(0), b(1));
  s.beam_energy_J += 0.5 * h * (ca.beam_power_W + cb.beam_power_W);
  s.emitter_energy_J += 0.5 * h * (ca.emitter_power_W + cb.emitter_power_W);
  s.beam_power_peak_W = std::max({s.beam_power_peak_W, ca.beam_power_W, cb.beam_power_W});
  s.emitter_power_peak_W = std::max({s.emitter_power_peak_W, ca.emitter_power_W, cb.emitter_power_W});
}

}  // namespace

void Propagator::advance(const System& sys, Eigen::Vector2d& phi, double dt_s, PropagationStats& stats) {
  if (!(dt_s > 0)) return;
  const Rhs f{sys, capacitance_matrix(sys).inverse()};
  if (!(h_ > 0)) h_ = st_.h0_s > 0 ? st_.h0_s : 1e-3 * stiff_time_s(f, phi);
  double t = 0;
  long n = 0;
  while (t < dt_s) {
    if (++n > st_.max_steps)
      throw NumericalError("charging: step budget of " + std::to_string(st_.max_steps) + " steps exhausted at t = " +
                           detail::to_str(t) + " s of " + detail::to_str(dt_s) + " s");
    if ((n & 255) == 0 && st_.deadline != std::chrono::steady_clock::time_point::max() &&
        std::chrono::steady_clock::now() > st_.deadline)
      throw NumericalError("charging: wall-time budget exceeded after " + std::to_string(n) + " steps at t = " +
                           detail::to_str(t) + " s of " + detail::to_str(dt_s) + " s");
    double h = std::min(h_, dt_s - t);
    if (st_.max_step_s > 0) h = std::min(h, st_.max_step_s);
    const bool last = h >= dt_s - t;
    Eigen::Vector2d next;
    const double e = try_step(f, phi, h, next, stats.newton_iters, st_);
    if (e <= 1.0) {
      add_power(sys, phi, next, h, stats);
      phi = next;
      t = last ? dt_s : t + h;
      ++stats.steps;
      // Local error ~ h^3; do not let a clipped last step shrink the next one.
      const double grow = e > 0 ? std::min(5.0, std::max(0.2, 0.9 / std::cbrt(e))) : 5.0;
      if (!last || h * grow > h_) h_ = h * grow;
    } else {
      ++stats.rejected;
      h_ = h * (std::isfinite(e) ? std::max(0.1, 0.9 / std::cbrt(e)) : 0.25);
      if (h_ < 1e-15 * std::max(1.0, dt_s))
        throw NumericalError("charging: step size underflow at t = " + detail::to_str(t) + " s");
    }
  }
}

Eigen::Matrix<double, Eigen::Dynamic, 2> propagate(const System& sys, double phi0_S_V, double phi0_T_V,
                                                   const Eigen::VectorXd& t_s, const StepSettings& st,
                                                   PropagationStats* stats) {
  validate(sys);
  detail::require_finite("phi0_S_V", phi0_S_V);
  detail::require_finite("phi0_T_V", phi0_T_V);
  double prev = 0;
  for (Eigen::Index i = 0; i < t_s.size(); ++i) {
    if (!std::isfinite(t_s(i)) || t_s(i) < prev)
      detail::fail("t_s[" + std::to_string(i) + "]", t_s(i), "times must be finite, >= 0 and non-decreasing");
    prev = t_s(i);
  }
  Eigen::Matrix<double, Eigen::Dynamic, 2> out(t_s.size(), 2);
  PropagationStats local;
  Propagator prop(st);
  Eigen::Vector2d phi(phi0_S_V, phi0_T_V);
  double t = 0;
  for (Eigen::Index i = 0; i < t_s.size(); ++i) {
    prop.advance(sys, phi, t_s(i) - t, local);
    t = t_s(i);
    out.row(i) = phi.transpose();
  }
  if (stats) *stats = local;
  return out;
}

namespace {

//! Root of a non-increasing function on [lo, hi] by bisection to adjacent doubles; false when it
//! does not change sign there.
template <class F>
bool bisect_decreasing(F&& f, double lo, double hi, double& root) {
  double flo = f(lo), fhi = f(hi);
  // A strict sign change only: a current that underflows to 0 at the search bound (e.g. the
  // Boltzmann electrons of a craft without ions at -1e8 V) is no balance.
  if (!(flo > 0) || !(fhi < 0)) return false;
  for (int it = 0; it < 400; ++it) {
    const double mid = 0.5 * (lo + hi);
    if (mid <= lo || mid >= hi) break;
    const double fm = f(mid);
    if (fm == 0) return root = mid, true;
    (fm > 0 ? lo : hi) = mid;
  }
  // The end with the smaller |current| (they bracket the sign change to one ulp).
  root = std::abs(f(lo)) <= std::abs(f(hi)) ? lo : hi;
  return true;
}

}  // namespace

Equilibrium equilibrium(const System& sys, double bound_V) {
  validate(sys);
  detail::require_positive("bound_V", bound_V);
  Equilibrium eq;
  bool inner_failed = false;
  auto phi_S_of = [&](double phi_T, double& phi_S) {
    return bisect_decreasing([&](double x) { return currents(sys, x, phi_T).servicer.total_A(); }, -bound_V, bound_V,
                             phi_S);
  };
  // Target current along the servicer's balance curve: decreasing in phi_T (docs/charging.md §3).
  auto F = [&](double phi_T) {
    double phi_S = 0;
    if (!phi_S_of(phi_T, phi_S)) {
      inner_failed = true;
      return std::numeric_limits<double>::quiet_NaN();
    }
    return currents(sys, phi_S, phi_T).target.total_A();
  };
  double phi_T = 0;
  const bool ok = bisect_decreasing(F, -bound_V, bound_V, phi_T);
  if (inner_failed) {
    eq.reason = "servicer: no potential within +-" + detail::to_str(bound_V) +
                " V balances its currents (e.g. eclipse with ram ions on the sunlit area)";
    return eq;
  }
  if (!ok) {
    eq.reason = "target: no potential within +-" + detail::to_str(bound_V) +
                " V balances its currents (e.g. eclipse with ram ions on the sunlit area)";
    return eq;
  }
  double phi_S = 0;
  phi_S_of(phi_T, phi_S);
  eq.found = true;
  eq.phi_V = Eigen::Vector2d(phi_S, phi_T);
  return eq;
}

Plasma plasma_preset(const std::string& name, const std::string& field) {
  Plasma p;  // quiet GEO: the defaults
  if (name == "quiet") return p;
  if (name == "disturbed") {
    p.T_e_eV = 5e3, p.T_i_eV = 1e4;
    return p;
  }
  if (name == "severe") {
    p.n_e_m3 = 1.12e6, p.T_e_eV = 1.2e4, p.n_i_m3 = 2.36e5, p.T_i_eV = 2.95e4;
    return p;
  }
  throw InvalidInput(field, name, "unknown GEO plasma preset; known: quiet, disturbed, severe");
}

double projected_area_m2(const Eigen::Vector3d& face_areas_m2, const Eigen::Vector3d& u) {
  return u.cwiseAbs().dot(face_areas_m2);
}

Eigen::Vector3d box_and_panel_face_areas_m2() {
  Eigen::Vector3d A = Eigen::Vector3d::Zero();
  // The bodies' shapes: bus and panel (OffsetMass::XEdge adds no box; Bus adds a coincident one).
  for (const Box& b : box_and_panel_boxes(OffsetMass::XEdge)) {
    const Eigen::Vector3d& d = b.size_m;
    A += Eigen::Vector3d(d.y() * d.z(), d.x() * d.z(), d.x() * d.y());
  }
  return A;
}

double cylinder_projected_area_m2(double diameter_m, double length_m, const Eigen::Vector3d& u) {
  const double R = 0.5 * diameter_m, c = std::min(1.0, std::abs(u.z()));
  return diameter_m * length_m * std::sqrt(1.0 - c * c) + kPi * R * R * c;
}

}  // namespace touchless::charging
