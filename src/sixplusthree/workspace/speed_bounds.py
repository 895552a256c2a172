"""Speed bounds of the robot's cylinders for the workspace march's clearance proofs
(:mod:`sixplusthree.workspace.march`): per cylinder, the body it belongs to, its leg and the
largest distance of a point of its axis (or of a piece of it) from the body's anchor. Units: metres.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING
from weakref import WeakKeyDictionary

import numpy as np
import pinocchio as pin

from ..model.collision import CylinderSet

if TYPE_CHECKING:
    from ..model.feasibility import FeasibilityChecker

BODY_KINDS = ("link1", "link2", "link6", "link3", "link5", "platform")
#: where each cylinder's axis is cut for the march's clearance proofs, as fractions of its
#: length from the end nearer the body's anchor: pieces near the anchor move slower, and the
#: closest approach is often there (links i3 near S_i, by the platform)
PIECE_CUTS = (0.0, 1.0 / 16, 1.0 / 8, 1.0 / 4, 1.0 / 2, 1.0)
N_PIECES = len(PIECE_CUTS) - 1


@dataclass(frozen=True)
class AnchorBounds:
    """Per cylinder g: the kind of its body (index into ``BODY_KINDS``), its leg (0..2; -1 for
    the platform side), and ``reach`` (m), the largest distance from a point of its axis segment
    to the body's anchor. A point's speed is at most v_anchor + omega_body * reach, with
    (anchors; cf. :mod:`sixplusthree.workspace.march`):

    link1 on the axis e_i1 (fixed, turns at theta1'), link2 and link6 at F_i (fixed), link3 at
    S_i (moves with the platform side), link5 at H_i (|H_i - F_i| = ``h_radius[leg]`` from F_i, on
    link 6), the platform side (platform, links i4, jaws) at the platform centre.
    ``piece_cuts`` (G, N_PIECES + 1): the axis cut at ``PIECE_CUTS`` from its end nearer the
    anchor, as increasing parameters t in [0, 1] of the segment start + t (end - start);
    ``piece_reach`` (G, N_PIECES): the reach of each piece (the platform side keeps its whole
    ``reach``). Kind -1: fixed to the base.
    """

    kind: np.ndarray  # (G,) int
    leg: np.ndarray  # (G,) int
    reach: np.ndarray  # (G,) m
    h_radius: np.ndarray  # (3,) m, |H_i - F_i|
    piece_reach: np.ndarray  # (G, N_PIECES) m
    piece_cuts: np.ndarray  # (G, N_PIECES + 1)


def anchor_bounds(model: pin.Model, cyl: CylinderSet) -> AnchorBounds:
    """:class:`AnchorBounds` of the cylinders of the robot's opened tree (joint names
    ``leg{i}_theta1|theta2|elbow|theta3|knee`` and the free-flyer platform)."""
    root = [j for j in range(1, model.njoints) if model.joints[j].shortname() == "JointModelFreeFlyer"]
    if len(root) != 1:
        raise NotImplementedError("expected one free-flyer platform joint")
    kind = np.zeros(len(cyl.names), dtype=int)
    leg = np.full(len(cyl.names), -1, dtype=int)
    reach = np.zeros(len(cyl.names))
    piece_reach = np.zeros((len(cyl.names), N_PIECES))
    piece_cuts = np.tile(np.asarray(PIECE_CUTS), (len(cyl.names), 1))
    h_radius = np.zeros(3)
    for i in range(3):
        h_radius[i] = float(np.linalg.norm(model.jointPlacements[model.getJointId(f"leg{i + 1}_knee")].translation))
    by_joint = {}
    for i in range(3):
        for jn, k in (("theta1", "link1"), ("theta2", "link2"), ("theta3", "link6"), ("elbow", "link3"), ("knee", "link5")):
            by_joint[model.getJointId(f"leg{i + 1}_{jn}")] = (BODY_KINDS.index(k), i)
    for g in range(len(cyl.names)):
        j = int(cyl.joint[g])
        ends = cyl.t_local[g] + np.outer([-1.0, 1.0], cyl.half_length[g] * cyl.R_local[g][:, 2])
        chain = []
        jj = j
        while jj > 0:
            chain.append(jj)
            jj = model.parents[jj]
        if j in by_joint:
            kind[g], leg[g] = by_joint[j]
            if BODY_KINDS[kind[g]] == "link3":
                f = model.frames[model.getFrameId(f"leg{leg[g] + 1}_S_on_link3")]
                if f.parentJoint != j:
                    raise NotImplementedError("S_i frame not on link i3")
                anchor = f.placement.translation
            elif BODY_KINDS[kind[g]] == "link1":
                anchor = np.zeros(3)  # the theta1 joint origin, on e_i1
            else:
                anchor = np.zeros(3)  # joint origin: F_i (theta2, theta3) or H_i (knee)
            reach[g] = float(np.max(np.linalg.norm(ends - anchor, axis=1)))
            if np.linalg.norm(ends[1] - anchor) < np.linalg.norm(ends[0] - anchor):
                piece_cuts[g] = 1.0 - piece_cuts[g][::-1]
            # the farthest point of a segment from a point is one of its ends
            dist = np.linalg.norm(ends[0] + np.outer(piece_cuts[g], ends[1] - ends[0]) - anchor, axis=1)
            piece_reach[g] = np.maximum(dist[:-1], dist[1:])
        elif root[0] in chain:
            kind[g] = BODY_KINDS.index("platform")
            # distance to the platform origin along the chain (triangle inequality: the beta and
            # jaw joints in between are held along a ray but their angles are arbitrary)
            below = chain[: chain.index(root[0])]
            reach[g] = float(np.max(np.linalg.norm(ends, axis=1))) + sum(float(np.linalg.norm(model.jointPlacements[jj].translation)) for jj in below)
            piece_reach[g] = reach[g]
        elif j == 0:
            kind[g] = -1  # fixed to the base
        else:
            raise NotImplementedError(f"cylinder {cyl.names[g]} on joint {model.names[j]}: no speed bound")
    return AnchorBounds(kind, leg, reach, h_radius, piece_reach, piece_cuts)


@dataclass(frozen=True)
class AnchorBalls:
    """Per cylinder g a ball that holds the whole cylinder whatever the joint angles: about a
    point fixed in the world (``fixed``: links i1, i2, i6 about their joint origins on e_i1 or
    at F_i, link i5 about F_i with radius |H_i - F_i| + its reach, the bodies fixed to the
    base about their centres) or about the platform origin (``platform``: the platform side),
    of radius ``radius`` (m: the reach plus the cylinder's radius). Two balls farther apart than
    the safety distance prove a pair clear without evaluating it (the march's pair proofs)."""

    fixed: np.ndarray  # (G,) bool
    platform: np.ndarray  # (G,) bool
    centre: np.ndarray  # (G, 3) m, the fixed balls' centres (0 elsewhere)
    radius: np.ndarray  # (G,) m


def anchor_balls(model: pin.Model, cyl: CylinderSet, an: AnchorBounds, seed: int = 0) -> AnchorBalls:
    """:class:`AnchorBalls` of the robot's cylinders; a ball's centre counts as fixed only where
    the forward kinematics at two random configurations puts it at the same point (to 1e-9 m),
    so a joint origin off its parent's axis is never taken for a fixed point."""
    G = len(cyl.names)
    fixed = np.zeros(G, dtype=bool)
    centre = np.zeros((G, 3))
    radius = an.reach + cyl.radius
    root = [j for j in range(1, model.njoints) if model.joints[j].shortname() == "JointModelFreeFlyer"][0]
    plat = an.kind == BODY_KINDS.index("platform")
    if not (model.parents[root] == 0 and np.allclose(model.jointPlacements[root].homogeneous, np.eye(4))):
        plat = np.zeros(G, dtype=bool)
    rng = np.random.default_rng(seed)
    data = model.createData()
    seen = []
    for _ in range(2):
        pin.forwardKinematics(model, data, _random_q(model, rng))
        seen.append([data.oMi[j].translation.copy() for j in range(model.njoints)])
    for g in range(G):
        k = int(an.kind[g])
        j = int(cyl.joint[g])
        if k < 0:
            c0 = c1 = cyl.t_local[g]
            radius[g] = float(np.hypot(cyl.half_length[g], cyl.radius[g]))
        elif BODY_KINDS[k] in ("link1", "link2", "link6"):
            c0, c1 = seen[0][j], seen[1][j]
        elif BODY_KINDS[k] == "link5":
            jp = int(model.parents[j])
            c0, c1 = seen[0][jp], seen[1][jp]
            radius[g] = an.h_radius[an.leg[g]] + an.reach[g] + cyl.radius[g]
        else:
            continue
        if np.allclose(c0, c1, rtol=0.0, atol=1e-9):
            fixed[g] = True
            centre[g] = c0
    return AnchorBalls(fixed, plat, centre, radius)


def _random_q(model: pin.Model, rng: np.random.Generator) -> np.ndarray:
    """A configuration with every revolute angle uniform in (-pi, pi) and a random platform pose."""
    q = pin.neutral(model)
    for j in range(1, model.njoints):
        jm = model.joints[j]
        if jm.shortname() == "JointModelFreeFlyer":
            q[jm.idx_q : jm.idx_q + 3] = rng.uniform(-0.5, 0.5, 3)
            quat = rng.normal(size=4)
            q[jm.idx_q + 3 : jm.idx_q + 7] = quat / np.linalg.norm(quat)
        elif jm.nq == 1:
            q[jm.idx_q] = rng.uniform(-np.pi, np.pi)
        elif jm.nq == 2:  # unbounded revolute (cos, sin)
            a = rng.uniform(-np.pi, np.pi)
            q[jm.idx_q : jm.idx_q + 2] = (np.cos(a), np.sin(a))
    return q


_ANCHORS: WeakKeyDictionary = WeakKeyDictionary()
_BALLS: WeakKeyDictionary = WeakKeyDictionary()


def checker_anchors(checker: FeasibilityChecker) -> AnchorBounds:
    """:func:`anchor_bounds` of a feasibility checker's cylinders, computed once per checker."""
    an = _ANCHORS.get(checker)
    if an is None:
        an = _ANCHORS[checker] = anchor_bounds(checker.robot.model, checker.collisions.cyl)
    return an


def checker_balls(checker: FeasibilityChecker) -> AnchorBalls:
    """:func:`anchor_balls` of a feasibility checker's cylinders, computed once per checker."""
    b = _BALLS.get(checker)
    if b is None:
        b = _BALLS[checker] = anchor_balls(checker.robot.model, checker.collisions.cyl, checker_anchors(checker))
    return b
