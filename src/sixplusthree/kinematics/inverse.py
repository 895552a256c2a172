"""Closed-form inverse kinematics of the robot (Section V, eq. 36, and Appendix B), vectorised.

For a platform pose (p in m, Q a rotation matrix; platform frame O' at the centroid of the d_i)
and the redundant angles beta (rad, convention of :mod:`sixplusthree.geometry`), eq. (36) gives
the centres of the spherical joints, r_i = p + Q d_i - s_i4, and each leg is then a 3-DOF robot
positioning S_i (Appendix B, :func:`sixplusthree.kinematics.leg.leg_inverse`). Per leg there are
up to 8 labelled solutions (``BRANCHES``): theta1 ``+``/``-`` x elbow ``outer``/``inner`` x five-bar
``p``/``x`` (parallelogram or crossed root of eq. B.14), defined by the geometry in
:mod:`.leg`; ``+/e/f`` and ``-/e/f`` put the joints at the same points (:func:`same_points`), so
there are at most 4 distinct leg configurations. The default is the prototype's working mode
``DEFAULT_BRANCH = ("+", "outer", "p")``.

Batch API (N poses in one call, no Python loop over poses): :func:`solve_batch`,
:func:`solve_all_branches`, :func:`solve_nearest` (per leg the branch nearest to previous motor
angles, for continuity along a trajectory) and :func:`track` (a whole trajectory). Failures are
per-pose, per-leg status codes of :mod:`.leg` (``OK``, ``TYPE_I``, ``OUT_OF_REACH``,
``FIVEBAR_OPEN``); angles of a failed leg are set to 0, never NaN.

Scalar API: :func:`inverse_kinematics` returns the nine motor angles and the leg joints, and
raises :class:`~sixplusthree.errors.UnreachablePoseError` naming the leg and the reason. This
module depends on the geometry only: the URDF tree configuration of a solution is built by
:mod:`sixplusthree.model.configuration`.

Motor order everywhere: leg 1 (theta11, theta12, theta13), leg 2, leg 3 (eq. 17).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError, UnreachablePoseError
from ..geometry import RobotGeometry
from .leg import DEFAULT_BRANCH, OK, REASONS, LegSolution, all_branches, canonical_branch, leg_inverse, same_points

BRANCHES: tuple[tuple[str, str, str], ...] = tuple(all_branches())  # BRANCHES[0] == DEFAULT_BRANCH
JOINTS = ("theta1", "theta2", "q_elbow", "theta3", "q_knee")
assert BRANCHES[0] == DEFAULT_BRANCH


def branch_index(branch) -> int:
    """Index in ``BRANCHES`` of a label such as ("+", "outer", "p") or the string "+/outer/p"."""
    try:
        return BRANCHES.index(canonical_branch(branch))
    except ValueError:
        allowed = ", ".join("/".join(x) for x in BRANCHES)
        raise InputError(f"unknown branch {branch!r}; allowed: {allowed}") from None


def branch_label(index: int) -> str:
    """The label "theta1/elbow/five-bar" of branch ``index`` of :data:`BRANCHES` (e.g. "+/outer/p")."""
    return "/".join(BRANCHES[int(index)])


# SAME_POINTS[k]: index of the branch whose joint points equal those of branch k
SAME_POINTS: tuple[int, ...] = tuple(BRANCHES.index(same_points(b)) for b in BRANCHES)


# ------------------------------------------------------------------------------------- inputs
def as_pose_batch(position, rotation, beta) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
    """Validate and broadcast (p (3,)|(N,3) m, Q (3,3)|(N,3,3), beta (3,)|(N,3) rad).

    Returns (p (N,3), Q (N,3,3), beta (N,3), scalar) where ``scalar`` says no input had a batch
    axis. Raises ValueError on bad shapes or non-finite values.
    """
    p = np.asarray(position, dtype=float)
    Q = np.asarray(rotation, dtype=float)
    b = np.asarray(beta, dtype=float)
    if p.shape[-1:] != (3,) or p.ndim > 2:
        raise InputError(f"position must have shape (3,) or (N, 3) (m), got {p.shape}")
    if Q.shape[-2:] != (3, 3) or Q.ndim > 3:
        raise InputError(f"rotation must have shape (3, 3) or (N, 3, 3), got {Q.shape}")
    if b.shape[-1:] != (3,) or b.ndim > 2:
        raise InputError(f"beta must have shape (3,) or (N, 3) (rad), got {b.shape}")
    scalar = p.ndim == 1 and Q.ndim == 2 and b.ndim == 1
    n = max(p.shape[0] if p.ndim == 2 else 1, Q.shape[0] if Q.ndim == 3 else 1, b.shape[0] if b.ndim == 2 else 1)
    try:
        p = np.broadcast_to(p.reshape(-1, 3), (n, 3))
        Q = np.broadcast_to(Q.reshape(-1, 3, 3), (n, 3, 3))
        b = np.broadcast_to(b.reshape(-1, 3), (n, 3))
    except ValueError:
        raise InputError(f"batch sizes of position {p.shape}, rotation {Q.shape}, beta {b.shape} do not match") from None
    for name, a in (("position", p), ("rotation", Q), ("beta", b)):
        if not np.all(np.isfinite(a)):
            raise InputError(f"{name} contains non-finite values (NaN or inf)")
    return p, Q, b, scalar


def check_rotation(Q: np.ndarray, tol: float = 1e-9) -> None:
    """Raise ValueError unless every Q (..., 3, 3) is a rotation matrix to ``tol``."""
    Q = np.asarray(Q, dtype=float)
    err = np.abs(np.einsum("...ji,...jk->...ik", Q, Q) - np.eye(3)).max(axis=(-2, -1))
    det = np.linalg.det(Q)
    bad = (err > tol) | (det < 0)
    if np.any(bad):
        raise InputError(
            f"rotation is not a rotation matrix (|Q^T Q - I| = {float(np.max(err)):.2e}, det = {float(np.min(det)):.3g})"
        )


def spherical_centres_from_pose(geom: RobotGeometry, position, rotation, beta) -> np.ndarray:
    """r_i = p + Q d_i - s_i4 = p + Q (d_i + l4 (cos(phi_i + beta_i), sin(phi_i + beta_i), 0)), eq. (36).

    (N, 3 legs, 3) in m. The same as ``RobotGeometry.platform_points(p, Q, beta)[1]`` (tested),
    with one batched matrix product instead of two einsums (the hot path of the batch IK).
    """
    p = np.asarray(position, dtype=float)
    Q = np.asarray(rotation, dtype=float)
    ang = geom.phi + np.asarray(beta, dtype=float)
    w = np.empty(ang.shape + (3,))
    if geom.planar_platform:
        w[..., 0] = geom.d[:, 0] + geom.legs.l4 * np.cos(ang)
        w[..., 1] = geom.d[:, 1] + geom.legs.l4 * np.sin(ang)
        w[..., 2] = geom.d[:, 2]
    else:  # tilted platform revolutes (RobotGeometry.beta_direction)
        w[...] = geom.d + geom.legs.l4[:, None] * geom.beta_direction(np.asarray(beta, dtype=float))
    return p[..., None, :] + w @ np.swapaxes(Q, -1, -2)


# ------------------------------------------------------------------------------------- results
@dataclass(frozen=True)
class BatchIK:
    """IK of N poses, one branch per leg and pose. Joint arrays (N, 3 legs) in rad."""

    position: np.ndarray  # (N, 3) m
    rotation: np.ndarray  # (N, 3, 3)
    beta: np.ndarray  # (N, 3) rad
    r: np.ndarray  # (N, 3, 3) m, centres of the spherical joints S_i
    theta1: np.ndarray
    theta2: np.ndarray
    q_elbow: np.ndarray
    theta3: np.ndarray
    q_knee: np.ndarray
    branch: np.ndarray  # (N, 3) int, index into BRANCHES
    status: np.ndarray  # (N, 3) int status codes of .leg (0 = OK)

    @property
    def ok(self) -> np.ndarray:
        """(N,) True where all three legs have a solution."""
        return np.all(self.status == OK, axis=-1)

    @property
    def actuated(self) -> np.ndarray:
        """(N, 9) motor angles, paper order (leg 1 theta1..3, leg 2, leg 3)."""
        a = np.stack([self.theta1, self.theta2, self.theta3], axis=-1)
        return a.reshape(a.shape[:-2] + (9,))

    @property
    def legs(self) -> LegSolution:
        """The leg joint angles and statuses as one :class:`~.leg.LegSolution`."""
        return LegSolution(self.theta1, self.theta2, self.q_elbow, self.theta3, self.q_knee, self.status)

    def __len__(self) -> int:
        return self.status.shape[0]

    def branch_labels(self, k: int = 0) -> tuple[str, str, str]:
        """Labels "+/outer/p" of the three legs of pose k."""
        return tuple(branch_label(i) for i in self.branch[k])

    def failures(self, k: int = 0) -> list[tuple[int, str]]:
        """[(leg 1..3, reason)] of pose k."""
        return [(i + 1, REASONS[int(s)]) for i, s in enumerate(self.status[k]) if s != OK]


@dataclass(frozen=True)
class AllBranchesIK:
    """IK of N poses for the 8 leg branches. Joint arrays (N, 8 branches, 3 legs) in rad."""

    r: np.ndarray  # (N, 3, 3)
    theta1: np.ndarray
    theta2: np.ndarray
    q_elbow: np.ndarray
    theta3: np.ndarray
    q_knee: np.ndarray
    status: np.ndarray  # (N, 8, 3)

    @property
    def actuated(self) -> np.ndarray:
        """(N, 8, 3 legs, 3) motor angles per branch and leg."""
        return np.stack([self.theta1, self.theta2, self.theta3], axis=-1)

    @property
    def n_solutions(self) -> np.ndarray:
        """(N, 3) number of reachable branches per leg."""
        return np.sum(self.status == OK, axis=1)


def _masked(sol: LegSolution) -> dict[str, np.ndarray]:
    bad = sol.status != OK
    return {j: np.where(bad, 0.0, getattr(sol, j)) for j in JOINTS}


def solve_all_branches(geom: RobotGeometry, position, rotation, beta) -> AllBranchesIK:
    """All 8 leg branches for N poses (eq. 36 + Appendix B); a loop over branches only."""
    p, Q, b, _ = as_pose_batch(position, rotation, beta)
    r = spherical_centres_from_pose(geom, p, Q, b)
    sols = [leg_inverse(geom, r, br) for br in BRANCHES]
    masked = [_masked(s) for s in sols]
    out = {j: np.stack([m[j] for m in masked], axis=1) for j in JOINTS}
    status = np.stack([s.status for s in sols], axis=1)
    return AllBranchesIK(r=r, status=status, **out)


def _gather(allb: AllBranchesIK, idx: np.ndarray) -> dict[str, np.ndarray]:
    """Pick branch idx (N, 3) per pose and leg from an AllBranchesIK."""
    take = lambda a: np.take_along_axis(a, idx[:, None, :], axis=1)[:, 0, :]  # noqa: E731
    out = {j: take(getattr(allb, j)) for j in JOINTS}
    out["status"] = take(allb.status)
    return out


def per_leg_branches(branch) -> list[tuple[str, str, str]]:
    """The three legs' branch labels of ``branch``: one label for all legs ("+/outer/p" or
    ("+", "outer", "p")), or three labels (one per leg); InputError for an unknown label."""
    if isinstance(branch, str) or (len(branch) > 0 and isinstance(branch[0], str) and branch[0] in ("+", "-")):
        return [BRANCHES[branch_index(branch)]] * 3
    if len(branch) != 3:
        raise InputError(f"branch must be one label or three (one per leg), got {branch!r}")
    return [BRANCHES[branch_index(b)] for b in branch]


def _is_label(x) -> bool:
    return isinstance(x, str) or (len(x) > 0 and all(isinstance(e, (str, tuple, list)) for e in x))


def solve_batch(geom: RobotGeometry, position, rotation, beta, branch=DEFAULT_BRANCH) -> BatchIK:
    """IK of N poses in one branch: ``branch`` is one label for all legs or three labels (per leg).

    position (N, 3) m, rotation (N, 3, 3), beta (N, 3) rad (any of them may be unbatched).
    Rotations are not checked for orthonormality here (see :func:`check_rotation`).
    """
    p, Q, b, _ = as_pose_batch(position, rotation, beta)
    per_leg = per_leg_branches(branch)
    r = spherical_centres_from_pose(geom, p, Q, b)
    n = p.shape[0]
    cols = {j: np.zeros((n, 3)) for j in JOINTS}
    status = np.zeros((n, 3), dtype=int)
    for br in sorted(set(per_leg)):
        legs = [i for i in range(3) if per_leg[i] == br]
        m = _masked(sol := leg_inverse(geom, r, br))
        for j in JOINTS:
            cols[j][:, legs] = m[j][:, legs]
        status[:, legs] = sol.status[:, legs]
    idx = np.broadcast_to(np.array([BRANCHES.index(x) for x in per_leg]), (n, 3)).copy()
    return BatchIK(position=p, rotation=Q, beta=b, r=r, branch=idx, status=status, **cols)


def _wrapped_distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Sum over the last axis of |wrap(a - b)|, wrap to (-pi, pi]."""
    d = (a - b + np.pi) % (2.0 * np.pi) - np.pi
    return np.sum(np.abs(d), axis=-1)


