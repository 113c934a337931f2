// SPDX-License-Identifier: BSD-3-Clause
// Optimized relative orbit, docs/model.md §6, paper eq (18) (FIX: J is a reward to maximise
// subject to |r_i| >= r*).
#include "bindings.hpp"
#include "touchless/optimizer.hpp"

namespace touchless::python {

void bind_optimizer(py::module_& m) {
  py::class_<OrbitOptimizerSettings> cls(m, "OrbitOptimizerSettings",
                                         "Settings of the relative-orbit optimizer (docs/model.md §6, eq 18).");
  Fields<OrbitOptimizerSettings>(cls)
      .add_all()
      .finish(nullptr);

  py::class_<OrbitOptimum>(m, "OrbitOptimum", "Result of optimize_orbit (docs/model.md §6).")
      .def_property_readonly(
          "X_r", [](const OrbitOptimum& o) { return Vector6d(o.X_r_m); },
          "[m] optimal reference LROE [A1, A2, x_off, y_off, B1, B2] (eq 13)")
      .def_property_readonly(
          "X_r_m", [](const OrbitOptimum& o) { return Vector6d(o.X_r_m); }, "[m] the C++ name of X_r")
      .def_readonly("J", &OrbitOptimum::J, "reward (18) at the optimum")
      .def_readonly("min_separation_m", &OrbitOptimum::min_separation_m, "[m] min_i |r_i| (>= r*)")
      .def_readonly("min_separation", &OrbitOptimum::min_separation_m, "[m] alias of min_separation_m")
      .def_readonly("starts", &OrbitOptimum::starts, "multi-starts run")
      .def_readonly("evaluations", &OrbitOptimum::evaluations, "reward evaluations in all")
      .def("__repr__", [](const OrbitOptimum& o) {
        return "OrbitOptimum(X_r=" + repr_str(py::cast(Vector6d(o.X_r_m)).attr("tolist")()) +
               ", J=" + repr_str(py::float_(o.J)) + ", min_separation=" + repr_str(py::float_(o.min_separation_m)) + ")";
      });

  m.def(
      "optimize_orbit",
      [](const Eigen::Vector3d& H_N, double n, const OrbitOptimizerSettings& settings) {
        py::gil_scoped_release nogil;
        return optimize_orbit(H_N, n, settings);
      },
      py::arg("H_N"), py::arg("mean_motion_rad_s") = kMeanMotionGEO, py::arg("settings") = OrbitOptimizerSettings{},
      "Maximises the reward (18) over 0 <= X <= upper bound with |r_i| >= r* (multi-start).\n"
      "H_N [N m s]: the target's inertial momentum (H_i is H_N expressed in H at t_i).");
  m.def("orbit_reward", &orbit_reward, py::arg("X_m"), py::arg("H_N"), py::arg("mean_motion_rad_s"),
        py::arg("settings") = OrbitOptimizerSettings{},
        "Reward (18) of the reference orbit X [m]; -inf where some |r_i| < r*.");
}

}  // namespace touchless::python
