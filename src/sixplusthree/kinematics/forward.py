"""Forward kinematics (Section VI), vectorised: motor angles -> S_i -> platform pose and beta.

1. Per leg (:func:`leg_forward`): the five-bar (Appendix B, eq. B.1) puts the elbow E_i at the
   end of link i2 (angle theta_i2) and H_i at the end of link i6 (theta_i3), both in the plane
   of the five-bar (turned by theta_i1); G_i is at distance l_i7 from E_i and l_i5 from H_i (two
   solutions), and S_i = E_i - (l_i3 / l_i7) (G_i - E_i) (eq. A.16). The two solutions are
   labelled ``p``/``x`` exactly as :func:`sixplusthree.kinematics.leg.leg_inverse` labels the two
   roots of eq. (B.14) for that S_i; ``p`` is the working mode (the parallelogram for the paper's
   300/150/300/150 mm five-bar).
2. Platform from the three S_i (eqs. 1, 2): the platform plane contains the S_i, so
   n = +-(S_2 - S_1) x (S_3 - S_1) / |...|. In that plane, with the orthonormal basis
   a = (S_2 - S_1) / |S_2 - S_1|, b = n x a and origin S_1, the unknowns are the in-plane
   position c of O' and the angle phi of x' from a towards b; each platform revolute centre
   D_i = c + R(phi) d_i must lie at distance l_i4 from S_i: a planar 3-RPR direct problem
   (eq. 1 with eq. 2 satisfied by construction). Then Q = [x', y', n] with
   x' = cos(phi) a + sin(phi) b, and beta_i follows from the direction D_i -> S_i (eq. 36).

   * :func:`platform_newton` / :func:`forward_kinematics`: Newton's method on (c, phi) from a
     warm start, vectorised over N poses (for control see :mod:`.forward_fast`, ~35 us/call).
   * :mod:`.forward_global`: all real solutions without an initial guess (the sextic).

Units: m, rad. Motor angles in paper order (leg 1 theta1..3, leg 2, leg 3), shape (..., 9).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ForwardKinematicsError, InputError  # noqa: F401  (raised here; re-exported)
from ..geometry import RobotGeometry, dot
from ..orientation import wrap_angle as _wrap
from .leg import FIVEBAR_OPEN, OK

# Status codes of the platform solve (per pose); leg codes are those of .leg.
COLLINEAR = 10  # the three S_i are (nearly) collinear: the platform plane is undefined
NO_CONVERGENCE = 11  # Newton did not converge from the warm start
NO_SOLUTION = 12  # no real platform pose puts every d_i at l_i4 from S_i
FK_REASONS = {
    OK: "solved",
    FIVEBAR_OPEN: "the five-bar cannot close for these motor angles (|E_i H_i| out of [|l_i5 - l_i7|, l_i5 + l_i7])",
    COLLINEAR: "the centres S_i of the three spherical joints are collinear: the platform plane is undefined",
    NO_CONVERGENCE: "Newton's method did not converge from the initial guess",
    NO_SOLUTION: "no platform pose is compatible with the three S_i (no real solution)",
}






# ------------------------------------------------------------------------------------- legs
@dataclass(frozen=True)
class LegForward:
    """Leg forward kinematics, arrays (..., 3 legs[, 3]); angles rad, points m."""

    r: np.ndarray  # S_i (..., 3, 3)
    q_elbow: np.ndarray  # passive elbow (link i3 relative to link i2)
    q_knee: np.ndarray  # passive knee (link i5 relative to link i6)
    theta1_branch: np.ndarray  # +1 ('+': S_i on the +u_i side) or -1 ('-')
    elbow_branch: np.ndarray  # sign of q_elbow (+1 when >= 0); with theta1_branch it gives the elbow side
    fivebar_p: np.ndarray  # bool, True for the 'p' root (labels of leg_inverse)
    status: np.ndarray  # int (..., 3): OK or FIVEBAR_OPEN

    def labels(self) -> np.ndarray:
        """(..., 3) strings "+/outer/p" of the IK branch that reproduces these motor angles."""
        t1 = np.where(self.theta1_branch > 0, "+", "-")
        # the elbow is on the e1 side of F -> S when the sign of q_elbow agrees with theta1's (leg.py)
        el = np.where(self.theta1_branch * self.elbow_branch > 0, "outer", "inner")
        fb = np.where(self.fivebar_p, "p", "x")
        return np.char.add(np.char.add(np.char.add(np.char.add(t1, "/"), el), "/"), fb)


def _circle_points(Ex, Ey, Hx, Hy, rE, rH):
    """The two points G at distance rE from E and rH from H (2D, arrays). Returns (G1, G2, ok)."""
    dx, dy = Hx - Ex, Hy - Ey
    d2 = dx * dx + dy * dy
    d = np.sqrt(d2)
    ok = (d > 1e-15) & (d <= rE + rH) & (d >= abs(rE - rH))
    ds = np.where(d > 1e-15, d, 1.0)
    a = (rE * rE - rH * rH + d2) / (2.0 * ds)
    h = np.sqrt(np.maximum(rE * rE - a * a, 0.0))
    ux, uy = dx / ds, dy / ds
    bx, by = Ex + a * ux, Ey + a * uy
    return (bx - h * uy, by + h * ux), (bx + h * uy, by - h * ux), ok


def _p_score(t3, Gx, Gy, Ex, Ey):
    """<= 0 when theta3 is the 'p' root of eq. (B.14) for this G (rule of leg_inverse)."""
    s7 = np.arctan2(Gy - Ey, Gx - Ex)
    g = np.arctan2(Gy, Gx)
    other = 2.0 * g - t3  # the other root: H reflected across the line F G
    return np.abs(_wrap(t3 - s7)) - np.abs(_wrap(other - s7))


def leg_forward(geom: RobotGeometry, actuated, fivebar="p") -> LegForward:
    """S_i of every leg from the motor angles (..., 9) or (..., 3, 3) (rad).

    ``fivebar``: "p" (working mode), "x", or a sequence of three of them (per leg). The in-plane
    coordinates are (x along e_i1, y along u_i(theta_i1)), with F_i the origin.
    """
    th = np.asarray(actuated, dtype=float)
    th = th.reshape(th.shape[:-1] + (3, 3)) if th.shape[-1] == 9 else th
    t1, t2, t3 = th[..., 0], th[..., 1], th[..., 2]
    fb = np.array([fivebar] * 3 if isinstance(fivebar, str) else list(fivebar))
    if fb.shape != (3,) or not np.all(np.isin(fb, ("p", "x"))):
        raise InputError(f"fivebar must be 'p', 'x' or three of them, got {fivebar!r}")
    want_p = fb == "p"
    L = geom.legs
    Ex, Ey = L.l2 * np.cos(t2), L.l2 * np.sin(t2)
    Hx, Hy = L.l6 * np.cos(t3), L.l6 * np.sin(t3)
    (G1x, G1y), (G2x, G2y), ok = _circle_points(Ex, Ey, Hx, Hy, L.l7, L.l5)
    s1 = _p_score(t3, G1x, G1y, Ex, Ey)
    s2 = _p_score(t3, G2x, G2y, Ex, Ey)
    pick1 = np.where(want_p, s1 <= s2, s1 > s2)
    Gx, Gy = np.where(pick1, G1x, G2x), np.where(pick1, G1y, G2y)
    k = L.l3 / L.l7
    Sx, Sy = Ex - k * (Gx - Ex), Ey - k * (Gy - Ey)
    # 3D: u(theta1) = cos(theta1) u_0 + sin(theta1) e2_0  (u_0, e2_0 perpendicular to e1)
    c1, s1_ = np.cos(t1)[..., None], np.sin(t1)[..., None]
    u = c1 * geom.u_0 + s1_ * geom.e2_0
    if geom.planar_legs:
        r = geom.F + Sx[..., None] * geom.e1 + Sy[..., None] * u
    else:  # tilted e_i2 and S_i off the plane (geometry module doc): x along a_i, + h_i e_i2
        e2, _, a = geom.plane_frame(t1)
        r = geom.F + Sx[..., None] * a + Sy[..., None] * u + geom.S_offset[:, None] * e2
    q_e = _wrap(np.arctan2(Sy - Ey, Sx - Ex) - t2)
    q_k = _wrap(np.arctan2(Gy - Hy, Gx - Hx) - t3)
    score = np.where(pick1, s1, s2)
    status = np.where(ok, OK, FIVEBAR_OPEN)
    zero = ~ok
    return LegForward(
        r=np.where(zero[..., None], 0.0, r),
        q_elbow=np.where(zero, 0.0, q_e),
        q_knee=np.where(zero, 0.0, q_k),
        theta1_branch=np.where(Sy >= 0.0, 1, -1),
        elbow_branch=np.where(q_e >= 0.0, 1, -1),
        fivebar_p=score <= 0.0,
        status=status,
    )


# ------------------------------------------------------------------------------------- plane
@dataclass(frozen=True)
class PlaneProblem:
    """The in-plane (planar 3-RPR) problem of N point triples, for one sign of n.

    Arrays: origin S_1 (N, 3), a, b, n (N, 3); rho (N, 3 legs, 2) coordinates of S_i in (a, b).
    """

    origin: np.ndarray
    a: np.ndarray
    b: np.ndarray
    n: np.ndarray
    rho: np.ndarray
    collinear: np.ndarray  # (N,) bool


def plane_problem(r: np.ndarray, sign: np.ndarray | float = 1.0, tol: float = 1e-9) -> PlaneProblem:
    """Build the in-plane problem of S_i (N, 3, 3) with n = sign * unit((S2 - S1) x (S3 - S1)).

    ``sign`` is +-1 (scalar or (N,)). Collinear triples (sine of the angle at S_1 below ``tol``)
    are flagged; their arrays are filled with a harmless frame.
    """
    r = np.asarray(r, dtype=float)
    u1 = r[..., 1, :] - r[..., 0, :]
    u2 = r[..., 2, :] - r[..., 0, :]
    m = np.cross(u1, u2)
    l1 = np.linalg.norm(u1, axis=-1)
    lm = np.linalg.norm(m, axis=-1)
    collinear = lm <= tol * np.maximum(l1 * np.linalg.norm(u2, axis=-1), 1e-300)
    safe_l1 = np.where(l1 > 0, l1, 1.0)
    safe_lm = np.where(collinear, 1.0, lm)
    a = np.where(collinear[..., None], [1.0, 0.0, 0.0], u1 / safe_l1[..., None])
    n = np.where(collinear[..., None], [0.0, 0.0, 1.0], m / safe_lm[..., None])
    n = np.asarray(sign, dtype=float)[..., None] * n
    b = np.cross(n, a)
    w = r - r[..., :1, :]
    rho = np.stack([np.einsum("...ik,...k->...i", w, a), np.einsum("...ik,...k->...i", w, b)], axis=-1)
    return PlaneProblem(origin=r[..., 0, :], a=a, b=b, n=n, rho=rho, collinear=collinear)


def planar_residual(geom: RobotGeometry, rho, cx, cy, phi):
    """f_i = |c + R(phi) d_i - rho_i|^2 - l4^2 (m^2), and e_i = c + R d_i - rho_i. Broadcasts."""
    d = geom.d[:, :2]
    c, s = np.cos(phi)[..., None], np.sin(phi)[..., None]
    Rdx = c * d[:, 0] - s * d[:, 1]
    Rdy = s * d[:, 0] + c * d[:, 1]
    ex = cx[..., None] + Rdx - rho[..., 0]
    ey = cy[..., None] + Rdy - rho[..., 1]
    return ex * ex + ey * ey - geom.legs.l4**2, ex, ey, Rdx, Rdy


def _newton_step(f, ex, ey, Rdx, Rdy):
    """Newton step (dcx, dcy, dphi) of f_i(c, phi) = 0 by Cramer's rule; and a validity mask."""
    # rows: [2 ex, 2 ey, 2 (e . J R d)], J R d = (-Rdy, Rdx)
    A0, A1, A2 = 2.0 * ex, 2.0 * ey, 2.0 * (-ex * Rdy + ey * Rdx)
    m0 = A1[..., 1] * A2[..., 2] - A2[..., 1] * A1[..., 2]
    m1 = A0[..., 1] * A2[..., 2] - A2[..., 1] * A0[..., 2]
    m2 = A0[..., 1] * A1[..., 2] - A1[..., 1] * A0[..., 2]
    det = A0[..., 0] * m0 - A1[..., 0] * m1 + A2[..., 0] * m2
    good = np.abs(det) > 1e-300
    det = np.where(good, det, 1.0)
    f0, f1, f2 = f[..., 0], f[..., 1], f[..., 2]
    dx = (f0 * m0 - A1[..., 0] * (f1 * A2[..., 2] - A2[..., 1] * f2) + A2[..., 0] * (f1 * A1[..., 2] - A1[..., 1] * f2)) / det
    dy = (A0[..., 0] * (f1 * A2[..., 2] - A2[..., 1] * f2) - f0 * m1 + A2[..., 0] * (A0[..., 1] * f2 - f1 * A0[..., 2])) / det
    dp = (A0[..., 0] * (A1[..., 1] * f2 - f1 * A1[..., 2]) - A1[..., 0] * (A0[..., 1] * f2 - f1 * A0[..., 2]) + f0 * m2) / det
    return dx, dy, dp, good


