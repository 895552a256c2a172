"""Constant geometry of the robot and the pure-numpy position kinematics of one leg.

Conventions (docs/modelling.md):

* Base frame O at the centroid of the footprint triangle, z up. Leg i (index 0, 1, 2 here,
  1, 2, 3 in the paper) stands at azimuth phi_i = 120 deg * i. F_i = R_b (cos phi_i, sin phi_i, 0)
  is the intersection of the three actuator axes of leg i (the end of s_i1).
* e_i1 = cos(alpha) rho_in + sin(alpha) z ("outward" reading: link i1 leans outwards), or
  e_i1 = -cos(alpha) rho_in + sin(alpha) z ("inward" reading). The first joint sits at
  F_i - l_e1 e_i1.
* The coaxial axis e_i2 = e_i3 is perpendicular to e_i1 and turns with theta_i1 about e_i1. At
  theta_i1 = 0 it is horizontal: e_i2 = sigma (rho_out x z) with sigma = +1 (outward reading) or
  -1 (inward), so that u_i = e_i2 x e_i1, the in-plane normal to e_i1, points up at theta_i1 = 0.
* The five-bar lies in the plane through F_i spanned by e_i1 and u_i. Angles theta_i2 (link i2)
  and theta_i3 (link i6) are measured about e_i2 from e_i1 towards u_i. The passive elbow angle
  q_e is link i3 relative to link i2, the passive knee angle q_k is link i5 relative to link i6.
* Platform: d_i = R_p (cos phi_i, sin phi_i, 0) in O'x'y'z'; beta_i is measured about n = Q z'
  from the outward radial direction of d_i to the direction from the platform revolute centre
  towards S_i, so r_i = p + Q d_i - s_i4 with -s_i4 = l4 Q (cos(phi_i+beta_i), sin(phi_i+beta_i), 0)
  (eq. 36).

Deviations of a built robot that leave these planes (``per_leg`` keys ``e2_tilt``, ``S_offset``,
``d_axis_tilt``, ``d_offset_z``, zero by default): the coaxial axis e_i2 = cos(g_i) e_i2' +
sin(g_i) e_i1 leans towards e_i1 by g_i (e_i2' the axis above, perpendicular to e_i1); the
five-bar plane is then the plane through F_i normal to e_i2 and its angles are measured from
a_i = cos(g_i) e_i1 - sin(g_i) e_i2' (e_i1 projected on that plane) towards u_i (unchanged); S_i
sits h_i off that plane along e_i2 (S_i = E_i + l3 d3 + h_i e_i2). On the platform the revolute
i4 has the frame R4_i (columns: its beta_i = 0 direction, the tangent, its axis) turned from
(rho_i, t_i, z') by the rotation vector a rho_i + b t_i, and d_i may have a z' component; then
-s_i4 = l4 Q R4_i (cos(phi_i+beta_i), sin(phi_i+beta_i), 0) in the local coordinates of the
nominal joint frame, and beta_i turns about Q R4_i z'. At zero deviations every formula reduces
to the one above bit for bit (products by exact 1 and 0).

Per-leg geometry: a built robot differs leg by leg (``per_leg`` of the parameter set, the
corrections of :class:`~sixplusthree.parameters.PerLeg`). :class:`RobotGeometry` is the one place
of the per-leg values: the vectors F, J1, e1, e2_0, u_0, d are per leg, and the link lengths the
kinematics use are (3,) arrays in :attr:`RobotGeometry.legs` (``geom.legs.l2[i]`` is leg i's),
broadcasting on the leg axis. ``geom.l2`` etc. stay the nominal scalars of the parameter set
(design-level numbers: scales, radii, the set-one condition). Encoder zeros: the one boundary
from an encoder reading to a joint angle is :meth:`RobotGeometry.joint_angles`.

All lengths in metres, angles in radians. Functions broadcast over leading batch axes; the leg
axis has length 3 and comes just before the coordinate axis, e.g. r has shape (..., 3, 3).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .orientation import wrap_angle
from .parameters import PER_LEG_LENGTHS, Geometry, RobotParameters

LEG_AZIMUTHS = np.deg2rad([0.0, 120.0, 240.0])
REFERENCE_POSITION = np.array([0.0, 0.0, 0.35])  # m, the reference position of Sec. VII-B (the one copy)
REFERENCE_POSITION.setflags(write=False)  # shared: copy it before changing it


def rotate(axis: np.ndarray, angle: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rodrigues rotation of vectors v (..., 3) by angle (...) about unit axes (..., 3)."""
    c = np.cos(angle)[..., None]
    s = np.sin(angle)[..., None]
    k_dot_v = np.sum(axis * v, axis=-1, keepdims=True)
    return v * c + cross(axis, v) * s + axis * k_dot_v * (1.0 - c)


