# SPDX-License-Identifier: BSD-3-Clause
"""Generates tractor_bsk.json: the reference simulator's own numbers for tests/python/test_tractor.py.

Run in an environment with the reference simulator installed (it is not a test dependency), from
this directory:

    python -m venv venv-bsk && venv-bsk/bin/pip install bsk==2.12.1 numpy
    venv-bsk/bin/python make_tractor_reference.py        # ~3 min, writes tractor_bsk.json

Contents (every output number is bsk's; this script only makes the inputs):
- "law": random states, gains, masses, attitudes and forces given to bsk's etSphericalControl, each
  with its inertial and body-frame thrust (one module update per case);
- "unit_test": the module's own unit-test case and its published expected values;
- "reorbit": bsk's scenarioDebrisReorbitET set-up (point-mass Earth from createEarth(), msmForceTorque
  with one sphere per craft, extForceTorque, simpleNav, etSphericalControl) at several task periods,
  with the debris's semimajor-axis rise after 1 and 5 orbits, the final separation and thrust.
"""

from __future__ import annotations

import json
import math
import platform
import time
from pathlib import Path

import numpy as np
from Basilisk.architecture import bskLogging, messaging
from Basilisk.fswAlgorithms import etSphericalControl
from Basilisk.simulation import extForceTorque, msmForceTorque, simpleNav, spacecraft
from Basilisk.utilities import SimulationBaseClass, macros, orbitalMotion, simHelpers, simIncludeGravBody

bskLogging.setDefaultLogLevel(bskLogging.BSK_WARNING)


def law_once(case: dict) -> tuple[list[float], list[float]]:
    """bsk's etSphericalControl thrust (inertial, body) for one case."""
    sim = SimulationBaseClass.SimBaseClass()
    proc = sim.CreateNewProcess("p")
    proc.addTask(sim.CreateNewTask("t", macros.sec2nano(1.0)))
    mod = etSphericalControl.etSphericalControl()
    mod.ModelTag = "et"
    sim.AddModelToTask("t", mod)
    mod.K = [float(x) for x in np.array(case["K"]).ravel()]
    mod.P = [float(x) for x in np.array(case["P"]).ravel()]
    mod.L_r = case["L_r_m"]
    mod.theta_r = case["theta_r_rad"]
    mod.phi_r = case["phi_r_rad"]
    mod.mu = case["mu_m3_s2"]
    keep = []

    def msg(payload_type, msg_type, **fields):
        p = payload_type()
        for k, v in fields.items():
            setattr(p, k, v)
        m = msg_type().write(p)
        keep.append(m)
        return m

    mod.servicerTransInMsg.subscribeTo(msg(messaging.NavTransMsgPayload, messaging.NavTransMsg,
                                           r_BN_N=case["r_S_N"], v_BN_N=case["v_S_N"]))
    mod.debrisTransInMsg.subscribeTo(msg(messaging.NavTransMsgPayload, messaging.NavTransMsg,
                                         r_BN_N=case["r_T_N"], v_BN_N=case["v_T_N"]))
    mod.servicerAttInMsg.subscribeTo(msg(messaging.NavAttMsgPayload, messaging.NavAttMsg, sigma_BN=case["sigma_BN"]))
    mod.servicerVehicleConfigInMsg.subscribeTo(msg(messaging.VehicleConfigMsgPayload, messaging.VehicleConfigMsg,
                                                   massSC=case["m_S_kg"]))
    mod.debrisVehicleConfigInMsg.subscribeTo(msg(messaging.VehicleConfigMsgPayload, messaging.VehicleConfigMsg,
                                                 massSC=case["m_T_kg"]))
    mod.eForceInMsg.subscribeTo(msg(messaging.CmdForceInertialMsgPayload, messaging.CmdForceInertialMsg,
                                    forceRequestInertial=case["F_es_S_N"]))
    rec_n = mod.forceInertialOutMsg.recorder()
    rec_b = mod.forceBodyOutMsg.recorder()
    sim.AddModelToTask("t", rec_n)
    sim.AddModelToTask("t", rec_b)
    sim.InitializeSimulation()
    sim.TotalSim.SingleStepProcesses()
    return [float(x) for x in rec_n.forceRequestInertial[0]], [float(x) for x in rec_b.forceRequestBody[0]]


