# SPDX-License-Identifier: BSD-3-Clause
"""Drives the reference simulator's charging module (bsk 2.12.1, spacecraftChargingDynamics).

Used only by make_charging_reference.py, in a separate environment with bsk installed.
A case is a dict: plasma {n_e_m3, T_e_eV, n_i_m3, T_i_eV, ion_bulk_speed_m_s, photo_current_A_m2,
T_photo_eV}, servicer/target {capacitance_F, area_m2, sunlit_area_m2, speed_m_s}, beam None or
{energy_eV, current_A, alpha}.
"""

from __future__ import annotations

from Basilisk.architecture import messaging
from Basilisk.simulation import spacecraftChargingDynamics
from Basilisk.utilities import SimulationBaseClass

TERMS = ("plasma_electron", "plasma_ion", "photoelectric", "electron_beam")


class Run:
    """One reference simulation at a fixed task period dt_ns [ns]."""

    def __init__(self, case: dict, phi0_S_V: float, phi0_T_V: float, dt_ns: int, capacitance_scale: float = 1.0):
        self.sim = SimulationBaseClass.SimBaseClass()
        proc = self.sim.CreateNewProcess("p")
        proc.addTask(self.sim.CreateNewTask("t", dt_ns))
        m = spacecraftChargingDynamics.SpacecraftChargingDynamics()
        p = case["plasma"]
        m.setDensityElectrons(p["n_e_m3"])
        m.setTempElectrons(p["T_e_eV"])
        m.setDensityIons(p["n_i_m3"])
        m.setTempIons(p["T_i_eV"])
        m.setBulkVelocityIons(p["ion_bulk_speed_m_s"])
        m.setFluxPhotoelectrons(p["photo_current_A_m2"])
        m.setTempPhotoelectrons(p["T_photo_eV"])
        m.setServicerCapacitance(case["servicer"]["capacitance_F"] * capacitance_scale)
        m.setTargetCapacitance(case["target"]["capacitance_F"] * capacitance_scale)
        m.setServicerPotentialInit(phi0_S_V)
        m.setTargetPotentialInit(phi0_T_V)
        self.msgs = []  # keep the message objects alive

        def state(speed):
            pl = messaging.SCStatesMsgPayload()
            pl.v_BN_N = [speed, 0.0, 0.0]
            msg = messaging.SCStatesMsg().write(pl)
            self.msgs.append(msg)
            return msg

        def area(a):
            pl = messaging.ProjectedAreaMsgPayload()
            pl.area = a
            msg = messaging.ProjectedAreaMsg().write(pl)
            self.msgs.append(msg)
            return msg

        s, t = case["servicer"], case["target"]
        m.servicerStateInMsg.subscribeTo(state(s["speed_m_s"]))
        m.targetStateInMsg.subscribeTo(state(t["speed_m_s"]))
        m.servicerSurfaceAreaInMsg.subscribeTo(area(s["area_m2"]))
        m.targetSurfaceAreaInMsg.subscribeTo(area(t["area_m2"]))
        m.servicerSunlitAreaInMsg.subscribeTo(area(s["sunlit_area_m2"]))
        m.targetSunlitAreaInMsg.subscribeTo(area(t["sunlit_area_m2"]))
        if case.get("beam"):
            b = case["beam"]
            pl = messaging.ElectronBeamMsgPayload()
            pl.energyEB = b["energy_eV"]
            pl.currentEB = b["current_A"]
            pl.alphaEB = b["alpha"]
            msg = messaging.ElectronBeamMsg().write(pl)
            self.msgs.append(msg)
            m.electronBeamInMsg.subscribeTo(msg)
        self.sim.AddModelToTask("t", m)
        self.m = m
        self.sim.InitializeSimulation()

    def run_to(self, t_ns: int) -> tuple[float, float]:
        self.sim.ConfigureStopTime(t_ns)
        self.sim.ExecuteSimulation()
        return self.m.servicerPotentialOutMsg.read().voltage, self.m.targetPotentialOutMsg.read().voltage

    def currents(self) -> dict:
        m = self.m
        return {
            "servicer": {
                "plasma_electron": m.servicerPlasmaElectronCurrentOutMsg.read().current,
                "plasma_ion": m.servicerPlasmaIonCurrentOutMsg.read().current,
                "photoelectric": m.servicerPhotoelectricCurrentOutMsg.read().current,
                "electron_beam": m.servicerEBCurrentOutMsg.read().current,
            },
            "target": {
                "plasma_electron": m.targetPlasmaElectronCurrentOutMsg.read().current,
                "plasma_ion": m.targetPlasmaIonCurrentOutMsg.read().current,
                "photoelectric": m.targetPhotoelectricCurrentOutMsg.read().current,
                "electron_beam": m.targetEBCurrentOutMsg.read().current,
            },
        }


def currents_at(case: dict, phi_S_V: float, phi_T_V: float) -> tuple[dict, tuple[float, float]]:
    """The reference's currents at the given potentials: one step with the capacitances scaled by
    1e30, so that the potentials (and the last RK4 stage the currents are published at) stay put."""
    r = Run(case, phi_S_V, phi_T_V, dt_ns=1, capacitance_scale=1e30)
    phi = r.run_to(0)
    return r.currents(), phi