def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a . b over the last axis (batched dot product)."""
    return np.sum(a * b, axis=-1)


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b over the last axis (same as np.cross, several times faster on small arrays)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


@dataclass(frozen=True)
class LegLengths:
    """The link lengths of each leg (each (3,) m, leg axis): l_e1, l2..l7 of Fig. 2."""

    l_e1: np.ndarray
    l2: np.ndarray
    l3: np.ndarray
    l4: np.ndarray
    l5: np.ndarray
    l6: np.ndarray
    l7: np.ndarray

    @property
    def parallelogram(self) -> np.ndarray:
        """(3,) bool: the five-bar of leg i is a parallelogram (l5 = l2, l6 = l7)."""
        return (np.abs(self.l5 - self.l2) <= 1e-12) & (np.abs(self.l6 - self.l7) <= 1e-12)


def rotation_vector_matrix(w: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of rotation vectors w (..., 3) (axis times angle, rad)."""
    w = np.asarray(w, dtype=float)
    ang = np.linalg.norm(w, axis=-1)
    axis = w / np.where(ang > 0, ang, 1.0)[..., None]
    eye = np.broadcast_to(np.eye(3), w.shape[:-1] + (3, 3))
    return np.stack([rotate(axis, ang, eye[..., :, k]) for k in range(3)], axis=-1)