def random_law_cases(rng: np.random.Generator, n: int) -> list[dict]:
    mu = 3.986004418e14
    cases = []
    for k in range(n):
        oe = orbitalMotion.ClassicElements()
        oe.a = float(rng.uniform(7.0e6, 4.3e7))
        oe.e = float(0.0 if k % 3 == 0 else rng.uniform(0, 0.3))
        oe.i, oe.Omega, oe.omega, oe.f = (float(x) for x in rng.uniform(0, [math.pi, 2 * math.pi, 2 * math.pi, 2 * math.pi]))
        r, v = orbitalMotion.elem2rv(mu, oe)
        rho = rng.normal(size=3)
        rho *= rng.uniform(10, 60) / np.linalg.norm(rho)
        rhod = rng.normal(size=3) * rng.uniform(0, 0.05)
        A = rng.normal(size=(3, 3))
        K = (A @ A.T + 0.1 * np.eye(3)) * rng.uniform(1e-8, 1e-6)
        B = rng.normal(size=(3, 3))
        P = (B @ B.T + 0.1 * np.eye(3)) * rng.uniform(1e-4, 2e-3)
        F = rng.normal(size=3) * rng.uniform(1e-4, 1e-2)
        cases.append(dict(
            r_S_N=list(map(float, r)), v_S_N=list(map(float, v)),
            r_T_N=list(map(float, np.array(r) + rho)), v_T_N=list(map(float, np.array(v) + rhod)),
            sigma_BN=list(map(float, rng.uniform(-0.5, 0.5, 3))), F_es_S_N=list(map(float, F)),
            m_S_kg=float(rng.uniform(100, 1000)), m_T_kg=float(rng.uniform(500, 5000)), mu_m3_s2=mu,
            K=K.tolist(), P=P.tolist(), L_r_m=float(rng.uniform(12.5, 40)),
            theta_r_rad=float(rng.uniform(-1, 1)), phi_r_rad=float(rng.uniform(-0.7, 0.7)),
        ))
    return cases


def unit_test_case() -> dict:
    """The module's unit test (src/fswAlgorithms/formationFlying/etSphericalControl/_UnitTest)."""
    mu = 3.986004418e14
    oe = orbitalMotion.ClassicElements()
    oe.a, oe.e = 42164.0e3, 0.0
    oe.i, oe.Omega, oe.omega, oe.f = (x * macros.D2R for x in (10.0, 20.0, 30.0, 40.0))
    r, v = orbitalMotion.elem2rv(mu, oe)
    rho = np.array([2.0, -20.0, -3.0])
    from Basilisk.utilities import RigidBodyKinematics as rbk
    sigma = rbk.EP2MRP([0.972960339471760, 0.107600839071972, -0.0289291519077161, 0.202319898714648])
    R_T, R_D, V_T, V_D, kc = 2.0, 3.0, 25000.0, -25000.0, 8.9875517923e9
    L = float(np.linalg.norm(rho))
    q_T = (L * (L * R_T * V_T - R_T * R_D * V_D)) / (kc * (L**2 - R_T * R_D))
    q_D = (L * (L * R_D * V_D - R_T * R_D * V_T)) / (kc * (L**2 - R_T * R_D))
    Fc_N = kc * q_T * q_D / L**2 * (-rho / L)
    Ki = 4e-7
    Pi = 1.85 * Ki**0.5
    case = dict(r_S_N=list(map(float, r)), v_S_N=list(map(float, v)), r_T_N=list(map(float, np.array(r) + rho)),
                v_T_N=list(map(float, v)), sigma_BN=list(map(float, sigma)), F_es_S_N=list(map(float, Fc_N)),
                m_S_kg=500.0, m_T_kg=2000.0, mu_m3_s2=mu, K=(Ki * np.eye(3)).tolist(), P=(Pi * np.eye(3)).tolist(),
                L_r_m=30.0, theta_r_rad=0.0, phi_r_rad=0.0,
                expected_N=[-0.00714223893615245, 0.00267752848271998, 0.000883681113161883],
                expected_B=[-0.00541988234898216, 0.00542736415350300, 0.000360862543207430])
    return case


