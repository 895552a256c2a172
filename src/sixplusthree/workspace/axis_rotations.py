"""The largest rotations about the base axes at one position (Sec. IX: "rotations of +-90 deg
can be performed around each of the Cartesian axes in a significant portion of the positioning
workspace").

From Q = I at the position p, the platform turns about the base axis x, y or z (Q = R_axis(a))
by steps of ``step_deg`` in both senses, beta held at the parameter set's values; each sense
stops before the first infeasible pose (Section VII-A limits and, unless ignored, collisions:
:class:`~sixplusthree.model.feasibility.FeasibilityChecker`). The reach in each sense is the
last feasible angle (a grid reading: the true limit lies within one step beyond it).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..errors import ParameterError
from ..geometry import REFERENCE_POSITION
from ..model.feasibility import FeasibilityChecker

if TYPE_CHECKING:
    from ..model.loading import Robot

AXES = ("x", "y", "z")
MAX_ANGLE_DEG = 180.0


@dataclass(frozen=True)
class AxisRotationOptions:
    """Position (m), angular step (deg), collision model and whether collisions are ignored."""

    position_m: tuple[float, float, float] = tuple(REFERENCE_POSITION)
    step_deg: float = 1.0
    collision_model: str = "paper"
    ignore_collisions: bool = False

    def validate(self) -> None:
        """Raise :class:`~sixplusthree.errors.ParameterError` when the angle step is outside [0.05, 30] deg."""
        if not (np.isfinite(self.step_deg) and 0.05 <= self.step_deg <= 30.0):
            raise ParameterError(f"step {self.step_deg} deg is out of range [0.05, 30] deg")


def axis_rotation(axis: int, a: np.ndarray) -> np.ndarray:
    """R (..., 3, 3): the right-handed turn by a (rad, any shape) about base axis 0, 1, 2 (x, y, z)."""
    c, s = np.cos(a), np.sin(a)
    Q = np.zeros(a.shape + (3, 3))
    i, j = (axis + 1) % 3, (axis + 2) % 3  # cyclic: R_x, R_y, R_z of the right-hand rule
    Q[..., axis, axis] = 1.0
    Q[..., i, i] = c
    Q[..., j, j] = c
    Q[..., j, i] = s
    Q[..., i, j] = -s
    return Q


def largest_axis_rotations(robot: Robot, options: AxisRotationOptions = AxisRotationOptions(), checker=None) -> dict:
    """{x, y, z: {"min_rad", "max_rad", "stopped_by": [neg, pos]}} plus the options used (SI); the
    reach in each sense about each base axis (see the module doc)."""
    options.validate()
    if checker is None:
        checker = FeasibilityChecker(robot, collision_model=options.collision_model,
                                     ignore_collisions=options.ignore_collisions)
    step = np.radians(options.step_deg)
    n = int(np.floor(MAX_ANGLE_DEG / options.step_deg + 1e-9))
    angles = np.concatenate([-step * np.arange(n, 0, -1), step * np.arange(0, n + 1)])
    p = np.broadcast_to(np.asarray(options.position_m, dtype=float), (angles.size, 3)).copy()
    beta = np.broadcast_to(np.asarray(robot.params.redundancy.beta, dtype=float), (angles.size, 3)).copy()
    out: dict = {}
    for k, name in enumerate(AXES):
        res = checker.check_poses(p, axis_rotation(k, angles), beta)
        ok = np.asarray(res.ok, dtype=bool)
        i0 = n  # the index of angle 0
        if not ok[i0]:
            out[name] = {"min_rad": None, "max_rad": None, "stopped_by": [str(res.failed[i0])] * 2}
            continue
        hi = i0
        while hi + 1 < angles.size and ok[hi + 1]:
            hi += 1
        lo = i0
        while lo - 1 >= 0 and ok[lo - 1]:
            lo -= 1
        stop_lo = str(res.failed[lo - 1]) if lo > 0 else "range"
        stop_hi = str(res.failed[hi + 1]) if hi + 1 < angles.size else "range"
        out[name] = {"min_rad": float(angles[lo]), "max_rad": float(angles[hi]),
                     "stopped_by": [stop_lo, stop_hi]}
    reach = [min(-out[a]["min_rad"], out[a]["max_rad"]) for a in AXES if out[a]["min_rad"] is not None]
    out["smallest_symmetric_reach_rad"] = float(min(reach)) if len(reach) == 3 else None
    out["position_m"] = [float(v) for v in options.position_m]
    out["step_rad"] = float(step)
    out["collision_model"] = options.collision_model
    out["ignore_collisions"] = bool(options.ignore_collisions)
    return out
