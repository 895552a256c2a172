"""Measurement poses: random feasible ones (limits and collisions of the feasibility engine,
Sec. VII-A) and planned ones that maximise the observability index O1 (Borm and Menq: the
product of the singular values of the scaled identification Jacobian, here its logarithm
divided by the number of parameters), with beta as free excitation.

``calibrate plan`` is the study :data:`PLAN` (:mod:`sixplusthree.study`): options the number of
poses, candidates, seed and whether orientations are measured; compute :func:`plan`; write
``poses.csv`` and ``random_poses.csv``; ``summary.json`` last by
:func:`~sixplusthree.study.run_study`."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..errors import InputError
from ..geometry import REFERENCE_POSITION
from ..study import Study

if TYPE_CHECKING:
    from ..model.loading import Robot

BOX_M = np.array([0.08, 0.08, 0.06])  # half-widths of the sampled position box about the reference (m)
TILT_RAD = 0.35  # roll, pitch and yaw sampled in +-TILT_RAD
BETA_MARGIN_RAD = np.deg2rad(5.0)  # beta sampled this far inside its limits


@dataclass(frozen=True)
class Poses:
    """N platform poses: p (N, 3) m, Q (N, 3, 3), beta (N, 3) rad."""

    p: np.ndarray
    Q: np.ndarray
    beta: np.ndarray

    def __len__(self) -> int:
        return int(self.p.shape[0])

    def take(self, k) -> Poses:
        """The poses at indices ``k``."""
        return Poses(self.p[k], self.Q[k], self.beta[k])

    def csv(self) -> bytes:
        """CSV: x_m, y_m, z_m, roll_rad, pitch_rad, yaw_rad, beta1_rad, beta2_rad, beta3_rad."""
        import pinocchio as pin

        rpy = np.array([pin.rpy.matrixToRpy(q) for q in self.Q])
        cols = ["x_m", "y_m", "z_m", "roll_rad", "pitch_rad", "yaw_rad", "beta1_rad", "beta2_rad", "beta3_rad"]
        rows = np.concatenate([self.p, rpy, self.beta], axis=1)
        return (",".join(cols) + "\n" + "".join(",".join(f"{v:.17g}" for v in r) + "\n" for r in rows)).encode()


def random_feasible(robot: Robot, n: int, rng: np.random.Generator, max_tries: int = 50) -> Poses:
    """``n`` random poses that the feasibility engine accepts (limits and collisions)."""
    import pinocchio as pin

    from ..model.feasibility import FeasibilityChecker

    checker = FeasibilityChecker(robot)
    lo, hi = robot.params.redundancy.beta_limits
    got: list[Poses] = []
    count = 0
    for _ in range(max_tries):
        m = max(2 * (n - count), 16)
        p = REFERENCE_POSITION + rng.uniform(-1, 1, (m, 3)) * BOX_M
        Q = np.array([pin.rpy.rpyToMatrix(*rng.uniform(-TILT_RAD, TILT_RAD, 3)) for _ in range(m)])
        beta = rng.uniform(lo + BETA_MARGIN_RAD, hi - BETA_MARGIN_RAD, (m, 3))
        ok = checker.check_poses(p, Q, beta).ok
        k = np.flatnonzero(ok)[: n - count]
        got.append(Poses(p[k], Q[k], beta[k]))
        count += k.size
        if count >= n:
            break
    if count < n:
        raise InputError(f"found only {count} feasible poses of {n} asked for")
    return Poses(*(np.concatenate([getattr(g, f) for g in got]) for f in ("p", "Q", "beta")))


def observability(Jr: np.ndarray, rank: int | None = None) -> float:
    """O1 as a mean log: (1/r) sum log sigma_i over the r leading singular values of the scaled
    reduced Jacobian (r = its column count unless given). Larger is better."""
    s = np.linalg.svd(Jr, compute_uv=False)
    r = s.size if rank is None else rank
    return float(np.mean(np.log(np.maximum(s[:r], 1e-300))))


def greedy_plan(blocks: list[np.ndarray], n: int, rank: int) -> list[int]:
    """Indices of ``n`` candidate poses chosen greedily to maximise log det of the information
    matrix of the stacked rows (``blocks[k]``: candidate k's rows of the scaled reduced
    Jacobian), i.e. the product of its singular values (O1). ``rank`` is the column count."""
    chosen: list[int] = []
    m = blocks[0].shape[1]
    # a small prior keeps log det finite before the poses span every direction
    M = 1e-6 * np.mean([np.trace(B.T @ B) for B in blocks]) / m * np.eye(m)
    for _ in range(n):
        # det(M + B^T B) = det(M) det(I + B M^-1 B^T): rank-9 updates, one 9 x 9 determinant per candidate
        Minv = np.linalg.inv(M)
        best, val = -1, -np.inf
        for k, B in enumerate(blocks):
            if k in chosen:
                continue
            v = np.linalg.slogdet(np.eye(B.shape[0]) + B @ Minv @ B.T)[1]
            if v > val:
                best, val = k, v
        chosen.append(best)
        M = M + blocks[best].T @ blocks[best]
    return chosen


POSE_COLUMNS = ("x_m", "y_m", "z_m", "roll_rad", "pitch_rad", "yaw_rad", "beta1_rad", "beta2_rad", "beta3_rad")


def read_poses(path, flag: str = "--poses-file") -> Poses:
    """Poses of a CSV written by :meth:`Poses.csv` (``calibrate plan``); one-line InputErrors."""
    import csv
    import io
    import math
    from pathlib import Path

    import pinocchio as pin

    try:
        text = Path(path).read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{flag} {path}: cannot read it ({type(exc).__name__})") from None
    rows = [r for r in csv.reader(io.StringIO(text)) if r]
    if not rows or [c.strip() for c in rows[0]] != list(POSE_COLUMNS):
        raise InputError(f"{flag} {path}: the header must be {','.join(POSE_COLUMNS)}")
    try:
        data = np.array([[float(v) for v in r] for r in rows[1:]])
    except ValueError:
        raise InputError(f"{flag} {path}: a value is not a number") from None
    if data.ndim != 2 or data.shape[0] < 1 or data.shape[1] != 9 or not np.all(np.isfinite(data)):
        raise InputError(f"{flag} {path}: need at least one row of 9 finite numbers")
    if np.any(np.abs(data[:, 3:]) > math.pi):
        raise InputError(f"{flag} {path}: angles must lie in [-pi, pi] rad")
    Q = np.array([pin.rpy.rpyToMatrix(*r) for r in data[:, 3:6]])
    return Poses(data[:, :3].copy(), Q, data[:, 6:9].copy())


@dataclass(frozen=True)
class Plan:
    """Planned and random poses with their observability (O1, mean log singular value of the
    scaled reduced identification Jacobian over the identifiable entries) and condition numbers."""

    planned: Poses
    random: Poses
    o1_planned: float
    o1_random: float
    cond_planned: float
    cond_random: float
    identifiable: list[str]
    candidates: int

    def summary(self) -> dict:
        """summary.json of ``calibrate plan``."""
        return {"poses": len(self.planned), "candidates": self.candidates,
                "observability_index_planned": self.o1_planned, "observability_index_random": self.o1_random,
                "condition_number_planned": self.cond_planned, "condition_number_random": self.cond_random,
                "observability_index": "O1 (Borm and Menq): mean log of the singular values of the scaled reduced "
                                       "identification Jacobian over the identifiable entries",
                "identifiable_parameters": self.identifiable}


def _blocks(robot: Robot, P: Poses, orientation: bool):
    """Per pose the rows (9, m) of the scaled identification Jacobian at the nominal robot with
    the pose's own nuisance angles projected out, and the names of its m columns."""
    from ..geometry import RobotGeometry
    from . import measurements as M
    from . import sets
    from .model import FRAME_FIXED, IdentificationModel

    params = robot.params
    geom = RobotGeometry.from_parameters(params)
    setup = M.Setup(np.zeros(12))
    meas = M.simulate(geom, setup, P.p, P.Q, P.beta, 0, np.random.default_rng(0), 0.0, 0.0, orientation=orientation)
    free = np.array([n not in FRAME_FIXED for n in sets.names()])
    model = IdentificationModel(params, meas, free, np.zeros(sets.SIZE))
    rv = None if orientation else _rotvec_of(P.Q)
    x = model.pack(np.zeros(sets.SIZE), setup, P.beta, rv)
    J = model.jacobian(x)
    m = model.n_robot + model.n_setup
    Jp = J[:, :m] * model.x_scale()[:m]
    out = []
    o = m
    for k in range(len(P)):
        rows = slice(9 * k, 9 * k + 9)
        cols = [o + 3 * k + i for i in range(3)]
        if not orientation:
            cols += [o + 3 * len(P) + 3 * k + i for i in range(3)]
        N = J[rows][:, cols]
        B = Jp[rows]
        coef, *_ = np.linalg.lstsq(N, B, rcond=None)
        out.append(B - N @ coef)
    return out, model.parameter_names()


