# SPDX-License-Identifier: BSD-3-Clause
"""The same two bodies in Basilisk's msmForceTorque and in touchless (docs/basilisk.md §3);
examples/basilisk_msm.py prints and draws them.

The box-and-panel target (paper Table 3's 3-sphere model) and a servicer sphere of 2 m radius,
at +20 kV and -20 kV: forces and torques from touchless's two-body MSM (MsmInteraction), from
its N-body MSM (touchless.msm_nbody) and, where the Basilisk package is importable, from
Basilisk's msmForceTorque module. Run it with

    python examples/basilisk_msm.py          # or: python -m touchless.basilisk

Conventions, converted explicitly below:
- Basilisk's Coulomb constant is fixed at 8.99e9 N m^2/C^2 in msmForceTorque; touchless's is the
  k_c argument (the Scenario field k_c), given the same value here.
- Basilisk takes each craft's torque about its body origin, in its body frame; touchless takes
  the target torque about the target CM. The target's spheres go to Basilisk from the model's
  origin O (the bus centre), so its torque is moved to the CM: L_cm = L_O - r_cm x F_B.
- Basilisk's force is in the inertial frame N, touchless's two-body force in the target frame
  B: F_B = [BN] F_N, [BN] from the target's MRP sigma_BN.
"""

from __future__ import annotations

import numpy as np

# touchless is imported in the functions that use it: basilisk_msm() alone also serves
# tests/python/reference/make_msm_nbody_reference.py, run where only Basilisk is installed
# (it loads this file by path, without the package).

K_C_BASILISK = 8.99e9  #: [N m^2/C^2] hard-coded in Basilisk's msmForceTorque


def basilisk_msm(craft: list[dict]) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
    """Runs Basilisk's msmForceTorque for one update on craft given as touchless.msm_nbody takes
    them (radii [m], positions_B [m] from the body origin, r_BN_N [m], sigma_BN, phi_V [V]).
    Returns (force_N [N] (m, 3), torque_B [N m] (m, 3) about each body origin, charges [C])."""
    from Basilisk.architecture import messaging  # noqa: PLC0415 (optional dependency)
    from Basilisk.simulation import msmForceTorque  # noqa: PLC0415
    from Basilisk.utilities import SimulationBaseClass, simHelpers  # noqa: PLC0415

    sim = SimulationBaseClass.SimBaseClass()
    sim.CreateNewProcess("p").addTask(sim.CreateNewTask("t", 1_000_000_000))
    module = msmForceTorque.MsmForceTorque()
    sim.AddModelToTask("t", module)
    keep = []  # the messages must outlive the run
    for c, k in enumerate(craft):
        state = messaging.SCStatesMsgPayload()
        state.r_BN_N = [float(x) for x in k["r_BN_N"]]
        state.sigma_BN = [float(x) for x in k["sigma_BN"]]
        volt = messaging.VoltMsgPayload()
        volt.voltage = float(k["phi_V"])
        state_msg, volt_msg = messaging.SCStatesMsg().write(state), messaging.VoltMsg().write(volt)
        keep += [state_msg, volt_msg]
        module.addSpacecraftToModel(
            state_msg,
            messaging.DoubleVector([float(r) for r in k["radii"]]),
            simHelpers.npList2EigenXdVector([[float(x) for x in p] for p in k["positions_B"]]),
        )
        module.voltInMsgs[c].subscribeTo(volt_msg)
    sim.InitializeSimulation()
    sim.TotalSim.SingleStepProcesses()
    force = np.array([module.eForceOutMsgs[c].read().forceRequestInertial for c in range(len(craft))])
    torque = np.array([module.eTorqueOutMsgs[c].read().torqueRequestBody for c in range(len(craft))])
    charges = [np.ravel(module.chargeMsmOutMsgs[c].read().q) for c in range(len(craft))]
    return force, torque, charges