def nearest_branch(allb: AllBranchesIK, previous: np.ndarray) -> np.ndarray:
    """(N, 3) per leg the index of the reachable branch whose motor angles are nearest (sum of
    wrapped angle differences, rad) to ``previous`` (N, 9) or (9,); unreachable branches lose."""
    prev = np.asarray(previous, dtype=float).reshape(-1, 1, 3, 3)
    dist = _wrapped_distance(allb.actuated, prev)  # (N, 8, 3)
    dist = np.where(allb.status == OK, dist, np.inf)
    return np.argmin(dist, axis=1)


def _from_all(p, Q, b, allb: AllBranchesIK, idx: np.ndarray) -> BatchIK:
    return BatchIK(position=p, rotation=Q, beta=b, r=allb.r, branch=idx, **_gather(allb, idx))


def solve_nearest(geom: RobotGeometry, position, rotation, beta, previous) -> BatchIK:
    """IK of N poses choosing per leg the branch nearest to ``previous`` motor angles (N, 9) rad.

    This keeps the motor angles continuous when the previous angles come from a nearby pose
    (control loop, trajectory), whatever the branch labels do at a branch-switching point.
    """
    p, Q, b, _ = as_pose_batch(position, rotation, beta)
    prev = np.asarray(previous, dtype=float)
    if prev.shape[-1:] != (9,) or not np.all(np.isfinite(prev)):
        raise InputError(f"previous motor angles must be finite with shape (9,) or (N, 9), got {prev.shape}")
    allb = solve_all_branches(geom, p, Q, b)
    return _from_all(p, Q, b, allb, nearest_branch(allb, np.broadcast_to(prev, (p.shape[0], 9))))


