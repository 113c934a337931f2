// SPDX-License-Identifier: BSD-3-Clause
// The scenario's tabulated truth (tabulated.hpp, docs/fields.md "Tabulated interactions"):
// the truth and servicer models a table replaces, its key, building and checking it.
#include <algorithm>
#include <sstream>

#include "touchless/geometry.hpp"
#include "touchless/mass.hpp"
#include "touchless/orbit.hpp"
#include "touchless/scenario.hpp"
#include "touchless/tabulated.hpp"

namespace touchless {

// --- The scenario's tabulated truth ---

SphereSet<Eigen::Dynamic> scenario_truth_target(const Scenario& s) {
  return truth_spheres_from_O(s).shifted(target_mass_properties(s).cm_B_m);
}

SphereSet<Eigen::Dynamic> scenario_truth_servicer(const Scenario& s) {
  if (s.servicer_spheres > 1) return servicer_surface_model(s.servicer_radius_m, s.servicer_spheres);
  return SphereSet<Eigen::Dynamic>(Eigen::VectorXd::Constant(1, s.servicer_radius_m), Eigen::Matrix3Xd::Zero(3, 1),
                                   "servicer");
}

std::uint64_t scenario_table_key(const Scenario& s, const TableGrid& grid) {
  return table_key(scenario_truth_target(s), scenario_truth_servicer(s), s.k_c, grid);
}

std::uint64_t source_table_key(const Scenario& s, const TableGrid& grid, const std::string& source) {
  // The same hash as table_key with the source's own identity in place of the sphere sets.
  const SphereSet<Eigen::Dynamic> none;  // empty: the source string identifies the model
  const Eigen::Vector3d cm = target_mass_properties(s).cm_B_m;
  std::ostringstream id;
  id.precision(17);
  id << source << "|target " << int(s.target) << "|cm " << cm[0] << ' ' << cm[1] << ' ' << cm[2] << "|servicer "
     << s.servicer_radius_m;
  return table_key(none, none, s.k_c, grid, id.str());
}

TableData build_scenario_table(const Scenario& s, const TableGrid& grid, int threads, const BuildProgress& progress,
                               long heldout) {
  const SphereSet<Eigen::Dynamic> target = scenario_truth_target(s), servicer = scenario_truth_servicer(s);
  const double contact = contact_distance_m(target, servicer);
  validate_grid(grid, contact);
  TableData t = build_table(msm_line_sampler(target, servicer, s.k_c), grid, threads, progress);
  const SamplerFactory sampler = msm_sampler(target, servicer, s.k_c);
  t.key = table_key(target, servicer, s.k_c, grid);
  t.k_c = s.k_c;
  t.contact_m = contact;
  double R = 0;
  for (Eigen::Index j = 0; j < servicer.size(); ++j) R = std::max(R, servicer.r_B().col(j).norm() + servicer.radius()[j]);
  t.servicer_radius_m = R;
  std::ostringstream d;
  d << "msm truth '" << (s.truth_model ? s.truth_model->name : "truth_spheres=" + std::to_string(s.truth_spheres))
    << "' (" << target.size() << " target spheres, from the true CM), servicer " << servicer.size()
    << " sphere(s) of outer radius " << R << " m, k_c " << s.k_c;
  t.description = d.str();
  const auto tab = std::make_shared<const TableData>(t);
  const TabulatedInteraction ti(tab);
  if (heldout > 0)
    t.accuracy = measure_accuracy(ti, sampler(), heldout, 12345, s.phi_max_V, s.phi_T_V == 0 ? -20e3 : s.phi_T_V);
  return t;
}

void check_table_domain(const Scenario& s, const TableData& t, const Vector6d& X_r) {
  const double lo = t.grid.r_min_m, hi = t.grid.r_max_m;
  const auto refuse = [&](const std::string& field, const std::string& value, double r) {
    throw OutsideTable(field, value,
                       "the servicer would be at |r| = " + detail::to_str(r) + " m, outside the domain [" +
                           detail::to_str(lo) + ", " + detail::to_str(hi) + "] m of truth_table " + s.truth_table +
                           ": a table never extrapolates; build one with a wider domain");
  };
  if (s.relative_motion == RelativeMotion::FixedInertial) {
    const double r = s.fixed_offset_N_m.norm();
    if (!(r >= lo && r <= hi)) refuse("fixed_offset_N_m", detail::to_str(s.fixed_offset_N_m.transpose()), r);
    return;
  }
  // The controlled motion departs from its reference (the hold point, the reference orbit), and
  // the orbit is checked at samples: a reference that grazes the shell's edge would leave it
  // part-way through the run (found by the fidelity study at r* = r_min). So a reference
  // must keep kTableDomainMargin (1 %) of the radii inside.
  const double lo_ref = lo * (1 + kTableDomainMargin), hi_ref = hi * (1 - kTableDomainMargin);
  const auto refuse_reference = [&](const std::string& field, const std::string& value, double r) {
    throw OutsideTable(field, value,
                       "the reference motion comes to |r| = " + detail::to_str(r) + " m, within 1 % of the edges of " +
                           "the domain [" + detail::to_str(lo) + ", " + detail::to_str(hi) + "] m of truth_table " +
                           s.truth_table + " (the controlled motion departs from its reference; a table never " +
                           "extrapolates): keep the reference in [" + detail::to_str(lo_ref) + ", " +
                           detail::to_str(hi_ref) + "] m or build a table with a wider domain");
  };
  if (s.hold_N_m) {
    const double r = s.hold_N_m->norm();
    if (!(r >= lo_ref && r <= hi_ref)) refuse_reference("hold_N_m", detail::to_str(s.hold_N_m->transpose()), r);
  }
  if (s.guidance == "hold") {  // held at hold_guidance_distance_m after each slew
    const double r = hold_guidance_distance_m(s);
    if (!(r >= lo_ref && r <= hi_ref)) refuse_reference("hold_distance_m", detail::to_str(r) + " m", r);
  }
  // A transfer, or a hold from t = 0: guarded at every evaluation ("stall" flies X_r first).
  if (s.r0_H_m || s.hold_N_m || (s.guidance == "hold" && s.replan_when == "always")) return;
  // The reference orbit over the run (one period without along-track drift), 200 samples a period.
  const double n = s.mean_motion_rad_s, period = 2 * kPi / n;
  const double span = X_r[2] == 0 ? std::min(s.hours * 3600.0, period) : s.hours * 3600.0;  // X_r[2]: x_off
  const int samples = int(std::min(20000.0, std::max(200.0, 200.0 * span / period)));
  for (int k = 0; k <= samples; ++k) {
    Eigen::Vector3d r, v;
    lroe_to_rv(X_r, n, span * k / samples, r, v);
    const double d = r.norm();
    if (!(d >= lo_ref && d <= hi_ref)) refuse_reference("X_r_m", detail::to_str(X_r.transpose()), d);
  }
}

TabulatedInteraction scenario_tabulated_truth(const Scenario& s) {
  const std::shared_ptr<const TableData> t = load_table_shared(s.truth_table);
  const std::uint64_t want =
      t->source == "msm" ? scenario_table_key(s, t->grid) : source_table_key(s, t->grid, t->source);
  if (t->key != want) {
    std::ostringstream m;
    m << "built for another " << (t->source == "msm" ? "truth model, servicer" : "target, servicer radius")
      << ", k_c or CM (table key " << std::hex << t->key
      << ", this scenario's " << want << "): rebuild it (touchless.tables)";
    throw InvalidInput("truth_table", s.truth_table, m.str());
  }
  return TabulatedInteraction(t);
}

}  // namespace touchless
