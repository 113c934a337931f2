// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Shared declarations of the Python bindings (module touchless._core). One translation
// unit per concept registers its part; module.cpp calls them in dependency order.
#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <array>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "touchless/fields.hpp"
#include "touchless/mass.hpp"
#include "touchless/scenario.hpp"
#include "touchless/tractor.hpp"

namespace touchless::python {

namespace py = pybind11;

void bind_mass(py::module_& m);       // mass.cpp: box_and_panel, msm_model (eqs 5-6, Table 3)
void bind_msm(py::module_& m);        // msm.cpp: MsmInteraction (eqs 1-4)
void bind_nbody(py::module_& m);      // nbody.cpp: msm_nbody, the N-body MSM (docs/basilisk.md)
void bind_optimizer(py::module_& m);  // optimizer.cpp: OrbitOptimizerSettings, optimize_orbit (eq 18)
void bind_scenario(py::module_& m);   // scenario.cpp: Scenario, presets (docs/model.md §7)
void bind_simulate(py::module_& m);   // simulate.cpp: Result, simulate (docs/model.md §3-§5)
void bind_charging(py::module_& m);   // charging.cpp: charging dynamics (docs/charging.md)
void bind_tractor(py::module_& m);    // tractor.cpp: the electrostatic tractor (docs/tractor.md)
void bind_tabulated(py::module_& m);  // tabulated.cpp: tabulated interactions (docs/fields.md)

//! A C++ enum spelled as strings in Python (and in TOML scenario files).
template <class E, std::size_t K>
using EnumNames = std::array<std::pair<E, const char*>, K>;

inline constexpr EnumNames<OffsetMass, 2> kOffsetMassNames{{{OffsetMass::Bus, "bus"}, {OffsetMass::XEdge, "x-edge"}}};
inline constexpr EnumNames<OrbitKind, 3> kOrbitNames{
    {{OrbitKind::LeadFollower, "lead-follower"}, {OrbitKind::Optimized, "optimized"}, {OrbitKind::Custom, "custom"}}};
inline constexpr EnumNames<ControlTiming, 2> kTimingNames{
    {{ControlTiming::Continuous, "continuous"}, {ControlTiming::Sampled, "sampled"}}};
inline constexpr EnumNames<RateSource, 2> kRateNames{{{RateSource::Hill, "hill"}, {RateSource::Inertial, "inertial"}}};
inline constexpr EnumNames<RelativeMotion, 2> kMotionNames{
    {{RelativeMotion::Orbit, "orbit"}, {RelativeMotion::FixedInertial, "fixed-inertial"}}};
inline constexpr EnumNames<TargetKind, 2> kTargetNames{
    {{TargetKind::BoxAndPanel, "box-and-panel"}, {TargetKind::Cylinder, "cylinder"}}};

//! The spelling table of an enum field type (found by overload on the enum).
inline const auto& enum_names(OffsetMass) { return kOffsetMassNames; }
inline const auto& enum_names(OrbitKind) { return kOrbitNames; }
inline const auto& enum_names(ControlTiming) { return kTimingNames; }
inline const auto& enum_names(RateSource) { return kRateNames; }
inline const auto& enum_names(RelativeMotion) { return kMotionNames; }
inline const auto& enum_names(TargetKind) { return kTargetNames; }
inline constexpr EnumNames<tractor::TugLaw, 2> kTugLawNames{
    {{tractor::TugLaw::Engine, "engine"}, {tractor::TugLaw::Reference, "reference"}}};
inline const auto& enum_names(tractor::TugLaw) { return kTugLawNames; }
inline constexpr EnumNames<tractor::TugTarget, 2> kTugTargetNames{
    {{tractor::TugTarget::Sphere, "sphere"}, {tractor::TugTarget::BoxAndPanel, "box-and-panel"}}};
inline const auto& enum_names(tractor::TugTarget) { return kTugTargetNames; }
inline constexpr EnumNames<tractor::TugPotential, 2> kTugPotentialNames{
    {{tractor::TugPotential::Fixed, "fixed"}, {tractor::TugPotential::Detumble, "detumble"}}};
inline constexpr EnumNames<tractor::PhaseKind, 2> kPhaseKindNames{
    {{tractor::PhaseKind::Transfer, "transfer"}, {tractor::PhaseKind::Tug, "tug"}}};
inline const auto& enum_names(tractor::PhaseKind) { return kPhaseKindNames; }
inline constexpr EnumNames<tractor::TugCharging, 2> kTugChargingNames{
    {{tractor::TugCharging::Ideal, "ideal"}, {tractor::TugCharging::Charging, "charging"}}};
inline const auto& enum_names(tractor::TugCharging) { return kTugChargingNames; }
inline const auto& enum_names(tractor::TugPotential) { return kTugPotentialNames; }

//! An explicit sphere model <-> None or {name, radius_m (n), position_O_m (n x 3), provenance}
//! (scenario.cpp); ValueError names the field and key.
py::object sphere_model_to_python(const std::optional<SphereModel>& m);
std::optional<SphereModel> sphere_model_from_python(const std::string& field, const py::handle& v);

//! Python repr of a value, for error messages.
inline std::string repr_str(const py::handle& v) { return py::repr(v).cast<std::string>(); }

//! The string of an enum value.
template <class E, std::size_t K>
const char* enum_to_string(const EnumNames<E, K>& names, E value) {
  for (const auto& [e, s] : names)
    if (e == value) return s;
  return "?";
}

//! Parses an enum from its string (case-insensitive, '_' accepted for '-'); throws
//! ValueError naming the field, the value and the accepted spellings.
template <class E, std::size_t K>
E enum_from_python(const EnumNames<E, K>& names, const char* field, const py::handle& v) {
  std::string known;
  for (const auto& [e, s] : names) known += std::string(known.empty() ? "" : ", ") + "'" + s + "'";
  if (!py::isinstance<py::str>(v))
    throw py::value_error(std::string(field) + " = " + repr_str(v) + ": must be one of " + known);
  std::string key = v.cast<std::string>();
  for (char& c : key) {
    if (c == '_') c = '-';
    if (c >= 'A' && c <= 'Z') c = char(c - 'A' + 'a');
  }
  for (const auto& [e, s] : names)
    if (key == s) return e;
  throw py::value_error(std::string(field) + " = " + repr_str(v) + ": must be one of " + known);
}

namespace detail {

template <class T>
struct is_optional : std::false_type {};
template <class T>
struct is_optional<std::optional<T>> : std::true_type {};

inline bool is_python_bool(const py::handle& v) {
  if (PyBool_Check(v.ptr())) return true;
  if (!py::hasattr(v, "dtype") || !py::hasattr(v, "ndim")) return false;
  return v.attr("ndim").cast<int>() == 0 && v.attr("dtype").attr("kind").cast<std::string>() == "b";
}

template <class T>
std::string expected() {
  if constexpr (std::is_same_v<T, bool>) return "expected a bool (true or false)";
  else if constexpr (std::is_unsigned_v<T>) return "expected a non-negative integer";
  else if constexpr (std::is_integral_v<T>) return "expected an integer";
  else if constexpr (std::is_floating_point_v<T>) return "expected a number";
  else if constexpr (std::is_same_v<T, std::string>) return "expected a string";
  else if constexpr (is_optional<T>::value) return expected<typename T::value_type>() + " or None";
  else return "expected a sequence of " + std::to_string(T::SizeAtCompileTime) + " numbers";
}

//! A short type name of a field for Python (Scenario.field_info).
template <class T>
std::string kind() {
  if constexpr (std::is_same_v<T, bool>) return "bool";
  else if constexpr (std::is_enum_v<T>) return "enum";
  else if constexpr (std::is_integral_v<T>) return "int";
  else if constexpr (std::is_floating_point_v<T>) return "float";
  else if constexpr (std::is_same_v<T, std::string>) return "str";
  else if constexpr (std::is_same_v<T, std::optional<SphereModel>>) return "sphere model";
  else if constexpr (is_optional<T>::value) return "optional " + kind<typename T::value_type>();
  else if constexpr (has_fields_v<T>) return "nested";
  else return "vector" + std::to_string(T::SizeAtCompileTime);
}

}  // namespace detail

//! Converts a Python value for a parameter field; ValueError names the field and value.
//! Stricter than pybind11's implicit conversions: no bool for numbers, no number for bool.
template <class T>
T cast_field(const std::string& field, const py::handle& v) {
  auto bad = [&]() { return py::value_error(field + " = " + repr_str(v) + ": " + detail::expected<T>()); };
  if constexpr (detail::is_optional<T>::value) {
    if (v.is_none()) return T{};
    return T{cast_field<typename T::value_type>(field, v)};
  } else {
    if constexpr (std::is_same_v<T, bool>) {
      if (!detail::is_python_bool(v)) throw bad();
    } else if constexpr (std::is_arithmetic_v<T>) {
      if (detail::is_python_bool(v)) throw bad();
      if constexpr (std::is_integral_v<T>)
        if (PyFloat_Check(v.ptr())) throw bad();
    } else if constexpr (std::is_same_v<T, std::string>) {
      if (!py::isinstance<py::str>(v)) throw bad();
    } else {
      if (py::isinstance<py::str>(v) || py::isinstance<py::bytes>(v)) throw bad();
    }
    try {
      return v.cast<T>();
    } catch (const py::cast_error&) {
      throw bad();
    } catch (py::error_already_set& e) {
      if (e.matches(PyExc_TypeError) || e.matches(PyExc_ValueError) || e.matches(PyExc_OverflowError)) throw bad();
      throw;
    }
  }
}

//! Binds the parameter fields of a plain struct as Python properties (getters return
//! copies, setters convert with cast_field) and records their names, so that the
//! generic to_dict / from_dict / __eq__ / __repr__ / pickle support in finish() covers
//! every field. Aliases (e.g. omega0_deg_s) are accepted by from_dict but not written.
template <class C>
class Fields {
 public:
  explicit Fields(py::class_<C>& cls) : cls_(cls) {}

