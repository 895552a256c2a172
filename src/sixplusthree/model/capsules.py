"""Compiled kernels of the feasibility engine: the cylinders' world segments from tree
configurations, the distance bounds of cylinder pairs, and the leg limit quantities.

The same formulas as the numpy route of :mod:`sixplusthree.model.collision` (the vectorised
tree kinematics of :mod:`.tree_kinematics`, the sphere and capsule bounds of
``CollisionChecker``) and of ``FeasibilityChecker.leg_state`` (eq. 36, Appendix B), written
as loops over configurations and pairs that numba compiles (:mod:`sixplusthree.jit`): no
temporaries, no per-call numpy overhead, so one configuration costs a few microseconds instead
of milliseconds, and a batch costs what its arithmetic costs. Tests compare every kernel with
the numpy route (to 1e-12 m and rad) and the verdicts with all-pairs Coal. Without numba the
callers keep the numpy route (``HAVE_NUMBA`` False).

Bounds of a pair of cylinders (radius r, axis segment start + t d, t in [0, 1]):

* sphere bound: |c_a - c_b| - R_a - R_b - ``sphere_tol``, R = sqrt(h^2 + r^2) the radius of
  the ball around a cylinder of half length h, a lower bound everywhere;
* where that is below ``reach``: the capsule bound |x - y| - r_a - r_b (x, y the closest points
  of the axis segments, Ericson), a lower bound, and where that is below ``near`` an upper
  bound, the distance of two points of the cylinders (x and y moved towards each other across
  their axes by at most their radius), or the distance of the capsules inside the cylinders if
  smaller. Both closest points inside their segments: the two are equal, the exact distance.

Units: metres, radians.
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import HAVE_NUMBA, jit

if HAVE_NUMBA:
    import numba

    #: small helpers inlined into the kernels (a call with a dozen array arguments costs more
    #: than their arithmetic); _capsule is not inlined, so the sphere-bound loop stays tight
    _inline = numba.njit(cache=True, nogil=True, inline="always")
else:  # pragma: no cover - exercised where numba is absent
    _inline = jit

__all__ = ["HAVE_NUMBA", "tree_segments", "pair_bounds_dense", "pair_bounds_entries", "scatter_entries", "leg_quantities",
           "pair_clearance_entries", "speed_parts", "kinematic_bound"]


@_inline
def _clip01(x):
    return 0.0 if x < 0.0 else (1.0 if x > 1.0 else x)


@_inline
def _closest(p1x, p1y, p1z, ax, ay, az, p2x, p2y, p2z, bx, by, bz):
    """Closest points of segments p1 + s a and p2 + t b: (vx, vy, vz, s, t), v = x - y (the
    branches of ``collision.segment_closest_T``)."""
    rx, ry, rz = p1x - p2x, p1y - p2y, p1z - p2z
    a = ax * ax + ay * ay + az * az
    e = bx * bx + by * by + bz * bz
    f = bx * rx + by * ry + bz * rz
    c = ax * rx + ay * ry + az * rz
    b = ax * bx + ay * by + az * bz
    tiny = 1e-18
    a_s = a if a > tiny else 1.0
    e_s = e if e > tiny else 1.0
    den = a * e - b * b
    par = den <= 1e-12 * max(a * e, tiny)
    s = 0.0 if par else _clip01((b * f - c * e) / den)
    t = (b * s + f) / e_s
    if t < 0.0:
        s = _clip01(-c / a_s)
    elif t > 1.0:
        s = _clip01((b - c) / a_s)
    if not a > tiny:
        s = 0.0
    t = _clip01((b * s + f) / e_s)
    if not e > tiny:
        t = 0.0
    s = _clip01((b * t - c) / a_s) if a > tiny else 0.0
    return rx + ax * s - bx * t, ry + ay * s - by * t, rz + az * s - bz * t, s, t


@jit
def _capsule(start, d, ax, n, ga, gb, radius, inner_r, inner_half, near):
    """(lower, upper) of the distance of cylinders ga, gb at configuration n (arrays (N, G, 3))
    from their capsules (module docstring); upper inf where lower is not below ``near``."""
    vx, vy, vz, s, t = _closest(start[n, ga, 0], start[n, ga, 1], start[n, ga, 2], d[n, ga, 0], d[n, ga, 1], d[n, ga, 2],
                                start[n, gb, 0], start[n, gb, 1], start[n, gb, 2], d[n, gb, 0], d[n, gb, 1], d[n, gb, 2])
    ra, rb = radius[ga], radius[gb]
    lo = math.sqrt(vx * vx + vy * vy + vz * vz) - ra - rb
    if not lo < near:
        return lo, np.inf
    wx, wy, wz = vx, vy, vz
    for k in range(2):
        g = ga if k == 0 else gb
        r = ra if k == 0 else rb
        ux, uy, uz = ax[n, g, 0], ax[n, g, 1], ax[n, g, 2]
        vu = vx * ux + vy * uy + vz * uz
        px, py, pz = vx - vu * ux, vy - vu * uy, vz - vu * uz
        norm = math.sqrt(px * px + py * py + pz * pz)
        if norm > 1e-12:
            m = min(r, norm) / norm
            wx -= m * px
            wy -= m * py
            wz -= m * pz
    if s > 0.0 and s < 1.0 and t > 0.0 and t < 1.0:
        up = max(lo, 0.0)
    else:
        up = math.sqrt(wx * wx + wy * wy + wz * wz)
    # the capsules inside the cylinders (radius min(r, h), axis shortened by it at each end)
    ia, ib = inner_half[ga], inner_half[gb]
    cax = start[n, ga, 0] + 0.5 * d[n, ga, 0]
    cay = start[n, ga, 1] + 0.5 * d[n, ga, 1]
    caz = start[n, ga, 2] + 0.5 * d[n, ga, 2]
    cbx = start[n, gb, 0] + 0.5 * d[n, gb, 0]
    cby = start[n, gb, 1] + 0.5 * d[n, gb, 1]
    cbz = start[n, gb, 2] + 0.5 * d[n, gb, 2]
    uax, uay, uaz = ax[n, ga, 0], ax[n, ga, 1], ax[n, ga, 2]
    ubx, uby, ubz = ax[n, gb, 0], ax[n, gb, 1], ax[n, gb, 2]
    ix, iy, iz, _, _ = _closest(cax - ia * uax, cay - ia * uay, caz - ia * uaz, 2 * ia * uax, 2 * ia * uay, 2 * ia * uaz,
                                cbx - ib * ubx, cby - ib * uby, cbz - ib * ubz, 2 * ib * ubx, 2 * ib * uby, 2 * ib * ubz)
    inner = math.sqrt(ix * ix + iy * iy + iz * iz) - inner_r[ga] - inner_r[gb]
    return lo, min(up, inner)


@jit
def pair_bounds_dense(start, d, ax, cen, first, second, radius, sphere, inner_r, inner_half, sphere_tol, reach, near,
                      lower, upper, ask, close, safety, band, ask_all, row_min, row_close):
    """Bounds of every pair (first[k], second[k]) at every configuration, into ``lower`` and
    ``upper`` (N, P) (segments (N, G, 3) from :func:`tree_segments`: one configuration's
    cylinders stay in the cache while its pairs are bounded); ``ask`` (N, P) where the bounds
    straddle ``safety`` +- ``band`` (every entry with ``ask_all``: Coal decides there),
    ``close`` the verdict of the others (upper < safety - band). Per configuration over the
    entries not asked: ``row_min`` (N,) the smallest distance that decides the verdict (upper
    where close, else lower) and ``row_close`` (N,) any close. Returns the number asked."""
    N, P = lower.shape
    asked = 0
    for n in range(N):
        vmin = np.inf
        hit = False
        for k in range(P):
            ga, gb = first[k], second[k]
            rs = sphere[ga] + sphere[gb] + sphere_tol
            dx = cen[n, ga, 0] - cen[n, gb, 0]
            dy = cen[n, ga, 1] - cen[n, gb, 1]
            dz = cen[n, ga, 2] - cen[n, gb, 2]
            lo = math.sqrt(dx * dx + dy * dy + dz * dz) - rs
            up = np.inf
            if lo < reach:
                lo, up = _capsule(start, d, ax, n, ga, gb, radius, inner_r, inner_half, near)
            lower[n, k] = lo
            upper[n, k] = up
            a = ask_all or (lo < safety + band and up >= safety - band)
            ask[n, k] = a
            cl = (not a) and up < safety - band
            close[n, k] = cl
            asked += a
            if not a:
                v = up if cl else lo
                if v < vmin:
                    vmin = v
                hit = hit or cl
        row_min[n] = vmin
        row_close[n] = hit
    return asked


@jit
def pair_bounds_entries(start, d, ax, cen, rows, ks, first, second, radius, sphere, inner_r, inner_half, sphere_tol,
                        reach, near, lower, upper):
    """Bounds of the entries (configuration rows[e], pair ks[e]) into ``lower``, ``upper`` (E,)."""
    for e in range(rows.shape[0]):
        k, n = ks[e], rows[e]
        ga, gb = first[k], second[k]
        dx = cen[n, ga, 0] - cen[n, gb, 0]
        dy = cen[n, ga, 1] - cen[n, gb, 1]
        dz = cen[n, ga, 2] - cen[n, gb, 2]
        lo = math.sqrt(dx * dx + dy * dy + dz * dz) - (sphere[ga] + sphere[gb] + sphere_tol)
        if lo < reach:
            lower[e], upper[e] = _capsule(start, d, ax, n, ga, gb, radius, inner_r, inner_half, near)
        else:
            lower[e] = lo
            upper[e] = np.inf


@jit
def scatter_entries(rows, ks, lo, up, ex, close, lower, upper, exact, close_mask, row_min, row_close):
    """The (N, P) arrays of evaluated entries (configuration rows[e], pair ks[e]): ``lower``,
    ``upper`` inf and ``exact``, ``close_mask`` False where not evaluated, the entries' values
    elsewhere; per configuration ``row_min`` the smallest distance that decides the verdict
    (``lo`` where exact, else ``up`` where close, else ``lo``; inf without entries) and
    ``row_close`` whether any entry is close."""
    N, P = lower.shape
    for n in range(N):
        row_min[n] = np.inf
        row_close[n] = False
        for k in range(P):
            lower[n, k] = np.inf
            upper[n, k] = np.inf
            exact[n, k] = False
            close_mask[n, k] = False
    for e in range(rows.shape[0]):
        n, k = rows[e], ks[e]
        lower[n, k] = lo[e]
        upper[n, k] = up[e]
        exact[n, k] = ex[e]
        close_mask[n, k] = close[e]
        v = lo[e] if (ex[e] or not close[e]) else up[e]
        if v < row_min[n]:
            row_min[n] = v
        if close[e]:
            row_close[n] = True


@jit
def tree_segments(q, parent, kind, iq, axis, scale, Rp, tp, gjoint, gR, gt, ghalf, start, d, ax, cen):
    """World axis segments of every cylinder for configurations q (N, nq): ``start`` + t ``d``
    (t in [0, 1]), unit ``ax``, centre ``cen``, each (N, G, 3). Joints as read by
    :class:`~.tree_kinematics.TreeKinematics` (kind 0 free flyer, q = [x y z qx qy qz qw];
    1 revolute about the unit ``axis`` by scale x q[iq], after the placement Rp, tp); parents
    before children."""
    N = q.shape[0]
    nj = parent.shape[0]
    G = gjoint.shape[0]
    Rw = np.empty((nj, 3, 3))
    tw = np.empty((nj, 3))
    Rb = np.empty((3, 3))
    E = np.empty((3, 3))
    for n in range(N):
        for i in range(3):
            tw[0, i] = 0.0
            for j in range(3):
                Rw[0, i, j] = 1.0 if i == j else 0.0
        for jt in range(1, nj):
            p = parent[jt]
            for i in range(3):
                acc = tw[p, i]
                for m in range(3):
                    acc += Rw[p, i, m] * tp[jt, m]
                tw[jt, i] = acc
                for j in range(3):
                    acc = 0.0
                    for m in range(3):
                        acc += Rw[p, i, m] * Rp[jt, m, j]
                    Rb[i, j] = acc
            if kind[jt] == 0:
                o = iq[jt]
                x, y, z, w = q[n, o + 3], q[n, o + 4], q[n, o + 5], q[n, o + 6]
                nq = math.sqrt(x * x + y * y + z * z + w * w)
                x, y, z, w = x / nq, y / nq, z / nq, w / nq
                E[0, 0], E[0, 1], E[0, 2] = 1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)
                E[1, 0], E[1, 1], E[1, 2] = 2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)
                E[2, 0], E[2, 1], E[2, 2] = 2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)
                for i in range(3):
                    acc = tw[jt, i]
                    for m in range(3):
                        acc += Rb[i, m] * q[n, o + m]
                    tw[jt, i] = acc
            else:
                a = scale[jt] * q[n, iq[jt]]
                sa, ca = math.sin(a), 1.0 - math.cos(a)
                wx, wy, wz = axis[jt, 0], axis[jt, 1], axis[jt, 2]
                # exp([w] a) = I + sin(a) K + (1 - cos(a)) K^2 (Rodrigues)
                E[0, 0] = 1.0 - ca * (wy * wy + wz * wz)
                E[1, 1] = 1.0 - ca * (wx * wx + wz * wz)
                E[2, 2] = 1.0 - ca * (wx * wx + wy * wy)
                E[0, 1] = -sa * wz + ca * wx * wy
                E[1, 0] = sa * wz + ca * wx * wy
                E[0, 2] = sa * wy + ca * wx * wz
                E[2, 0] = -sa * wy + ca * wx * wz
                E[1, 2] = -sa * wx + ca * wy * wz
                E[2, 1] = sa * wx + ca * wy * wz
            for i in range(3):
                for j in range(3):
                    Rw[jt, i, j] = Rb[i, 0] * E[0, j] + Rb[i, 1] * E[1, j] + Rb[i, 2] * E[2, j]
        for g in range(G):
            jg = gjoint[g]
            h = ghalf[g]
            for i in range(3):
                c = tw[jg, i]
                z = 0.0
                for m in range(3):
                    c += Rw[jg, i, m] * gt[g, m]
                    z += Rw[jg, i, m] * gR[g, m, 2]
                ax[n, g, i] = z
                cen[n, g, i] = c
                start[n, g, i] = c - h * z
                d[n, g, i] = 2.0 * h * z


@_inline
def _angle(ax, ay, az, bx, by, bz):
    cx, cy, cz = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
    return math.atan2(math.sqrt(cx * cx + cy * cy + cz * cz), ax * bx + ay * by + az * bz)


@_inline
def _rotate(kx, ky, kz, ang, vx, vy, vz):
    """Rodrigues rotation of v by ang about the unit k (``geometry.rotate``)."""
    c, s = math.cos(ang), math.sin(ang)
    kv = kx * vx + ky * vy + kz * vz
    cx, cy, cz = ky * vz - kz * vy, kz * vx - kx * vz, kx * vy - ky * vx
    return (vx * c + cx * s + kx * kv * (1.0 - c), vy * c + cy * s + ky * kv * (1.0 - c), vz * c + cz * s + kz * kv * (1.0 - c))


@jit
def leg_quantities(q, iq_root, iq_legs, iq_beta, F, e1, e2_0, u_0, dpl, phi, l2, l3, l7, l4,
                   axis_distance, rho, s2_s7, spherical, normal, link2, link3, position, beta):
    """The leg limit quantities of ``FeasibilityChecker.leg_state`` for tree configurations q
    (N, nq), per configuration n and leg i: |S_i - axis_i| (``axis_distance``), |S_i - F_i|
    (``rho``), the angle of s_i2 and s_i7, the spherical-joint angle (link i3 against link i4),
    the five-bar normal e_i2, the unit directions of links i2 and i3 (each (N, 3) or (N, 3, 3));
    and the platform position (N, 3) and beta (N, 3). ``iq_legs`` (3, 5): the q indices of
    theta1, theta2, the elbow, theta3, the knee of each leg; geometry arrays per leg (eq. 36)."""
    N = q.shape[0]
    for n in range(N):
        o = iq_root
        px, py, pz = q[n, o], q[n, o + 1], q[n, o + 2]
        x, y, z, w = q[n, o + 3], q[n, o + 4], q[n, o + 5], q[n, o + 6]
        nq = math.sqrt(x * x + y * y + z * z + w * w)
        x, y, z, w = x / nq, y / nq, z / nq, w / nq
        Q00, Q01, Q02 = 1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)
        Q10, Q11, Q12 = 2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)
        Q20, Q21, Q22 = 2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)
        position[n, 0], position[n, 1], position[n, 2] = px, py, pz
        for i in range(3):
            beta[n, i] = q[n, iq_beta[i]]
            t1 = q[n, iq_legs[i, 0]]
            t2 = q[n, iq_legs[i, 1]]
            t23 = t2 + q[n, iq_legs[i, 2]]
            kx, ky, kz = e1[i, 0], e1[i, 1], e1[i, 2]
            nx, ny, nz = _rotate(kx, ky, kz, t1, e2_0[i, 0], e2_0[i, 1], e2_0[i, 2])
            ux, uy, uz = _rotate(kx, ky, kz, t1, u_0[i, 0], u_0[i, 1], u_0[i, 2])
            c2, s2 = math.cos(t2), math.sin(t2)
            c3, s3 = math.cos(t23), math.sin(t23)
            d2x, d2y, d2z = c2 * kx + s2 * ux, c2 * ky + s2 * uy, c2 * kz + s2 * uz
            d3x, d3y, d3z = c3 * kx + s3 * ux, c3 * ky + s3 * uy, c3 * kz + s3 * uz
            Fx, Fy, Fz = F[i, 0], F[i, 1], F[i, 2]
            Ex, Ey, Ez = Fx + l2[i] * d2x, Fy + l2[i] * d2y, Fz + l2[i] * d2z
            Sx, Sy, Sz = Ex + l3[i] * d3x, Ey + l3[i] * d3y, Ez + l3[i] * d3z
            Gx, Gy, Gz = Ex - l7[i] * d3x, Ey - l7[i] * d3y, Ez - l7[i] * d3z
            Dx = px + Q00 * dpl[i, 0] + Q01 * dpl[i, 1] + Q02 * dpl[i, 2]
            Dy = py + Q10 * dpl[i, 0] + Q11 * dpl[i, 1] + Q12 * dpl[i, 2]
            Dz = pz + Q20 * dpl[i, 0] + Q21 * dpl[i, 1] + Q22 * dpl[i, 2]
            wx, wy, wz = Sx - Fx, Sy - Fy, Sz - Fz
            we = wx * kx + wy * ky + wz * kz
            ax_, ay_, az_ = wx - we * kx, wy - we * ky, wz - we * kz
            axis_distance[n, i] = math.sqrt(ax_ * ax_ + ay_ * ay_ + az_ * az_)
            rho[n, i] = math.sqrt(wx * wx + wy * wy + wz * wz)
            s2x, s2y, s2z = Ex - Fx, Ey - Fy, Ez - Fz
            s2_s7[n, i] = _angle(s2x, s2y, s2z, Gx - Ex, Gy - Ey, Gz - Ez)
            l3x, l3y, l3z = Sx - Ex, Sy - Ey, Sz - Ez
            spherical[n, i] = _angle(l3x, l3y, l3z, Dx - Sx, Dy - Sy, Dz - Sz)
            normal[n, i, 0], normal[n, i, 1], normal[n, i, 2] = nx, ny, nz
            link2[n, i, 0], link2[n, i, 1], link2[n, i, 2] = s2x / l2[i], s2y / l2[i], s2z / l2[i]
            link3[n, i, 0], link3[n, i, 1], link3[n, i, 2] = l3x / l3[i], l3y / l3[i], l3z / l3[i]


@_inline
def _nmin(a, b):
    """np.minimum of two scalars (a NaN wins)."""
    if a != a:
        return a
    if b != b:
        return b
    return a if a < b else b


@_inline
def _nmax(a, b):
    """np.maximum of two scalars (a NaN wins)."""
    if a != a:
        return a
    if b != b:
        return b
    return a if a > b else b


@_inline
def _frame_rate(A, B, f, r, ga, gb, ra, rb):
    """Rate bound of a pair in frame f at row r: the speeds A + B reach of its two cylinders."""
    return (A[f, r, ga] + B[f, r, ga] * ra) + (A[f, r, gb] + B[f, r, gb] * rb)


@jit
def pair_clearance_entries(rows, cols, pos, lower, exact, C, need, has_need, A, B, first, second, primary, platform,
                           cut_first, cut_link3, translates, arm, leg, turn, reach, piece_reach, piece_cuts, radius, start, direction,
                           has_segments, safety, band, out):
    """The per-entry part of the workspace march's pair proof (``workspace.march.pair_clearance``,
    its numpy reference, same formulas and order) over its ladder of stretches: for each entry e
    (feasible row ``rows[e]``, pair ``cols[e]``, distance row ``pos[e]``), out[e] = the longest
    stretch (units of the ray parameter) over which the pair is proven to stay clear, from its
    slack (``lower``/``exact``, m) and, per rung j, the rates of the speed tables A[j] + B[j]
    reach (stretch ``C[j, row]``; frames world 0, platform 1, leg 2; (L, 3, M, G)), with the cut
    cylinder's pieces (``piece_cuts``, ``piece_reach``) where the whole proves less than
    ``need`` (or C[j]), and the longer stretch C[j + 1] (tables A[j + 1] + B[j + 1] reach, whole
    cylinders) where the whole stretch C[j] is proven; the pairs that ``translates`` (opposite
    sides of a parallelogram) also at most ``arm`` x the leg's five-bar angle rate ``turn[j]``
    (L, M, 3). The pieces' slacks are computed once per entry; the whole pair's bound over
    C[j + 1] is the next rung's, computed once."""
    npieces = piece_reach.shape[1]
    nl = C.shape[0]
    pslack = np.empty(npieces)
    for e in range(rows.shape[0]):
        r, p, ps = rows[e], cols[e], pos[e]
        lo = lower[ps, p]
        tlb = lo - band if exact[ps, p] else lo
        slack = _nmax(tlb - safety - band, 0.0)
        ga, gb = first[p], second[p]
        ra, rb = reach[ga], reach[gb]
        f = primary[p]
        have_pieces = False
        if cut_first[p]:
            gc, go = ga, gb
        else:
            gc, go = gb, ga
        result = -np.inf
        # the rates grow with the stretch, so once a rung is not proven over all of its stretch
        # (its pieces tried where they apply) the longer ones prove less: the ladder stops there
        # (the numpy route evaluates them all)
        for j in range(nl):
            rate = _frame_rate(A[j], B[j], f, r, ga, gb, ra, rb)
            if platform[p]:
                rate = _nmin(rate, _frame_rate(A[j], B[j], 1, r, ga, gb, ra, rb))
            tr = arm[p] * turn[j, r, leg[p]] if translates[p] else np.inf
            rate = _nmin(rate, tr)
            ce = C[j, r]
            best = _nmin(ce, slack / _nmax(rate, 1e-300))
            want = _nmin(need[e], ce) if has_need else ce
            cuttable = j < nl - 1 and has_segments and math.isfinite(lo) and cut_link3[p]
            if cuttable and best < want:
                if not have_pieces:
                    radii = radius[gc] + radius[go]
                    sbx, sby, sbz = start[0, go, ps], start[1, go, ps], start[2, go, ps]
                    dbx, dby, dbz = direction[0, go, ps], direction[1, go, ps], direction[2, go, ps]
                    dax, day, daz = direction[0, gc, ps], direction[1, gc, ps], direction[2, gc, ps]
                    for k in range(npieces):
                        t0, t1 = piece_cuts[gc, k], piece_cuts[gc, k + 1]
                        vx, vy, vz, _, _ = _closest(start[0, gc, ps] + t0 * dax, start[1, gc, ps] + t0 * day, start[2, gc, ps] + t0 * daz,
                                                    (t1 - t0) * dax, (t1 - t0) * day, (t1 - t0) * daz, sbx, sby, sbz, dbx, dby, dbz)
                        pslack[k] = _nmax(math.sqrt(vx * vx + vy * vy + vz * vz) - radii - safety - band, 0.0)
                    have_pieces = True
                piece_best = np.inf
                for k in range(npieces):
                    pr = (A[j, f, r, gc] + B[j, f, r, gc] * piece_reach[gc, k]) + (A[j, f, r, go] + B[j, f, r, go] * reach[go])
                    if platform[p]:
                        pr = _nmin(pr, (A[j, 1, r, gc] + B[j, 1, r, gc] * piece_reach[gc, k]) + (A[j, 1, r, go] + B[j, 1, r, go] * reach[go]))
                    pr = _nmin(pr, tr)
                    piece_best = _nmin(piece_best, pslack[k] / _nmax(pr, 1e-300))
                best = _nmax(best, _nmin(ce, piece_best))
            result = best if j == 0 else _nmax(result, best)
            if not best >= ce * (1.0 - 1e-9) and not (cuttable and best >= want):
                break
        out[e] = result


