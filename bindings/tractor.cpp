// SPDX-License-Identifier: BSD-3-Clause
// The electrostatic tractor (include/touchless/tractor.hpp, docs/tractor.md): TugSettings,
// run_tug, the two tug laws for given states, the ephemerides.
#include "bindings.hpp"
#include "touchless/mission.hpp"
#include "touchless/tractor.hpp"

namespace touchless::python {

namespace {
using namespace touchless::tractor;

TugInput law_input(const Vector3d& r_S_N, const Vector3d& v_S_N, const Vector3d& r_T_N, const Vector3d& v_T_N,
                   const Vector3d& sigma_BN, const Vector3d& F_es_S_N, double m_S_kg, double m_T_kg, double mu_m3_s2,
                   const Vector3d& a_diff_N) {
  TugInput in;
  in.r_S_N = r_S_N;
  in.v_S_N = v_S_N;
  in.r_T_N = r_T_N;
  in.v_T_N = v_T_N;
  in.sigma_BN = sigma_BN;
  in.F_es_S_N = F_es_S_N;
  in.m_S_kg = m_S_kg;
  in.m_T_kg = m_T_kg;
  in.mu_m3_s2 = mu_m3_s2;
  in.a_diff_N = a_diff_N;
  return in;
}

py::dict result_dict(const TugResult& r) {
  py::dict d;
  d["status"] = r.status;
  d["message"] = r.message;
  d["samples"] = r.samples;
  d["columns"] = py::tuple(py::cast(tug_columns()));
  d["t_end_s"] = r.t_end_s;
  d["delta_a_m"] = r.delta_a_m;
  d["dv_S_m_s"] = r.dv_S_m_s;
  d["dv_T_m_s"] = r.dv_T_m_s;
  d["propellant_kg"] = r.propellant_kg;
  d["min_separation_m"] = r.min_separation_m;
  d["max_separation_m"] = r.max_separation_m;
  d["T_rot_ratio"] = r.T_rot_ratio;
  d["steps"] = r.steps;
  d["rhs_evals"] = r.rhs_evals;
  d["wall_s"] = r.wall_s;
  py::list phases;  // every field of PhaseSummary, from its one list (visit_members)
  for (const auto& p : r.phases) phases.append(fields_dict(p));
  d["phases"] = phases;
  return d;
}

py::dict law_output(const TugOutput& o) {
  py::dict d;
  d["thrust_N"] = o.thrust_N;
  d["thrust_B"] = o.thrust_B;
  d["X"] = o.X;
  d["Xdot"] = o.Xdot;
  return d;
}

TugGains law_gains(const Eigen::Matrix3d& K, const Eigen::Matrix3d& P, double L_r_m, double theta_r_rad,
                   double phi_r_rad) {
  TugGains g;
  g.K = K;
  g.P = P;
  g.L_r_m = L_r_m;
  g.theta_r_rad = theta_r_rad;
  g.phi_r_rad = phi_r_rad;
  return g;
}
}  // namespace

void bind_tractor(py::module_& m) {
  using namespace touchless::tractor;
  py::class_<TugSettings> cls(m, "TugSettings",
                              "Every parameter of an electrostatic-tractor run (docs/tractor.md §3); the\n"
                              "defaults are the reference simulator's reorbit scenario with the engine's GM.");
  // omega0_deg_s: the same alias as the Scenario's (the tumble in deg/s, stored in rad/s).
  Fields<TugSettings>(cls).add_all().alias("omega0_deg_s", "omega0_BN_B_rad_s").finish(&tractor::validate);
  cls.def_property(
      "omega0_deg_s", [](const TugSettings& s) { return Eigen::Vector3d(s.omega0_BN_B_rad_s / touchless::kDeg); },
      [](TugSettings& s, const py::object& v) {
        s.omega0_BN_B_rad_s = cast_field<Eigen::Vector3d>("omega0_deg_s", v) * touchless::kDeg;
      },
      "[deg/s] omega0_BN_B_rad_s in degrees per second (an alias, not stored separately)");
  cls.def("validate", [](const TugSettings& s) { tractor::validate(s); },
          "Raises ValueError naming the field for anything a run cannot start from.");
  cls.def("keep_out_distance_m", [](const TugSettings& s) { return keep_out_distance_m(s); },
          "[m] the smallest tug distance allowed (keep_out_m, or the radii sum + 1.28 m).");

  m.def("reference_tug_scenario", &reference_scenario,
        "The reference simulator's scenarioDebrisReorbitET: its GM (createEarth) and k_c, the\n"
        "reference tug law.");
  m.attr("tug_columns") = py::tuple(py::cast(tug_columns()));
  m.def(
      "run_tug",
      [](const TugSettings& s) {
        TugResult r;
        {
          py::gil_scoped_release nogil;
          r = run_tug(s);
        }
        return result_dict(r);
      },
      py::arg("settings"),
      "Runs the tug (docs/tractor.md §3); a dict with status, message, samples (rows, columns\n"
      "tug_columns), the summary and phases. Bad settings raise ValueError naming the field.");

  py::class_<TugPhase> phase(m, "TugPhase", "One phase of a mission (docs/tractor.md §3.2).");
  Fields<TugPhase>(phase).add_all().finish(nullptr);
  m.def(
      "run_mission",
      [](const TugSettings& s, const std::vector<TugPhase>& phases) {
        TugResult r;
        {
          py::gil_scoped_release nogil;
          r = run_mission(s, phases);
        }
        return result_dict(r);
      },
      py::arg("settings"), py::arg("phases"),
      "Runs the phases in order in one integration (docs/tractor.md §3.2); the same dict as\n"
      "run_tug. A phase that cannot run raises ValueError naming phases[i].field.");

  const char* law_doc_ref =
      "The reference simulator's etSphericalControl for one state, quirks included (no checks,\n"
      "no angle wrapping, CW with n from the osculating a): {thrust_N, thrust_B, X, Xdot}.";
  m.def(
      "et_spherical_reference",
      [](const Vector3d& r_S_N, const Vector3d& v_S_N, const Vector3d& r_T_N, const Vector3d& v_T_N,
         const Vector3d& sigma_BN, const Vector3d& F_es_S_N, double m_S_kg, double m_T_kg, double mu_m3_s2,
         const Eigen::Matrix3d& K, const Eigen::Matrix3d& P, double L_r_m, double theta_r_rad, double phi_r_rad) {
        return law_output(et_spherical_reference(
            law_input(r_S_N, v_S_N, r_T_N, v_T_N, sigma_BN, F_es_S_N, m_S_kg, m_T_kg, mu_m3_s2, Vector3d::Zero()),
            law_gains(K, P, L_r_m, theta_r_rad, phi_r_rad)));
      },
      py::arg("r_S_N"), py::arg("v_S_N"), py::arg("r_T_N"), py::arg("v_T_N"), py::arg("sigma_BN"),
      py::arg("F_es_S_N"), py::arg("m_S_kg"), py::arg("m_T_kg"), py::arg("mu_m3_s2"), py::arg("K"), py::arg("P"),
      py::arg("L_r_m"), py::arg("theta_r_rad") = 0.0, py::arg("phi_r_rad") = 0.0, law_doc_ref);
  m.def(
      "tug_thrust",
      [](const Vector3d& r_S_N, const Vector3d& v_S_N, const Vector3d& r_T_N, const Vector3d& v_T_N,
         const Vector3d& sigma_BN, const Vector3d& F_es_S_N, double m_S_kg, double m_T_kg, double mu_m3_s2,
         const Eigen::Matrix3d& K, const Eigen::Matrix3d& P, double L_r_m, double theta_r_rad, double phi_r_rad,
         const Vector3d& a_diff_N) {
        check_gain("K", K);
        check_gain("P", P);
        touchless::detail::require_positive("L_r_m", L_r_m);
        return law_output(tug_thrust(
            law_input(r_S_N, v_S_N, r_T_N, v_T_N, sigma_BN, F_es_S_N, m_S_kg, m_T_kg, mu_m3_s2, a_diff_N),
            law_gains(K, P, L_r_m, theta_r_rad, phi_r_rad)));
      },
      py::arg("r_S_N"), py::arg("v_S_N"), py::arg("r_T_N"), py::arg("v_T_N"), py::arg("sigma_BN"),
      py::arg("F_es_S_N"), py::arg("m_S_kg"), py::arg("m_T_kg"), py::arg("mu_m3_s2"), py::arg("K"), py::arg("P"),
      py::arg("L_r_m"), py::arg("theta_r_rad") = 0.0, py::arg("phi_r_rad") = 0.0,
      py::arg("a_diff_N") = Vector3d::Zero(),
      "The engine's tug law for one state (docs/tractor.md §2.2): gains symmetric positive\n"
      "definite, exact relative dynamics fed forward; inputs checked (ValueError naming the field).");
  m.def(
      "run_removal",
      [](const Scenario& detumble, const TugSettings& s, const std::vector<TugPhase>& phases) {
        RemovalResult r;
        {
          py::gil_scoped_release nogil;
          r = run_removal(detumble, s, phases);
        }
        py::dict d = result_dict(r.mission);
        d["detumble"] = py::cast(std::move(r.detumble));
        return d;
      },
      py::arg("detumble"), py::arg("settings"), py::arg("phases"),
      "Runs a removal (docs/tractor.md §3.3): the detumble scenario on the detumble engine (its\n"
      "stop_T_ratio the exit, its hours the longest time), then the phases on the tug engine from\n"
      "the state it left. The dict of run_mission (phases[0] the detumble's) and 'detumble', the\n"
      "detumble engine's Result. Bad input raises ValueError naming the field before anything runs.");
  m.attr("phase_summary_field_names") = field_names_of<PhaseSummary>();
  m.def("sun_position_N", &sun_position_N, py::arg("mjd"), "[m] low-precision geocentric Sun (J2000 equator).");
  m.def("moon_position_N", &moon_position_N, py::arg("mjd"), "[m] low-precision geocentric Moon (J2000 equator).");
  m.def(
      "relative_gravity",
      [](double mu, const Vector3d& r_T_N, const Vector3d& rho_N) { return relative_gravity(mu, r_T_N, rho_N); },
      py::arg("mu"), py::arg("r_T_N"), py::arg("rho_N"),
      "[m/s^2] g(r_T) - g(r_T - rho), point-mass gravity, without cancellation (Battin's f(q)).");
}

}  // namespace touchless::python
