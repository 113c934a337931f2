// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Field visitors: the one list of the fields of a parameter or statistics struct.
//
// Next to each such struct its header defines
//   template <class V> void visit_members(FieldTag<S>, V&& v)
// calling v("name", &S::member, "doc") for every field in order, so a new field needs one
// line there. The Python bindings generate properties, to_dict / from_dict, the list of
// known names and the stats dictionary from these lists.
#include <type_traits>
#include <utility>

namespace touchless {

template <class S>
struct FieldTag {};

//! Calls v(name, s.member) for every field of s (S const or not; v may take the member
//! by reference to change it).
template <class S, class V>
void visit_fields(S& s, V&& v) {
  visit_members(FieldTag<std::remove_const_t<S>>{},
                [&](const char* name, auto pm, const char* /*doc*/) { v(name, s.*pm); });
}

namespace detail {
struct AnyFieldVisitor {
  template <class P>
  void operator()(const char*, P, const char*) const {}
};
template <class S, class = void>
struct has_fields : std::false_type {};
template <class S>
struct has_fields<S, std::void_t<decltype(visit_members(FieldTag<S>{}, AnyFieldVisitor{}))>> : std::true_type {};
}  // namespace detail

//! True for a struct with a field list (visit_members).
template <class S>
inline constexpr bool has_fields_v = detail::has_fields<S>::value;

}  // namespace touchless
