# SPDX-License-Identifier: BSD-3-Clause
"""Results: the numpy arrays of a run, HDF5 save/load (bit-exact), CSV."""

from __future__ import annotations

import csv

import h5py
import numpy as np
import pytest

import touchless
from touchless.result import ARRAYS

SHAPES = {
    "t": (1,),
    "omega_BN_B": (3,),
    "quat_BN": (4,),
    "H_N": (3,),
    "T": (1,),
    "r_H": (3,),
    "v_H": (3,),
    "phi_S": (1,),
    "phi_S_achieved": (1,),
    "phi_T_achieved": (1,),
    "phi_S_read": (1,),
    "phi_T_read": (1,),
    "dV": (1,),
    "X": (6,),
}
STATS = {
    "steps",
    "rhs_evals",
    "jac_evals",
    "lin_setups",
    "nonlin_iters",
    "err_test_fails",
    "nonlin_conv_fails",
    "root_evals",
    "restarts",
    "cvode_reinits",
    "erk_steps",
    "handovers",
    "switches",
    "dwell_holds",
    "wall_s",
    "restart_wall_s",
    "integrator",
}


def test_result_arrays(short_result):
    r = short_result
    n = len(r)
    assert n == 121  # 2 h on the 60 s grid, both ends included
    for name, shape in SHAPES.items():
        a = getattr(r, name)
        assert a.dtype == np.float64, name
        assert a.shape == ((n,) if shape == (1,) else (n, *shape)), name
    assert r.X_r.tolist() == [0.0, 0.0, 0.0, 17.5, 0.0, 0.0]
    assert r.completed and r.error == ""
    assert set(r.stats) >= STATS
    assert r.t[-1] == 7200.0
    np.testing.assert_allclose(np.linalg.norm(r.quat_BN, axis=1), 1.0, atol=1e-9)
    assert r.scenario == touchless.scenario("fig8-lf", hours=2.0)
    assert r.T[-1] < r.T[0]  # it detumbles
    assert "completed" in repr(r)


def test_hdf5_round_trip_bit_exact(short_result, tmp_path):
    path = short_result.save(tmp_path / "r.h5")
    back = touchless.load(path)
    for name in ARRAYS:
        a, b = getattr(short_result, name), getattr(back, name)
        assert np.array_equal(a, b), name
        assert a.dtype == b.dtype and a.shape == b.shape, name
    assert back.scenario == short_result.scenario
    assert back.stats == short_result.stats
    assert type(back.stats["steps"]) is int and type(back.stats["integrator"]) is str
    assert (back.completed, back.error) == (short_result.completed, short_result.error)


def test_hdf5_layout(short_result, tmp_path):
    path = short_result.save(tmp_path / "r.h5")
    with h5py.File(path) as f:
        assert f.attrs["format"] == "touchless.Result"
        for name, (units, _) in ARRAYS.items():
            assert f[name].attrs["units"] == units
        assert f["omega_BN_B"].attrs["units"] == "rad/s"
        assert f["scenario"].attrs["orbit"] == "lead-follower"
        assert f["scenario"].attrs["optimizer.r_star_m"] == 17.5
        assert f["stats"].attrs["integrator"] == short_result.stats["integrator"]
        assert bool(f.attrs["completed"])


def test_partial_result_round_trip(tmp_path):
    def stop_after_first(t, tf):
        return False

    r = touchless.run("fig8-lf", hours=3, progress=stop_after_first)
    assert not r.completed and r.error.startswith("cancelled")
    back = touchless.load(r.save(tmp_path / "p.h5"))
    assert not back.completed and back.error == r.error
    assert np.array_equal(back.T, r.T)


def test_load_rejects_other_files(tmp_path):
    p = tmp_path / "other.h5"
    with h5py.File(p, "w") as f:
        f["x"] = [1, 2]
    with pytest.raises(ValueError, match="not a touchless result"):
        touchless.load(p)


@pytest.fixture()
def saved(short_result, tmp_path):
    return short_result.save(tmp_path / "good.h5")


def _load_error(path) -> str:
    with pytest.raises(ValueError) as e:
        touchless.load(path)
    assert isinstance(e.value, touchless.ResultFileError)
    msg = str(e.value)
    assert str(path) in msg  # every message names the file
    return msg


