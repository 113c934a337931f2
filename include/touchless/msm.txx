// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Common instantiations, compiled once in src/msm.cpp (keeps heavy templates out of
// every caller's build). Define TOUCHLESS_NO_EXTERN_TEMPLATES to instantiate inline.
#include "touchless/msm.hpp"

#ifndef TOUCHLESS_NO_EXTERN_TEMPLATES
namespace touchless {
extern template class MsmInteraction<1, 1>;
extern template class MsmInteraction<2, 1>;
extern template class MsmInteraction<3, 1>;
extern template class MsmInteraction<Eigen::Dynamic, 1>;
}  // namespace touchless
#endif
