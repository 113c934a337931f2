# SPDX-License-Identifier: BSD-3-Clause
"""touchless: touchless electrostatic detumble of a box-and-panel GEO target.

The C++ engine (``touchless._core``) with a Python layer: scenarios from presets, keyword
overrides or TOML files; runs with a progress bar; results as numpy arrays, saved to HDF5
or CSV; parameter sweeps; the paper's figures; a command line (``touchless --help``,
package ``touchless.cli``). Equation numbers are the paper's.

    >>> import touchless
    >>> s = touchless.scenario("fig8", orbit="lead-follower", hours=2)
    >>> r = touchless.run(s, progress=False)
    >>> r.T[-1] < r.T[0]
    True
"""

from ._core import (
    MassProperties,
    MsmInteraction,
    MsmResult,
    OrbitOptimizerSettings,
    OrbitOptimum,
    Scenario,
    SimulationError,
    TableDomainError,
    __version__,
    box_and_panel,
    msm_model,
    orbit_reward,
    preset,
    resolve_reference_orbit,
    simulate,
)
from .physics import msm_interaction, msm_nbody, optimize_orbit
from .result import GeometryWarning, Result, ResultFileError, load, run
from .scenarios import load_scenario, optimizer_settings, presets, scenario
from .sweep import sweep
from .validity import check_control_model

#: [N m^2/C^2] the paper's Coulomb constant (docs/model.md §2).
K_COULOMB: float = 8.99e9
#: [rad/s] GEO mean motion (docs/model.md §1).
MEAN_MOTION_GEO: float = 7.2921159e-5

__all__ = [
    "GeometryWarning",
    "K_COULOMB",
    "MEAN_MOTION_GEO",
    "MassProperties",
    "MsmInteraction",
    "MsmResult",
    "OrbitOptimizerSettings",
    "OrbitOptimum",
    "Result",
    "ResultFileError",
    "Scenario",
    "SimulationError",
    "TableDomainError",
    "__version__",
    "box_and_panel",
    "check_control_model",
    "load",
    "load_scenario",
    "msm_interaction",
    "msm_model",
    "msm_nbody",
    "optimize_orbit",
    "optimizer_settings",
    "orbit_reward",
    "preset",
    "presets",
    "resolve_reference_orbit",
    "run",
    "scenario",
    "simulate",
    "sweep",
]
