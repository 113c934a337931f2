# SPDX-License-Identifier: BSD-3-Clause
"""atheris target: the TOML scenario parser, touchless.scenarios.load_scenario.

Any bytes as a scenario file. load_scenario documents ValueError (naming the file, the key
and the value) for anything it cannot accept; any other exception is a defect. A returned
Scenario must pass the engine's validation (the parser accepts nothing the engine refuses).

Run: .venv/bin/python tests/fuzz/fuzz_toml.py CORPUS_DIR [libFuzzer flags], or through
tests/fuzz/campaign.sh.
"""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import atheris_common  # noqa: E402

import touchless  # noqa: E402

scenarios = atheris_common.instrumented("touchless.scenarios", also=("tomllib",))
PATH = atheris_common.scratch_path("scenario.toml")


def TestOneInput(data: bytes) -> None:
    with open(PATH, "wb") as f:
        f.write(data)
    try:
        s = scenarios.load_scenario(PATH)
    except ValueError as e:
        if PATH not in str(e):
            raise AssertionError(f"the error does not name the file: {e}") from None
        return
    if not isinstance(s, touchless.Scenario):
        raise AssertionError(f"load_scenario returned {type(s).__name__}")
    s.validate()  # must not raise: everything loaded is a valid scenario


if __name__ == "__main__":
    atheris_common.main(TestOneInput)
