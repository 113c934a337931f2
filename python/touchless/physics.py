# SPDX-License-Identifier: BSD-3-Clause
"""Python-shaped entry points to the physics: the MSM interaction (docs/model.md §2, eqs 1-4),
the N-body MSM of any number of craft (docs/basilisk.md §1) and the relative-orbit optimizer
(docs/model.md §6, eq 18), with argument checks that name the argument (TypeError for a wrong
kind of value, ValueError for a wrong shape or range).
"""

from __future__ import annotations

import numbers
import re
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from . import _core
from ._core import MsmResult, OrbitOptimum, Scenario, dcm_BN_from_mrp

__all__ = ["angle_deg", "dcm_BN_from_mrp", "msm_interaction", "msm_nbody", "optimize_orbit"]


def angle_deg(a: Any, b: Any) -> np.ndarray:
    """[deg] angle between vectors along the last axis, broadcast (rows against rows, or
    rows against one vector)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    c = np.sum(a * b, axis=-1) / (np.linalg.norm(a, axis=-1) * np.linalg.norm(b, axis=-1))
    return np.asarray(np.degrees(np.arccos(np.clip(c, -1.0, 1.0))))


def _real(name: str, value: Any) -> float:
    """value as a float (TypeError for anything but a real number). Range checks are the
    engine's."""
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name}: expected a real number, got {type(value).__name__} {value!r}")
    return float(value)


def _real_array(name: str, value: Any, shape: tuple[int | None, ...]) -> np.ndarray:
    """value as a float64 array of the given shape (None: any length): type and shape
    conversion only; finiteness and ranges are checked by the engine."""
    if isinstance(value, str | bytes):
        raise TypeError(f"{name}: expected an array of numbers, got {type(value).__name__} {value!r}")
    try:
        a = np.asarray(value)
    except ValueError as e:  # ragged nested sequences
        raise ValueError(f"{name}: not a rectangular array of numbers ({e})") from None
    if a.dtype.kind not in "iuf":
        raise TypeError(f"{name}: expected real numbers, got an array of dtype {a.dtype}")
    want = "(" + ", ".join("n" if s is None else str(s) for s in shape) + ("," if len(shape) == 1 else "") + ")"
    if a.ndim != len(shape) or any(s is not None and s != d for s, d in zip(shape, a.shape, strict=True)):
        raise ValueError(f"{name}: expected shape {want}, got {a.shape}")
    return a.astype(np.float64)


def renamed(e: ValueError, names: dict[str, str]) -> ValueError:
    """The engine's ValueError (attribute ``field``, the C++ name) with the field renamed
    to the caller's argument name: the first key of ``names`` that the C++ field starts
    with is replaced (``target.radius[0]`` -> ``target_radii[0]``). The result keeps
    ``field`` (now the Python name)."""
    field = getattr(e, "field", None)
    msg = str(e)
    if not isinstance(field, str):  # a conversion error of the bindings: "<field> = <value>: ..."
        head = msg.split(" = ", 1)[0].split(": ", 1)[0]
        field = head if " " not in head else None
    if isinstance(field, str):
        for cpp, py in names.items():
            if field == cpp or field.startswith((cpp + "[", cpp + ".")):
                new_field = py + field[len(cpp) :] if not field.startswith(cpp + ".") else py
                new = ValueError(msg.replace(field, new_field, 1) if field in msg else f"{new_field}: {msg}")
                new.field = new_field  # type: ignore[attr-defined]
                return new
    return e


#: C++ field names of MsmInteraction -> msm_interaction's arguments.
_MSM_NAMES = {
    "target.radius": "target_radii",
    "target.positions": "target_positions_B",
    "target.elastance": "target_positions_B",  # coincident or near-coincident target spheres
    "servicer.radius[0]": "servicer_radius",  # the one servicer sphere
    "servicer.radius": "servicer_radius",
    "r_ST_B": "servicer_position_B",
}


#: The keys of one craft of msm_nbody (sigma_BN and dcm_BN: one or neither).
_CRAFT_KEYS = ("radii", "positions_B", "r_BN_N", "sigma_BN", "dcm_BN", "phi_V", "torque_point_B")


