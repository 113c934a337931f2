# SPDX-License-Identifier: BSD-3-Clause
"""Control-model validity: does a control MSM model straddle the target's centre of mass?

Paper §3.4-3.5 and conclusions: a reduced Multi-Sphere model used for the control torque
must have "a sphere pair to straddle the mass center for every axis where a mass offset
exists"; with all spheres on one side of the CM on such an axis the model predicts the
wrong torque sign for some attitudes. The paper's models (Table 3, positions from the bus
centre O) give:

- 3-sphere and 2-sphere: centres straddle the nominal CM (0, 0.238, 0.9775) in y and z;
  all centres have x = 0 = CM x, so x has no offset and needs no pair;
- 1-sphere (0, 0.626, 2.914): straddles nothing; the nominal CM is offset in y and z;
- x-edge offset mass, CM (0.5, 0.238, 0.9775): no model straddles it in x (every sphere
  lies in the y-z plane), an axis with a 0.5 m offset.

:func:`check_control_model` reports, per body axis, the span of the sphere centres, whether
it straddles the CM (min < c < max), the CM's offset from the model's charge centre and
from its geometric centre, and warns (:class:`ControlModelWarning`) for every axis with an
offset that the centres do not straddle.

The *charge centre* is the charge-weighted mean of the sphere centres of the isolated
model held at one potential (k_c S q = phi 1, docs/model.md §2: it does not depend on phi or
k_c); the *geometric centre* is the plain mean of the sphere centres. An axis has a CM
offset when the CM differs from either centre by more than ``atol``.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import _core
from .physics import renamed

__all__ = ["AxisCheck", "ControlModelReport", "ControlModelWarning", "check_control_model"]

AXES = ("x", "y", "z")


class ControlModelWarning(UserWarning):
    """A control MSM model does not straddle the CM on an axis with a CM offset."""


@dataclass(frozen=True)
class AxisCheck:
    """One body axis of a control-model check; lengths in m from the bus centre O."""

    axis: str
    min_m: float  #: smallest sphere-centre coordinate
    max_m: float  #: largest sphere-centre coordinate
    cm_m: float  #: the CM coordinate
    straddles: bool  #: min < cm < max
    charge_centre_m: float
    geometric_centre_m: float
    cm_offset_charge_m: float  #: cm - charge centre
    cm_offset_geometric_m: float  #: cm - geometric centre
    has_offset: bool  #: |offset| > atol from either centre
    warning: str  #: "" unless has_offset and not straddles

    @property
    def ok(self) -> bool:
        return not self.warning


@dataclass(frozen=True)
class ControlModelReport:
    """Result of :func:`check_control_model`: one :class:`AxisCheck` per body axis."""

    n_spheres: int
    radii_m: np.ndarray
    positions_O_m: np.ndarray  #: (n, 3) sphere centres from O
    cm_O_m: np.ndarray  #: (3,) the CM checked against, from O
    axes: tuple[AxisCheck, ...]
    warnings: list[str] = field(default_factory=list)

    @property
    def valid(self) -> bool:
        """True when every axis with a CM offset is straddled."""
        return not self.warnings

    def axis(self, name: str) -> AxisCheck:
        return self.axes[AXES.index(name)]

    def straddles(self) -> dict[str, bool]:
        return {a.axis: a.straddles for a in self.axes}

    def to_dict(self) -> dict[str, Any]:
        return {
            "n_spheres": self.n_spheres,
            "radii_m": self.radii_m.tolist(),
            "positions_O_m": self.positions_O_m.tolist(),
            "cm_O_m": self.cm_O_m.tolist(),
            "valid": self.valid,
            "warnings": list(self.warnings),
            "axes": [a.__dict__.copy() for a in self.axes],
        }

    def __str__(self) -> str:
        cm = ", ".join(f"{c:g}" for c in self.cm_O_m)
        lines = [
            f"control MSM model: {self.n_spheres} sphere(s); CM ({cm}) m from the bus centre",
            "axis  centres min..max [m]    CM [m]   straddles  CM - charge ctr  CM - geom ctr  offset",
        ]
        for a in self.axes:
            lines.append(
                f"  {a.axis}   {a.min_m:9.4f} .. {a.max_m:8.4f}  {a.cm_m:8.4f}   {'yes' if a.straddles else 'no':9s}"
                f"  {a.cm_offset_charge_m:+14.4f}  {a.cm_offset_geometric_m:+13.4f}  {'yes' if a.has_offset else 'no'}"
            )
        lines.append("valid: every axis with a CM offset is straddled" if self.valid else "NOT VALID:")
        lines += [f"  {w}" for w in self.warnings]
        return "\n".join(lines)


def _model(model: int | tuple[Any, Any]) -> tuple[np.ndarray, np.ndarray]:
    if isinstance(model, bool):
        raise TypeError(f"model: expected a sphere count or (radii, positions_from_O), got {model!r}")
    if isinstance(model, int | np.integer):
        if int(model) not in (1, 2, 3):
            raise ValueError(f"n_spheres = {model!r}: the paper's control models have 1, 2 or 3 spheres (Table 3)")
        radii, pos = _core.msm_model(int(model), cm=np.zeros(3))  # positions from O
        return np.asarray(radii, dtype=float), np.asarray(pos, dtype=float)
    try:
        radii_in, pos_in = model
    except (TypeError, ValueError):
        raise TypeError(
            f"model: expected a sphere count or (radii, positions_from_O), got {type(model).__name__}"
        ) from None
    radii = np.atleast_1d(np.asarray(radii_in, dtype=float))
    pos = np.atleast_2d(np.asarray(pos_in, dtype=float))
    if radii.ndim != 1 or pos.shape != (radii.size, 3):
        raise ValueError(f"model: radii {radii.shape} and positions {pos.shape}: expected (n,) and (n, 3)")
    return radii, pos  # the values are checked by the engine (charge_centre)


def _cm(cm_B: Any) -> np.ndarray:
    if cm_B is None:
        cm_B = "bus"
    if isinstance(cm_B, str):
        if cm_B not in ("bus", "x-edge"):
            raise ValueError(f"cm_B = {cm_B!r}: expected 'bus', 'x-edge' or a 3-vector from O [m]")
        return np.asarray(_core.box_and_panel(cm_B).cm_B_m, dtype=float)
    c = np.asarray(cm_B, dtype=float)
    if c.shape != (3,) or not np.all(np.isfinite(c)):
        raise ValueError(f"cm_B = {cm_B!r}: expected a finite 3-vector from O [m]")
    return c


#: C++ field names of the sphere set -> the names of the model's arrays here.
_MODEL_NAMES = {
    "target.radius": "model radii",
    "target.positions": "model positions",
    "target.elastance": "model positions",
}


def charge_centre(radii: Sequence[float] | np.ndarray, positions: Sequence[Any] | np.ndarray) -> np.ndarray:
    """Charge-weighted mean of the sphere centres of an isolated MSM model held at one
    potential (elastance S of docs/model.md §2; independent of the potential and of k_c),
    computed by the engine (``_core.charge_centre``), which also checks the spheres."""
    r = np.atleast_1d(np.asarray(radii, dtype=float))
    p = np.asarray(positions, dtype=float).reshape(-1, 3)
    try:
        return np.asarray(_core.charge_centre(r, p))
    except ValueError as e:
        raise renamed(e, _MODEL_NAMES) from None


def check_control_model(
    model: int | tuple[Any, Any],
    cm_B: Any = None,
    *,
    atol: float = 1e-6,
    warn: bool = True,
) -> ControlModelReport:
    """Checks a control MSM model against the CM (paper §3.4-3.5).

    model: 1, 2 or 3 (the paper's Table 3 models) or ``(radii, positions_from_O)`` [m].
    cm_B: the CM [m] from the bus centre O in body axes: a 3-vector, or 'bus' (eq 5, the
    default, (0, 0.238, 0.9775)) or 'x-edge' (eq 6, (0.5, 0.238, 0.9775)).

    Returns a :class:`ControlModelReport`; for every axis with a CM offset (more than atol
    from the model's charge or geometric centre) whose sphere centres do not straddle the
    CM it adds a message to ``report.warnings`` and, with ``warn``, issues it as a
    :class:`ControlModelWarning`.
    """
    radii, pos = _model(model)
    cm = _cm(cm_B)
    qc = charge_centre(radii, pos)
    gc = pos.mean(axis=0)
    label = f"{radii.size}-sphere" if isinstance(model, int | np.integer) else f"{radii.size}-sphere (custom)"
    axes: list[AxisCheck] = []
    messages: list[str] = []
    for k, name in enumerate(AXES):
        lo, hi, c = float(pos[:, k].min()), float(pos[:, k].max()), float(cm[k])
        straddles = lo < c < hi
        off_q, off_g = c - float(qc[k]), c - float(gc[k])
        has_offset = max(abs(off_q), abs(off_g)) > atol
        msg = ""
        if has_offset and not straddles:
            side = "below" if c <= lo else "above"
            msg = (
                f"{label} control model does not straddle the CM on the body {name} axis: sphere centres span "
                f"[{lo:.4g}, {hi:.4g}] m, the CM is at {c:.4g} m ({side} them), {off_q:+.4g} m from the model's "
                f"charge centre; the predicted torque sign can be wrong (paper §3.4: a sphere pair must straddle "
                f"the CM on every axis with a mass offset)"
            )
            messages.append(msg)
        axes.append(
            AxisCheck(
                axis=name,
                min_m=lo,
                max_m=hi,
                cm_m=c,
                straddles=straddles,
                charge_centre_m=float(qc[k]),
                geometric_centre_m=float(gc[k]),
                cm_offset_charge_m=off_q,
                cm_offset_geometric_m=off_g,
                has_offset=has_offset,
                warning=msg,
            )
        )
    if warn:
        for msg in messages:
            warnings.warn(msg, ControlModelWarning, stacklevel=2)
    return ControlModelReport(
        n_spheres=int(radii.size), radii_m=radii, positions_O_m=pos, cm_O_m=cm, axes=tuple(axes), warnings=messages
    )
