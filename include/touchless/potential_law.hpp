// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The potential-law seam (docs/model.md §10): how the sign of the servicer potential is
// chosen, next to the interaction seam (interaction.hpp) and in the same style.
//
// The torque on the target is L = phi_S^2 L_SS + phi_S phi_T L_ST + phi_T^2 L_TT
// (docs/model.md §2); with |phi_S| fixed, only the phi_S phi_T L_ST term follows the sign
// of phi_S. A law is a Lyapunov function V of the rotation with dV/dt = c(x) w_B . L_B,
// c > 0, for any torque L_B. Its greedy sign is then
//
//   phi_S = -C_phi sign(s),   s = phi_T w_B . L_ST_B            (eq 11 with w_B for omega_hat)
//
// A type P models a *potential law* when it has
//
//   Eigen::Vector3d P::switching_vector_B(const LawInput& x) const   (w_B, any positive scale)
//
// and is copyable. It must not allocate (it runs in the root finder's hot path).
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <type_traits>
#include <utility>

namespace touchless {

//! What a law sees: the rate it drives to zero and the target's inertia, with the energy
//! and the principal moments it was started with.
struct LawInput {
  Eigen::Vector3d omega_B;  //!< [rad/s] omega_hat (docs/model.md §5)
  const Eigen::Matrix3d* inertia_B = nullptr;  //!< [kg m^2] about the CM, in B
  double T0_J = 0;          //!< [J] kinetic energy of omega_hat at t = 0
  Eigen::Vector3d principal_kg_m2 = Eigen::Vector3d::Zero();  //!< I_min <= I_mid <= I_max
};

//! The paper's law (eqs 9-11): V = T, w = omega_hat.
struct EnergyLaw {
  Eigen::Vector3d switching_vector_B(const LawInput& x) const { return x.omega_B; }
};

//! V_p = |H|^(2(1-p)) (2T)^p = |H|^2 / I_d^p with I_d = |H|^2 / (2T) the dynamic moment of
//! inertia (docs/model.md §10.2). dV_p/dt = (2 V_p / |H|^2) w_p . L with
//!
//!   w_p = (1 - p) I omega + p I_d omega.
//!
//! p = 1 is the energy law (w parallel to omega); p = 0 the |H|^2 law. For p > I_i / (I_i - I_d)
//! the law pumps the rate about axis i instead of damping it: near a minor-axis spin this
//! moves the spin toward the major axis (I_d rises), where the panel's lever arm gives the
//! torque authority the minor axis lacks. Two guards return it to p = 1 (smoothly, over
//! bands, so that the switching function stays continuous for the root finder):
//!  - once I_d reaches I_mid: beyond the separatrix the energy law itself drives I_d up,
//!    and p > 1 would pump the major-axis rate;
//!  - when T exceeds energy_cap T0: while V_p falls, T may rise (|H| is bounded by
//!    H_0^2 (I_max / I_d,0)^p), and the cap bounds that excursion.
struct MomentumEnergyLaw {
  double p = 8.0;            //!< exponent p >= 1
  double energy_cap = 1.5;   //!< T / T0 above which p returns to 1 (inf: no cap)
  static constexpr double kBandId = 0.1;  //!< band of I_d below I_mid, a fraction of I_mid - I_min
  static constexpr double kBandT = 0.1;   //!< band of T / T0 below the cap

  //! The exponent in use at (omega, I): p inside the guards, 1 beyond them, linear in between.
  double effective_p(const LawInput& x, double I_d, double two_T) const {
    const Eigen::Vector3d& Ip = x.principal_kg_m2;
    const double band_Id = kBandId * std::max(Ip[1] - Ip[0], 1e-12 * Ip[1]);
    const double g_Id = std::clamp((Ip[1] - I_d) / band_Id, 0.0, 1.0);
    double g_T = 1.0;
    if (std::isfinite(energy_cap) && x.T0_J > 0) g_T = std::clamp((energy_cap - 0.5 * two_T / x.T0_J) / kBandT, 0.0, 1.0);
    return 1.0 + (p - 1.0) * g_Id * g_T;
  }