def track(geom: RobotGeometry, position, rotation, beta, start=DEFAULT_BRANCH) -> BatchIK:
    """IK along a trajectory of N poses (in order), continuous in the motor angles.

    All 8 branches of all poses are solved in one vectorised call; then, per leg, the branch at
    pose k is the reachable one nearest to the choice at pose k - 1 (the first pose uses
    ``start``: a label, three labels, or nine previous motor angles). The only Python loop is
    the composition of these (N, 8) integer successor maps.
    """
    p, Q, b, _ = as_pose_batch(position, rotation, beta)
    allb = solve_all_branches(geom, p, Q, b)
    n = p.shape[0]
    act = allb.actuated  # (N, 8, 3, 3)
    # successor[k, j, leg]: branch at pose k nearest to branch j at pose k-1
    dist = _wrapped_distance(act[1:, None, :, :, :], act[:-1, :, None, :, :])  # (N-1, 8 prev, 8 next, 3)
    dist = np.where(allb.status[1:, None, :, :] == OK, dist, np.inf)
    succ = np.argmin(dist, axis=2)  # (N-1, 8, 3)
    if _is_label(start):
        first = np.array([BRANCHES.index(x) for x in per_leg_branches(start)])
    else:
        first = nearest_branch(AllBranchesIK(*(getattr(allb, f)[:1] for f in ("r", *JOINTS, "status"))), start)[0]
    idx = np.empty((n, 3), dtype=int)
    idx[0] = first
    legs = np.arange(3)
    for k in range(1, n):  # integer bookkeeping only
        idx[k] = succ[k - 1, idx[k - 1], legs]
    return _from_all(p, Q, b, allb, idx)


