# SPDX-License-Identifier: BSD-3-Clause
"""The boundary-element table (touchless.fields.table, docs/fields.md "The boundary-element
table"): the coarse nodes are the extrapolated field of the fidelity study's datasets; the
composed table is the field at the shared nodes and closer to it than its MSM base elsewhere;
a killed build resumes from its kept chunks and gives the same table; selection by
``truth_model = "tabulated:bem"``, its key check and its errors.

Everything but the first test replaces the boundary-element solve by a cheap stand-in field
(another MSM model) through the module's one solve function, so that the machinery runs in
seconds; the first test checks that function itself on coarse meshes."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

import touchless
from touchless import _core, tables

bt = pytest.importorskip("touchless.fields.table", reason="the fields extra (bempp-cl) is part of the test install")

# The fine grid on the correction's radial coordinate (focus bt.CORRECTION_FOCUS, u = r_min / r),
# so that coarse nodes are fine nodes too; the default fine grid's focus is another.
GRID = {"r_min_m": 16.0, "r_max_m": 40.0, "n_face": 8, "n_radial": 6, "radial_focus": 0.0}
COARSE = (4, 3)
CHEAP_LEVELS = (1.6, 1.2, 0.85)  # [m] coarse target meshes (the default is 0.56, 0.4, 0.28)


@pytest.fixture(autouse=True)
def cache(tmp_path, monkeypatch):
    d = tmp_path / "cache"
    monkeypatch.setenv("TOUCHLESS_CACHE_DIR", str(d))
    return d


def stand_in(target, P, cm, radius, k_c, levels, h_s):
    """A cheap 'field': Table 3's 2-sphere model (differs from the gsmsm-400 base by percent)."""
    s = touchless.scenario("fig8", truth_model="table3-2", servicer_radius_m=radius, k_c=k_c)
    vals = _core.truth_coefficients(s, np.asarray(P, float).reshape(-1, 3))
    return vals, np.full((vals.shape[0], 3), 1e-4)


@pytest.fixture
def fake_field(monkeypatch):
    # The pool forks: its workers inherit the patched module.
    monkeypatch.setattr(bt, "bem_coefficients", stand_in)


def test_coarse_nodes_are_the_extrapolated_field_of_the_fidelity_datasets():
    from touchless.fields import fit

    tgt = touchless.fields.box_and_panel()
    cm = np.array([0.0, 0.238, 0.9775])
    p = np.array([[17.0, 3.0, -2.0], [-4.0, 16.0, 6.0]])
    vals, err = bt.bem_coefficients("box-and-panel", p, cm, 2.0, levels_m=CHEAP_LEVELS, servicer_edge_m=0.4)
    ds, est = fit.bem_dataset_extrapolated(tgt, p + cm, cm, edge_lengths_m=CHEAP_LEVELS)
    np.testing.assert_allclose(vals[:, :9], ds.F.reshape(2, 9), rtol=1e-10, atol=0)
    np.testing.assert_allclose(vals[:, 9:18], ds.L.reshape(2, 9), rtol=1e-10, atol=1e-30)
    np.testing.assert_allclose(vals[:, 18], ds.C[:, 0, 0], rtol=1e-12)
    np.testing.assert_allclose(vals[:, 19], 0.5 * (ds.C[:, 0, 1] + ds.C[:, 1, 0]), rtol=1e-12)
    np.testing.assert_allclose(vals[:, 20], ds.C[:, 1, 1], rtol=1e-12)
    np.testing.assert_allclose(err[:, 0], est["F"], rtol=1e-10)
    # Reciprocity of the field solution: C_ST and C_TS agree to the discretisation.
    assert np.all(np.abs(ds.C[:, 0, 1] - ds.C[:, 1, 0]) < 1e-3 * np.abs(ds.C[:, 0, 1]))


def test_composed_table_is_the_field_at_shared_nodes_and_closer_than_its_base(fake_field):
    s = touchless.scenario("fig8")
    rep: dict = {}
    t = bt.build(s, GRID, coarse=COARSE, heldout=60, report=rep, progress=False, parts=None)
    assert t.source.startswith("bem-corrected;target=box-and-panel;")
    assert "coarse=4x3" in t.source and "base=box-and-panel-gsmsm-400+32" in t.source
    assert t.key == _core.source_table_key(s, t.source, **GRID)
    # Coarse nodes inside the faces are nodes of the fine grid too (4 | 8 cells, 3 | 6 in u):
    # there the table holds base value + (field - base) = the field, to rounding: 1e-9 in the
    # stored doubles, then the evaluation's single precision (2^-24 of the value).
    assert bt.CORRECTION_FOCUS == GRID["radial_focus"]
    Pc = _core.table_node_positions(GRID["r_min_m"], GRID["r_max_m"], *COARSE, radial_focus=bt.CORRECTION_FOCUS)
    na, nr = COARSE[0] + 3, COARSE[1] + 1
    idx = np.arange(Pc.shape[0]).reshape(6, na, na, nr)[:, 1:-1, 1:-1, :].ravel()
    field, _ = stand_in(None, Pc[idx], None, 2.0, s.k_c, None, None)
    dev = np.abs(t.coefficients(Pc[idx]) - field) / np.abs(field).max(axis=0)
    assert dev.max() < 2.0**-24 + 1e-9, dev.max(axis=0)
    # Elsewhere: the recorded held-out error is against the field and beats the base table's.
    assert rep["heldout"]["n_points"] == 60 and t.accuracy["n_points"] == 60
    assert t.accuracy["F_rel_max"] == pytest.approx(rep["heldout"]["F_rel_max"])
    assert rep["heldout"]["F_rel_max"] < 0.5 * rep["heldout_base_msm"]["F_rel_max"]
    assert rep["heldout"]["L_rel_max"] < 0.5 * rep["heldout_base_msm"]["L_rel_max"]
    # An independent check on other points agrees with the record.
    rng = np.random.default_rng(3)
    d = rng.normal(size=(100, 3))
    P = d / np.linalg.norm(d, axis=1)[:, None] * rng.uniform(16, 40, size=(100, 1))
    ref, _ = stand_in(None, P, None, 2.0, s.k_c, None, None)
    own = bt.heldout_errors(t, ref, P)
    assert 0.1 * t.accuracy["F_rel_max"] < own["F_rel_max"] < 10 * t.accuracy["F_rel_max"]


