"""Velocity kinematics J t = K thetadot (eq. 30) evaluated from a pose or a tree configuration.

The matrices themselves are in :mod:`.jacobians` (J_i, W_i eqs. 10-13, M_i eq. 16, J eq. 31,
K eq. 32); this module feeds them: from a pose (p m, Q, beta rad) through the closed-form IK, from
the joint angles, or from a Pinocchio tree configuration q. t = [pdot (m/s); omega (rad/s)] with
omega in base axes; thetadot in paper order (leg 1 theta1..3, leg 2, leg 3), rad/s.
Shapes: J (N, 6, 6), K (N, 6, 9), M (N, 3 legs, 3, 3).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import UnreachablePoseError
from ..geometry import RobotGeometry
from .inverse import JOINTS, as_pose_batch, solve_batch
from .jacobians import actuation_jacobian, leg_jacobians, leg_vectors, platform_jacobian
from .leg import DEFAULT_BRANCH, OK, REASONS


@dataclass(frozen=True)
class VelocityJacobians:
    """J (N, 6, 6), K (N, 6, 9); per leg J_i, W_i, M_i (N, 3, 3, 3) and S_i (N, 3, 3) m."""

    J: np.ndarray
    K: np.ndarray
    Ji: np.ndarray
    Wi: np.ndarray
    M: np.ndarray
    r: np.ndarray

    def twist(self, thetadot: np.ndarray) -> np.ndarray:
        """Platform twist t = J^-1 K thetadot (N, 6) for motor rates (N, 9) or (9,) rad/s."""
        qd = np.broadcast_to(np.asarray(thetadot, dtype=float), self.K.shape[:-2] + (9,))
        return np.linalg.solve(self.J, np.einsum("...ij,...j->...i", self.K, qd)[..., None])[..., 0]

    def twist_map(self) -> np.ndarray:
        """J^-1 K (N, 6, 9): thetadot -> t."""
        return np.linalg.solve(self.J, self.K)


def jacobians_from_joints(geom: RobotGeometry, position, rotation, joints: dict) -> VelocityJacobians:
    """J, K from the platform pose (p (N, 3) m, Q (N, 3, 3)) and the five leg joint angles
    (``joints``: theta1, theta2, q_elbow, theta3, q_knee, each (N, 3) rad)."""
    p = np.asarray(position, dtype=float)
    Q = np.asarray(rotation, dtype=float)
    lv = leg_vectors(geom, *(joints[j] for j in JOINTS))
    Ji, Wi = leg_jacobians(geom, lv)
    M = np.linalg.solve(Ji, Wi)  # eq. (16)
    axes = None if geom.planar_platform else geom.platform_axes
    return VelocityJacobians(
        J=platform_jacobian(p, Q, geom.d, lv.r, axes), K=actuation_jacobian(p, Q, geom.d, lv.r, M, axes),
        Ji=Ji, Wi=Wi, M=M, r=lv.r
    )


def jacobians_at_pose(geom: RobotGeometry, position, rotation, beta, branch=DEFAULT_BRANCH) -> VelocityJacobians:
    """J, K at poses (N) through the closed-form IK in ``branch``; UnreachablePoseError if a leg
    has no solution."""
    p, Q, b, _ = as_pose_batch(position, rotation, beta)
    sol = solve_batch(geom, p, Q, b, branch)
    if not np.all(sol.ok):
        k = int(np.argmin(sol.ok))
        leg = int(np.argmax(sol.status[k] != OK)) + 1
        reason = REASONS[int(sol.status[k, leg - 1])]
        raise UnreachablePoseError(f"pose {k} unreachable: leg {leg}: {reason}", leg=leg, reason=reason)
    return jacobians_from_joints(geom, p, Q, {j: getattr(sol, j) for j in JOINTS})


class FastJacobians:
    """J (6, 6) and K (6, 9) of one configuration on Python floats (~35 us), for control loops.

    The five-bar lies in the plane spanned by e_i1 and u_i, and e_i2 x d(a) = d(a + pi/2) for the
    in-plane unit vector d(a) = cos(a) e_i1 + sin(a) u_i; so eqs. (11)-(13) reduce to
    w_i11 = (r_i - s_i1) . u_i, w_i22 = l2 l3 sin(q_e), w_i32 = -(1 + l7/l3) l2 l5 sin(theta3 + q_k - theta2),
    w_i33 = l5 l6 sin(q_k), and the inverse (A.25)-(A.26) has the columns e_i2,
    -rho_i l5 d(theta3 + q_k + pi/2), -rho_i (l3^2 / l7) d(theta2 + q_e + pi/2) with
    1 / rho_i = l3 l5 sin(theta3 + q_k - theta2 - q_e). Same results as
    :func:`jacobians_from_joints` (tested).
    """

    def __init__(self, geom: RobotGeometry):
        # out-of-plane per-leg deviations (geometry module doc) break the reductions above: such
        # a robot takes the numpy route (jacobians_from_joints), the same matrices
        self._geom = geom
        self.exact_route = not (geom.planar_legs and geom.planar_platform)
        self.F = [tuple(map(float, v)) for v in geom.F]
        self.e1 = [tuple(map(float, v)) for v in geom.e1]
        self.u0 = [tuple(map(float, v)) for v in geom.u_0]
        self.e20 = [tuple(map(float, v)) for v in geom.e2_0]
        self.d = [tuple(map(float, v)) for v in geom.d]
        L = geom.legs
        self.lengths = [tuple(float(getattr(L, k)[i]) for k in ("l2", "l3", "l5", "l6", "l7")) for i in range(3)]

    def evaluate(self, position, rotation, theta1, theta2, q_elbow, theta3, q_knee):
        """(J, K) for p (3,) m, Q (3, 3) and the leg joint angles (each a length-3 sequence, rad)."""
        import math

        if self.exact_route:
            joints = {j: np.asarray(v, dtype=float)[None] for j, v in zip(JOINTS, (theta1, theta2, q_elbow, theta3, q_knee),
                                                                            strict=True)}
            vj = jacobians_from_joints(self._geom, np.asarray(position, dtype=float)[None],
                                       np.asarray(rotation, dtype=float)[None], joints)
            return vj.J[0], vj.K[0]

        cos, sin = math.cos, math.sin
        p = position.tolist() if hasattr(position, "tolist") else list(position)
        Q = rotation.tolist() if hasattr(rotation, "tolist") else rotation
        args = [a.tolist() if hasattr(a, "tolist") else a for a in (theta1, theta2, q_elbow, theta3, q_knee)]
        nx, ny, nz = Q[0][2], Q[1][2], Q[2][2]
        Jrows, Krows = [], []
        q00, q01, q02 = Q[0]
        q10, q11, q12 = Q[1]
        q20, q21, q22 = Q[2]
        px, py, pz = p
        for i in range(3):
            t1, t2, qe, t3, qk = args[0][i], args[1][i], args[2][i], args[3][i], args[4][i]
            l2, l3, l5, l6, l7 = self.lengths[i]
            k = l7 / l3
            (e1x, e1y, e1z), (u0x, u0y, u0z), (f0x, f0y, f0z) = self.e1[i], self.u0[i], self.e20[i]
            Fx, Fy, Fz = self.F[i]
            dx, dy, dz = self.d[i]
            c1, s1 = cos(t1), sin(t1)
            e2x, e2y, e2z = c1 * f0x - s1 * u0x, c1 * f0y - s1 * u0y, c1 * f0z - s1 * u0z
            ux, uy, uz = c1 * u0x + s1 * f0x, c1 * u0y + s1 * f0y, c1 * u0z + s1 * f0z
            a3, a5 = t2 + qe, t3 + qk
            ca3, sa3, ca5, sa5 = cos(a3), sin(a3), cos(a5), sin(a5)
            # S_i in the plane: r - F = l2 d(t2) + l3 d(t2 + qe)
            x = l2 * cos(t2) + l3 * ca3
            y = l2 * sin(t2) + l3 * sa3
            rx, ry, rz = Fx + x * e1x + y * ux, Fy + x * e1y + y * uy, Fz + x * e1z + y * uz
            w11, w22 = y, l2 * l3 * sin(qe)
            w32 = -(1.0 + k) * l2 * l5 * sin(a5 - t2)
            w33 = l5 * l6 * sin(qk)
            rho = 1.0 / (l3 * l5 * sin(a5 - a3))
            # columns 2 and 3 of J_i^-1 (A.25): -rho l5 d(a5 + pi/2), -rho l3^2/l7 d(a3 + pi/2)
            f2, f3 = rho * l5, rho * l3 / k
            c2x, c2y, c2z = f2 * (sa5 * e1x - ca5 * ux), f2 * (sa5 * e1y - ca5 * uy), f2 * (sa5 * e1z - ca5 * uz)
            c3x, c3y, c3z = f3 * (sa3 * e1x - ca3 * ux), f3 * (sa3 * e1y - ca3 * uy), f3 * (sa3 * e1z - ca3 * uz)
            # M_i columns: w11 e2, w22 c2 + w32 c3, w33 c3
            m1x, m1y, m1z = w22 * c2x + w32 * c3x, w22 * c2y + w32 * c3y, w22 * c2z + w32 * c3z
            Qdx = q00 * dx + q01 * dy + q02 * dz
            Qdy = q10 * dx + q11 * dy + q12 * dz
            Qdz = q20 * dx + q21 * dy + q22 * dz
            sx, sy, sz = px + Qdx - rx, py + Qdy - ry, pz + Qdz - rz  # s_i4, eq. (4)
            cx, cy, cz = rx - px, ry - py, rz - pz  # c_i, eq. (25)
            Jrows.append([sx, sy, sz, Qdy * sz - Qdz * sy, Qdz * sx - Qdx * sz, Qdx * sy - Qdy * sx])
            Jrows.append([nx, ny, nz, cy * nz - cz * ny, cz * nx - cx * nz, cx * ny - cy * nx])
            ka = [w11 * (sx * e2x + sy * e2y + sz * e2z), sx * m1x + sy * m1y + sz * m1z,
                  w33 * (sx * c3x + sy * c3y + sz * c3z)]
            kb = [w11 * (nx * e2x + ny * e2y + nz * e2z), nx * m1x + ny * m1y + nz * m1z,
                  w33 * (nx * c3x + ny * c3y + nz * c3z)]
            za, zb = [0.0] * (3 * i), [0.0] * (6 - 3 * i)
            Krows.append(za + ka + zb)
            Krows.append(za + kb + zb)
        return np.array(Jrows), np.array(Krows)