@jit
def ladder_link_rates(C, step, vS, a, rho, normal, link2, link3, uS, has_u, directional, e1, l2, l3, amin, rho_lo, rho_hi,
                      w1, w2, w3, o2, o3, dpsi):
    """The link rates of the pair proofs' ladder (``workspace.march._link_rates`` with ``psi``,
    the same formulas and order) for stretches C (L, M) and grid step ``step``: per rung l, row
    r and leg i the five-bar plane's turn w1, links i2's and i3's in-plane turns w2, w3, their
    whole angular speeds o2, o3 and the five-bar angle's rate dpsi (each (L, M, 3), rad per unit
    of the ray parameter). ``vS`` (M, 3) (already floored), a, rho (M, 3) m; normal, link2,
    link3 (M, 3, 3) unit vectors; ``uS`` (M, 3) S_i's velocity where ``has_u`` (the directional
    ranges of rho_i and a_i where ``directional``); e1 (3, 3); lengths and limits per leg (3,)."""
    L, M = C.shape
    inf = np.inf
    for lv in range(L):
        for r in range(M):
            s = C[lv, r]
            ux, uy, uz = uS[r, 0], uS[r, 1], uS[r, 2]
            un = math.sqrt(ux * ux + uy * uy + uz * uz)
            for i in range(3):
                v = vS[r, i]
                half = v * (0.5 * step)
                l2i, l3i = l2[i], l3[i]
                l2l3 = 2 * l2i * l3i
                lo, hi = rho_lo[i] - half, rho_hi[i] + half
                a_lb = _nmax(_nmax(a[r, i] - v * s, amin[i] - half), 1e-300)
                r1 = _nmin(_nmax(rho[r, i] - v * s, lo), hi)
                r2 = _nmin(_nmax(rho[r, i] + v * s, lo), hi)
                uw = 0.0
                if directional:
                    wx = l2i * link2[r, i, 0] + l3i * link3[r, i, 0]
                    wy = l2i * link2[r, i, 1] + l3i * link3[r, i, 1]
                    wz = l2i * link2[r, i, 2] + l3i * link3[r, i, 2]
                    we = wx * e1[i, 0] + wy * e1[i, 1] + wz * e1[i, 2]
                    rx, ry, rz = wx - we * e1[i, 0], wy - we * e1[i, 1], wz - we * e1[i, 2]
                    rn = _nmax(rho[r, i], 1e-300)
                    an_ = _nmax(a[r, i], 1e-300)
                    uw = abs(ux * (wx / rn) + uy * (wy / rn) + uz * (wz / rn))
                    ur = abs(ux * (rx / an_) + uy * (ry / an_) + uz * (rz / an_))
                    drho = _nmin(v * s, uw * s + un * v * s * s / (2.0 * _nmax(r1, 1e-300)))
                    da = _nmin(v * s, ur * s + un * v * s * s / (2.0 * a_lb))
                    a_lb = _nmax(_nmax(a[r, i] - da, amin[i] - half), 1e-300)
                    r1 = _nmin(_nmax(rho[r, i] - drho, lo), hi)
                    r2 = _nmin(_nmax(rho[r, i] + drho, lo), hi)
                c1 = _nmin(_nmax((l2i**2 + l3i**2 - r1**2) / l2l3, -1.0), 1.0)
                c2 = _nmin(_nmax((l2i**2 + l3i**2 - r2**2) / l2l3, -1.0), 1.0)
                sin_lb = _nmin(math.sqrt(1 - c1**2), math.sqrt(1 - c2**2))
                x1 = v / a_lb
                x2 = v / (l2i * sin_lb) if sin_lb > 0.0 else inf
                x3 = v / (l3i * sin_lb) if sin_lb > 0.0 else inf
                y2, y3 = _nmax(x1, x2), _nmax(x1, x3)
                if has_u:
                    grow = v * s
                    un_ = abs(ux * normal[r, i, 0] + uy * normal[r, i, 1] + uz * normal[r, i, 2])
                    ud2 = abs(ux * link2[r, i, 0] + uy * link2[r, i, 1] + uz * link2[r, i, 2])
                    ud3 = abs(ux * link3[r, i, 0] + uy * link3[r, i, 1] + uz * link3[r, i, 2])
                    p1 = _nmin(x1, (un_ + grow * x1) / a_lb)
                    p3 = _nmin(x3, _div(ud2 + grow * y2, l3i * sin_lb))
                    p2 = _nmin(x2, _div(ud3 + grow * y3, l2i * sin_lb))
                    y2, y3 = _nmin(y2, math.hypot(p1, p2)), _nmin(y3, math.hypot(p1, p3))
                    x1, x2, x3 = p1, p2, p3
                rate = v
                if directional:
                    rate = _nmin(v, uw + un * v * s / _nmax(r1, 1e-300))
                w1[lv, r, i], w2[lv, r, i], w3[lv, r, i] = x1, x2, x3
                o2[lv, r, i], o3[lv, r, i] = y2, y3
                dpsi[lv, r, i] = _nmin(x2 + x3, r2 * rate / _nmax(l2i * l3i * sin_lb, 1e-300))