def _rotvec_of(Q):
    from scipy.spatial.transform import Rotation

    return Rotation.from_matrix(Q).as_rotvec()


def _index(blocks: list[np.ndarray], keep: np.ndarray) -> tuple[float, float]:
    s = np.linalg.svd(np.concatenate([b[:, keep] for b in blocks]), compute_uv=False)
    return float(np.mean(np.log(s))), float(s[0] / s[-1])


def plan(robot: Robot, n: int, rng: np.random.Generator, candidates: int | None = None, orientation: bool = True) -> Plan:
    """``n`` poses chosen among ``candidates`` random feasible ones (default 10 n) to maximise
    O1 over the identifiable entries (greedy D-optimal selection, which maximises the product of
    the singular values), beside ``n`` other random feasible poses."""
    from .model import identifiability

    m = candidates or 10 * n
    if m < n:
        raise InputError(f"--candidates {m}: need at least --poses {n}")
    cand = random_feasible(robot, m, rng)
    rand = random_feasible(robot, n, rng)
    blocks, names = _blocks(robot, cand, orientation)
    ident = identifiability(names, np.concatenate(blocks))
    keep = np.array([c in ident.identifiable for c in names])
    chosen = greedy_plan([b[:, keep] for b in blocks], n, int(keep.sum()))
    rblocks, _ = _blocks(robot, rand, orientation)
    o1p, cp = _index([blocks[k] for k in chosen], keep)
    o1r, cr = _index(rblocks, keep)
    return Plan(cand.take(np.array(chosen)), rand, o1p, o1r, cp, cr, ident.identifiable, m)


