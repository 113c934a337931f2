// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Contact geometry checked before a run: can the reference orbit bring the servicer into
// contact with the target for some target orientation?
//
// The target tumbles, so any orientation is possible: its truth sphere model is bounded by
// the sphere about the true CM of radius R_B = max_i (|rho_i| + R_i). The servicer sphere
// (radius R_S) cannot touch the target as long as |r| > R_B + R_S. The check compares that
// contact distance with the minimum of |r| over the reference orbit:
//   - optimized orbit: r* (optimizer.r_star_m) by construction; once the optimizer has run,
//     the resolved X_r is sampled densely as well,
//   - lead-follower: the along-track offset r*,
//   - custom X_r_m: the orbit sampled densely over the run (with a drift x_off != 0) or one
//     period, the minimum refined by golden-section search,
//   - fixed-inertial: |fixed_offset_N_m|.
// At or below the contact distance the scenario is refused (InvalidInput, numbers in the
// message); below kGeometryWarnRatio times the contact distance it runs with a warning
// (Result::warnings; a touchless.GeometryWarning in Python).
#include <Eigen/Core>
#include <string>
#include <vector>

#include "touchless/orbit.hpp"
#include "touchless/scenario.hpp"

namespace touchless {

//! Warning band: min |r| < ratio * contact distance warns. The paper's scenarios
//! (17.5 m, 2 m servicer, 3-sphere box-and-panel: contact 12.2 m, ratio 1.43) do not warn.
inline constexpr double kGeometryWarnRatio = 1.25;

struct GeometryCheck {
  double target_bound_m = 0;     //!< [m] bounding sphere of the truth model about the true CM
  double servicer_radius_m = 0;  //!< [m]
  double contact_m = 0;          //!< [m] target_bound_m + servicer_radius_m
  double min_separation_m = 0;   //!< [m] min |r| over the reference (servicer centre to target CM)
  double at_time_s = 0;          //!< [s] where the minimum is (0 where it is constant)
  std::string field;             //!< the scenario field that sets min_separation_m
  std::vector<std::string> warnings;
};

//! max_i (|rho_i| + R_i) [m] of the scenario's truth sphere model, rho_i from the true CM.
double target_bounding_radius_m(const Scenario& s);

//! Margin of the default keep-out distance over the contact distance [m]: the box-and-panel's
//! 3-sphere truth has contact at 11.22 m, so its keep-out is 12.5 m.
inline constexpr double kKeepOutMargin_m = 1.28;
//! [m] The keep-out distance in use: Scenario::keep_out_m, or for 0 the contact distance
//! (target bounding sphere + servicer radius) + kKeepOutMargin_m.
double keep_out_distance_m(const Scenario& s);
//! [m] The hold distance of guidance "hold": Scenario::hold_distance_m, or for 0 1.02 times
//! the keep-out distance (the margin keeps the held servicer's small excursions outside it).
double hold_guidance_distance_m(const Scenario& s);

//! Minimum of |r_H(t)| [m] over 0 <= t <= duration_s on the LROE reference X (eq 12);
//! t_min_s receives where. One period suffices when x_off = 0 (no along-track drift).
double min_reference_separation_m(const Vector6d& X_m, double n_rad_s, double duration_s, double* t_min_s = nullptr);

//! Checks the scenario's reference geometry (see above). X_r: the resolved reference orbit
//! (after the optimizer) if known. Throws InvalidInput naming the fields on contact.
GeometryCheck check_geometry(const Scenario& s, const Vector6d* X_r_resolved = nullptr);

}  // namespace touchless
