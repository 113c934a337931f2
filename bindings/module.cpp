// SPDX-License-Identifier: BSD-3-Clause
// touchless._core: the C++ engine for Python. Registers every concept and the exception
// translation (errors.hpp, simulator.hpp):
//   touchless::InvalidInput    -> ValueError (attribute .field: the offending parameter)
//   touchless::OutsideTable    -> touchless.TableDomainError(ValueError), .field
//   touchless::SimulationError -> touchless.SimulationError(RuntimeError), .partial = Result
//   touchless::NumericalError  -> RuntimeError
#include <pybind11/gil_safe_call_once.h>

#include "bindings.hpp"
#include "touchless/errors.hpp"
#include "touchless/simulator.hpp"

namespace py = pybind11;
using namespace touchless::python;

namespace {

constexpr const char* kSimulationErrorDoc =
    "A run that failed numerically (integrator error, ill-conditioned MSM elastance, a step or\n"
    "wall-time budget). The message names the time and the cause; ``partial`` holds the\n"
    "history computed up to the failure (a ``touchless.Result`` when raised by\n"
    "``touchless.run``, a ``touchless._core.Result`` when raised by ``_core.simulate``).";

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() =
      "touchless C++ engine: touchless electrostatic detumble of a box-and-panel GEO target.\n"
      "Model: docs/model.md (sections cited per function); equation numbers are the paper's\n"
      "(Bennett & Schaub, box-and-panel detumble). SI units; angular rates in rad/s.";

  PYBIND11_CONSTINIT static py::gil_safe_call_once_and_store<py::object> simulation_error;
  simulation_error.call_once_and_store_result([]() {
    return py::reinterpret_steal<py::object>(
        PyErr_NewExceptionWithDoc("touchless.SimulationError", kSimulationErrorDoc, PyExc_RuntimeError, nullptr));
  });
  m.attr("SimulationError") = simulation_error.get_stored();
  PYBIND11_CONSTINIT static py::gil_safe_call_once_and_store<py::object> table_domain_error;
  table_domain_error.call_once_and_store_result([]() {
    return py::reinterpret_steal<py::object>(PyErr_NewExceptionWithDoc(
        "touchless.TableDomainError",
        "The servicer outside a tabulated truth's domain (a table never extrapolates): the run is\n"
        "refused before it starts, naming the field (``field``). A ValueError. During a run the\n"
        "same fault ends it as a SimulationError.",
        PyExc_ValueError, nullptr));
  });
  m.attr("TableDomainError") = table_domain_error.get_stored();

  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const touchless::SimulationError& e) {
      const py::object& cls = simulation_error.get_stored();
      py::object exc = cls(e.what());
      exc.attr("partial") = py::cast(e.partial());
      PyErr_SetObject(cls.ptr(), exc.ptr());
    } catch (const touchless::NumericalError& e) {
      PyErr_SetString(PyExc_RuntimeError, e.what());
    } catch (const touchless::OutsideTable& e) {
      const py::object& cls = table_domain_error.get_stored();
      py::object exc = cls(e.what());
      exc.attr("field") = e.field();
      PyErr_SetObject(cls.ptr(), exc.ptr());
    } catch (const touchless::InvalidInput& e) {
      py::object exc = py::reinterpret_borrow<py::object>(PyExc_ValueError)(e.what());
      exc.attr("field") = e.field();
      PyErr_SetObject(PyExc_ValueError, exc.ptr());
    }
  });

  m.attr("__version__") = TOUCHLESS_VERSION;
  m.attr("k_coulomb") = touchless::kCoulomb;
  m.attr("mean_motion_geo") = touchless::kMeanMotionGEO;
  m.attr("earth_radius_m") = touchless::kEarthRadius_m;  // EGM96: J2, the shadow
  m.attr("deg") = touchless::kDeg;

  // Dependency order: types used by later signatures are registered first.
  bind_mass(m);
  bind_msm(m);
  bind_nbody(m);
  bind_optimizer(m);
  bind_scenario(m);
  bind_simulate(m);
  bind_charging(m);
  bind_tractor(m);
  bind_tabulated(m);
}