MAX_PLAN_POSES = 1000  # calibrate plan --poses
MAX_CANDIDATES = 20000  # calibrate plan --candidates


@dataclass(frozen=True)
class PlanOptions:
    """``poses`` to choose among ``candidates`` random feasible ones (None: 10 ``poses``), the
    random ``seed`` of the candidates and of the random comparison poses, ``orientation``: plan
    for measured orientations (False: marker positions only)."""

    poses: int = 20
    candidates: int | None = None
    seed: int = 0
    orientation: bool = True

    def validate(self) -> None:
        """4 to 1000 poses, at least as many and at most 20000 candidates (InputError naming the flag)."""
        from .measurements import MIN_POSES

        def whole(v) -> bool:
            return isinstance(v, (int, np.integer)) and not isinstance(v, bool)

        if not (whole(self.poses) and MIN_POSES <= self.poses <= MAX_PLAN_POSES):
            raise InputError(f"--poses {self.poses!r}: allowed a whole number from {MIN_POSES} to {MAX_PLAN_POSES}")
        if self.candidates is not None:
            if not (whole(self.candidates) and self.candidates <= MAX_CANDIDATES):
                raise InputError(f"--candidates {self.candidates!r}: allowed a whole number up to {MAX_CANDIDATES}")
            if self.candidates < self.poses:
                raise InputError(f"--candidates {self.candidates}: need at least --poses {self.poses}")


def compute(robot: Robot, options: PlanOptions, progress: bool = False) -> Plan:
    """:func:`plan` with the options' poses, candidates, seed and measurement kind."""
    return plan(robot, int(options.poses), np.random.default_rng(options.seed), options.candidates,
                orientation=options.orientation)


def write(result: Plan, out) -> None:
    """poses.csv (the planned poses, for ``calibrate simulate --poses-file``) and random_poses.csv."""
    out.write("poses.csv", result.planned.csv())
    out.write("random_poses.csv", result.random.csv())


PLAN = Study("calibrate.plan", "Measurement poses that maximise the observability index O1", PlanOptions, compute, write)
