// SPDX-License-Identifier: BSD-3-Clause
// The field lists of fields.hpp (visit_members next to Scenario, OrbitOptimizerSettings and
// RunStats): every entry names a distinct member of the struct, names are unique, and
// visit_fields reaches the members themselves (writes through it change the struct).
#include <catch2/catch.hpp>
#include <cstdint>
#include <set>
#include <string>
#include <type_traits>

#include "touchless/fields.hpp"
#include "touchless/scenario.hpp"
#include "touchless/simulator.hpp"

using namespace touchless;

namespace {

//! Names and member offsets of a struct's list; each entry must be a distinct member.
template <class S>
void check_distinct_members(std::size_t min_fields) {
  S s{};
  std::set<std::string> names;
  std::set<std::uintptr_t> addresses;
  const auto base = reinterpret_cast<std::uintptr_t>(&s);
  std::size_t n = 0;
  visit_fields(s, [&](const char* name, auto& member) {
    ++n;
    names.insert(name);
    const auto a = reinterpret_cast<std::uintptr_t>(&member);
    CHECK(a >= base);
    CHECK(a + sizeof(member) <= base + sizeof(S));
    addresses.insert(a);
  });
  CHECK(n >= min_fields);
  CHECK(names.size() == n);      // no name twice
  CHECK(addresses.size() == n);  // no member twice
}

}  // namespace

TEST_CASE("every field list entry is a distinct member with a unique name") {
  check_distinct_members<Scenario>(40);
  check_distinct_members<OrbitOptimizerSettings>(7);
  check_distinct_members<RunStats>(17);
}

TEST_CASE("visit_fields writes through to the members") {
  Scenario s;
  int k = 0;
  visit_fields(s, [&](const char*, auto& m) {
    using T = std::decay_t<decltype(m)>;
    if constexpr (std::is_same_v<T, double>) m = 1000.0 + k++;
    else if constexpr (std::is_same_v<T, int>) m = 7;
  });
  CHECK(s.servicer_radius_m == 1000.0);  // the first double of the list
  CHECK(s.charging_reuse_rtol == 1000.0 + (k - 1));  // the last one
  CHECK(s.erk_handover_steps == 7);
  CHECK(s.truth_spheres == 7);

  RunStats st;
  visit_fields(st, [](const char* name, auto& m) {
    if constexpr (std::is_same_v<std::decay_t<decltype(m)>, long>) m = long(std::string(name).size());
  });
  CHECK(st.cvode_reinits == long(std::string("cvode_reinits").size()));
  CHECK(st.handovers == long(std::string("handovers").size()));

  const Scenario c;  // a const struct is visited read-only
  std::size_t n = 0;
  visit_fields(c, [&](const char*, const auto&) { ++n; });
  CHECK(n > 40);
  STATIC_REQUIRE(has_fields_v<Scenario>);
  STATIC_REQUIRE(has_fields_v<OrbitOptimizerSettings>);
  STATIC_REQUIRE(has_fields_v<RunStats>);
  STATIC_REQUIRE_FALSE(has_fields_v<double>);
}
