// SPDX-License-Identifier: BSD-3-Clause
// Regression tests for the defects the libFuzzer campaigns found (tests/fuzz/). Each input
// is also in the seed corpus tests/fuzz/corpus/<target>/.
#include <catch2/catch.hpp>
#include <cfloat>
#include <cmath>

#include "touchless/msm.hpp"
#include "touchless/simulator.hpp"
#include "touchless/tractor.hpp"

using namespace touchless;
using Catch::Matchers::Contains;

namespace {
template <int N>
SphereSet<N> spheres(const VectorN<N>& R, const Positions<N>& p) {
  return SphereSet<N>(R, p);
}
}  // namespace

TEST_CASE("fuzz_msm: a tiny k_c overflows the per-V^2 terms: NumericalError, not NaN forces", "[msm][fuzz]") {
  // Found by fuzz_msm (corpus: fuzz_msm/overflow-tiny-k_c): k_c = DBL_MIN passes the
  // 1/k_c check, the charges per volt R/k are ~1e308 and their products overflow; with
  // zero potentials 0 * inf made the force NaN.
  VectorN<2> R(2.8356339719645236, 4.1388645548239005);
  Positions<2> p;
  p.col(0) << 2.2786132417757869, 2.602657087580754, 1.991762525839361;
  p.col(1) << 1.6247636201488209, 1.093067579988774e+45, -3.9660493672743395e-200;
  Positions<1> s = Eigen::Vector3d(0.71785692047623773, -0.97278203043257472, 2.2250738585072014e-308);
  const MsmInteraction<2> msm(spheres<2>(R, p), spheres<1>(VectorN<1>::Constant(2.973517442071806), s), DBL_MIN);
  const Eigen::Vector3d r(15.290711989532539, -40, 0);
  CHECK_THROWS_AS(msm.evaluate(r, 0.0, 0.0), NumericalError);
  CHECK_THROWS_WITH(msm.evaluate(r, 0.0, 0.0), Contains("MSM result not finite") && Contains("k_c = 2.225"));
  // The same geometry with the paper's k_c is finite and fine.
  const MsmInteraction<2> paper(spheres<2>(R, p), spheres<1>(VectorN<1>::Constant(2.973517442071806), s));
  const auto out = paper.evaluate(r, 2e4, -2e4);
  CHECK(out.F_T_B.allFinite());
  CHECK(out.L_T_B.allFinite());
}

TEST_CASE("fuzz_simulate: the wall budget holds inside one integrator call", "[simulator][fuzz]") {
  // Found by fuzz_simulate (corpus: fuzz_simulate/wall-budget-inside-cvode): the budget was
  // checked on the output grid only, and one CVode call between two output times may take
  // up to 1e6 steps. Here one output interval needs 3.6e6 steps of 1e-5 s.
  Scenario s = preset("fig8-lf");
  s.hours = 0.01;
  s.output_dt_s = 36;
  s.max_step_s = 1e-5;
  s.max_wall_s = 0.2;
  try {
    simulate(s);
    FAIL("expected a SimulationError");
  } catch (const SimulationError& e) {
    INFO(e.what());
    CHECK_THAT(e.what(), Contains("wall-time budget exceeded"));
    CHECK_THAT(e.what(), Contains("max_wall_s = 0.2"));
    CHECK_FALSE(e.partial().completed);
    CHECK(e.partial().size() == 1);  // the initial sample: no output time was reached
  }
}

TEST_CASE("fuzz_simulate: a k_c far from SI is refused by validate, not an MSM overflow in the run", "[scenario][fuzz]") {
  Scenario s = preset("fig8");
  s.k_c = 9.4451854212298887e-307;  // the fuzzer's value: the run threw a bare NumericalError
  CHECK_THROWS_AS(validate(s), InvalidInput);
  CHECK_THROWS_WITH(validate(s), Contains("k_c = 9.4451854212298887e-307") && Contains("SI units"));
  s.k_c = 9.1e12;
  CHECK_THROWS_WITH(validate(s), Contains("k_c"));
  s.k_c = 8.99e9 * 1.01;
  CHECK_NOTHROW(validate(s));
}

