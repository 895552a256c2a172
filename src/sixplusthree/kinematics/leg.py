"""Closed-form position kinematics of one R(RR-RRR) leg (Appendix B), vectorised over batches.

Inverse: S_i position r -> (theta1, theta2, q_elbow, theta3, q_knee) for every branch. A branch
label ``t/e/f`` (e.g. ``+/outer/p``) has three parts:

* ``e``, the elbow (the joint between links i2 and i3), says where the elbow is: ``outer`` when it
  lies on the same side of the line F_i S_i as the first actuator's axis e_i1 continued beyond
  F_i (e_i1 leans outwards, so this is the side away from the central column), ``inner`` on the
  other side. These are the two solutions of the planar 2R part.
* ``f``, the five-bar assembly: ``p`` the root of (B.10)/(B.14) that makes the paper's
  300/150/300/150 mm loop a parallelogram (theta3 = theta2 + q_elbow + pi), ``x`` the crossed one.
* ``t``, how motor i1 reaches it: ``+`` with the five-bar plane normal u_i towards S_i, ``-`` with
  theta_i1 + pi (u_i away from S_i) and the five-bar angles mirrored (theta_i2, q_elbow,
  theta_i3, q_knee -> their negatives). **``+/e/f`` and ``-/e/f`` put every joint of the leg at
  the same points** (F_i, the elbow, S_i, the five-bar joints); only link i1, with the motors
  i2 and i3 on it, is turned by pi about e_i1. So 8 labels give 4 distinct sets of joint points.
  (With a five-bar axis leaning towards e_i1 or S_i off the five-bar plane, per-leg ``e2_tilt``
  / ``S_offset``, ``-`` is the other root of the closed form a cos(theta_i1) + b sin(theta_i1) = c
  and its joint points differ from those of ``+`` by about that deviation.)

The prototype's working mode (default) is ``("+", "outer", "p")``. Arrays: r has shape (..., 3, 3)
(batch, leg, xyz); outputs have shape (..., 3) per joint.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..geometry import RobotGeometry, cross, dot
from ..orientation import wrap_angle as _wrap

THETA1_BRANCHES = ("+", "-")
ELBOW_BRANCHES = ("outer", "inner")
FIVEBAR_BRANCHES = ("p", "x")
DEFAULT_BRANCH = ("+", "outer", "p")

# Failure codes, per leg and pose (0 = reachable).
OK = 0
TYPE_I = 1  # S_i on the first actuated axis (w_i11 = 0): theta1 undefined
OUT_OF_REACH = 2  # S_i outside the annulus reachable by links i2, i3
FIVEBAR_OPEN = 3  # the five-bar cannot close for this S_i
REASONS = {
    OK: "reachable",
    TYPE_I: "type I configuration: S_i lies on the axis of the first actuator (w_i11 = 0)",
    OUT_OF_REACH: "S_i is out of reach of links i2 and i3",
    FIVEBAR_OPEN: "the five-bar cannot close for this position of S_i",
}


@dataclass(frozen=True)
class LegSolution:
    """Joint angles of the three legs for one branch (each array (..., 3), rad)."""

    theta1: np.ndarray
    theta2: np.ndarray
    q_elbow: np.ndarray
    theta3: np.ndarray
    q_knee: np.ndarray
    status: np.ndarray  # int codes, (..., 3)

    @property
    def actuated(self) -> np.ndarray:
        """(..., 3, 3): per leg (theta1, theta2, theta3)."""
        return np.stack([self.theta1, self.theta2, self.theta3], axis=-1)

    @property
    def ok(self) -> np.ndarray:
        """Per pose and leg: True where the leg is closable (``status == OK``)."""
        return self.status == OK




def canonical_branch(branch) -> tuple[str, str, str]:
    """The label tuple of a branch given as a tuple or a string "+/outer/p"; InputError for
    anything else, naming the allowed labels."""
    b = tuple(branch.split("/")) if isinstance(branch, str) else tuple(branch)
    if len(b) != 3 or b[0] not in THETA1_BRANCHES or b[1] not in ELBOW_BRANCHES or b[2] not in FIVEBAR_BRANCHES:
        raise InputError(f"unknown branch {branch!r}; allowed: {THETA1_BRANCHES} x {ELBOW_BRANCHES} x {FIVEBAR_BRANCHES}")
    return b


def elbow_sign(branch) -> float:
    """The sign of q_elbow (+1 or -1) of a branch: ``outer`` is q_elbow > 0 in theta_i1 branch ``+``
    and q_elbow < 0 in branch ``-`` (where u_i points away from S_i)."""
    t, e, _ = canonical_branch(branch)
    return 1.0 if (e == "outer") == (t == "+") else -1.0


def same_points(branch) -> tuple[str, str, str]:
    """The other label whose joint points are the same (theta_i1 + pi, mirrored five-bar angles)."""
    t, e, f = canonical_branch(branch)
    return ("-" if t == "+" else "+", e, f)


def leg_inverse(geom: RobotGeometry, r: np.ndarray, branch=DEFAULT_BRANCH, eps: float = 1e-12) -> LegSolution:
    """Closed-form leg inverse kinematics (Appendix B) for one branch, vectorised."""
    b1, be, b5 = canonical_branch(branch)
    r = np.asarray(r, dtype=float)
    w = r - geom.F
    x = dot(w, geom.e1)
    w_perp = w - x[..., None] * geom.e1
    rho = np.linalg.norm(w_perp, axis=-1)
    status = np.where(rho < eps, TYPE_I, OK)
    # theta1 turns u_0 about e1 onto +-w_perp/|w_perp|
    sgn = 1.0 if b1 == "+" else -1.0
    target = sgn * w_perp
    theta1 = np.arctan2(dot(cross(geom.u_0, target), geom.e1), dot(geom.u_0, target))
    y = sgn * rho  # coordinate along u(theta1)
    if not geom.planar_legs:
        # e_i2 tilted by g towards e_i1, S_i at h along e_i2: w . e_i2(theta1) = h, the closed form
        # a cos(theta1) + b sin(theta1) = c; from the in-plane root above, theta1 + delta with
        # sin(delta) = sgn (sin(g) x - h) / (cos(g) rho), u_i still on the +-S_i side; then the
        # in-plane coordinates along a_i = cos(g) e_i1 - sin(g) e_i2' and u_i
        cg, sg, h = np.cos(geom.e2_tilt), np.sin(geom.e2_tilt), geom.S_offset
        sd = sgn * (sg * x - h) / (cg * np.where(rho < eps, 1.0, rho))
        status = np.where((status == OK) & (np.abs(sd) > 1.0), OUT_OF_REACH, status)
        sd = np.clip(sd, -1.0, 1.0)
        cd = np.sqrt(1.0 - sd * sd)
        theta1 = theta1 + np.arcsin(sd)
        x, y = cg * x + sg * sgn * rho * sd, y * cd
    # planar 2R: F -> E (l2) -> S (l3)
    L = geom.legs
    l2, l3 = L.l2, L.l3
    c_e = (x * x + y * y - l2 * l2 - l3 * l3) / (2.0 * l2 * l3)
    status = np.where((status == OK) & (np.abs(c_e) > 1.0), OUT_OF_REACH, status)
    # q_e > 0 puts the elbow on the e1 side of F -> S when u points towards S (module doc)
    q_e = np.arccos(np.clip(c_e, -1.0, 1.0)) * elbow_sign((b1, be, b5))
    theta2 = np.arctan2(y, x) - np.arctan2(l3 * np.sin(q_e), l2 + l3 * np.cos(q_e))
    phi3 = theta2 + q_e  # direction of link i3
    # five-bar: v = s2 + s7 (F -> G), find link i6 angle with |v - s6| = l5 (B.10)
    vx = l2 * np.cos(theta2) - L.l7 * np.cos(phi3)
    vy = l2 * np.sin(theta2) - L.l7 * np.sin(phi3)
    Gc = 2.0 * L.l6 * vx
    Hc = 2.0 * L.l6 * vy
    Ic = L.l5**2 - L.l6**2 - (vx * vx + vy * vy)
    amp = np.hypot(Gc, Hc)
    ratio = np.where(amp > eps, -Ic / np.where(amp > eps, amp, 1.0), 2.0)
    status = np.where((status == OK) & (np.abs(ratio) > 1.0), FIVEBAR_OPEN, status)
    base = np.arctan2(Hc, Gc)
    delta = np.arccos(np.clip(ratio, -1.0, 1.0))
    # The parallelogram root is the one for which s6 is parallel to s7 when l6 = l7, l5 = l2.
    cand_a = base + delta
    cand_b = base - delta
    s7_dir = phi3 + np.pi
    dist_a = np.abs(_wrap(cand_a - s7_dir))
    dist_b = np.abs(_wrap(cand_b - s7_dir))
    p_root = np.where(dist_a <= dist_b, cand_a, cand_b)
    x_root = np.where(dist_a <= dist_b, cand_b, cand_a)
    theta3 = p_root if b5 == "p" else x_root
    # link i5 direction from H to G
    gx = vx - L.l6 * np.cos(theta3)
    gy = vy - L.l6 * np.sin(theta3)
    q_k = np.arctan2(gy, gx) - theta3
    return LegSolution(
        theta1=_wrap(theta1),
        theta2=_wrap(theta2),
        q_elbow=q_e,
        theta3=_wrap(theta3),
        q_knee=_wrap(q_k),
        status=status,
    )


def all_branches() -> list[tuple[str, str, str]]:
    """The 8 branches of a leg's IK (Appendix B) as (theta1, elbow, five-bar) label triples, the
    default (working) branch first."""
    return [(a, b, c) for a in THETA1_BRANCHES for b in ELBOW_BRANCHES for c in FIVEBAR_BRANCHES]
