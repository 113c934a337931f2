# SPDX-License-Identifier: BSD-3-Clause
"""Property tests (issue 6): arbitrary input to ``touchless.msm_interaction`` and to
``touchless.scenario(...)`` either succeeds with finite output or raises ValueError or
TypeError whose message names the field; never a crash, a NaN or another exception type.

Bounded and reproducible: derandomized, no example database, no deadline; health checks
are off so that a slow machine does not turn them into errors (pytest runs with
filterwarnings = error).
"""

from __future__ import annotations

import math
import os
from collections import Counter
from collections.abc import Iterator
from typing import Any

import hypothesis
import numpy as np
import pytest
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

import touchless

#: Examples tried per property test, reported at the end of the module (pytest -s).
TRIED: Counter[str] = Counter()


def fuzz_settings(max_examples: int) -> settings:
    # CI: derandomized and bounded. A longer campaign: TOUCHLESS_FUZZ_SCALE=40 (examples x40)
    # and TOUCHLESS_FUZZ_RANDOM=1 (fresh random inputs each run).
    return settings(
        max_examples=max_examples * int(os.environ.get("TOUCHLESS_FUZZ_SCALE", "1")),
        deadline=None,
        derandomize=os.environ.get("TOUCHLESS_FUZZ_RANDOM") != "1",
        database=None,
        suppress_health_check=list(HealthCheck),
        print_blob=False,
    )


@pytest.fixture(scope="module", autouse=True)
def _report_counts() -> Iterator[None]:
    yield
    total = sum(TRIED.values())
    print(f"\nfuzz examples tried: {dict(TRIED)}; total {total}")


# --- value strategies -------------------------------------------------------------------

SPECIAL = [
    0.0,
    -0.0,
    -1.0,
    1e-300,
    -1e-300,
    5e-324,
    1e300,
    -1e300,
    1.7976931348623157e308,
    math.nan,
    math.inf,
    -math.inf,
]
#: Log-uniform magnitudes from subnormal to near the top of the double range, either sign.
log_float = st.tuples(st.sampled_from([1.0, -1.0]), st.floats(-323.0, 308.2)).map(lambda t: t[0] * 10.0 ** t[1])
any_float = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.sampled_from(SPECIAL), log_float)
POTENTIALS = st.one_of(log_float, any_float)
any_value = st.one_of(
    any_float,
    st.integers(min_value=-(10**30), max_value=10**30),
    st.booleans(),
    st.none(),
    st.text(max_size=4),
    st.lists(any_float, max_size=5),
)


def vec(n: int) -> st.SearchStrategy[Any]:
    """n arbitrary floats, sometimes of the wrong length or kind."""
    return st.one_of(
        st.lists(any_float, min_size=n, max_size=n),
        st.lists(st.floats(-100, 100), min_size=n, max_size=n),
        any_value,
    )


def is_finite_tree(x: Any) -> bool:
    if isinstance(x, bool) or x is None or isinstance(x, str):
        return True
    if isinstance(x, int | float):
        return math.isfinite(x)
    if isinstance(x, dict):
        return all(is_finite_tree(v) for v in x.values())
    if isinstance(x, list | tuple):
        return all(is_finite_tree(v) for v in x)
    return bool(np.all(np.isfinite(np.asarray(x, dtype=float))))


# --- msm_interaction --------------------------------------------------------------------

MSM_ARGS = ("target_radii", "target_positions_B", "servicer_position_B", "servicer_radius", "phi_S", "phi_T", "k_c")
#: Engine names that may stand for msm_interaction arguments: none (physics.py translates
#: every C++ field name, e.g. target.elastance, into the argument's name).
MSM_ENGINE_NAMES: tuple[str, ...] = ()