TEST_CASE("fuzz_simulate: a subnormal mean motion is refused by validate, not inf/NaN LROE in the result", "[scenario][fuzz]") {
  // Found by fuzz_simulate (corpus: fuzz_simulate/subnormal-mean-motion): n = 2.88e-319 passed
  // validate; the run failed on a contact and its partial result had X = [inf, -inf, -inf, NaN, ...].
  Scenario s = preset("fig8");
  s.mean_motion_rad_s = 2.8822799999999998e-319;
  CHECK_THROWS_AS(validate(s), InvalidInput);
  CHECK_THROWS_WITH(validate(s), Contains("mean_motion_rad_s") && Contains("rad/s"));
  s.mean_motion_rad_s = 0.2;
  CHECK_THROWS_WITH(validate(s), Contains("mean_motion_rad_s"));
  s.mean_motion_rad_s = 1e-8;
  CHECK_NOTHROW(validate(s));
  s.mean_motion_rad_s = 1.1e-3;  // low Earth orbit
  CHECK_NOTHROW(validate(s));
}

TEST_CASE("fuzz_simulate: a dwell or control period below the event loop's resolution is refused", "[scenario][fuzz]") {
  // Found by fuzz_simulate (a run spinning past its 0.5 s wall budget): events closer than
  // 1e-9 t are merged, so a period near that made the loop turn without advancing time.
  Scenario s = preset("fig8");
  s.hours = 240;
  s.dwell_s = 1e-300;
  CHECK_THROWS_WITH(validate(s), Contains("dwell_s") && Contains("at least 0.00864"));
  s.dwell_s = 0.05;
  CHECK_NOTHROW(validate(s));
  s.timing = ControlTiming::Sampled;
  s.control_period_s = 1e-4;
  CHECK_THROWS_WITH(validate(s), Contains("control_period_s"));
  s.hours = 1;
  s.control_period_s = 1e-3;  // 1 ms is the floor for short runs
  CHECK_NOTHROW(validate(s));
}

TEST_CASE("fuzz_simulate: a reference orbit out of the double range is refused by validate", "[scenario][fuzz]") {
  // Found by fuzz_simulate twice (corpus/fuzz_simulate/orbit-beyond-double-range and
  // orbit-state-overflows): a custom X_r far from contact passed validate. At ~1e117-1e308 m the
  // first switching-function evaluation overflowed the MSM and its NumericalError escaped
  // simulate() (clang), or Lawson-DP5 looped on a NaN step size (g++); at ~1e308 the initial
  // state's rotation gave NaN and the partial result held a NaN LROE sample. The run's own
  // guards were mended (model errors in the run are SimulationErrors; a NaN step is too small),
  // and validate now refuses any reference orbit beyond the linearised relative motion.
  Scenario s = preset("fig8-lf");
  s.orbit = OrbitKind::Custom;
  s.X_r_m << 9.280055473841724, 0, 0, -3.8369828151755044e+117, -DBL_MAX, 0;  // r(0) as found
  s.hours = 0.1;
  CHECK_THROWS_WITH(validate(s), Contains("X_r_m") && Contains("linearised relative motion"));
  CHECK_THROWS_AS(simulate(s), InvalidInput);
  // The bound is 10% of the orbit radius (4,216 km at GEO): 4,000 km passes, 5,000 km does not.
  s.X_r_m << 0, 0, 0, 4.0e6, 0, 0;
  CHECK_NOTHROW(validate(s));
  s.X_r_m << 0, 0, 0, 5.0e6, 0, 0;
  CHECK_THROWS_WITH(validate(s), Contains("X_r_m"));
}

