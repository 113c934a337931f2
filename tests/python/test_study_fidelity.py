# SPDX-License-Identifier: BSD-3-Clause
"""The fidelity study end to end on coarse meshes, and the shipped field-fitted models
against an independent BEM evaluation."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest

fields = pytest.importorskip("touchless.fields", reason="the fields extra (bempp-cl) is part of the test install")
import touchless.studies  # noqa: E402
from touchless import models  # noqa: E402

fidelity_module = sys.modules["touchless.studies.fidelity"]
CM = np.array([0.0, 0.238, 0.9775])


@pytest.mark.slow
def test_fidelity_study_quick(tmp_path, monkeypatch) -> None:
    monkeypatch.setenv("TOUCHLESS_CACHE_DIR", str(tmp_path / "tables"))  # the detumble truths' tables
    s = touchless.studies.fidelity(tmp_path, n=4, hours=0.5, quick=True, targets=("box-and-panel",),
                                   r_stars=(12.5, 17.5), log=lambda _: None)
    for name in ("fidelity_errors.csv", "fidelity_detumble.csv", "fidelity_separation.csv", "fidelity_errors.png",
                 "fidelity_summary.json"):
        assert (tmp_path / name).stat().st_size > 0, name
    summary = json.loads((tmp_path / "fidelity_summary.json").read_text())
    bem = summary["bem"]["box-and-panel"]
    # Table 3's models all have 3.36e-10 F; the field gives the box-and-panel 3.30e-10 F.
    assert 3.2e-10 < bem["capacitance_F"] < 3.4e-10
    t3 = summary["errors_15_30m"]["box-and-panel/table3-3"]
    assert 0.005 < t3["capacitance_error"] < 0.03
    assert summary["errors_15_30m"]["box-and-panel/vmsm-3"]["dF_median"] < t3["dF_median"]  # the fit is better
    # A servicer that polarises removes part of the force error of every model.
    for name in ("vmsm-3", "smsm-100"):
        one, many = (summary["errors_15_30m"][f"box-and-panel/{name}{s}"] for s in ("", "/servicer-32"))
        assert many["dF_median"] < one["dF_median"]
    det = {r["control"]: r for r in summary["detumble"] if r["preset"] == "fig8"}
    assert all(r["T_end_over_T0"] < 1.0 for r in det.values())   # every controller drains energy in 0.5 h
    assert all(r["tabulated"] for r in det.values())  # the truth through its cached table
    assert len(list((tmp_path / "tables").glob("*.tltab"))) == 2  # fig8 and fig14: two CMs
    assert sorted((tmp_path / "models").glob("*.toml"))


def test_shipped_fitted_model_beats_table3_against_bem() -> None:
    # An evaluation independent of the fit's own path: the full two-body BEM solve
    # (bempp assembly of both bodies), extrapolated over three levels.
    assert "box-and-panel-vmsm-3" in models.fitted_model_names()
    fitted = models.load_model("box-and-panel-vmsm-3")
    table3 = models.load_model("table3-3")
    p = CM + np.array([14.0, 9.0, -8.0])   # 18.8 m, not a fitting position
    r = fields.interaction(fields.box_and_panel(), fields.sphere(2.0, p), phi_T=-20e3, phi_S=20e3,
                           about_B_m=CM, edge_length_m=0.45, levels=3)
    import touchless

    def msm(m: dict) -> tuple[np.ndarray, np.ndarray]:
        radii = np.asarray(m["radius_m"])
        pos = np.asarray(m["position_O_m"]) - CM
        e = touchless.MsmInteraction(radii, pos, 2.0, 8.99e9).evaluate(p - CM, 20e3, -20e3)
        return np.asarray(e.force_target_B), np.asarray(e.torque_target_B)

    errs = {}
    for name, m in (("fitted", fitted), ("table3", table3)):
        F, L = msm(m)
        errs[name] = (np.linalg.norm(F - r.force_target_B) / np.linalg.norm(r.force_target_B),
                      np.linalg.norm(L - r.torque_target_B) / np.linalg.norm(r.torque_target_B))
    assert errs["fitted"][0] < 0.01 and errs["fitted"][1] < 0.03
    assert errs["fitted"][0] < errs["table3"][0]


def test_a_run_takes_a_tabulated_spec_as_its_truth(tmp_path, monkeypatch) -> None:
    # The boundary-element truth rows pass "tabulated:bem" as the truth; the same path with a
    # cheap tabulated model: the truth is the table, the control the given model.
    monkeypatch.setenv("TOUCHLESS_CACHE_DIR", str(tmp_path))
    t3 = models.load_model("table3-3")
    spec = "tabulated:table3-3;n_face=8;n_radial=6;r_min_m=13"
    tab = fidelity_module._run("fig8", 0.5, spec, t3, tabulated=True)
    direct = fidelity_module._run("fig8", 0.5, t3, t3, tabulated=False)
    assert tab["completed"] and direct["completed"]
    assert len(list(tmp_path.glob("*.tltab"))) == 1
    assert tab["T_end_J"] != direct["T_end_J"]  # another truth (the coarse table), really run
    assert tab["T_end_J"] == pytest.approx(direct["T_end_J"], rel=1e-3)


def test_fitted_models_are_kept_and_keyed_by_their_data(tmp_path) -> None:
    from types import SimpleNamespace

    m = {"vmsm-2": {"name": "x-vmsm-2", "radius_m": np.array([1.0, 2.0]), "position_O_m": np.eye(2, 3),
                    "provenance": "test", "cost": 0.5}}
    p = tmp_path / "fits.json"
    fidelity_module._save_fits(p, m)
    back = fidelity_module._load_fits(p)
    assert back is not None and set(back) == {"vmsm-2"}
    np.testing.assert_array_equal(back["vmsm-2"]["position_O_m"], m["vmsm-2"]["position_O_m"])
    assert back["vmsm-2"]["provenance"] == "test" and back["vmsm-2"]["cost"] == 0.5
    p.write_text("{not json")
    assert fidelity_module._load_fits(p) is None  # unreadable: fitted again
    ds = SimpleNamespace(positions_B_m=np.ones((3, 3)), F=np.ones((3, 3, 3)), L=np.ones((3, 3, 3)), C=np.ones((3, 2, 2)))
    k = fidelity_module._fit_key("box-and-panel", ds, 3.3e-10, (1, 2), (50,), (200,), (15.0, 30.0))
    assert k == fidelity_module._fit_key("box-and-panel", ds, 3.3e-10, (1, 2), (50,), (200,), (15.0, 30.0))
    ds.F = ds.F * 1.0000001
    assert k != fidelity_module._fit_key("box-and-panel", ds, 3.3e-10, (1, 2), (50,), (200,), (15.0, 30.0))
    assert k != fidelity_module._fit_key("box-and-panel", ds, 3.3e-10, (1, 2, 3), (50,), (200,), (15.0, 30.0))
