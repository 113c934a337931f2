# SPDX-License-Identifier: BSD-3-Clause
"""Field-solved electrostatics of conductors: a boundary-element truth (docs/fields.md).

Conductors are generated from primitives (``box_and_panel``, ``box``, ``union_of_boxes``,
``sphere``, ``cylinder``) or given as closed meshes (``from_mesh``); ``capacitance``,
``capacitance_matrix`` and ``interaction`` solve the Laplace single-layer equation with
bempp-cl on several refinement levels and extrapolate to zero element size.

    >>> from touchless import fields
    >>> tgt = fields.box_and_panel()                   # body frame B, origin O at the bus centre
    >>> sc = fields.sphere(radius_m=2.0, center_B_m=(17.5, 0.238, 0.9775))
    >>> r = fields.interaction(tgt, sc, phi_T=-20e3, phi_S=20e3, about_B_m=(0, 0.238, 0.9775))
    >>> r.force_target_B, r.torque_target_B, r.error_estimate   # doctest: +SKIP

Needs the optional extra ``fields`` (bempp-cl); the first solve in a process
JIT-compiles bempp's kernels (about 30 s); assembled matrices are cached on disk
(``TOUCHLESS_BEM_CACHE``, default ``~/.cache/touchless/bem``; empty string: off).
"""

from .bem import (
    K_COULOMB,
    Extrapolated,
    FieldSolution,
    Interaction,
    capacitance,
    capacitance_matrix,
    epsilon0,
    interaction,
    richardson,
    solve,
)
from .mesh import Conductor, Mesh, box, box_and_panel, check_closed, cylinder, from_mesh, sphere, union_of_boxes
from .twosphere import two_sphere_capacitance, two_sphere_force

__all__ = [
    "K_COULOMB",
    "Conductor",
    "Extrapolated",
    "FieldSolution",
    "Interaction",
    "Mesh",
    "box",
    "box_and_panel",
    "capacitance",
    "capacitance_matrix",
    "check_closed",
    "cylinder",
    "epsilon0",
    "from_mesh",
    "interaction",
    "richardson",
    "solve",
    "sphere",
    "two_sphere_capacitance",
    "two_sphere_force",
    "union_of_boxes",
]