def _nbody_renamed(e: ValueError, attitude_key: list[str]) -> ValueError:
    """The engine's ValueError for craft[c] with the C++ member named by msm_nbody's key
    (``craft[1].spheres.radius[0]`` -> ``craft[1].radii[0]``, a flat position index k ->
    ``positions_B[k // 3][k % 3]``, ``dcm_BN`` -> ``sigma_BN`` when the MRP was given)."""
    field = getattr(e, "field", None)
    if not isinstance(field, str):
        return e
    m = re.fullmatch(r"craft\[(\d+)\]\.(.*)", field)
    if not m:
        return e
    c, member = int(m.group(1)), m.group(2)
    if (p := re.fullmatch(r"spheres\.radius\[(\d+)\]", member)) is not None:
        key = f"radii[{p.group(1)}]"
    elif member in ("spheres.size", "spheres.radius.size"):
        key = "radii"
    elif (p := re.fullmatch(r"spheres\.positions\[(\d+)\]", member)) is not None:
        k = int(p.group(1))
        key = f"positions_B[{k // 3}][{k % 3}]"
    elif member.startswith("spheres."):  # rows, coincident or near-coincident centres
        key = "positions_B"
    elif member == "dcm_BN":
        key = attitude_key[c]
    else:
        key = member
    new_field = f"craft[{c}].{key}"
    msg = str(e)
    new = ValueError(msg.replace(field, new_field, 1) if field in msg else f"{new_field}: {msg}")
    new.field = new_field  # type: ignore[attr-defined]
    return new


def msm_nbody(
    craft: Sequence[Mapping[str, Any]],
    k_c: float = _core.k_coulomb,
    rcond_min: float = 1e-12,
) -> _core.MsmNBodyResult:
    """MSM charges, forces and torques of any number of craft (docs/basilisk.md §1), the form
    of Basilisk's msmForceTorque: all spheres form one conductor system, each sphere at its
    craft's potential; each craft feels the Coulomb forces of the other craft's spheres.

    ``craft``: one mapping per craft with ``radii`` [m] (n,), ``positions_B`` [m] (n, 3) from
    its body origin in its body frame B, ``r_BN_N`` [m] (3,) the origin in the inertial frame
    N, its attitude as ``sigma_BN`` (MRP, Basilisk's) or ``dcm_BN`` (3, 3) (neither: B = N),
    ``phi_V`` [V] its potential, and optionally ``torque_point_B`` [m] (3,), the point the
    torque is taken about, from the origin in B (default the origin, as Basilisk). k_c
    [N m^2/C^2]. The result has ``charges`` [C] (a list, per craft), ``force_N`` [N]
    (m, 3) in N and ``torque_B`` [N m] (m, 3), each in its craft's B. ValueError names the
    craft and key (``craft[1].radii[0]``), TypeError a wrong kind of value.
    """
    if isinstance(craft, str | bytes | Mapping) or not isinstance(craft, Sequence):
        raise TypeError(f"craft: expected a sequence of mappings (one per craft), got {type(craft).__name__}")
    radii, positions, r_N, dcms, phis, points, attitude_key = [], [], [], [], [], [], []
    for c, k in enumerate(craft):
        name = f"craft[{c}]"
        if not isinstance(k, Mapping):
            raise TypeError(f"{name}: expected a mapping of {', '.join(_CRAFT_KEYS)}, got {type(k).__name__}")
        unknown = [key for key in k if key not in _CRAFT_KEYS]
        if unknown:
            raise ValueError(f"{name}.{unknown[0]} = {k[unknown[0]]!r}: unknown key; known: {', '.join(_CRAFT_KEYS)}")
        for key in ("radii", "positions_B", "r_BN_N", "phi_V"):
            if key not in k:
                raise ValueError(f"{name}: missing key {key}")
        if "sigma_BN" in k and "dcm_BN" in k:
            raise ValueError(f"{name}: sigma_BN and dcm_BN both given: give one attitude")
        r = _real_array(f"{name}.radii", k["radii"], (None,))
        radii.append(r)
        positions.append(
            _real_array(f"{name}.positions_B", k["positions_B"], (r.size, 3)) if r.size else np.zeros((0, 3))
        )
        r_N.append(_real_array(f"{name}.r_BN_N", k["r_BN_N"], (3,)))
        if "sigma_BN" in k:
            attitude_key.append("sigma_BN")
            sigma = _real_array(f"{name}.sigma_BN", k["sigma_BN"], (3,))
            try:
                dcms.append(_core.dcm_BN_from_mrp(sigma))
            except ValueError as e:
                raise renamed(e, {"sigma_BN": f"{name}.sigma_BN"}) from None
        else:
            attitude_key.append("dcm_BN")
            dcms.append(_real_array(f"{name}.dcm_BN", k.get("dcm_BN", np.eye(3)), (3, 3)))
        phis.append(_real(f"{name}.phi_V", k["phi_V"]))
        points.append(_real_array(f"{name}.torque_point_B", k.get("torque_point_B", (0.0, 0.0, 0.0)), (3,)))
    m = len(radii)
    try:
        return _core.msm_nbody(
            radii, positions, np.reshape(r_N, (m, 3)), dcms, np.asarray(phis, float), np.reshape(points, (m, 3)),
            _real("k_c", k_c), _real("rcond_min", rcond_min),
        )
    except ValueError as e:
        raise _nbody_renamed(e, attitude_key) from None
    except RuntimeError as e:  # NumericalError: the result leaves the double range
        raise ValueError(f"craft: {e}") from None


