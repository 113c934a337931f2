# SPDX-License-Identifier: BSD-3-Clause
"""Writes the hand-made part of the seed corpora under tests/fuzz/corpus/ (reproducible):
TOML scenario files (every preset in full, small variations, the bad cases of
tests/python/test_toml.py) for fuzz_toml, and seeded random byte strings for the others.
The campaigns add what they find (campaign.sh with FUZZ_UPDATE_CORPUS=1 merges)."""

import hashlib
import json
import random
import sys
from pathlib import Path

HERE = Path(__file__).parent


def toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    raise TypeError(v)


def scenario_toml(d: dict) -> str:
    lines, tables = [], []
    for k, v in d.items():
        if v is None:
            continue
        if isinstance(v, dict):
            tables.append(f"[{k}]\n" + "".join(f"{kk} = {toml_value(vv)}\n" for kk, vv in v.items()))
        else:
            lines.append(f"{k} = {toml_value(v)}\n")
    return "".join(lines) + "\n" + "\n".join(tables)


def write(corpus: str, data: bytes) -> None:
    d = HERE / "corpus" / corpus
    d.mkdir(parents=True, exist_ok=True)
    (d / ("seed-" + hashlib.sha1(data).hexdigest()[:16])).write_bytes(data)


def main() -> None:
    import touchless

    for name in touchless.presets():
        write("fuzz_toml", scenario_toml(touchless.scenario(name).to_dict()).encode())
        write("fuzz_toml", f'preset = "{name}"\nhours = 1\n'.encode())
    write("fuzz_toml", b'preset = "fig8"\nhours = 12\norbit = "lead-follower"\nomega0_deg_s = [1.0, 2.0, -0.5]\n'
          b'believed_cm_B_m = [0.0, 0.2, 1.0]\n\n[optimizer]\nstarts = 4\nr_star_m = 20.0\n')
    write("fuzz_toml", b'orbit = "custom"\nX_r_m = [0, 0, 0, 20, 0, 0]\nrelative_motion = "fixed-inertial"\n'
          b'fixed_offset_N_m = [0, 20, 0]\ntiming = "sampled"\nrate_source = "inertial"\noffset_mass = "x-edge"\n')
    sys.path.insert(0, str(HERE.parent / "python"))  # tests/python
    import test_toml

    for text, _ in test_toml.BAD:
        write("fuzz_toml", text.encode())
    rng = random.Random(13)
    for corpus, count, size in [("fuzz_msm", 24, 256), ("fuzz_simulate", 24, 192), ("fuzz_result", 16, 160)]:
        for _ in range(count):
            write(corpus, bytes(rng.randrange(256) for _ in range(rng.randrange(8, size))))


if __name__ == "__main__":
    main()
