"""The actuation map of the closed-loop robot: tree velocities of the opened tree from the
velocities that parametrise the closed loops.

With the closure Jacobian Jc (15 x nv, :func:`.assembly.closure_residual`: the project's own,
exact with mimic joints, unlike Pinocchio 4.1's PointAnchor Jacobian), every tree velocity that
keeps the loops closed is

* q' = G theta' with G = :func:`actuation_map` (nv x 9): G[actuated] = I and
  G[passive] = -Jc[:, passive]^-1 Jc[:, actuated], the nine motor velocities theta' (rad/s, paper
  order) as coordinates of the null space of Jc;
* q' = H t with H = :func:`twist_map` (nv x 6) when beta' = 0 (the redundant angles held, as the
  collaborative controller does): t = [p'; omega] the twist of the ``platform`` frame in base
  axes (m/s, rad/s, the ``t`` of eq. 30), from the square system Jc v = 0, v[beta] = 0,
  J_platform v = t.

Both are exact at an assembled configuration (check ``closure_residual`` first); their cost is
one ``computeJointJacobians`` and one 15 x 15 (or 24 x 24) solve. ``data`` is the caller's
preallocated ``robot.create_data()`` (Pinocchio's model/data split): on return it holds the
joint Jacobians and frame placements of q.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from .assembly import closure_residual

if TYPE_CHECKING:
    from .loading import Robot


def actuation_map(robot: Robot, data: pin.Data, q: np.ndarray) -> np.ndarray:
    """G (nv x 9) with q' = G theta' at the assembled configuration q (see the module doc).

    Example:

    >>> robot = s3.load_robot("prototype")
    >>> s3.actuation_map(robot, robot.create_data(), s3.reference_configuration(robot)).shape
    (24, 9)
    """
    _, Jc = closure_residual(robot, data, q)
    return actuation_map_from_closure(robot, Jc)


def actuation_map_from_closure(robot: Robot, Jc: np.ndarray) -> np.ndarray:
    """G from a closure Jacobian already computed (15 x nv)."""
    act, pas = robot.actuated_v, robot.passive_v
    G = np.zeros((robot.nv, len(act)))
    G[act] = np.eye(len(act))
    G[pas] = -np.linalg.solve(Jc[:, pas], Jc[:, act])
    return G


def platform_jacobian(robot: Robot, data: pin.Data) -> np.ndarray:
    """6 x nv Jacobian of the ``platform`` frame, [linear; angular] in base axes
    (LOCAL_WORLD_ALIGNED), from the joint Jacobians already in ``data``."""
    return pin.getFrameJacobian(robot.model, data, robot.platform_frame, pin.LOCAL_WORLD_ALIGNED)


def twist_map(robot: Robot, data: pin.Data, q: np.ndarray) -> np.ndarray:
    """H (nv x 6) with q' = H t for beta' = 0, t = [p'; omega] of the platform frame in base axes (m/s, rad/s).

    Example:

    >>> robot = s3.load_robot("prototype")
    >>> s3.twist_map(robot, robot.create_data(), s3.reference_configuration(robot)).shape
    (24, 6)
    """
    _, Jc = closure_residual(robot, data, q)
    return twist_map_from_terms(robot, Jc, platform_jacobian(robot, data))


def twist_map_from_terms(robot: Robot, Jc: np.ndarray, Jp: np.ndarray) -> np.ndarray:
    """H (nv x 6) of :func:`twist_map` from the closure Jacobian Jc (15 x nv) and the platform
    Jacobian Jp (6 x nv) already computed: the solution of [Jc; S; Jp] H = [0; 0; I_6], S
    selecting the redundant (beta) velocities."""
    nv = robot.nv
    nb = len(robot.redundant_v)
    S = np.zeros((nb, nv))
    S[np.arange(nb), robot.redundant_v] = 1.0
    A = np.vstack([Jc, S, Jp])
    rhs = np.zeros((A.shape[0], 6))
    rhs[-6:] = np.eye(6)
    return np.linalg.solve(A, rhs)