TEST_CASE("fuzz_simulate: a fixed inertial offset out of the double range is refused by validate", "[scenario][fuzz]") {
  // Found by fuzz_simulate (corpus/fuzz_simulate/fixed-offset-overflows): fig10 in deep space
  // with fixed_offset_N_m = (DBL_MAX, -17.2, -21.8) m ran to completion, and its LROE output
  // X_m (the fixed offset in the Hill frame of the mean motion) was inf/NaN at every sample.
  Scenario s = preset("fig10");
  s.relative_motion = RelativeMotion::FixedInertial;
  s.fixed_offset_N_m << DBL_MAX, -17.171, -21.804;
  s.hours = 0.05;
  CHECK_THROWS_WITH(validate(s), Contains("fixed_offset_N_m") && Contains("linearised relative motion"));
  CHECK_THROWS_AS(simulate(s), InvalidInput);
  // The same bound as the reference orbit: 10% of the orbit radius (4,216 km at GEO).
  s.fixed_offset_N_m << 0, 4.0e6, 0;
  CHECK_NOTHROW(validate(s));
  const Result r = simulate(s);
  CHECK(r.X_m.allFinite());
  s.fixed_offset_N_m << 0, 5.0e6, 0;
  CHECK_THROWS_WITH(validate(s), Contains("fixed_offset_N_m"));
}

TEST_CASE("fuzz_simulate: a chattering charging propagation ends within the run's budget, with an empty partial result",
          "[charging][fuzz]") {
  // Found by fuzz_simulate (corpus/fuzz_simulate/charging-chatter-at-t0): fig10 with charging,
  // a 27 mA, 930 keV beam of which none lands on the target (alpha = 0) and the target in
  // sunlight. The tracking loop chatters at the beam's energy cut-off, and the propagation at
  // t = 0 took 10 million steps (53 s) outside the run's wall budget; its failure then
  // returned the allocated, unwritten sample arrays as the partial result.
  Scenario s = preset("fig10");
  s.hours = 0.01375;
  s.output_dt_s = 1.7468;
  s.charging = true;
  s.charging_I_beam_max_A = 0.027121349644256096;
  s.charging_beam_energy_eV = 929730.74983138416;
  s.charging_alpha = 0.0;
  s.charging_sunlit_area_T_m2 = 93.841743157743693;
  s.max_wall_s = 0.5;
  try {
    simulate(s);
    FAIL("the run completed");
  } catch (const SimulationError& e) {
    CHECK_THAT(std::string(e.what()), Contains("charging at t = 0") && Contains("wall-time budget"));
    CHECK(e.partial().size() == 0);
    CHECK(e.partial().t_s.size() == 0);
    CHECK(e.partial().error == e.what());
  }
  // The same beam landing on the target (alpha = 0.9) settles in 128 steps.
  s.charging_alpha = 0.9;
  CHECK(simulate(s).completed);
}

TEST_CASE("fuzz_simulate: an initial relative velocity out of the double range is refused by validate", "[scenario][fuzz]") {
  // Found by fuzz_simulate (corpus/fuzz_simulate/v0-beyond-double-range): fig10 with
  // v0_H_m_s = (1.2e50, DBL_MAX, -0.04) m/s passed validate (finite), and the first Hill-frame
  // transform made the separation NaN: the run failed at t = 0 with a NaN LROE sample in its
  // partial result. The initial state and the hold point now have the reference orbit's bound.
  Scenario s = preset("fig10");
  s.hours = 0.01375;
  s.output_dt_s = 35.79;
  s.v0_H_m_s = Eigen::Vector3d(1.191254216928233e+50, DBL_MAX, -0.042928226589804046);
  CHECK_THROWS_WITH(validate(s), Contains("v0_H_m_s") && Contains("orbital speed"));
  CHECK_THROWS_AS(simulate(s), InvalidInput);
  // GEO: 10% of 3,075 m/s. 300 m/s passes, 310 m/s does not.
  s.v0_H_m_s = Eigen::Vector3d(0, 300, 0);
  CHECK_NOTHROW(validate(s));
  s.v0_H_m_s = Eigen::Vector3d(0, 310, 0);
  CHECK_THROWS_WITH(validate(s), Contains("v0_H_m_s"));
  s.v0_H_m_s.reset();
  s.r0_H_m = Eigen::Vector3d(0, -5e6, 0);
  CHECK_THROWS_WITH(validate(s), Contains("r0_H_m") && Contains("linearised relative motion"));
  s.r0_H_m.reset();
  s.hold_N_m = Eigen::Vector3d(0, DBL_MAX, 0);
  CHECK_THROWS_WITH(validate(s), Contains("hold_N_m") && Contains("linearised relative motion"));
}