  Eigen::Vector3d switching_vector_B(const LawInput& x) const {
    const Eigen::Matrix3d& I = *x.inertia_B;
    const Eigen::Vector3d H = I * x.omega_B;
    const double two_T = x.omega_B.dot(H);
    if (!(two_T > 0)) return x.omega_B;  // at rest: every sign is as good
    const double I_d = H.squaredNorm() / two_T;
    const double pe = effective_p(x, I_d, two_T);
    return (1.0 - pe) * H + pe * I_d * x.omega_B;
  }
};

//! The energy law with the principal axes weighted (docs/model.md §10.2): V = 1/2 sum_i c_i
//! I_i omega_i^2 about the principal axes e_i (ascending moments), c = (1, kappa, kappa):
//! w = sum_i c_i (omega . e_i) e_i. kappa = 1 is the paper's law. With kappa << 1 the sign
//! is chosen for the minor-axis rate, the one only a well-placed servicer can drain, and not
//! for the small transverse wobble that the sign-independent torques keep re-exciting near
//! the target (measured on a held tumble: greedy on T, the energy fell at a tenth of the rate
//! the reach map gives for its minor-axis spin; docs/model.md §10.5).
//! For kappa != 1, dV/dt has a gyroscopic part (1 - kappa) omega_1 (I_2 - I_3) omega_2 omega_3,
//! small for this nearly axisymmetric body: V is a heuristic, not a strict Lyapunov function.
struct MinorAxisEnergyLaw {
  double kappa = 0.1;                                   //!< weight of the transverse axes
  Eigen::Matrix3d axes_B = Eigen::Matrix3d::Identity();  //!< principal axes (columns, ascending moments)
  Eigen::Vector3d switching_vector_B(const LawInput& x) const {
    Eigen::Vector3d c = axes_B.transpose() * x.omega_B;
    c[1] *= kappa, c[2] *= kappa;
    return axes_B * c;
  }
};

namespace detail {
template <class P, class = void>
struct has_switching_vector : std::false_type {};
template <class P>
struct has_switching_vector<P, std::void_t<decltype(Eigen::Vector3d(
                                   std::declval<const P&>().switching_vector_B(std::declval<const LawInput&>())))>>
    : std::true_type {};
}  // namespace detail

//! True when P models the potential-law concept (top of this header).
template <class P>
inline constexpr bool is_potential_law_v = detail::has_switching_vector<P>::value && std::is_copy_constructible_v<P>;

//! Compile-time check with a readable message, as check_interaction (interaction.hpp).
template <class P>
constexpr bool check_potential_law() {
  static_assert(detail::has_switching_vector<P>::value,
                "touchless potential-law concept: the type needs `Eigen::Vector3d switching_vector_B(const LawInput&) "
                "const` (w_B with dV/dt = c w_B . L_B, c > 0)");
  static_assert(std::is_copy_constructible_v<P>, "touchless potential-law concept: the type must be copyable");
  return true;
}
static_assert(check_potential_law<EnergyLaw>());
static_assert(check_potential_law<MomentumEnergyLaw>());
static_assert(check_potential_law<MinorAxisEnergyLaw>());

//! The laws a Scenario selects by name (Scenario::potential_law), dispatched without
//! allocation or virtual calls.
class ScenarioLaw {
 public:
  enum class Kind { Energy, MomentumEnergy, MinorAxisEnergy };
  ScenarioLaw() = default;
  ScenarioLaw(Kind k, MomentumEnergyLaw me, MinorAxisEnergyLaw ma = {}) : kind_(k), me_(me), ma_(ma) {}
  Kind kind() const { return kind_; }
  Eigen::Vector3d switching_vector_B(const LawInput& x) const {
    switch (kind_) {
      case Kind::MomentumEnergy: return me_.switching_vector_B(x);
      case Kind::MinorAxisEnergy: return ma_.switching_vector_B(x);
      default: return EnergyLaw{}.switching_vector_B(x);
    }
  }

 private:
  Kind kind_ = Kind::Energy;
  MomentumEnergyLaw me_;
  MinorAxisEnergyLaw ma_;
};
static_assert(check_potential_law<ScenarioLaw>());

//! Principal moments of an inertia matrix, ascending [kg m^2].
inline Eigen::Vector3d principal_moments(const Eigen::Matrix3d& I) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
  es.computeDirect(I, Eigen::EigenvaluesOnly);
  return es.eigenvalues();
}

}  // namespace touchless
