"""Velocity kinematics of Section III and Appendix A, vectorised over batches.

Leg i: J_i rdot_i = W_i thetadot_i (eq. 9), with J_i (eq. 10), W_i (eqs. 11-13), M_i = J_i^-1 W_i
(eq. 16). Robot: J t = K thetadot (eq. 30), t = [pdot; omega] (omega in base axes), with the
6x6 J of eq. (31) (rows per leg: the line along s_i4, then the line along n) and the 6x9 K of
eq. (32). Shapes: leg arrays (..., 3, 3, 3) = (batch, leg, row, col); J (..., 6, 6); K (..., 6, 9).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..geometry import RobotGeometry, cross, dot


@dataclass(frozen=True)
class LegVectors:
    """The vectors of Fig. 2 for every leg (each (..., 3, 3): batch, leg, xyz), in metres."""

    r: np.ndarray  # S_i
    s1: np.ndarray  # F_i (origin to the intersection of the three actuator axes)
    e1: np.ndarray
    e2: np.ndarray  # = e3
    s2: np.ndarray
    s3: np.ndarray
    s5: np.ndarray
    s6: np.ndarray
    s7: np.ndarray


def leg_vectors(geom: RobotGeometry, theta1, theta2, q_elbow, theta3, q_knee) -> LegVectors:
    """Fig. 2 vectors from the five leg joint angles (each (..., 3), rad)."""
    pts = geom.leg_points(theta1, theta2, q_elbow, theta3, q_knee)
    F, E, S, G, H = pts["F"], pts["E"], pts["S"], pts["G"], pts["H"]
    # s3: the in-plane part of E -> S (S_i may sit h_i off the five-bar plane along e_i2)
    s3 = S - E if geom.planar_legs else S - E - geom.S_offset[:, None] * pts["e2"]
    return LegVectors(
        r=S,
        s1=F,
        e1=np.broadcast_to(geom.e1, S.shape),
        e2=pts["e2"],
        s2=E - F,
        s3=s3,
        s5=G - H,
        s6=H - F,
        s7=G - E,
    )


def leg_jacobians(geom: RobotGeometry, lv: LegVectors) -> tuple[np.ndarray, np.ndarray]:
    """(J_i, W_i) of eqs. (10)-(13), each (..., 3, 3, 3)."""
    k = geom.legs.l7 / geom.legs.l3  # (3,) per leg
    Ji = np.stack([lv.e2, lv.s3, -k[:, None] * lv.s5], axis=-2)
    w11 = dot(lv.r - lv.s1, cross(lv.e2, lv.e1))
    w22 = dot(lv.s3, cross(lv.e2, lv.s2))
    w32 = (1.0 + k) * dot(lv.s5, cross(lv.s2, lv.e2))
    w33 = dot(lv.s5, cross(lv.e2, lv.s6))
    z = np.zeros_like(w11)
    w21 = w31 = z
    if not geom.planar_legs:
        # theta1 moves S_i by e1 x (r - s1), which leaves e_i2 once e_i2 leans towards e_i1 or S_i
        # is off the plane: the first column of W_i is then J_i (e1 x (r - s1)), w11 as above
        t = cross(lv.e1, lv.r - lv.s1)
        w21, w31 = dot(lv.s3, t), -k * dot(lv.s5, t)
    Wi = np.stack(
        [np.stack([w11, z, z], -1), np.stack([w21, w22, z], -1), np.stack([w31, w32, w33], -1)], axis=-2
    )
    return Ji, Wi


def leg_jacobian_M(geom: RobotGeometry, lv: LegVectors) -> np.ndarray:
    """M_i = J_i^-1 W_i (eq. 16): rdot_i = M_i thetadot_i, (..., 3, 3, 3)."""
    Ji, Wi = leg_jacobians(geom, lv)
    return np.linalg.solve(Ji, Wi)


def _axes(Q: np.ndarray, axes, shape) -> np.ndarray:
    """The world axis of each platform revolute: Q z' (eq. 20), or Q n_i for tilted ones."""
    if axes is None:
        return np.broadcast_to(Q[..., None, :, 2], shape)
    return np.einsum("...jk,ik->...ij", Q, axes)


def platform_jacobian(p: np.ndarray, Q: np.ndarray, d: np.ndarray, r: np.ndarray, axes=None) -> np.ndarray:
    """J of eq. (31), (..., 6, 6). p (..., 3), Q (..., 3, 3), d (3, 3) in O', r = S_i (..., 3, 3);
    ``axes`` (3, 3) the platform revolute axes in O' (``RobotGeometry.platform_axes``; None: z')."""
    Qd = np.einsum("...jk,ik->...ij", Q, d)
    s4 = p[..., None, :] + Qd - r  # eq. (4)
    n = _axes(Q, axes, s4.shape)  # eq. (20)
    c = Qd - s4  # eq. (25)
    row_a = np.concatenate([s4, cross(Qd, s4)], axis=-1)
    row_b = np.concatenate([n, cross(c, n)], axis=-1)
    J = np.stack([row_a, row_b], axis=-2)  # (..., 3 legs, 2, 6)
    return J.reshape(J.shape[:-3] + (6, 6))


def actuation_jacobian(p: np.ndarray, Q: np.ndarray, d: np.ndarray, r: np.ndarray, M: np.ndarray,
                       axes=None) -> np.ndarray:
    """K of eq. (32), (..., 6, 9): rows k_i^T = s_i4^T M_i (eq. 8), k_{i+3}^T = n^T M_i (eq. 28);
    ``axes`` as in :func:`platform_jacobian`."""
    Qd = np.einsum("...jk,ik->...ij", Q, d)
    s4 = p[..., None, :] + Qd - r
    n = _axes(Q, axes, s4.shape)
    k_a = np.einsum("...i,...ij->...j", s4, M)  # (..., 3, 3)
    k_b = np.einsum("...i,...ij->...j", n, M)
    batch = k_a.shape[:-2]
    K = np.zeros(batch + (6, 9))
    for i in range(3):
        K[..., 2 * i, 3 * i : 3 * i + 3] = k_a[..., i, :]
        K[..., 2 * i + 1, 3 * i : 3 * i + 3] = k_b[..., i, :]
    return K