def two_bodies() -> dict:
    """The two bodies: the target's spheres from O in B, its CM, pose, and the servicer."""
    import touchless  # noqa: PLC0415
    from touchless import models  # noqa: PLC0415

    target = models.load_model("table3-3")
    r_cm_B = np.asarray(touchless.box_and_panel().cm_B_m)  # [m] the CM from O, in B
    sigma_BN = np.array([0.1, -0.2, 0.15])  # target attitude (MRP)
    dcm_BN = touchless.physics.dcm_BN_from_mrp(sigma_BN)
    r_cmN_N = np.array([7.0, -3.0, 2.0])  # [m] target CM in N
    r_ST_B = np.array([4.0, 12.0, 9.0])  # [m] servicer centre from the target CM, in B
    radii, r_SO_B = models.basilisk_spheres(target)  # Basilisk's lists, from the body origin O
    return {
        "target": {"radii": radii, "positions_B": r_SO_B, "sigma_BN": sigma_BN, "phi_V": -20e3,
                   "r_BN_N": r_cmN_N - dcm_BN.T @ r_cm_B},  # body origin O in N
        "servicer": {"radii": [2.0], "positions_B": [[0.0, 0.0, 0.0]], "sigma_BN": [0.0, 0.0, 0.0],
                     "phi_V": 20e3, "r_BN_N": r_cmN_N + dcm_BN.T @ r_ST_B},
        "r_cm_B": r_cm_B, "dcm_BN": dcm_BN, "r_ST_B": r_ST_B,
    }


def compare(use_basilisk: bool = True) -> dict[str, dict[str, np.ndarray]]:
    """Target force [N] and torque about its CM [N m], in B, from each code."""
    import touchless  # noqa: PLC0415

    b = two_bodies()
    r_cm_B, dcm_BN = b["r_cm_B"], b["dcm_BN"]
    out = {}
    # touchless two-body MSM: positions from the CM, the servicer from the CM, all in B.
    t = b["target"]
    ti = touchless.msm_interaction(np.asarray(t["radii"]), np.asarray(t["positions_B"]) - r_cm_B, b["r_ST_B"],
                                   servicer_radius=2.0, phi_S=20e3, phi_T=-20e3, k_c=K_C_BASILISK)
    out["touchless MsmInteraction"] = {"force_B": ti.force_target_B, "torque_cm_B": ti.torque_target_B}
    # touchless N-body MSM, Basilisk's form: take the target torque about the CM directly.
    nb = touchless.msm_nbody([{**t, "torque_point_B": r_cm_B}, b["servicer"]], k_c=K_C_BASILISK)
    out["touchless msm_nbody"] = {"force_B": dcm_BN @ nb.force_N[0], "torque_cm_B": nb.torque_B[0]}
    if use_basilisk:
        force_N, torque_O_B, _ = basilisk_msm([t, b["servicer"]])
        force_B = dcm_BN @ force_N[0]  # Basilisk's force is in N
        out["Basilisk msmForceTorque"] = {"force_B": force_B,
                                          "torque_cm_B": torque_O_B[0] - np.cross(r_cm_B, force_B)}  # O -> CM
    return out


def main() -> None:
    try:
        import Basilisk  # noqa: F401, PLC0415

        have_basilisk = True
    except ImportError:
        have_basilisk = False
    results = compare(have_basilisk)
    print("target force [N] and torque about its CM [N m], target body frame B (k_c = 8.99e9):")
    for name, r in results.items():
        print(f"  {name:25s} F_B = {np.array2string(r['force_B'], precision=9)}")
        print(f"  {'':25s} L_B = {np.array2string(r['torque_cm_B'], precision=9)}")
    if not have_basilisk:
        print("Basilisk is not importable here: its half is skipped (install the bsk package to compare).")
    else:
        ref = results["Basilisk msmForceTorque"]
        for name, r in results.items():
            dF = np.linalg.norm(r["force_B"] - ref["force_B"]) / np.linalg.norm(ref["force_B"])
            dL = np.linalg.norm(r["torque_cm_B"] - ref["torque_cm_B"]) / np.linalg.norm(ref["torque_cm_B"])
            print(f"  {name:25s} relative difference to Basilisk: force {dF:.1e}, torque {dL:.1e}")


if __name__ == "__main__":
    main()