  //! One field of the struct's list (visit_members): enums as strings, nested field
  //! structs as add_nested, everything else through cast_field.
  template <class T>
  Fields& add(const char* name, T C::*pm, const char* doc) {
    info_.append(py::make_tuple(name, detail::kind<T>(), doc));
    if constexpr (std::is_enum_v<T>) return add_enum(name, pm, enum_names(T{}), doc);
    else if constexpr (has_fields_v<T>) return add_nested(name, pm, doc);
    else if constexpr (std::is_same_v<T, std::optional<SphereModel>>) {
      const std::string field = name;
      return add_custom(
          name, [pm](const C& c) { return sphere_model_to_python(c.*pm); },
          [pm, field](C& c, const py::object& v) { c.*pm = sphere_model_from_python(field, v); }, doc);
    } else return add_plain(name, pm, doc);
  }

  //! Every field of C's list (fields.hpp), in order.
  Fields& add_all() {
    visit_members(FieldTag<C>{}, [this](const char* name, auto pm, const char* doc) { add(name, pm, doc); });
    return *this;
  }

  template <class T>
  Fields& add_plain(const char* name, T C::*pm, const char* doc) {
    names_.emplace_back(name);
    std::string field = name;
    cls_.def_property(
        name, [pm](const C& c) { return c.*pm; },
        [pm, field](C& c, const py::object& v) { c.*pm = cast_field<T>(field, v); }, doc);
    return *this;
  }