_KILLED = textwrap.dedent("""
    import sys, time
    import touchless
    from touchless.fields import table as bt
    sys.path.insert(0, {here!r})
    from test_bem_table import stand_in, GRID, COARSE
    def slow(*a):
        time.sleep(0.5)
        return stand_in(*a)
    bt.bem_coefficients = slow
    bt.build(touchless.scenario("fig8"), GRID, coarse=COARSE, heldout=0, progress=False, parts={parts!r})
    """)


def test_a_killed_build_resumes_from_its_chunks_and_gives_the_same_table(fake_field, tmp_path):
    parts = tmp_path / "parts"
    script = _KILLED.format(here=str(Path(__file__).parent), parts=str(parts))
    proc = subprocess.Popen([sys.executable, "-c", script], start_new_session=True, env=os.environ.copy())
    try:
        deadline = time.monotonic() + 600  # ASan on a loaded 2-core machine took > 120 s
        while not list(parts.glob("nodes-*.npz")) and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.1)
        assert list(parts.glob("nodes-*.npz")), f"the build kept no chunk before it was killed (exit status {proc.poll()})"
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    kept_files = len(list(parts.glob("nodes-*.npz")))
    n = len(_core.table_node_positions(GRID["r_min_m"], GRID["r_max_m"], *COARSE, radial_focus=bt.CORRECTION_FOCUS))
    assert kept_files * bt.CHUNK_NODES < n  # killed part-way
    rep: dict = {}
    s = touchless.scenario("fig8")
    resumed = bt.build(s, GRID, coarse=COARSE, heldout=0, progress=False, parts=parts, report=rep)
    assert rep["coarse_nodes_kept"] >= bt.CHUNK_NODES
    fresh = bt.build(s, GRID, coarse=COARSE, heldout=0, progress=False, parts=tmp_path / "fresh")
    P = _core.table_node_positions(**GRID)
    np.testing.assert_array_equal(resumed.coefficients(P), fresh.coefficients(P))
    # A kept chunk of other positions (another grid) is not used: it is solved again.
    f = sorted(parts.glob("nodes-*.npz"))[0]
    with np.load(f) as z:
        kept = {k: z[k] for k in ("positions", "values", "errors")}
    with f.open("wb") as out:
        np.savez(out, positions=kept["positions"] + 1.0, values=kept["values"], errors=kept["errors"])
    f2 = sorted(parts.glob("nodes-*.npz"))[1]
    f2.write_bytes(f2.read_bytes()[:100])  # and a truncated one
    rep = {}
    again = bt.build(s, GRID, coarse=COARSE, heldout=0, progress=False, parts=parts, report=rep)
    assert rep["coarse_nodes_kept"] == n - 2 * bt.CHUNK_NODES
    np.testing.assert_array_equal(again.coefficients(P), fresh.coefficients(P))


SPEC = "tabulated:bem;r_min_m=16;n_face=8;n_radial=6;coarse=4x3"


def test_selected_by_truth_model_cached_and_checked_against_the_scenario(fake_field, cache):
    s = touchless.scenario("fig8", truth_model=SPEC, hours=0.5)
    path = Path(s.truth_table)
    assert path.parent == cache and path.suffix == ".tltab"
    assert path.with_suffix(".json").exists()  # the build report beside it
    assert not list(cache.glob("*.parts"))  # chunks removed once the table is saved
    t = tables.load(path)
    assert t.source.startswith("bem-corrected;") and "boundary-element" in t.description
    assert s.truth_model is None  # no MSM truth: the table is the truth
    mtime = path.stat().st_mtime_ns
    again = touchless.scenario("fig8", truth_model=SPEC, hours=1)
    assert again.truth_table == s.truth_table and path.stat().st_mtime_ns == mtime  # found, not rebuilt
    res = touchless.run(s)
    assert res.completed
    # The same table under another CM (offset mass) is refused when the run starts.
    other = s.copy()
    other.offset_mass = "x-edge"
    with pytest.raises(ValueError, match="built for another target"):
        _core.check_truth_table(other)


def test_bad_bem_specs_name_the_field(fake_field):
    with pytest.raises(ValueError, match="coarse = '12by6'"):
        touchless.scenario("fig8", truth_model="tabulated:bem;coarse=12by6")
    with pytest.raises(ValueError, match=r"table.r_min_m = 11.0: inside contact"):
        touchless.scenario("fig8", truth_model="tabulated:bem;r_min_m=11")
    with pytest.raises(ValueError, match="coarse = 2x3: the correction's grid needs n_face in 4..256"):
        touchless.scenario("fig8", truth_model="tabulated:bem;coarse=2x3")
    with pytest.raises(ValueError, match="option 'coarse=4x3'"):  # coarse is the BEM table's only
        touchless.scenario("fig8", truth_model="tabulated:table3-3;coarse=4x3")
