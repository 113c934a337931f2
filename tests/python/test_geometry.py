# SPDX-License-Identifier: BSD-3-Clause
"""Contact geometry checked before a run (src/geometry.cpp): refused with the numbers in a
ValueError when the reference orbit can bring the servicer into contact with the target for
some orientation, a GeometryWarning in the band just above, nothing for the paper's runs."""

from __future__ import annotations

import re
import warnings

import numpy as np
import pytest

import touchless

# The 3-sphere truth model's bounding sphere about the eq (5) CM (docs/model.md §1, Table 3).
_R = np.array([2.039490, 1.323119, 1.120085])
_P = np.array([[0, -0.008373, -0.166258], [0, 1.318888, 4.583897], [0, 1.554560, 8.971854]])
BOUND = float(np.max(np.linalg.norm(_P - touchless.box_and_panel().cm, axis=1) + _R))


def test_bound_matches_table3():
    assert BOUND == pytest.approx(9.2221, abs=1e-4)


@pytest.mark.parametrize("preset", ["fig8", "fig8-lf", "fig6"])
def test_servicer_radius_15_is_refused_before_the_run(preset):
    # Building the scenario validates it.
    with pytest.raises(ValueError) as e:
        touchless.scenario(preset, servicer_radius_m=15, hours=1)
    msg = str(e.value)
    assert msg.startswith("optimizer.r_star_m, servicer_radius_m = 17.5 m, 15 m: ")
    assert "can touch the target" in msg
    assert f"{BOUND:.6f}"[:7] in msg and f"{BOUND + 15:.6f}"[:7] in msg
    with pytest.raises(ValueError, match="can touch the target"):
        touchless.run(preset, progress=False, servicer_radius_m=15, hours=1)


def test_both_sides_of_the_contact_limit_lead_follower():
    r_star = 17.5
    with pytest.raises(ValueError, match=re.escape("optimizer.r_star_m, servicer_radius_m")):
        touchless.scenario("fig8-lf", hours=0.01, output_dt_s=6, servicer_radius_m=(r_star - BOUND) * (1 + 1e-6))
    outside = touchless.scenario("fig8-lf", hours=0.01, output_dt_s=6, servicer_radius_m=(r_star - BOUND) * (1 - 1e-6))
    outside.validate()
    with pytest.warns(touchless.GeometryWarning, match=r"close geometry \(optimizer.r_star_m \(lead-follower X_r\)\)") as rec:
        r = touchless.run(outside, progress=False)
    assert r.completed
    assert len(r.warnings) == 1 and r.warnings[0] == str(rec[0].message)


def test_both_sides_fixed_inertial():
    contact = BOUND + 2
    base = dict(relative_motion="fixed-inertial", hours=0.01, output_dt_s=6)
    with pytest.raises(ValueError, match=r"fixed_offset_N_m, servicer_radius_m"):
        touchless.scenario("fig8", fixed_offset_N_m=[0, contact * (1 - 1e-9), 0], **base)
    far = touchless.scenario("fig8", fixed_offset_N_m=[0, contact * 1.3, 0], **base)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # outside the warning band: no warning at all
        r = touchless.run(far, progress=False)
    assert r.completed and r.warnings == []


def test_custom_orbit_through_the_target_is_refused():
    # An in-plane ellipse with min |r| = A1 = 5 m.
    with pytest.raises(ValueError, match=r"X_r_m, servicer_radius_m = 5 m, 2 m: .*min \|r\| = 5 m"):
        touchless.scenario("fig8", orbit="custom", X_r_m=[5, 0, 0, 0, 0, 0], hours=1)


@pytest.mark.parametrize("preset", touchless.presets())
def test_paper_presets_run_without_warning(preset):
    s = touchless.scenario(preset, hours=0.05)
    with warnings.catch_warnings():
        warnings.simplefilter("error", touchless.GeometryWarning)
        r = touchless.run(s, progress=False)
    assert r.completed and r.warnings == []