TEST_CASE("fuzz_tractor: an angle far beyond a turn is refused by validate, not a NaN thrust", "[tractor][fuzz]") {
  // Found by fuzz_tractor (corpus/fuzz_tractor/theta-beyond-double-range): the reference
  // scenario with theta_r_deg = DBL_MAX passed validate (finite); the reference law's thrust was
  // NaN at t = 0 and the failed run's first sample held it.
  tractor::TugSettings s = tractor::reference_scenario();
  s.law = tractor::TugLaw::Reference;
  s.theta_r_deg = DBL_MAX;
  s.phi_r_deg = -45.04;
  s.hours = 24 * 0.01;
  CHECK_THROWS_WITH(tractor::validate(s), Contains("theta_r_deg") && Contains("[-360, 360]"));
  CHECK_THROWS_AS(tractor::run_tug(s), InvalidInput);
  s.theta_r_deg = 360;
  const tractor::TugResult r = tractor::run_tug(s);
  CHECK(r.samples.allFinite());
  CHECK(r.status == "completed");
  for (double* angle : {&s.i0_deg, &s.raan0_deg, &s.argp0_deg, &s.f0_deg, &s.phi_r_deg}) {
    const double keep = *angle;
    *angle = -361;
    CHECK_THROWS_AS(tractor::validate(s), InvalidInput);
    *angle = keep;
  }
}

TEST_CASE("fuzz_tractor: a subnormal semimajor-axis target is refused, not a hang in the root finder", "[tractor][fuzz]") {
  // Found by fuzz_tractor (corpus/fuzz_tractor/subnormal-delta-a-hang): the defaults with
  // delta_a_target_m = 4.9e-324 never returned from one CVode call (CVODE's root finder, on a
  // root function of -4.9e-324 until a rose by one ulp); 1e-300 ended at once. Targets now
  // start at 1 mm, and T/T0 targets at 1e-12.
  tractor::TugSettings s;
  s.target_radius_m = 1.6182335972915844;
  s.rho0_H_m << 6.9411764705026258, -1.0136764360482793e-262, -51.512867647058826;
  s.hours = 24 * 0.0404;
  s.output_dt_s = 600;
  s.rtol = 1e-11;
  s.max_wall_s = 0.1;
  s.delta_a_target_m = 4.9406564584124654e-324;
  CHECK_THROWS_WITH(tractor::validate(s), Contains("delta_a_target_m") && Contains("1e-3 m"));
  s.delta_a_target_m = 1e-3;
  const tractor::TugResult r = tractor::run_tug(s);
  CHECK(r.status == "target-reached");
  CHECK(r.delta_a_m == Approx(1e-3).epsilon(1e-3));
  s.delta_a_target_m = 0;
  s.omega0_BN_B_rad_s << 0, 0, 1 * kPi / 180;
  s.target_model = tractor::TugTarget::BoxAndPanel;
  s.detumble_ratio_target = 1e-13;
  CHECK_THROWS_WITH(tractor::validate(s), Contains("detumble_ratio_target") && Contains("1e-12"));
}
