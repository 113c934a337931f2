// SPDX-License-Identifier: BSD-3-Clause
// Charging dynamics (docs/charging.md): the parameter structs, the current laws, the implicit
// propagation and the equilibria, as touchless._core.charging.
#include <optional>

#include "bindings.hpp"
#include "touchless/charging.hpp"
#include "touchless/mass.hpp"

namespace touchless::python {

namespace {

using namespace touchless::charging;

inline constexpr EnumNames<IonLaw, 2> kIonLawNames{{{IonLaw::Reference, "reference"}, {IonLaw::Drifting, "drifting"}}};

template <class C>
void bind_params(py::module_& m, const char* name, const char* doc, void (*validate_fn)(const C&)) {
  py::class_<C> cls(m, name, doc);
  Fields<C>(cls).add_all().finish(validate_fn);
}

py::dict currents_dict(const Currents& c, bool with_emitter) {
  py::dict d;
  d["plasma_electron"] = c.plasma_electron_A;
  d["plasma_ion"] = c.plasma_ion_A;
  d["photoelectric"] = c.photoelectric_A;
  d["electron_beam"] = c.electron_beam_A;
  if (with_emitter) d["emitter"] = c.emitter_A;
  return d;
}

//! Builds and validates a System from the Python arguments.
System make_system(const Plasma& env, const Craft& s, const Craft& t, const std::optional<Beam>& beam,
                   const std::optional<Emitter>& emitter, const std::optional<Tracking>& tracking,
                   const std::optional<Eigen::Matrix2d>& C_F, const py::object& ion_law) {
  System sys;
  sys.plasma = env;
  sys.servicer = s;
  sys.target = t;
  if (beam) sys.beam = *beam;
  if (emitter) sys.emitter = *emitter;
  if (tracking) sys.tracking = *tracking;
  if (C_F) sys.C_F = *C_F;
  sys.laws.ion = enum_from_python(kIonLawNames, "ion_law", ion_law);
  validate(sys);
  return sys;
}

}  // namespace

void bind_charging(py::module_& parent) {
  py::module_ m = parent.def_submodule("charging", "Charging dynamics (docs/charging.md).");
  bind_params<Plasma>(m, "Plasma", "Ambient plasma and sunlight (docs/charging.md §2).",
                      [](const Plasma& p) { validate(p, "plasma"); });
  bind_params<Craft>(m, "Craft", "One craft as the current laws see it (docs/charging.md §2).",
                     [](const Craft& c) { validate(c, "craft"); });
  bind_params<Beam>(m, "Beam", "Electron beam servicer -> target (docs/charging.md §2).",
                    [](const Beam& b) { validate(b, "beam"); });
  bind_params<Emitter>(m, "Emitter", "Servicer emitter into the ambient (docs/charging.md §2).",
                       [](const Emitter& e) { validate(e, "emitter"); });
  bind_params<Tracking>(m, "Tracking", "Potential tracking loop (docs/charging.md §5).",
                        [](const Tracking& k) { validate(k, "tracking"); });

  m.def(
      "currents",
      [](const Plasma& env, const Craft& s, const Craft& t, const std::optional<Beam>& beam, double phi_S_V,
         double phi_T_V, const std::optional<Emitter>& emitter, const std::optional<Tracking>& tracking,
         const std::optional<Eigen::Matrix2d>& C_F, const py::object& ion_law) {
        const System sys = make_system(env, s, t, beam, emitter, tracking, C_F, ion_law);
        touchless::detail::require_finite("phi_S_V", phi_S_V);
        touchless::detail::require_finite("phi_T_V", phi_T_V);
        const CurrentSet c = currents(sys, phi_S_V, phi_T_V);
        const bool em = emitter.has_value() || (tracking && tracking->on);
        py::dict d;
        d["servicer"] = currents_dict(c.servicer, em);
        d["target"] = currents_dict(c.target, em);
        if (tracking && tracking->on) {
          d["I_beam_A"] = c.I_beam_cmd_A;
          d["I_emitter_A"] = c.I_emitter_cmd_A;
          d["beam_power_W"] = c.beam_power_W;
          d["emitter_power_W"] = c.emitter_power_W;
        }
        return d;
      },
      py::arg("env"), py::arg("servicer"), py::arg("target"), py::arg("beam"), py::arg("phi_S_V"), py::arg("phi_T_V"),
      py::arg("emitter") = py::none(), py::arg("tracking") = py::none(), py::arg("capacitance_F") = py::none(),
      py::arg("ion_law") = "reference",
      "Every current term [A] on both craft at the potentials (positive raises the potential).");

  m.def(
      "propagate",
      [](const Plasma& env, const Craft& s, const Craft& t, const std::optional<Beam>& beam, double phi0_S_V,
         double phi0_T_V, const Eigen::VectorXd& t_s, const std::optional<Emitter>& emitter,
         const std::optional<Tracking>& tracking, const std::optional<Eigen::Matrix2d>& C_F, const py::object& ion_law,
         double rtol, double atol_V, double max_step_s) {
        const System sys = make_system(env, s, t, beam, emitter, tracking, C_F, ion_law);
        StepSettings st;
        touchless::detail::require_positive("rtol", rtol);
        touchless::detail::require_positive("atol_V", atol_V);
        touchless::detail::require_nonnegative("max_step_s", max_step_s);
        st.rtol = rtol, st.atol_V = atol_V, st.max_step_s = max_step_s;
        PropagationStats stats;
        Eigen::Matrix<double, Eigen::Dynamic, 2> phi;
        {
          py::gil_scoped_release nogil;
          phi = propagate(sys, phi0_S_V, phi0_T_V, t_s, st, &stats);
        }
        py::dict d;
        d["t_s"] = t_s;
        d["phi_S_V"] = Eigen::VectorXd(phi.col(0));
        d["phi_T_V"] = Eigen::VectorXd(phi.col(1));
        py::dict sd;
        sd["steps"] = stats.steps;
        sd["rejected"] = stats.rejected;
        sd["newton_iters"] = stats.newton_iters;
        sd["beam_energy_J"] = stats.beam_energy_J;
        sd["emitter_energy_J"] = stats.emitter_energy_J;
        sd["beam_power_peak_W"] = stats.beam_power_peak_W;
        sd["emitter_power_peak_W"] = stats.emitter_power_peak_W;
        d["stats"] = sd;
        return d;
      },
      py::arg("env"), py::arg("servicer"), py::arg("target"), py::arg("beam"), py::arg("phi0_S_V"),
      py::arg("phi0_T_V"), py::arg("t_s"), py::arg("emitter") = py::none(), py::arg("tracking") = py::none(),
      py::arg("capacitance_F") = py::none(), py::arg("ion_law") = "reference", py::arg("rtol") = 1e-10,
      py::arg("atol_V") = 1e-9, py::arg("max_step_s") = 0.0,
      "Potentials [V] at the times t_s [s] from (phi0_S_V, phi0_T_V) at t = 0 (L-stable SDIRK).");

  m.def(
      "equilibrium",
      [](const Plasma& env, const Craft& s, const Craft& t, const std::optional<Beam>& beam,
         const std::optional<Emitter>& emitter, const std::optional<Tracking>& tracking,
         const std::optional<Eigen::Matrix2d>& C_F, const py::object& ion_law, double bound_V) {
        const System sys = make_system(env, s, t, beam, emitter, tracking, C_F, ion_law);
        const Equilibrium eq = equilibrium(sys, bound_V);
        py::dict d;
        d["found"] = eq.found;
        d["phi_S_V"] = eq.found ? py::object(py::float_(eq.phi_V(0))) : py::object(py::none());
        d["phi_T_V"] = eq.found ? py::object(py::float_(eq.phi_V(1))) : py::object(py::none());
        d["reason"] = eq.reason;
        return d;
      },
      py::arg("env"), py::arg("servicer"), py::arg("target"), py::arg("beam") = py::none(),
      py::arg("emitter") = py::none(), py::arg("tracking") = py::none(), py::arg("capacitance_F") = py::none(),
      py::arg("ion_law") = "reference", py::arg("bound_V") = 1e8,
      "Settled potentials (both total currents zero), or found = False with the reason.");

  m.def(
      "msm_capacitance",
      [](const Eigen::VectorXd& R, const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>& P,
         double servicer_radius_m, const Eigen::Vector3d& r_ST_B, double k_c) {
        const SphereSet<Eigen::Dynamic> target(R, Eigen::Matrix3Xd(P.transpose()), "target");
        const SphereSet<1> serv(VectorN<1>::Constant(servicer_radius_m), Positions<1>::Zero(), "servicer");
        const MsmInteraction<Eigen::Dynamic, 1> msm(target, serv, k_c);
        return msm_capacitance_F(msm, r_ST_B);
      },
      py::arg("target_radius_m"), py::arg("target_position_B_m"), py::arg("servicer_radius_m"), py::arg("r_ST_B_m"),
      py::arg("k_c") = kCoulomb, "Two-body MSM capacitance matrix [F] (servicer first).");

  // Sunlit areas (docs/charging.md §6): the laws the engine uses at each switch.
  m.def("projected_area_m2", &projected_area_m2, py::arg("face_areas_m2"), py::arg("u_B"),
        "[m^2] sum_k |u_k| A_k: the projected area of boxes with face-pair areas A along the unit direction u.");
  m.def("box_and_panel_face_areas_m2", &box_and_panel_face_areas_m2,
        "[m^2] the box-and-panel's face-pair areas (bus + panel) normal to x, y, z of B.");
  m.def(
      "cylinder_projected_area_m2",
      [](const Eigen::Vector3d& u, double diameter_m, double length_m) {
        return cylinder_projected_area_m2(diameter_m, length_m, u);
      },
      py::arg("u_B"), py::arg("diameter_m") = kCylinderDiameterM, py::arg("length_m") = kCylinderLengthM,
      "[m^2] projected area of the cylinder (axis z of B) along the unit direction u.");

  m.attr("elementary_charge_C") = kElementaryCharge_C;
  m.attr("electron_mass_kg") = kElectronMass_kg;
  m.attr("proton_mass_kg") = kProtonMass_kg;
}

}  // namespace touchless::python