def reorbit(dt_s: float, orbits: float) -> dict:
    """scenarioDebrisReorbitET's set-up at task period dt_s (both processes), for `orbits` orbits."""
    sim = SimulationBaseClass.SimBaseClass()
    dyn = sim.CreateNewProcess("dyn", 1)
    dyn.addTask(sim.CreateNewTask("dynTask", macros.sec2nano(dt_s)))
    sc_s = spacecraft.Spacecraft()
    sc_s.ModelTag = "Servicer"
    sc_s.hub.mHub = 500.0
    sc_d = spacecraft.Spacecraft()
    sc_d.ModelTag = "Debris"
    sc_d.hub.mHub = 2000.0
    sim.AddModelToTask("dynTask", sc_s)
    sim.AddModelToTask("dynTask", sc_d)
    cfg_s = messaging.VehicleConfigMsg().write(messaging.VehicleConfigMsgPayload(massSC=sc_s.hub.mHub))
    cfg_d = messaging.VehicleConfigMsg().write(messaging.VehicleConfigMsgPayload(massSC=sc_d.hub.mHub))
    grav = simIncludeGravBody.gravBodyFactory()
    earth = grav.createEarth()
    earth.isCentralBody = True
    mu = earth.mu
    grav.addBodiesTo(sc_s)
    grav.addBodiesTo(sc_d)
    msm = msmForceTorque.MsmForceTorque()
    msm.ModelTag = "msm"
    sim.AddModelToTask("dynTask", msm)
    volt_s = messaging.VoltMsg().write(messaging.VoltMsgPayload(voltage=25000.0))
    volt_d = messaging.VoltMsg().write(messaging.VoltMsgPayload(voltage=-25000.0))
    msm.addSpacecraftToModel(sc_s.scStateOutMsg, messaging.DoubleVector([5.0]), simHelpers.npList2EigenXdVector([[0.0, 0.0, 0.0]]))
    msm.addSpacecraftToModel(sc_d.scStateOutMsg, messaging.DoubleVector([4.0]), simHelpers.npList2EigenXdVector([[0.0, 0.0, 0.0]]))
    msm.voltInMsgs[0].subscribeTo(volt_s)
    msm.voltInMsgs[1].subscribeTo(volt_d)
    ext_s = extForceTorque.ExtForceTorque()
    ext_s.ModelTag = "eForceServicer"
    ext_s.cmdForceInertialInMsg.subscribeTo(msm.eForceOutMsgs[0])
    sc_s.addDynamicEffector(ext_s)
    sim.AddModelToTask("dynTask", ext_s)
    ext_d = extForceTorque.ExtForceTorque()
    ext_d.ModelTag = "eForceDebris"
    ext_d.cmdForceInertialInMsg.subscribeTo(msm.eForceOutMsgs[1])
    sc_d.addDynamicEffector(ext_d)
    sim.AddModelToTask("dynTask", ext_d)
    ext_c = extForceTorque.ExtForceTorque()
    ext_c.ModelTag = "control"
    sc_s.addDynamicEffector(ext_c)
    sim.AddModelToTask("dynTask", ext_c)
    nav_s = simpleNav.SimpleNav()
    nav_s.scStateInMsg.subscribeTo(sc_s.scStateOutMsg)
    sim.AddModelToTask("dynTask", nav_s)
    nav_d = simpleNav.SimpleNav()
    nav_d.scStateInMsg.subscribeTo(sc_d.scStateOutMsg)
    sim.AddModelToTask("dynTask", nav_d)
    fsw = sim.CreateNewProcess("fsw", 1)
    fsw.addTask(sim.CreateNewTask("fswTask", macros.sec2nano(dt_s)))
    et = etSphericalControl.etSphericalControl()
    et.ModelTag = "ETcontrol"
    et.servicerTransInMsg.subscribeTo(nav_s.transOutMsg)
    et.debrisTransInMsg.subscribeTo(nav_d.transOutMsg)
    et.servicerAttInMsg.subscribeTo(nav_s.attOutMsg)
    et.servicerVehicleConfigInMsg.subscribeTo(cfg_s)
    et.debrisVehicleConfigInMsg.subscribeTo(cfg_d)
    et.eForceInMsg.subscribeTo(msm.eForceOutMsgs[0])
    Ki = 4e-7
    Pi = 1.85 * Ki**0.5
    et.K = [Ki, 0, 0, 0, Ki, 0, 0, 0, Ki]
    et.P = [Pi, 0, 0, 0, Pi, 0, 0, 0, Pi]
    et.L_r, et.theta_r, et.phi_r, et.mu = 30.0, 0.0, 0.0, mu
    sim.AddModelToTask("fswTask", et)
    ext_c.cmdForceInertialInMsg.subscribeTo(et.forceInertialOutMsg)
    oe = orbitalMotion.ClassicElements()
    oe.a, oe.e, oe.i, oe.Omega, oe.omega, oe.f = 42164.0e3, 0.0, 0.0, 0.0, 0.0, 0.0
    r_S, v_S = orbitalMotion.elem2rv(mu, oe)
    sc_s.hub.r_CN_NInit = r_S
    sc_s.hub.v_CN_NInit = v_S
    oe = orbitalMotion.rv2elem(mu, r_S, v_S)
    sc_d.hub.r_CN_NInit = np.array([0.0, -50.0, 0.0]) + r_S
    sc_d.hub.v_CN_NInit = v_S
    n = math.sqrt(mu / oe.a**3)
    period = 2 * math.pi / n
    sim.InitializeSimulation()
    t0 = time.perf_counter()
    out = {"dt_s": dt_s, "orbits": orbits, "period_s": period, "mu": mu, "a0_m": float(oe.a), "marks": []}
    for k in range(1, int(orbits) + 1):
        sim.ConfigureStopTime(macros.sec2nano(k * period))
        sim.ExecuteSimulation()
        st_s, st_d = sc_s.scStateOutMsg.read(), sc_d.scStateOutMsg.read()
        el = orbitalMotion.rv2elem(mu, np.array(st_d.r_BN_N), np.array(st_d.v_BN_N))
        out["marks"].append({"orbit": k, "t_s": sim.TotalSim.CurrentNanos * macros.NANO2SEC,
                             "delta_a_m": float(el.a - oe.a),
                             "separation_m": float(np.linalg.norm(np.array(st_s.r_BN_N) - np.array(st_d.r_BN_N)))})
    out["wall_s"] = time.perf_counter() - t0
    out["final_separation_m"] = out["marks"][-1]["separation_m"]
    out["final_thrust_N"] = float(np.linalg.norm(et.forceInertialOutMsg.read().forceRequestInertial))
    return out


def main() -> None:
    rng = np.random.default_rng(22)
    t0 = time.perf_counter()
    cases = random_law_cases(rng, 60)
    for c in cases:
        c["thrust_N"], c["thrust_B"] = law_once(c)
    ut = unit_test_case()
    ut["thrust_N"], ut["thrust_B"] = law_once(ut)
    runs = [reorbit(dt, 5) for dt in (300.0, 30.0, 10.0, 3.0, 1.0)]
    doc = {
        "reference": "bsk 2.12.1 (etSphericalControl, msmForceTorque, scenarioDebrisReorbitET set-up)",
        "generated_by": "tests/python/reference/make_tractor_reference.py",
        "platform": platform.platform(),
        "law": cases,
        "unit_test": ut,
        "reorbit": runs,
        "wall_s": time.perf_counter() - t0,
    }
    Path(__file__).with_name("tractor_bsk.json").write_text(json.dumps(doc, indent=1))
    for r in runs:
        print(r["dt_s"], [round(m["delta_a_m"], 3) for m in r["marks"]], r["final_separation_m"], r["final_thrust_N"],
              round(r["wall_s"], 1))


if __name__ == "__main__":
    main()
