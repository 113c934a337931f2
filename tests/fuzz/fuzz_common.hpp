// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Byte decoding shared by the libFuzzer targets: every value is either a raw IEEE double
// (any bit pattern: NaN, inf, denormals), a special value, or a draw from a physical range,
// so the fuzzer reaches both the validation and the numerics behind it.
#include <fuzzer/FuzzedDataProvider.h>

#include <Eigen/Core>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <optional>
#include <string>
#include <type_traits>

#include "touchless/fields.hpp"

namespace touchless::fuzz {

inline double special(unsigned k) {
  constexpr double table[] = {0.0,
                              -0.0,
                              std::numeric_limits<double>::infinity(),
                              -std::numeric_limits<double>::infinity(),
                              std::numeric_limits<double>::quiet_NaN(),
                              std::numeric_limits<double>::denorm_min(),
                              std::numeric_limits<double>::max(),
                              std::numeric_limits<double>::lowest(),
                              std::numeric_limits<double>::min(),
                              1e-300,
                              1e300,
                              -1.0};
  return table[k % (sizeof table / sizeof table[0])];
}

//! A value meant to lie in [lo, hi]; one time in eight raw bits, one in eight special.
inline double value(FuzzedDataProvider& p, double lo, double hi) {
  const unsigned mode = p.ConsumeIntegral<unsigned char>();
  if (mode % 8 == 0) {
    double d = 0;
    const auto b = p.ConsumeBytes<unsigned char>(sizeof d);
    if (!b.empty()) std::memcpy(&d, b.data(), b.size());
    return d;
  }
  if (mode % 8 == 1) return special(mode / 8);
  return p.ConsumeFloatingPointInRange(lo, hi);
}

//! The scalar, string, enum and 3-vector fields of s on stderr, one per line: the decoded
//! input of a finding, to reproduce it outside the fuzzer (TOUCHLESS_FUZZ_DUMP=1).
template <class S>
void dump(const S& s) {
  visit_members(FieldTag<S>{}, [&](const char* name, auto member, const char*) {
    using T = std::decay_t<decltype(s.*member)>;
    const T& x = s.*member;
    if constexpr (std::is_same_v<T, bool>) std::fprintf(stderr, "%s = %s\n", name, x ? "true" : "false");
    else if constexpr (std::is_arithmetic_v<T>) std::fprintf(stderr, "%s = %.17g\n", name, double(x));
    else if constexpr (std::is_same_v<T, std::string>) std::fprintf(stderr, "%s = '%s'\n", name, x.c_str());
    else if constexpr (std::is_same_v<T, Eigen::Vector3d>)
      std::fprintf(stderr, "%s = [%.17g, %.17g, %.17g]\n", name, x[0], x[1], x[2]);
    else if constexpr (std::is_same_v<T, std::optional<Eigen::Vector3d>>) {
      if (x) std::fprintf(stderr, "%s = [%.17g, %.17g, %.17g]\n", name, (*x)[0], (*x)[1], (*x)[2]);
    } else if constexpr (std::is_enum_v<T>) std::fprintf(stderr, "%s = enum %d\n", name, int(x));
  });
}

//! A property the target promises was broken: report and crash (libFuzzer keeps the input).
[[noreturn]] inline void violated(const char* what, double a = 0, double b = 0) {
  std::fprintf(stderr, "PROPERTY VIOLATED: %s (%.17g vs %.17g)\n", what, a, b);
  std::abort();
}

}  // namespace touchless::fuzz
