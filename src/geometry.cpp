// SPDX-License-Identifier: BSD-3-Clause
// Contact geometry before a run (see geometry.hpp).
#include "touchless/geometry.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "touchless/errors.hpp"
#include "touchless/mass.hpp"

namespace touchless {

using detail::to_str;

double target_bounding_radius_m(const Scenario& s) {
  // The truth model the run will use (Table 3, generated, explicit, or the cylinder's),
  // measured from the true CM.
  const MassProperties mp = target_mass_properties(s);
  const SphereSet<Eigen::Dynamic> spheres = truth_spheres_from_O(s).shifted(mp.cm_B_m);
  double bound = 0;
  for (Eigen::Index i = 0; i < spheres.size(); ++i)
    bound = std::max(bound, spheres.r_B().col(i).norm() + spheres.radius()[i]);
  return bound;
}

namespace {
//! The samples both scans of the reference orbit use: m + 1 times k span / m, k = 0..m.
struct OrbitSampling {
  double span_s;
  long m;
};
OrbitSampling reference_sampling(const Vector6d& X, double n, double duration_s) {
  const double period = 2 * M_PI / n;
  // Without drift the orbit repeats after one period; with drift the whole run counts.
  const double span = X[2] == 0.0 ? std::min(period, duration_s) : duration_s;
  // 360 samples per period, at most 2e5 in all.
  return {span, std::clamp<long>(static_cast<long>(std::ceil(span / period * 360)), 360, 200000)};
}
}  // namespace

double min_reference_separation_m(const Vector6d& X, double n, double duration_s, double* t_min_s) {
  const auto [span, m] = reference_sampling(X, n, duration_s);
  const auto dist = [&](double t) {
    Eigen::Vector3d r, v;
    lroe_to_rv(X, n, t, r, v);
    return r.norm();
  };
  // The samples, then golden-section search on the bracket around the smallest one.
  const double h = span / m;
  long k_best = 0;
  double d_best = dist(0.0);
  for (long k = 1; k <= m; ++k) {
    const double d = dist(k * h);
    if (d < d_best) d_best = d, k_best = k;
  }
  double a = std::max(0.0, (k_best - 1) * h), b = std::min(span, (k_best + 1) * h);
  const double g = 0.5 * (std::sqrt(5.0) - 1);
  double c = b - g * (b - a), d = a + g * (b - a), fc = dist(c), fd = dist(d);
  for (int it = 0; it < 80 && b - a > 1e-9 * std::max(1.0, b); ++it) {
    if (fc < fd) b = d, d = c, fd = fc, c = b - g * (b - a), fc = dist(c);
    else a = c, c = d, fc = fd, d = a + g * (b - a), fd = dist(d);
  }
  double t_best = k_best * h;
  for (const double t : {c, d})
    if (dist(t) < d_best) d_best = dist(t), t_best = t;
  if (t_min_s) *t_min_s = t_best;
  return d_best;
}

//! The largest |r| [m] of the reference orbit over the run, on the sampling of
//! min_reference_separation_m (NaN if a position is not finite).
double max_reference_distance_m(const Vector6d& X, double n, double duration_s) {
  const auto [span, m] = reference_sampling(X, n, duration_s);
  double d_max = 0;
  for (long k = 0; k <= m; ++k) {
    Eigen::Vector3d r, v;
    lroe_to_rv(X, n, span * double(k) / double(m), r, v);
    const double d = r.norm();
    if (!std::isfinite(d) || !v.allFinite()) return std::numeric_limits<double>::quiet_NaN();
    d_max = std::max(d_max, d);
  }
  return d_max;
}

double keep_out_distance_m(const Scenario& s) {
  return s.keep_out_m > 0 ? s.keep_out_m : target_bounding_radius_m(s) + s.servicer_radius_m + kKeepOutMargin_m;
}

double hold_guidance_distance_m(const Scenario& s) {
  return s.hold_distance_m > 0 ? s.hold_distance_m : 1.02 * keep_out_distance_m(s);
}

GeometryCheck check_geometry(const Scenario& s, const Vector6d* X_r) {
  GeometryCheck g;
  g.target_bound_m = target_bounding_radius_m(s);
  g.servicer_radius_m = s.servicer_radius_m;
  g.contact_m = g.target_bound_m + g.servicer_radius_m;
  std::string what;  // how the minimum separation arises, for the message
  // The linearised relative motion and the LROE outputs hold for |r| << the orbit radius
  // (mu / n^2)^(1/3): an offset or orbit far beyond it (found by fuzz_simulate: 1e117-1e308 m,
  // whose state or LROE output overflowed) is refused, with the largest |r| over the run.
  const double r_orbit_m = std::cbrt(kMuEarth_m3_s2 / (s.mean_motion_rad_s * s.mean_motion_rad_s));
  const double v_orbit_m_s = s.mean_motion_rad_s * r_orbit_m;
  // x within 10% of the orbit's scale: its radius for positions, its speed for velocities.
  const auto within_scale = [&](double x, bool speed, const std::string& field, const std::string& value,
                                const std::string& what_max) {
    const double scale = speed ? v_orbit_m_s : r_orbit_m;
    const char* unit = speed ? " m/s" : " m";
    if (!(x <= 0.1 * scale))
      throw InvalidInput(field, value,
                         what_max + " = " + to_str(x) + unit + ", beyond the linearised relative motion (at most 10% of the " +
                             (speed ? "orbital speed " : "orbit radius ") + to_str(scale) + unit + ")");
  };
  const auto within_range = [&](double r_max_m, const std::string& field, const std::string& value,
                                const std::string& what_max) { within_scale(r_max_m, false, field, value, what_max); };
  if (s.relative_motion == RelativeMotion::FixedInertial) {
    g.field = "fixed_offset_N_m";
    g.min_separation_m = s.fixed_offset_N_m.norm();
    // The fixed offset's LROE output X_m (found by fuzz_simulate: an offset of 1.8e308 m gave inf).
    within_range(g.min_separation_m, g.field, "[" + to_str(s.fixed_offset_N_m.transpose()) + "] m",
                 "the offset has |r|");
    what = "the fixed inertial offset |fixed_offset_N_m|";
  } else if (X_r || s.orbit == OrbitKind::Custom) {
    const Vector6d X = X_r ? *X_r : s.X_r_m;
    g.field = s.orbit == OrbitKind::Custom ? "X_r_m"
              : s.orbit == OrbitKind::Optimized ? "optimizer.r_star_m (optimized X_r)"
                                                : "optimizer.r_star_m (lead-follower X_r)";
    g.min_separation_m = min_reference_separation_m(X, s.mean_motion_rad_s, s.hours * 3600.0, &g.at_time_s);
    within_range(max_reference_distance_m(X, s.mean_motion_rad_s, s.hours * 3600.0), g.field,
                 "[" + to_str(X.transpose()) + "] m", "the reference orbit reaches |r|");
    what = "the reference orbit X_r = [" + to_str(X.transpose()) + "] m at t = " + to_str(g.at_time_s) + " s";
  } else {
    g.field = "optimizer.r_star_m";
    g.min_separation_m = s.optimizer.r_star_m;
    what = std::string(s.orbit == OrbitKind::Optimized ? "the optimized orbit (min |r| = r* by construction)"
                                                       : "the lead-follower orbit (along-track offset r*)");
  }
  const std::string numbers = "min |r| = " + to_str(g.min_separation_m) + " m on " + what +
                              "; contact distance = target bounding sphere " + to_str(g.target_bound_m) +
                              " m (truth_spheres = " + std::to_string(s.truth_spheres) +
                              ", about the CM) + servicer_radius_m " + to_str(g.servicer_radius_m) + " m = " +
                              to_str(g.contact_m) + " m";
  // The initial relative state and the hold point, likewise (found by fuzz_simulate:
  // v0_H_m_s = (1e50, 1.8e308, 0) m/s passed and the first Hill-frame transform gave a NaN
  // separation): positions within 10% of the orbit radius, speeds within 10% of the orbital speed.
  if (s.hold_N_m) within_range(s.hold_N_m->norm(), "hold_N_m", to_str(s.hold_N_m->norm()) + " m", "the hold point has |r|");
  if (s.r0_H_m) within_range(s.r0_H_m->norm(), "r0_H_m", to_str(s.r0_H_m->norm()) + " m", "the initial position has |r|");
  if (s.v0_H_m_s)
    within_scale(s.v0_H_m_s->norm(), true, "v0_H_m_s", to_str(s.v0_H_m_s->norm()) + " m/s", "the initial velocity has |v|");
  if (s.hold_N_m && !(s.hold_N_m->norm() >= keep_out_distance_m(s)))
    throw InvalidInput("hold_N_m", to_str(s.hold_N_m->norm()) + " m",
                       "the hold point is inside the keep-out distance " + to_str(keep_out_distance_m(s)) + " m");
  if (s.guidance == "hold" && s.hold_distance_m != 0 && !(s.hold_distance_m >= keep_out_distance_m(s)))
    throw InvalidInput("hold_distance_m", to_str(s.hold_distance_m) + " m",
                       "the hold distance is inside the keep-out distance " + to_str(keep_out_distance_m(s)) + " m");
  if (s.guidance == "hold")
    within_range(hold_guidance_distance_m(s), "hold_distance_m", to_str(hold_guidance_distance_m(s)) + " m",
                 "the hold distance is");
  if (s.r0_H_m && !(s.r0_H_m->norm() > g.contact_m))
    throw InvalidInput("r0_H_m", to_str(s.r0_H_m->norm()) + " m",
                       "the initial servicer position is within the contact distance " + to_str(g.contact_m) + " m");
  if (!(g.min_separation_m > g.contact_m))
    throw InvalidInput(g.field + ", servicer_radius_m", to_str(g.min_separation_m) + " m, " + to_str(s.servicer_radius_m) + " m",
                       "the servicer can touch the target for some target orientation: " + numbers);
  if (s.keep_out_m != 0 && !(s.keep_out_m > g.contact_m))
    throw InvalidInput("keep_out_m", to_str(s.keep_out_m) + " m",
                       "the keep-out distance must exceed the contact distance: target bounding sphere " +
                           to_str(g.target_bound_m) + " m + servicer_radius_m " + to_str(g.servicer_radius_m) +
                           " m = " + to_str(g.contact_m) + " m (0: the contact distance + 1.28 m)");
  if (g.min_separation_m < kGeometryWarnRatio * g.contact_m)
    g.warnings.push_back("close geometry (" + g.field + "): " + numbers + "; clearance " +
                         to_str(g.min_separation_m - g.contact_m) + " m is under " +
                         to_str(100 * (kGeometryWarnRatio - 1)) + "% of the contact distance");
  return g;
}

}  // namespace touchless
