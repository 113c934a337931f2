# SPDX-License-Identifier: BSD-3-Clause
"""Studies beyond the paper, each a :func:`touchless.sweep` with its table and figures
(``touchless study NAME --out DIR``):

- :func:`cone` - the momentum-cone trade: detumble over a Fibonacci grid of initial tumble
  directions in body axes at |omega0| = 2 deg/s, lead-follower vs optimized orbit, against
  the angle between the initial inertial momentum H and the orbit normal (and the
  along-track line of sight of the lead-follower). Paper conclusions: lead-follower below a
  cone angle of about 30-40 deg, optimized above.
- :func:`cm_error` - Monte Carlo of centre-of-mass knowledge error: the controller's
  believed CM uniform in a 0.5 m ball around the true CM, 3- and 2-sphere control (paper
  §3.1: knowing the CM offset is critical to the torque model).
- :func:`levels` - servicer potential phi_max 10-30 kV against separation r* 12-30 m
  (optimizer.r_star_m: the optimizer's minimum separation and the lead-follower y_off).
- :func:`scaling` - sweep throughput (runs per minute) with 1, 2, ... workers on one batch.
- :func:`charging` - fig8 with charging dynamics: quiet vs disturbed plasma, sunlit vs eclipse,
  beam current limits; achieved potentials, transition times, gun power, and the detumble
  with the achieved potentials against the ideal run (docs/charging.md §5).
- :func:`tumbles` - the tumble Monte Carlo: N seeded random tumbles (rate direction and
  attitude uniform) with each guidance (the paper's, with hysteresis, the V_p law, the
  re-planned orbit), success fractions with Wilson intervals (docs/model.md §10).
- :func:`removal` - the whole removal (detumble, walk, 300 km tug) of N seeded random tumbles
  by a mission file, success with Wilson intervals, days and Delta-V per phase (docs/tractor.md §3.3).
- :func:`tractor` - 300 km reorbits by the electrostatic tractor over tug distance, potentials
  and target mass, and at the reference point with every perturbation (docs/tractor.md §5).
- :func:`fidelity` - MSM models against a boundary-element field truth, fitted models, and the
  detumble with a field-fitted truth (needs the ``fields`` extra; docs/fields.md).

One module per study, on the shared :class:`RunSettings` and :func:`finish`.

Every study writes DIR/<study>.parquet (resumable: rerunning skips finished runs),
DIR/<study>_*.png and DIR/<study>_summary.json with the key numbers, and returns the
summary dict. The defaults (48 h runs, small grids) take minutes on a laptop; the full
sizes are in each function's doc and ``touchless study --help``.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..sweep.table import read_table
from ._common import RunSettings, fibonacci_sphere, finish, quat_BN_aligning
from .charging import charging
from .cm_error import cm_error
from .cone import cone
from .fidelity import fidelity
from .levels import levels
from .removal import removal
from .scaling import scaling
from .tractor import tractor
from .tumbles import tumbles

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "STUDIES",
    "RunSettings",
    "charging",
    "cm_error",
    "cone",
    "fibonacci_sphere",
    "fidelity",
    "finish",
    "levels",
    "quat_BN_aligning",
    "removal",
    "scaling",
    "table",
    "tractor",
    "tumbles",
]

STUDIES: dict[str, Callable[..., dict[str, Any]]] = {
    "cone": cone,
    "cm-error": cm_error,
    "levels": levels,
    "scaling": scaling,
    "fidelity": fidelity,
    "charging": charging,
    "tumbles": tumbles,
    "tractor": tractor,
    "removal": removal,
}


def table(out_dir: str | os.PathLike[str], name: str) -> pd.DataFrame:
    """The table of a finished study."""
    return read_table(Path(out_dir) / f"{name.replace('-', '_')}.parquet")
