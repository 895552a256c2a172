"""Tree configurations q of the opened-tree URDF model, built from kinematic solutions.

This is the one place where the numpy kinematics (:mod:`sixplusthree.kinematics`, geometry
only) meets the Pinocchio model: the URDF joint names of the leg joints (``JOINT_NAMES``), the
floating platform joint (position, quaternion x y z w), and the loop-closure residual of the
result.

* :func:`tree_configurations` (N, nq) from a batch IK solution, :func:`joints_from_configuration`
  the way back (p, Q and the leg joints of q).
* :func:`solve_pose` the scalar IK (eq. 36, Appendix B) with its tree q and residual;
  :func:`configuration_from_pose` just the q; :func:`reference_configuration` the reference pose
  p = (0, 0, 350) mm, Q = I, beta of the parameter set.
* :func:`configuration_from_actuated` the working assembly mode of nine motor angles through
  the global forward kinematics (Sec. VI); :func:`assemble_from_actuated` the same polished by
  Newton on the passive joints, or the assembly nearest a guess.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ..errors import InputError
from ..geometry import REFERENCE_POSITION
from ..kinematics.inverse import BatchIK, IKResult, inverse_kinematics, solve_batch
from ..kinematics.leg import DEFAULT_BRANCH
from ..kinematics.velocity import jacobians_from_joints
from ..orientation import quaternion_to_rotation, rotation_to_quaternion
from .assembly import closure_residual, solve_closure

if TYPE_CHECKING:
    from .loading import Robot

#: attribute of a kinematic solution -> suffix of the URDF joint ``leg{i}_<suffix>``
JOINT_NAMES = {"theta1": "theta1", "theta2": "theta2", "q_elbow": "elbow", "theta3": "theta3", "q_knee": "knee"}


def tree_configurations(robot: Robot, sol: BatchIK) -> np.ndarray:
    """(N, nq) tree configurations of the URDF model from a BatchIK (floating platform joint at
    (p, Q), leg joints, beta). Poses whose IK failed get the leg angles 0 (check ``sol.ok``).

    For one pose and one branch for all legs this is exactly :func:`configuration_from_pose`
    (tested), vectorised.
    """
    n = len(sol)
    q = np.tile(pin.neutral(robot.model), (n, 1))
    for i in range(3):
        for attr, jname in JOINT_NAMES.items():
            q[:, robot.joint_q_index(f"leg{i + 1}_{jname}")] = getattr(sol, attr)[:, i]
        q[:, robot.joint_q_index(f"leg{i + 1}_beta")] = sol.beta[:, i]
    iq = robot.model.joints[robot.root_joint].idx_q
    q[:, iq : iq + 3] = sol.position
    q[:, iq + 3 : iq + 7] = rotation_to_quaternion(sol.rotation)
    return q


def joints_from_configuration(robot: Robot, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, dict]:
    """(p (N, 3) m, Q (N, 3, 3), joints {theta1, ..., q_knee: (N, 3)} rad) of tree configurations
    q (nq,) or (N, nq)."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    joints = {
        attr: np.stack([q[:, robot.joint_q_index(f"leg{i + 1}_{jn}")] for i in range(3)], axis=-1)
        for attr, jn in JOINT_NAMES.items()
    }
    iq = robot.model.joints[robot.root_joint].idx_q
    return q[:, iq : iq + 3], quaternion_to_rotation(q[:, iq + 3 : iq + 7]), joints


def jacobians_at_configuration(robot: Robot, q: np.ndarray):
    """J, K (eqs. 31-32) at tree configurations q (nq,) or (N, nq) of the URDF model."""
    p, Q, joints = joints_from_configuration(robot, q)
    return jacobians_from_joints(robot.geometry, p, Q, joints)


def closure_residuals(robot: Robot, q: np.ndarray) -> np.ndarray:
    """(N,) max-norm loop-closure residual (m) of tree configurations (N, nq)."""
    data = robot.create_data()
    q = np.atleast_2d(q)
    return np.array([float(np.max(np.abs(closure_residual(robot, data, qk, jacobian=False)))) for qk in q])


def solve_pose(
    robot: Robot, position, rotation, beta, branch=DEFAULT_BRANCH, previous: Sequence[float] | None = None
) -> IKResult:
    """:func:`~sixplusthree.kinematics.inverse.inverse_kinematics` of one pose, with the tree
    configuration ``q`` and its loop-closure residual ``residual`` (m) filled in.

    Example (p in m, Q, beta in rad):

    >>> robot = s3.load_robot("prototype")
    >>> r = s3.solve_pose(robot, np.array([0.0, 0.0, 0.35]), np.eye(3), np.full(3, np.pi / 2))
    >>> r.q.shape, bool(r.residual < 1e-12), np.round(r.actuated[:3], 4).tolist()
    ((25,), True, [-0.1419, 1.015, -0.3353])"""
    res = inverse_kinematics(robot.geometry, position, rotation, beta, branch, previous)
    q = tree_configurations(robot, res.solution)[0]
    return dataclasses.replace(res, q=q, residual=float(closure_residuals(robot, q)[0]))


