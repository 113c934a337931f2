# SPDX-License-Identifier: BSD-3-Clause
"""atheris target: the HDF5 result reader, touchless.result.load.

One input in four is written as raw bytes (not HDF5, or a damaged one); the others start
from a valid result file and remove a few members or replace them by fuzzed values of
another type or shape (root attributes, scenario_json, the arrays, the warnings, the stats
group), edited in memory. load documents OSError for a file HDF5 cannot open and ValueError for a
file that is not a readable touchless result; any other exception is a defect.

Run: .venv/bin/python tests/fuzz/fuzz_result.py CORPUS_DIR [libFuzzer flags], or through
tests/fuzz/campaign.sh.
"""

import io
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import atheris_common  # noqa: E402

import atheris  # noqa: E402
import h5py  # noqa: E402
import numpy as np  # noqa: E402
import touchless  # noqa: E402

result = atheris_common.instrumented("touchless.result", also=("json",))
# One file in memory, rewritten for each input: load() reads a path.
PATH = atheris_common.scratch_path("result.h5")
SCENARIO = touchless.scenario("fig8-lf").to_dict()
FIELDS = sorted(SCENARIO)
SHAPES = {"omega_BN_B": 3, "quat_BN": 4, "H_N": 3, "r_H": 3, "v_H": 3, "X": 6}


def fuzzed_value(fdp: atheris.FuzzedDataProvider):
    kind = fdp.ConsumeIntInRange(0, 7)
    if kind == 0:
        return fdp.ConsumeInt(8)
    if kind == 1:
        return fdp.ConsumeRegularFloat() if fdp.ConsumeBool() else fdp.ConsumeFloat()
    if kind == 2:
        return fdp.ConsumeUnicodeNoSurrogates(fdp.ConsumeIntInRange(0, 40))
    if kind == 3:
        return np.array([fdp.ConsumeFloat() for _ in range(fdp.ConsumeIntInRange(0, 4))])
    if kind == 4:
        return fdp.ConsumeBool()
    if kind == 5:
        return np.bytes_(fdp.ConsumeBytes(fdp.ConsumeIntInRange(0, 20)))
    if kind == 6:
        return np.array([fdp.ConsumeInt(4) for _ in range(fdp.ConsumeIntInRange(1, 3))])
    return None  # member left out


def json_value(fdp: atheris.FuzzedDataProvider):
    kind = fdp.ConsumeIntInRange(0, 6)
    if kind == 0:
        return fdp.ConsumeInt(8)
    if kind == 1:
        return fdp.ConsumeFloat()  # NaN and inf become NaN/Infinity in JSON
    if kind == 2:
        return fdp.ConsumeUnicodeNoSurrogates(fdp.ConsumeIntInRange(0, 20))
    if kind == 3:
        return [fdp.ConsumeFloat() for _ in range(fdp.ConsumeIntInRange(0, 7))]
    if kind == 4:
        return None
    if kind == 5:
        return {fdp.ConsumeUnicodeNoSurrogates(8): fdp.ConsumeFloat()}
    return fdp.ConsumeBool()


def scenario_json(fdp: atheris.FuzzedDataProvider) -> str:
    mode = fdp.ConsumeIntInRange(0, 3)
    if mode == 0:
        return fdp.ConsumeUnicodeNoSurrogates(fdp.ConsumeIntInRange(0, 200))
    d = dict(SCENARIO)
    for _ in range(fdp.ConsumeIntInRange(0, 3)):
        key = FIELDS[fdp.ConsumeIntInRange(0, len(FIELDS) - 1)] if fdp.ConsumeIntInRange(0, 7) else fdp.ConsumeUnicodeNoSurrogates(10)
        if fdp.ConsumeIntInRange(0, 7) == 0:
            d.pop(key, None)
        else:
            d[key] = json_value(fdp)
    text = json.dumps(d)
    if mode == 3 and text:  # a truncated document
        text = text[: fdp.ConsumeIntInRange(0, len(text))]
    return text


def array(fdp: atheris.FuzzedDataProvider, name: str, n: int):
    kind = fdp.ConsumeIntInRange(0, 9)
    cols = SHAPES.get(name)
    if name == "X_r":
        shape = (6,)
    else:
        shape = (n, cols) if cols else (n,)
    if kind <= 5:
        return np.zeros(shape)
    if kind == 6:
        return None
    if kind == 7:
        return np.zeros((fdp.ConsumeIntInRange(0, 3), fdp.ConsumeIntInRange(0, 7)))
    if kind == 8:
        return np.array([b"x"] * max(n, 1))
    return fdp.ConsumeFloat()  # a scalar dataset