def planar_newton(geom: RobotGeometry, rho, cx, cy, phi, tol: float = 1e-14, max_iter: int = 30,
                  monotone: bool = False):
    """Newton on f_i(c, phi) = 0 (3 x 3, Cramer's rule), vectorised. Returns (cx, cy, phi, err, ok).

    ``err`` = max |f_i| / (2 l4) (m, about the distance error), ``tol`` on it. With ``monotone``
    a step is taken only if it lowers err (halved up to 4 times otherwise): used to polish roots
    that are already accurate without letting a near-singular step jump to a neighbouring root.
    Converges quadratically away from type II singularities.
    """
    cx, cy, phi = (np.array(x, dtype=float) for x in (cx, cy, phi))
    scale = 2.0 * geom.l4
    f, ex, ey, Rdx, Rdy = planar_residual(geom, rho, cx, cy, phi)
    err = np.max(np.abs(f), axis=-1) / scale
    for _ in range(max_iter):
        active = err > tol
        if not np.any(active):
            break
        dx, dy, dp, good = _newton_step(f, ex, ey, Rdx, Rdy)
        step = active & good
        dp = np.clip(dp, -0.5, 0.5)  # keep the angle step inside one branch of the trig functions
        t = 1.0
        for _ in range(5 if monotone else 1):
            ncx, ncy, nphi = cx - t * dx, cy - t * dy, phi - t * dp
            nf, nex, ney, nRdx, nRdy = planar_residual(geom, rho, ncx, ncy, nphi)
            nerr = np.max(np.abs(nf), axis=-1) / scale
            take = step & (nerr < err) if monotone else step
            cx, cy, phi = np.where(take, ncx, cx), np.where(take, ncy, cy), np.where(take, nphi, phi)
            f = np.where(take[..., None], nf, f)
            ex, ey = np.where(take[..., None], nex, ex), np.where(take[..., None], ney, ey)
            Rdx, Rdy = np.where(take[..., None], nRdx, Rdx), np.where(take[..., None], nRdy, Rdy)
            err = np.where(take, nerr, err)
            step = step & ~take
            if not np.any(step):
                break
            t *= 0.5
        if monotone and not np.any(active & ~step & (err > tol)):
            break
    return cx, cy, _wrap(phi), err, err <= max(tol, 1e-12)


