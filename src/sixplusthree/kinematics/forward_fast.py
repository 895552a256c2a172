"""Lean forward kinematics for the control loop (Section VI, "numerical solution from a guess").

Same mathematics as :func:`sixplusthree.kinematics.forward.forward_kinematics` (five-bar circle
intersection per leg, platform plane through the three S_i, Newton on the in-plane (c, phi)
3 x 3 system with Cramer's rule), written on Python floats with ``math`` so that one call costs
~35 us (3 Newton iterations from the previous 2 kHz sample) instead of the ~1 ms of
small-array numpy. Use :class:`FastForward` once per robot::

    fk = FastForward(geom)
    p, Q, beta = fk.solve(theta9, p_prev, Q_prev)

The warm start (previous pose) fixes the sign of n and the assembly mode. Units: rad, m.

Where numba (PyPI ``numba``, optional) is installed, :meth:`FastForward.solve` runs the same
arithmetic compiled (:func:`_solve_kernel`, ~1 us instead of ~20 us of Python floats);
``FastForward(..., compiled=False)`` keeps the Python route, and the tests check that both agree.
The kernel also returns the five-bar points G_i and the passive elbow and knee angles that the
simulator's assembly needs (``last_legs``). For a robot with out-of-plane per-leg deviations
(tilted e_i2, S_i off the five-bar plane, tilted platform revolutes, d_i off the platform plane)
the kernel adds h_i e_i2 and the tilted plane to S_i and polishes the planar solution by a 6 x 6
Newton on the full platform equations (:func:`_polish_full`); the Python-float route then takes
the numpy route (:func:`~.forward.forward_kinematics`, the same answers).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError
from ..geometry import RobotGeometry
from ..jit import HAVE_NUMBA, jit
from .forward import COLLINEAR, FIVEBAR_OPEN, FK_REASONS, NO_CONVERGENCE, ForwardKinematicsError

_TWO_PI = 2.0 * math.pi


def _wrap(a: float) -> float:
    return (a + math.pi) % _TWO_PI - math.pi


_wrap_k = jit(_wrap)


class FastForward:
    """Forward kinematics with a warm start on Python floats (see module docstring)."""

    def __init__(self, geom: RobotGeometry, fivebar="p", tol: float = 1e-14, max_iter: int = 20,
                 compiled: bool | None = None):
        fb = [fivebar] * 3 if isinstance(fivebar, str) else list(fivebar)
        if len(fb) != 3 or any(f not in ("p", "x") for f in fb):
            raise InputError(f"fivebar must be 'p', 'x' or three of them, got {fivebar!r}")
        self.want_p = [f == "p" for f in fb]
        self.F = [tuple(map(float, v)) for v in geom.F]
        self.e1 = [tuple(map(float, v)) for v in geom.e1]
        self.u0 = [tuple(map(float, v)) for v in geom.u_0]
        self.e20 = [tuple(map(float, v)) for v in geom.e2_0]
        self.d = [(float(v[0]), float(v[1])) for v in geom.d]
        self.phi = [float(x) for x in geom.phi]
        L = geom.legs  # per leg: (3,) each
        self.l2, self.l5, self.l6, self.l7, self.l4 = ([float(x) for x in a] for a in (L.l2, L.l5, L.l6, L.l7, L.l4))
        self.k = [float(x) for x in L.l3 / L.l7]
        # the paper's five-bar (l5 = l2, l6 = l7) is a parallelogram: the 'p' root is G = E + H
        self.parallelogram = [bool(x) for x in L.parallelogram]
        self.tol = tol  # m, on max |f_i| / (2 l4)
        self.step_tol = 1e-9  # m, rad: after a Newton step this small the error is ~1e-17
        self.max_iter = max_iter
        self.iterations = 0  # Newton iterations of the last call
        self.compiled = HAVE_NUMBA if compiled is None else bool(compiled and HAVE_NUMBA)
        # the kernel's constants in one array (one argument: numba's dispatch costs per argument)
        self._consts = np.concatenate([np.ravel(self.F), np.ravel(self.e1), np.ravel(self.u0), np.ravel(self.e20),
                                       np.ravel(self.d), self.phi, np.array(self.want_p, dtype=float),
                                       self.l2, self.l5, self.l6, self.l7, self.l4, self.k,
                                       np.array(self.parallelogram, dtype=float),
                                       [self.tol, self.step_tol, float(self.max_iter)],
                                       # out-of-plane deviations (geometry module doc): cos and sin
                                       # of the e_i2 tilts, the S_i offsets, the flag of the full
                                       # platform equations, d_i (3D), the revolute frames R4_i
                                       np.cos(geom.e2_tilt), np.sin(geom.e2_tilt), geom.S_offset,
                                       [0.0 if geom.planar_platform else 1.0], np.ravel(geom.d),
                                       np.ravel(geom.R4)])
        self.last_legs = np.zeros((3, 2))  # (elbow, knee) angles of the last compiled solve, rad
        # the out-of-plane deviations (tilted e_i2, S_i off the five-bar plane, tilted platform
        # revolutes, d_i off the platform plane) are in the compiled kernel (the planar solution
        # polished by a 6 x 6 Newton on the full equations) but not in the Python-float route:
        # there such a robot takes the numpy route (forward_kinematics), the same answers
        self._geom = geom
        self.exact_route = not (geom.planar_legs and geom.planar_platform)
        self._fivebar = fivebar

    # ------------------------------------------------------------------ legs
    def _fivebar_general(self, i, t3, Ex, Ey, Hx, Hy):
        """G of leg i by circle intersection, labelled as leg_inverse labels the roots of (B.14)."""
        l5, l7 = self.l5[i], self.l7[i]
        dx, dy = Hx - Ex, Hy - Ey
        dd = dx * dx + dy * dy
        dist = math.sqrt(dd)
        if not (abs(l7 - l5) <= dist <= l7 + l5) or dist < 1e-15:
            raise ForwardKinematicsError(f"forward kinematics failed: leg {i + 1}: {FK_REASONS[FIVEBAR_OPEN]}",
                                         leg=i + 1, reason=FK_REASONS[FIVEBAR_OPEN])
        a = (l7 * l7 - l5 * l5 + dd) / (2.0 * dist)
        h = math.sqrt(max(l7 * l7 - a * a, 0.0))
        ux, uy = dx / dist, dy / dist
        bx, by = Ex + a * ux, Ey + a * uy
        G1x, G1y, G2x, G2y = bx - h * uy, by + h * ux, bx + h * uy, by - h * ux
        atan2 = math.atan2
        s1 = atan2(G1y - Ey, G1x - Ex)
        s2 = atan2(G2y - Ey, G2x - Ex)
        sc1 = abs(_wrap(t3 - s1)) - abs(_wrap(2.0 * atan2(G1y, G1x) - t3 - s1))
        sc2 = abs(_wrap(t3 - s2)) - abs(_wrap(2.0 * atan2(G2y, G2x) - t3 - s2))
        first = (sc1 <= sc2) if self.want_p[i] else (sc1 > sc2)
        return (G1x, G1y) if first else (G2x, G2y)

    def spherical_centres_from_motors(self, th) -> list[tuple[float, float, float]]:
        """S_i (m) of the three legs from nine motor angles (rad)."""
        out = []
        cos, sin = math.cos, math.sin
        for i in range(3):
            l2, l6, k = self.l2[i], self.l6[i], self.k[i]
            t1, t2, t3 = th[3 * i], th[3 * i + 1], th[3 * i + 2]
            Ex, Ey = l2 * cos(t2), l2 * sin(t2)
            Hx, Hy = l6 * cos(t3), l6 * sin(t3)
            if self.parallelogram[i] and self.want_p[i]:
                Gx, Gy = Ex + Hx, Ey + Hy
            else:
                Gx, Gy = self._fivebar_general(i, t3, Ex, Ey, Hx, Hy)
            Sx, Sy = Ex - k * (Gx - Ex), Ey - k * (Gy - Ey)
            c1, s1 = cos(t1), sin(t1)
            F, e1, u0, e20 = self.F[i], self.e1[i], self.u0[i], self.e20[i]
            out.append((F[0] + Sx * e1[0] + Sy * (c1 * u0[0] + s1 * e20[0]),
                        F[1] + Sx * e1[1] + Sy * (c1 * u0[1] + s1 * e20[1]),
                        F[2] + Sx * e1[2] + Sy * (c1 * u0[2] + s1 * e20[2])))
        return out

    # ------------------------------------------------------------------ platform
    def solve(self, th, p0, Q0):
        """(p (3,), Q (3, 3), beta (3,)) for nine motor angles, from the guess (p0, Q0)."""
        if self.exact_route and not self.compiled:
            return self._solve_exact(th, p0, Q0)
        if self.compiled:
            status, leg, it, p, Q, beta, legs = _solve_kernel(
                np.asarray(th, dtype=float), np.asarray(p0, dtype=float), np.asarray(Q0, dtype=float), self._consts)
            if status:
                self._raise(status, leg)
            self.iterations = it
            self.last_legs = legs
            return p, Q, beta
        return self._solve_python(th, p0, Q0)

    def _solve_exact(self, th, p0, Q0):
        """:meth:`solve` for a robot with out-of-plane deviations: the numpy forward kinematics."""
        from .forward import FK_REASONS as reasons
        from .forward import OK, forward_kinematics

        fk = forward_kinematics(self._geom, np.asarray(th, dtype=float)[None], np.asarray(p0, dtype=float)[None],
                                np.asarray(Q0, dtype=float)[None], self._fivebar, tol=self.tol)
        st = int(fk.status[0])
        if st != OK:
            leg = int(fk.leg[0])
            where = f"leg {leg}: " if leg else ""
            raise ForwardKinematicsError(f"forward kinematics failed: {where}{reasons[st]}", leg=leg or None,
                                         reason=reasons[st])
        self.iterations = 0
        self.last_legs = np.stack([fk.legs.q_elbow[0], fk.legs.q_knee[0]], axis=-1)
        return fk.position[0], fk.rotation[0], fk.beta[0]

    @staticmethod
    def _raise(status: int, leg: int):
        if status == FIVEBAR_OPEN:
            raise ForwardKinematicsError(f"forward kinematics failed: leg {leg + 1}: {FK_REASONS[FIVEBAR_OPEN]}",
                                         leg=leg + 1, reason=FK_REASONS[FIVEBAR_OPEN])
        if status == _SINGULAR:
            raise ForwardKinematicsError("forward kinematics failed: singular Newton matrix (type II singularity)",
                                         reason="type II singularity")
        raise ForwardKinematicsError(f"forward kinematics failed: {FK_REASONS[status]}", reason=FK_REASONS[status])

    def _solve_python(self, th, p0, Q0):
        th = th.tolist() if hasattr(th, "tolist") else th
        (x1, y1, z1), (x2, y2, z2), (x3, y3, z3) = self.spherical_centres_from_motors(th)
        ux, uy, uz = x2 - x1, y2 - y1, z2 - z1
        vx, vy, vz = x3 - x1, y3 - y1, z3 - z1
        mx, my, mz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
        lu = math.sqrt(ux * ux + uy * uy + uz * uz)
        lm = math.sqrt(mx * mx + my * my + mz * mz)
        if lm <= 1e-9 * lu * math.sqrt(vx * vx + vy * vy + vz * vz):
            raise ForwardKinematicsError(f"forward kinematics failed: {FK_REASONS[COLLINEAR]}",
                                         reason=FK_REASONS[COLLINEAR])
        # plain floats: numpy scalars would make every operation below ~5x slower
        Q0 = Q0.tolist() if hasattr(Q0, "tolist") else Q0
        p0 = p0.tolist() if hasattr(p0, "tolist") else p0
        if mx * Q0[0][2] + my * Q0[1][2] + mz * Q0[2][2] < 0.0:
            lm = -lm
        nx, ny, nz = mx / lm, my / lm, mz / lm
        ax, ay, az = ux / lu, uy / lu, uz / lu
        bx, by, bz = ny * az - nz * ay, nz * ax - nx * az, nx * ay - ny * ax
        rho = ((0.0, 0.0), (lu, 0.0), (vx * ax + vy * ay + vz * az, vx * bx + vy * by + vz * bz))
        wx, wy, wz = p0[0] - x1, p0[1] - y1, p0[2] - z1
        cx = wx * ax + wy * ay + wz * az
        cy = wx * bx + wy * by + wz * bz
        q0x, q0y, q0z = Q0[0][0], Q0[1][0], Q0[2][0]
        phi = math.atan2(q0x * bx + q0y * by + q0z * bz, q0x * ax + q0y * ay + q0z * az)
        (d1x, d1y), (d2x, d2y), (d3x, d3y) = self.d
        l4a, l4b, l4c = self.l4
        l4s1, l4s2, l4s3 = l4a * l4a, l4b * l4b, l4c * l4c
        lim = self.tol * 2.0 * l4a
        (r1x, r1y), (r2x, r2y), (r3x, r3y) = rho
        it = 0
        while True:
            c, s = math.cos(phi), math.sin(phi)
            R1x, R1y = c * d1x - s * d1y, s * d1x + c * d1y
            R2x, R2y = c * d2x - s * d2y, s * d2x + c * d2y
            R3x, R3y = c * d3x - s * d3y, s * d3x + c * d3y
            e1x, e1y = cx + R1x - r1x, cy + R1y - r1y
            e2x, e2y = cx + R2x - r2x, cy + R2y - r2y
            e3x, e3y = cx + R3x - r3x, cy + R3y - r3y
            if it < 0:  # the previous step was below step_tol: converged
                break
            f1 = e1x * e1x + e1y * e1y - l4s1
            f2 = e2x * e2x + e2y * e2y - l4s2
            f3 = e3x * e3x + e3y * e3y - l4s3
            if max(abs(f1), abs(f2), abs(f3)) <= lim:
                break
            if it >= self.max_iter:
                raise ForwardKinematicsError(f"forward kinematics failed: {FK_REASONS[NO_CONVERGENCE]}",
                                             reason=FK_REASONS[NO_CONVERGENCE])
            it += 1
            # J rows (halved): [e_x, e_y, e . (J R d)], J R d = (-Rdy, Rdx); solve J dx = f / 2
            g1 = -e1x * R1y + e1y * R1x
            g2 = -e2x * R2y + e2y * R2x
            g3 = -e3x * R3y + e3y * R3x
            m1 = e2y * g3 - g2 * e3y
            m2 = e1y * g3 - g1 * e3y
            m3 = e1y * g2 - g1 * e2y
            det = e1x * m1 - e2x * m2 + e3x * m3
            if det == 0.0:
                raise ForwardKinematicsError("forward kinematics failed: singular Newton matrix (type II singularity)",
                                             reason="type II singularity")
            h1, h2, h3 = 0.5 * f1, 0.5 * f2, 0.5 * f3
            dcx = (h1 * m1 - h2 * m2 + h3 * m3) / det
            dcy = (e1x * (h2 * g3 - g2 * h3) - e2x * (h1 * g3 - g1 * h3) + e3x * (h1 * g2 - g1 * h2)) / det
            dph = (e1x * (e2y * h3 - h2 * e3y) - e2x * (e1y * h3 - h1 * e3y) + e3x * (e1y * h2 - h1 * e2y)) / det
            dph = max(-0.5, min(0.5, dph))
            cx -= dcx
            cy -= dcy
            phi -= dph
            if max(abs(dcx), abs(dcy), abs(dph)) < self.step_tol:
                self.iterations = it
                it = -1  # one more pass evaluates e_i at the solution, then stops
        if it >= 0:
            self.iterations = it
        px, py, pz = x1 + cx * ax + cy * bx, y1 + cx * ay + cy * by, z1 + cx * az + cy * bz
        xpx, xpy, xpz = c * ax + s * bx, c * ay + s * by, c * az + s * bz
        ypx, ypy, ypz = -s * ax + c * bx, -s * ay + c * by, -s * az + c * bz
        ph = self.phi
        beta = []
        for i, (ex, ey) in enumerate(((e1x, e1y), (e2x, e2y), (e3x, e3y))):
            # direction D_i -> S_i is -e_i; in the platform frame rotate by -phi
            beta.append(_wrap(math.atan2(-(-s * ex + c * ey), -(c * ex + s * ey)) - ph[i]))
        p = np.array((px, py, pz))
        Q = np.array(((xpx, ypx, nx), (xpy, ypy, ny), (xpz, ypz, nz)))
        return p, Q, np.array(beta)


_SINGULAR = -1  # status of the kernel: singular Newton matrix


@jit
def _solve_kernel(th, p0, Q0, C):
    """:meth:`FastForward._solve_python` compiled: (status, leg, iterations, p, Q, beta, legs).

    C the constants of ``FastForward._consts`` (F, e1, u0, e2_0, d, phi, want_p, lengths, flags).

    status 0 or FIVEBAR_OPEN (with the leg), COLLINEAR, NO_CONVERGENCE, _SINGULAR; legs (3, 2)
    the passive (elbow, knee) angles: link i3 from E away from G, link i5 from H to G."""
    F, e1, u0, e20 = C[0:9].reshape(3, 3), C[9:18].reshape(3, 3), C[18:27].reshape(3, 3), C[27:36].reshape(3, 3)
    dd, phis, want_p = C[36:42].reshape(3, 2), C[42:45], C[45:48]
    l2s, l5s, l6s, l7s, l4s_, ks = C[48:51], C[51:54], C[54:57], C[57:60], C[60:63], C[63:66]
    parallelogram = C[66:69]
    tol, step_tol, max_iter = C[69], C[70], int(C[71])
    cgs, sgs, hs, full = C[72:75], C[75:78], C[78:81], C[81] != 0.0
    S = np.zeros((3, 3))
    legs = np.zeros((3, 2))
    p = np.zeros(3)
    Q = np.zeros((3, 3))
    beta = np.zeros(3)
    two_pi = _TWO_PI
    for i in range(3):
        l2, l5, l6, l7, k = l2s[i], l5s[i], l6s[i], l7s[i], ks[i]
        t1, t2, t3 = th[3 * i], th[3 * i + 1], th[3 * i + 2]
        Ex, Ey = l2 * math.cos(t2), l2 * math.sin(t2)
        Hx, Hy = l6 * math.cos(t3), l6 * math.sin(t3)
        if parallelogram[i] != 0.0 and want_p[i] != 0.0:
            Gx, Gy = Ex + Hx, Ey + Hy
        else:
            dx, dy = Hx - Ex, Hy - Ey
            dsq = dx * dx + dy * dy
            dist = math.sqrt(dsq)
            if not (abs(l7 - l5) <= dist <= l7 + l5) or dist < 1e-15:
                return FIVEBAR_OPEN, i, 0, p, Q, beta, legs
            a = (l7 * l7 - l5 * l5 + dsq) / (2.0 * dist)
            h = math.sqrt(max(l7 * l7 - a * a, 0.0))
            ux, uy = dx / dist, dy / dist
            bx, by = Ex + a * ux, Ey + a * uy
            G1x, G1y, G2x, G2y = bx - h * uy, by + h * ux, bx + h * uy, by - h * ux
            s1 = math.atan2(G1y - Ey, G1x - Ex)
            s2 = math.atan2(G2y - Ey, G2x - Ex)
            sc1 = abs(_wrap_k(t3 - s1)) - abs(_wrap_k(2.0 * math.atan2(G1y, G1x) - t3 - s1))
            sc2 = abs(_wrap_k(t3 - s2)) - abs(_wrap_k(2.0 * math.atan2(G2y, G2x) - t3 - s2))
            first = (sc1 <= sc2) if want_p[i] != 0.0 else (sc1 > sc2)
            if first:
                Gx, Gy = G1x, G1y
            else:
                Gx, Gy = G2x, G2y
        x = math.atan2(Ey - Gy, Ex - Gx) - t2
        legs[i, 0] = x - two_pi * np.round(x / two_pi)
        x = math.atan2(Gy - Hy, Gx - Hx) - t3
        legs[i, 1] = x - two_pi * np.round(x / two_pi)
        Sx, Sy = Ex - k * (Gx - Ex), Ey - k * (Gy - Ey)
        c1, s1_ = math.cos(t1), math.sin(t1)
        cg, sg, h = cgs[i], sgs[i], hs[i]
        if sg == 0.0 and h == 0.0:
            for j in range(3):
                S[i, j] = F[i, j] + Sx * e1[i, j] + Sy * (c1 * u0[i, j] + s1_ * e20[i, j])
        else:  # a_i = cos g e_i1 - sin g e_i2', e_i2 = cos g e_i2' + sin g e_i1, S_i + h_i e_i2
            for j in range(3):
                e2p = c1 * e20[i, j] - s1_ * u0[i, j]
                S[i, j] = F[i, j] + Sx * (cg * e1[i, j] - sg * e2p) + Sy * (c1 * u0[i, j] + s1_ * e20[i, j]) \
                    + h * (cg * e2p + sg * e1[i, j])
    x1, y1, z1 = S[0, 0], S[0, 1], S[0, 2]
    ux, uy, uz = S[1, 0] - x1, S[1, 1] - y1, S[1, 2] - z1
    vx, vy, vz = S[2, 0] - x1, S[2, 1] - y1, S[2, 2] - z1
    mx, my, mz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
    lu = math.sqrt(ux * ux + uy * uy + uz * uz)
    lm = math.sqrt(mx * mx + my * my + mz * mz)
    if lm <= 1e-9 * lu * math.sqrt(vx * vx + vy * vy + vz * vz):
        return COLLINEAR, -1, 0, p, Q, beta, legs
    if mx * Q0[0, 2] + my * Q0[1, 2] + mz * Q0[2, 2] < 0.0:
        lm = -lm
    nx, ny, nz = mx / lm, my / lm, mz / lm
    ax, ay, az = ux / lu, uy / lu, uz / lu
    bx, by, bz = ny * az - nz * ay, nz * ax - nx * az, nx * ay - ny * ax
    r1x, r1y, r2x, r2y = 0.0, 0.0, lu, 0.0
    r3x, r3y = vx * ax + vy * ay + vz * az, vx * bx + vy * by + vz * bz
    wx, wy, wz = p0[0] - x1, p0[1] - y1, p0[2] - z1
    cx = wx * ax + wy * ay + wz * az
    cy = wx * bx + wy * by + wz * bz
    q0x, q0y, q0z = Q0[0, 0], Q0[1, 0], Q0[2, 0]
    phi = math.atan2(q0x * bx + q0y * by + q0z * bz, q0x * ax + q0y * ay + q0z * az)
    d1x, d1y, d2x, d2y, d3x, d3y = dd[0, 0], dd[0, 1], dd[1, 0], dd[1, 1], dd[2, 0], dd[2, 1]
    l4s1, l4s2, l4s3 = l4s_[0] * l4s_[0], l4s_[1] * l4s_[1], l4s_[2] * l4s_[2]
    lim = tol * 2.0 * l4s_[0]
    it = 0
    iterations = 0
    c, s = 1.0, 0.0
    e1x = e1y = e2x = e2y = e3x = e3y = 0.0
    while True:
        c, s = math.cos(phi), math.sin(phi)
        R1x, R1y = c * d1x - s * d1y, s * d1x + c * d1y
        R2x, R2y = c * d2x - s * d2y, s * d2x + c * d2y
        R3x, R3y = c * d3x - s * d3y, s * d3x + c * d3y
        e1x, e1y = cx + R1x - r1x, cy + R1y - r1y
        e2x, e2y = cx + R2x - r2x, cy + R2y - r2y
        e3x, e3y = cx + R3x - r3x, cy + R3y - r3y
        if it < 0:
            break
        f1 = e1x * e1x + e1y * e1y - l4s1
        f2 = e2x * e2x + e2y * e2y - l4s2
        f3 = e3x * e3x + e3y * e3y - l4s3
        if max(abs(f1), abs(f2), abs(f3)) <= lim:
            break
        if it >= max_iter:
            return NO_CONVERGENCE, -1, it, p, Q, beta, legs
        it += 1
        g1 = -e1x * R1y + e1y * R1x
        g2 = -e2x * R2y + e2y * R2x
        g3 = -e3x * R3y + e3y * R3x
        m1 = e2y * g3 - g2 * e3y
        m2 = e1y * g3 - g1 * e3y
        m3 = e1y * g2 - g1 * e2y
        det = e1x * m1 - e2x * m2 + e3x * m3
        if det == 0.0:
            return _SINGULAR, -1, it, p, Q, beta, legs
        h1, h2, h3 = 0.5 * f1, 0.5 * f2, 0.5 * f3
        dcx = (h1 * m1 - h2 * m2 + h3 * m3) / det
        dcy = (e1x * (h2 * g3 - g2 * h3) - e2x * (h1 * g3 - g1 * h3) + e3x * (h1 * g2 - g1 * h2)) / det
        dph = (e1x * (e2y * h3 - h2 * e3y) - e2x * (e1y * h3 - h1 * e3y) + e3x * (e1y * h2 - h1 * e2y)) / det
        dph = max(-0.5, min(0.5, dph))
        cx -= dcx
        cy -= dcy
        phi -= dph
        if max(abs(dcx), abs(dcy), abs(dph)) < step_tol:
            iterations = it
            it = -1
    if it >= 0:
        iterations = it
    p[0], p[1], p[2] = x1 + cx * ax + cy * bx, y1 + cx * ay + cy * by, z1 + cx * az + cy * bz
    Q[0, 0], Q[1, 0], Q[2, 0] = c * ax + s * bx, c * ay + s * by, c * az + s * bz
    Q[0, 1], Q[1, 1], Q[2, 1] = -s * ax + c * bx, -s * ay + c * by, -s * az + c * bz
    Q[0, 2], Q[1, 2], Q[2, 2] = nx, ny, nz
    ex = (e1x, e2x, e3x)
    ey = (e1y, e2y, e3y)
    for i in range(3):
        beta[i] = _wrap_k(math.atan2(-(-s * ex[i] + c * ey[i]), -(c * ex[i] + s * ey[i])) - phis[i])
    if full:
        status = _polish_full(S, p, Q, beta, C[82:91].reshape(3, 3), C[91:118].reshape(3, 3, 3), phis, l4s_, max_iter)
        if status:
            return status, -1, iterations, p, Q, beta, legs
    return 0, -1, iterations, p, Q, beta, legs


@jit
def _polish_full(S, p, Q, beta, d, R4, phis, l4s, max_iter):
    """Newton on the full platform equations (:func:`.forward.platform_polish`) from the planar
    solution (p, Q) of the nominal-plane approximation, in place; then beta about each tilted
    axis. Returns 0, or NO_CONVERGENCE when the equations do not reach 1e-12 m."""
    A = np.zeros((6, 6))
    res = np.zeros(6)
    err = 1.0
    for it in range(max_iter + 1):
        err = 0.0
        for i in range(3):
            Qd = np.zeros(3)
            N = np.zeros(3)
            for j in range(3):
                Qd[j] = Q[j, 0] * d[i, 0] + Q[j, 1] * d[i, 1] + Q[j, 2] * d[i, 2]
                N[j] = Q[j, 0] * R4[i, 0, 2] + Q[j, 1] * R4[i, 1, 2] + Q[j, 2] * R4[i, 2, 2]
            sx, sy, sz = S[i, 0] - p[0] - Qd[0], S[i, 1] - p[1] - Qd[1], S[i, 2] - p[2] - Qd[2]
            L = l4s[i]
            res[i] = (sx * sx + sy * sy + sz * sz - L * L) / (2.0 * L)
            res[3 + i] = sx * N[0] + sy * N[1] + sz * N[2]
            err = max(err, abs(res[i]), abs(res[3 + i]))
            # d s = -dp + Qd x delta (see platform_polish)
            A[i, 0], A[i, 1], A[i, 2] = -sx / L, -sy / L, -sz / L
            A[i, 3] = (sy * Qd[2] - sz * Qd[1]) / L
            A[i, 4] = (sz * Qd[0] - sx * Qd[2]) / L
            A[i, 5] = (sx * Qd[1] - sy * Qd[0]) / L
            wx, wy, wz = Qd[0] + sx, Qd[1] + sy, Qd[2] + sz
            A[3 + i, 0], A[3 + i, 1], A[3 + i, 2] = -N[0], -N[1], -N[2]
            A[3 + i, 3] = N[1] * wz - N[2] * wy
            A[3 + i, 4] = N[2] * wx - N[0] * wz
            A[3 + i, 5] = N[0] * wy - N[1] * wx
        if err <= 1e-13 or it == max_iter:
            break
        step = np.linalg.solve(A, -res)
        for j in range(3):
            p[j] += step[j]
        ang = math.sqrt(step[3] ** 2 + step[4] ** 2 + step[5] ** 2)
        if ang > 0.0:
            kx, ky, kz = step[3] / ang, step[4] / ang, step[5] / ang
            for col in range(3):
                Q[0, col], Q[1, col], Q[2, col] = _rotate_k(kx, ky, kz, ang, Q[0, col], Q[1, col], Q[2, col])
    if not err <= 1e-12:
        return NO_CONVERGENCE
    for i in range(3):  # beta: the direction d_i -> S_i in the frame R4_i
        v = np.zeros(3)
        for j in range(3):
            v[j] = Q[0, j] * (S[i, 0] - p[0]) + Q[1, j] * (S[i, 1] - p[1]) + Q[2, j] * (S[i, 2] - p[2]) - d[i, j]
        vx = R4[i, 0, 0] * v[0] + R4[i, 1, 0] * v[1] + R4[i, 2, 0] * v[2]
        vy = R4[i, 0, 1] * v[0] + R4[i, 1, 1] * v[1] + R4[i, 2, 1] * v[2]
        beta[i] = _wrap_k(math.atan2(vy, vx) - phis[i])
    return 0


@jit
def _rotate_k(kx, ky, kz, ang, vx, vy, vz):
    """Rodrigues rotation of v by ang about the unit k (``geometry.rotate``)."""
    c, s = math.cos(ang), math.sin(ang)
    kv = kx * vx + ky * vy + kz * vz
    cx, cy, cz = ky * vz - kz * vy, kz * vx - kx * vz, kx * vy - ky * vx
    return (vx * c + cx * s + kx * kv * (1.0 - c), vy * c + cy * s + ky * kv * (1.0 - c), vz * c + cz * s + kz * kv * (1.0 - c))


@jit
def _quaternion_xyzw(Q, out, o):
    """out[o:o+4] = the unit quaternion (x, y, z, w) of the rotation Q, by Eigen's algorithm
    (what ``pin.Quaternion(Q).coeffs()`` returns)."""
    t = Q[0, 0] + Q[1, 1] + Q[2, 2]
    if t > 0.0:
        t = math.sqrt(t + 1.0)
        out[o + 3] = 0.5 * t
        t = 0.5 / t
        out[o] = (Q[2, 1] - Q[1, 2]) * t
        out[o + 1] = (Q[0, 2] - Q[2, 0]) * t
        out[o + 2] = (Q[1, 0] - Q[0, 1]) * t
    else:
        i = 0
        if Q[1, 1] > Q[0, 0]:
            i = 1
        if Q[2, 2] > Q[i, i]:
            i = 2
        j = (i + 1) % 3
        k = (j + 1) % 3
        t = math.sqrt(Q[i, i] - Q[j, j] - Q[k, k] + 1.0)
        out[o + i] = 0.5 * t
        t = 0.5 / t
        out[o + 3] = (Q[k, j] - Q[j, k]) * t
        out[o + j] = (Q[j, i] + Q[i, j]) * t
        out[o + k] = (Q[k, i] + Q[i, k]) * t


@jit
def assemble_kernel(th, p0, Q0, C, q, idx):
    """:func:`_solve_kernel`, then the tree configuration written into q in place: motors, beta,
    passive elbows and knees, platform position and quaternion (idx: actuated_q (9), redundant_q
    (3), elbow (3), knee (3), root idx_q). Returns (status, leg, iterations, p, Q)."""
    status, leg, it, p, Q, beta, legs = _solve_kernel(th, p0, Q0, C)
    if status != 0:
        return status, leg, it, p, Q
    for i in range(9):
        q[idx[i]] = th[i]
    for i in range(3):
        q[idx[9 + i]] = beta[i]
        q[idx[12 + i]] = legs[i, 0]
        q[idx[15 + i]] = legs[i, 1]
    iq = idx[18]
    q[iq], q[iq + 1], q[iq + 2] = p[0], p[1], p[2]
    _quaternion_xyzw(Q, q, iq + 3)
    return status, leg, it, p, Q


@jit
def assemble_in_place(th, p, Q, C, q, idx):
    """:func:`assemble_kernel` with the new pose written back into p (3,) and Q (3, 3), the next
    call's warm start. Returns (status, leg, iterations)."""
    status, leg, it, p1, Q1 = assemble_kernel(th, p, Q, C, q, idx)
    if status == 0:
        for i in range(3):
            p[i] = p1[i]
            for j in range(3):
                Q[i, j] = Q1[i, j]
    return status, leg, it