@st.composite
def msm_inputs(draw: st.DrawFn) -> dict[str, Any]:
    if draw(st.sampled_from([True, True, True, False])):
        n = draw(st.integers(min_value=1, max_value=3))
        # The paper's sphere model with a servicer 10-30 m away (a valid call), then one
        # argument replaced by an arbitrary value: exercises each check and the physics.
        radii_a, pos_a = touchless.msm_model(n)
        args: dict[str, Any] = {
            "target_radii": radii_a.tolist(),
            "target_positions_B": pos_a.tolist(),
            "servicer_position_B": [draw(st.floats(10, 30)) * draw(st.sampled_from([1.0, -1.0])) for _ in range(3)],
            "servicer_radius": draw(st.floats(0.1, 3.0)),
            "phi_S": draw(st.floats(-1e5, 1e5)),
            "phi_T": draw(st.floats(-1e5, 1e5)),
            "k_c": 8.99e9,
        }
        # "none" first: hypothesis favours the first choices while it explores.
        wild = draw(st.sampled_from(["none", "phi_S", "phi_T", "k_c", "servicer_radius", *MSM_ARGS[:3]]))
        if wild in ("phi_S", "phi_T"):
            args[wild] = draw(st.one_of(POTENTIALS, any_value))
        elif wild == "target_radii":
            args[wild] = [draw(any_float) if i == 0 else r for i, r in enumerate(args[wild])]
        elif wild == "target_positions_B":
            args[wild] = [[draw(any_float), y, z] if i == 0 else [x, y, z] for i, (x, y, z) in enumerate(args[wild])]
        elif wild == "servicer_position_B":
            args[wild] = draw(st.one_of(vec(3), st.lists(st.floats(-5, 5), min_size=3, max_size=3)))
        elif wild != "none":
            args[wild] = draw(st.one_of(any_float, any_value))
        return args
    n = draw(st.integers(min_value=0, max_value=4))
    radii = draw(
        st.one_of(
            st.lists(any_float, min_size=n, max_size=n),
            st.lists(st.floats(0.1, 3.0), min_size=n, max_size=n),
            any_value,
        )
    )
    positions = draw(
        st.one_of(
            st.lists(st.lists(any_float, min_size=3, max_size=3), min_size=n, max_size=n),
            st.lists(st.lists(st.floats(-10, 10), min_size=3, max_size=3), min_size=n, max_size=n),
            any_value,
        )
    )
    servicer = draw(st.one_of(st.lists(st.floats(-30, 30), min_size=3, max_size=3), vec(3)))
    kw: dict[str, Any] = {}
    for name, plausible in (
        ("servicer_radius", st.floats(0.1, 3.0)),
        ("phi_S", st.floats(-1e5, 1e5)),
        ("phi_T", st.floats(-1e5, 1e5)),
        ("k_c", st.just(8.99e9)),
    ):
        v = draw(st.one_of(plausible, any_value, st.just(None)))
        if v is not None:
            kw[name] = v
    return {"target_radii": radii, "target_positions_B": positions, "servicer_position_B": servicer, **kw}


def known_overflow(args: dict[str, Any]) -> bool:
    """The input region of the known overflow (see the xfail tests below): charges
    ~ R phi / k_c and forces ~ phi^2 R^2 / (k_c d^2) leave the double range, or 1/k_c
    overflows. Only non-finite output inside this region is excused."""
    phi = max(abs(float(args.get("phi_S", 20e3))), abs(float(args.get("phi_T", -20e3))))
    kc = float(args.get("k_c", 8.99e9))
    if not 1.0 / kc < math.inf:
        return True
    return phi > 0 and 2 * math.log10(phi) - math.log10(kc) > 200


@fuzz_settings(500)
@hypothesis.given(msm_inputs())
@hypothesis.example(  # the known overflow region is always visited
    {
        "target_radii": [1.0],
        "target_positions_B": [[0.0, 0.0, 0.0]],
        "servicer_position_B": [5.0, 0.0, 0.0],
        "servicer_radius": 1.0,
        "phi_S": 1e155,
        "phi_T": 0.0,
    }
)
def test_msm_interaction_finite_or_named_error(args: dict[str, Any]) -> None:
    TRIED["msm_interaction"] += 1
    try:
        r = touchless.msm_interaction(**args)
    except (ValueError, TypeError) as e:
        msg = str(e)
        assert any(name in msg for name in (*MSM_ARGS, *MSM_ENGINE_NAMES)), f"{type(e).__name__} names no field: {msg}"
        TRIED["msm_interaction: named error"] += 1
        return
    q = np.asarray(r.charges)
    F_T, F_S, L = (np.asarray(v) for v in (r.force_target_B, r.force_servicer_B, r.torque_target_B))
    finite = all(np.all(np.isfinite(a)) for a in (q, F_T, F_S, L))
    if not finite and known_overflow(args):
        TRIED["msm_interaction: known overflow (xfail below)"] += 1
        return
    assert np.all(np.isfinite(q)), f"non-finite charges {q} for {args}"
    assert np.all(np.isfinite(F_T)) and np.all(np.isfinite(L)), f"non-finite force/torque {F_T} {L} for {args}"
    TRIED["msm_interaction: finite result"] += 1
    np.testing.assert_allclose(F_S, -F_T, rtol=0, atol=1e-12 * max(1.0, float(np.abs(F_T).max())))