@_inline
def _div(x, y):
    """x / y as numpy divides floats (x / 0: +-inf, 0 / 0: NaN)."""
    if y != 0.0:
        return x / y
    if x != x or x == 0.0:
        return np.nan
    return np.inf if x > 0.0 else -np.inf


@jit
def raise_clear(clear, rays, pairs, k, stretch, step, cap):
    """The march's proof store update (``workspace.march._PairProofs.update``, the same values):
    clear[rays[e], pairs[e]] = max(itself, k[e] + the whole grid steps inside ``stretch[e]``
    (units of the ray parameter; at most ``cap`` steps, ``step`` the grid step))."""
    for e in range(rays.shape[0]):
        add = np.int64(np.floor(_nmin(stretch[e] / step, cap) * (1.0 - 1e-12)))
        r, p = rays[e], pairs[e]
        v = k[e] + add
        if v > clear[r, p]:
            clear[r, p] = v


@jit
def clear_steps(clear, rays, k, out):
    """out[m] = max(min over pairs of clear[rays[m]] - k[m], 0): the grid steps ahead over which
    every pair of ray ``rays[m]`` is proven clear (``workspace.march._PairProofs.clear_steps``)."""
    P = clear.shape[1]
    for m in range(rays.shape[0]):
        r = rays[m]
        lo = clear[r, 0]
        for p in range(1, P):
            if clear[r, p] < lo:
                lo = clear[r, p]
        out[m] = max(lo - k[m], 0)