  template <class E, std::size_t K>
  Fields& add_enum(const char* name, E C::*pm, const EnumNames<E, K>& table, const char* doc) {
    names_.emplace_back(name);
    const char* field = name;
    cls_.def_property(
        name, [pm, &table](const C& c) { return std::string(enum_to_string(table, c.*pm)); },
        [pm, &table, field](C& c, const py::object& v) { c.*pm = enum_from_python(table, field, v); }, doc);
    return *this;
  }

  //! A field holding a nested Fields-bound struct: reads return a live reference, writes
  //! accept the struct or a dict of its fields (merged into the current value).
  template <class T>
  Fields& add_nested(const char* name, T C::*pm, const char* doc) {
    names_.emplace_back(name);
    const std::string field = name;
    cls_.def_property(
        name, [pm](C& c) -> T& { return c.*pm; },
        [pm, field](C& c, const py::object& v) {
          if (py::isinstance<T>(v)) {
            c.*pm = v.cast<T>();
            return;
          }
          if (!py::isinstance<py::dict>(v))
            throw py::value_error(field + " = " + repr_str(v) + ": expected a dict of its fields");
          py::object nested = py::cast(c.*pm);  // a copy: c is unchanged if an entry is bad
          const py::tuple known = nested.attr("field_names");
          for (auto item : v.cast<py::dict>()) {
            const std::string key = py::str(item.first);
            if (!known.contains(item.first))
              throw py::value_error(field + "." + key + " = " + repr_str(item.second) + ": unknown field; known: " +
                                    join(known));
            try {
              nested.attr(item.first) = item.second;
            } catch (py::error_already_set& e) {
              if (!e.matches(PyExc_ValueError)) throw;
              throw py::value_error(field + "." + py::str(e.value()).cast<std::string>());
            }
          }
          c.*pm = nested.cast<T>();
        },
        py::return_value_policy::reference_internal, doc);
    return *this;
  }

  //! A field with its own Python conversion (getter returns a plain Python value, setter
  //! raises ValueError naming the field); covered by to_dict / from_dict like the others.
  template <class Get, class Set>
  Fields& add_custom(const char* name, Get get, Set set, const char* doc) {
    names_.emplace_back(name);
    cls_.def_property(name, get, set, doc);
    return *this;
  }

  //! alias: name accepted by from_dict that sets `target` (both given -> ValueError).
  Fields& alias(const char* name, const char* target) {
    aliases_.emplace_back(name, target);
    return *this;
  }

