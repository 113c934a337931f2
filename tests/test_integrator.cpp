// SPDX-License-Identifier: BSD-3-Clause
// The Lawson-DP5 integrator against tight-tolerance solutions of the same model
// (docs/model.md §8 "Validation"): every preset's T at 24 h within 1e-4 relative and at
// 120 h within 1%, and the lead-follower T(6 h) within 1e-5 of the previous default
// (cvode-bdf+erk). Each case prints its numbers.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>

#include "touchless/simulator.hpp"

using namespace touchless;

namespace {

//! The preset with the optimizer's orbit resolved once (it is not what is compared).
Scenario resolved(const std::string& name, double hours) {
  Scenario s = preset(name);
  s.X_r_m = resolve_reference_orbit(s);
  s.orbit = OrbitKind::Custom;
  s.hours = hours;
  s.output_dt_s = 600.0;
  return s;
}

//! rtol 1e-11 with every absolute tolerance 1e-3 of its default.
Scenario tight(Scenario s) {
  s.rtol = 1e-11;
  s.atol_quat *= 1e-3, s.atol_omega_rad_s *= 1e-3, s.atol_r_m *= 1e-3, s.atol_v_m_s *= 1e-3, s.atol_dv_m_s *= 1e-3;
  return s;
}

double T_end(const Scenario& s) {
  const Result r = simulate(s);
  REQUIRE(r.completed);
  return r.T_J[r.size() - 1];
}

double rel(double a, double b) { return std::abs(a - b) / std::abs(b); }

}  // namespace

TEST_CASE("lawson-dp5: every preset's T(24 h) within 1e-4 of the rtol 1e-11 solution", "[integrator]") {
  for (const std::string& name : preset_names()) {
    Scenario s = resolved(name, 24.0);
    s.integrator = "lawson-dp5";
    const double T = T_end(s), T_ref = T_end(tight(s));
    Scenario c = s;
    c.integrator = "cvode-bdf+erk";  // for comparison only: the previous default's error
    const double T_cvode = T_end(c);
    std::printf("%-9s T(24 h) lawson %.10e, tight %.10e, rel %.2e (cvode-bdf+erk: rel %.2e)\n", name.c_str(), T,
                T_ref, rel(T, T_ref), rel(T_cvode, T_ref));
    INFO(name << ": T(24 h) " << T << " J, tight " << T_ref << " J");
    CHECK(rel(T, T_ref) < 1e-4);
  }
}

TEST_CASE("lawson-dp5: every preset's T(120 h) within 1% of the rtol 1e-11 solution", "[integrator][long]") {
  for (const std::string& name : preset_names()) {
    Scenario s = resolved(name, 120.0);
    s.integrator = "lawson-dp5";
    const double T = T_end(s), T_ref = T_end(tight(s));
    std::printf("%-9s T(120 h) lawson %.10e, tight %.10e, rel %.2e\n", name.c_str(), T, T_ref, rel(T, T_ref));
    INFO(name << ": T(120 h) " << T << " J, tight " << T_ref << " J");
    CHECK(rel(T, T_ref) < 1e-2);
  }
}

TEST_CASE("lawson-dp5: the tight solutions of both integrators agree (the reference is the model's)",
          "[integrator]") {
  Scenario s = tight(resolved("fig8-lf", 24.0));
  s.integrator = "cvode-bdf+erk";
  const double T_cvode = T_end(s);
  s.integrator = "lawson-dp5";
  const double T_lawson = T_end(s);
  std::printf("fig8-lf T(24 h) tight: cvode %.12e, lawson %.12e, rel %.2e\n", T_cvode, T_lawson,
              rel(T_lawson, T_cvode));
  CHECK(rel(T_lawson, T_cvode) < 1e-6);
}

TEST_CASE("lawson-dp5: lead-follower T(6 h) within 1e-5 of the previous default (cvode-bdf+erk)", "[integrator]") {
  for (const char* name : {"fig6-lf", "fig8-lf"}) {
    Scenario s = resolved(name, 6.0);
    s.integrator = "cvode-bdf+erk";
    const double T_cvode = T_end(s);
    s.integrator = "lawson-dp5";
    const double T = T_end(s);
    std::printf("%-9s T(6 h) cvode %.10e, lawson %.10e, rel %.2e\n", name, T_cvode, T, rel(T, T_cvode));
    INFO(name);
    CHECK(rel(T, T_cvode) < 1e-5);
  }
}
