// SPDX-License-Identifier: BSD-3-Clause
// The N-body MSM (include/touchless/msm_nbody.hpp, docs/basilisk.md §1): any number of craft,
// each with its spheres in its own body frame, its pose in N and its potential. The
// Python-shaped entry point with key checks is touchless.msm_nbody (physics.py).
#include "bindings.hpp"
#include "touchless/attitude.hpp"
#include "touchless/msm_nbody.hpp"

namespace touchless::python {

namespace {

using RowsX3 = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;

std::string rows_error(const char* name, Eigen::Index rows, std::size_t m) {
  return std::string(name) + " has " + std::to_string(rows) + " rows: must equal the number of craft (" +
         std::to_string(m) + ")";
}

MsmNBodyResult evaluate(const std::vector<Eigen::VectorXd>& radii, const std::vector<RowsX3>& positions_B,
                        const RowsX3& r_BN_N, const std::vector<Eigen::Matrix3d>& dcm_BN, const Eigen::VectorXd& phi_V,
                        const RowsX3& torque_point_B, double k_c, double rcond_min) {
  const std::size_t m = radii.size();
  if (positions_B.size() != m)
    throw py::value_error("positions_B has " + std::to_string(positions_B.size()) +
                          " entries: must equal the number of craft (" + std::to_string(m) + ")");
  if (dcm_BN.size() != m)
    throw py::value_error("dcm_BN has " + std::to_string(dcm_BN.size()) + " entries: must equal the number of craft (" +
                          std::to_string(m) + ")");
  if (std::size_t(r_BN_N.rows()) != m) throw py::value_error(rows_error("r_BN_N", r_BN_N.rows(), m));
  if (std::size_t(phi_V.size()) != m) throw py::value_error(rows_error("phi_V", phi_V.size(), m));
  if (std::size_t(torque_point_B.rows()) != m)
    throw py::value_error(rows_error("torque_point_B", torque_point_B.rows(), m));
  std::vector<MsmCraft> craft(m);
  for (std::size_t c = 0; c < m; ++c) {
    const std::string name = "craft[" + std::to_string(c) + "].spheres";
    if (positions_B[c].rows() != radii[c].size())
      throw InvalidInput(name + ".positions.rows", std::to_string(positions_B[c].rows()),
                         "must equal the number of radii (" + std::to_string(radii[c].size()) + ")");
    if (radii[c].size() > 0) craft[c].spheres = SphereSet<Eigen::Dynamic>(radii[c], positions_B[c].transpose(), name);
    craft[c].r_BN_N = r_BN_N.row(Eigen::Index(c)).transpose();
    craft[c].dcm_BN = dcm_BN[c];
    craft[c].phi_V = phi_V[Eigen::Index(c)];
    craft[c].torque_point_B = torque_point_B.row(Eigen::Index(c)).transpose();
  }
  return msm_nbody(craft, k_c, rcond_min);
}

}  // namespace

void bind_nbody(py::module_& m) {
  py::class_<MsmNBodyResult>(m, "MsmNBodyResult",
                             "One N-body MSM evaluation (docs/basilisk.md §1); row / entry c belongs to craft c.")
      .def_property_readonly(
          "charges", [](const MsmNBodyResult& r) { return r.q; },
          "[C] sphere charges of each craft (a list of arrays, in each craft's sphere order)")
      .def_property_readonly(
          "force_N", [](const MsmNBodyResult& r) { return RowsX3(r.F_N.transpose()); },
          "[N] force on each craft from the others, inertial frame N, shape (m, 3)")
      .def_property_readonly(
          "torque_B", [](const MsmNBodyResult& r) { return RowsX3(r.L_B.transpose()); },
          "[N m] torque on each craft about its torque_point_B, in its body frame B, shape (m, 3)")
      .def_property_readonly(
          "sphere_positions_N", [](const MsmNBodyResult& r) { return RowsX3(r.r_SN_N.transpose()); },
          "[m] every sphere centre in N, craft by craft, shape (n, 3)")
      .def_readonly("rcond", &MsmNBodyResult::rcond, "reciprocal condition estimate of the full elastance");

  m.def("msm_nbody", &evaluate, py::arg("radii"), py::arg("positions_B"), py::arg("r_BN_N"), py::arg("dcm_BN"),
        py::arg("phi_V"), py::arg("torque_point_B"), py::arg("k_c") = kCoulomb, py::arg("rcond_min") = kRcondMin,
        "Charges, forces and torques of m craft (docs/basilisk.md §1): per craft c, radii[c] [m] (n_c,),\n"
        "positions_B[c] [m] (n_c, 3) from its body origin in its frame B, r_BN_N[c] [m] its origin in N,\n"
        "dcm_BN[c] its [BN], phi_V[c] [V], torque_point_B[c] [m] (from the origin, in B). ValueError\n"
        "(.field craft[c]....) on bad input; the keyed entry point is touchless.msm_nbody.");
  m.def(
      "dcm_BN_from_mrp",
      [](const Eigen::Vector3d& sigma_BN) {
        validate_mrp(sigma_BN);
        return dcm_BN_from_mrp(sigma_BN);
      },
      py::arg("sigma_BN"), "[BN] of the modified Rodrigues parameters sigma_BN (Schaub & Junkins; Basilisk's attitude)");
  m.def(
      "quat_from_dcm",
      [](const Eigen::Matrix3d& C) {
        if (!C.allFinite()) throw InvalidInput("dcm", "non-finite", "a direction cosine matrix has finite entries");
        if (!((C * C.transpose() - Eigen::Matrix3d::Identity()).norm() < 1e-6 && C.determinant() > 0))
          throw InvalidInput("dcm", "not a rotation", "[BN] must be orthonormal with determinant +1 (to 1e-6)");
        return quat_from_dcm(C);
      },
      py::arg("dcm"), "Euler parameters (scalar first, b0 >= 0) of a rotation matrix [BN] (Sheppard's method)");
}

}  // namespace touchless::python
