"""All real forward-kinematic solutions without an initial guess (Section VI, the sextic).

Given the three S_i, for each sign of n the platform problem is the direct kinematics of a planar
3-RPR with all "leg lengths" l_i4 (see :mod:`.forward`): find (c, phi) with
f_i = |c + R(phi) d_i - rho_i|^2 - l4^2 = 0, i = 1..3. The differences f_i - f_1 (i = 2, 3) are
linear in c: A(phi) c = g(phi), with A, g trigonometric of degree 1 in phi. With
Delta = det A and N = adj(A) g (degree 2), substituting c = N / Delta into Delta^2 f_1 = 0 gives

    P(phi) = |N|^2 + 2 Delta N . w + Delta^2 (|w|^2 - l4^2) = 0,   w = R(phi) d_1 - rho_1,

a trigonometric polynomial of degree 3 (the degree-4 and 5 terms cancel): with z = exp(i phi),
z^3 P is the paper's sixth-order polynomial (equivalently, with the tangent half-angle
t = tan((phi - phi_0) / 2), (1 + t^2)^3 P is a real sextic in t). Its coefficients are obtained
exactly by the DFT of 8 samples of P.

Every real solution is a real root of P. Eigenvalues of the companion matrix of a near-double
root are only accurate to ~sqrt(eps), so realness is not decided from the eigenvalues: the real
roots are bracketed by the sign changes of P on the circle, sampled at 48 equal steps, at the
angles of the six eigenvalues and at the midpoints between consecutive ones (which separates
any two roots that their eigenvalues resolve), and refined by safeguarded Newton. For each root
phi, c follows from the linear equations, or, where A(phi) is ill conditioned (near the roots of
Delta, where P has close pairs of roots), from the circle f_1 = 0 along the singular direction
of A (both intersections, :func:`_centres`). Each (c, phi) is polished by Newton's method on the
3 x 3 system (steps accepted only if they lower the residual) and kept only if the original
equations hold to |f_i| / 2 l4 < 1e-12 m; duplicates are merged. If the triangle of the S_i
is congruent to that of the d_i, the platform has, besides the isolated solutions, a
one-parameter family of poses (all s_i4 parallel, a type II singularity), reported as
``degenerate`` (:func:`congruent`). At most 6 isolated solutions per sign of n, 12 in all.

A robot whose platform revolutes are tilted or whose d_i leave the platform plane
(``not geom.planar_platform``, per-leg ``d_axis_tilt`` / ``d_offset_z``) is no longer exactly a
planar 3-RPR: the sextic then solves the planar problem of the nominal-plane approximation (d_i
projected on the plane, axes along z') globally, and every solution is polished by Newton's
method on the full equations (:func:`.forward.platform_polish`: |S_i - D_i| = l_i4 and
(S_i - D_i) . Q n_i = 0); only those that satisfy them to 1e-12 m are kept, duplicates merged.
A real solution of the full equations with no approximate counterpart within Newton's basin (a
pair of solutions born by the deviations near a singularity) would be missed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..geometry import REFERENCE_POSITION, RobotGeometry
from ..orientation import rotation_angle
from .forward import (
    COLLINEAR,
    FIVEBAR_OPEN,
    NO_SOLUTION,
    OK,
    LegForward,
    PlaneProblem,
    _wrap,
    leg_forward,
    planar_newton,
    plane_problem,
    pose_from_plane,
)

N_SAMPLES = 8  # exact for a trigonometric polynomial of degree <= 3
MAX_SOLUTIONS = 12  # 6 per sign of n
ACCEPT_TOL = 1e-12  # m, on |f_i| / (2 l4), after Newton


def _linear_system(d, rho, phi, l4=None):
    """A (..., 2, 2), g (..., 2), w (..., 2) of the eliminated system at angles phi (...)."""
    c, s = np.cos(phi)[..., None], np.sin(phi)[..., None]
    Rdx = c * d[:, 0] - s * d[:, 1]  # (..., 3)
    Rdy = s * d[:, 0] + c * d[:, 1]
    ux, uy = Rdx - rho[..., 0], Rdy - rho[..., 1]  # R d_i - rho_i
    q = ux * ux + uy * uy
    if l4 is not None:  # per-leg l_i4: f_i - f_1 also holds l_14^2 - l_i4^2
        q = q - (np.asarray(l4) ** 2 - np.asarray(l4)[0] ** 2)  # exactly 0 for equal legs
    A = 2.0 * np.stack(
        [np.stack([(Rdx[..., 1] - Rdx[..., 0]) - (rho[..., 1, 0] - rho[..., 0, 0]),
                   (Rdy[..., 1] - Rdy[..., 0]) - (rho[..., 1, 1] - rho[..., 0, 1])], -1),
         np.stack([(Rdx[..., 2] - Rdx[..., 0]) - (rho[..., 2, 0] - rho[..., 0, 0]),
                   (Rdy[..., 2] - Rdy[..., 0]) - (rho[..., 2, 1] - rho[..., 0, 1])], -1)], -2)
    g = -np.stack([q[..., 1] - q[..., 0], q[..., 2] - q[..., 0]], -1)
    w = np.stack([ux[..., 0], uy[..., 0]], -1)
    return A, g, w


def sextic_value(d, l4, rho, phi):
    """P(phi) (see module docstring) and Delta(phi); rho (..., 3, 2), phi broadcast to (..., M)."""
    rho = rho[..., None, :, :]
    l4 = _per_leg_l4(l4)
    A, g, w = _linear_system(d, rho, phi, l4)
    det = A[..., 0, 0] * A[..., 1, 1] - A[..., 0, 1] * A[..., 1, 0]
    Nx = A[..., 1, 1] * g[..., 0] - A[..., 0, 1] * g[..., 1]
    Ny = -A[..., 1, 0] * g[..., 0] + A[..., 0, 0] * g[..., 1]
    P = Nx * Nx + Ny * Ny + 2.0 * det * (Nx * w[..., 0] + Ny * w[..., 1]) + det * det * (
        w[..., 0] ** 2 + w[..., 1] ** 2 - l4[0] * l4[0])
    return P, det


def _per_leg_l4(l4) -> np.ndarray:
    """l_i4 (3,) of a scalar (every leg) or of three values."""
    return np.broadcast_to(np.asarray(l4, dtype=float), (3,))


def sextic_coefficients(d, l4, rho):
    """Fourier coefficients C_k, k = -3..3 (..., 7), complex, of P(phi) = sum C_k exp(i k phi)."""
    phis = 2.0 * np.pi * np.arange(N_SAMPLES) / N_SAMPLES
    P, _ = sextic_value(d, l4, rho, np.broadcast_to(phis, rho.shape[:-2] + (N_SAMPLES,)))
    C = np.fft.fft(P, axis=-1) / N_SAMPLES
    return np.concatenate([C[..., 5:8], C[..., 0:4]], axis=-1)


T_OFFSET = 0.3  # rad: the tangent half-angle substitution is t = tan((phi - T_OFFSET) / 2)


def _half_angle_basis() -> np.ndarray:
    """(7 k, 7 powers) complex: (1 + it)^(3+k) (1 - it)^(3-k) e^{ik T_OFFSET}, k = -3..3, so that
    (1 + t^2)^3 P(phi) = Re(sum_k C_k basis_k(t)) with t = tan((phi - T_OFFSET) / 2)."""
    out = np.zeros((7, 7), dtype=complex)
    for i, k in enumerate(range(-3, 4)):
        poly = np.array([1.0 + 0j])
        for _ in range(3 + k):
            poly = np.convolve(poly, [1.0, 1j])  # ascending powers: 1 + i t
        for _ in range(3 - k):
            poly = np.convolve(poly, [1.0, -1j])
        out[i] = poly * np.exp(1j * k * T_OFFSET)
    return out


_BASIS = _half_angle_basis()


def root_angles(coef: np.ndarray) -> np.ndarray:
    """Angles (K, 6) of the roots of the sextic (eigenvalues of the real companion matrix of the
    half-angle polynomial); complex roots give the angle of their real part, NaN if infinite."""
    a = np.real(coef @ _BASIS)  # (K, 7) ascending powers of t
    lead = a[:, 6:7]
    small = np.abs(lead) <= 1e-13 * np.abs(a).max(axis=1, keepdims=True)
    lead = np.where(small, 1.0, lead)
    comp = np.zeros((a.shape[0], 6, 6))
    comp[:, 0, :] = -a[:, 5::-1] / lead
    comp[:, np.arange(1, 6), np.arange(5)] = 1.0
    t = np.linalg.eigvals(comp)
    ang = T_OFFSET + 2.0 * np.arctan(np.real(t))
    return np.where(small, np.nan, _wrap(ang))


def trig_eval(coef: np.ndarray, phi: np.ndarray):
    """P(phi) = Re sum_k C_k e^{ik phi} and dP/dphi; coef (..., 7) (k = -3..3) broadcasting
    against phi (...)."""
    w = np.exp(1j * phi)
    q = coef[..., 6] * np.ones_like(w)
    dq = np.zeros_like(q)
    for j in range(5, -1, -1):  # Horner: q(w) = sum_j coef_j w^j
        dq = dq * w + q
        q = q * w + coef[..., j]
    w3 = w**-3
    return np.real(w3 * q), np.real(1j * w3 * (w * dq - 3.0 * q))


def real_roots(coef: np.ndarray, n_uniform: int = 48):
    """All real roots phi of the trigonometric polynomials coef (K, 7), by bracketing.

    The circle is sampled at ``n_uniform`` equally spaced angles, at the angles of the six
    complex roots (:func:`root_angles`) and at the midpoints between consecutive ones, so that
    two close real roots, each approximated by its own eigenvalue, are separated by a sample.
    Every sign change of P between consecutive samples is refined by a safeguarded Newton
    iteration (Newton inside the bracket, bisection otherwise). Returns flat arrays
    (problem index (F,), phi (F,)).
    """
    K = coef.shape[0]
    ang = root_angles(coef)
    srt = np.sort(np.where(np.isnan(ang), np.inf, ang), axis=1)
    cnt = np.sum(np.isfinite(srt), axis=1, keepdims=True)
    nxt = np.roll(srt, -1, axis=1)
    nxt = np.where(np.arange(6) == cnt - 1, srt[:, :1] + 2.0 * np.pi, nxt)
    mid = 0.5 * (srt + nxt)
    hint = np.concatenate([srt, mid], axis=1)
    hint = np.where(np.isfinite(hint), _wrap(np.where(np.isfinite(hint), hint, 0.0)), -np.pi)
    uni = np.broadcast_to(-np.pi + 2.0 * np.pi * np.arange(n_uniform) / n_uniform, (K, n_uniform))
    samples = np.sort(np.concatenate([uni, hint], axis=1), axis=1)
    samples = np.concatenate([samples, samples[:, :1] + 2.0 * np.pi], axis=1)
    P, _ = trig_eval(coef[:, None, :], samples)
    sg = np.sign(P)
    change = (sg[:, :-1] * sg[:, 1:] < 0) | (sg[:, :-1] == 0)
    kk, jj = np.nonzero(change)
    lo, hi, Plo = samples[kk, jj], samples[kk, jj + 1], P[kk, jj]
    x = np.where(Plo == 0, lo, 0.5 * (lo + hi))
    slo = np.sign(Plo)
    act = np.flatnonzero(Plo != 0)  # brackets still being refined
    for _ in range(80):
        if act.size == 0:
            break
        xa, la, ha, sa = x[act], lo[act], hi[act], slo[act]
        Px, dPx = trig_eval(coef[kk[act]], xa)
        same = np.sign(Px) == sa
        la = np.where(same, xa, la)
        ha = np.where(same, ha, xa)
        ok = np.abs(dPx) > 1e-300
        xn = xa - Px / np.where(ok, dPx, 1.0)
        inside = ok & (xn > la) & (xn < ha)
        xn = np.where(Px == 0, xa, np.where(inside, xn, 0.5 * (la + ha)))
        done = (np.abs(xn - xa) <= 4e-16 * (1.0 + np.abs(xa))) | (ha - la <= 4e-16 * (1.0 + np.abs(xa)))
        x[act], lo[act], hi[act] = xn, la, ha
        act = act[~done]
    return kk, _wrap(x)


@dataclass(frozen=True)
class GlobalForward:
    """All real FK solutions of N problems, padded to 12 (``valid`` marks the real ones).

    position (N, 12, 3) m, rotation (N, 12, 3, 3), beta (N, 12, 3) rad, sign (N, 12) of n with
    respect to (S_2 - S_1) x (S_3 - S_1), residual (N, 12) m. Invalid entries are zeros.
    """

    position: np.ndarray
    rotation: np.ndarray
    beta: np.ndarray
    sign: np.ndarray
    residual: np.ndarray
    valid: np.ndarray
    count: np.ndarray  # (N,)
    status: np.ndarray  # (N,) OK, FIVEBAR_OPEN, COLLINEAR or NO_SOLUTION
    degenerate: np.ndarray  # (N,) bool: a one-parameter family of poses exists (type II)
    r: np.ndarray  # (N, 3, 3) S_i
    legs: LegForward | None = None


def _centres(d, l4, rho, phi):
    """In-plane positions c for real roots phi (F,) of problems with rho (F, 3, 2): two starts each.

    c is split along the singular vectors of A(phi) = U diag(s) V^T: the component along V_0
    is (U_0 . g) / s_0; the one along V_1 is (U_1 . g) / s_1 (Cramer's rule) when A is well
    conditioned, and otherwise comes from the circle f_1 = |c + w|^2 - l4^2 = 0 (both values,
    as at a rank-deficient A two poses can share phi). Returns (c_a (F, 2), c_b (F, 2), use_a,
    use_b); roots with A = 0 are dropped (they belong to the family of :func:`congruent`).
    """
    l4 = _per_leg_l4(l4)
    A, g, w = _linear_system(d, rho, phi, l4)
    U, sv, Vt = np.linalg.svd(A)
    scale = np.maximum(np.abs(A).max(axis=(-2, -1)), 1.0)
    ug = np.einsum("...ji,...j->...i", U, g)  # U^T g
    zero_A = sv[..., 0] <= 1e-9 * scale  # only at a congruent triangle (see congruent())
    t0 = ug[..., 0] / np.where(zero_A, 1.0, sv[..., 0])
    cond_ok = sv[..., 1] > 1e-2 * sv[..., 0]
    t1_cramer = ug[..., 1] / np.where(cond_ok, sv[..., 1], 1.0)
    v0, v1 = Vt[..., 0, :], Vt[..., 1, :]
    h = t0[..., None] * v0 + w  # c + w = t0 v0 + t1 v1 + w
    bq = np.sum(v1 * h, axis=-1)
    sq = np.sqrt(np.maximum(bq * bq - (np.sum(h * h, axis=-1) - l4[0] * l4[0]), 0.0))
    t1a = np.where(cond_ok, t1_cramer, -bq - sq)
    t1b = -bq + sq
    ca = t0[..., None] * v0 + t1a[..., None] * v1
    cb = t0[..., None] * v0 + t1b[..., None] * v1
    return ca, cb, ~zero_A, ~zero_A & ~cond_ok


def congruent(d, rho, tol: float = 1e-9) -> np.ndarray:
    """(K,) True where the triangle of the S_i (rho (K, 3, 2)) is congruent, with the same
    orientation, to the triangle of the d_i (d (3, 2)): then R(phi_0) d_i - rho_i is the same
    vector for every i at some phi_0, and every c with |c + R(phi_0) d_1 - rho_1| = l4 solves the
    platform problem: a one-parameter family (all s_i4 parallel, a set-two type II singularity).
    At phi_0, A = 0 and P has a root of even multiplicity, so it is detected here directly."""
    z = (rho[:, 1:, 0] - rho[:, :1, 0]) + 1j * (rho[:, 1:, 1] - rho[:, :1, 1])
    w = (d[1:, 0] - d[0, 0]) + 1j * (d[1:, 1] - d[0, 1])
    rot = z / w  # must be the same unit complex number for both edges
    return (np.abs(np.abs(rot[:, 0]) - 1.0) < tol) & (np.abs(rot[:, 1] - rot[:, 0]) < tol)


def solve_planes(geom: RobotGeometry, r: np.ndarray) -> GlobalForward:
    """All real platform poses (and beta) for S_i points r (N, 3, 3) m."""
    r = np.asarray(r, dtype=float).reshape(-1, 3, 3)
    N = r.shape[0]
    K = 2 * N  # problem k = 2 i + s: pose i, sign s (0: n = +m, 1: n = -m)
    L = geom.R_p  # length scale of the polynomial (conditioning only)
    d = geom.d[:, :2] / L
    l4 = geom.legs.l4 / L  # per leg (3,)
    sc = _Scaled(d, l4)
    pps = [plane_problem(r, s) for s in (1.0, -1.0)]
    collinear = pps[0].collinear
    rho = np.stack([pp.rho for pp in pps], axis=1).reshape(K, 3, 2) / L
    coef = sextic_coefficients(d, l4, rho)  # (K, 7)
    kk, phi = real_roots(coef)
    keep = ~collinear[kk // 2]
    kk, phi = kk[keep], phi[keep]
    ca, cb, use_a, use_b = _centres(d, l4, rho[kk], phi)
    degenerate = congruent(d, rho) & ~np.repeat(collinear, 2)
    kk = np.concatenate([kk[use_a], kk[use_b]])
    phi = np.concatenate([phi[use_a], phi[use_b]])
    c0 = np.concatenate([ca[use_a], cb[use_b]])
    cx, cy, phi, err, _ = planar_newton(sc, rho[kk], c0[:, 0], c0[:, 1], phi, tol=1e-15, max_iter=6, monotone=True)
    good = err * L < ACCEPT_TOL
    kk, cx, cy, phi, err = kk[good], cx[good] * L, cy[good] * L, phi[good], err[good] * L
    # de-duplicate within each problem: sort by (problem, phi), drop near-equal neighbours
    order = np.lexsort((phi, kk))
    kk, cx, cy, phi, err = kk[order], cx[order], cy[order], phi[order], err[order]
    dup = np.zeros(kk.shape, dtype=bool)
    for lag in range(1, 4):  # a duplicate lies within a few places of its original
        same = (kk[lag:] == kk[:-lag]) & (np.abs(_wrap(phi[lag:] - phi[:-lag])) < 1e-9) & (
            np.hypot(cx[lag:] - cx[:-lag], cy[lag:] - cy[:-lag]) < 1e-9) & ~dup[:-lag]
        dup[lag:] |= same
    kk, cx, cy, phi, err = kk[~dup], cx[~dup], cy[~dup], phi[~dup], err[~dup]
    # slot of each solution within its problem (at most 6 per sign)
    first = np.searchsorted(kk, kk, side="left")
    slot = np.arange(kk.size) - first
    ok = slot < 6
    kk, slot, cx, cy, phi, err = kk[ok], slot[ok], cx[ok], cy[ok], phi[ok], err[ok]
    pose, sgn = kk // 2, kk % 2
    col = 6 * sgn + slot
    position = np.zeros((N, MAX_SOLUTIONS, 3))
    rotation = np.zeros((N, MAX_SOLUTIONS, 3, 3))
    beta = np.zeros((N, MAX_SOLUTIONS, 3))
    for s_ in range(2):
        m = sgn == s_
        pp = pps[s_]
        sub = PlaneProblem(pp.origin[pose[m]], pp.a[pose[m]], pp.b[pose[m]], pp.n[pose[m]], pp.rho[pose[m]],
                           pp.collinear[pose[m]])
        p_, Q_, b_ = pose_from_plane(geom, sub, cx[m], cy[m], phi[m])
        position[pose[m], col[m]], rotation[pose[m], col[m]], beta[pose[m], col[m]] = p_, Q_, b_
    valid = np.zeros((N, MAX_SOLUTIONS), dtype=bool)
    valid[pose, col] = True
    residual = np.zeros((N, MAX_SOLUTIONS))
    residual[pose, col] = err
    if not geom.planar_platform:
        position, rotation, beta, residual, valid = _polish_exact(geom, r, position, rotation, beta, residual, valid)
    sign = np.where(valid, np.where(np.arange(MAX_SOLUTIONS) < 6, 1.0, -1.0), 0.0)
    count = valid.sum(axis=1)
    deg = degenerate.reshape(N, 2).any(axis=1)
    status = np.where(collinear, COLLINEAR, np.where((count == 0) & ~deg, NO_SOLUTION, OK))
    return GlobalForward(position, rotation, beta, sign, residual, valid, count, status, deg, r)


def _polish_exact(geom: RobotGeometry, r, position, rotation, beta, residual, valid):
    """Tilted platform revolutes or d_i off the platform plane: the sextic solved the planar
    problem of the nominal-plane approximation; polish each of its solutions by Newton on the full
    equations (:func:`.forward.platform_polish`), keep those that satisfy them to ACCEPT_TOL and
    merge the ones that reached the same pose."""
    from .forward import platform_polish

    n_idx, s_idx = np.nonzero(valid)
    if n_idx.size:
        p_, Q_, b_, err, ok = platform_polish(geom, r[n_idx], position[n_idx, s_idx], rotation[n_idx, s_idx])
        ok &= err < ACCEPT_TOL
        position[n_idx, s_idx], rotation[n_idx, s_idx], beta[n_idx, s_idx] = p_, Q_, b_
        residual[n_idx, s_idx] = err
        valid[n_idx, s_idx] = ok
    for k, j in zip(*np.nonzero(valid), strict=True):  # duplicates: the same pose reached twice
        for m in range(j):
            if valid[k, m] and np.max(np.abs(position[k, m] - position[k, j])) < 1e-9 and \
                    np.max(np.abs(rotation[k, m] - rotation[k, j])) < 1e-9:
                valid[k, j] = False
                break
    for a in (position, rotation, beta, residual):
        a[~valid] = 0.0
    return position, rotation, beta, residual, valid


class _Scaled:
    """Minimal stand-in of RobotGeometry for the scaled planar problem (d, l4 only)."""

    def __init__(self, d2, l4):
        from types import SimpleNamespace

        self.d = np.concatenate([d2, np.zeros((3, 1))], axis=1)
        self.legs = SimpleNamespace(l4=_per_leg_l4(l4))
        self.l4 = float(self.legs.l4[0] if np.all(self.legs.l4 == self.legs.l4[0]) else np.mean(l4))  # scale only


def forward_kinematics_all(geom: RobotGeometry, actuated, fivebar="p") -> GlobalForward:
    """All real FK solutions of motor angles (N, 9) or (9,) rad, five-bar branch ``fivebar``.

    Legs that cannot close give status FIVEBAR_OPEN (no solutions) for that pose.
    """
    th = np.atleast_2d(np.asarray(actuated, dtype=float))
    if th.shape[-1] != 9 or th.ndim != 2 or not np.all(np.isfinite(th)):
        raise InputError(f"need finite motor angles of shape (9,) or (N, 9) (rad), got {np.shape(actuated)}")
    lf = leg_forward(geom, th, fivebar)
    res = solve_planes(geom, lf.r)
    leg_bad = np.any(lf.status != OK, axis=-1)
    valid = res.valid & ~leg_bad[:, None]
    z = ~valid
    for a in (res.position, res.rotation, res.beta, res.sign, res.residual):
        a[z] = 0.0
    status = np.where(leg_bad, FIVEBAR_OPEN, res.status)
    return GlobalForward(res.position, res.rotation, res.beta, res.sign, res.residual, valid, valid.sum(axis=1),
                         status, res.degenerate & ~leg_bad, res.r, lf)


# ------------------------------------------------------------------------------------- scalar API
@dataclass(frozen=True)
class FKSolution:
    """One real FK solution: p (3,) m, Q (3, 3), beta (3,) rad; ``sign`` of n w.r.t.
    (S_2 - S_1) x (S_3 - S_1); ``residual`` max | |D_i S_i| - l4 | (m)."""

    position: np.ndarray
    rotation: np.ndarray
    beta: np.ndarray
    sign: float
    residual: float


def solutions(geom: RobotGeometry, actuated, fivebar="p") -> tuple[list[FKSolution], GlobalForward]:
    """Every real FK solution of one set of nine motor angles (rad), and the raw batch result.

    Raises ForwardKinematicsError naming the leg for a five-bar that cannot close, and for
    collinear S_i or no real solution. ``raw.degenerate[0]`` tells that a one-parameter family of
    (type II singular) poses exists besides the isolated solutions returned.
    """
    from .forward import FK_REASONS, ForwardKinematicsError

    th = np.asarray(actuated, dtype=float)
    if th.shape != (9,):
        raise InputError(f"need 9 motor angles (rad), got shape {th.shape}")
    res = forward_kinematics_all(geom, th, fivebar)
    st = int(res.status[0])
    if st == FIVEBAR_OPEN:
        leg = int(np.argmax(res.legs.status[0] != OK)) + 1
        raise ForwardKinematicsError(f"forward kinematics failed: leg {leg}: {FK_REASONS[st]}", leg=leg,
                                     reason=FK_REASONS[st])
    if st != OK:
        raise ForwardKinematicsError(f"forward kinematics failed: {FK_REASONS[st]}", reason=FK_REASONS[st])
    out = [FKSolution(res.position[0, j].copy(), res.rotation[0, j].copy(), res.beta[0, j].copy(),
                      float(res.sign[0, j]), float(res.residual[0, j])) for j in np.flatnonzero(res.valid[0])]
    return out, res


def select_working(sols: list[FKSolution], beta_limits=(0.0, np.pi), reference_position=REFERENCE_POSITION) -> int:
    """Index of the working solution among real FK solutions, without a warm start.

    Ranked by: beta inside ``beta_limits`` (the parameter set's redundancy.beta_limits), then the
    smallest rotation angle from the reference orientation Q = I (platform up), then the
    smallest distance from the reference position (Sec. VII-B). Raises ValueError if empty.
    """
    if not sols:
        raise ValueError("no solution to select from")
    lo, hi = beta_limits
    ref = np.asarray(reference_position, dtype=float)
    keys = []
    for s in sols:
        inside = bool(np.all((s.beta >= lo - 1e-9) & (s.beta <= hi + 1e-9)))
        keys.append((not inside, round(float(rotation_angle(s.rotation)), 9), float(np.linalg.norm(s.position - ref))))
    return int(min(range(len(sols)), key=lambda j: keys[j]))
