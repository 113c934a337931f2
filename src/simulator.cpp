// SPDX-License-Identifier: BSD-3-Clause
// Scenario runner: dispatch of simulate() to the fixed-size event loop (simulator_impl.hpp)
// for the sphere counts, docs/model.md §3-§5, §8. The integrator is in integrator.cpp.
#include "touchless/simulator.hpp"

#include <string>
#include <vector>

#include "touchless/geometry.hpp"
#include "touchless/optimizer.hpp"
#include "touchless/simulator_impl.hpp"
#include "touchless/tabulated.hpp"

namespace touchless {

namespace {

using sim::Clock;

template <int NT, int NC>
Result run_fixed(const Scenario& s, const Vector6d& X_r, const MassProperties& mp, const ProgressFn& progress) {
  // The controller's model: its spheres and the servicer both measured from the CM it
  // believes in (docs/model.md §5), so its torque is about that point.
  const Eigen::Vector3d cm_ctrl = s.believed_cm_B_m.value_or(mp.cm_B_m);
  return simulate_model(s, mp, msm_interaction(s, shifted_to<NT>(truth_spheres_from_O(s), mp.cm_B_m, "truth_model")),
                        msm_interaction(s, shifted_to<NC>(control_spheres_from_O(s), cm_ctrl, "control_model")), X_r,
                        progress);
}

// A truth with a servicer of several spheres: dynamic sizes on both sides.
template <int NC>
Result run_multi_servicer(const Scenario& s, const Vector6d& X_r, const MassProperties& mp,
                          const ProgressFn& progress) {
  const Eigen::Vector3d cm_ctrl = s.believed_cm_B_m.value_or(mp.cm_B_m);
  return simulate_model(
      s, mp,
      msm_interaction_multi_servicer(s, shifted_to<Eigen::Dynamic>(truth_spheres_from_O(s), mp.cm_B_m, "truth_model")),
      msm_interaction(s, shifted_to<NC>(control_spheres_from_O(s), cm_ctrl, "control_model")), X_r, progress);
}

// A tabulated truth (Scenario::truth_table, tabulated.hpp), any servicer model.
template <int NC>
Result run_tabulated(const Scenario& s, const Vector6d& X_r, const MassProperties& mp, const ProgressFn& progress) {
  const Eigen::Vector3d cm_ctrl = s.believed_cm_B_m.value_or(mp.cm_B_m);
  TabulatedInteraction truth = scenario_tabulated_truth(s);
  check_table_domain(s, truth.table(), X_r);
  return simulate_model(s, mp, std::move(truth),
                        msm_interaction(s, shifted_to<NC>(control_spheres_from_O(s), cm_ctrl, "control_model")), X_r,
                        progress);
}

// Sphere counts 1, 2, 3 on fixed sizes, every other count on Eigen::Dynamic.
template <int NT>
Result run_truth(const Scenario& s, const Vector6d& X_r, const MassProperties& mp, const ProgressFn& progress) {
  switch (control_sphere_count(s)) {
    case 1: return run_fixed<NT, 1>(s, X_r, mp, progress);
    case 2: return run_fixed<NT, 2>(s, X_r, mp, progress);
    case 3: return run_fixed<NT, 3>(s, X_r, mp, progress);
    default: return run_fixed<NT, Eigen::Dynamic>(s, X_r, mp, progress);
  }
}

}  // namespace

Vector6d resolve_reference_orbit(const Scenario& s) {
  switch (s.orbit) {
    case OrbitKind::LeadFollower: {
      Vector6d X;
      X << 0, 0, 0, s.optimizer.r_star_m, 0, 0;
      return X;
    }
    case OrbitKind::Optimized:
      return optimize_orbit(initial_momentum_N(s), s.mean_motion_rad_s, s.optimizer).X_r_m;
    default:
      return s.X_r_m;
  }
}

Result simulate(const Scenario& s, const ProgressFn& progress) {
  validate(s);
  const MassProperties mp = target_mass_properties(s);
  const bool orbit = s.relative_motion == RelativeMotion::Orbit;
  const Vector6d X_r = orbit ? resolve_reference_orbit(s) : s.X_r_m;
  // validate() checked the contact geometry with r*; the resolved orbit is checked densely.
  const std::vector<std::string> warnings = check_geometry(s, orbit ? &X_r : nullptr).warnings;
  const auto dispatch = [&] {
    if (!s.truth_table.empty()) switch (control_sphere_count(s)) {
        case 1: return run_tabulated<1>(s, X_r, mp, progress);
        case 2: return run_tabulated<2>(s, X_r, mp, progress);
        case 3: return run_tabulated<3>(s, X_r, mp, progress);
        default: return run_tabulated<Eigen::Dynamic>(s, X_r, mp, progress);
      }
    if (s.servicer_spheres > 1) switch (control_sphere_count(s)) {
        case 1: return run_multi_servicer<1>(s, X_r, mp, progress);
        case 2: return run_multi_servicer<2>(s, X_r, mp, progress);
        case 3: return run_multi_servicer<3>(s, X_r, mp, progress);
        default: return run_multi_servicer<Eigen::Dynamic>(s, X_r, mp, progress);
      }
    switch (truth_sphere_count(s)) {
      case 1: return run_truth<1>(s, X_r, mp, progress);
      case 2: return run_truth<2>(s, X_r, mp, progress);
      case 3: return run_truth<3>(s, X_r, mp, progress);
      default: return run_truth<Eigen::Dynamic>(s, X_r, mp, progress);
    }
  };
  try {
    Result r = dispatch();
    r.warnings = warnings;
    return r;
  } catch (const SimulationError& e) {
    Result partial = e.partial();
    partial.warnings = warnings;
    throw SimulationError(e.what(), std::move(partial));
  }
}

}  // namespace touchless
