// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The interaction concept: what the detumble dynamics (detumble_model.hpp) need of an
// electrostatics model, so that any model (MSM of any size, a tabulated or precomputed
// field response, an analytic test model) plugs in without touching the integrator.
//
// A type I models an *interaction* when, for the servicer centre at r_ST_B [m] (relative
// to the target CM the model was built for, in the target body frame B) and the
// potentials phi_S, phi_T [V], it fills a result:
//
//   typename I::Result                      result type, default-constructible
//   void I::resize(Result&) const           sizes the result once (outside the hot path)
//   void I::evaluate(const Eigen::Vector3d& r_ST_B, double phi_S, double phi_T,
//                    Result& out) const     the hot path; throws InvalidInput/NumericalError
//
// with at least these members of Result (Eigen::Vector3d, frame B):
//   F_S_B   [N]       force on the servicer
//   L_T_B   [N m]     torque on the target about its CM
// The truth model needs only those. A *control* interaction (the controller's model)
// also provides
//   L_ST_B  [N m/V^2] the phi_S phi_T term of the torque decomposition
//                     L = phi_S^2 L_SS + phi_S phi_T L_ST + phi_T^2 L_TT (docs/model.md §2),
//                     used by the switching function s = phi_T omega_hat^T L_ST (eq 11).
// The feed-forward uses the control model's F_S_B.
//
// For the fixed-size path to stay allocation-free, evaluate() must not allocate once the
// result is resized (tests/test_no_malloc.cpp checks MsmInteraction<N> and a test model).
#include <Eigen/Core>
#include <type_traits>
#include <utility>

namespace touchless {
namespace detail {

template <class...>
using void_t = void;

template <class I, class = void>
struct has_result : std::false_type {};
template <class I>
struct has_result<I, void_t<typename I::Result>> : std::is_default_constructible<typename I::Result> {};

template <class I, class = void>
struct has_evaluate : std::false_type {};
template <class I>
struct has_evaluate<I, void_t<decltype(std::declval<const I&>().evaluate(
                           std::declval<const Eigen::Vector3d&>(), 0.0, 0.0, std::declval<typename I::Result&>()))>>
    : std::true_type {};

template <class I, class = void>
struct has_resize : std::false_type {};
template <class I>
struct has_resize<I, void_t<decltype(std::declval<const I&>().resize(std::declval<typename I::Result&>()))>>
    : std::true_type {};

template <class R, class = void>
struct has_force_torque : std::false_type {};
template <class R>
struct has_force_torque<R, void_t<decltype(Eigen::Vector3d(std::declval<const R&>().F_S_B)),
                                  decltype(Eigen::Vector3d(std::declval<const R&>().L_T_B))>> : std::true_type {};

template <class R, class = void>
struct has_phi_decomposition : std::false_type {};
template <class R>
struct has_phi_decomposition<R, void_t<decltype(Eigen::Vector3d(std::declval<const R&>().L_ST_B))>>
    : std::true_type {};

template <class R, class = void>
struct has_full_decomposition : std::false_type {};
template <class R>
struct has_full_decomposition<R, void_t<decltype(Eigen::Vector3d(std::declval<const R&>().L_SS_B)),
                                        decltype(Eigen::Vector3d(std::declval<const R&>().L_TT_B))>>
    : has_phi_decomposition<R> {};

template <class I, bool = has_result<I>::value>
struct result_of_interaction {
  using type = void;
};
template <class I>
struct result_of_interaction<I, true> {
  using type = typename I::Result;
};

}  // namespace detail

//! True when I models the truth interaction concept (see the top of this header).
template <class I>
inline constexpr bool is_interaction_v =
    detail::has_result<I>::value && detail::has_evaluate<I>::value && detail::has_resize<I>::value &&
    detail::has_force_torque<typename detail::result_of_interaction<I>::type>::value;

//! True when I is also a control interaction (its result has the L_ST_B decomposition term).
template <class I>
inline constexpr bool is_control_interaction_v =
    is_interaction_v<I> && detail::has_phi_decomposition<typename detail::result_of_interaction<I>::type>::value;

//! True when I's result also has the sign-independent terms L_SS_B and L_TT_B, the whole
//! decomposition L = phi_S^2 L_SS + phi_S phi_T L_ST + phi_T^2 L_TT that the reach map needs.
template <class I>
inline constexpr bool is_reach_interaction_v =
    is_control_interaction_v<I> && detail::has_full_decomposition<typename detail::result_of_interaction<I>::type>::value;

//! Compile-time check with one readable message per missing requirement. Use as
//! `static_assert(check_interaction<I, true>(), "...")` or just call it in a static_assert.
template <class I, bool Control>
constexpr bool check_interaction() {
  static_assert(detail::has_result<I>::value,
                "touchless interaction concept: the type needs a default-constructible nested `Result`");
  static_assert(detail::has_resize<I>::value,
                "touchless interaction concept: the type needs `void resize(Result&) const`");
  static_assert(detail::has_evaluate<I>::value,
                "touchless interaction concept: the type needs `void evaluate(const Eigen::Vector3d& r_ST_B, "
                "double phi_S, double phi_T, Result& out) const`");
  static_assert(detail::has_force_torque<typename detail::result_of_interaction<I>::type>::value,
                "touchless interaction concept: Result needs Eigen::Vector3d members F_S_B (force on the servicer) "
                "and L_T_B (torque on the target about its CM)");
  static_assert(!Control || detail::has_phi_decomposition<typename detail::result_of_interaction<I>::type>::value,
                "touchless control interaction concept: Result needs the Eigen::Vector3d member L_ST_B (the "
                "phi_S phi_T torque term of the switching function, eq 11)");
  return true;
}

}  // namespace touchless
