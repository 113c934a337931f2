# SPDX-License-Identifier: BSD-3-Clause
"""Bit-identity of a change: the T, r_H and Delta-V histories of every preset and of a few
variants (the held and re-planned guidances, dwell, sampled timing, charging with and without
the Sun, the stop_T_ratio exit, the CVODE integrator), over 48 h, written before the change
and compared after it (docs/engine.md §3: a redesign keeps every result).

    .venv/bin/python benchmarks/preset_histories.py record before.npz     # on the old build
    .venv/bin/python benchmarks/preset_histories.py record after.npz      # on the new build
    .venv/bin/python benchmarks/preset_histories.py compare before.npz after.npz

compare prints every array that differs (its largest difference) and exits 1 if any does."""

from __future__ import annotations

import argparse
import sys
import warnings

import numpy as np

import touchless

VARIANTS: list[tuple[str, dict]] = [
    ("fig8", dict(guidance="hold", potential_law="minor-axis-energy", law_transverse_weight=0.1, replan_h=4,
                  hold_distance_m=12.75, hold_slew_h=3)),
    ("fig8", dict(guidance="replan", replan_h=6)),
    ("fig8", dict(dwell_s=60.0)),
    ("fig8", dict(timing="sampled")),
    ("fig8", dict(charging=True)),
    ("fig8", dict(stop_T_ratio=0.9)),
    ("fig8", dict(integrator="cvode-bdf+erk")),
    ("fig8-lf", dict(integrator="cvode-bdf+erk", erk_handover_steps=0)),
    ("fig8", dict(charging=True, charging_sun_N=[1.0, 0.0, 0.0], charging_eclipse=True)),
]


def record(path: str, hours: float) -> None:
    warnings.simplefilter("ignore")
    out = {}
    cases = [(name, {}) for name in touchless.presets()] + VARIANTS
    for i, (name, kw) in enumerate(cases):
        s = touchless.scenario(name, hours=min(hours, touchless.scenario(name).hours), **kw)
        r = touchless.run(s, progress=False)
        key = f"{i:02d}_{name}"
        out[f"{key}_T"], out[f"{key}_r_H"], out[f"{key}_dV"] = np.asarray(r.T), np.asarray(r.r_H), np.asarray(r.dV)
        print(f"{key} {kw}: {len(r.T)} samples, T(end) = {r.T[-1]!r} J", flush=True)
    np.savez(path, **out)


def compare(a_path: str, b_path: str) -> int:
    a, b = np.load(a_path), np.load(b_path)
    differ = 0
    for k in sorted(set(a.files) | set(b.files)):
        if k not in a.files or k not in b.files:
            print(f"{k}: only in {'the second' if k not in a.files else 'the first'}")
            differ += 1
        elif not np.array_equal(a[k], b[k]):
            d = np.max(np.abs(a[k] - b[k])) if a[k].shape == b[k].shape else f"shapes {a[k].shape} {b[k].shape}"
            print(f"{k}: differs, largest {d}")
            differ += 1
    print(f"{len(a.files)} arrays compared, {differ} differ")
    return 1 if differ else 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    rec = sub.add_parser("record")
    rec.add_argument("out")
    rec.add_argument("--hours", type=float, default=48.0)
    cmp = sub.add_parser("compare")
    cmp.add_argument("a")
    cmp.add_argument("b")
    args = ap.parse_args()
    if args.cmd == "record":
        record(args.out, args.hours)
        return 0
    return compare(args.a, args.b)


if __name__ == "__main__":
    sys.exit(main())
