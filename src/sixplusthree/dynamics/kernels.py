"""Compiled kernels of the exact actuated dynamics (:mod:`.exact`, route "compiled").

One evaluation of the actuated terms (closure Jacobian, G, M_a, the closure drift gamma, c_a) is
some forty numpy calls of a few microseconds each when written with numpy; here it is two
kernels compiled by numba (:mod:`sixplusthree.jit`, optional) around Pinocchio's crba and
nonLinearEffects: :func:`stage_position` (the placements of the loops' joints from q, the
closure Jacobian by its non-zero entries, one LU of Jc[:, passive], G, M_a, the platform
Jacobian) and :func:`stage_velocity` (the joints' velocities and bias accelerations, gamma, the
bias G' theta', c_a + g_a and theta'').

Without numba the functions are plain Python (``HAVE_NUMBA`` False) and :class:`.exact.
ActuatedDynamics` uses its numpy batch route instead; the tests check that the compiled kernels,
their Python originals and the numpy and reference routes agree to rounding.

Notation (see :mod:`.closure`): for cut k with frames c1 (on joint j1) and c2 (on j2), R1 and p1
the placement of c1, p2 the origin of c2. Row r of the closure Jacobian is axis i of frame c1:
Jc[r] = R1[:, i]^T (velocity of the body-2 point at p2 - velocity of the body-1 point at p2)
per unit joint velocity (exact, assembled or not), and gamma[r] = R1[:, i]^T (a2 - a1) with a1,
a2 the classical accelerations of the two frame origins at zero joint acceleration (as
:func:`.exact.closure_drift`).
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import HAVE_NUMBA, jit

__all__ = ["HAVE_NUMBA", "solve", "stage_position", "stage_velocity", "terms_acceleration", "reflected_from_actuated"]


@jit
def _mm(A, B):
    """A @ B by loops (the sizes here are small: a BLAS call costs more than the product)."""
    n, m, p = A.shape[0], A.shape[1], B.shape[1]
    C = np.zeros((n, p))
    for i in range(n):
        for k in range(m):
            a = A[i, k]
            if a != 0.0:
                for j in range(p):
                    C[i, j] += a * B[k, j]
    return C


@jit
def _mtm(A, B):
    """A^T @ B by loops."""
    n, m, p = A.shape[1], A.shape[0], B.shape[1]
    C = np.zeros((n, p))
    for k in range(m):
        for i in range(n):
            a = A[k, i]
            if a != 0.0:
                for j in range(p):
                    C[i, j] += a * B[k, j]
    return C


@jit
def _mtv(A, x):
    m, n = A.shape
    y = np.zeros(n)
    for k in range(m):
        a = x[k]
        for i in range(n):
            y[i] += A[k, i] * a
    return y


@jit
def _lu_solve(A, B):
    """X with A X = B (A (n, n), B (n, m)) by Gaussian elimination with partial pivoting, on
    copies (numba's np.linalg calls cost more than these small solves)."""
    n, m = B.shape
    a = A.copy()
    x = B.copy()
    for c in range(n):
        piv = c
        best = abs(a[c, c])
        for r in range(c + 1, n):
            if abs(a[r, c]) > best:
                best = abs(a[r, c])
                piv = r
        if best == 0.0:
            raise np.linalg.LinAlgError("singular matrix")
        if piv != c:
            for j in range(n):
                a[c, j], a[piv, j] = a[piv, j], a[c, j]
            for j in range(m):
                x[c, j], x[piv, j] = x[piv, j], x[c, j]
        inv = 1.0 / a[c, c]
        for r in range(c + 1, n):
            f = a[r, c] * inv
            if f != 0.0:
                for j in range(c + 1, n):
                    a[r, j] -= f * a[c, j]
                for j in range(m):
                    x[r, j] -= f * x[c, j]
    for c in range(n - 1, -1, -1):
        inv = 1.0 / a[c, c]
        for j in range(m):
            s = x[c, j]
            for k in range(c + 1, n):
                s -= a[c, k] * x[k, j]
            x[c, j] = s * inv
    return x


@jit
def solve(A, b):
    """x with A x = b (small dense, LU with partial pivoting)."""
    return _lu_solve(A, b.reshape(-1, 1))[:, 0]


# ---- the simulator's stage: the loops' joints placed from q, sparse closure rows, one LU -------
#
# :func:`stage_position` and :func:`stage_velocity` read the model from two packed arrays built
# once by ``exact.StageTables`` (numba's dispatch costs per argument, and an array returned from
# a kernel costs more than the arithmetic here): I (int64) holds the sizes, the offsets and the
# integer tables, W (float64) the constant placements and every work array (read from Python
# through views). The joints are the "chain": every joint that carries a cut frame or the
# platform frame, and their ancestors, revolute about a joint axis (RX, RY, RZ) or a free flyer
# on the world; their placements, velocities and bias accelerations are computed here, so a
# stage needs only crba and nonLinearEffects from Pinocchio.

_RX, _RY, _RZ, _FREE = 0, 1, 2, 3
# I[0:_NH]: sizes, then the offsets of the tables in I and W
_NCH, _NCUT, _NR, _NV, _NA, _NPAS, _NENT, _NPF = range(8)
(_O_CHAIN, _O_CUT, _O_ROW, _O_ENT, _O_ACT, _O_PAS, _O_PIV, _O_PIVA, _O_PF,
 _W_CHAINF, _W_CUTF, _W_ENTC, _W_PFF, _W_RW, _W_TW, _W_R1, _W_P1, _W_P2, _W_E, _W_JC, _W_LU, _W_X, _W_G, _W_MG,
 _W_MA, _W_V, _W_ACC, _W_CB, _W_JP, _W_KIN, _W_GAM, _W_H, _W_LUA, _W_RHS) = range(8, 42)
_NH = 42


@jit
def _lu_factor(a, piv):
    """In-place LU with partial pivoting of a (n, n): a holds L (unit, below) and U, piv the row
    exchanges (LAPACK's getrf convention). Raises LinAlgError on an exactly singular matrix."""
    n = a.shape[0]
    for c in range(n):
        p = c
        best = abs(a[c, c])
        for r in range(c + 1, n):
            if abs(a[r, c]) > best:
                best = abs(a[r, c])
                p = r
        if best == 0.0:
            raise np.linalg.LinAlgError("singular matrix")
        piv[c] = p
        if p != c:
            for j in range(n):
                a[c, j], a[p, j] = a[p, j], a[c, j]
        inv = 1.0 / a[c, c]
        for r in range(c + 1, n):
            f = a[r, c]
            if f != 0.0:
                f *= inv
                a[r, c] = f
                for j in range(c + 1, n):
                    a[r, j] -= f * a[c, j]


@jit
def _lu_apply(a, piv, x):
    """Solve in place a_LU X = x (x (n, m)) with the factors of :func:`_lu_factor`."""
    n, m = x.shape
    for c in range(n):  # the row exchanges first: the factors' rows are in their final order
        p = piv[c]
        if p != c:
            for j in range(m):
                x[c, j], x[p, j] = x[p, j], x[c, j]
    for c in range(n):
        for r in range(c + 1, n):
            f = a[r, c]
            if f != 0.0:
                for j in range(m):
                    x[r, j] -= f * x[c, j]
    for c in range(n - 1, -1, -1):
        inv = 1.0 / a[c, c]
        for j in range(m):
            s = x[c, j]
            for k in range(c + 1, n):
                s -= a[c, k] * x[k, j]
            x[c, j] = s * inv


@jit
def _iv(I, slot, n, m):
    o = I[slot]
    return I[o:o + n * m].reshape((n, m))


@jit
def _wv(W, I, slot, n, m):
    o = I[slot]
    return W[o:o + n * m].reshape((n, m))


@jit
def _place_chain(q, I, W):
    """World placements (Rw (nch, 9) row-major, tw (nch, 3)) of the chain's joints at q, in W."""
    nch = I[_NCH]
    ch = _iv(I, _O_CHAIN, nch, 4)
    cf = _wv(W, I, _W_CHAINF, nch, 12)
    Rw = _wv(W, I, _W_RW, nch, 9)
    tw = _wv(W, I, _W_TW, nch, 3)
    Rm = np.empty(9)
    for j in range(nch):
        par, typ, iq = ch[j, 0], ch[j, 1], ch[j, 2]
        tm0 = tm1 = tm2 = 0.0
        if typ == _FREE:
            tm0, tm1, tm2 = q[iq], q[iq + 1], q[iq + 2]
            x, y, z, w = q[iq + 3], q[iq + 4], q[iq + 5], q[iq + 6]
            Rm[0] = 1.0 - 2.0 * (y * y + z * z)
            Rm[1] = 2.0 * (x * y - z * w)
            Rm[2] = 2.0 * (x * z + y * w)
            Rm[3] = 2.0 * (x * y + z * w)
            Rm[4] = 1.0 - 2.0 * (x * x + z * z)
            Rm[5] = 2.0 * (y * z - x * w)
            Rm[6] = 2.0 * (x * z - y * w)
            Rm[7] = 2.0 * (y * z + x * w)
            Rm[8] = 1.0 - 2.0 * (x * x + y * y)
        else:
            for a in range(9):
                Rm[a] = 0.0
            c, s = math.cos(q[iq]), math.sin(q[iq])
            a1, a2 = (typ + 1) % 3, (typ + 2) % 3
            Rm[4 * typ] = 1.0
            Rm[4 * a1] = c
            Rm[3 * a1 + a2] = -s
            Rm[3 * a2 + a1] = s
            Rm[4 * a2] = c
        # local placement (joint placement * joint motion) in j's slot, then the parent's times it
        for a in range(3):
            Rw[j, 3 * a] = cf[j, 3 * a] * Rm[0] + cf[j, 3 * a + 1] * Rm[3] + cf[j, 3 * a + 2] * Rm[6]
            Rw[j, 3 * a + 1] = cf[j, 3 * a] * Rm[1] + cf[j, 3 * a + 1] * Rm[4] + cf[j, 3 * a + 2] * Rm[7]
            Rw[j, 3 * a + 2] = cf[j, 3 * a] * Rm[2] + cf[j, 3 * a + 1] * Rm[5] + cf[j, 3 * a + 2] * Rm[8]
            tw[j, a] = cf[j, 9 + a] + cf[j, 3 * a] * tm0 + cf[j, 3 * a + 1] * tm1 + cf[j, 3 * a + 2] * tm2
        if par >= 0:
            _compose(Rw, tw, j, par)


@jit
def _compose(Rw, tw, j, par):
    """Rw[j], tw[j] (local) <- parent * local (on scalars: no temporary arrays)."""
    t0, t1, t2 = tw[j, 0], tw[j, 1], tw[j, 2]
    for b in range(3):
        l0, l1, l2 = Rw[j, b], Rw[j, 3 + b], Rw[j, 6 + b]
        for a in range(3):
            Rw[j, 3 * a + b] = Rw[par, 3 * a] * l0 + Rw[par, 3 * a + 1] * l1 + Rw[par, 3 * a + 2] * l2
    for a in range(3):
        tw[j, a] = tw[par, a] + Rw[par, 3 * a] * t0 + Rw[par, 3 * a + 1] * t1 + Rw[par, 3 * a + 2] * t2


@jit
def _frame(Rw, tw, j, ff, o, R, p, k):
    """R[k] (row-major) and p[k]: the world placement of a frame with placement ff[o:o+12] on
    chain joint j (-1: the world)."""
    for a in range(3):
        if j < 0:
            p[k, a] = ff[o + 9 + a]
            for b in range(3):
                R[k, 3 * a + b] = ff[o + 3 * a + b]
        else:
            p[k, a] = tw[j, a] + Rw[j, 3 * a] * ff[o + 9] + Rw[j, 3 * a + 1] * ff[o + 10] + Rw[j, 3 * a + 2] * ff[o + 11]
            for b in range(3):
                R[k, 3 * a + b] = Rw[j, 3 * a] * ff[o + b] + Rw[j, 3 * a + 1] * ff[o + 3 + b] + Rw[j, 3 * a + 2] * ff[o + 6 + b]


@jit
def _point_column(Rw, tw, typ, j, dof, x0, x1, x2):
    """(linear (3), angular (3)) velocity in world axes of the body point at x per unit velocity
    of dof ``dof`` of chain joint j (a revolute: about its axis; a free flyer: its local twist)."""
    if typ == _FREE:
        k = dof % 3
        u0, u1, u2 = Rw[j, k], Rw[j, 3 + k], Rw[j, 6 + k]  # column k of R
        if dof < 3:
            return u0, u1, u2, 0.0, 0.0, 0.0
        r0, r1, r2 = x0 - tw[j, 0], x1 - tw[j, 1], x2 - tw[j, 2]
    else:
        u0, u1, u2 = Rw[j, typ], Rw[j, 3 + typ], Rw[j, 6 + typ]  # the axis
        r0, r1, r2 = x0 - tw[j, 0], x1 - tw[j, 1], x2 - tw[j, 2]
    return u1 * r2 - u2 * r1, u2 * r0 - u0 * r2, u0 * r1 - u1 * r0, u0, u1, u2


@jit
def stage_position(q, M, theta_dot, I, W):
    """The position part of a stage at q (see the section comment): the chain's placements, the
    cut frames, the closure residual e, the closure Jacobian Jc (rows along the c1 axes, velocity
    of the c2 point on body 2 minus body 1), the LU of Jc[:, passive], G, M_a = G^T M G, the
    platform Jacobian Jp (LOCAL_WORLD_ALIGNED) and v = G theta', all in W. Returns max |e| (m)."""
    nch, ncut, nr, nv, na, npas, nent = I[_NCH], I[_NCUT], I[_NR], I[_NV], I[_NA], I[_NPAS], I[_NENT]
    _place_chain(q, I, W)
    ch = _iv(I, _O_CHAIN, nch, 4)
    cut = _iv(I, _O_CUT, ncut, 2)
    rows = _iv(I, _O_ROW, nr, 3)
    ent = _iv(I, _O_ENT, nent, 3)
    act = I[I[_O_ACT]:I[_O_ACT] + na]
    pas = I[I[_O_PAS]:I[_O_PAS] + npas]
    piv = I[I[_O_PIV]:I[_O_PIV] + npas]
    cutf = _wv(W, I, _W_CUTF, ncut, 24)
    entc = W[I[_W_ENTC]:I[_W_ENTC] + nent]
    Rw = _wv(W, I, _W_RW, nch, 9)
    tw = _wv(W, I, _W_TW, nch, 3)
    R1 = _wv(W, I, _W_R1, ncut, 9)
    p1 = _wv(W, I, _W_P1, ncut, 3)
    p2 = _wv(W, I, _W_P2, ncut, 3)
    e = W[I[_W_E]:I[_W_E] + nr]
    Jc = _wv(W, I, _W_JC, nr, nv)
    LU = _wv(W, I, _W_LU, nr, npas)
    X = _wv(W, I, _W_X, nr, na)
    G = _wv(W, I, _W_G, nv, na)
    MG = _wv(W, I, _W_MG, nv, na)
    Ma = _wv(W, I, _W_MA, na, na)
    v = W[I[_W_V]:I[_W_V] + nv]
    R2 = np.empty((ncut, 9))
    for k in range(ncut):
        _frame(Rw, tw, cut[k, 0], cutf[k], 0, R1, p1, k)
        _frame(Rw, tw, cut[k, 1], cutf[k], 12, R2, p2, k)
    emax = 0.0
    for r in range(nr):
        k, i = rows[r, 0], rows[r, 1]
        c0, c1, c2 = R1[k, i], R1[k, 3 + i], R1[k, 6 + i]
        x0, x1, x2 = p2[k, 0], p2[k, 1], p2[k, 2]
        er = c0 * (x0 - p1[k, 0]) + c1 * (x1 - p1[k, 1]) + c2 * (x2 - p1[k, 2])
        e[r] = er
        emax = max(emax, abs(er))
        for c in range(nv):
            Jc[r, c] = 0.0
        for n in range(rows[r, 2], rows[r + 1, 2] if r + 1 < nr else nent):
            j, dof = ent[n, 0], ent[n, 1]
            l0, l1, l2, _, _, _ = _point_column(Rw, tw, ch[j, 1], j, dof, x0, x1, x2)
            Jc[r, ent[n, 2]] += entc[n] * (c0 * l0 + c1 * l1 + c2 * l2)
    for r in range(nr):
        for c in range(npas):
            LU[r, c] = Jc[r, pas[c]]
        for c in range(na):
            X[r, c] = Jc[r, act[c]]
    _lu_factor(LU, piv)
    _lu_apply(LU, piv, X)
    for r in range(nv):
        for c in range(na):
            G[r, c] = 0.0
    for c in range(na):
        G[act[c], c] = 1.0
    for r in range(npas):
        for c in range(na):
            G[pas[r], c] = -X[r, c]
    for r in range(nv):
        for c in range(na):
            MG[r, c] = 0.0
        for k in range(nv):
            m = M[r, k]
            if m != 0.0:
                for c in range(na):
                    MG[r, c] += m * G[k, c]
    for i in range(na):
        for j in range(i, na):
            s = 0.0
            for r in range(nv):
                gi = G[r, i]
                if gi != 0.0:
                    s += gi * MG[r, j]
            Ma[i, j] = s
            Ma[j, i] = s
    for r in range(nv):
        s = 0.0
        for c in range(na):
            s += G[r, c] * theta_dot[c]
        v[r] = s
    # the platform frame: LOCAL_WORLD_ALIGNED Jacobian over its chain joints
    npf = I[_NPF]
    pf = _iv(I, _O_PF, npf, 3)
    pff = W[I[_W_PFF]:I[_W_PFF] + 13]
    Jp = _wv(W, I, _W_JP, 6, nv)
    if npf > 0:
        jf = int(pff[12])
        Rp = np.empty((1, 9))
        pp = np.empty((1, 3))
        _frame(Rw, tw, jf, pff, 0, Rp, pp, 0)
        for n in range(npf):
            j, dof, col = pf[n, 0], pf[n, 1], pf[n, 2]
            l0, l1, l2, a0, a1, a2 = _point_column(Rw, tw, ch[j, 1], j, dof, pp[0, 0], pp[0, 1], pp[0, 2])
            Jp[0, col], Jp[1, col], Jp[2, col] = l0, l1, l2
            Jp[3, col], Jp[4, col], Jp[5, col] = a0, a1, a2
    return emax


@jit
def stage_velocity(q, M, nle, tau, w, I, W):
    """The velocity part of a stage (after :func:`stage_position` at q and Pinocchio's
    nonLinearEffects at (q, v)): the chain's velocities and bias accelerations (zero joint
    acceleration), gamma = R1^T (a2 - a1) of the cut frame origins, G' theta' (-Jc[:, pas]^-1 gamma
    on the passive joints), the bias cb = G^T (M G' theta' + nle) (with the model's gravity in nle,
    so it holds g_a) and theta'' = M_a^-1 (tau - cb + G^T Jp^T w) in W (w (6,), zero for none)."""
    nch, ncut, nr, nv, na, npas = I[_NCH], I[_NCUT], I[_NR], I[_NV], I[_NA], I[_NPAS]
    ch = _iv(I, _O_CHAIN, nch, 4)
    cut = _iv(I, _O_CUT, ncut, 2)
    rows = _iv(I, _O_ROW, nr, 3)
    pas = I[I[_O_PAS]:I[_O_PAS] + npas]
    piv = I[I[_O_PIV]:I[_O_PIV] + npas]
    piva = I[I[_O_PIVA]:I[_O_PIVA] + na]
    Rw = _wv(W, I, _W_RW, nch, 9)
    tw = _wv(W, I, _W_TW, nch, 3)
    R1 = _wv(W, I, _W_R1, ncut, 9)
    p1 = _wv(W, I, _W_P1, ncut, 3)
    p2 = _wv(W, I, _W_P2, ncut, 3)
    LU = _wv(W, I, _W_LU, nr, npas)
    G = _wv(W, I, _W_G, nv, na)
    Ma = _wv(W, I, _W_MA, na, na)
    v = W[I[_W_V]:I[_W_V] + nv]
    acc = W[I[_W_ACC]:I[_W_ACC] + na]
    cb = W[I[_W_CB]:I[_W_CB] + na]
    Jp = _wv(W, I, _W_JP, 6, nv)
    kin = _wv(W, I, _W_KIN, nch, 12)  # omega, v_origin, alpha, a_origin (world)
    gam = _wv(W, I, _W_GAM, npas, 1)
    h = W[I[_W_H]:I[_W_H] + nv]
    LUa = _wv(W, I, _W_LUA, na, na)
    rhs = _wv(W, I, _W_RHS, na, 1)
    for j in range(nch):
        par, typ, iv = ch[j, 0], ch[j, 1], ch[j, 3]
        if typ == _FREE:  # on the world (checked when the tables are built)
            wl0, wl1, wl2 = v[iv + 3], v[iv + 4], v[iv + 5]
            vl0, vl1, vl2 = v[iv], v[iv + 1], v[iv + 2]
            w0 = Rw[j, 0] * wl0 + Rw[j, 1] * wl1 + Rw[j, 2] * wl2
            w1 = Rw[j, 3] * wl0 + Rw[j, 4] * wl1 + Rw[j, 5] * wl2
            w2 = Rw[j, 6] * wl0 + Rw[j, 7] * wl1 + Rw[j, 8] * wl2
            u0 = Rw[j, 0] * vl0 + Rw[j, 1] * vl1 + Rw[j, 2] * vl2
            u1 = Rw[j, 3] * vl0 + Rw[j, 4] * vl1 + Rw[j, 5] * vl2
            u2 = Rw[j, 6] * vl0 + Rw[j, 7] * vl1 + Rw[j, 8] * vl2
            kin[j, 0], kin[j, 1], kin[j, 2] = w0, w1, w2
            kin[j, 3], kin[j, 4], kin[j, 5] = u0, u1, u2
            kin[j, 6], kin[j, 7], kin[j, 8] = 0.0, 0.0, 0.0
            kin[j, 9], kin[j, 10], kin[j, 11] = w1 * u2 - w2 * u1, w2 * u0 - w0 * u2, w0 * u1 - w1 * u0
            continue
        qd = v[iv]
        a0, a1, a2 = Rw[j, typ] * qd, Rw[j, 3 + typ] * qd, Rw[j, 6 + typ] * qd
        if par < 0:
            kin[j, 0], kin[j, 1], kin[j, 2] = a0, a1, a2
            for c in range(3, 12):
                kin[j, c] = 0.0
            continue
        pw0, pw1, pw2 = kin[par, 0], kin[par, 1], kin[par, 2]
        r0, r1, r2 = tw[j, 0] - tw[par, 0], tw[j, 1] - tw[par, 1], tw[j, 2] - tw[par, 2]
        # v_o = v_o,par + w_par x r
        kin[j, 3] = kin[par, 3] + pw1 * r2 - pw2 * r1
        kin[j, 4] = kin[par, 4] + pw2 * r0 - pw0 * r2
        kin[j, 5] = kin[par, 5] + pw0 * r1 - pw1 * r0
        # a_o = a_o,par + alpha_par x r + w_par x (w_par x r)
        c0, c1, c2 = pw1 * r2 - pw2 * r1, pw2 * r0 - pw0 * r2, pw0 * r1 - pw1 * r0
        pa0, pa1, pa2 = kin[par, 6], kin[par, 7], kin[par, 8]
        kin[j, 9] = kin[par, 9] + pa1 * r2 - pa2 * r1 + pw1 * c2 - pw2 * c1
        kin[j, 10] = kin[par, 10] + pa2 * r0 - pa0 * r2 + pw2 * c0 - pw0 * c2
        kin[j, 11] = kin[par, 11] + pa0 * r1 - pa1 * r0 + pw0 * c1 - pw1 * c0
        # w = w_par + axis qd, alpha = alpha_par + w_par x axis qd
        kin[j, 0], kin[j, 1], kin[j, 2] = pw0 + a0, pw1 + a1, pw2 + a2
        kin[j, 6] = pa0 + pw1 * a2 - pw2 * a1
        kin[j, 7] = pa1 + pw2 * a0 - pw0 * a2
        kin[j, 8] = pa2 + pw0 * a1 - pw1 * a0
    # classical accelerations of the cut frame origins, gamma along the c1 axes
    acut = np.empty((ncut, 6))
    for k in range(ncut):
        for side in range(2):
            j = cut[k, side]
            x0, x1, x2 = (p1[k, 0], p1[k, 1], p1[k, 2]) if side == 0 else (p2[k, 0], p2[k, 1], p2[k, 2])
            if j < 0:
                acut[k, 3 * side], acut[k, 3 * side + 1], acut[k, 3 * side + 2] = 0.0, 0.0, 0.0
                continue
            w0, w1, w2 = kin[j, 0], kin[j, 1], kin[j, 2]
            r0, r1, r2 = x0 - tw[j, 0], x1 - tw[j, 1], x2 - tw[j, 2]
            c0, c1, c2 = w1 * r2 - w2 * r1, w2 * r0 - w0 * r2, w0 * r1 - w1 * r0
            al0, al1, al2 = kin[j, 6], kin[j, 7], kin[j, 8]
            acut[k, 3 * side] = kin[j, 9] + al1 * r2 - al2 * r1 + w1 * c2 - w2 * c1
            acut[k, 3 * side + 1] = kin[j, 10] + al2 * r0 - al0 * r2 + w2 * c0 - w0 * c2
            acut[k, 3 * side + 2] = kin[j, 11] + al0 * r1 - al1 * r0 + w0 * c1 - w1 * c0
    for r in range(nr):
        k, i = rows[r, 0], rows[r, 1]
        gam[r, 0] = (R1[k, i] * (acut[k, 3] - acut[k, 0]) + R1[k, 3 + i] * (acut[k, 4] - acut[k, 1])
                     + R1[k, 6 + i] * (acut[k, 5] - acut[k, 2]))
    _lu_apply(LU, piv, gam)  # G' theta' on the passive joints = -gam
    for r in range(nv):
        s = nle[r]
        for c in range(npas):
            s -= M[r, pas[c]] * gam[c, 0]
        h[r] = s
    wrench = w[0] != 0.0 or w[1] != 0.0 or w[2] != 0.0 or w[3] != 0.0 or w[4] != 0.0 or w[5] != 0.0
    for c in range(na):
        s = 0.0
        for r in range(nv):
            s += G[r, c] * h[r]
        cb[c] = s
        rhs[c, 0] = tau[c] - s
    if wrench:
        for r in range(nv):
            f = Jp[0, r] * w[0] + Jp[1, r] * w[1] + Jp[2, r] * w[2] + Jp[3, r] * w[3] + Jp[4, r] * w[4] + Jp[5, r] * w[5]
            if f != 0.0:
                for c in range(na):
                    rhs[c, 0] += G[r, c] * f
    for i in range(na):
        for j in range(na):
            LUa[i, j] = Ma[i, j]
    _lu_factor(LUa, piva)
    _lu_apply(LUa, piva, rhs)
    for c in range(na):
        acc[c] = rhs[c, 0]


@jit
def terms_acceleration(Ma, cb, tau, G, Jp, w):
    """theta'' = M_a^-1 (tau - cb + G^T Jp^T w) from stored terms (w (6,), zero for none)."""
    na, nv = Ma.shape[0], G.shape[0]
    rhs = np.empty((na, 1))
    for c in range(na):
        rhs[c, 0] = tau[c] - cb[c]
    if w[0] != 0.0 or w[1] != 0.0 or w[2] != 0.0 or w[3] != 0.0 or w[4] != 0.0 or w[5] != 0.0:
        f = _mtv(Jp, w)
        for c in range(na):
            s = 0.0
            for r in range(nv):
                s += G[r, c] * f[r]
            rhs[c, 0] += s
    return _lu_solve(Ma, rhs)[:, 0]


@jit
def reflected_from_actuated(G, Ma, Jp, red_v):
    """Lambda (6, 6) with beta held from the actuated terms: with K = [G[red_v]; Jp G] (9, 9) and
    Y = K^-1 [0; I_6] (9, 6), the twist map is H = G Y and Lambda = H^T M H = Y^T M_a Y
    (symmetrised): the beta-held Lambda of :func:`.reflected.lambda_from_terms` without its nv x nv solve."""
    nv, na = G.shape
    nb = red_v.shape[0]
    K = np.zeros((na, na))
    for i in range(nb):
        for c in range(na):
            K[i, c] = G[red_v[i], c]
    for r in range(6):
        for c in range(na):
            s = 0.0
            for j in range(nv):
                s += Jp[r, j] * G[j, c]
            K[nb + r, c] = s
    rhs = np.zeros((na, 6))
    for r in range(6):
        rhs[nb + r, r] = 1.0
    Y = _lu_solve(K, rhs)
    L = _mtm(Y, _mm(Ma, Y))
    return 0.5 * (L + L.T)


# ---- the paper's leg model (eqs. 41-42) and the torque law of eqs. (43)-(44) -----------------
#
# ``leg_tables`` packs the three five-joint leg models of :class:`.leg.LegModel` (revolute
# joints about a joint axis) into one float array, per leg and joint (_LEG_ROW floats): parent
# (-1 the world), axis, joint placement R (row-major) and t, mass, lever, rotational inertia
# about the centre of mass (row-major), armature; then per leg the five-bar lengths l2, l5, l6,
# l7 (leg i's own: a per-leg set's legs differ) and the gravity vector. M5 is the kinetic energy's Hessian from the bodies' Jacobians (what crba
# computes), g5 the potential's gradient (computeGeneralizedGravity).

_LEG_ROW = 28


def leg_tables(models, l2, l5, l6, l7) -> np.ndarray:
    """The packed tables of three five-joint leg models (Pinocchio models of revolute joints
    RX, RY or RZ, joints in depth-first order) and their five-bar lengths (m; each a number for
    every leg or three, one per leg); raises ValueError for another joint type."""
    rows = []
    for lm in models:
        for j in range(1, 6):
            kind = {"JointModelRX": 0, "JointModelRY": 1, "JointModelRZ": 2}.get(lm.joints[j].shortname())
            if kind is None:
                raise ValueError(f"leg joint {lm.names[j]} is a {lm.joints[j].shortname()}, not RX, RY or RZ")
            Y = lm.inertias[j]
            M = lm.jointPlacements[j]
            rows += [lm.parents[j] - 1, kind, *np.ravel(M.rotation), *M.translation, Y.mass, *Y.lever,
                     *np.ravel(Y.inertia), lm.armature[lm.joints[j].idx_v]]
    g = np.asarray(models[0].gravity.linear, dtype=float)
    lengths = np.broadcast_to(np.asarray([l2, l5, l6, l7], dtype=float).reshape(4, -1), (4, 3)).T  # (leg, l2 l5 l6 l7)
    return np.array(rows + [*np.ravel(lengths), *g], dtype=float)


@jit
def _rem(x):
    return x - _TWO_PI_K * np.round(x / _TWO_PI_K)


_TWO_PI_K = 2.0 * math.pi


@jit
def leg_torques(theta, e, de, acc, kp, kv, T, tau):
    """tau (9,) = M_i (theta_d'' + kv de + kp e) + tau_gi per leg, in place (acc = theta_d'', zero
    for eq. 44): :meth:`.leg.LegModel.evaluate` (five-bar closed in its plane, M_i = G_i^T M G_i,
    tau_gi = G_i^T g) for the three legs in one call. Returns 0, or 1 + leg where the five-bar
    cannot close, or 4 + leg where it is singular."""
    base = 3 * 5 * _LEG_ROW
    gv0, gv1, gv2 = T[base + 12], T[base + 13], T[base + 14]
    Rw = np.empty((5, 9))
    ow = np.empty((5, 3))
    M5 = np.empty((5, 5))
    g5 = np.empty(5)
    q = np.empty(5)
    vc = np.empty((5, 3))
    for leg in range(3):
        ol = base + 4 * leg
        l2, l5, l6, l7 = T[ol], T[ol + 1], T[ol + 2], T[ol + 3]
        t2, t3 = theta[3 * leg + 1], theta[3 * leg + 2]
        # the five-bar (LegModel._close)
        dx = l2 * math.cos(t2) - l6 * math.cos(t3)
        dy = l2 * math.sin(t2) - l6 * math.sin(t3)
        d = math.hypot(dx, dy)
        k = (d * d + l7 * l7 - l5 * l5) / (2.0 * l7 * d) if d > 0.0 else 2.0
        if not -1.0 <= k <= 1.0:
            return 1 + leg
        a = math.atan2(dy, dx)
        w = math.acos(k)
        ref = t3 + math.pi
        c1, c2 = a + w, a - w
        phi3 = c1 if abs(_rem(c1 - ref)) <= abs(_rem(c2 - ref)) else c2
        phi5 = math.atan2(dy - l7 * math.sin(phi3), dx - l7 * math.cos(phi3))
        phi3 = t3 + math.pi + _rem(phi3 - t3 - math.pi)
        phi5 = t2 + _rem(phi5 - t2)
        s2, co2, s3, co3 = math.sin(t2), math.cos(t2), math.sin(t3), math.cos(t3)
        s7, c7, s5, c5 = math.sin(phi3), math.cos(phi3), math.sin(phi5), math.cos(phi5)
        a11, a12, a21, a22 = l7 * s7, l5 * s5, -l7 * c7, -l5 * c5
        det = a11 * a22 - a12 * a21
        if abs(det) < 1e-12:
            return 4 + leg
        i11, i12, i21, i22 = a22 / det, -a12 / det, -a21 / det, a11 / det
        r2x, r2y = l2 * s2, -l2 * co2
        r3x, r3y = -l6 * s3, l6 * co3
        d32, d33 = i11 * r2x + i12 * r2y, i11 * r3x + i12 * r3y
        d52, d53 = i21 * r2x + i22 * r2y, i21 * r3x + i22 * r3y
        q[0], q[1], q[2], q[3], q[4] = theta[3 * leg], t2, phi3 - t2, t3, phi5 - t3
        # placements of the five joints
        for j in range(5):
            o = (leg * 5 + j) * _LEG_ROW
            par, typ = int(T[o]), int(T[o + 1])
            c, s = math.cos(q[j]), math.sin(q[j])
            b1, b2 = (typ + 1) % 3, (typ + 2) % 3
            Rm = np.zeros(9)
            Rm[4 * typ] = 1.0
            Rm[4 * b1] = c
            Rm[3 * b1 + b2] = -s
            Rm[3 * b2 + b1] = s
            Rm[4 * b2] = c
            for x in range(3):
                for y in range(3):
                    Rw[j, 3 * x + y] = (T[o + 2 + 3 * x] * Rm[y] + T[o + 3 + 3 * x] * Rm[3 + y]
                                        + T[o + 4 + 3 * x] * Rm[6 + y])
                ow[j, x] = T[o + 11 + x]
            if par >= 0:
                _compose(Rw, ow, j, par)
        for i in range(5):
            g5[i] = 0.0
            for j in range(5):
                M5[i, j] = 0.0
        # bodies: each joint's merged inertia; the joints that move body b are its ancestors
        for b in range(5):
            o = (leg * 5 + b) * _LEG_ROW
            m = T[o + 14]
            lx, ly, lz = T[o + 15], T[o + 16], T[o + 17]
            cx = ow[b, 0] + Rw[b, 0] * lx + Rw[b, 1] * ly + Rw[b, 2] * lz
            cy = ow[b, 1] + Rw[b, 3] * lx + Rw[b, 4] * ly + Rw[b, 5] * lz
            cz = ow[b, 2] + Rw[b, 6] * lx + Rw[b, 7] * ly + Rw[b, 8] * lz
            # world rotational inertia R I R^T
            Iw = np.empty(9)
            for x in range(3):
                for y in range(3):
                    s = 0.0
                    for u in range(3):
                        for v in range(3):
                            s += Rw[b, 3 * x + u] * T[o + 18 + 3 * u + v] * Rw[b, 3 * y + v]
                    Iw[3 * x + y] = s
            anc = np.empty(5, dtype=np.int64)
            na = 0
            j = b
            while j >= 0:
                anc[na] = j
                na += 1
                j = int(T[(leg * 5 + j) * _LEG_ROW])
            for n in range(na):
                j = anc[n]
                typ = int(T[(leg * 5 + j) * _LEG_ROW + 1])
                ax, ay, az = Rw[j, typ], Rw[j, 3 + typ], Rw[j, 6 + typ]
                rx, ry, rz = cx - ow[j, 0], cy - ow[j, 1], cz - ow[j, 2]
                vc[n, 0], vc[n, 1], vc[n, 2] = ay * rz - az * ry, az * rx - ax * rz, ax * ry - ay * rx
                g5[j] -= m * (vc[n, 0] * gv0 + vc[n, 1] * gv1 + vc[n, 2] * gv2)
            for n1 in range(na):
                j1 = anc[n1]
                t1 = int(T[(leg * 5 + j1) * _LEG_ROW + 1])
                a1x, a1y, a1z = Rw[j1, t1], Rw[j1, 3 + t1], Rw[j1, 6 + t1]
                w0 = Iw[0] * a1x + Iw[1] * a1y + Iw[2] * a1z
                w1 = Iw[3] * a1x + Iw[4] * a1y + Iw[5] * a1z
                w2 = Iw[6] * a1x + Iw[7] * a1y + Iw[8] * a1z
                for n2 in range(na):
                    j2 = anc[n2]
                    t2_ = int(T[(leg * 5 + j2) * _LEG_ROW + 1])
                    M5[j1, j2] += (m * (vc[n1, 0] * vc[n2, 0] + vc[n1, 1] * vc[n2, 1] + vc[n1, 2] * vc[n2, 2])
                                   + w0 * Rw[j2, t2_] + w1 * Rw[j2, 3 + t2_] + w2 * Rw[j2, 6 + t2_])
        for j in range(5):
            M5[j, j] += T[(leg * 5 + j) * _LEG_ROW + 27]
        # G (5 x 3): rows 0, 1, 3 the identity, row 2 (elbow) and row 4 (knee) from the five-bar
        G = np.zeros((5, 3))
        G[0, 0] = G[1, 1] = G[3, 2] = 1.0
        G[2, 1], G[2, 2] = d32 - 1.0, d33
        G[4, 1], G[4, 2] = d52, d53 - 1.0
        u = np.empty(3)
        for i in range(3):
            u[i] = kp * e[3 * leg + i] + kv * de[3 * leg + i] + acc[3 * leg + i]
        for i in range(3):
            s = 0.0
            for r in range(5):
                gri = G[r, i]
                if gri != 0.0:
                    s += gri * g5[r]
                    for c in range(5):
                        mrc = M5[r, c]
                        for k2 in range(3):
                            s += gri * mrc * G[c, k2] * u[k2]
            tau[3 * leg + i] = s
    return 0
