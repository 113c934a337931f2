// SPDX-License-Identifier: BSD-3-Clause
// Scenario: every parameter of docs/model.md with its default, the paper presets (docs/model.md §7).
// Enums are strings in Python; field names are the C++ member names (units in the name).
#include "touchless/geometry.hpp"
#include "bindings.hpp"
#include "touchless/scenario.hpp"

namespace touchless::python {

namespace {

void validate_scenario(const Scenario& s) { validate(s); }

}  // namespace

//! SphereModel -> {name, radius_m: [..], position_O_m: [[x, y, z], ..], provenance}; None if unset.
py::object sphere_model_to_python(const std::optional<SphereModel>& m) {
  if (!m) return py::none();
  py::dict d;
  d["name"] = m->name;
  py::list r;
  for (Eigen::Index i = 0; i < m->size(); ++i) r.append(m->radius_m[i]);
  py::list rows;
  for (Eigen::Index i = 0; i < m->size(); ++i) {
    py::list row;
    for (int a = 0; a < 3; ++a) row.append(m->position_O_m(a, i));
    rows.append(row);
  }
  d["radius_m"] = r;
  d["position_O_m"] = rows;
  d["provenance"] = m->provenance;
  return std::move(d);
}

static py::object as_array(const std::string& f, const py::handle& v) {
  try {
    return py::module_::import("numpy").attr("asarray")(v);
  } catch (py::error_already_set&) {
    throw py::value_error(f + " = " + repr_str(v) + ": not an array of numbers");
  }
}

static bool numeric_array(const py::object& a) {
  const std::string kind = a.attr("dtype").attr("kind").cast<std::string>();
  return kind == "f" || kind == "i" || kind == "u";
}

//! None or a dict {name, radius_m (n), position_O_m (n x 3), provenance}; ValueError naming
//! the field and key. Values are range-checked by validate().
std::optional<SphereModel> sphere_model_from_python(const std::string& field, const py::handle& v) {
  if (v.is_none()) return std::nullopt;
  if (!py::isinstance<py::dict>(v))
    throw py::value_error(field + " = " + repr_str(v) +
                          ": expected None or a dict {name, radius_m, position_O_m (n x 3), provenance}");
  SphereModel m;
  bool has_r = false, has_p = false;
  std::vector<double> radii;
  std::vector<std::vector<double>> pos;
  for (auto item : v.cast<py::dict>()) {
    const std::string key = py::str(item.first);
    const std::string f = field + "." + key;
    if (key == "name") {
      m.name = cast_field<std::string>(f, item.second);
    } else if (key == "provenance") {
      m.provenance = cast_field<std::string>(f, item.second);
    } else if (key == "radius_m") {
      const py::object a = as_array(f, item.second);
      if (a.attr("ndim").cast<int>() != 1 || !numeric_array(a))
        throw py::value_error(f + " = " + repr_str(item.second) + ": expected a sequence of numbers");
      radii = a.attr("astype")("float64").attr("tolist")().cast<std::vector<double>>();
      has_r = true;
    } else if (key == "position_O_m") {
      const py::object a = as_array(f, item.second);
      if (!numeric_array(a) || a.attr("ndim").cast<int>() != 2 || a.attr("shape")[py::int_(1)].cast<long>() != 3)
        throw py::value_error(f + " = " + repr_str(item.second) + ": expected an n x 3 array of [x, y, z] [m]");
      pos = a.attr("astype")("float64").attr("tolist")().cast<std::vector<std::vector<double>>>();
      has_p = true;
    } else {
      throw py::value_error(f + " = " + repr_str(item.second) +
                            ": unknown key; known: name, radius_m, position_O_m, provenance");
    }
  }
  if (!has_r) throw py::value_error(field + ": the model needs radius_m");
  if (!has_p) throw py::value_error(field + ": the model needs position_O_m");
  m.radius_m = Eigen::Map<const Eigen::VectorXd>(radii.data(), Eigen::Index(radii.size()));
  m.position_O_m.resize(3, Eigen::Index(pos.size()));
  for (std::size_t i = 0; i < pos.size(); ++i)
    for (int a = 0; a < 3; ++a) m.position_O_m(a, Eigen::Index(i)) = pos[i][std::size_t(a)];
  return m;
}


void bind_scenario(py::module_& m) {
  py::class_<Scenario> cls(m, "Scenario",
                           "Every parameter of a detumble run (docs/model.md; defaults are its DEFAULT choices).\n"
                           "Use touchless.scenario(name, **overrides) to build one from a preset; enums are\n"
                           "strings; validate() raises ValueError naming the field and the value.");
  Fields<Scenario>(cls)
      .add_all()
      .alias("omega0_deg_s", "omega0_BN_B_rad_s")
      .alias("omega_sat_deg_s", "omega_sat_rad_s")
      .finish(&validate_scenario);

  cls.def_property(
      "omega0_deg_s", [](const Scenario& s) { return Eigen::Vector3d(s.omega0_BN_B_rad_s / kDeg); },
      [](Scenario& s, const py::object& v) {
        s.omega0_BN_B_rad_s = cast_field<Eigen::Vector3d>("omega0_deg_s", v) * kDeg;
      },
      "[deg/s] omega0_BN_B_rad_s in degrees per second (an alias, not stored separately)");
  cls.def_property(
      "omega_sat_deg_s", [](const Scenario& s) { return s.omega_sat_rad_s / kDeg; },
      [](Scenario& s, const py::object& v) { s.omega_sat_rad_s = cast_field<double>("omega_sat_deg_s", v) * kDeg; },
      "[deg/s] omega_sat_rad_s in degrees per second (an alias)");
  cls.def("validate", &validate, "Raises ValueError naming the field and value of any parameter out of range.");
  cls.def("initial_momentum_N", &initial_momentum_N, "[N m s] initial inertial angular momentum H_N (docs/model.md §3)");
  cls.def("mass_properties", &target_mass_properties, "Mass properties of the target, eq (5) or (6).");
  cls.def("keep_out_distance_m", &keep_out_distance_m,
          "[m] the keep-out distance in use: keep_out_m, or for 0 the contact distance + 1.28 m (docs/model.md §10)");

  m.def("preset_names", &preset_names, "Names of the paper presets (docs/model.md §7).");
  m.def("preset", &preset, py::arg("name"),
        "The preset scenario (docs/model.md §7): fig6, fig8 (optimized orbit), fig6-lf, fig8-lf\n"
        "(lead-follower), fig10 (2-sphere control), fig12 (1-sphere control), fig14 (x-edge\n"
        "offset mass, eq 6). ValueError for an unknown name.");
}

}  // namespace touchless::python