# ------------------------------------------------------------------------------------- scalar API
@dataclass(frozen=True)
class IKResult:
    """IK of one pose: motor angles (9,) rad, per-leg branch labels, leg joints and S_i.

    The tree configuration of the URDF model and its loop-closure residual are added by
    :func:`sixplusthree.model.configuration.solve_pose` (``q``, ``residual``)."""

    actuated: np.ndarray
    branch: tuple[str, str, str]  # per leg, e.g. ("+/outer/p", "+/outer/p", "+/outer/p")
    joints: dict[str, np.ndarray]  # theta1, theta2, q_elbow, theta3, q_knee, each (3,)
    r: np.ndarray  # (3, 3) S_i, m
    solution: BatchIK = field(repr=False, default=None)
    q: np.ndarray | None = None
    residual: float | None = None


def _raise_unreachable(sol: BatchIK, k: int = 0, what: str = "") -> None:
    fails = sol.failures(k)
    if fails:
        leg, reason = fails[0]
        more = "".join(f"; leg {lg}: {rs}" for lg, rs in fails[1:])
        raise UnreachablePoseError(f"pose unreachable{what}: leg {leg}: {reason}{more}", leg=leg, reason=reason)


def _geometry_of(robot_or_geom):
    return robot_or_geom if isinstance(robot_or_geom, RobotGeometry) else robot_or_geom.geometry


