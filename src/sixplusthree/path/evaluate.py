"""The kinematic limits, collisions and singularity closeness of many path samples at once.

One call runs the feasibility engine (:class:`~sixplusthree.model.feasibility.FeasibilityChecker`,
Sec. VII-A limits and the collision model, every limit evaluated at every sample) on the tree
configurations of a tracked IK, and the closeness measures of Sec. IV
(:mod:`sixplusthree.singularity.measures`) on the same leg solutions. ``closeness`` is a limit
too: the smallest primary measure (each in [0, 1], 0 on a singularity) must stay at or above
``closeness_threshold``.

Margins are in the limit's unit (m, rad, or the dimensionless closeness), positive inside; the
``collision`` margin is the engine's: a lower bound of the clearance beyond the safety distance
(exact from Coal where the bounds come near the margin), so 0 means "not proven farther".
:func:`normalised_margin` divides each margin by :data:`SCALES` to compare limits of different
units (the smallest one is what the redundancy maximises).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.configuration import tree_configurations
from ..model.feasibility import LIMITS, FeasibilityChecker
from ..singularity.measures import (
    evaluate_solution,
    first_min_index,
    measure_names,
    set_one_from_beta,
    set_two_from_beta,
)

KINEMATIC_LIMITS = LIMITS + ("closeness",)
DEFAULT_CLOSENESS = 0.05  # as the workspace's type II stop of the counterpart (|closeness| < 0.05)
#: the size of one unit of margin of each limit, for comparing them (m for lengths, rad for angles)
SCALES = {"ik": 1.0, "platform_z": 0.1, "type_I": 0.1, "s2_s7_angle": 1.0, "spherical_range": 1.0,
          "beta_range": 1.0, "collision": 0.1, "closeness": 0.1}
CHUNK = 2000  # samples per call of the engine: bounded memory, arrays in cache (1024-2048 fastest of 512-8192 on a 20,001-sample path)


@dataclass
class SampleLimits:
    """Per sample (N,): ``margins[limit]`` and ``values[limit]`` (the quantity closest to its bound,
    in the limit's unit), ``ok`` and the first failed limit (``failed``, "" when ok)."""

    margins: dict[str, np.ndarray]
    values: dict[str, np.ndarray]
    ok: np.ndarray
    failed: np.ndarray
    nearest_singularity: np.ndarray

    def __len__(self) -> int:
        return int(self.ok.size)


def _values(checker: FeasibilityChecker, res, beta: np.ndarray, z: np.ndarray) -> dict[str, np.ndarray]:
    lim = checker.limits
    legs = res.legs
    lo, hi = lim.s2_s7_angle
    s27 = legs.s2_s7
    k = np.argmin(np.minimum(s27 - lo, hi - s27), axis=1)
    lo_b, hi_b = checker.beta_limits
    kb = np.argmin(np.minimum(beta - lo_b, hi_b - beta), axis=1)
    rows = np.arange(beta.shape[0])
    return {
        "ik": np.where(res.margins["ik"] > 0, 1.0, 0.0),
        "platform_z": z,
        "type_I": np.where(legs.ik_ok, legs.axis_distance, np.inf).min(axis=1),
        "s2_s7_angle": s27[rows, k],
        "spherical_range": np.where(legs.ik_ok, legs.spherical, -np.inf).max(axis=1),
        "beta_range": beta[rows, kb],
        "collision": res.margins["collision"] + lim.safety_distance,
    }


def closeness_measures(checker: FeasibilityChecker, ik, legs) -> np.ndarray:
    """(N, 14) the primary closeness measures in the order of
    :func:`~sixplusthree.singularity.measures.measure_names`, equal to
    ``evaluate_solution(...).stacked()``. With the paper's parallelogram five-bar (l5 = l2,
    l6 = l7) they follow from the engine's leg state: type_I_axis = |S_i - axis| / (l2 + l3), and
    type_I_elbow = type_I_knee = type_II = |sin angle(s_i2, s_i7)| (links i5 || i2, i6 || i7,
    s_i7 || s_i3); set one and set two depend on beta alone (eqs. 33-34), evaluated once per
    distinct beta. Otherwise the general route (leg Jacobians, Plücker lines)."""
    g = checker.geometry
    if not checker.parallelogram:
        m = evaluate_solution(g, ik.position, ik.rotation, ik.beta, ik)
        return m.stacked()
    axis = legs.axis_distance / (g.l2 + g.l3)
    sn = np.abs(np.sin(legs.s2_s7))
    n = axis.shape[0]
    cols = []
    for i in range(3):
        cols += [axis[:, i], sn[:, i], sn[:, i], sn[:, i]]
    # beta changes seldom along a path: one evaluation per run of equal rows (np.unique's sort
    # of the rows cost more than the measures)
    b = np.asarray(ik.beta, dtype=float)
    new_run = np.ones(b.shape[0], dtype=bool)
    new_run[1:] = np.any(b[1:] != b[:-1], axis=1)
    ub, inv = b[new_run], np.cumsum(new_run) - 1
    cols.append(set_one_from_beta(ub, g.R_p, g.l4)[inv])
    cols.append(set_two_from_beta(ub, g.R_p)[inv])
    return np.stack(cols, axis=-1).reshape(n, -1)


def evaluate_samples(checker: FeasibilityChecker, ik, closeness_threshold: float = DEFAULT_CLOSENESS,
                     collisions: bool = True) -> SampleLimits:
    """Every limit of :data:`KINEMATIC_LIMITS` at the N samples of a tracked IK (``BatchIK``)."""
    robot = checker.robot
    n = len(ik)
    parts = []
    for s in range(0, n, CHUNK):
        sl = slice(s, min(n, s + CHUNK))
        sub = type(ik)(**{f: getattr(ik, f)[sl] for f in ik.__dataclass_fields__})
        q = tree_configurations(robot, sub)
        res = checker.check_configurations(q, collisions=collisions)
        # a leg without IK: the engine's configuration of it is meaningless
        okl = sub.status == 0
        res.legs.ik_ok = okl
        res.margins.update(checker._leg_margins(res.legs))
        res.margins["ik"] = np.where(okl.all(axis=1), np.inf, -1.0)
        stacked = closeness_measures(checker, sub, res.legs)
        close = np.where(okl.all(axis=1), stacked.min(axis=-1), 0.0)
        nearest = np.where(okl.all(axis=1), np.array(measure_names())[first_min_index(stacked)], "")
        vals = _values(checker, res, sub.beta, sub.position[:, 2])
        vals["closeness"] = close
        margins = {k: np.asarray(res.margins[k], dtype=float) for k in LIMITS}
        margins["closeness"] = close - closeness_threshold
        solved = okl.all(axis=1)
        for k in KINEMATIC_LIMITS[1:]:  # a sample without IK fails at 'ik'; the rest is not defined there
            margins[k] = np.where(solved, margins[k], np.inf)
        parts.append((margins, vals, nearest))
    margins = {k: np.concatenate([p[0][k] for p in parts]) for k in KINEMATIC_LIMITS}
    values = {k: np.concatenate([p[1][k] for p in parts]) for k in KINEMATIC_LIMITS}
    nearest = np.concatenate([p[2] for p in parts]).astype(str)
    ok = np.ones(n, dtype=bool)
    failed = np.full(n, "", dtype="<U16")
    for k in KINEMATIC_LIMITS:  # the engine's order, then closeness
        bad = (margins[k] < 0.0) & ok
        failed[bad] = k
        ok &= ~bad
    return SampleLimits(margins, values, ok, failed, nearest)


def normalised_margin(margins: dict[str, np.ndarray], names=KINEMATIC_LIMITS) -> np.ndarray:
    """(N,) the smallest margin over ``names``, each divided by its :data:`SCALES` entry."""
    return np.min(np.stack([np.asarray(margins[k], dtype=float) / SCALES[k] for k in names]), axis=0)


def exact_collision_minimum(checker: FeasibilityChecker, q: np.ndarray, bound_margin: np.ndarray,
                            max_evaluations: int = 30) -> tuple[float, int, int, bool]:
    """(margin m, sample, evaluations, proved): the smallest clearance beyond the safety distance over
    the samples, exact (all-pairs Coal's minimum, ``CollisionChecker.nearest_pair``), by branch and bound on
    the engine's lower bounds ``bound_margin`` (N,): samples in increasing bound order until the
    next bound exceeds the best exact value (at most ``max_evaluations``; ``proved`` False then: the
    result is the best exact value found, an upper bound of the minimum)."""
    order = np.argsort(bound_margin, kind="stable")
    best, where, n, proved = np.inf, -1, 0, True
    for i in order:
        if bound_margin[i] >= best:
            break
        if n >= max_evaluations:
            proved = False
            break
        m = checker.collisions.nearest_pair(q[i])[1] - checker.limits.safety_distance  # all-pairs Coal's minimum
        n += 1
        if m < best:
            best, where = m, int(i)
    return best, where, n, proved
