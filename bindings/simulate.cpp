// The coupled attitude / relative-orbit simulation (docs/model.md §3-§5), CVODE BDF.
//
// simulate() releases the GIL for the whole run. About every 0.1 s of wall time the
// engine calls its progress function on the output grid; that function reacquires the
// GIL, checks for signals (PyErr_CheckSignals) and calls the optional Python callback.
//  - A pending signal (KeyboardInterrupt from Ctrl-C) or an exception raised by the
//    callback stops the run cleanly (the progress function returns false); simulate then
//    re-raises that same exception with the partial Result attached as its attribute
//    .partial (completed False, error "cancelled at t = ... s").
//  - A callback returning False (not None) cancels: simulate returns the partial Result.
#include <exception>
#include <optional>

#include "bindings.hpp"
#include "touchless/simulator.hpp"

namespace touchless::python {

namespace {

Result simulate_python(const Scenario& scenario_in, const py::object& progress) {
  const Scenario scenario = scenario_in;  // other threads may change the Python object meanwhile
  std::optional<py::error_already_set> python_error;  // raised by the callback or a signal
  std::exception_ptr cpp_error;                       // anything else thrown in the callback
  const ProgressFn fn = [&](double t, double t_final) -> bool {
    py::gil_scoped_acquire gil;
    try {
      if (PyErr_CheckSignals() != 0) throw py::error_already_set();
      if (progress.is_none()) return true;
      const py::object keep_going = progress(t, t_final);
      return keep_going.is_none() || py::bool_(keep_going);
    } catch (py::error_already_set& e) {
      python_error.emplace(std::move(e));
    } catch (...) {
      cpp_error = std::current_exception();
    }
    return false;
  };
  Result result;
  {
    py::gil_scoped_release nogil;
    result = simulate(scenario, fn);
  }
  if (cpp_error) std::rethrow_exception(cpp_error);
  if (python_error) {
    py::object exc = python_error->value();
    if (py::hasattr(exc, "__dict__")) exc.attr("partial") = py::cast(std::move(result));
    throw std::move(*python_error);
  }
  return result;
}

}  // namespace

void bind_simulate(py::module_& m) {
  py::class_<Result>(m, "Result",
                     "Time histories of one run on the output grid (docs/model.md §3-§4) and run statistics.\n"
                     "Arrays are copies: shape (n,) or (n, 3) etc., row per output sample.")
      .def_property_readonly(
          "t", [](const Result& r) { return Eigen::VectorXd(r.t_s); }, "[s] output times")
      .def_property_readonly(
          "omega_BN_B", [](const Result& r) { return Series3(r.omega_BN_B); }, "[rad/s] body rate omega_B/N in B")
      .def_property_readonly(
          "quat_BN", [](const Result& r) { return Series4(r.quat_BN); }, "Euler parameters beta_BN, scalar first")
      .def_property_readonly(
          "H_N", [](const Result& r) { return Series3(r.H_N); }, "[N m s] inertial angular momentum [NB] I omega")
      .def_property_readonly(
          "T", [](const Result& r) { return Eigen::VectorXd(r.T_J); }, "[J] rotational kinetic energy (eq 9)")
      .def_property_readonly(
          "r_H", [](const Result& r) { return Series3(r.r_H_m); },
          "[m] servicer position relative to the target CM, Hill frame")
      .def_property_readonly(
          "v_H", [](const Result& r) { return Series3(r.v_H_m_s); }, "[m/s] servicer velocity, Hill frame")
      .def_property_readonly(
          "phi_S", [](const Result& r) { return Eigen::VectorXd(r.phi_S_V); }, "[V] servicer potential (held value)")
      .def_property_readonly(
          "phi_S_achieved", [](const Result& r) { return Eigen::VectorXd(r.phi_S_achieved_V); },
          "[V] achieved servicer potential (charging on; else phi_S)")
      .def_property_readonly(
          "phi_T_achieved", [](const Result& r) { return Eigen::VectorXd(r.phi_T_achieved_V); },
          "[V] achieved target potential (charging on; else phi_T_V)")
      .def_property_readonly(
          "phi_S_read", [](const Result& r) { return Eigen::VectorXd(r.phi_S_read_V); },
          "[V] servicer potential as the controller read it (sensing_*; else phi_S_achieved)")
      .def_property_readonly(
          "phi_T_read", [](const Result& r) { return Eigen::VectorXd(r.phi_T_read_V); },
          "[V] target potential as the controller read it (sensing_*; else phi_T_achieved)")
      .def_property_readonly(
          "charging_transition", [](const Result& r) { return Eigen::VectorXd(r.charging_transition_s); },
          "[s] transition time of the start and of each switch (charging on; -1: not settled)")
      .def_property_readonly(
          "dV", [](const Result& r) { return Eigen::VectorXd(r.dV_m_s); }, "[m/s] accumulated thrust Delta-V")
      .def_property_readonly(
          "X", [](const Result& r) { return Series6(r.X_m); }, "[m] osculating LROE (eq 13)")
      .def_property_readonly(
          "X_r", [](const Result& r) { return Vector6d(r.X_r_m); }, "[m] reference LROE used")
      .def_readonly("scenario", &Result::scenario, "the scenario that was run")
      .def_readonly("completed", &Result::completed, "True when the run reached its final time")
      .def_readonly("error", &Result::error, "why the run stopped early ('' when completed)")
      .def_readonly("warnings", &Result::warnings,
                    "warnings about the run, e.g. a close but possible contact geometry (src/geometry.cpp)")
      .def_property_readonly(
          "stats", [](const Result& r) { return fields_dict(r.stats); },
          "integrator statistics, every field of RunStats (touchless._core.stats_field_names)")
      .def("__len__", &Result::size);

  m.attr("stats_field_names") = field_names_of<RunStats>();

  m.def("simulate", &simulate_python, py::arg("scenario"), py::arg("progress") = py::none(),
        "Runs the scenario (docs/model.md §3-§5; resolves the optimized orbit of §6 first). The GIL\n"
        "is released during the run. progress: optional callable (t [s], t_final [s]) called\n"
        "about every 0.1 s of wall time; returning False cancels the run and the partial Result\n"
        "is returned (completed False). Ctrl-C or an exception raised by progress stops the run\n"
        "and is re-raised with the partial Result as its attribute .partial.\n"
        "ValueError for bad parameters; touchless.SimulationError (.partial) on a failed run.");
  m.def(
      "resolve_reference_orbit",
      [](const Scenario& s) {
        py::gil_scoped_release nogil;
        return resolve_reference_orbit(s);
      },
      py::arg("scenario"), "[m] The reference LROE X_r the scenario uses (runs the optimizer for 'optimized').");
}

}  // namespace touchless::python