#: C++ field names of Scenario -> optimize_orbit's arguments.
_OPTIMIZE_NAMES = {
    "omega0_BN_B_rad_s": "omega0_BN_B",
    "mean_motion_rad_s": "mean_motion",
    "optimizer.r_star_m": "r_star",
    "optimizer.upper_bound_m": "upper_bound",
    **{f"optimizer.{k}": k for k in ("samples", "starts", "seed", "xtol_rel", "max_evals")},
}


def msm_interaction(
    target_radii: Any,
    target_positions_B: Any,
    servicer_position_B: Any,
    servicer_radius: float = 2.0,
    phi_S: float = 20e3,
    phi_T: float = -20e3,
    k_c: float = _core.k_coulomb,
) -> MsmResult:
    """MSM charges, forces and torque for one servicer sphere and a target sphere set
    (docs/model.md §2, eqs 1-4).

    target_radii [m] shape (n,); target_positions_B [m] shape (n, 3) and
    servicer_position_B [m] shape (3,), in the target body frame B relative to the target
    CM (e.g. from :func:`touchless.msm_model`); servicer_radius [m]; potentials phi_S,
    phi_T [V]; k_c [N m^2/C^2]. The result has ``charges`` [C] (servicer first),
    ``force_target_B`` [N], ``torque_target_B`` [N m] about the CM (eq 4b),
    ``force_servicer_B`` [N] and the decomposition ``L_SS``, ``L_ST``, ``L_TT``.
    Every range check is the engine's (C++); its errors name these arguments. Overlapping
    spheres raise ValueError.
    """
    radii = _real_array("target_radii", target_radii, (None,))
    if radii.size == 0:  # else the shape check below would blame target_positions_B
        raise ValueError(f"target_radii = {radii.tolist()}: need at least one sphere (an MSM model has one or more)")
    positions = _real_array("target_positions_B", target_positions_B, (radii.size, 3))
    servicer = _real_array("servicer_position_B", servicer_position_B, (3,))
    radius = _real("servicer_radius", servicer_radius)
    phi_s, phi_t = _real("phi_S", phi_S), _real("phi_T", phi_T)
    kc = _real("k_c", k_c)
    try:
        interaction = _core.MsmInteraction(radii, positions, radius, kc)
        return interaction.evaluate(servicer, phi_s, phi_t)
    except ValueError as e:
        raise renamed(e, _MSM_NAMES) from None
    except RuntimeError as e:  # NumericalError: this geometry makes the elastance near-singular
        raise ValueError(f"servicer_position_B = {servicer.tolist()}: {e}") from None


def optimize_orbit(
    omega0_BN_B: Any,
    offset_mass: str = "bus",
    r_star: float = 17.5,
    *,
    quat0_BN: Any = (1.0, 0.0, 0.0, 0.0),
    mean_motion: float = _core.mean_motion_geo,
    upper_bound: float = 100.0,
    samples: int = 50,
    starts: int = 16,
    seed: int = 1,
    xtol_rel: float = 1e-10,
    max_evals: int = 20000,
) -> OrbitOptimum:
    """The optimized reference orbit of docs/model.md §6 (eq 18 as a reward to maximise subject
    to |r_i| >= r*) for a target tumbling at omega0_BN_B [rad/s] (a Scenario is also
    accepted: its rates, attitude, inertia and optimizer settings are used).

    offset_mass 'bus' (inertia eq 5) or 'x-edge' (eq 6) fixes the inertia and so the
    momentum H_N = [NB] I omega0 whose direction the reward uses; r_star [m] is the
    minimum separation. Returns an object with X_r [m] (eq 13), J and min_separation [m].
    """
    if isinstance(omega0_BN_B, Scenario):
        s = omega0_BN_B
        s.validate()
    else:
        omega = _real_array("omega0_BN_B", omega0_BN_B, (3,))
        settings = {
            "r_star_m": _real("r_star", r_star),
            "upper_bound_m": _real("upper_bound", upper_bound),
            "samples": samples,
            "starts": starts,
            "seed": seed,
            "xtol_rel": xtol_rel,
            "max_evals": max_evals,
        }
        try:
            s = Scenario.from_dict(
                {
                    "omega0_BN_B_rad_s": omega.tolist(),
                    "offset_mass": offset_mass,
                    "quat0_BN": _real_array("quat0_BN", quat0_BN, (4,)).tolist(),
                    "mean_motion_rad_s": _real("mean_motion", mean_motion),
                    "optimizer": settings,
                }
            )
        except ValueError as e:
            raise renamed(e, _OPTIMIZE_NAMES) from None
    return _core.optimize_orbit(s.initial_momentum_N(), s.mean_motion_rad_s, s.optimizer)
