// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Error types of touchless. Every invalid input raises an exception whose message
// names the field and the offending value (see docs/guide.md §9, "Errors").
#include <Eigen/Core>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace touchless {

//! A parameter or geometry that the model cannot accept (maps to Python ValueError).
class InvalidInput : public std::invalid_argument {
 public:
  InvalidInput(const std::string& field, const std::string& value, const std::string& why)
      : std::invalid_argument(field + " = " + value + ": " + why), field_(field) {}
  const std::string& field() const noexcept { return field_; }

 private:
  std::string field_;
};

//! The servicer outside a tabulated truth's domain (tabulated.hpp: a table never
//! extrapolates), refused before a run (check_table_domain) or at an evaluation. Maps to
//! Python touchless.TableDomainError, a ValueError.
class OutsideTable : public InvalidInput {
 public:
  using InvalidInput::InvalidInput;
};

//! A numerical failure during a run (integrator error, ill-conditioned MSM system).
class NumericalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

namespace detail {

template <class T>
std::string to_str(const T& v) {
  std::ostringstream os;
  os.precision(17);
  os << v;
  return os.str();
}

[[noreturn]] inline void fail(const std::string& field, double value, const std::string& why) {
  throw InvalidInput(field, to_str(value), why);
}

inline void require_finite(const std::string& field, double v) {
  if (!std::isfinite(v)) fail(field, v, "must be finite");
}

inline void require_positive(const std::string& field, double v) {
  if (!std::isfinite(v) || !(v > 0.0)) fail(field, v, "must be finite and > 0");
}

inline void require_nonnegative(const std::string& field, double v) {
  if (!std::isfinite(v) || v < 0.0) fail(field, v, "must be finite and >= 0");
}

template <class Derived>
void require_finite_vec(const std::string& field, const Derived& v) {
  for (Eigen::Index i = 0; i < v.size(); ++i)
    if (!std::isfinite(v.data()[i]))
      fail(field + "[" + std::to_string(i) + "]", v.data()[i], "must be finite");
}

}  // namespace detail
}  // namespace touchless
