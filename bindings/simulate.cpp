// SPDX-License-Identifier: BSD-3-Clause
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
#include <type_traits>
#include <utility>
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
  py::class_<Result> cls(m, "Result",
                         "Time histories of one run on the output grid (docs/model.md §3-§4) and run statistics.\n"
                         "Arrays are copies: shape (n,) or (n, 3) etc., row per output sample.");
  // The arrays from the one list (visit_arrays in simulator.hpp); array_info carries it to
  // touchless.result: (name, cpp_name, rows, column labels, unit, description).
  py::list array_info;
  visit_arrays([&](const char* name, const char* cpp_name, auto pm, ArrayRows rows, const char* columns,
                   const char* unit, const char* description) {
    using T = std::remove_reference_t<decltype(std::declval<Result>().*pm)>;
    const std::string doc = std::string("[") + unit + "] " + description;
    cls.def_property_readonly(name, [pm](const Result& r) { return T(r.*pm); }, doc.c_str());
    const char* rows_name = rows == ArrayRows::Samples ? "sample" : rows == ArrayRows::Once ? "once" : "transition";
    py::list labels;
    for (const auto& label : py::str(columns).attr("split")()) labels.append(label);
    array_info.append(py::make_tuple(name, cpp_name, rows_name, py::tuple(labels), unit, description));
  });
  cls.attr("array_info") = py::tuple(array_info);
  cls.def_readonly("scenario", &Result::scenario, "the scenario that was run")
      .def_readonly("completed", &Result::completed, "True when the run reached its final time")
      .def_readonly("error", &Result::error, "why the run stopped early ('' when completed)")
      .def_readonly("warnings", &Result::warnings,
                    "warnings about the run, e.g. a close but possible contact geometry (src/geometry.cpp)")
      .def_property_readonly(
          "stats", [](const Result& r) { return fields_dict(r.stats); },
          "integrator statistics, every field of RunStats (touchless._core.stats_field_names)")
      .def("__len__", &Result::size);

  m.attr("stats_field_names") = field_names_of<RunStats>();
  m.attr("stats_field_info") = field_info_of<RunStats>();
  m.attr("stats_defaults") = fields_dict(RunStats{});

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
