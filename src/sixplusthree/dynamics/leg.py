"""The paper's leg model (Section X-A, eqs. 41-42): one R(RR-RRR) leg with its five-bar closed.

For leg i the dynamics in its three actuated coordinates theta_i = (theta_i1, theta_i2, theta_i3)
are M_i(theta_i) theta_i'' + c_i(theta_i', theta_i) + tau_gi(theta_i) = tau_i (eq. 41), with
1/3 of the end-effector mass (platform, links i4, gripper: every body that hangs on the floating
platform joint) as a point mass at S_i, "to approximate the dynamic effect of the end-effector",
and the rotor inertias as the armature of the three actuated joints. Eq. (42) drops c_i.

Implementation: a five-joint Pinocchio model of the leg is built once from the robot's model
(theta1, theta2, elbow, theta3, knee, with the same joint placements, body inertias (motors i2,
i3 and counterweights merged into their links by the URDF parser) and armature), plus the point
mass on link i3 at S_i. The five-bar closure is solved in closed form in its plane:
with phi3 = theta2 + q_elbow (link i3) and phi5 = theta3 + q_knee (link i5), the loop
l2 u(theta2) - l7 u(phi3) = l6 u(theta3) + l5 u(phi5), u(a) = (cos a, sin a), gives phi3 by a
circle intersection in the branch of the working mode ``p`` (nearest phi3 = theta3 + pi, the
parallelogram), its derivative gives q' = G_i theta_i' (5 x 3) and its second derivative the
bias acceleration G_i' theta_i'. Then M_i = G_i^T M G_i (crba), tau_gi = G_i^T g and
c_i = G_i^T (rnea(q, G_i theta', G_i' theta') - g).

Per-leg geometry: leg i's five-bar is closed with leg i's own lengths l2, l5, l6, l7
(:attr:`sixplusthree.geometry.RobotGeometry.legs`), and its joint placements are those of the
robot's model, which is built from the same per-leg set: a calibrated set's leg model is its
calibrated legs'. Without per-leg corrections every leg has the nominal lengths.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ..errors import AssemblyError
from .gravity import set_model_gravity

if TYPE_CHECKING:
    from ..model.loading import Robot

LEG_JOINTS = ("theta1", "theta2", "elbow", "theta3", "knee")


@dataclass(frozen=True)
class LegTerms:
    """Eq. (41) of one leg: M (3, 3) kg m^2, c (3,) N m, tau_g (3,) N m."""

    M: np.ndarray
    c: np.ndarray
    tau_g: np.ndarray


def end_effector_mass(robot: Robot) -> float:
    """Mass (kg) of every body in the subtree of the floating platform joint: platform, links
    i4, gripper cranks and jaws."""
    model = robot.model
    return float(sum(model.inertias[j].mass for j in range(1, model.njoints) if _in_subtree(model, j, robot.root_joint)))


def _in_subtree(model: pin.Model, j: int, root: int) -> bool:
    while j > 0:
        if j == root:
            return True
        j = model.parents[j]
    return False


def build_leg_model(robot: Robot, leg: int, point_mass: float | None = None) -> pin.Model:
    """The five-joint Pinocchio model of leg ``leg`` (0, 1, 2) of the robot, with
    ``point_mass`` (kg; default 1/3 of :func:`end_effector_mass`) at S_i on link i3 and the
    frames ``S`` (on link i3) and ``G3``, ``G5`` (the five-bar cut on links i3 and i5)."""
    src = robot.model
    lm = pin.Model()
    lm.name = f"leg{leg + 1}"
    new_id = {0: 0}
    for name in LEG_JOINTS:
        jid = src.getJointId(f"leg{leg + 1}_{name}")
        parent = new_id[src.parents[jid]]
        nj = lm.addJoint(parent, src.joints[jid], src.jointPlacements[jid], f"leg{leg + 1}_{name}")
        lm.appendBodyToJoint(nj, src.inertias[jid], pin.SE3.Identity())
        lm.addJointFrame(nj)
        new_id[jid] = nj
        lm.armature[lm.joints[nj].idx_v] = src.armature[src.joints[jid].idx_v]
    for fname, local in (("S", "S_on_link3"), ("G3", "G_on_link3"), ("G5", "G_on_link5")):
        f = src.frames[src.getFrameId(f"leg{leg + 1}_{local}")]
        lm.addFrame(pin.Frame(fname, new_id[f.parentJoint], f.placement, pin.FrameType.OP_FRAME))
    m = end_effector_mass(robot) / 3.0 if point_mass is None else float(point_mass)
    s = lm.frames[lm.getFrameId("S")]
    lm.appendBodyToJoint(s.parentJoint, pin.Inertia(m, s.placement.translation, np.zeros((3, 3))), pin.SE3.Identity())
    lm.gravity = robot.model.gravity
    return lm


class LegModel:
    """The paper's leg model (eqs. 41-42) of the three legs, with its own preallocated data.

    ``evaluate(leg, theta, theta_dot=None)`` -> :class:`LegTerms` (c = 0 without theta_dot).
    ``point_mass`` overrides the point mass at S_i (kg; default 1/3 of the end-effector mass).
    """

    def __init__(self, robot: Robot, mounting: str = "upright", point_mass: float | None = None):
        L = robot.geometry.legs
        # per leg (3 floats each, m): the five-bar lengths of leg i are self.l2[i], ...
        self.l2, self.l5, self.l6, self.l7 = (tuple(float(v) for v in a) for a in (L.l2, L.l5, L.l6, L.l7))
        self.models = [build_leg_model(robot, i, point_mass) for i in range(3)]
        for lm in self.models:
            set_model_gravity(lm, mounting)
        self.datas = [lm.createData() for lm in self.models]
        self.point_mass = end_effector_mass(robot) / 3.0 if point_mass is None else float(point_mass)
        self._q = np.zeros(5)
        self._v = np.zeros(5)
        self._a = np.zeros(5)
        self._G = np.zeros((5, 3))
        self._G[0, 0] = self._G[1, 1] = self._G[3, 2] = 1.0
        self._zero3 = np.zeros(3)

    def passive(self, theta: np.ndarray, leg: int = 0) -> tuple[float, float]:
        """(q_elbow, q_knee) rad of the working five-bar assembly (branch ``p``) of leg ``leg``
        (0, 1, 2) for theta_i."""
        t2, t3 = float(theta[1]), float(theta[2])
        phi3, phi5 = self._close(t2, t3, leg)
        return phi3 - t2, phi5 - t3

    def _close(self, t2: float, t3: float, leg: int) -> tuple[float, float]:
        l2, l5, l6, l7 = self.l2[leg], self.l5[leg], self.l6[leg], self.l7[leg]
        dx = l2 * math.cos(t2) - l6 * math.cos(t3)
        dy = l2 * math.sin(t2) - l6 * math.sin(t3)
        d = math.hypot(dx, dy)
        k = (d * d + l7 * l7 - l5 * l5) / (2.0 * l7 * d) if d > 0.0 else 2.0
        if not -1.0 <= k <= 1.0:
            raise AssemblyError(f"the five-bar cannot close for theta2 = {t2:.6g}, theta3 = {t3:.6g} rad")
        a = math.atan2(dy, dx)
        w = math.acos(k)
        ref = t3 + math.pi
        c1, c2 = a + w, a - w
        phi3 = c1 if abs(math.remainder(c1 - ref, 2 * math.pi)) <= abs(math.remainder(c2 - ref, 2 * math.pi)) else c2
        gx = dx - l7 * math.cos(phi3)
        gy = dy - l7 * math.sin(phi3)
        phi5 = math.atan2(gy, gx)
        # keep phi3, phi5 near the actuated angles (joint values, not wrapped to (-pi, pi])
        phi3 = t3 + math.pi + math.remainder(phi3 - t3 - math.pi, 2 * math.pi)
        phi5 = t2 + math.remainder(phi5 - t2, 2 * math.pi)
        return phi3, phi5

    def configuration(self, theta: np.ndarray, leg: int = 0) -> np.ndarray:
        """(5,) configuration (theta1, theta2, q_elbow, theta3, q_knee) of leg ``leg``'s model."""
        qe, qk = self.passive(theta, leg)
        return np.array([theta[0], theta[1], qe, theta[2], qk])

    def evaluate(self, leg: int, theta: np.ndarray, theta_dot: np.ndarray | None = None) -> LegTerms:
        """M_i (3, 3), c_i (3,) and tau_gi (3,) of leg ``leg`` (0, 1, 2) at theta_i (rad) and
        theta_i' (rad/s; None: c = 0), eqs. (41)-(42)."""
        lm, ld = self.models[leg], self.datas[leg]
        t2, t3 = float(theta[1]), float(theta[2])
        phi3, phi5 = self._close(t2, t3, leg)
        l2, l5, l6, l7 = self.l2[leg], self.l5[leg], self.l6[leg], self.l7[leg]
        s2, c2, s3, c3 = math.sin(t2), math.cos(t2), math.sin(t3), math.cos(t3)
        s7, c7, s5, c5 = math.sin(phi3), math.cos(phi3), math.sin(phi5), math.cos(phi5)
        # A [phi3'; phi5'] = r, A = [-l7 n(phi3), -l5 n(phi5)], n(a) = (-sin a, cos a)
        a11, a12, a21, a22 = l7 * s7, l5 * s5, -l7 * c7, -l5 * c5
        det = a11 * a22 - a12 * a21
        if abs(det) < 1e-12:
            raise AssemblyError("the five-bar is singular (links i5 and i7 aligned)")
        i11, i12, i21, i22 = a22 / det, -a12 / det, -a21 / det, a11 / det
        # r = l6 theta3' n(theta3) - l2 theta2' n(theta2): columns for theta2', theta3'
        r2x, r2y = l2 * s2, -l2 * c2
        r3x, r3y = -l6 * s3, l6 * c3
        d32, d33 = i11 * r2x + i12 * r2y, i11 * r3x + i12 * r3y
        d52, d53 = i21 * r2x + i22 * r2y, i21 * r3x + i22 * r3y
        q, G = self._q, self._G
        q[0], q[1], q[2], q[3], q[4] = theta[0], t2, phi3 - t2, t3, phi5 - t3
        G[2, 1], G[2, 2] = d32 - 1.0, d33
        G[4, 1], G[4, 2] = d52, d53 - 1.0
        M5 = pin.crba(lm, ld, q)
        g5 = pin.computeGeneralizedGravity(lm, ld, q)
        GT = G.T
        M = GT @ M5 @ G
        tau_g = GT @ g5
        if theta_dot is None:
            return LegTerms(M, self._zero3.copy(), tau_g)
        w2, w3 = float(theta_dot[1]), float(theta_dot[2])
        p3 = d32 * w2 + d33 * w3
        p5 = d52 * w2 + d53 * w3
        # bias: A [phi3''; phi5''] = l2 w2^2 u2 - l7 p3^2 u7 - l6 w3^2 u3 - l5 p5^2 u5
        bx = l2 * w2 * w2 * c2 - l7 * p3 * p3 * c7 - l6 * w3 * w3 * c3 - l5 * p5 * p5 * c5
        by = l2 * w2 * w2 * s2 - l7 * p3 * p3 * s7 - l6 * w3 * w3 * s3 - l5 * p5 * p5 * s5
        v, a = self._v, self._a
        v[0], v[1], v[2], v[3], v[4] = theta_dot[0], w2, p3 - w2, w3, p5 - w3
        a[2] = i11 * bx + i12 * by
        a[4] = i21 * bx + i22 * by
        c = GT @ (pin.rnea(lm, ld, q, v, a) - g5)
        return LegTerms(M, c, tau_g)

    def jacobian(self, leg: int, theta: np.ndarray) -> np.ndarray:
        """G_i (5 x 3): q' of the leg model = G_i theta_i' (a copy)."""
        self.evaluate(leg, theta)
        return self._G.copy()