def pose_from_plane(geom: RobotGeometry, pp: PlaneProblem, cx, cy, phi):
    """(p (N, 3), Q (N, 3, 3), beta (N, 3)) from the in-plane solution (c, phi) of ``pp``.

    Arrays cx, cy, phi may carry extra trailing solution axes after N: then pp's arrays
    broadcast with a leading N.
    """
    ex = lambda v: v.reshape(v.shape[:1] + (1,) * (np.ndim(cx) - 1) + v.shape[1:])  # noqa: E731
    a, b, n, o = ex(pp.a), ex(pp.b), ex(pp.n), ex(pp.origin)
    c, s = np.cos(phi)[..., None], np.sin(phi)[..., None]
    xp = c * a + s * b
    yp = -s * a + c * b
    p = o + cx[..., None] * a + cy[..., None] * b
    Q = np.stack([xp, yp, np.broadcast_to(n, xp.shape)], axis=-1)
    _, exd, eyd, _, _ = planar_residual(geom, ex(pp.rho), cx, cy, phi)
    # direction D_i -> S_i is -e_i; in the platform frame rotate by -phi
    vx = -(np.cos(phi)[..., None] * exd + np.sin(phi)[..., None] * eyd)
    vy = -(-np.sin(phi)[..., None] * exd + np.cos(phi)[..., None] * eyd)
    beta = _wrap(np.arctan2(vy, vx) - geom.phi)
    return p, Q, beta


