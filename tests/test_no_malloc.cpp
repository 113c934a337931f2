// SPDX-License-Identifier: BSD-3-Clause
// Proof that the fixed-size MSM hot path does not touch the heap. Built with
// EIGEN_RUNTIME_NO_MALLOC and the templates instantiated in this translation unit.
#include <stdexcept>
#define eigen_assert(x) \
  if (!(x)) throw std::runtime_error("eigen_assert failed: " #x)
#include <catch2/catch.hpp>

#include "test_interactions.hpp"
#include "touchless/charging.hpp"
#include "touchless/detumble_model.hpp"
#include "touchless/integrator.hpp"
#include "touchless/mass.hpp"
#include "touchless/msm.hpp"
#include "touchless/tabulated.hpp"

using namespace touchless;

namespace {
struct NoMalloc {
  NoMalloc() { Eigen::internal::set_is_malloc_allowed(false); }
  ~NoMalloc() { Eigen::internal::set_is_malloc_allowed(true); }
};

template <int N>
void evaluate_without_heap(int n_spheres) {
  const MassProperties mp = box_and_panel();
  const MsmInteraction<N> msm(msm_model<N>(mp.cm_B_m, n_spheres),
                              SphereSet<1>(VectorN<1>::Constant(2.0), Positions<1>::Zero()));
  typename MsmInteraction<N>::Result res;
  msm.resize(res);
  double sum = 0;
  {
    NoMalloc guard;
    for (int k = 0; k < 100; ++k) {
      const Eigen::Vector3d r(17.5 * std::cos(0.1 * k), 17.5 * std::sin(0.1 * k), 1.0);
      msm.evaluate(r, k % 2 ? 2e4 : -2e4, -2e4, res);
      sum += res.L_T_B.norm() + res.torque(2e4, -2e4).norm();
    }
  }
  CHECK(sum > 0);
}

//! The full right-hand side and the switching function of DetumbleModel<Truth, Control>.
template <class Model>
void rhs_without_heap(Model& model) {
  State y = State::Zero();
  y.segment<4>(Idx::quat) = Quat(0.9, 0.1, -0.3, 0.2).normalized();
  y.segment<3>(Idx::omega) = Eigen::Vector3d(0.9, 1.7, -0.6) * kDeg;
  y.segment<3>(Idx::r) = Eigen::Vector3d(1.0, 17.5, -2.0);
  State f;
  double sum = 0;
  {
    NoMalloc guard;
    for (int k = 0; k < 100; ++k) {
      const double t = 1000.0 + 7.0 * k;
      model.rhs(t, y, f);
      sum += f.norm() + std::abs(model.switching(t, y)) + model.phi_S(t, y) + model.switch_margin(t, y);
      Vector6d x, xdot;
      model.reference_motion(t, x, xdot);
      sum += x.norm() + xdot.norm();
    }
  }
  CHECK(std::isfinite(sum));
}

//! The model's callbacks as the event loop (simulator_impl.hpp) gives them to an integrator.
template <class Model>
struct ModelCallbacks final : sim::Callbacks {
  explicit ModelCallbacks(Model& m) : model(m) {}
  void f_full(double t, const State& y, State& f) override { model.rhs(t, y, f); }
  void jac_full(double t, const State& y, StateJac& J) override {
    model.jac_implicit(t, J);
    model.jac_explicit_approx(y, J);
  }
  double root(double t, const State& y) override { return -model.sign * model.switching(t, y); }
  void reference_motion(double t, Vector6d& x, Vector6d& xdot) override { model.reference_motion(t, x, xdot); }
  Model& model;
};

Scenario model_scenario() {
  Scenario s;
  s.X_r_m << 0, 0, 0, 17.5, 0, 0;
  return s;
}
}  // namespace

TEST_CASE("The malloc guard works: a dynamic allocation under it throws", "[no_malloc]") {
  NoMalloc guard;
  CHECK_THROWS(Eigen::VectorXd(100));
}

TEST_CASE("Fixed-size MSM evaluation allocates nothing", "[no_malloc]") {
  CHECK_NOTHROW(evaluate_without_heap<1>(1));
  CHECK_NOTHROW(evaluate_without_heap<2>(2));
  CHECK_NOTHROW(evaluate_without_heap<3>(3));
}

TEST_CASE("Dynamic-size MSM evaluation into a preallocated result allocates nothing", "[no_malloc]") {
  CHECK_NOTHROW(evaluate_without_heap<Eigen::Dynamic>(3));
}

TEST_CASE("The fixed-size detumble right-hand side allocates nothing", "[no_malloc]") {
  const Scenario s = model_scenario();
  const MassProperties mp = box_and_panel();
  auto m33 = make_msm_detumble_model(s, mp, msm_model<3>(mp.cm_B_m), msm_model<3>(mp.cm_B_m), s.X_r_m);
  CHECK_NOTHROW(rhs_without_heap(m33));
  auto m21 = make_msm_detumble_model(s, mp, msm_model<2>(mp.cm_B_m), msm_model<1>(mp.cm_B_m), s.X_r_m);
  CHECK_NOTHROW(rhs_without_heap(m21));
  Scenario so = s;
  so.target_orbit = true;  // the target's orbit block: its gravity difference and the reaction
  auto mo = make_msm_detumble_model(so, mp, msm_model<3>(mp.cm_B_m), msm_model<3>(mp.cm_B_m), so.X_r_m);
  CHECK_NOTHROW(rhs_without_heap(mo));
}

TEST_CASE("Every potential law, the hysteresis and the hold allocate nothing in the hot path", "[no_malloc]") {
  const MassProperties mp = box_and_panel();
  for (const char* law : {"energy", "momentum-energy", "minor-axis-energy"}) {
    Scenario s = model_scenario();
    s.potential_law = law;
    s.switch_hysteresis = 0.05;
    s.hold_N_m = Eigen::Vector3d(0, 0, 15);  // the hold reference in rhs, reference_motion and the Jacobian
    auto m = make_msm_detumble_model(s, mp, msm_model<3>(mp.cm_B_m), msm_model<3>(mp.cm_B_m), s.X_r_m);
    State y0 = State::Zero();
    y0.head<Idx::core>() << 1, 0, 0, 0, 0.01, 0.02, 0.01, 0, 17.5, 0, 0, 0, 0, 0;
    m.start(y0);  // T0 of the law
    CHECK_NOTHROW(rhs_without_heap(m));
    StateJac J;
    NoMalloc guard;
    m.jac_implicit(1000.0, J);
  }
}

TEST_CASE("With charging on, the right-hand side and the truth capacitance allocate nothing", "[no_malloc]") {
  const Scenario s = model_scenario();
  const MassProperties mp = box_and_panel();
  auto m = make_msm_detumble_model(s, mp, msm_model<3>(mp.cm_B_m), msm_model<3>(mp.cm_B_m), s.X_r_m);
  m.achieved.on = true;
  m.achieved.t0_s = 1000.0;
  for (int k = 0; k < PotentialSchedule::kNodes; ++k) {
    m.achieved.dt_s[k] = k * 0.5;
    m.achieved.phi_V[k] = Eigen::Vector2d(2e4 - 100.0 * k, -2e4 + 10.0 * k);
  }
  State y = State::Zero();
  y.segment<4>(Idx::quat) = Quat(1, 0, 0, 0);
  y.segment<3>(Idx::r) = Eigen::Vector3d(0, 17.5, 0);
  Eigen::Matrix2d C;
  {
    NoMalloc guard;
    C = m.truth_capacitance_F(1000.0, y);
  }
  CHECK(C(0, 0) > 0);
  CHECK(C(0, 1) < 0);
  CHECK_NOTHROW(rhs_without_heap(m));
}

TEST_CASE("Another interaction type (point charges) through DetumbleModel allocates nothing", "[no_malloc]") {
  const Scenario s = model_scenario();
  const MassProperties mp = box_and_panel();
  const test::PointChargeInteraction pc{Eigen::Vector3d(0, 1, 4), 3.0, 2.0, s.k_c};
  DetumbleModel<test::PointChargeInteraction, MsmInteraction<3>> model(
      s, mp, pc, msm_interaction(s, msm_model<3>(mp.cm_B_m)), s.X_r_m);
  CHECK_NOTHROW(rhs_without_heap(model));
}

TEST_CASE("Dynamic-size truth in the detumble right-hand side allocates nothing after set-up", "[no_malloc]") {
  const Scenario s = model_scenario();
  const MassProperties mp = box_and_panel();
  auto m = make_msm_detumble_model(s, mp, msm_model<Eigen::Dynamic>(mp.cm_B_m, 30), msm_model<3>(mp.cm_B_m), s.X_r_m);
  CHECK_NOTHROW(rhs_without_heap(m));
}

TEST_CASE("Charging currents and the implicit propagator allocate nothing", "[no_malloc]") {
  charging::System s;
  s.beam = charging::Beam{20e3, 250e-6, 0.9};
  s.tracking.on = true;  // the loop's own arithmetic too
  s.tracking.phi_S_cmd_V = 2e4;
  charging::Propagator prop;
  charging::PropagationStats st;
  Eigen::Vector2d phi(0.0, 0.0);
  double sum = 0;
  {
    NoMalloc guard;
    sum += charging::currents(s, 1e3, -2e3).total_A().sum();
    prop.advance(s, phi, 0.05, st);
  }
  CHECK(std::isfinite(sum));
  CHECK(st.steps > 0);
  CHECK(std::abs(phi(0) - 2e4) < 1.0);
}

TEST_CASE("The Lawson-DP5 integrator's steps, root finding and restarts allocate nothing", "[no_malloc]") {
  Scenario s = model_scenario();
  s.integrator = "lawson-dp5";
  const MassProperties mp = box_and_panel();
  auto model = make_msm_detumble_model(s, mp, msm_model<3>(mp.cm_B_m), msm_model<2>(mp.cm_B_m), s.X_r_m);
  ModelCallbacks<decltype(model)> cb(model);
  State y = State::Zero();
  y.segment<4>(Idx::quat) = Quat(1, 0, 0, 0);
  y.segment<3>(Idx::omega) = Eigen::Vector3d(0.9, 1.7, -0.6) * kDeg;
  Eigen::Vector3d r, v;
  lroe_to_rv(s.X_r_m, s.mean_motion_rad_s, 0.0, r, v);
  y.segment<3>(Idx::r) = r;
  y.segment<3>(Idx::v) = v;
  const std::unique_ptr<sim::Integrator> integ = sim::make_lawson_dp5(s, &cb, y, true);  // set-up may allocate
  double t = 0;
  int flag = 0, roots = 0;
  {
    NoMalloc guard;
    for (int k = 1; k <= 200; ++k) {
      integ->set_event_time(60.0 * k + 30.0);
      const sim::Advance a = integ->advance(60.0 * k, y, t, flag);
      REQUIRE(a != sim::Advance::Failed);
      if (a == sim::Advance::Root) {  // a switch as the event loop makes it
        integ->exact_state(t, y);
        model.sign = -model.sign;
        integ->restart(t, y);
        ++roots, --k;
      }
    }
  }
  CHECK(roots > 0);
  CHECK(integ->steps() > 100);
}

TEST_CASE("A tabulated truth's evaluation and the right-hand side on it allocate nothing", "[no_malloc]") {
  const Scenario s = model_scenario();
  const MassProperties mp = box_and_panel();
  const SphereSet<Eigen::Dynamic> target = msm_model<Eigen::Dynamic>(mp.cm_B_m, 3);
  const SphereSet<Eigen::Dynamic> servicer(Eigen::VectorXd::Constant(1, 2.0), Eigen::Matrix3Xd::Zero(3, 1));
  TableGrid g;
  g.r_min_m = 13.0, g.n_face = 6, g.n_radial = 4;
  const auto table = std::make_shared<const TableData>(build_table(msm_sampler(target, servicer, s.k_c), g, 1));
  const TabulatedInteraction ti(table);
  TabulatedResult res;
  double sum = 0;
  {
    NoMalloc guard;
    for (int k = 0; k < 100; ++k) {
      ti.evaluate(Eigen::Vector3d(17.5 * std::cos(0.1 * k), 17.5 * std::sin(0.1 * k), 1.0), 2e4, -2e4, res);
      sum += res.L_T_B.norm() + res.q_S[0];
    }
  }
  CHECK(sum != 0);
  DetumbleModel<TabulatedInteraction, MsmInteraction<3>> model(s, mp, ti, msm_interaction(s, msm_model<3>(mp.cm_B_m)),
                                                              s.X_r_m);
  CHECK_NOTHROW(rhs_without_heap(model));
}