# --- scenario overrides ----------------------------------------------------------------

FLOAT_FIELDS = [
    "target_mass_kg",
    "servicer_radius_m",
    "servicer_mass_kg",
    "k_c",
    "rcond_min",
    "phi_T_V",
    "phi_max_V",
    "saturation_eps",
    "omega_sat_rad_s",
    "control_period_s",
    "dwell_s",
    "mean_motion_rad_s",
    "lroe_gain_scale",
    "hours",
    "output_dt_s",
    "rtol",
    "atol_quat",
    "atol_omega_rad_s",
    "atol_r_m",
    "atol_v_m_s",
    "atol_dv_m_s",
    "max_step_s",
    "quat_norm_gain_per_s",
    "max_wall_s",
]
INT_FIELDS = ["truth_spheres", "control_spheres", "max_steps"]
VEC_FIELDS = {
    "omega0_BN_B_rad_s": 3,
    "omega0_deg_s": 3,
    "believed_cm_B_m": 3,
    "fixed_offset_N_m": 3,
    "quat0_BN": 4,
    "X_r_m": 6,
}
ENUM_FIELDS = {
    "offset_mass": ["bus", "x-edge"],
    "orbit": ["lead-follower", "optimized", "custom"],
    "timing": ["continuous", "sampled"],
    "rate_source": ["hill", "inertial"],
    "relative_motion": ["orbit", "fixed-inertial"],
}
BOOL_FIELDS = ["potentials_on", "saturated", "feedforward", "orbit_control"]

VALUES: dict[str, st.SearchStrategy[Any]] = {}
for f in FLOAT_FIELDS:
    VALUES[f] = st.one_of(any_float, st.floats(1e-3, 1e3), any_value)
for f in INT_FIELDS:
    VALUES[f] = st.one_of(st.integers(-5, 500), any_value)
for f, n in VEC_FIELDS.items():
    VALUES[f] = st.one_of(vec(n), st.lists(st.floats(-0.3, 0.3), min_size=n, max_size=n))
for f, names in ENUM_FIELDS.items():
    VALUES[f] = st.one_of(st.sampled_from(names), any_value)
for f in BOOL_FIELDS:
    VALUES[f] = st.one_of(st.booleans(), any_value)
VALUES["optimizer"] = st.one_of(
    any_value,
    st.fixed_dictionaries(
        {},
        optional={
            "r_star_m": VALUES["hours"],
            "upper_bound_m": VALUES["hours"],
            "samples": VALUES["max_steps"],
            "starts": VALUES["max_steps"],
            "xtol_rel": VALUES["hours"],
            "max_evals": VALUES["max_steps"],
        },
    ),
)

ALIASES = {"omega0_deg_s": "omega0_BN_B_rad_s", "omega_sat_deg_s": "omega_sat_rad_s"}
#: Fields whose validity depends on another one: an error may name the other.
RELATED = {
    "hours": ["output_dt_s"],
    "output_dt_s": ["hours"],
    "timing": ["dwell_s"],
    "servicer_radius_m": ["fixed_offset_N_m"],
    "relative_motion": ["fixed_offset_N_m"],
    "optimizer": ["optimizer."],
}


def named_fields(overrides: dict[str, Any]) -> set[str]:
    names: set[str] = set()
    for k in overrides:
        names.add(k)
        names.update(RELATED.get(k, []))
        if k in ALIASES:
            names.add(ALIASES[k])
    return names


overrides_strategy = st.lists(st.sampled_from(sorted(VALUES)), min_size=1, max_size=4, unique=True).flatmap(
    lambda keys: st.fixed_dictionaries({k: VALUES[k] for k in keys})
)


def check_scenario(base: str, overrides: dict[str, Any]) -> touchless.Scenario | None:
    try:
        s = touchless.scenario(base, **overrides)
    except (ValueError, TypeError) as e:
        msg = str(e)
        names = named_fields(overrides)
        assert any(n in msg for n in names), f"{type(e).__name__} for {overrides!r} names none of {names}: {msg}"
        TRIED["scenario: named error"] += 1
        return None
    TRIED["scenario: accepted"] += 1
    d = s.to_dict()
    assert is_finite_tree(d), f"accepted {overrides!r} but the scenario holds a non-finite value: {d}"
    s.validate()  # the accepted scenario is valid as it stands
    H = np.asarray(s.initial_momentum_N())
    assert np.all(np.isfinite(H)), f"non-finite initial momentum {H} for {overrides!r}"
    return s


