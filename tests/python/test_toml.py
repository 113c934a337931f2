# SPDX-License-Identifier: BSD-3-Clause
"""TOML scenario files: the happy path and bad input, every message naming the file, the
key and the value."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

import touchless


def write(tmp_path: Path, text: str, name: str = "case.toml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def test_preset_overrides_and_optimizer_table(tmp_path):
    p = write(
        tmp_path,
        """
preset = "fig8"
hours = 12
orbit = "lead-follower"
control_spheres = 2
omega0_deg_s = [1.0, 2.0, -0.5]
believed_cm_B_m = [0.0, 0.2, 1.0]
potentials_on = true
phi_T_V = -15e3

[optimizer]
starts = 4
r_star_m = 20.0
""",
        name="my-run.toml",
    )
    s = touchless.load_scenario(p)
    assert s.name == "my-run"  # the file's stem unless given
    assert (s.hours, s.orbit, s.control_spheres, s.phi_T_V) == (12.0, "lead-follower", 2, -15e3)
    assert s.omega0_BN_B_rad_s.tolist() == pytest.approx([math.radians(v) for v in (1.0, 2.0, -0.5)], rel=1e-15)
    assert s.believed_cm_B_m.tolist() == [0.0, 0.2, 1.0]
    assert (s.optimizer.starts, s.optimizer.r_star_m, s.optimizer.samples) == (4, 20.0, 50)
    # Everything else is the preset's.
    ref = touchless.scenario(
        "fig8",
        name="my-run",
        hours=12,
        orbit="lead-follower",
        control_spheres=2,
        omega0_deg_s=[1.0, 2.0, -0.5],
        believed_cm_B_m=[0.0, 0.2, 1.0],
        phi_T_V=-15e3,
        optimizer={"starts": 4, "r_star_m": 20.0},
    )
    assert s == ref


def test_no_preset_means_defaults_and_name(tmp_path):
    s = touchless.load_scenario(write(tmp_path, 'name = "mine"\nhours = 1.5\n'))
    assert s.name == "mine"
    expected = touchless.Scenario()
    expected.name, expected.hours = "mine", 1.5
    assert s == expected


def test_round_trip_through_toml(tmp_path):
    s = touchless.scenario("fig14", hours=3.25, timing="sampled", control_period_s=2.5)
    lines = []
    tables = []
    for key, value in s.to_dict().items():
        if value is None:
            continue
        if isinstance(value, dict):
            tables.append(f"[{key}]\n" + "".join(f"{k} = {v!r}\n" for k, v in value.items()))
        elif isinstance(value, bool):
            lines.append(f"{key} = {'true' if value else 'false'}")
        elif isinstance(value, str):
            lines.append(f'{key} = "{value}"')
        else:
            lines.append(f"{key} = {value!r}")
    p = write(tmp_path, "\n".join(lines) + "\n" + "\n".join(tables))
    assert touchless.load_scenario(p) == s


BAD = [
    ("horus = 3", ["horus = 3", "unknown field"]),
    ("hours = -1", ["hours = -1"]),
    ('hours = "ten"', ["hours = 'ten'"]),
    ("hours = true", ["hours = True"]),
    ('orbit = "circular"', ["orbit = 'circular'", "lead-follower"]),
    ("control_spheres = 4", ["control_spheres = 4"]),
    ("control_spheres = 2.5", ["control_spheres = 2.5"]),
    ("truth_spheres = 0", ["truth_spheres = 0"]),
    ('offset_mass = "y-edge"', ["offset_mass = 'y-edge'", "x-edge"]),
    ('timing = "discrete"', ["timing = 'discrete'"]),
    ("rate_source = 3", ["rate_source = 3"]),
    ('relative_motion = "free"', ["relative_motion = 'free'"]),
    ("omega0_deg_s = [1, 2]", ["omega0_deg_s = [1, 2]"]),
    ("omega0_deg_s = [100, 0, 0]", ["omega0_BN_B_rad_s.norm = 1.74"]),
    ("omega0_deg_s = [1, 2, 3]\nomega0_BN_B_rad_s = [0, 0, 0]", ["omega0_deg_s and omega0_BN_B_rad_s"]),
    ('preset = "fig99"', ["preset = fig99", "unknown preset"]),
    ("preset = 8", ["preset = 8"]),
    ("[optimizer]\nstarts = 0", ["optimizer.starts = 0"]),
    ("[optimizer]\nstrats = 3", ["optimizer.strats = 3", "unknown field"]),
    ("[optimizer]\nr_star_m = -1", ["optimizer.r_star_m = -1"]),
    ("optimizer = 3", ["optimizer = 3"]),
    ('potentials_on = "yes"', ["potentials_on = 'yes'"]),
    ("dwell_s = 0", ["dwell_s = 0"]),
    ("phi_max_V = -5", ["phi_max_V = -5"]),
    ("output_dt_s = 0", ["output_dt_s = 0"]),
    ("quat0_BN = [0, 0, 0, 0]", ["quat0_BN.norm = 0"]),
    ("X_r_m = [1, 2, 3]", ["X_r_m = [1, 2, 3]"]),
    ('believed_cm_B_m = "center"', ["believed_cm_B_m = 'center'"]),
    ("k_c = 0", ["k_c = 0"]),
    ("saturation_eps = 2", ["saturation_eps = 2"]),
    ("rtol = 1", ["rtol = 1"]),
    ("name = 5", ["name = 5"]),
    ("max_steps = -3", ["max_steps = -3"]),
    ("hours = 2024-01-01", ["hours = datetime.date(2024, 1, 1)"]),
    ("hours = ", ["not valid TOML"]),
]


@pytest.mark.parametrize(("text", "fragments"), BAD, ids=[b[0] for b in BAD])
def test_bad_input(tmp_path, text, fragments):
    p = write(tmp_path, text + "\n")
    with pytest.raises(ValueError) as info:
        touchless.load_scenario(p)
    message = str(info.value)
    assert message.startswith(f"{p}: ")
    for f in fragments:
        assert f in message, message


def test_enough_bad_cases():
    assert len(BAD) >= 20


def test_missing_file(tmp_path):
    with pytest.raises(ValueError, match="cannot read scenario file"):
        touchless.load_scenario(tmp_path / "nope.toml")


@pytest.mark.parametrize("data", [b"\xff", b'hours = 1\nname = "\xc3"\n', b"\xef\xbb\xbf\x80"])
def test_not_utf8_names_the_file(tmp_path, data):
    # Found by fuzzing (tests/fuzz/fuzz_toml.py): bytes that are not UTF-8 raised a bare
    # UnicodeDecodeError without the file's name.
    p = tmp_path / "binary.toml"
    p.write_bytes(data)
    with pytest.raises(ValueError, match=r"binary\.toml: not valid TOML: not UTF-8") as e:
        touchless.load_scenario(p)
    assert type(e.value) is ValueError