@jit
def speed_parts(kind, leg, h_radius, vS, vp, om, w1, w2, w3, o2, o3, A, B):
    """The speed tables of the march's pair proofs (``workspace.march.speed_tables`` with
    ``pieces``, the same values): per rung l, frame (world 0, platform 1, leg 2), row r and
    cylinder g, a point at distance x from its body's anchor moves at most at A + B x. ``kind``
    (G,) index into ``speed_bounds.BODY_KINDS`` (link1, link2, link6, link3, link5, platform;
    -1 fixed to the base), ``leg`` (G,) (-1: none); ``vS`` (M, 3), ``vp``, ``om`` (M,); the link
    rates (L, M, 3); A, B (L, 3, M, G)."""
    L, _, M, G = A.shape
    inf = np.inf
    for lv in range(L):
        for r in range(M):
            for g in range(G):
                k = kind[g]
                i = leg[g] if leg[g] >= 0 else 0
                a0 = a1 = a2 = 0.0
                b0 = b1 = b2 = 0.0
                if k == 0:  # link1
                    a1, a2 = inf, 0.0
                    b0 = w1[lv, r, i]
                elif k == 1:  # link2
                    a1 = inf
                    b0, b2 = o2[lv, r, i], w2[lv, r, i]
                elif k == 2:  # link6
                    a1 = inf
                    b0, b2 = o3[lv, r, i], w3[lv, r, i]
                elif k == 3:  # link3
                    a0, a2 = vS[r, i], vS[r, i]
                    b0, b1, b2 = o3[lv, r, i], o3[lv, r, i] + om[r], w3[lv, r, i]
                elif k == 4:  # link5
                    a0, a1, a2 = h_radius[i] * o3[lv, r, i], inf, h_radius[i] * w3[lv, r, i]
                    b0, b2 = o2[lv, r, i], w2[lv, r, i]
                elif k == 5:  # platform side
                    a0, a2 = vp[r], inf
                    b0 = om[r]
                else:  # fixed to the base
                    a1, a2 = inf, inf
                A[lv, 0, r, g], A[lv, 1, r, g], A[lv, 2, r, g] = a0, a1, a2
                B[lv, 0, r, g], B[lv, 1, r, g], B[lv, 2, r, g] = b0, b1, b2