def plane_guess(pp: PlaneProblem, p0, Q0):
    """In-plane (c, phi) of a guess pose (p0 (N, 3), Q0 (N, 3, 3)) projected on the plane."""
    w = np.asarray(p0, dtype=float) - pp.origin
    x0 = np.asarray(Q0, dtype=float)[..., :, 0]
    return dot(w, pp.a), dot(w, pp.b), np.arctan2(dot(x0, pp.b), dot(x0, pp.a))


# ------------------------------------------------------------------------------------- Newton FK
@dataclass(frozen=True)
class ForwardResult:
    """FK of N poses (one solution each). p (N, 3) m, Q (N, 3, 3), beta (N, 3) rad."""

    position: np.ndarray
    rotation: np.ndarray
    beta: np.ndarray
    r: np.ndarray  # (N, 3, 3) S_i
    legs: LegForward
    status: np.ndarray  # (N,) int: OK, FIVEBAR_OPEN, COLLINEAR, NO_CONVERGENCE (then p, Q, beta are 0)
    leg: np.ndarray  # (N,) leg 1..3 that failed (0 if none or not a leg failure)
    residual: np.ndarray  # (N,) max |f_i| / (2 l4) ~ max | |D_i S_i| - l4 | (m)

    @property
    def ok(self) -> np.ndarray:
        """Per pose: True where the forward kinematics found the solution (``status == OK``)."""
        return self.status == OK


