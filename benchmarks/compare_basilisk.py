# SPDX-License-Identifier: BSD-3-Clause
"""Side-by-side cost of one MSM force/torque evaluation: touchless vs Basilisk's msmForceTorque.

What it measures, for the same problem in both codes -- one 2 m servicer sphere at
+20 kV and the paper's 3-sphere box-and-panel target at -20 kV (Table 3 radii and
positions, relative to the target CM), the servicer moved through the deterministic
64-position Fibonacci ring at 17.5 m of benchmarks/bench_common.hpp:

* touchless: the median real time of the Google Benchmark ``BM_Msm3_Schur_extern``
  (benchmarks/bench_msm.cpp; charges, force, torque and the SS/ST/TT decomposition of
  MsmInteraction<3>), run as a subprocess with ``--benchmark_repetitions=K``.
* Basilisk: ``MsmForceTorque.UpdateState(t)`` called from a tight Python loop on a module
  with two spacecraft (servicer: 1 sphere, target: 3 spheres) set up as in Basilisk's own
  unit test (addSpacecraftToModel, scStateInMsgs, voltInMsgs). Timed per repetition:
  - ``write + update``: write the next of 64 pre-built state payloads, then UpdateState;
  - ``write only``: the same payload writes without the update (subtracted);
  - ``update only``: UpdateState at a fixed position (a cross-check of the difference);
  - ``call overhead``: the Python -> SWIG cost of a trivially cheap Basilisk call (the empty
    UpdateState of a bare ``sysModel.SysModel``, and a ReadFunctor's ``isLinked()``), reported
    so the reader sees how much of the Basilisk time is interpreter/wrapper overhead.
  Each is the median over K repetitions of N calls.

Before timing, the Basilisk force and torque on the target at one ring position are
checked against touchless (``touchless.msm_interaction``, run in the touchless venv as a
subprocess -- this script never imports touchless); the check is skipped, with a message,
if that venv is absent.

Run it with the python of a venv with bsk==2.12.1, from the repository root:

    python benchmarks/compare_basilisk.py --bench build/ci/benchmarks/bench_msm

Options: --bench PATH (default build/ci/benchmarks/bench_msm), --reps K (default 9),
--calls N (default 20000), --touchless-python PATH (default .venv/bin/python).
Exit status: 0 on success, 2 if Basilisk or the bench binary is missing or fails.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shlex
import statistics
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent

# --- the geometry of benchmarks/bench_common.hpp (kept in sync by hand) -----------------
K_C = 8.99e9  # [N m^2/C^2] touchless kCoulomb and Basilisk's hard-coded kc
SERVICER_RADIUS = 2.0  # [m] kServicerRadius
SEPARATION = 17.5  # [m] kSeparation
PHI_S = 2.0e4  # [V] kPhiS
PHI_T = -2.0e4  # [V] kPhiT
RING = 64  # kRing
# Paper Table 3 three-sphere model from the bus centre O (src/mass.cpp msm_model_from_bus)
# and the CM of the box-and-panel target (box_and_panel().cm_B_m, offset mass at the bus).
TARGET_RADII = [2.039490, 1.323119, 1.120085]
TARGET_FROM_O = [
    [0.0, -0.008373, -0.166258],
    [0.0, 1.318888, 4.583897],
    [0.0, 1.554560, 8.971854],
]
TARGET_CM = [0.0, 0.238, 0.9775]
TARGET_POS = [[p[i] - TARGET_CM[i] for i in range(3)] for p in TARGET_FROM_O]  # rho_i = p_i - c


def ring() -> list[list[float]]:
    """bench_common.hpp ring(): servicer positions on the 17.5 m sphere (Fibonacci lattice)."""
    golden = math.pi * (3.0 - math.sqrt(5.0))
    out = []
    for k in range(RING):
        z = 1.0 - (2.0 * k + 1.0) / RING
        s = math.sqrt(1.0 - z * z)
        out.append([SEPARATION * s * math.cos(golden * k), SEPARATION * s * math.sin(golden * k), SEPARATION * z])
    return out


def fail(msg: str) -> None:
    print(f"compare_basilisk: error: {msg}", file=sys.stderr)
    sys.exit(2)


# --- touchless: the C++ benchmark --------------------------------------------------------
def run_bench(bench: Path, reps: int) -> tuple[float, list[float], list[str]]:
    cmd = [str(bench), "--benchmark_filter=BM_Msm3_Schur_extern$", f"--benchmark_repetitions={reps}",
           "--benchmark_format=json"]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        fail(f"{shlex.join(cmd)} exited with {p.returncode}:\n{p.stderr.strip()}")
    out = p.stdout
    try:
        data = json.loads(out[out.index("{"):])
    except ValueError as e:
        fail(f"cannot parse the JSON of {shlex.join(cmd)}: {e}")
    scale = {"ns": 1.0, "us": 1e3, "ms": 1e6, "s": 1e9}
    runs = [b["real_time"] * scale[b["time_unit"]] for b in data["benchmarks"] if b.get("run_type") == "iteration"]
    if not runs:
        fail(f"{shlex.join(cmd)} reported no BM_Msm3_Schur_extern run")
    return statistics.median(runs), runs, cmd


# --- touchless: the reference values, from its own venv -----------------------------------
_TOUCHLESS_SNIPPET = r"""
import json, sys
import touchless
g = json.loads(sys.stdin.read())
r = touchless.msm_interaction(g["radii"], g["pos"], g["r"], servicer_radius=g["R_S"],
                              phi_S=g["phi_S"], phi_T=g["phi_T"], k_c=g["k_c"])