@dataclass(frozen=True)
class RobotGeometry:
    """Per-leg constant vectors (shape (3, 3): leg, xyz), the per-leg link lengths (``legs``) and
    the nine encoder zeros."""

    F: np.ndarray  # footprint points F_i = s_i1 (m)
    J1: np.ndarray  # centre of the first actuated joint (m)
    e1: np.ndarray  # first actuated axis e_i1
    e2_0: np.ndarray  # coaxial axis e_i2 at theta_i1 = 0
    u_0: np.ndarray  # in-plane normal e_i2 x e_i1 at theta_i1 = 0
    d: np.ndarray  # platform revolute centres in O'x'y'z' (m)
    phi: np.ndarray  # leg azimuths (rad)
    sigma: float  # +1 outward reading, -1 inward reading
    dimensions: Geometry  # R_b, R_p, l_e1, l2..l7 (m), alpha (rad), nominal: also readable as attributes
    legs: LegLengths = None  # per-leg link lengths (3,) m each: what the kinematics use
    encoder_zero: np.ndarray = None  # (9,) rad, the reading of each encoder at its joint's zero
    symmetric: bool = True  # no per-leg corrections: every leg is the nominal one turned by phi_i
    e2_tilt: np.ndarray = None  # (3,) rad, g_i: e_i2 leans towards e_i1 (module doc)
    S_offset: np.ndarray = None  # (3,) m, h_i: S_i off the five-bar plane along e_i2
    R4: np.ndarray = None  # (3, 3, 3) the platform revolute frames in O'x'y'z' (identity: nominal)
    planar_legs: bool = True  # every e2_tilt and S_offset zero: S_i in the five-bar plane, e_i2 _|_ e_i1
    planar_platform: bool = True  # every d_axis_tilt and d_offset_z zero: all S_i in the platform plane

    def __post_init__(self):
        # geometries built without the out-of-plane deviations (tests, duck-typed sets): zeros
        if self.e2_tilt is None:
            object.__setattr__(self, "e2_tilt", np.zeros(3))
        if self.S_offset is None:
            object.__setattr__(self, "S_offset", np.zeros(3))
        if self.R4 is None:
            object.__setattr__(self, "R4", np.broadcast_to(np.eye(3), (3, 3, 3)).copy())

    @property
    def platform_axes(self) -> np.ndarray:
        """(3, 3): the axis of each platform revolute i4 in O'x'y'z' (z' for the nominal robot)."""
        return self.R4[:, :, 2]

    def joint_angles(self, readings: np.ndarray) -> np.ndarray:
        """Joint angles (..., 9) rad of encoder readings (..., 9) rad: reading - encoder_zero.

        The one place where an encoder's zero enters: every model (IK, FK, URDF, dynamics)
        works in joint angles; readings are what the encoders (and a calibration's measurement
        file) report."""
        return np.asarray(readings, dtype=float) - self.encoder_zero

    def readings(self, theta: np.ndarray) -> np.ndarray:
        """Encoder readings (..., 9) rad of joint angles (..., 9) rad (inverse of :meth:`joint_angles`)."""
        return np.asarray(theta, dtype=float) + self.encoder_zero

    def __getattr__(self, name: str):
        # only called when normal lookup fails: expose the link lengths as geom.l2, geom.R_p, ...
        if name != "dimensions" and "dimensions" in self.__dict__:
            return getattr(self.dimensions, name)
        raise AttributeError(name)

    @classmethod
    def from_parameters(cls, params: RobotParameters) -> RobotGeometry:
        """The constant geometry of a parameter set (Fig. 2, Sec. VII): F_i, the first joints
        F_i - l_e1 e_i1, the axes e_i1 and e_i2, u_i at theta_i1 = 0 and the platform points d_i
        (R_p from the platform centre), in the conventions of the module doc."""
        g = params.geometry
        phi = LEG_AZIMUTHS
        rho_out = np.stack([np.cos(phi), np.sin(phi), np.zeros(3)], axis=-1)
        z = np.array([0.0, 0.0, 1.0])
        sigma = 1.0 if g.alpha_reading == "outward" else -1.0
        e1 = -sigma * np.cos(g.alpha) * rho_out + np.sin(g.alpha) * z
        e2_0 = sigma * np.cross(rho_out, z)
        u_0 = np.cross(e2_0, e1)
        F = g.R_b * rho_out
        d = g.R_p * rho_out
        lengths = {k: np.full(3, float(getattr(g, k))) for k in PER_LEG_LENGTHS}
        zero = np.zeros(9)
        e2_tilt, S_offset = np.zeros(3), np.zeros(3)
        R4 = np.broadcast_to(np.eye(3), (3, 3, 3)).copy()
        pl = getattr(params, "per_leg", None)  # duck-typed parameter objects have geometry only
        if pl is not None:
            F = F + np.asarray(pl.F_offset)
            tilt = np.asarray(pl.e1_tilt)
            R = rotation_vector_matrix(tilt[:, :1] * u_0 + tilt[:, 1:] * e2_0)
            e1, e2_0, u_0 = (np.einsum("ijk,ik->ij", R, v) for v in (e1, e2_0, u_0))
            d = d + np.concatenate([np.asarray(pl.d_offset), np.asarray(pl.d_offset_z, dtype=float)[:, None]], axis=1)
            lengths = {k: lengths[k] + np.asarray(getattr(pl, k)) for k in PER_LEG_LENGTHS}
            zero = np.asarray(pl.encoder_zero, dtype=float)
            e2_tilt = np.asarray(pl.e2_tilt, dtype=float)
            S_offset = np.asarray(pl.S_offset, dtype=float)
            at = np.asarray(pl.d_axis_tilt, dtype=float)
            if np.any(at != 0.0):
                R4 = rotation_vector_matrix(at[:, :1] * rho_out + at[:, 1:] * np.cross(z, rho_out))
        planar_legs = not (np.any(e2_tilt != 0.0) or np.any(S_offset != 0.0))
        planar_platform = not (np.any(R4 != np.eye(3)) or np.any(d[:, 2] != 0.0))
        return cls(
            F=F,
            J1=F - lengths["l_e1"][:, None] * e1,
            e1=e1,
            e2_0=e2_0,
            u_0=u_0,
            d=d,
            phi=phi,
            sigma=sigma,
            dimensions=g,
            legs=LegLengths(**lengths),
            encoder_zero=zero,
            symmetric=pl is None,
            e2_tilt=e2_tilt,
            S_offset=S_offset,
            R4=R4,
            planar_legs=planar_legs,
            planar_platform=planar_platform,
        )

    # ---------------------------------------------------------------- leg frames
    def plane_axes(self, theta1: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """e_i2 (the tilted coaxial axis) and u_i after the first joint turned by theta1 (..., 3)."""
        e2, u, _ = self.plane_frame(theta1)
        return e2, u

    def plane_frame(self, theta1: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(e_i2, u_i, a_i) after the first joint turned by theta1 (each (..., 3)): the five-bar
        axis, the in-plane normal to e_i1 and the in-plane reference direction of the five-bar
        angles (e_i1 projected on the plane; e_i1 itself when e_i2 is perpendicular to it)."""
        t = np.asarray(theta1, dtype=float)
        e1 = np.broadcast_to(self.e1, t.shape + (3,))
        e2p = rotate(e1, t, np.broadcast_to(self.e2_0, t.shape + (3,)))
        u = rotate(e1, t, np.broadcast_to(self.u_0, t.shape + (3,)))
        cg, sg = np.cos(self.e2_tilt)[:, None], np.sin(self.e2_tilt)[:, None]
        return cg * e2p + sg * e1, u, cg * e1 - sg * e2p

    def in_plane(self, angle: np.ndarray, u: np.ndarray, a: np.ndarray | None = None) -> np.ndarray:
        """Unit vector at ``angle`` about e_i2 from a (default e_i1) towards u (..., 3)."""
        ang = np.asarray(angle, dtype=float)[..., None]
        return np.cos(ang) * (self.e1 if a is None else a) + np.sin(ang) * u

    def axis_distance(self, r: np.ndarray) -> np.ndarray:
        """Distance (m) of points r (..., 3, 3) from the first actuated axis of their leg.

        Zero is the leg type I configuration w_i11 = 0 (eq. 12); Sec. VII-A keeps it >= 20 mm.
        """
        w = np.asarray(r, dtype=float) - self.F
        return np.linalg.norm(w - dot(w, self.e1)[..., None] * self.e1, axis=-1)

    # ---------------------------------------------------------------- platform side
    def platform_points(self, p: np.ndarray, Q: np.ndarray, beta: np.ndarray):
        """World positions of the platform revolute centres and of S_i, eq. (36).

        p (..., 3) m, Q (..., 3, 3), beta (..., 3) rad. Returns (D, r, n) with D, r of shape
        (..., 3, 3) and n (..., 3).
        """
        p = np.asarray(p, dtype=float)
        Q = np.asarray(Q, dtype=float)
        beta = np.asarray(beta, dtype=float)
        D = p[..., None, :] + np.einsum("...jk,ik->...ij", Q, self.d)
        ang = self.phi + beta
        dir_local = np.stack([np.cos(ang), np.sin(ang), np.zeros_like(ang)], axis=-1)
        if not self.planar_platform:  # the tilted revolute frames R4_i (module doc)
            dir_local = np.einsum("ijk,...ik->...ij", self.R4, dir_local)
        dir_world = np.einsum("...jk,...ik->...ij", Q, dir_local)
        r = D + self.legs.l4[:, None] * dir_world
        return D, r, Q[..., :, 2]

    def beta_direction(self, beta: np.ndarray) -> np.ndarray:
        """(..., 3, 3) the unit direction from d_i towards S_i in O'x'y'z' for beta (..., 3)."""
        ang = self.phi + np.asarray(beta, dtype=float)
        dir_local = np.stack([np.cos(ang), np.sin(ang), np.zeros_like(ang)], axis=-1)
        return np.einsum("ijk,...ik->...ij", self.R4, dir_local)

    def beta_of(self, local: np.ndarray) -> np.ndarray:
        """beta (..., 3) rad of the directions d_i -> S_i given in O'x'y'z' (..., 3, 3): the angle
        about the revolute's axis from its beta = 0 direction (inverse of :meth:`beta_direction`)."""
        v = np.einsum("ikj,...ik->...ij", self.R4, np.asarray(local, dtype=float))  # R4^T v
        return wrap_angle(np.arctan2(v[..., 1], v[..., 0]) - self.phi)

    # ---------------------------------------------------------------- leg position kinematics
    def leg_points(self, theta1, theta2, q_elbow, theta3, q_knee) -> dict[str, np.ndarray]:
        """Joint centres of every leg for the five leg joint angles (each (..., 3))."""
        e2, u, a = self.plane_frame(theta1)
        theta2 = np.asarray(theta2, dtype=float)
        theta3 = np.asarray(theta3, dtype=float)
        d2 = self.in_plane(theta2, u, a)
        d3 = self.in_plane(theta2 + q_elbow, u, a)
        d6 = self.in_plane(theta3, u, a)
        d5 = self.in_plane(theta3 + q_knee, u, a)
        F = np.broadcast_to(self.F, d2.shape)
        L = self.legs
        E = F + L.l2[:, None] * d2
        S = E + L.l3[:, None] * d3
        if not self.planar_legs:
            S = S + self.S_offset[:, None] * e2
        G = E - L.l7[:, None] * d3
        H = F + L.l6[:, None] * d6
        G5 = H + L.l5[:, None] * d5
        return {"J1": np.broadcast_to(self.J1, d2.shape), "F": F, "E": E, "S": S, "G": G, "H": H, "G5": G5,
                "e2": e2, "u": u}
