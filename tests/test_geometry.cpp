// SPDX-License-Identifier: BSD-3-Clause
// Contact geometry checked before a run (geometry.hpp): refused at or inside the contact
// distance, warned in the band above it, silent for the paper's scenarios.
#include <catch2/catch.hpp>
#include <fcntl.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>

#include "touchless/geometry.hpp"
#include "touchless/mass.hpp"
#include "touchless/msm.hpp"
#include "touchless/simulator.hpp"

using namespace touchless;
using Catch::Matchers::Contains;

namespace {

// The truth model's bounding radius from Table 3 directly: the 3-sphere model's centres
// from the bus centre O, minus the eq (5) CM (docs/model.md §1).
double table3_bound(const Eigen::Vector3d& cm) {
  const double R[3] = {2.039490, 1.323119, 1.120085};
  const Eigen::Vector3d p[3] = {{0, -0.008373, -0.166258}, {0, 1.318888, 4.583897}, {0, 1.554560, 8.971854}};
  double b = 0;
  for (int i = 0; i < 3; ++i) b = std::max(b, (p[i] - cm).norm() + R[i]);
  return b;
}

std::string invalid_message(const Scenario& s) {
  try {
    validate(s);
  } catch (const InvalidInput& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("Bounding radius of the truth model: Table 3 and the overlap test of the MSM agree", "[geometry]") {
  const Scenario s = preset("fig8");
  const MassProperties mp = target_mass_properties(s);
  const double bound = target_bounding_radius_m(s);
  CHECK(bound == Approx(table3_bound(mp.cm_B_m)).epsilon(1e-12));
  CHECK(bound == Approx(9.2221).margin(1e-3));
  // Along the farthest sphere's direction the servicer touches exactly at bound + R_S:
  // the MSM accepts it just outside and reports an overlap just inside.
  const SphereSet<3> truth = msm_model<3>(mp.cm_B_m);
  Eigen::Index far = 0;
  (truth.r_B().colwise().norm() + truth.radius().transpose()).maxCoeff(&far);
  const Eigen::Vector3d u = truth.r_B().col(far).normalized();
  const double R_S = 2.0;
  Positions<1> p0 = Eigen::Vector3d::Zero();
  const MsmInteraction<3> msm(truth, SphereSet<1>(VectorN<1>::Constant(R_S), p0));
  CHECK_NOTHROW(msm.evaluate(u * (bound + R_S) * (1 + 1e-9), 2e4, -2e4));
  CHECK_THROWS_AS(msm.evaluate(u * (bound + R_S) * (1 - 1e-9), 2e4, -2e4), InvalidInput);
  // Generated truth models are bounded likewise (every sphere inside the bound).
  Scenario g = s;
  g.truth_spheres = 30;
  const SphereSet<Eigen::Dynamic> gen = msm_model<Eigen::Dynamic>(mp.cm_B_m, 30);
  CHECK(target_bounding_radius_m(g) == Approx((gen.r_B().colwise().norm() + gen.radius().transpose()).maxCoeff()));
}

TEST_CASE("Minimum separation on the reference orbit against closed forms", "[geometry]") {
  const double n = kMeanMotionGEO, P = 2 * M_PI / n;
  Vector6d X;
  X << 0, 0, 0, 17.5, 0, 0;  // lead-follower: constant
  CHECK(min_reference_separation_m(X, n, 240 * 3600.0) == Approx(17.5).epsilon(1e-14));
  // In-plane ellipse (A1 c, -2 A1 s): |r| = A1 sqrt(c^2 + 4 s^2) >= A1, at t = 0 and P/2.
  X << 8, 0, 0, 0, 0, 0;
  CHECK(min_reference_separation_m(X, n, 240 * 3600.0) == Approx(8).epsilon(1e-12));
  // Plus a cross-track B2: r = (A1 c, -2 A1 s, -B2 s): min A1 still (B2 < sqrt(3) A1... at t = 0).
  X << 8, 0, 0, 0, 0, 5;
  CHECK(min_reference_separation_m(X, n, P) == Approx(8).epsilon(1e-12));
  // Drift: x_off = 1 m, y_off = 20 m: y = 20 - 1.5 n t; |r| = sqrt(1 + y^2) is 1 m at
  // t = 20 / (1.5 n) (about 50.8 h), only if the run lasts that long.
  X << 0, 0, 1, 20, 0, 0;
  const double t_cross = 20 / (1.5 * n);
  double t_min = 0;
  CHECK(min_reference_separation_m(X, n, 2 * t_cross, &t_min) == Approx(1.0).epsilon(1e-9));
  CHECK(t_min == Approx(t_cross).epsilon(1e-6));
  const double y_end = 20 - 1.5 * n * 0.5 * t_cross;
  CHECK(min_reference_separation_m(X, n, 0.5 * t_cross) == Approx(std::hypot(1.0, y_end)).epsilon(1e-12));
}

TEST_CASE("servicer_radius_m = 15 on the 17.5 m orbit is refused before the run, with the numbers", "[geometry]") {
  for (const char* name : {"fig8", "fig8-lf", "fig6", "fig6-lf"}) {
    Scenario s = preset(name);
    s.servicer_radius_m = 15;
    const std::string what = invalid_message(s);
    INFO(name << ": " << what);
    CHECK_THAT(what, Contains("optimizer.r_star_m, servicer_radius_m = 17.5 m, 15 m"));
    CHECK_THAT(what, Contains("can touch the target"));
    CHECK_THAT(what, Contains("contact distance = target bounding sphere 9.2221"));
    CHECK_THAT(what, Contains("= 24.2221"));
    CHECK_THROWS_AS(simulate(s), InvalidInput);
  }
}

TEST_CASE("Both sides of the contact limit and of the warning band, for every reference kind", "[geometry]") {
  Scenario s = preset("fig8-lf");
  s.hours = 1;
  const double bound = target_bounding_radius_m(s);
  const double r_star = s.optimizer.r_star_m;
  SECTION("lead-follower and optimized: r* against bound + R_S") {
    for (const OrbitKind kind : {OrbitKind::LeadFollower, OrbitKind::Optimized}) {
      s.orbit = kind;
      s.servicer_radius_m = (r_star - bound) * (1 + 1e-9);  // contact just beyond r*
      CHECK_THROWS_WITH(validate(s), Contains("optimizer.r_star_m, servicer_radius_m"));
      s.servicer_radius_m = (r_star - bound) * (1 - 1e-9);  // just inside: possible, close
      CHECK_NOTHROW(validate(s));
      REQUIRE(check_geometry(s).warnings.size() == 1);
      CHECK_THAT(check_geometry(s).warnings[0], Contains("close geometry (optimizer.r_star_m)"));
      // Edge of the warning band.
      s.servicer_radius_m = r_star / (kGeometryWarnRatio * (1 - 1e-9)) - bound;
      CHECK(check_geometry(s).warnings.size() == 1);
      s.servicer_radius_m = r_star / (kGeometryWarnRatio * (1 + 1e-9)) - bound;
      CHECK(check_geometry(s).warnings.empty());
    }
  }
  SECTION("custom: the orbit's closest approach") {
    s.orbit = OrbitKind::Custom;
    s.servicer_radius_m = 2;
    const double contact = bound + 2;
    s.X_r_m << contact * (1 - 1e-6), 0, 0, 0, 0, 0;  // min |r| = A1
    CHECK_THROWS_WITH(validate(s), Contains("X_r_m, servicer_radius_m"));
    s.X_r_m[0] = contact * (1 + 1e-6);
    CHECK_NOTHROW(validate(s));
    CHECK(check_geometry(s).warnings.size() == 1);
    s.X_r_m[0] = contact * kGeometryWarnRatio * 1.01;
    CHECK(check_geometry(s).warnings.empty());
  }
  SECTION("fixed inertial offset: |fixed_offset_N_m|") {
    s.relative_motion = RelativeMotion::FixedInertial;
    s.servicer_radius_m = 2;
    const double contact = bound + 2;
    s.fixed_offset_N_m = Eigen::Vector3d(1, 2, 2).normalized() * contact * (1 - 1e-9);
    CHECK_THROWS_WITH(validate(s), Contains("fixed_offset_N_m, servicer_radius_m"));
    s.fixed_offset_N_m *= (1 + 1e-8);
    CHECK_NOTHROW(validate(s));
    const Result r = simulate(s);
    CHECK(r.completed);
    REQUIRE(r.warnings.size() == 1);
    CHECK_THAT(r.warnings[0], Contains("close geometry (fixed_offset_N_m)"));
  }
}

TEST_CASE("The paper's presets are neither refused nor warned about", "[geometry]") {
  for (const std::string& name : preset_names()) {
    Scenario s = preset(name);
    INFO(name);
    CHECK_NOTHROW(validate(s));
    const GeometryCheck g = check_geometry(s);
    CHECK(g.warnings.empty());
    CHECK(g.min_separation_m / g.contact_m > kGeometryWarnRatio);
    // The resolved (optimized) orbit, sampled densely, as simulate() checks it.
    const Vector6d X = resolve_reference_orbit(s);
    const GeometryCheck gr = check_geometry(s, &X);
    CHECK(gr.min_separation_m == Approx(s.optimizer.r_star_m).epsilon(1e-6));
    CHECK(gr.warnings.empty());
  }
}

TEST_CASE("A failing run prints nothing to stderr; SUNDIALS' message is in the exception", "[simulator][errors]") {
  // Induced-charge attraction at 1e9 V with no orbit control pulls the servicer into the
  // target within seconds: the right-hand side throws (overlap) and CVODE stops.
  Scenario s = preset("fig8-lf");
  s.hours = 0.05;
  s.output_dt_s = 1;
  s.phi_T_V = 0;
  s.phi_max_V = 1e9;
  s.orbit_control = false;
  s.feedforward = false;
  std::fflush(stderr);
  char path[] = "/tmp/touchless_stderr_XXXXXX";
  const int fd = mkstemp(path);
  REQUIRE(fd >= 0);
  const int saved = dup(2);
  dup2(fd, 2);
  std::string what;
  try {
    simulate(s);
  } catch (const SimulationError& e) {
    what = e.what();
  }
  std::fflush(stderr);
  dup2(saved, 2);
  close(saved);
  std::string printed;
  char buf[4096];
  lseek(fd, 0, SEEK_SET);
  for (ssize_t k; (k = read(fd, buf, sizeof buf)) > 0;) printed.append(buf, std::size_t(k));
  close(fd);
  unlink(path);
  INFO("exception: " << what);
  REQUIRE_THAT(what, Contains("overlaps target sphere"));
  CHECK_THAT(what, Contains("[CVODE") || Contains("[ARKODE"));  // the silenced handler's text
  CHECK(printed == "");
}
