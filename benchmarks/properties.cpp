// SPDX-License-Identifier: BSD-3-Clause
// Prints the box-and-panel mass properties and the MSM force and torque at the paper's
// 17.5 m separation (docs/model.md §1-§2).
#include <cstdio>

#include "touchless/touchless.hpp"

using namespace touchless;

int main() {
  for (OffsetMass where : {OffsetMass::Bus, OffsetMass::XEdge}) {
    const MassProperties mp = box_and_panel(where);
    std::printf("box-and-panel, offset mass %s: mass %.1f kg, CM [%.4f %.4f %.4f] m\n",
                where == OffsetMass::Bus ? "in the bus (eq 5)" : "at the +x edge (eq 6)", mp.mass_kg,
                mp.cm_B_m.x(), mp.cm_B_m.y(), mp.cm_B_m.z());
    for (int r = 0; r < 3; ++r)
      std::printf("  I[%d] = [%10.2f %10.2f %10.2f] kg m^2\n", r, mp.inertia_cm_B(r, 0), mp.inertia_cm_B(r, 1),
                  mp.inertia_cm_B(r, 2));
  }
  const MassProperties mp = box_and_panel();
  const SphereSet<1> servicer(VectorN<1>::Constant(2.0), Positions<1>::Zero());
  std::printf("\nMSM at 17.5 m, phi_S = +20 kV, phi_T = -20 kV, servicer on each body axis from the CM:\n");
  for (int n : {3, 2, 1}) {
    const MsmInteraction<Eigen::Dynamic> msm(msm_model<Eigen::Dynamic>(mp.cm_B_m, n), servicer);
    for (int axis = 0; axis < 3; ++axis) {
      const Eigen::Vector3d r = 17.5 * Eigen::Vector3d::Unit(axis);
      const auto res = msm.evaluate(r, 2e4, -2e4);
      std::printf("  %d-sphere, servicer at +%c: F_T = [%+.4e %+.4e %+.4e] N, L_T = [%+.4e %+.4e %+.4e] N m\n", n,
                  "xyz"[axis], res.F_T_B.x(), res.F_T_B.y(), res.F_T_B.z(), res.L_T_B.x(), res.L_T_B.y(),
                  res.L_T_B.z());
    }
  }
  return 0;
}
