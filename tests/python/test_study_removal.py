# SPDX-License-Identifier: BSD-3-Clause
"""The removal study (touchless.studies.removal, docs/tractor.md §3.3): the whole removal of
random tumbles on the sweep machinery, resumable, its rows checked against the runs they come
from, and its inputs refused naming the field."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from touchless import tractor
from touchless.studies import removal
from touchless.studies.removal import MISSION
from touchless.studies.tumbles import tumble_samples
from touchless.sweep import draw_samples


@pytest.fixture(scope="module")
def study(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict]:
    out = tmp_path_factory.mktemp("removal")
    return out, removal(out, n=2, seed=3, workers=2, progress=False)


def test_removal_study_rows_are_the_removals_of_the_tumbles_studys_states(study: tuple[Path, dict]) -> None:
    out, summary = study
    import pandas as pd

    df = pd.read_csv(out / "removal_runs.csv")
    assert len(df) == 2 and summary["runs"] == 2
    assert (out / "removal_success.png").exists() and (out / "removal_days.png").exists()
    # The same states as the tumbles study with this seed, and each row is that state's removal.
    states = draw_samples(tumble_samples(2.0), 2, seed=3)
    for i, st in enumerate(states):
        row = df.iloc[i]
        w = [row[f"omega0_BN_B_rad_s_{c}"] for c in "xyz"]
        assert np.allclose(w, st["omega0_BN_B_rad_s"], rtol=0, atol=1e-15)
        assert row["omega0_deg_s"] == pytest.approx(2.0, rel=1e-12)
        # The removal of that state, run directly, gives the row's numbers.
        base = json.loads(row["scenario_json"])
        from touchless import Scenario

        r = tractor.removal(MISSION, Scenario.from_dict(base))
        assert row["mission_status"] == r.status
        assert row["mission_days"] == pytest.approx(r.t_end_s / 86400, rel=1e-12)
        assert row["detumble_days"] == pytest.approx(r.phases[0]["t_end_s"] / 86400, rel=1e-12)
        assert row["dv_S_m_s"] == pytest.approx(r.dv_S_m_s, rel=1e-12)
    k = int(df["success"].sum())
    assert summary["success"]["k"] == k
    lo, hi = summary["success"]["wilson95"]
    assert 0 <= lo <= k / 2 <= hi <= 1
    assert summary["min_separation_m"] > 12.5


def test_removal_study_resumes_without_rerunning(study: tuple[Path, dict]) -> None:
    out, summary = study
    again = removal(out, n=2, seed=3, workers=1, progress=False)
    assert again["success"] == summary["success"]
    import pandas as pd

    assert len(pd.read_parquet(out / "removal.parquet")) == 2


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [({"n": 0}, "n"), ({"configuration": "nope"}, "configuration"), ({"hours": 10.0}, "hours")],
)
def test_removal_study_refuses_bad_input(tmp_path: Path, kwargs: dict, field: str) -> None:
    with pytest.raises(ValueError, match=f"^{field}"):
        removal(tmp_path, **kwargs)


def test_removal_study_refuses_a_mission_without_a_detumble(tmp_path: Path) -> None:
    text = (Path(tractor.__file__).parent / "data" / "missions" / "fig8-removal.toml").read_text()
    head, _, rest = text.partition("[[phase]]")
    f = tmp_path / "no_detumble.toml"
    f.write_text(head + "[[phase]]" + rest.split("[[phase]]", 1)[1])  # drop the detumble phase
    with pytest.raises(ValueError, match="^mission"):
        removal(tmp_path / "out", n=1, mission=f)