def inverse_kinematics(
    robot, position, rotation, beta, branch=DEFAULT_BRANCH, previous: Sequence[float] | None = None
) -> IKResult:
    """IK of one pose (p (3,) m, Q (3, 3), beta (3,) rad).

    ``branch``: one label for all legs or three labels; with ``previous`` (9 motor angles, rad)
    the branch of each leg is instead the reachable one nearest to them. ``robot`` is a
    :class:`RobotGeometry` or anything with a ``geometry`` attribute (a ``Robot``); the tree
    configuration comes from :func:`sixplusthree.model.configuration.solve_pose`. Raises
    UnreachablePoseError (leg, reason) if the chosen branch has no solution.
    """
    geom = _geometry_of(robot)
    check_rotation(rotation)
    if previous is None:
        sol = solve_batch(geom, position, rotation, beta, branch)
        per_leg = {"/".join(b) for b in per_leg_branches(branch)}
        _raise_unreachable(sol, 0, f" in branch {per_leg.pop()}" if len(per_leg) == 1 else "")
    else:
        sol = solve_nearest(geom, position, rotation, beta, previous)
        if not sol.ok[0]:
            allb = solve_all_branches(geom, position, rotation, beta)
            leg = int(np.argmax(np.all(allb.status[0] != OK, axis=0))) + 1
            reasons = sorted({REASONS[int(s)] for s in allb.status[0, :, leg - 1]})
            raise UnreachablePoseError(f"pose unreachable: leg {leg}: no branch reaches S_{leg} ({'; '.join(reasons)})",
                                       leg=leg, reason=reasons[0])
    return IKResult(
        actuated=sol.actuated[0],
        branch=sol.branch_labels(0),
        joints={j: getattr(sol, j)[0] for j in JOINTS},
        r=sol.r[0],
        solution=sol,
    )


@dataclass(frozen=True)
class LegBranch:
    """One of the 8 solutions of one leg."""

    leg: int  # 1..3
    branch: str  # "+/outer/p"
    status: int
    reason: str
    actuated: np.ndarray | None  # (3,) rad, None if unreachable
    same_points_as: str = ""  # the label with the same joint points ("-/outer/p" for "+/outer/p")


def inverse_kinematics_all(robot, position, rotation, beta) -> list[list[LegBranch]]:
    """Every branch of every leg for one pose: a list (legs 1..3) of 8 :class:`LegBranch`."""
    geom = _geometry_of(robot)
    check_rotation(rotation)
    allb = solve_all_branches(geom, position, rotation, beta)
    act = allb.actuated[0]
    out = []
    for i in range(3):
        row = []
        for k in range(len(BRANCHES)):
            s = int(allb.status[0, k, i])
            row.append(LegBranch(i + 1, branch_label(k), s, REASONS[s], act[k, i].copy() if s == OK else None,
                                 branch_label(SAME_POINTS[k])))
        out.append(row)
    return out
