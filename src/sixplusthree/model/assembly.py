"""Loop closure of the opened tree: residuals, constraint Jacobian, and assembly.

* :func:`closure_residual` stacks the point-coincidence errors of every cut (m), without the
  identically zero rows of the planar five-bar cuts, and the matching Jacobian (rows x nv).
* :func:`solve_closure` fixes some velocity coordinates and solves the closure for the others by
  Newton's method; :func:`.configuration.assemble_from_actuated` uses it with the nine motor
  angles fixed (square system: 15 rows, 15 passive velocities).

Tree configurations from kinematic solutions (pose, motor angles) are built in
:mod:`.configuration`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ..errors import AssemblyError

if TYPE_CHECKING:
    from .loading import Robot


def closure_residual(robot: Robot, data: pin.Data, q: np.ndarray, jacobian: bool = True):
    """Stacked closure error e(q) (m) and, if asked, de/dv (rows x nv) at q.

    For a cut between frames c1 and c2, e = R1^T (p2 - p1) (Pinocchio's PointAnchor convention)
    and de/dv = R1^T (J2 - J1 + [p2 - p1]x W1), with J, W the linear and angular frame Jacobians
    in world-aligned axes. The identically zero rows of planar cuts are dropped.

    Example (15 closure rows on 24 velocities; zero at an assembled configuration):

    >>> robot = s3.load_robot("prototype")
    >>> e, de = s3.closure_residual(robot, robot.create_data(), s3.reference_configuration(robot))
    >>> e.shape, de.shape, bool(np.abs(e).max() < 1e-12)
    ((15,), (15, 24), True)
    """
    model = robot.model
    if jacobian:
        pin.computeJointJacobians(model, data, q)
    else:
        pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    errs, jacs = [], []
    for c in robot.closures:
        M1, M2 = data.oMf[c.frame1_id], data.oMf[c.frame2_id]
        R1t = M1.rotation.T
        dp = M2.translation - M1.translation
        errs.append(R1t @ dp)
        if jacobian:
            J1 = pin.getFrameJacobian(model, data, c.frame1_id, pin.LOCAL_WORLD_ALIGNED)
            J2 = pin.getFrameJacobian(model, data, c.frame2_id, pin.LOCAL_WORLD_ALIGNED)
            jacs.append(R1t @ (J2[:3] - J1[:3] + pin.skew(dp) @ J1[3:]))
    e = np.concatenate(errs)[robot.row_mask]
    if not jacobian:
        return e
    return e, np.vstack(jacs)[robot.row_mask]


def residual_norm(robot: Robot, q: np.ndarray) -> float:
    """Largest point-coincidence error of all cuts at q (m)."""
    e = closure_residual(robot, robot.create_data(), q, jacobian=False)
    return float(np.max(np.abs(e)))


def constraint_jacobian(robot: Robot, q: np.ndarray) -> np.ndarray:
    """de/dv of :func:`closure_residual` (rows x nv: 3 per cut, the zero rows of planar cuts
    dropped) at the tree configuration q, with a fresh Data."""
    return closure_residual(robot, robot.create_data(), q)[1]


def solve_closure(
    robot: Robot,
    q0: np.ndarray,
    free_v: np.ndarray,
    tol: float = 1e-12,
    max_iter: int = 50,
) -> tuple[np.ndarray, float, int]:
    """Newton (least squares, backtracking) on the velocity coordinates ``free_v``.

    Returns (q, residual max-norm in m, iterations). Raises AssemblyError if it stalls.
    """
    model = robot.model
    data = robot.create_data()
    q = np.array(q0, dtype=float)
    e, J = closure_residual(robot, data, q)
    norm = float(np.linalg.norm(e))
    for it in range(1, max_iter + 1):
        if np.max(np.abs(e)) < tol:
            return q, float(np.max(np.abs(e))), it - 1
        dv = np.zeros(model.nv)
        dv[free_v] = -np.linalg.lstsq(J[:, free_v], e, rcond=None)[0]
        step = 1.0
        while True:
            q_try = pin.integrate(model, q, step * dv)
            e_try = closure_residual(robot, data, q_try, jacobian=False)
            n_try = float(np.linalg.norm(e_try))
            if n_try < norm or step < 1e-4:
                break
            step *= 0.5
        q = q_try
        e, J = closure_residual(robot, data, q)
        norm = float(np.linalg.norm(e))
    if np.max(np.abs(e)) < tol:
        return q, float(np.max(np.abs(e))), max_iter
    raise AssemblyError(
        f"loop closure did not converge: residual {np.max(np.abs(e)):.3e} m after {max_iter} iterations "
        "(no assembly near the initial guess, or a singular configuration)"
    )


def mobility(robot: Robot, q: np.ndarray, tol: float = 1e-9) -> tuple[int, int]:
    """(rank of the constraint Jacobian, nv - rank) at q."""
    J = constraint_jacobian(robot, q)
    s = np.linalg.svd(J, compute_uv=False)
    rank = int(np.sum(s > tol * max(1.0, s[0])))
    return rank, robot.nv - rank