def platform_residual(geom: RobotGeometry, r, p, Q):
    """The full platform equations of S_i (..., 3, 3) at poses (p (..., 3), Q (..., 3, 3)), in m:
    (..., 6) = per leg (|S_i - D_i|^2 - l4^2) / (2 l4) and (S_i - D_i) . Q n_i, with D_i = p + Q d_i
    and n_i the axis of the platform revolute i4 (eq. 1 and 2 for any d_i and axis)."""
    s = np.asarray(r, dtype=float) - p[..., None, :] - np.einsum("...jk,ik->...ij", Q, geom.d)
    N = np.einsum("...jk,ik->...ij", Q, geom.platform_axes)
    L = geom.legs.l4
    f = (np.sum(s * s, axis=-1) - L**2) / (2.0 * L)
    return np.concatenate([f, np.sum(s * N, axis=-1)], axis=-1)


def platform_polish(geom: RobotGeometry, r, p, Q, tol: float = 1e-13, max_iter: int = 20):
    """Newton on the full platform equations (:func:`platform_residual`, 6 x 6) from poses
    (p (N, 3), Q (N, 3, 3)) near a solution: the route for a robot whose platform revolutes are
    tilted or whose d_i leave the platform plane (``not geom.planar_platform``), where the planar
    3-RPR problem is the nominal-plane approximation only. Q is updated by exp(delta) Q.

    Returns (p, Q, beta (N, 3), residual (N,) max |equation| m, ok (N,) residual <= 1e-12 m)."""
    from ..geometry import rotation_vector_matrix

    r = np.asarray(r, dtype=float)
    p, Q = np.array(p, dtype=float), np.array(Q, dtype=float)
    L = geom.legs.l4
    for _ in range(max_iter):
        Qd = np.einsum("...jk,ik->...ij", Q, geom.d)
        s = r - p[..., None, :] - Qd
        N = np.einsum("...jk,ik->...ij", Q, geom.platform_axes)
        res = np.concatenate([(np.sum(s * s, axis=-1) - L**2) / (2.0 * L), np.sum(s * N, axis=-1)], axis=-1)
        err = np.max(np.abs(res), axis=-1)
        if np.all(err <= tol):
            break
        # d s = -dp + Qd x delta; rows: d f_i = (-s . dp + (s x Qd) . delta) / l4,
        # d g_i = -N . dp + (N x (Qd + s)) . delta
        A = np.concatenate([np.concatenate([-s / L[:, None], np.cross(s, Qd) / L[:, None]], axis=-1),
                            np.concatenate([-N, np.cross(N, Qd + s)], axis=-1)], axis=-2)
        try:
            step = np.linalg.solve(A, -res[..., None])[..., 0]
        except np.linalg.LinAlgError:  # a singular pose in the batch (type II): least squares there
            step = np.einsum("...ij,...j->...i", np.linalg.pinv(A), -res)
        step = np.where((err > tol)[..., None], step, 0.0)
        p = p + step[..., :3]
        Q = np.einsum("...ij,...jk->...ik", rotation_vector_matrix(step[..., 3:]), Q)
    res = platform_residual(geom, r, p, Q)
    err = np.max(np.abs(res), axis=-1)
    local = np.einsum("...kj,...ik->...ij", Q, r - p[..., None, :]) - geom.d  # Q^T (S_i - p) - d_i
    beta = geom.beta_of(local)
    return p, Q, beta, err, err <= 1e-12