def test_every_written_file_has_a_format_version(saved):
    with h5py.File(saved, "r") as f:
        assert f.attrs["format"] == "touchless.Result"
        assert int(f.attrs["format_version"]) == 1
        assert f.attrs["touchless_version"] == touchless.__version__


def test_load_names_the_file_of_a_non_hdf5_file(tmp_path):
    p = tmp_path / "notes.h5"
    p.write_text("these are not the results you are looking for\n")
    assert "not an HDF5 file" in _load_error(p)
    empty = tmp_path / "empty.h5"
    empty.write_bytes(b"")
    assert "empty" in _load_error(empty)


@pytest.mark.parametrize("fraction", [0.05, 0.5, 0.95])
def test_load_names_the_file_of_a_truncated_result(saved, tmp_path, fraction):
    data = saved.read_bytes()
    p = tmp_path / "cut.h5"
    p.write_bytes(data[: int(len(data) * fraction)])
    msg = _load_error(p)
    assert "truncated or damaged" in msg


def test_load_names_the_file_of_an_hdf5_file_that_is_not_a_result(tmp_path):
    p = tmp_path / "other.h5"
    with h5py.File(p, "w") as f:
        f["x"] = [1, 2]
    msg = _load_error(p)
    assert "an HDF5 file but not a touchless result" in msg and "no 'format' attribute" in msg
    with h5py.File(p, "a") as f:
        f.attrs["format"] = "somebody.Else"
    assert "format = 'somebody.Else'" in _load_error(p)


def test_load_names_the_file_and_version_of_a_newer_format(saved):
    with h5py.File(saved, "a") as f:
        f.attrs["format_version"] = 7
        f.attrs["touchless_version"] = "9.0.0"
    msg = _load_error(saved)
    assert "newer touchless" in msg and "format version 7" in msg and "9.0.0" in msg and "up to 1" in msg


def test_load_names_what_is_missing_from_a_damaged_result(saved):
    with h5py.File(saved, "a") as f:
        del f["T"]
        del f.attrs["scenario_json"]
    msg = _load_error(saved)
    assert "missing T, scenario_json" in msg


def test_load_of_a_missing_file_names_it(tmp_path):
    with pytest.raises(FileNotFoundError, match=r"nothing-here\.h5"):
        touchless.load(tmp_path / "nothing-here.h5")
    assert "is a directory" in _load_error(tmp_path)


def test_plot_command_reports_a_bad_file(tmp_path):
    from touchless.cli import main

    p = tmp_path / "bad.h5"
    p.write_text("x")
    assert main(["plot", str(p)]) == 2


def test_csv(short_result, tmp_path):
    path = short_result.to_csv(tmp_path / "r.csv")
    with path.open() as f:
        rows = list(csv.reader(f))
    header = rows[0]
    assert header[0] == "t [s]"
    assert "omega_BN_B_x [rad/s]" in header and "X_y_off [m]" in header and "quat_BN_0" in header
    # ... phi reads, hold_N, dV, X, target_delta_a, target_dr_N, target_dv_N
    assert len(header) == 1 + 3 + 4 + 3 + 1 + 3 + 3 + 1 + 2 + 2 + 3 + 1 + 6 + 1 + 3 + 3
    assert "target_delta_a [m]" in header and "target_dr_N_x [m]" in header
    assert "phi_S_achieved [V]" in header and "phi_T_achieved [V]" in header
    assert len(rows) == len(short_result) + 1
    data = np.array(rows[1:], dtype=float)
    assert np.array_equal(data[:, 0], short_result.t)
    assert np.array_equal(data[:, header.index("T [J]")], short_result.T)


def _damage(path, how):
    with h5py.File(path, "r+") as f:
        how(f)


def _replace_dataset(name, data):
    def how(f):
        del f[name]
        f[name] = data

    return how


def _replace_attr(name, value):
    def how(f):
        del f.attrs[name]
        if value is not None:
            f.attrs[name] = value

    return how


def _group_for(name):
    def how(f):
        del f[name]
        f.create_group(name)

    return how