def _template() -> bytes:
    """A valid result file (4 samples), written once; every input starts from its bytes."""
    n = 4
    arrays = {name: np.zeros((6,) if name == "X_r" else (n, SHAPES[name]) if name in SHAPES else (n,))
              for name in result.ARRAYS}
    arrays["t"] = np.arange(n, dtype=float)
    r = result.Result(scenario=touchless.scenario("fig8-lf"), completed=True, error="", stats={"steps": 1}, **arrays)
    r.save(PATH)
    with open(PATH, "rb") as f:
        return f.read()


MEMBERS = ["format", "format_version", "completed", "error", "scenario_json"]


def structured(fdp: atheris.FuzzedDataProvider) -> bytes:
    """The template with a few members each removed or replaced by a fuzzed value, edited
    in memory (h5py on a BytesIO file image); returns the file's bytes."""
    image = io.BytesIO(TEMPLATE)
    with h5py.File(image, "r+") as f:
        for _ in range(fdp.ConsumeIntInRange(1, 4)):
            what = fdp.ConsumeIntInRange(0, 4)
            if what == 0:  # a root attribute
                key = MEMBERS[fdp.ConsumeIntInRange(0, len(MEMBERS) - 1)]
                v = scenario_json(fdp) if key == "scenario_json" and fdp.ConsumeBool() else fuzzed_value(fdp)
                if key in f.attrs:
                    del f.attrs[key]
                if v is not None:
                    f.attrs[key] = v
            elif what in (1, 2):  # an array
                name = list(result.ARRAYS)[fdp.ConsumeIntInRange(0, len(result.ARRAYS) - 1)]
                a = array(fdp, name, fdp.ConsumeIntInRange(0, 5))
                if name in f:
                    del f[name]
                if a is None:
                    continue
                if fdp.ConsumeIntInRange(0, 9) == 0:
                    f.create_group(name)  # a group where a dataset belongs
                else:
                    f.create_dataset(name, data=a)
            elif what == 3:  # the warnings dataset
                if "warnings" in f:
                    del f["warnings"]
                kind = fdp.ConsumeIntInRange(0, 5)
                if kind == 0:
                    continue  # left out (a file written before warnings were saved)
                if kind == 1:
                    f.create_group("warnings")
                elif kind == 2:
                    texts = [fdp.ConsumeUnicodeNoSurrogates(12) for _ in range(fdp.ConsumeIntInRange(0, 3))]
                    f.create_dataset("warnings", data=np.array(texts, dtype=object), dtype=h5py.string_dtype())
                elif kind == 3:  # raw bytes, maybe not UTF-8
                    f.create_dataset("warnings", data=np.array([fdp.ConsumeBytes(8) for _ in range(2)], dtype=object),
                                     dtype=h5py.string_dtype("ascii"))
                else:
                    v = fuzzed_value(fdp)
                    if v is not None:
                        f.create_dataset("warnings", data=v)
            else:  # the stats group
                kind = fdp.ConsumeIntInRange(0, 2)
                if kind < 2:
                    if "stats" in f:
                        del f["stats"]
                    if kind == 1:
                        f.create_dataset("stats", data=np.zeros(2))
                else:
                    v = fuzzed_value(fdp)
                    if v is not None and isinstance(f.get("stats"), h5py.Group):
                        f["stats"].attrs[fdp.ConsumeUnicodeNoSurrogates(8).replace("\0", "") or "k"] = v
    return image.getvalue()


def TestOneInput(data: bytes) -> None:
    fdp = atheris.FuzzedDataProvider(data)
    if fdp.ConsumeIntInRange(0, 3) == 0:
        image = fdp.ConsumeBytes(len(data))
    else:
        try:
            image = structured(fdp)
        except (ValueError, TypeError, KeyError):
            return  # h5py refused to write the fuzzed value (e.g. a NUL in a string)
    with open(PATH, "wb") as f:
        f.write(image)
    try:
        r = result.load(PATH)
    except (ValueError, OSError):
        return
    if not isinstance(r, result.Result):
        raise AssertionError(f"load returned {type(r).__name__}")


TEMPLATE = _template()

if __name__ == "__main__":
    atheris_common.main(TestOneInput)
