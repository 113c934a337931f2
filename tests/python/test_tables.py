# SPDX-License-Identifier: BSD-3-Clause
"""Tabulated truths from Python (touchless.tables, docs/fields.md "Tabulated interactions"):
selection by truth_model = 'tabulated:<model>' from keywords and TOML, the cache (found,
not rebuilt; a corrupt or foreign file rebuilt), the held-out error against the direct truth,
and the errors for bad specs, bad files and positions outside the domain. Small grids of
Table 3's 3-sphere model keep every build well under a second."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import touchless
from touchless import _core, tables
from touchless.result import GeometryWarning

SPEC = "tabulated:table3-3;n_face=8;n_radial=6;r_min_m=13"


@pytest.fixture(autouse=True)
def cache(tmp_path, monkeypatch):
    d = tmp_path / "cache"
    monkeypatch.setenv("TOUCHLESS_CACHE_DIR", str(d))
    return d


def test_spec_selects_a_cached_table_built_once(cache):
    s = touchless.scenario("fig8", truth_model=SPEC, hours=1)
    path = cache / f"{_core.table_key(s, r_min_m=13.0, r_max_m=40.0, n_face=8, n_radial=6)}.tltab"
    assert s.truth_table == str(path)
    assert s.truth_model["name"] == "table3-3"
    mtime = path.stat().st_mtime_ns
    again = touchless.scenario("fig8", truth_model=SPEC, hours=2)
    assert again.truth_table == s.truth_table
    assert path.stat().st_mtime_ns == mtime  # found, not rebuilt
    t = tables.load(path)
    assert (t.r_min_m, t.r_max_m, t.n_face, t.n_radial, t.radial_focus) == (13.0, 40.0, 8, 6, 0.5)
    assert t.servicer_radius_m == 2.0
    assert t.nbytes == t.nodes * 24 * 8
    assert "table3-3" in t.description


def test_recorded_error_is_the_error_against_the_direct_truth():
    s = touchless.scenario("fig8", truth_model=SPEC)
    t = tables.load(s.truth_table)
    acc = t.accuracy
    assert acc["n_points"] == 2000
    # The record is what an independent comparison finds on other points.
    rng = np.random.default_rng(5)
    d = rng.normal(size=(300, 3))
    p = d / np.linalg.norm(d, axis=1)[:, None] * rng.uniform(13, 40, size=(300, 1))
    ref = _core.truth_coefficients(s, p)
    tab = t.coefficients(p)
    phi_S, phi_T = 20e3, -20e3
    w = np.array([phi_S**2, phi_S * phi_T, phi_T**2])
    F_ref = sum(w[k] * ref[:, 3 * k:3 * k + 3] for k in range(3))
    F_tab = sum(w[k] * tab[:, 3 * k:3 * k + 3] for k in range(3))
    err = np.max(np.linalg.norm(F_tab - F_ref, axis=1) / np.linalg.norm(F_ref, axis=1))
    assert 0.2 * acc["F_rel_max"] < err < 5 * acc["F_rel_max"]
    C_err = np.max(np.abs(tab[:, 18:] - ref[:, 18:]).max(axis=1) / np.abs(ref[:, 18:]).max(axis=1))
    assert C_err < 5 * acc["C_rel_max"]
    # The direct truth is the engine's MSM: its decomposition at one point.
    radii, centres = _core.msm_model(3, cm=tuple(touchless.box_and_panel().cm_B_m))
    e = touchless.msm_interaction(radii, centres, p[0], phi_S=1.0, phi_T=0.0)
    assert np.allclose(ref[0, 3:6], e.F_ST, rtol=1e-10, atol=0)


def test_tabulated_run_follows_the_direct_run():
    direct = touchless.run(touchless.scenario("fig8", hours=3), progress=False)
    tab = touchless.run(touchless.scenario("fig8", hours=3, truth_model=SPEC), progress=False)
    assert tab.scenario.truth_table
    # A coarse 8 x 8 x 6 table: |F| within about 1e-3 of the truth, T within 1e-4.
    assert abs(tab.T[-1] - direct.T[-1]) < 1e-4 * direct.T[-1]


def test_toml_selects_the_tabulated_truth(tmp_path):
    path = tmp_path / "tab.toml"
    path.write_text(f'preset = "fig8"\nhours = 1\ntruth_model = "{SPEC}"\n')
    s = touchless.load_scenario(path)
    assert s.truth_table.endswith(".tltab")


def test_corrupt_or_foreign_cache_file_is_rebuilt(cache, capsys):
    s = touchless.scenario("fig8", truth_model=SPEC)
    path = Path(s.truth_table)
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    path.write_bytes(bytes(data))
    with pytest.raises(ValueError, match=r"truth_table = .*: corrupted: the checksum"):
        tables.load(path)
    again = touchless.scenario("fig8", truth_model=SPEC)
    assert "rebuilding" in capsys.readouterr().err
    assert tables.load(again.truth_table).key == tables.load(path).key
    # a file of another table under this key's name: rebuilt too
    other = touchless.scenario("fig8", truth_model="tabulated:table3-2;n_face=8;n_radial=6;r_min_m=13")
    path.write_bytes(Path(other.truth_table).read_bytes())
    touchless.scenario("fig8", truth_model=SPEC)
    assert "expected" in capsys.readouterr().err
    assert tables.load(path).key == _core.table_key(touchless.scenario("fig8", truth_model="table3-3"),
                                                    r_min_m=13.0, r_max_m=40.0, n_face=8, n_radial=6)


def test_a_table_is_refused_for_another_truth():
    s = touchless.scenario("fig8", truth_model=SPEC)
    with pytest.raises(ValueError, match="truth_table = .*built for another truth model"):
        touchless.scenario(s, servicer_radius_m=2.5)
    with pytest.raises(ValueError, match="truth_table = .*built for another truth model"):
        touchless.scenario(s, offset_mass="x-edge")


@pytest.mark.parametrize(
    "spec, match",
    [
        ("tabulated:", "no model"),
        ("tabulated:table3-3;n_face=3", r"table\.n_face = 3"),
        ("tabulated:table3-3;n_radial=2000", r"table\.n_radial = 2000"),
        ("tabulated:table3-3;r_min_m=10", r"table\.r_min_m = 10: inside contact"),
        ("tabulated:table3-3;r_max_m=12", r"table\.r_max_m"),
        ("tabulated:table3-3;colour=red", "option 'colour=red'"),
        ("tabulated:table3-3;n_face=big", "n_face = 'big': not a int"),
        ("tabulated:table3-3;radial_focus=1.5", r"table\.radial_focus = 1\.5: must be in \[0, 0\.99\]"),
        ("tabulated:table3-3;radial_focus=-0.1", r"table\.radial_focus = -0\.1"),
        ("tabulated:no-such-model", "neither a built-in name"),
    ],
)
def test_bad_specs_name_the_field(spec, match):
    with pytest.raises(ValueError, match=match):
        touchless.scenario("fig8", truth_model=spec)


def test_bad_table_files_name_the_file_and_the_fault(tmp_path):
    s = touchless.scenario("fig8", truth_model=SPEC)
    data = Path(s.truth_table).read_bytes()
    cases = {
        "truncated": (data[:-64], "truncated"),
        "version": (data[:8] + bytes([7]) + data[9:], "format version 7; this build reads versions 1 to 3"),
        "text": (b"not a table at all", "not a touchless table file"),
    }
    for name, (content, fault) in cases.items():
        p = tmp_path / f"{name}.tltab"
        p.write_bytes(content)
        with pytest.raises(ValueError, match=f"truth_table = {p}: .*{fault}"):
            tables.load(p)
        with pytest.raises(ValueError, match=f"truth_table = {p}"):
            touchless.scenario("fig8", truth_table=str(p))


def test_runs_outside_the_domain_are_refused_or_fail_naming_the_position():
    # Up front: the fixed offset is outside the 13-40 m shell.
    s = touchless.scenario("fig8", truth_model=SPEC, relative_motion="fixed-inertial", fixed_offset_N_m=(0, 45.0, 0),
                           hours=0.1)
    with pytest.raises(touchless.TableDomainError, match=r"fixed_offset_N_m = .*outside the domain \[13, 40\] m") as e:
        touchless.run(s, progress=False)
    assert isinstance(e.value, ValueError) and e.value.field == "fixed_offset_N_m"
    # A reference orbit must keep 1 % of the radii inside: 13.05 m from a 13 m edge is refused
    # (the controlled motion departs from it), 13.5 m runs.
    s = touchless.scenario("fig8", truth_model=SPEC, orbit="custom", X_r_m=[0, 0, 0, 13.05, 0, 0], hours=0.05)
    with pytest.raises(touchless.TableDomainError, match=r"X_r_m = .*\|r\| = 13\.05\d* m, within 1 % of the edges") as e:
        touchless.run(s, progress=False)
    assert e.value.field == "X_r_m"
    with pytest.warns(GeometryWarning, match="close geometry"):  # 2.3 m of clearance
        r = touchless.run(touchless.scenario(s, X_r_m=[0, 0, 0, 13.5, 0, 0]), progress=False)
    assert r.completed
    # During the run: a transfer from 45 m (the reference orbit is inside) leaves at t = 0.
    s = touchless.scenario("fig8", truth_model=SPEC, r0_H_m=(0.0, 45.0, 0.0), hours=0.1)
    with pytest.raises((ValueError, touchless.SimulationError), match=r"r_ST_B = .*outside the table's domain"):
        touchless.run(s, progress=False)


def test_table_evaluation_is_quadratic_and_symmetric():
    t = tables.load(touchless.scenario("fig8", truth_model=SPEC).truth_table)
    p = np.array([2.0, 18.0, -3.0])
    a = t.evaluate(p, 2e4, -2e4)
    c = t.coefficients(p[None, :])[0]
    L = 4e8 * c[9:12] - 4e8 * c[12:15] + 4e8 * c[15:18]
    assert np.allclose(a["L_T_B"], L, rtol=1e-14, atol=0)
    assert np.allclose(a["F_S_B"], -a["F_T_B"])
    assert a["C_F"][0, 1] == a["C_F"][1, 0]
    assert a["q_S"] == pytest.approx(2e4 * (a["C_F"][0, 0] - a["C_F"][0, 1]))


def test_saved_result_of_a_tabulated_run_loads_without_its_table(tmp_path):
    r = touchless.run(touchless.scenario("fig8", truth_model=SPEC, hours=0.2), progress=False)
    saved = r.save(tmp_path / "tab.h5")
    Path(r.scenario.truth_table).unlink()
    back = touchless.load(saved)
    assert back.scenario.truth_table == r.scenario.truth_table
    assert np.array_equal(back.T, r.T)
    with pytest.raises(ValueError, match="truth_table = .*cannot open the table file"):
        touchless.run(back.scenario, progress=False)  # the run itself needs the table


def test_table_errors_match_an_independent_formula_and_the_recorded_accuracy():
    """_core.table_errors (the engine's held-out measures, which the build records and the
    boundary-element table reports) against the measures written out here in numpy."""
    s = touchless.scenario("fig8", truth_model="table3-3")
    t = _core.build_table(s, r_min_m=13.0, r_max_m=40.0, n_face=8, n_radial=6, threads=1, heldout=300)
    rng = np.random.default_rng(11)
    d = rng.normal(size=(300, 3))
    P = d / np.linalg.norm(d, axis=1)[:, None] * rng.uniform(13.0, 40.0, size=(300, 1))
    ref = _core.truth_coefficients(s, P)
    tab = t.coefficients(P)
    e = _core.table_errors(t, P, ref, 20e3, -20e3)
    F, L, Ln = np.zeros((300, 2)), np.zeros((300, 2)), np.zeros((300, 2))
    for j, phi_S in enumerate((20e3, -20e3)):
        w = np.array([phi_S**2, phi_S * -20e3, 4e8])
        Fr, Ft = (sum(w[k] * c[:, 3 * k:3 * k + 3] for k in range(3)) for c in (ref, tab))
        Lr, Lt = (sum(w[k] * c[:, 9 + 3 * k:12 + 3 * k] for k in range(3)) for c in (ref, tab))
        F[:, j] = np.linalg.norm(Ft - Fr, axis=1) / np.linalg.norm(Fr, axis=1)
        L[:, j], Ln[:, j] = np.linalg.norm(Lt - Lr, axis=1), np.linalg.norm(Lr, axis=1)
    # The median as the engine takes it: the element at n // 2 of the sorted values.
    L /= np.maximum(Ln, 0.01 * np.sort(Ln.ravel())[Ln.size // 2])
    C = np.abs(tab[:, 18:] - ref[:, 18:]).max(axis=1) / np.abs(ref[:, 18:]).max(axis=1)
    LST = np.linalg.norm(tab[:, 12:15] - ref[:, 12:15], axis=1)
    LSTn = np.linalg.norm(ref[:, 12:15], axis=1)
    LST /= np.maximum(LSTn, 0.01 * np.sort(LSTn)[LSTn.size // 2])
    np.testing.assert_allclose(e["F"], F.ravel(), rtol=1e-9)
    np.testing.assert_allclose(e["L"], L.ravel(), rtol=1e-9)
    np.testing.assert_allclose(e["C"], C, rtol=1e-9)
    np.testing.assert_allclose(e["L_ST"], LST, rtol=1e-9)
    a = e["accuracy"]
    assert a["n_points"] == 300 and (a["phi_S_V"], a["phi_T_V"]) == (20e3, -20e3)
    assert a["F_rel_max"] == pytest.approx(F.max(), rel=1e-9) and a["C_rel_max"] == pytest.approx(C.max(), rel=1e-9)
    # The build's own record on its 300 seeded points is of the same size (other points).
    assert 0.2 < t.accuracy["F_rel_max"] / a["F_rel_max"] < 5
    with pytest.raises(ValueError, match="reference.rows"):
        _core.table_errors(t, P, ref[:10], 20e3, -20e3)
