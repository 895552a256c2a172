"""Inverse kinematics of one pose on Python floats, for the 2 kHz control loop (Algorithm 1).

The same closed form as :func:`sixplusthree.kinematics.leg.leg_inverse` (eq. 36, Appendix B),
one pose, one branch per leg, written with ``math`` on floats: ~15 us instead of the ~150 us of
the small-array numpy path (tested equal to ``kinematics.inverse.solve_batch`` to 1e-12).
Units: m, rad; motor order leg 1 (theta11, theta12, theta13), leg 2, leg 3.

Where numba (PyPI ``numba``, optional) is installed, :meth:`FastInverse.solve` runs the same
arithmetic compiled (:func:`_solve_kernel`, ~1 us instead of ~15 us of Python floats);
``FastInverse(..., compiled=False)`` keeps the Python route, and the tests check that both agree.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import UnreachablePoseError
from ..geometry import RobotGeometry
from ..jit import HAVE_NUMBA, jit
from .inverse import per_leg_branches
from .leg import DEFAULT_BRANCH, FIVEBAR_OPEN, OUT_OF_REACH, REASONS, TYPE_I, elbow_sign

_PI = math.pi
_TWO_PI = 2.0 * math.pi


def _wrap(a: float) -> float:
    return a - _TWO_PI * math.floor((a + _PI) / _TWO_PI)


_wrap_k = jit(_wrap)


class FastInverse:
    """IK of one pose in fixed leg branches (one label for all legs or three)."""

    def __init__(self, geom: RobotGeometry, branch=DEFAULT_BRANCH, eps: float = 1e-12, compiled: bool | None = None):
        br = per_leg_branches(branch)
        self.sgn1 = [1.0 if b[0] == "+" else -1.0 for b in br]
        self.sgne = [elbow_sign(b) for b in br]
        self.want_p = [b[2] == "p" for b in br]
        self.F = [tuple(map(float, v)) for v in geom.F]
        self.e1 = [tuple(map(float, v)) for v in geom.e1]
        self.u0 = [tuple(map(float, v)) for v in geom.u_0]
        self.d = [tuple(map(float, v)) for v in geom.d]
        self.phi = [float(x) for x in geom.phi]
        L = geom.legs
        self.lengths = [tuple(float(getattr(L, k)[i]) for k in ("l2", "l3", "l4", "l5", "l6", "l7")) for i in range(3)]
        self.eps = eps
        # out-of-plane deviations (geometry module doc): platform revolute frames R4_i, the tilt
        # g_i of e_i2 (cos, sin) and the offset h_i of S_i; at zero they change no bit
        self.R4 = [tuple(tuple(map(float, row)) for row in R) for R in geom.R4]
        self.cg = [math.cos(float(g)) for g in geom.e2_tilt]
        self.sg = [math.sin(float(g)) for g in geom.e2_tilt]
        self.h = [float(v) for v in geom.S_offset]
        self.compiled = HAVE_NUMBA if compiled is None else bool(compiled and HAVE_NUMBA)
        # the kernel's constants in one array (one argument: numba's dispatch costs per argument)
        self._consts = np.concatenate([np.ravel(self.F), np.ravel(self.e1), np.ravel(self.u0), np.ravel(self.d),
                                       self.phi, self.sgn1, self.sgne, np.array(self.want_p, dtype=float),
                                       np.ravel(self.lengths), [eps], np.ravel(self.R4), self.cg, self.sg, self.h])
        self._out = np.zeros(9)

    def solve(self, p, Q, beta):
        """Nine motor angles (rad) of the pose p (3,) m, Q (3, 3), beta (3,) rad: a (9,) array
        (a new one each call) on the compiled route, a list of floats on the Python route.

        Raises UnreachablePoseError naming the leg and the reason."""
        if self.compiled:
            out = np.empty(9)
            status = _solve_kernel(np.asarray(p, dtype=float), np.asarray(Q, dtype=float),
                                   np.asarray(beta, dtype=float), self._consts, out)
            if status:
                self._raise(status)
            return out
        return self._solve_python(p, Q, beta)

    @staticmethod
    def _raise(status: int):
        leg, reason = status // 4, REASONS[status % 4]
        raise UnreachablePoseError(f"pose unreachable: leg {leg + 1}: {reason}", leg=leg + 1, reason=reason)

    def _solve_python(self, p, Q, beta) -> list[float]:
        p = p.tolist() if hasattr(p, "tolist") else p
        Q = Q.tolist() if hasattr(Q, "tolist") else Q
        beta = beta.tolist() if hasattr(beta, "tolist") else beta
        cos, sin, atan2, sqrt = math.cos, math.sin, math.atan2, math.sqrt
        (q00, q01, q02), (q10, q11, q12), (q20, q21, q22) = Q
        out = [0.0] * 9
        for i in range(3):
            l2, l3, l4, l5, l6, l7 = self.lengths[i]
            a = self.phi[i] + beta[i]
            dx, dy, dz = self.d[i]
            ca, sa = cos(a), sin(a)
            (r00, r01, _), (r10, r11, _), (r20, r21, _) = self.R4[i]
            # d_i - s_i4 in the platform frame (eq. 36 with the revolute frame R4_i)
            lx, ly, lz = dx + l4 * (r00 * ca + r01 * sa), dy + l4 * (r10 * ca + r11 * sa), dz + l4 * (r20 * ca + r21 * sa)
            F, e1, u0 = self.F[i], self.e1[i], self.u0[i]
            wx = p[0] + q00 * lx + q01 * ly + q02 * lz - F[0]
            wy = p[1] + q10 * lx + q11 * ly + q12 * lz - F[1]
            wz = p[2] + q20 * lx + q21 * ly + q22 * lz - F[2]
            x = wx * e1[0] + wy * e1[1] + wz * e1[2]
            px, py, pz = wx - x * e1[0], wy - x * e1[1], wz - x * e1[2]
            rho = sqrt(px * px + py * py + pz * pz)
            if rho < self.eps:
                raise UnreachablePoseError(f"pose unreachable: leg {i + 1}: {REASONS[TYPE_I]}", leg=i + 1,
                                           reason=REASONS[TYPE_I])
            s = self.sgn1[i]
            tx, ty, tz = s * px, s * py, s * pz
            cx = u0[1] * tz - u0[2] * ty
            cy = u0[2] * tx - u0[0] * tz
            cz = u0[0] * ty - u0[1] * tx
            t1 = atan2(cx * e1[0] + cy * e1[1] + cz * e1[2], u0[0] * tx + u0[1] * ty + u0[2] * tz)
            y = s * rho
            # tilted e_i2, S_i off the plane: theta1 + delta (kinematics.leg.leg_inverse)
            sd = s * (self.sg[i] * x - self.h[i]) / (self.cg[i] * rho)
            if abs(sd) > 1.0:
                raise UnreachablePoseError(f"pose unreachable: leg {i + 1}: {REASONS[OUT_OF_REACH]}", leg=i + 1,
                                           reason=REASONS[OUT_OF_REACH])
            t1 += math.asin(sd)
            x, y = self.cg[i] * x + self.sg[i] * y * sd, y * sqrt(1.0 - sd * sd)
            ce = (x * x + y * y - l2 * l2 - l3 * l3) / (2.0 * l2 * l3)
            if abs(ce) > 1.0:
                raise UnreachablePoseError(f"pose unreachable: leg {i + 1}: {REASONS[OUT_OF_REACH]}", leg=i + 1,
                                           reason=REASONS[OUT_OF_REACH])
            qe = self.sgne[i] * math.acos(ce)
            t2 = atan2(y, x) - atan2(l3 * sin(qe), l2 + l3 * cos(qe))
            phi3 = t2 + qe
            vx = l2 * cos(t2) - l7 * cos(phi3)
            vy = l2 * sin(t2) - l7 * sin(phi3)
            Gc, Hc = 2.0 * l6 * vx, 2.0 * l6 * vy
            Ic = l5 * l5 - l6 * l6 - (vx * vx + vy * vy)
            amp = math.hypot(Gc, Hc)
            ratio = -Ic / amp if amp > self.eps else 2.0
            if abs(ratio) > 1.0:
                raise UnreachablePoseError(f"pose unreachable: leg {i + 1}: {REASONS[FIVEBAR_OPEN]}", leg=i + 1,
                                           reason=REASONS[FIVEBAR_OPEN])
            base = atan2(Hc, Gc)
            delta = math.acos(ratio)
            ca, cb = base + delta, base - delta
            s7 = phi3 + _PI
            first_p = abs(_wrap(ca - s7)) <= abs(_wrap(cb - s7))
            t3 = ca if first_p == self.want_p[i] else cb
            out[3 * i] = _wrap(t1)
            out[3 * i + 1] = _wrap(t2)
            out[3 * i + 2] = _wrap(t3)
        return out


@jit
def _solve_kernel(p, Q, beta, C, out):
    """:meth:`FastInverse._solve_python` compiled, the nine angles written into out (9,).

    C the constants of ``FastInverse._consts`` (F, e1, u0, d, phi, branch signs, lengths, eps,
    the platform revolute frames R4, cos and sin of the e_i2 tilts, the S_i offsets).
    Returns 0, or 4 * leg + reason (TYPE_I, OUT_OF_REACH or FIVEBAR_OPEN of ``leg``) for the
    first leg that cannot reach the pose."""
    F, e1, u0, d = C[0:9].reshape(3, 3), C[9:18].reshape(3, 3), C[18:27].reshape(3, 3), C[27:36].reshape(3, 3)
    phis, sgn1, sgne, want_p = C[36:39], C[39:42], C[42:45], C[45:48]
    lens = C[48:66].reshape(3, 6)
    eps = C[66]
    R4 = C[67:94].reshape(3, 3, 3)
    cgs, sgs, hs = C[94:97], C[97:100], C[100:103]
    q00, q01, q10, q11, q20, q21 = Q[0, 0], Q[0, 1], Q[1, 0], Q[1, 1], Q[2, 0], Q[2, 1]
    q02, q12, q22 = Q[0, 2], Q[1, 2], Q[2, 2]
    for i in range(3):
        l2, l3, l4, l5, l6, l7 = lens[i, 0], lens[i, 1], lens[i, 2], lens[i, 3], lens[i, 4], lens[i, 5]
        a = phis[i] + beta[i]
        ca, sa = math.cos(a), math.sin(a)
        lx = d[i, 0] + l4 * (R4[i, 0, 0] * ca + R4[i, 0, 1] * sa)
        ly = d[i, 1] + l4 * (R4[i, 1, 0] * ca + R4[i, 1, 1] * sa)
        lz = d[i, 2] + l4 * (R4[i, 2, 0] * ca + R4[i, 2, 1] * sa)
        wx = p[0] + q00 * lx + q01 * ly + q02 * lz - F[i, 0]
        wy = p[1] + q10 * lx + q11 * ly + q12 * lz - F[i, 1]
        wz = p[2] + q20 * lx + q21 * ly + q22 * lz - F[i, 2]
        ex, ey, ez = e1[i, 0], e1[i, 1], e1[i, 2]
        x = wx * ex + wy * ey + wz * ez
        px, py, pz = wx - x * ex, wy - x * ey, wz - x * ez
        rho = math.sqrt(px * px + py * py + pz * pz)
        if rho < eps:
            return 4 * i + TYPE_I
        s = sgn1[i]
        tx, ty, tz = s * px, s * py, s * pz
        ux, uy, uz = u0[i, 0], u0[i, 1], u0[i, 2]
        cx = uy * tz - uz * ty
        cy = uz * tx - ux * tz
        cz = ux * ty - uy * tx
        t1 = math.atan2(cx * ex + cy * ey + cz * ez, ux * tx + uy * ty + uz * tz)
        y = s * rho
        sd = s * (sgs[i] * x - hs[i]) / (cgs[i] * rho)
        if abs(sd) > 1.0:
            return 4 * i + OUT_OF_REACH
        t1 += math.asin(sd)
        x, y = cgs[i] * x + sgs[i] * y * sd, y * math.sqrt(1.0 - sd * sd)
        ce = (x * x + y * y - l2 * l2 - l3 * l3) / (2.0 * l2 * l3)
        if abs(ce) > 1.0:
            return 4 * i + OUT_OF_REACH
        qe = sgne[i] * math.acos(ce)
        t2 = math.atan2(y, x) - math.atan2(l3 * math.sin(qe), l2 + l3 * math.cos(qe))
        phi3 = t2 + qe
        vx = l2 * math.cos(t2) - l7 * math.cos(phi3)
        vy = l2 * math.sin(t2) - l7 * math.sin(phi3)
        Gc, Hc = 2.0 * l6 * vx, 2.0 * l6 * vy
        Ic = l5 * l5 - l6 * l6 - (vx * vx + vy * vy)
        amp = math.hypot(Gc, Hc)
        ratio = -Ic / amp if amp > eps else 2.0
        if abs(ratio) > 1.0:
            return 4 * i + FIVEBAR_OPEN
        base = math.atan2(Hc, Gc)
        delta = math.acos(ratio)
        ca, cb = base + delta, base - delta
        s7 = phi3 + _PI
        first_p = abs(_wrap_k(ca - s7)) <= abs(_wrap_k(cb - s7))
        t3 = ca if first_p == (want_p[i] != 0.0) else cb
        out[3 * i] = _wrap_k(t1)
        out[3 * i + 1] = _wrap_k(t2)
        out[3 * i + 2] = _wrap_k(t3)
    return 0