print(json.dumps({"F": list(map(float, r.force_target_B)), "L": list(map(float, r.torque_target_B)),
                  "q": list(map(float, r.charges))}))
"""


def touchless_reference(python: Path, r: list[float]) -> dict | None:
    if not python.exists():
        return None
    g = {"radii": TARGET_RADII, "pos": TARGET_POS, "r": r, "R_S": SERVICER_RADIUS, "phi_S": PHI_S,
         "phi_T": PHI_T, "k_c": K_C}
    p = subprocess.run([str(python), "-c", _TOUCHLESS_SNIPPET], input=json.dumps(g), capture_output=True,
                       text=True, cwd=REPO)
    if p.returncode != 0:
        print(f"  (touchless check failed to run: {p.stderr.strip().splitlines()[-1:]})")
        return None
    return json.loads(p.stdout)


# --- Basilisk -----------------------------------------------------------------------------
def basilisk_setup(positions: list[list[float]]):
    from Basilisk.architecture import messaging
    from Basilisk.simulation import msmForceTorque
    from Basilisk.utilities import simHelpers

    eigen_list = simHelpers.npList2EigenXdVector  # as in _UnitTest/test_msmForceTorque.py

    module = msmForceTorque.MsmForceTorque()
    module.ModelTag = "msmForceTorque"

    payloads = []
    for r in positions:
        pl = messaging.SCStatesMsgPayload()
        pl.r_BN_N = list(r)
        pl.sigma_BN = [0.0, 0.0, 0.0]
        payloads.append(pl)
    sc_msg = messaging.SCStatesMsg().write(payloads[0])  # servicer: moves around the ring
    tgt_pl = messaging.SCStatesMsgPayload()
    tgt_pl.r_BN_N = [0.0, 0.0, 0.0]  # target B origin = its CM, B = N
    tgt_pl.sigma_BN = [0.0, 0.0, 0.0]
    tgt_msg = messaging.SCStatesMsg().write(tgt_pl)

    vs, vt = messaging.VoltMsgPayload(), messaging.VoltMsgPayload()
    vs.voltage, vt.voltage = PHI_S, PHI_T
    vs_msg, vt_msg = messaging.VoltMsg().write(vs), messaging.VoltMsg().write(vt)

    module.addSpacecraftToModel(sc_msg, messaging.DoubleVector([SERVICER_RADIUS]), eigen_list([[0.0, 0.0, 0.0]]))
    module.addSpacecraftToModel(tgt_msg, messaging.DoubleVector(TARGET_RADII), eigen_list(TARGET_POS))
    module.voltInMsgs[0].subscribeTo(vs_msg)
    module.voltInMsgs[1].subscribeTo(vt_msg)
    module.Reset(0)
    keep = (tgt_msg, vs_msg, vt_msg, vs, vt, tgt_pl)  # keep the message objects alive
    return module, sc_msg, payloads, keep


def basilisk_result(module) -> dict:
    import numpy as np  # a Basilisk dependency

    return {"F": list(module.eForceOutMsgs[1].read().forceRequestInertial),
            "L": list(module.eTorqueOutMsgs[1].read().torqueRequestBody),
            "q": [float(x) for c in (0, 1) for x in np.ravel(module.chargeMsmOutMsgs[c].read().q)]}


def time_loops(module, sc_msg, payloads, reps: int, calls: int) -> dict[str, list[float]]:
    from Basilisk.architecture import messaging, sysModel

    update, write = module.UpdateState, sc_msg.write
    pls = [payloads[k % RING] for k in range(calls)]
    ts = list(range(calls))
    bare = sysModel.SysModel()
    bare_update = bare.UpdateState
    reader = messaging.VoltMsg().write(messaging.VoltMsgPayload()).addSubscriber()
    is_linked = reader.isLinked
    clock = time.perf_counter_ns

    def write_update():
        t0 = clock()
        for pl, t in zip(pls, ts):
            write(pl)
            update(t)
        return (clock() - t0) / calls

    def write_only():
        t0 = clock()
        for pl, t in zip(pls, ts):
            write(pl)
        return (clock() - t0) / calls

    def update_only():
        t0 = clock()
        for pl, t in zip(pls, ts):
            update(t)
        return (clock() - t0) / calls

    def empty_update():
        t0 = clock()
        for pl, t in zip(pls, ts):
            bare_update(t)
        return (clock() - t0) / calls

    def linked():
        t0 = clock()
        for pl, t in zip(pls, ts):
            is_linked()
        return (clock() - t0) / calls

    def empty_loop():
        t0 = clock()
        for pl, t in zip(pls, ts):
            pass
        return (clock() - t0) / calls

    fns = {"write + update": write_update, "write only": write_only, "update only": update_only,
           "empty SysModel.UpdateState": empty_update, "ReadFunctor.isLinked()": linked,
           "empty Python loop": empty_loop}
    for f in fns.values():  # warm-up
        f()
    out: dict[str, list[float]] = {k: [] for k in fns}
    for _ in range(reps):  # interleaved, so drifts of the machine hit every series alike
        for k, f in fns.items():
            out[k].append(f())
    return out


def rel_diff(a: list[float], b: list[float]) -> float:
    num = math.sqrt(sum((x - y) ** 2 for x, y in zip(a, b)))
    den = math.sqrt(sum(y * y for y in b))
    return num / den


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bench", default="build/ci/benchmarks/bench_msm", help="the bench_msm executable")
    ap.add_argument("--reps", type=int, default=9, help="repetitions K of both sides (median taken)")
    ap.add_argument("--calls", type=int, default=20000, help="Basilisk calls N per repetition")
    ap.add_argument("--touchless-python", default=str(REPO / ".venv" / "bin" / "python"),
                    help="python of the venv with touchless, for the agreement check")
    a = ap.parse_args()

    try:
        import Basilisk  # noqa: F401
        from Basilisk.simulation import msmForceTorque  # noqa: F401
    except ImportError as e:
        fail(f"Basilisk is not importable by {sys.executable} ({e}); run this with a venv with bsk==2.12.1")
    bench = Path(a.bench)
    if not bench.is_absolute() and not bench.exists():
        bench = REPO / bench
    if not (bench.is_file() and os.access(bench, os.X_OK)):
        fail(f"bench executable {a.bench} not found or not executable (build the benchmarks target first)")
    try:
        from importlib.metadata import version
        bsk_version = version("bsk")
    except Exception:  # noqa: BLE001
        bsk_version = "unknown"

    positions = ring()
    module, sc_msg, payloads, _keep = basilisk_setup(positions)

    # --- agreement at one ring position --------------------------------------------------
    k0 = 5
    sc_msg.write(payloads[k0])
    module.UpdateState(0)
    bsk = basilisk_result(module)
    print(f"Agreement at ring position {k0}, r_ST = {[round(x, 6) for x in positions[k0]]} m:")
    ref = touchless_reference(Path(a.touchless_python), positions[k0])
    if ref is None:
        print(f"  skipped: no touchless venv python at {a.touchless_python} (or it failed)")
    else:
        for key, name in (("F", "force on target [N]"), ("L", "torque on target [N m]"), ("q", "charges [C]")):
            print(f"  {name:24s} Basilisk {['%.10e' % x for x in bsk[key]]}")
            print(f"  {'':24s} touchless{['%.10e' % x for x in ref[key]]}  rel. diff {rel_diff(bsk[key], ref[key]):.2e}")

    # --- timing -------------------------------------------------------------------------------
    print(f"\nTiming: Basilisk {a.reps} x {a.calls} calls, then touchless bench_msm ({a.reps} repetitions) ...",
          flush=True)
    loops = time_loops(module, sc_msg, payloads, a.reps, a.calls)
    med = {k: statistics.median(v) for k, v in loops.items()}
    t_ns, t_runs, cmd = run_bench(bench, a.reps)

    bsk_raw = med["write + update"] - med["write only"]  # per UpdateState, message write subtracted
    overhead = med["empty SysModel.UpdateState"]
    bsk_net = bsk_raw - overhead

    print("\nBasilisk per-call medians [ns] (range over repetitions):")
    for k, v in loops.items():
        print(f"  {k:28s} {med[k]:10.1f}   [{min(v):.1f} .. {max(v):.1f}]")
    print(f"\ntouchless BM_Msm3_Schur_extern real_time [ns]: median {t_ns:.2f}   "
          f"[{min(t_runs):.2f} .. {max(t_runs):.2f}]")

    rows = [
        ("touchless (C++, bench_msm)", t_ns, 1.0),
        ("Basilisk UpdateState, raw", bsk_raw, bsk_raw / t_ns),
        ("Basilisk minus call overhead", bsk_net, bsk_net / t_ns),
    ]
    print(f"\nOne MSM evaluation, 1 servicer + 3 target spheres (median per evaluation), bsk {bsk_version}:")
    print(f"  {'':32s} {'ns':>10s} {'x touchless':>12s}")
    for name, ns, ratio in rows:
        print(f"  {name:32s} {ns:10.1f} {ratio:12.1f}")
    print(f"  (raw = 'write + update' - 'write only'; 'update only' at a fixed position: {med['update only']:.1f} ns;"
          f"\n   call overhead = empty SysModel.UpdateState {overhead:.1f} ns, isLinked() "
          f"{med['ReadFunctor.isLinked()']:.1f} ns, empty loop {med['empty Python loop']:.1f} ns)")
    print("\nReproduce:")
    print(f"  {shlex.join([sys.executable, *sys.argv])}")
    print(f"  touchless side alone: {shlex.join(cmd)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
