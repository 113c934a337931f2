// SPDX-License-Identifier: BSD-3-Clause
// Mass properties of the box-and-panel target (docs/model.md §1, paper Tables 1-2, eqs 5-6) and
// the MSM sphere tables of paper Table 3.
#include "bindings.hpp"
#include "touchless/mass.hpp"

namespace touchless::python {

void bind_mass(py::module_& m) {
  py::class_<MassProperties>(m, "MassProperties",
                             "Mass, centre of mass and inertia about the CM in body axes B (docs/model.md §1).")
      .def_property_readonly(
          "mass_kg", [](const MassProperties& p) { return p.mass_kg; }, "[kg] total mass")
      .def_property_readonly(
          "cm_B_m", [](const MassProperties& p) { return Eigen::Vector3d(p.cm_B_m); },
          "[m] centre of mass in B, measured from the bus centre O, shape (3,)")
      .def_property_readonly(
          "inertia_cm_B_kg_m2", [](const MassProperties& p) { return Eigen::Matrix3d(p.inertia_cm_B); },
          "[kg m^2] inertia about the CM in B, shape (3, 3): eq (5) or eq (6)")
      // The short names of the first version, kept as aliases.
      .def_property_readonly(
          "mass", [](const MassProperties& p) { return p.mass_kg; }, "[kg] alias of mass_kg")
      .def_property_readonly(
          "cm", [](const MassProperties& p) { return Eigen::Vector3d(p.cm_B_m); },
          "[m] alias of cm_B_m")
      .def_property_readonly(
          "inertia", [](const MassProperties& p) { return Eigen::Matrix3d(p.inertia_cm_B); },
          "[kg m^2] alias of inertia_cm_B_kg_m2")
      .def("__repr__", [](const MassProperties& p) {
        return "MassProperties(mass=" + repr_str(py::float_(p.mass_kg)) + ", cm=" +
               repr_str(py::cast(Eigen::Vector3d(p.cm_B_m)).attr("tolist")()) + ")";
      });

  m.def(
      "box_and_panel",
      [](const py::object& offset_mass) {
        return box_and_panel(enum_from_python(kOffsetMassNames, "offset_mass", offset_mass));
      },
      py::arg("offset_mass") = "bus",
      "Mass properties of the box-and-panel target (docs/model.md §1, FIX of the paper's prose).\n\n"
      "offset_mass: 'bus' - the 1000 kg offset mass concentric with the bus, inertia eq (5),\n"
      "CM (0, 0.238, 0.9775) m; 'x-edge' - a point mass at (1.5, 0, 0) m, inertia eq (6),\n"
      "CM (0.5, 0.238, 0.9775) m. Total mass 3000 kg (Table 2).");

  m.def(
      "msm_model",
      [](int n_spheres, const std::optional<Eigen::Vector3d>& cm) {
        const Eigen::Vector3d c = cm ? *cm : box_and_panel(OffsetMass::Bus).cm_B_m;
        const SphereSet<Eigen::Dynamic> s = msm_model<Eigen::Dynamic>(c, n_spheres);
        using RowsX3 = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
        return py::make_tuple(Eigen::VectorXd(s.radius()), RowsX3(s.r_B().transpose()));
      },
      py::arg("n_spheres"), py::arg("cm") = py::none(),
      "MSM sphere model of the box-and-panel, paper Table 3 (docs/model.md §1).\n\n"
      "Returns (radii [m] shape (n,), positions [m] shape (n, 3)) with positions in B relative\n"
      "to cm (rho_i = p_i - c; Table 3 gives p_i from the bus centre O). cm [m] from O;\n"
      "default: the CM of eq (5), (0, 0.238, 0.9775). n_spheres in {1, 2, 3}.");

  // Issue 9: the cylindrical rocket body (frame B: origin O at the cylinder centre, axis z).
  m.def("cylinder_shell", [](double mass_kg, double diameter_m, double length_m) {
        return cylinder_shell(mass_kg, diameter_m, length_m);
      }, py::arg("mass_kg") = kCylinderMassKg, py::arg("diameter_m") = kCylinderDiameterM,
      py::arg("length_m") = kCylinderLengthM,
      "Mass properties of a closed uniform thin cylindrical shell (lateral surface and end caps of\n"
      "one areal density), CM at O, axis along z; default the 2000 kg, 3 m x 9 m rocket body.");
  m.def("cylinder_capacitance_estimate", &cylinder_capacitance_estimate, py::arg("diameter_m") = kCylinderDiameterM,
        py::arg("length_m") = kCylinderLengthM, py::arg("k_c") = kCoulomb,
        "[F] self-capacitance estimate of a closed cylinder, C = eps0 a [8 + 4.1 (L/a)^0.76].");
  using RowsX3 = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
  const auto as_tuple = [](const SphereSet<Eigen::Dynamic>& s) {
    return py::make_tuple(Eigen::VectorXd(s.radius()), RowsX3(s.r_B().transpose()));
  };
  m.def(
      "cylinder_msm_model", [as_tuple](int n_spheres) { return as_tuple(cylinder_msm_model_from_center(n_spheres)); },
      py::arg("n_spheres") = 3,
      "The cylinder's default MSM model: the field-fitted volume model with n = 1, 2, 3 or 5\n"
      "spheres (docs/fields.md); (radii [m] (n,), positions [m] (n, 3) from O).");
  m.def(
      "cylinder_equal_sphere_model",
      [as_tuple](int n_spheres) { return as_tuple(cylinder_equal_sphere_model_from_center(n_spheres)); },
      py::arg("n_spheres") = 3,
      "n = 1..3 equal spheres on the cylinder's axis, capacitance-matched to\n"
      "cylinder_capacitance_estimate (exactly axisymmetric; a comparison model).");
}

}  // namespace touchless::python
