# SPDX-License-Identifier: BSD-3-Clause
"""``touchless mission FILE --out DIR``: a removal mission of phases (touchless.tractor.mission):
a per-phase summary printed and written to DIR/mission_summary.json, the tug engine's samples
to DIR/mission.csv, a removal's detumble phase (the detumble engine's Result) to
DIR/detumble.h5 and the whole removal to the viewer page DIR/mission.html, and a figure
DIR/mission.png."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from ._common import EXIT_FAILED, EXIT_USAGE, err

_MISSIONS = Path(__file__).resolve().parent.parent / "data" / "missions"


def _resolve(name: str) -> Path:
    p = Path(name)
    if p.exists():
        return p
    q = _MISSIONS / f"{name}.toml"
    if q.exists():
        return q
    known = ", ".join(sorted(x.stem for x in _MISSIONS.glob("*.toml")))
    raise ValueError(f"{name}: no such file, and not a shipped mission ({known})")


def _cmd_mission(args: argparse.Namespace) -> int:
    return run_mission_file(args.file, args.out)


def is_mission_file(path: str) -> bool:
    """True for a TOML file with [[phase]] tables (``touchless run`` hands it to the mission)."""
    from ..models import read_toml

    p = Path(path)
    if p.suffix != ".toml" or not p.is_file():
        return False
    try:
        return isinstance(read_toml(p, "file").get("phase"), list)
    except ValueError:
        return False


def run_mission_file(file: str, out_dir: str) -> int:
    """Runs the mission FILE (or a shipped one's name), writes and prints what ``touchless
    mission`` does; the exit status."""
    from .. import tractor

    try:
        r = tractor.mission(str(_resolve(file)))
    except (ValueError, TypeError) as e:
        err(str(e))
        return EXIT_USAGE
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    summary = {"mission": r.summary(), "phases": r.phases}
    (out / "mission_summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    cols = list(r.series)
    rows = zip(*(r.series[c] for c in cols), strict=True)
    with (out / "mission.csv").open("w") as f:
        f.write(",".join(cols) + "\n")
        for row in rows:
            f.write(",".join(f"{v:.10g}" for v in row) + "\n")
    written = ["mission_summary.json", "mission.csv", "mission.png"]
    if r.detumble is not None:
        from ..sweep.table import atomic_write

        atomic_write(out / "detumble.h5", r.detumble.save)
        from ..viewer import write_viewer

        write_viewer(r, out / "mission.html")  # every phase on one time line
        written += ["detumble.h5", "mission.html"]
    _figure(r, out / "mission.png")
    print(f"{'phase':<12} {'kind':<9} {'exit':<12} {'start d':>8} {'end d':>8} {'da km':>9} {'dV_S m/s':>9} "
          f"{'prop kg':>8} {'T/T0':>9}")
    for p in r.phases:
        print(f"{p['name']:<12} {p['kind']:<9} {p['exit']:<12} {p['t_start_s'] / 86400:8.2f} {p['t_end_s'] / 86400:8.2f} "
              f"{p['delta_a_m'] / 1e3:9.2f} {p['dv_S_m_s']:9.3f} {p['propellant_kg']:8.3f} {p['T_ratio_end']:9.2e}")
    print(f"{r!r}\nwrote {out}/{', '.join(written)}")
    if r.status in ("failed", "contact", "detumble-not-reached"):
        err(f"mission ended early: {r.status}: {r.message}")
        return EXIT_FAILED
    return 0


def _figure(r: Any, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    d = r.days
    fig, ax = plt.subplots(4, 1, figsize=(7, 8), sharex=True)
    T0 = r["T_rot_J"][0] if len(d) else 1.0
    if r.detumble is not None:  # a removal: the detumble engine's samples first
        det = r.detumble
        T0 = det.T[0]
        ax[0].semilogy(det.t / 86400.0, np.maximum(det.T / T0, 1e-12), color="C0")
        ax[2].plot(det.t / 86400.0, np.linalg.norm(det.r_H, axis=1), color="C0")
    ax[0].semilogy(d, np.maximum(r["T_rot_J"] / max(T0, 1e-300), 1e-12), color="C0")
    ax[0].set_ylabel("T_rot / T_rot0")
    ax[1].plot(d, (r["a_T_m"] - (r["a_T_m"][0] if len(d) else 0.0)) / 1e3)
    ax[1].set_ylabel("target Δa [km]")
    ax[2].plot(d, r["separation_m"], color="C0")
    ax[2].set_ylabel("separation [m]")
    ax[3].plot(d, r["thrust_N"] * 1e3)
    ax[3].set_ylabel("thrust [mN]")
    ax[3].set_xlabel("days")
    for p in r.phases[1:]:
        for a in ax:
            a.axvline(p["t_start_s"] / 86400, color="0.6", lw=0.8, ls="--")
    for a in ax:
        a.grid(True, alpha=0.3)
    ax[0].set_title(" → ".join(p["name"] for p in r.phases))
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def register(sub: Any) -> None:
    """Adds ``touchless mission`` to the command line's subparsers."""
    p = sub.add_parser("mission", help="run a removal mission of phases (detumble, transfer, tug) from a TOML file")
    p.add_argument("file", metavar="FILE.toml", help="a mission file, or the name of a shipped one (fig8-removal)")
    p.add_argument("--out", required=True, metavar="DIR", help="output directory")
    p.set_defaults(func=_cmd_mission)