def configuration_from_pose(robot: Robot, position, rotation, beta, branch=DEFAULT_BRANCH) -> np.ndarray:
    """Tree configuration q for a platform pose (p in m, Q) and beta (rad) through the
    closed-form IK (eq. 36, Appendix B) in ``branch`` (one label, or one per leg).

    Raises UnreachablePoseError naming the leg and the reason when the IK has no solution.

    Example (the reference pose closes the loops to rounding):

    >>> robot = s3.load_robot("prototype")
    >>> q = s3.configuration_from_pose(robot, np.array([0.0, 0.0, 0.35]), np.eye(3), np.full(3, np.pi / 2))
    >>> e, _ = s3.closure_residual(robot, robot.create_data(), q)
    >>> q.shape, bool(np.abs(e).max() < 1e-12)
    ((25,), True)
    """
    res = inverse_kinematics(robot.geometry, position, rotation, beta, branch)
    return tree_configurations(robot, res.solution)[0]


def configuration_from_actuated(robot: Robot, actuated: np.ndarray, fivebar: str = "p"):
    """Tree configuration of the working assembly mode of nine motor angles (rad, paper order).

    The global forward kinematics (Sec. VI) gives every real platform solution; the working one
    is chosen by :func:`~sixplusthree.kinematics.forward_global.select_working` (beta within the
    set's limits, then the smallest rotation from Q = I, then nearest the reference position);
    the IK in the leg branches found rebuilds q. Returns (q, solutions, raw, index of the chosen).

    Example (the round trip from the motor angles of the reference pose):

    >>> robot = s3.load_robot("prototype")
    >>> theta = s3.inverse_kinematics(robot, [0.0, 0.0, 0.35])
    >>> q, solutions, _, k = s3.configuration_from_actuated(robot, theta)
    >>> bool(np.allclose(q, s3.reference_configuration(robot), atol=1e-9)), (solutions[k].position.round(6) + 0.0).tolist()
    (True, [0.0, 0.0, 0.35])
    """
    geom = robot.geometry
    from ..kinematics.forward_global import select_working, solutions  # the FK path only (20 ms of the IK's start)

    sols, raw = solutions(geom, actuated, fivebar)
    k = select_working(sols, robot.params.redundancy.beta_limits, REFERENCE_POSITION)
    best = sols[k]
    ik = solve_batch(geom, best.position, best.rotation, best.beta, raw.legs.labels()[0].tolist())
    return tree_configurations(robot, ik)[0], sols, raw, k


def reference_configuration(robot: Robot) -> np.ndarray:
    """The reference pose: p = (0, 0, 350) mm, Q = I, beta from the parameter set.

    Example:

    >>> robot = s3.load_robot("prototype")
    >>> s3.reference_configuration(robot).shape
    (25,)
    """
    return configuration_from_pose(robot, REFERENCE_POSITION, np.eye(3), np.array(robot.params.redundancy.beta))


def assemble_from_actuated(
    robot: Robot, actuated: np.ndarray, q_guess: np.ndarray | None = None, tol: float = 1e-12
) -> tuple[np.ndarray, float]:
    """Full tree configuration for nine motor angles (rad, paper order), by Newton on the rest.

    Without a guess the start is the working assembly mode of the global forward kinematics
    (:func:`configuration_from_actuated`), which Newton only polishes; with a guess (e.g. the
    previous control sample) the assembly mode found is the one nearest to the guess.
    Returns (q, residual in m).

    Example:

    >>> robot = s3.load_robot("prototype")
    >>> q, residual = s3.assemble_from_actuated(robot, s3.inverse_kinematics(robot, [0.0, 0.0, 0.35]))
    >>> q.shape, bool(residual < 1e-12)
    ((25,), True)
    """
    actuated = np.asarray(actuated, dtype=float)
    if actuated.shape != (9,) or not np.all(np.isfinite(actuated)):
        raise InputError(f"need 9 finite actuated angles (rad), got {actuated!r}")
    q0 = configuration_from_actuated(robot, actuated)[0] if q_guess is None else np.array(q_guess, dtype=float)
    q0[robot.actuated_q] = actuated
    q, res, _ = solve_closure(robot, q0, robot.passive_v, tol=tol)
    return q, res