DAMAGED = [
    # Found by fuzzing (tests/fuzz/fuzz_result.py): each raised KeyError, TypeError,
    # AttributeError or json's error without the file, instead of a ValueError naming it.
    ("no scenario_json", _replace_attr("scenario_json", None), "missing scenario_json"),
    ("scenario_json not JSON", _replace_attr("scenario_json", '{"hours": '), "bad scenario_json"),
    ("scenario_json a list", _replace_attr("scenario_json", "[1, 2]"), "expected a JSON object, not list"),
    ("scenario_json a number", _replace_attr("scenario_json", 3.5), "expected a JSON string"),
    ("scenario_json bad field", _replace_attr("scenario_json", '{"hours": "x"}'), "scenario_json: hours"),
    ("no completed", _replace_attr("completed", None), "missing completed"),
    ("error not a string", _replace_attr("error", 7), "error = 7: expected a string"),
    ("format_version true", _replace_attr("format_version", True), "format_version = True"),
    ("array missing", lambda f: f.__delitem__("T"), "missing T"),
    ("array a group", _group_for("r_H"), "no dataset 'r_H'"),
    ("array of strings", _replace_dataset("dV", np.array([b"x"] * 4)), "dataset 'dV' has dtype"),
    ("array wrong shape", _replace_dataset("quat_BN", np.zeros((3, 2))), "dataset 'quat_BN' has shape"),
    ("scalar t", _replace_dataset("t", 1.0), "has shape"),
    ("no stats", lambda f: f.__delitem__("stats"), "missing stats"),
    ("stats a dataset", _replace_dataset("stats", np.zeros(2)), "no group 'stats'"),
]


@pytest.mark.parametrize(("case", "how", "fragment"), DAMAGED, ids=[d[0] for d in DAMAGED])
def test_load_damaged_file_is_a_value_error_naming_it(short_result, tmp_path, case, how, fragment):
    p = short_result.save(tmp_path / "damaged.h5")
    _damage(p, how)
    with pytest.raises(ValueError) as e:
        touchless.load(p)
    assert isinstance(e.value, touchless.ResultFileError), case  # a ValueError
    assert str(e.value).startswith(str(p)), str(e.value)
    assert fragment in str(e.value), str(e.value)


def test_load_hdf5_signature_then_noise_is_a_damaged_file(tmp_path):
    # Found by fuzzing: h5py's bare OSError; now the file and the fault are named.
    p = tmp_path / "noise.h5"
    p.write_bytes(b"\x89HDF\r\n\x1a\n" + bytes(range(256)))
    with pytest.raises(touchless.ResultFileError, match=r"noise\.h5: truncated or damaged HDF5 file"):
        touchless.load(p)


def test_warnings_round_trip(tmp_path):
    # A close geometry (inside the 1.25x warning band of the contact distance) warns; the
    # warning is saved with the result and read back, text for text. Contact distance
    # 9.22 m (target bound) + 7.5 m against r* = 17.5 m: 1.05x.
    with pytest.warns(touchless.GeometryWarning):
        r = touchless.run("fig8-lf", hours=0.01, output_dt_s=6, servicer_radius_m=7.5, progress=False)
    assert len(r.warnings) == 1 and "close geometry" in r.warnings[0]
    back = touchless.load(r.save(tmp_path / "w.h5"))
    assert back.warnings == r.warnings
    with h5py.File(tmp_path / "w.h5") as f:
        assert f["warnings"].asstr()[()].tolist() == r.warnings
    # Several warnings, non-ASCII text, and none at all.
    r.warnings = ["first", "zweite Warnung \u00b1 5 %", ""]
    assert touchless.load(r.save(tmp_path / "w3.h5")).warnings == r.warnings
    r.warnings = []
    assert touchless.load(r.save(tmp_path / "w0.h5")).warnings == []


def test_achieved_potentials_without_charging_are_the_commanded_ones(short_result):
    r = short_result
    assert np.array_equal(r.phi_S_achieved, r.phi_S)
    assert np.array_equal(r.phi_T_achieved, np.full(len(r), r.scenario.phi_T_V))
    assert r.charging_transition.shape == (0,)