def platform_newton(geom: RobotGeometry, r, p0, Q0, tol: float = 1e-14, max_iter: int = 30):
    """Platform pose and beta from S_i (N, 3, 3) by Newton from a warm start (p0, Q0).

    The sign of n is the one nearer to the guess' normal Q0 z'. Returns
    (p, Q, beta, status (N,), residual (N,) m). With tilted platform revolutes or d_i off the
    platform plane (``not geom.planar_platform``) the planar solution is that of the nominal-plane
    approximation (d_i projected, axes z'), polished by :func:`platform_polish` on the full
    equations; a pose whose polish does not reach 1e-12 m is NO_CONVERGENCE.
    """
    r = np.asarray(r, dtype=float)
    pp0 = plane_problem(r, 1.0)
    sign = np.where(dot(pp0.n, np.asarray(Q0)[..., :, 2]) >= 0.0, 1.0, -1.0)
    pp = plane_problem(r, sign)
    cx, cy, phi = plane_guess(pp, p0, Q0)
    cx, cy, phi, err, ok = planar_newton(geom, pp.rho, cx, cy, phi, tol=tol, max_iter=max_iter)
    p, Q, beta = pose_from_plane(geom, pp, cx, cy, phi)
    if not geom.planar_platform:
        p, Q, beta, err, ok = platform_polish(geom, r, p, Q)
    status = np.where(pp.collinear, COLLINEAR, np.where(ok, OK, NO_CONVERGENCE))
    return p, Q, beta, status, err


def forward_kinematics(geom: RobotGeometry, actuated, p0, Q0, fivebar="p", tol: float = 1e-14) -> ForwardResult:
    """Batch FK with a warm start: motor angles (N, 9) rad, guesses p0 (N, 3) m, Q0 (N, 3, 3)."""
    th = np.atleast_2d(np.asarray(actuated, dtype=float))
    if th.shape[-1] != 9 or not np.all(np.isfinite(th)):
        raise InputError(f"need finite motor angles of shape (N, 9) (rad), got {th.shape}")
    n = th.shape[0]
    p0 = np.broadcast_to(np.asarray(p0, dtype=float), (n, 3))
    Q0 = np.broadcast_to(np.asarray(Q0, dtype=float), (n, 3, 3))
    lf = leg_forward(geom, th, fivebar)
    p, Q, beta, status, err = platform_newton(geom, lf.r, p0, Q0, tol=tol)
    leg_bad = np.any(lf.status != OK, axis=-1)
    status = np.where(leg_bad, FIVEBAR_OPEN, status)
    leg = np.where(leg_bad, np.argmax(lf.status != OK, axis=-1) + 1, 0)
    bad = status != OK  # failed poses: zeros, never NaN
    p, Q, beta = np.where(bad[:, None], 0.0, p), np.where(bad[:, None, None], 0.0, Q), np.where(bad[:, None], 0.0, beta)
    err = np.where(bad, 0.0, err)
    return ForwardResult(p, Q, beta, lf.r, lf, status, leg, err)