  //! Adds field_names, to_dict, from_dict, __eq__, __repr__, copy and pickle support.
  //! validate (may be null) runs at the end of from_dict.
  void finish(void (*validate)(const C&)) {
    auto names = names_;
    auto aliases = aliases_;
    cls_.attr("field_names") = py::tuple(py::cast(names));
    cls_.attr("field_info") = py::tuple(info_);
    py::dict alias_map;
    for (const auto& [a, target] : aliases) alias_map[a.c_str()] = target;
    cls_.attr("aliases") = alias_map;
    cls_.def(
        "to_dict",
        [names](const py::object& self) {
          py::dict d;
          for (const auto& n : names) {
            py::object v = self.attr(n.c_str());
            if (py::hasattr(v, "to_dict")) v = v.attr("to_dict")();
            else if (py::hasattr(v, "tolist")) v = v.attr("tolist")();
            d[n.c_str()] = v;
          }
          return d;
        },
        "Every field as plain Python values (lists for vectors, strings for enums, a dict\n"
        "for nested settings); from_dict(to_dict()) reproduces the object exactly.");
    auto make = [names, aliases, validate](const py::dict& d) {
      py::object obj = py::cast(C{});
      for (const auto& [a, target] : aliases)
        if (d.contains(a) && d.contains(target))
          throw py::value_error(a + " and " + target + " both given: they set the same field");
      for (auto item : d) {
        const std::string key = py::str(item.first);
        bool known = false;
        for (const auto& n : names) known = known || n == key;
        for (const auto& al : aliases) known = known || al.first == key;
        if (!known) {
          std::string list;
          for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
          throw py::value_error(key + " = " + repr_str(item.second) + ": unknown field; known: " + list);
        }
        obj.attr(key.c_str()) = item.second;
      }
      if (validate) validate(obj.cast<const C&>());
      return obj.cast<C>();
    };
    cls_.def(py::init([make](const py::kwargs& fields) { return make(fields); }),
             "Defaults, with any fields given by keyword (validated, as from_dict).");
    cls_.def_static("from_dict", make, py::arg("d"),
                    "Builds an object from a dict of fields (as written by to_dict; missing fields keep\n"
                    "their defaults). Unknown keys and bad values raise ValueError naming the key.");
    cls_.def("__eq__", [](const py::object& a, const py::object& b) -> py::object {
      if (!py::isinstance<C>(b)) return py::reinterpret_borrow<py::object>(Py_NotImplemented);
      return py::bool_(a.attr("to_dict")().equal(b.attr("to_dict")()));
    });
    cls_.attr("__hash__") = py::none();
    cls_.def("__repr__", [names](const py::object& self) {
      const py::dict d = self.attr("to_dict")();
      const py::dict d0 = py::cast(C{}).attr("to_dict")();
      std::string out = py::str(py::type::of(self).attr("__name__")).cast<std::string>() + "(";
      bool first = true;
      for (const auto& n : names) {
        if (n != "name" && d[n.c_str()].equal(d0[n.c_str()])) continue;
        py::object v = self.attr(n.c_str());
        out += (first ? "" : ", ") + n + "=" + repr_str(py::hasattr(v, "tolist") ? v.attr("tolist")() : v);
        first = false;
      }
      return out + ")";
    });
    cls_.def("copy", [](const C& c) { return C(c); }, "An independent copy.");
    cls_.def("__copy__", [](const C& c) { return C(c); });
    cls_.def("__deepcopy__", [](const C& c, const py::object&) { return C(c); }, py::arg("memo"));
    cls_.def(py::pickle([](const py::object& self) { return self.attr("to_dict")(); },
                        [](const py::dict& d) { return py::type::of<C>().attr("from_dict")(d).template cast<C>(); }));
  }

 private:
  static std::string join(const py::tuple& t) {
    std::string s;
    for (auto v : t) s += (s.empty() ? "" : ", ") + py::str(v).cast<std::string>();
    return s;
  }
  py::class_<C>& cls_;
  std::vector<std::string> names_;
  std::vector<std::pair<std::string, std::string>> aliases_;
  py::list info_;  // (name, kind, doc) per field
};

//! A struct with a field list as a Python dict {name: value} (RunStats -> Result.stats).
template <class S>
py::dict fields_dict(const S& s) {
  py::dict d;
  visit_fields(s, [&d](const char* name, const auto& value) { d[name] = value; });
  return d;
}

//! The names of a struct's field list, in order.
template <class S>
py::tuple field_names_of() {
  py::list out;
  visit_members(FieldTag<S>{}, [&out](const char* name, auto, const char*) { out.append(name); });
  return py::tuple(out);
}

//! The (name, kind, doc) of every field of a struct's list, in order (as Scenario.field_info).
template <class S>
py::tuple field_info_of() {
  py::list out;
  visit_members(FieldTag<S>{}, [&out](const char* name, auto pm, const char* doc) {
    using T = std::remove_reference_t<decltype(std::declval<S>().*pm)>;
    out.append(py::make_tuple(name, detail::kind<T>(), doc));
  });
  return py::tuple(out);
}

}  // namespace touchless::python