def test_charging_arrays_round_trip(tmp_path):
    # Charging in the loop, sunlit with the 1 mA beam: the achieved potentials differ from
    # the commanded ones during transitions; one settling time per propagation.
    r = touchless.run(
        "fig8-lf", hours=0.2, progress=False, charging=True, charging_sunlit_area_T_m2=24.0,
        charging_sunlit_area_S_m2=12.566370614359172,
    )
    assert r.charging_transition.shape == (r.stats["switches"] + 1,)
    assert r.phi_T_achieved[0] == 0.0 and r.phi_S_achieved[0] == 0.0  # uncharged at t = 0
    assert np.all(np.abs(r.phi_T_achieved[1:] - r.scenario.phi_T_V) < 0.02 * r.scenario.phi_max_V)
    assert r.phi_S_achieved_V is r.phi_S_achieved  # the C++ name
    back = touchless.load(r.save(tmp_path / "c.h5"))
    for name in ("phi_S_achieved", "phi_T_achieved", "charging_transition"):
        assert np.array_equal(getattr(back, name), getattr(r, name)), name
    assert back.warnings == r.warnings


def test_a_file_without_achieved_potentials_loads_the_commanded_ones(tmp_path):
    # Files written before the achieved potentials were saved (same format version).
    r = touchless.run("fig8-lf", hours=0.2, progress=False, charging=True)
    path = r.save(tmp_path / "old.h5")
    _damage(path, lambda f: [f.__delitem__(n) for n in ("phi_S_achieved", "phi_T_achieved", "charging_transition")])
    back = touchless.load(path)
    assert np.array_equal(back.phi_S_achieved, r.phi_S)
    assert np.array_equal(back.phi_T_achieved, np.full(len(r), r.scenario.phi_T_V))
    assert back.charging_transition.shape == (0,)
    assert any("achieved potentials were saved" in w and str(path) in w for w in back.warnings)


def test_a_file_without_warnings_loads_with_none(saved):
    # Results saved before warnings were stored (same format version) have no dataset.
    _damage(saved, lambda f: f.__delitem__("warnings"))
    assert touchless.load(saved).warnings == []


@pytest.mark.parametrize(
    ("how", "fragment"),
    [
        (_replace_dataset("warnings", np.zeros(2)), "dataset 'warnings' has dtype float64, expected strings"),
        (_group_for("warnings"), "no dataset 'warnings'"),
        (_replace_dataset("warnings", np.array([[b"a", b"b"]])), "dataset 'warnings' has shape (1, 2)"),
        (_replace_dataset("warnings", np.array([b"\xff\xfe"])), "dataset 'warnings' is not UTF-8 text"),
    ],
)
def test_load_damaged_warnings_names_the_file_and_member(saved, how, fragment):
    _damage(saved, how)
    msg = _load_error(saved)
    assert fragment in msg, msg


def test_readings_round_trip_and_older_files_read_the_achieved_potentials(tmp_path):
    # Sensing with a 5 % bias alone: the controller reads both potentials 5 % high.
    r = touchless.run("fig8-lf", hours=0.2, progress=False, sensing_bias=0.05)
    np.testing.assert_allclose(r.phi_S_read, 1.05 * r.phi_S_achieved, rtol=1e-12)
    np.testing.assert_allclose(r.phi_T_read, 1.05 * r.phi_T_achieved, rtol=1e-12)
    assert r.phi_T_read_V is r.phi_T_read  # the C++ name
    path = r.save(tmp_path / "s.h5")
    back = touchless.load(path)
    assert np.array_equal(back.phi_S_read, r.phi_S_read) and np.array_equal(back.phi_T_read, r.phi_T_read)
    assert "phi_T_read [V]" in r.to_csv(tmp_path / "s.csv").read_text().splitlines()[0]
    # A file from before the readings were saved: they load as the achieved potentials, with a warning.
    _damage(path, lambda f: [f.__delitem__(n) for n in ("phi_S_read", "phi_T_read")])
    old = touchless.load(path)
    assert np.array_equal(old.phi_S_read, r.phi_S_achieved) and np.array_equal(old.phi_T_read, r.phi_T_achieved)
    assert np.array_equal(old.phi_S_achieved, r.phi_S_achieved)  # the achieved ones are kept
    assert any("readings were saved" in w for w in old.warnings)
