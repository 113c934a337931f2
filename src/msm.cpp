// SPDX-License-Identifier: BSD-3-Clause
// Explicit instantiations of the MSM interaction for the sphere counts the engine uses.
#include "touchless/msm.hpp"

namespace touchless {
template class MsmInteraction<1, 1>;
template class MsmInteraction<2, 1>;
template class MsmInteraction<3, 1>;
template class MsmInteraction<Eigen::Dynamic, 1>;
}  // namespace touchless
