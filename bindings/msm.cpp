// SPDX-License-Identifier: BSD-3-Clause
// Multi-Sphere Method electrostatics (docs/model.md §2, paper eqs 1-4): one servicer sphere and
// a target sphere set, all positions in the target body frame B relative to the target CM.
#include "bindings.hpp"
#include "touchless/mass.hpp"
#include "touchless/msm.hpp"
#include "touchless/reach.hpp"

namespace touchless::python {

namespace {

using Interaction = MsmInteraction<Eigen::Dynamic, 1>;
using Evaluation = MsmResult<Eigen::Dynamic, 1>;
using RowsX3 = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;

Interaction make_interaction(const Eigen::VectorXd& radii, const RowsX3& positions_B, double servicer_radius,
                             double k_c, double rcond_min) {
  if (positions_B.rows() != radii.size())
    throw py::value_error("target_positions_B has " + std::to_string(positions_B.rows()) +
                          " rows: must equal the number of target radii (" + std::to_string(radii.size()) + ")");
  const SphereSet<Eigen::Dynamic> target(radii, positions_B.transpose(), "target");
  const SphereSet<1> servicer(VectorN<1>::Constant(servicer_radius), Positions<1>::Zero(), "servicer");
  return Interaction(target, servicer, k_c, rcond_min);
}

//! [m] charge-weighted mean of the target sphere centres of the isolated target at one
//! potential (k_c S_TT q = phi 1: independent of phi and k_c), in the frame of its positions.
Eigen::Vector3d target_charge_centre(const Interaction& i) {
  const Eigen::VectorXd& w = i.target_unit_charges();
  return i.target().r_B() * w / w.sum();
}

//! The evaluation result of one interaction type (the same members for any sphere counts).
template <class Evaluation>
void bind_result(py::module_& m, const char* name, const char* doc) {
  py::class_<Evaluation>(m, name, doc)
      .def_property_readonly(
          "charges",
          [](const Evaluation& r) {
            Eigen::VectorXd q(r.q_S.size() + r.q_T.size());
            q << r.q_S, r.q_T;
            return q;
          },
          "[C] sphere charges solving k_c S q = phi (eqs 1-2), servicer first, shape (n_S + n,)")
      .def_property_readonly(
          "q_S", [](const Evaluation& r) { return Eigen::VectorXd(r.q_S); }, "[C] servicer sphere charges, shape (n_S,)")
      .def_property_readonly(
          "q_T", [](const Evaluation& r) { return Eigen::VectorXd(r.q_T); }, "[C] target sphere charges, shape (n,)")
      .def_property_readonly(
          "force_target_B", [](const Evaluation& r) { return Eigen::Vector3d(r.F_T_B); },
          "[N] electrostatic force on the target, eq (4a)")
      .def_property_readonly(
          "torque_target_B", [](const Evaluation& r) { return Eigen::Vector3d(r.L_T_B); },
          "[N m] electrostatic torque on the target about its CM, eq (4b)")
      .def_property_readonly(
          "force_servicer_B", [](const Evaluation& r) { return Eigen::Vector3d(r.F_S_B); },
          "[N] force on the servicer, -force_target_B (docs/model.md §2)")
      .def_property_readonly(
          "L_SS", [](const Evaluation& r) { return Eigen::Vector3d(r.L_SS_B); },
          "[N m/V^2] torque coefficient of phi_S^2 (docs/model.md §2 decomposition)")
      .def_property_readonly(
          "L_ST", [](const Evaluation& r) { return Eigen::Vector3d(r.L_ST_B); },
          "[N m/V^2] torque coefficient of phi_S phi_T: the switching direction of eq (11)")
      .def_property_readonly(
          "L_TT", [](const Evaluation& r) { return Eigen::Vector3d(r.L_TT_B); },
          "[N m/V^2] torque coefficient of phi_T^2")
      .def_property_readonly(
          "F_SS", [](const Evaluation& r) { return Eigen::Vector3d(r.F_SS_B); },
          "[N/V^2] target force coefficient of phi_S^2")
      .def_property_readonly(
          "F_ST", [](const Evaluation& r) { return Eigen::Vector3d(r.F_ST_B); },
          "[N/V^2] target force coefficient of phi_S phi_T")
      .def_property_readonly(
          "F_TT", [](const Evaluation& r) { return Eigen::Vector3d(r.F_TT_B); },
          "[N/V^2] target force coefficient of phi_T^2")
      .def_readonly("pivot_ratio", &Evaluation::pivot_ratio,
                    "smallest Schur pivot / diagonal of the elastance elimination (condition guard)")
      .def("torque", &Evaluation::torque, py::arg("phi_S"), py::arg("phi_T"),
           "[N m] L(phi_S, phi_T) = phi_S^2 L_SS + phi_S phi_T L_ST + phi_T^2 L_TT (docs/model.md §2)")
      .def("force_target", &Evaluation::force_target, py::arg("phi_S"), py::arg("phi_T"),
           "[N] target force for other potentials, from the same decomposition");
}

}  // namespace

void bind_msm(py::module_& m) {
  bind_result<Evaluation>(m, "MsmResult", "One MSM evaluation (docs/model.md §2). Frame B; torques about the target CM.");
  bind_result<MsmResult<Eigen::Dynamic, Eigen::Dynamic>>(
      m, "MsmSystemResult", "One MsmSystem evaluation: as MsmResult, with n_S servicer spheres.");

  py::class_<Interaction>(m, "MsmInteraction",
                          "Electrostatic interaction of one servicer sphere with a target sphere set\n"
                          "(docs/model.md §2, eqs 1-4). Construction validates the spheres and factors the\n"
                          "constant target block of the elastance (checked Cholesky).")
      .def(py::init(&make_interaction), py::arg("target_radii"), py::arg("target_positions_B"),
           py::arg("servicer_radius") = 2.0, py::arg("k_c") = kCoulomb, py::arg("rcond_min") = kRcondMin,
           "target_radii [m] shape (n,); target_positions_B [m] shape (n, 3), relative to the\n"
           "target CM; servicer_radius [m]; k_c [N m^2/C^2]; rcond_min: smallest accepted\n"
           "reciprocal condition estimate.")
      .def("evaluate", py::overload_cast<const Eigen::Vector3d&, double, double>(&Interaction::evaluate, py::const_),
           py::arg("servicer_position_B"), py::arg("phi_S"), py::arg("phi_T"),
           "Charges, forces and torque with the servicer centre at servicer_position_B [m] (from\n"
           "the target CM, in B) and potentials phi_S, phi_T [V]. ValueError on overlap or\n"
           "non-finite input, RuntimeError if the elastance is ill-conditioned.")
      .def(
          "reach_map",
          [](const Interaction& i, const Eigen::Matrix<double, Eigen::Dynamic, 4, Eigen::RowMajor>& quat_BN,
             const RowsX3& omega_BN_B, const RowsX3& directions_N, const Eigen::VectorXd& distances_m, double phi_S,
             double phi_T) {
            if (quat_BN.rows() != omega_BN_B.rows())
              throw py::value_error("omega_BN_B has " + std::to_string(omega_BN_B.rows()) +
                                    " rows: must equal the rows of quat_BN (" + std::to_string(quat_BN.rows()) + ")");
            const Eigen::Matrix4Xd q = quat_BN.transpose();
            const Eigen::Matrix3Xd w = omega_BN_B.transpose(), u = directions_N.transpose();
            py::gil_scoped_release nogil;
            return reach_map(i, q, w, u, distances_m, phi_S, phi_T);
          },
          py::arg("quat_BN"), py::arg("omega_BN_B"), py::arg("directions_N"), py::arg("distances_m"), py::arg("phi_S"),
          py::arg("phi_T"),
          "[W] the reach map (docs/model.md §10.4), shape (len(distances_m), len(directions_N)): the mean over the\n"
          "instants (rows of quat_BN, omega_BN_B [rad/s]) of the energy rate the greedy sign extracts with the\n"
          "servicer at d u_N (u_N a row of directions_N, d in distances_m [m]); the GIL is released")
      .def("elastance", &Interaction::elastance, py::arg("servicer_position_B"),
           "[1/m] full elastance S of eq (3), servicer sphere first")
      .def_property_readonly(
          "target_radii", [](const Interaction& i) { return Eigen::VectorXd(i.target().radius()); }, "[m]")
      .def_property_readonly(
          "target_positions_B", [](const Interaction& i) { return RowsX3(i.target().r_B().transpose()); },
          "[m] shape (n, 3)")
      .def_property_readonly(
          "servicer_radius", [](const Interaction& i) { return i.servicer().radius()[0]; }, "[m]")
      .def_property_readonly("k_c", &Interaction::k_c, "[N m^2/C^2]")
      .def_property_readonly("rcond_target", &Interaction::rcond_target,
                             "reciprocal condition estimate of the target block S_TT")
      .def_property_readonly(
          "target_unit_charges_m", [](const Interaction& i) { return Eigen::VectorXd(i.target_unit_charges()); },
          "[m] S_TT^-1 1: charges of the isolated target held at phi are phi / k_c times these")
      .def_property_readonly("target_charge_centre_B_m", &target_charge_centre,
                             "[m] charge centre of the isolated target at one potential (charge-weighted\n"
                             "mean of its sphere centres), in the frame of target_positions_B");

  // A servicer of several spheres (docs/fields.md: the one-sphere servicer cannot polarise).
  using System = MsmInteraction<Eigen::Dynamic, Eigen::Dynamic>;
  py::class_<System>(m, "MsmSystem",
                     "Electrostatic interaction of a servicer sphere set with a target sphere set\n"
                     "(docs/model.md §2, eqs 1-4, with n_S servicer spheres; docs/fields.md).")
      .def(py::init([](const Eigen::VectorXd& radii, const RowsX3& positions_B, const Eigen::VectorXd& servicer_radii,
                       const RowsX3& servicer_positions_B, double k_c, double rcond_min) {
             if (positions_B.rows() != radii.size())
               throw py::value_error("target_positions_B has " + std::to_string(positions_B.rows()) +
                                     " rows: must equal the number of target radii (" + std::to_string(radii.size()) +
                                     ")");
             if (servicer_positions_B.rows() != servicer_radii.size())
               throw py::value_error("servicer_positions_B has " + std::to_string(servicer_positions_B.rows()) +
                                     " rows: must equal the number of servicer radii (" +
                                     std::to_string(servicer_radii.size()) + ")");
             return System(SphereSet<Eigen::Dynamic>(radii, positions_B.transpose(), "target"),
                           SphereSet<Eigen::Dynamic>(servicer_radii, servicer_positions_B.transpose(), "servicer"),
                           k_c, rcond_min);
           }),
           py::arg("target_radii"), py::arg("target_positions_B"), py::arg("servicer_radii"),
           py::arg("servicer_positions_B"), py::arg("k_c") = kCoulomb, py::arg("rcond_min") = kRcondMin,
           "target_radii [m] (n,), target_positions_B [m] (n, 3) from the target CM; servicer_radii\n"
           "[m] (n_S,), servicer_positions_B [m] (n_S, 3) from the servicer's reference point, in B.")
      .def("evaluate", py::overload_cast<const Eigen::Vector3d&, double, double>(&System::evaluate, py::const_),
           py::arg("servicer_position_B"), py::arg("phi_S"), py::arg("phi_T"),
           "As MsmInteraction.evaluate, the servicer's reference point at servicer_position_B [m].")
      .def_property_readonly("k_c", &System::k_c, "[N m^2/C^2]");
  m.def(
      "servicer_surface_model",
      [](double radius_m, int n_spheres) {
        const SphereSet<Eigen::Dynamic> s = servicer_surface_model(radius_m, n_spheres);
        return py::make_tuple(Eigen::VectorXd(s.radius()), RowsX3(s.r_B().transpose()));
      },
      py::arg("radius_m"), py::arg("n_spheres"),
      "A servicer sphere of radius_m as n_spheres equal spheres on its surface, capacitance-\n"
      "matched (radii [m] (n,), positions [m] (n, 3) from its centre); n = 1: the sphere itself.");

  m.def(
      "charge_centre",
      [](const Eigen::VectorXd& radii, const RowsX3& positions_B) {
        return target_charge_centre(make_interaction(radii, positions_B, 1.0, kCoulomb, kRcondMin));
      },
      py::arg("radii"), py::arg("positions_B"),
      "[m] charge centre of a sphere set held at one potential (docs/model.md §2): the\n"
      "charge-weighted mean of the centres. Validated in C++ (ValueError with .field).");
}

}  // namespace touchless::python