@jit
def kinematic_bound(s, s1, vS, a, rho, spherical, normal, link2, link3, uS, has_u, omega, l2, l3, amin, rho_lo, rho_hi,
                    sph_range, out):
    """out[r] = min(s1[r], the stretch over which the spherical joints stay in range when the
    rate bounds hold over s[r]) per row r: ``workspace.march.safe_distance``'s B(s), the link i3
    rate o3 of ``workspace.march._link_rates`` (no grid step; with S_i's velocity ``uS`` where
    ``has_u``) per leg, the same formulas and order. Arrays per row (M,) or (M, 3) (legs) or
    (M, 3, 3) (leg unit vectors); the lengths and limits per leg (3,); m, rad."""
    M = s.shape[0]
    for r in range(M):
        best = np.inf
        for i in range(3):
            v = vS[r, i]
            sr = s[r]
            a_lb = _nmax(_nmax(a[r, i] - v * sr, amin[i]), 1e-300)
            r1 = _nmin(_nmax(rho[r, i] - v * sr, rho_lo[i]), rho_hi[i])
            r2 = _nmin(_nmax(rho[r, i] + v * sr, rho_lo[i]), rho_hi[i])
            l2i, l3i = l2[i], l3[i]
            l2l3 = 2 * l2i * l3i
            c1 = _nmin(_nmax((l2i**2 + l3i**2 - r1**2) / l2l3, -1.0), 1.0)
            c2 = _nmin(_nmax((l2i**2 + l3i**2 - r2**2) / l2l3, -1.0), 1.0)
            sin_lb = _nmin(math.sqrt(1 - c1**2), math.sqrt(1 - c2**2))
            w1 = v / a_lb
            w2 = v / (l2i * sin_lb) if sin_lb > 0.0 else np.inf
            w3 = v / (l3i * sin_lb) if sin_lb > 0.0 else np.inf
            o2 = _nmax(w1, w2)
            o3 = _nmax(w1, w3)
            if has_u:
                ux, uy, uz = uS[r, 0], uS[r, 1], uS[r, 2]
                grow = v * sr
                un = abs(ux * normal[r, i, 0] + uy * normal[r, i, 1] + uz * normal[r, i, 2])
                ud2 = abs(ux * link2[r, i, 0] + uy * link2[r, i, 1] + uz * link2[r, i, 2])
                p1 = _nmin(w1, (un + grow * w1) / a_lb)
                p3 = _nmin(w3, (ud2 + grow * o2) / (l3i * sin_lb)) if sin_lb > 0.0 else w3
                o3 = _nmin(o3, math.hypot(p1, p3))
            b = (sph_range[i] - spherical[r, i]) / (o3 + omega[r])
            best = _nmin(best, b) if i > 0 else b
        out[r] = _nmin(s1[r], best)