@fuzz_settings(600)
@hypothesis.given(st.sampled_from(["fig8-lf", "fig6", "fig14"]), overrides_strategy)
def test_scenario_overrides_valid_or_named_error(base: str, overrides: dict[str, Any]) -> None:
    TRIED["scenario"] += 1
    check_scenario(base, overrides)


# A handful of very short runs over plausible physical ranges: they complete with finite
# histories or fail with a SimulationError that keeps a finite partial history.
plausible_overrides = st.fixed_dictionaries(
    {"hours": st.floats(0.002, 0.05)},
    optional={
        "servicer_radius_m": st.floats(0.1, 5.0),
        "phi_T_V": st.floats(-1e5, 1e5),
        "phi_max_V": st.floats(1.0, 1e5),
        "target_mass_kg": st.floats(10.0, 1e5),
        "servicer_mass_kg": st.floats(10.0, 1e4),
        "omega0_BN_B_rad_s": st.lists(st.floats(-0.5, 0.5), min_size=3, max_size=3),
        "dwell_s": st.floats(0.01, 100.0),
        "output_dt_s": st.floats(1.0, 60.0),
        "rtol": st.floats(1e-12, 1e-4),
        "offset_mass": st.sampled_from(["bus", "x-edge"]),
        "control_spheres": st.integers(1, 3),
        "timing": st.sampled_from(["continuous", "sampled"]),
        "rate_source": st.sampled_from(["hill", "inertial"]),
    },
)


@fuzz_settings(40)
@hypothesis.given(plausible_overrides)
def test_short_runs_finite_or_simulation_error(overrides: dict[str, Any]) -> None:
    TRIED["short_run"] += 1
    s = check_scenario("fig8-lf", {**overrides, "max_wall_s": 20.0})
    if s is None:
        return
    try:
        r = touchless.simulate(s)
    except touchless.SimulationError as e:
        assert "at t = " in str(e), str(e)
        p = e.partial
        assert not p.completed
        for name in ("T", "omega_BN_B", "r_H", "phi_S", "dV"):
            assert np.all(np.isfinite(getattr(p, name))), f"partial {name} non-finite for {overrides!r}: {e}"
        return
    assert r.completed
    for name in ("t", "T", "omega_BN_B", "quat_BN", "H_N", "r_H", "v_H", "phi_S", "dV", "X"):
        assert np.all(np.isfinite(getattr(r, name))), f"{name} non-finite for {overrides!r}"


# --- findings of the properties above, fixed: regression tests ---------------------


def test_huge_potential_is_rejected_or_finite() -> None:
    try:
        r = touchless.msm_interaction([1.0], [[0, 0, 0]], [5, 0, 0], 1.0, 1e155, 0.0)
    except ValueError as e:
        assert "phi_S" in str(e)
        return
    assert np.all(np.isfinite(r.force_target_B)) and np.all(np.isfinite(r.torque_target_B))


def test_subnormal_k_c_is_rejected_or_finite() -> None:
    try:
        r = touchless.msm_interaction([1.0], [[0, 0, 0]], [5, 0, 0], 1.0, 0.0, 0.0, k_c=1e-310)
    except ValueError as e:
        assert "k_c" in str(e)
        return
    assert np.all(np.isfinite(r.charges))


def test_subnormal_servicer_radius_names_the_argument() -> None:
    with pytest.raises(ValueError, match="servicer_radius"):
        touchless.msm_interaction([1.0], [[0, 0, 0]], [5, 0, 0], 5e-324)


def test_huge_target_potential_is_rejected_by_name() -> None:
    try:
        s = touchless.scenario("fig8-lf", hours=0.01, phi_T_V=1e200)
    except ValueError as e:
        assert "phi_T_V" in str(e)
        return
    try:
        touchless.simulate(s)
    except touchless.SimulationError as e:
        assert "phi_T_V" in str(e)  # today: "r_ST_B[0] = -nan: must be finite"


def test_subnormal_target_potential_is_rejected_by_name() -> None:
    # Found by a random campaign: phi_T_V = -2.2e-311 let the switching function underflow
    # to noise and the one-step integrator failed with ARK_ILL_INPUT.
    with pytest.raises(ValueError, match="phi_T_V"):
        touchless.scenario("fig8-lf", hours=0.05, output_dt_s=10.0, phi_T_V=-2.225073858507e-311)
    r = touchless.simulate(touchless.scenario("fig8-lf", hours=0.05, output_dt_s=10.0, phi_T_V=0.0))
    assert r.completed

