"""Batch collision distances of the robot's cylinders: numpy bounds first, Coal only near the margin.

The collision bodies are the cylinders of a Pinocchio ``GeometryModel`` (the URDF's collision
model, radius 7.5 mm, paper Section VII-A; or the ``full`` model of :func:`full_collision_model`,
which adds the prototype's motors, counterweights, rods and a base stand). For N tree
configurations at once:

1. :class:`TreeKinematics` places every joint by a vectorised forward kinematics of the opened
   tree (free-flyer root and revolute / mimic joints, read from the Pinocchio model, checked
   against ``pin.forwardKinematics`` in the tests), so no Python loop over configurations;
2. every registered pair gets a lower bound of its cylinder distance, first from the balls
   around the cylinders, then where that is small the distance of the two capsules that
   contain them (the analytic segment-segment distance minus the radii), and near the margin an
   upper bound, the distance of two points of the cylinders (the axes' closest points moved
   to the lateral surfaces; equal to the lower bound, so exact, when both closest points are
   inside the axis segments, as for links side by side);
3. only a pair whose bounds straddle the safety distance goes to Coal's ``distance``, after
   ``pin.updateGeometryPlacements`` of its configuration (the code, shapes, placements and
   request of ``pin.computeDistances``; the request without the cached GJK guess,
   :func:`geometry_data`).

The verdict "pair closer than the safety distance" is then the one of all-pairs Coal
``computeDistances`` (tested on 20,000 configurations, timed in ``analysis/bench_workspace.py``).
Units: metres.
"""

from __future__ import annotations

from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin

from ..orientation import quaternion_to_rotation

#: configurations per block of the pair bounds (their temporaries then stay in the CPU caches:
#: about 1.5x faster than one block of 4000, ``analysis/bench_workspace.py``)
CHUNK = 1000
#: m; margin of the float32 sphere bound (CollisionChecker._sphere_bound)
SPHERE_TOL = 1e-5
#: m; Coal's GJK cylinder distance differs from the exact one by at most ~1e-6 m
#: (default tolerance, /work/shared/notes): bounds closer than this to the margin go to Coal.
GJK_BAND = 1e-5


def geometry_data(gmodel: pin.GeometryModel) -> pin.GeometryData:
    """A ``pin.GeometryData`` whose Coal distance requests start GJK from Coal's default guess
    every call. Pinocchio enables the cached guess (the previous call's result for the pair),
    which makes a distance depend on the call history by up to ~1e-7 m (measured: 4.99994e-3
    vs 4.99999e-3 m for one pose of ``paper_workspace``), so a verdict within that of the
    safety distance could depend on which poses were checked before; without it the same
    configuration always gets the same verdict (the marches equal the plain march exactly)."""
    import warnings

    gdata = pin.GeometryData(gmodel)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # coal 3 keeps this switch, deprecated
        for req in gdata.distanceRequests:
            req.enable_cached_gjk_guess = False
    return gdata


# ------------------------------------------------------------------------------ tree kinematics


@dataclass(frozen=True)
class _Joint:
    index: int
    parent: int
    kind: str  # "free" or "revolute"
    iq: int  # first configuration index it reads
    axis: np.ndarray  # (3,) unit axis (revolute), local frame after the placement
    scale: float  # angle = scale * q[iq] (mimic multiplier folded in, offset in `placement`)
    placement: pin.SE3  # liMi at q[iq] = 0 (revolute) or at the identity (free flyer)

    @property
    def K(self) -> np.ndarray:
        w = self.axis
        return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])

    @property
    def K2(self) -> np.ndarray:
        return self.K @ self.K


def _apply_constant(R: np.ndarray, v: np.ndarray) -> np.ndarray:
    """R v for rotations R (3, 3, N) and a constant vector v (3,): (3, N); zero entries of v
    cost nothing (joint offsets are mostly along one axis)."""
    out = np.zeros(R.shape[::2])
    for j in range(3):
        if v[j] != 0.0:
            out += R[:, j] * v[j]
    return out


def _times_constant(R: np.ndarray, M: np.ndarray) -> np.ndarray:
    """R M for rotations R (3, 3, N) and a constant matrix M (3, 3): column by column, zero
    entries of M (placements are mostly axis permutations) skipped."""
    out = np.empty_like(R)
    for k in range(3):
        out[:, k] = _apply_constant(R, M[:, k])
    return out


def _coordinate_axis(w: np.ndarray) -> int | None:
    """k when the unit axis w is +-e_k (to 1e-12), else None."""
    k = int(np.argmax(np.abs(w)))
    return k if abs(abs(w[k]) - 1.0) < 1e-12 else None


class TreeKinematics:
    """Vectorised placement of every joint of a Pinocchio model with free-flyer and 1-DOF
    revolute (also mimic) joints: ``placements(Q)`` for configurations (N, nq).

    The joint motions are identified once from ``pin.forwardKinematics`` (the local placement at
    q = 0 and the rotation axis x multiplier), so mimic joints need no special case.
    """

    def __init__(self, model: pin.Model):
        self.model = model
        data = model.createData()
        q0 = pin.neutral(model)
        pin.forwardKinematics(model, data, q0)
        base = [pin.SE3(data.liMi[j]) for j in range(model.njoints)]
        joints: list[_Joint] = []
        for j in range(1, model.njoints):
            jm = model.joints[j]
            short = jm.shortname()
            if short == "JointModelFreeFlyer":
                joints.append(_Joint(j, model.parents[j], "free", jm.idx_q, np.zeros(3), 1.0, base[j]))
                continue
            q1 = q0.copy()
            q1[jm.idx_q] += 0.5
            pin.forwardKinematics(model, data, q1)
            M1 = data.liMi[j]
            if np.linalg.norm(M1.translation - base[j].translation) > 1e-12:
                raise NotImplementedError(f"joint {model.names[j]} ({short}) translates: only revolute joints are supported")
            w = pin.log3(base[j].rotation.T @ M1.rotation) / 0.5
            scale = float(np.linalg.norm(w))
            if scale < 1e-12:
                raise NotImplementedError(f"joint {model.names[j]} ({short}) does not move with q[{jm.idx_q}]")
            joints.append(_Joint(j, model.parents[j], "revolute", jm.idx_q, w / scale, scale, base[j]))
        self.joints = joints

    def components(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World rotations (njoints, 3, 3, N) and translations (njoints, 3, N), coordinates first
        (every operation is on contiguous length-N rows: the fast layout for small matrices)."""
        q = np.atleast_2d(np.asarray(q, dtype=float))
        n = q.shape[0]
        nj = self.model.njoints
        R = np.empty((nj, 3, 3, n))
        t = np.empty((nj, 3, n))
        R[0] = np.eye(3)[:, :, None]
        t[0] = 0.0
        for jt in self.joints:
            Rp, tp = R[jt.parent], t[jt.parent]
            Rb = _times_constant(Rp, jt.placement.rotation)
            tb = tp + _apply_constant(Rp, jt.placement.translation)
            if jt.kind == "free":
                Rq = np.moveaxis(quaternion_to_rotation(q[:, jt.iq + 3 : jt.iq + 7]), 0, -1)  # (3, 3, N)
                R[jt.index] = np.einsum("ijn,jkn->ikn", Rb, Rq)
                t[jt.index] = tb + np.einsum("ijn,jn->in", Rb, q[:, jt.iq : jt.iq + 3].T)
            else:
                a = jt.scale * q[:, jt.iq]
                k = _coordinate_axis(jt.axis)
                if k is not None:
                    # about +-e_k: two columns of Rb turn in their plane
                    i, j = (k + 1) % 3, (k + 2) % 3
                    sa, ca = np.sin(a) * np.sign(jt.axis[k]), np.cos(a)
                    Rn = R[jt.index]
                    Rn[:, k] = Rb[:, k]
                    Rn[:, i] = ca * Rb[:, i] + sa * Rb[:, j]
                    Rn[:, j] = ca * Rb[:, j] - sa * Rb[:, i]
                else:
                    sa, ca = np.sin(a), 1.0 - np.cos(a)
                    # Rb exp([w] a) = Rb + sin(a) Rb K + (1 - cos(a)) Rb K^2 (Rodrigues)
                    RK = np.einsum("ijn,jk->ikn", Rb, jt.K)
                    RK2 = np.einsum("ijn,jk->ikn", Rb, jt.K2)
                    R[jt.index] = Rb + sa * RK + ca * RK2
                t[jt.index] = tb
        return R, t

    def placements(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World rotations (njoints, N, 3, 3) and translations (njoints, N, 3) of every joint."""
        R, t = self.components(q)
        return np.moveaxis(R, -1, 1), np.moveaxis(t, -1, 1)


# ------------------------------------------------------------------------------ capsule distance


def segment_distance(p1: np.ndarray, d1: np.ndarray, p2: np.ndarray, d2: np.ndarray) -> np.ndarray:
    """Distance between segments p1 + s d1 and p2 + t d2 (s, t in [0, 1]); arrays (..., 3)."""
    m = lambda x: np.moveaxis(np.asarray(x, dtype=float), -1, 0)  # noqa: E731
    return segment_distance_T(m(p1), m(d1), m(p2), m(d2))


def segment_distance_T(p1: np.ndarray, d1: np.ndarray, p2: np.ndarray, d2: np.ndarray) -> np.ndarray:
    """:func:`segment_distance` with the coordinate axis first, arrays (3, ...) (contiguous
    component rows: the fast layout). Ericson's closest points, zero-length segments included."""
    vx, vy, vz, _, _ = segment_closest_T(p1, d1, p2, d2)
    return np.sqrt(vx * vx + vy * vy + vz * vz)


def segment_closest_T(p1: np.ndarray, d1: np.ndarray, p2: np.ndarray, d2: np.ndarray):
    """Closest points of segments p1 + s d1 and p2 + t d2, arrays (3, ...): the components of
    (p1 + s d1) - (p2 + t d2) and s, t in [0, 1]."""
    rx, ry, rz = p1[0] - p2[0], p1[1] - p2[1], p1[2] - p2[2]
    ax, ay, az = d1[0], d1[1], d1[2]
    bx, by, bz = d2[0], d2[1], d2[2]
    a = ax * ax + ay * ay + az * az
    e = bx * bx + by * by + bz * bz
    f = bx * rx + by * ry + bz * rz
    c = ax * rx + ay * ry + az * rz
    b = ax * bx + ay * by + az * bz
    tiny = 1e-18
    a_s = np.where(a > tiny, a, 1.0)
    e_s = np.where(e > tiny, e, 1.0)
    den = a * e - b * b
    par = den <= 1e-12 * np.maximum(a * e, tiny)
    s = np.where(par, 0.0, np.clip((b * f - c * e) / np.where(par, 1.0, den), 0.0, 1.0))
    t = (b * s + f) / e_s
    s = np.where(t < 0.0, np.clip(-c / a_s, 0.0, 1.0), np.where(t > 1.0, np.clip((b - c) / a_s, 0.0, 1.0), s))
    s = np.where(a > tiny, s, 0.0)
    t = np.clip((b * s + f) / e_s, 0.0, 1.0)
    t = np.where(e > tiny, t, 0.0)
    # with t clipped, s is the closest point of segment 1 to p2 + t d2
    s = np.where(a > tiny, np.clip((b * t - c) / a_s, 0.0, 1.0), 0.0)
    vx = rx + ax * s - bx * t
    vy = ry + ay * s - by * t
    vz = rz + az * s - bz * t
    return vx, vy, vz, s, t


# ------------------------------------------------------------------------------ cylinders


@dataclass(frozen=True)
class CylinderSet:
    """The cylinders of a GeometryModel and its registered pairs, as arrays."""

    names: tuple[str, ...]  # geometry names
    bodies: tuple[str, ...]  # name of the frame (link) each cylinder hangs on
    joint: np.ndarray  # (G,) parent joint index
    R_local: np.ndarray  # (G, 3, 3) placement in the joint frame
    t_local: np.ndarray  # (G, 3)
    radius: np.ndarray  # (G,)
    half_length: np.ndarray  # (G,)
    first: np.ndarray  # (P,) pair geometry indices
    second: np.ndarray  # (P,)
    shapes: tuple  # coal geometries, for the exact distance

    @property
    def n_pairs(self) -> int:
        return int(self.first.size)

    def pair_bodies(self, k: int) -> tuple[str, str]:
        return self.bodies[self.first[k]], self.bodies[self.second[k]]


def cylinder_set(model: pin.Model, gmodel: pin.GeometryModel) -> CylinderSet:
    names, bodies, joint, Rl, tl, rad, half, shapes = [], [], [], [], [], [], [], []
    for g in gmodel.geometryObjects:
        geo = g.geometry
        if not isinstance(geo, coal.Cylinder):
            raise NotImplementedError(f"collision geometry {g.name} is a {type(geo).__name__}; only cylinders are supported")
        names.append(g.name)
        bodies.append(model.frames[g.parentFrame].name)
        joint.append(g.parentJoint)
        Rl.append(g.placement.rotation.copy())
        tl.append(g.placement.translation.copy())
        rad.append(float(geo.radius))
        half.append(float(geo.halfLength))
        shapes.append(geo)
    pairs = np.array([(cp.first, cp.second) for cp in gmodel.collisionPairs], dtype=int).reshape(-1, 2)
    return CylinderSet(
        tuple(names), tuple(bodies), np.array(joint, dtype=int), np.array(Rl), np.array(tl), np.array(rad),
        np.array(half), pairs[:, 0].copy(), pairs[:, 1].copy(), tuple(shapes),
    )


@dataclass(frozen=True)
class PairDistances:
    """Per configuration and pair: bounds of the cylinder distance (m) and the verdict.

    ``lower`` <= d <= ``upper``; where Coal was asked (``exact``), lower == upper == d.
    ``close`` is d < safety distance (the all-pairs Coal verdict).
    """

    lower: np.ndarray  # (N, P)
    upper: np.ndarray  # (N, P)
    exact: np.ndarray  # (N, P) bool
    close: np.ndarray  # (N, P) bool
    n_coal_calls: int
    #: (3, G, N) world start point and direction (start + t d, t in [0, 1]) of every cylinder's
    #: axis segment, for callers that bound pieces of it (the march's clearance proofs)
    start: np.ndarray | None = None
    direction: np.ndarray | None = None

    def rows(self, idx: np.ndarray) -> PairDistances:
        """The configurations ``idx`` of these distances."""
        seg = (None, None) if self.start is None else (self.start[:, :, idx], self.direction[:, :, idx])
        return PairDistances(self.lower[idx], self.upper[idx], self.exact[idx], self.close[idx], 0, *seg)


class CollisionChecker:
    """Distances of every registered pair of cylinders for N tree configurations at once."""

    def __init__(self, model: pin.Model, gmodel: pin.GeometryModel, safety_distance: float, kinematics: TreeKinematics | None = None):
        self.model = model
        self.gmodel = gmodel
        self.safety = float(safety_distance)
        self.kin = kinematics or TreeKinematics(model)
        self.cyl = cylinder_set(model, gmodel)
        self._gdata = geometry_data(gmodel)  # Coal through Pinocchio: the computeDistances code path
        self._data = model.createData()
        self._sphere = np.hypot(self.cyl.half_length, self.cyl.radius)  # radius of the ball around each cylinder
        self._inner_radius = np.minimum(self.cyl.radius, self.cyl.half_length)
        self._inner_half = self.cyl.half_length - self._inner_radius

    def placements(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World rotations (N, G, 3, 3) and centres (N, G, 3) of the cylinders."""
        Rj, tj = self.kin.placements(q)
        return self._full_placements(Rj, tj)

    def _full_placements(self, Rj, tj):
        c = self.cyl
        Rg = Rj[c.joint]  # (G, N, 3, 3)
        tg = tj[c.joint]
        R = np.einsum("gnij,gjk->ngik", Rg, c.R_local)
        t = np.swapaxes(tg + np.einsum("gnij,gj->gni", Rg, c.t_local), 0, 1)
        return R, t

    def distances(self, q: np.ndarray, exact: str = "margin", pairs: np.ndarray | None = None, tight: float = 0.0) -> PairDistances:
        """Bounds and verdicts at tree configurations q (N, nq).

        ``exact="margin"``: Coal only for pairs whose bounds straddle the safety distance (the
        fast route); ``"all"``: Coal for every pair (a reference). ``pairs`` (N, P) bool: only
        these entries are evaluated (the caller has proven the others farther than the safety
        distance, e.g. the refined march); the others get lower = upper = inf, not close; the
        result then carries the axis segments. ``tight`` (m): pairs whose sphere bound is
        below the safety distance + ``tight`` get the capsule lower bound even when the sphere
        bound already clears them (a tighter bound for the march's proofs; same verdicts).
        """
        c = self.cyl
        q = np.atleast_2d(np.asarray(q, dtype=float))
        Rj, tj = self.kin.components(q)  # (nj, 3, 3, N), (nj, 3, N)
        J, z, tl = c.joint, c.R_local[:, :, 2], c.t_local
        axis = np.empty((3, J.size, Rj.shape[-1]))  # (3, G, N) world axis and centre of each cylinder
        cen = np.empty_like(axis)
        for i in range(3):
            Ri = Rj[J, i]  # (G, 3, N)
            axis[i] = Ri[:, 0] * z[:, 0, None] + Ri[:, 1] * z[:, 1, None] + Ri[:, 2] * z[:, 2, None]
            cen[i] = Ri[:, 0] * tl[:, 0, None] + Ri[:, 1] * tl[:, 1, None] + Ri[:, 2] * tl[:, 2, None] + tj[J, i]
        h = c.half_length[None, :, None]
        n = cen.shape[-1]
        start = np.ascontiguousarray(cen - h * axis).reshape(3, -1)  # (3, G * N): flat gathers
        d = np.ascontiguousarray(2.0 * h * axis).reshape(3, -1)
        axis = np.ascontiguousarray(axis).reshape(3, -1)
        cen = np.ascontiguousarray(cen)
        if pairs is not None:
            pairs = np.asarray(pairs, dtype=bool)
            if pairs.shape != (n, c.n_pairs):
                raise ValueError(f"pair mask of shape {pairs.shape}, expected {(n, c.n_pairs)}")
            return self._masked_distances(q, cen.reshape(3, -1), start, d, axis, pairs, exact, tight)
        reach = self._reach(exact, tight)
        # (P, N) storage (contiguous per pair), returned as (N, P) views
        lower = np.empty((c.n_pairs, n))
        upper = np.empty((c.n_pairs, n))
        exact_mask = np.zeros((c.n_pairs, n), dtype=bool)
        G = c.radius.size
        cen3, start3, d3, axis3 = cen, start.reshape(3, G, n), d.reshape(3, G, n), axis.reshape(3, G, n)
        calls = 0
        for i0 in range(0, n, CHUNK):
            i1 = min(n, i0 + CHUNK)
            part = [np.ascontiguousarray(x[:, :, i0:i1]) for x in (cen3, start3, d3, axis3)] if (i0, i1) != (0, n) else (cen3, start3, d3, axis3)
            lo, up = lower[:, i0:i1], upper[:, i0:i1]
            self._dense_bounds(*part, reach, lo, up)
            ask = self._ask(lo, up, exact)
            ks, cols = np.nonzero(ask.T)[::-1]  # by configuration
            lo[ks, cols] = up[ks, cols] = self._coal_distances(q, i0 + cols, ks)
            calls += ks.size
            exact_mask[:, i0:i1] = ask
        close = np.where(exact_mask, lower < self.safety, upper < self.safety - GJK_BAND)
        return PairDistances(lower.T, upper.T, exact_mask.T, close.T, calls)

    def _reach(self, exact: str, tight: float) -> float:
        """m: below this sphere bound a pair gets its capsule bounds (every pair for
        ``exact="all"``)."""
        return self.safety + GJK_BAND + (tight if exact == "margin" else 10.0)

    def _ask(self, lower: np.ndarray, upper: np.ndarray, exact: str) -> np.ndarray:
        """Where Coal decides: GJK's cylinder distance is within ~1e-6 m of the true one, so
        within GJK_BAND of the safety distance the bounds cannot tell its verdict (every entry
        for ``exact="all"``)."""
        if exact != "margin":
            return np.ones(lower.shape, dtype=bool)
        return (lower < self.safety + GJK_BAND) & (upper >= self.safety - GJK_BAND)

    def _sphere_bound(self, cen32: np.ndarray, ia, ib, ga, gb, out: np.ndarray | None = None) -> np.ndarray:
        """|c_a - c_b| - R_a - R_b - SPHERE_TOL (m, float64; R = sqrt(h^2 + r^2), the radius of
        the ball around a cylinder of half length h and radius r), a lower bound of
        the distance of cylinders ``ga`` and ``gb``, from their centres: columns ``ia``, ``ib``
        of ``cen32`` (3, ...), float32 (half the memory traffic of the largest arrays of the
        route; its rounding, < 1e-6 m for coordinates of a few metres, is inside SPHERE_TOL)."""
        dc = np.take(cen32, ia, axis=1) - np.take(cen32, ib, axis=1)
        r = np.sqrt(dc[0] * dc[0] + dc[1] * dc[1] + dc[2] * dc[2]).astype(float)
        sph = self._sphere[ga] + self._sphere[gb] + SPHERE_TOL
        return np.subtract(r, sph[:, None] if r.ndim == 2 else sph, out=out)

    def _dense_bounds(self, cen, start, d, axis, reach: float, lower: np.ndarray, upper: np.ndarray) -> None:
        """Lower and upper bounds, written into ``lower``, ``upper`` (P, n), of every pair's
        distance for n configurations (arrays (3, G, n)): the sphere bound
        (:meth:`_sphere_bound`) first, the capsule bounds where that is below ``reach``
        (:meth:`_capsule_bounds`, with the upper bound near the margin; inf elsewhere)."""
        c = self.cyl
        a, b = c.first, c.second
        n = cen.shape[-1]
        # np.take is several times faster than fancy indexing here
        self._sphere_bound(cen.astype(np.float32), a, b, a, b, out=lower)
        upper.fill(np.inf)
        cand = lower < reach
        if np.any(cand):
            cen, start, d, axis = (x.reshape(3, -1) for x in (cen, start, d, axis))
            flat = np.flatnonzero(cand)
            p_idx = flat // n
            n_idx = flat - p_idx * n
            pa, pb = a[p_idx], b[p_idx]
            lower[p_idx, n_idx], upper[p_idx, n_idx] = self._capsule_bounds(start, d, axis, pa * n + n_idx, pb * n + n_idx, pa, pb)

    def _capsule_bounds(self, start, d, axis, fa, fb, ga, gb) -> tuple[np.ndarray, np.ndarray]:
        """Bounds of the distance of cylinders ``ga``, ``gb`` (flat entries; columns ``fa``,
        ``fb`` of the axis segments start + t d and unit ``axis``, (3, ...)): lower, the
        distance of the capsules around them (closest points x, y of the axes, |x - y| - r_a -
        r_b); upper, where lower is below the safety distance + the GJK band (inf elsewhere),
        the distance of two points of the cylinders: x and y moved by their radius towards each
        other across their axes, by at most their radius (points of the cylinders' cross-section
        discs), or the distance of the capsules inside the cylinders if smaller. Where both
        closest points are inside the segments the two bounds are equal, the exact distance (0
        for overlapping cylinders, whose Coal distance is a penetration < 0)."""
        c = self.cyl
        vx, vy, vz, s, t = segment_closest_T(np.take(start, fa, axis=1), np.take(d, fa, axis=1), np.take(start, fb, axis=1),
                                              np.take(d, fb, axis=1))
        ra, rb = c.radius[ga], c.radius[gb]
        lo = np.sqrt(vx * vx + vy * vy + vz * vz) - ra - rb
        up = np.full_like(lo, np.inf)
        near = np.nonzero(lo < self.safety + GJK_BAND)[0]
        if near.size:
            v = np.stack([vx[near], vy[near], vz[near]])  # x - y
            w = v.copy()
            ua, ub = np.take(axis, fa[near], axis=1), np.take(axis, fb[near], axis=1)
            for u, r in ((ua, ra[near]), (ub, rb[near])):
                perp = v - (v * u).sum(axis=0) * u  # the part of x - y across this axis
                norm = np.sqrt((perp * perp).sum(axis=0))
                # within the cross-section disc: as far as r, no farther than across the axis
                w -= np.minimum(r, norm) * perp / np.where(norm > 1e-12, norm, np.inf)
            inside = (s[near] > 0.0) & (s[near] < 1.0) & (t[near] > 0.0) & (t[near] < 1.0)
            # inside: exact, and overlapping cylinders (Coal then gives a penetration, < 0)
            up[near] = np.where(inside, np.maximum(lo[near], 0.0), np.sqrt((w * w).sum(axis=0)))
            # the distance of the capsules inside the cylinders (radius min(r, L/2), axis
            # shortened by that at each end) is an upper bound too, the better one end-on
            ia, ib = self._inner_half[ga[near]], self._inner_half[gb[near]]
            ca = np.take(start, fa[near], axis=1) + np.take(d, fa[near], axis=1) * 0.5
            cb = np.take(start, fb[near], axis=1) + np.take(d, fb[near], axis=1) * 0.5
            inner = segment_distance_T(ca - ia * ua, 2 * ia * ua, cb - ib * ub, 2 * ib * ub)
            up[near] = np.minimum(up[near], inner - self._inner_radius[ga[near]] - self._inner_radius[gb[near]])
        return lo, up

    def _masked_distances(self, q, cen, start, d, axis, pairs: np.ndarray, exact: str, tight: float) -> PairDistances:
        """:meth:`distances` of the entries ``pairs`` (N, P) only, computed on the flat list of
        entries (the same bounds, thresholds and Coal calls entry by entry as the dense route)."""
        c = self.cyl
        n, P = pairs.shape
        en, ep = np.nonzero(pairs)
        a, b = c.first[ep], c.second[ep]
        fa, fb = a * n + en, b * n + en
        lo = self._sphere_bound(cen.astype(np.float32), fa, fb, a, b)
        up = np.full_like(lo, np.inf)
        cand = np.nonzero(lo < self._reach(exact, tight))[0]
        if cand.size:
            lo[cand], up[cand] = self._capsule_bounds(start, d, axis, fa[cand], fb[cand], a[cand], b[cand])
        ask = self._ask(lo, up, exact)
        ex = np.zeros(lo.shape, dtype=bool)
        calls = 0
        e = np.nonzero(ask)[0]  # entries by configuration
        lo[e] = up[e] = self._coal_distances(q, en[e], ep[e])
        ex[e] = True
        calls += e.size
        close = np.where(ex, lo < self.safety, up < self.safety - GJK_BAND)
        lower = np.full((n, P), np.inf)
        upper = np.full((n, P), np.inf)
        exact_mask = np.zeros((n, P), dtype=bool)
        close_mask = np.zeros((n, P), dtype=bool)
        lower[en, ep] = lo
        upper[en, ep] = up
        exact_mask[en, ep] = ex
        close_mask[en, ep] = close
        G = c.radius.size
        return PairDistances(lower, upper, exact_mask, close_mask, calls, start.reshape(3, G, n), d.reshape(3, G, n))

    def _coal_distances(self, q: np.ndarray, rows: np.ndarray, ks: np.ndarray) -> np.ndarray:
        """Coal's distances of pairs ``ks`` at configurations ``rows`` of q (entries sorted by
        row), by ``pin.computeDistance`` after one ``pin.updateGeometryPlacements`` per
        configuration: the code, shapes, placements and request of ``pin.computeDistances``."""
        out = np.empty(len(ks))
        last = -1
        for e, (row, k) in enumerate(zip(rows.tolist(), ks.tolist())):
            if row != last:
                pin.updateGeometryPlacements(self.model, self._data, self.gmodel, self._gdata, q[row])
                last = row
            out[e] = pin.computeDistance(self.gmodel, self._gdata, k).min_distance
        return out

    def pair_names(self, close_row: np.ndarray) -> list[tuple[str, str]]:
        """Link names of the pairs flagged in one row of ``PairDistances.close``."""
        return [self.cyl.pair_bodies(int(k)) for k in np.nonzero(close_row)[0]]


# ------------------------------------------------------------------------------ speed bounds

BODY_KINDS = ("link1", "link2", "link6", "link3", "link5", "platform")
#: where each cylinder's axis is cut for the march's clearance proofs, as fractions of its
#: length from the end nearer the body's anchor: pieces near the anchor move slower, and the
#: closest approach is often there (links i3 near S_i, by the platform)
PIECE_CUTS = (0.0, 1.0 / 16, 1.0 / 8, 1.0 / 4, 1.0 / 2, 1.0)
N_PIECES = len(PIECE_CUTS) - 1


@dataclass(frozen=True)
class AnchorBounds:
    """Per cylinder g: the kind of its body (index into ``BODY_KINDS``), its leg (0..2; -1 for
    the platform side), and ``reach`` (m), the largest distance from a point of its axis segment
    to the body's anchor. A point's speed is at most v_anchor + omega_body * reach, with
    (anchors; cf. :mod:`sixplusthree.workspace.march`):

    link1 on the axis e_i1 (fixed, turns at theta1'), link2 and link6 at F_i (fixed), link3 at
    S_i (moves with the platform side), link5 at H_i (|H_i - F_i| = ``h_radius[leg]`` from F_i, on
    link 6), the platform side (platform, links i4, jaws) at the platform centre.
    ``piece_cuts`` (G, N_PIECES + 1): the axis cut at ``PIECE_CUTS`` from its end nearer the
    anchor, as increasing parameters t in [0, 1] of the segment start + t (end - start);
    ``piece_reach`` (G, N_PIECES): the reach of each piece (the platform side keeps its whole
    ``reach``). Kind -1: fixed to the base.
    """

    kind: np.ndarray  # (G,) int
    leg: np.ndarray  # (G,) int
    reach: np.ndarray  # (G,) m
    h_radius: np.ndarray  # (3,) m, |H_i - F_i|
    piece_reach: np.ndarray  # (G, N_PIECES) m
    piece_cuts: np.ndarray  # (G, N_PIECES + 1)


def anchor_bounds(model: pin.Model, cyl: CylinderSet) -> AnchorBounds:
    """:class:`AnchorBounds` of the cylinders of the robot's opened tree (joint names
    ``leg{i}_theta1|theta2|elbow|theta3|knee`` and the free-flyer platform)."""
    root = [j for j in range(1, model.njoints) if model.joints[j].shortname() == "JointModelFreeFlyer"]
    if len(root) != 1:
        raise NotImplementedError("expected one free-flyer platform joint")
    kind = np.zeros(len(cyl.names), dtype=int)
    leg = np.full(len(cyl.names), -1, dtype=int)
    reach = np.zeros(len(cyl.names))
    piece_reach = np.zeros((len(cyl.names), N_PIECES))
    piece_cuts = np.tile(np.asarray(PIECE_CUTS), (len(cyl.names), 1))
    h_radius = np.zeros(3)
    for i in range(3):
        h_radius[i] = float(np.linalg.norm(model.jointPlacements[model.getJointId(f"leg{i + 1}_knee")].translation))
    by_joint = {}
    for i in range(3):
        for jn, k in (("theta1", "link1"), ("theta2", "link2"), ("theta3", "link6"), ("elbow", "link3"), ("knee", "link5")):
            by_joint[model.getJointId(f"leg{i + 1}_{jn}")] = (BODY_KINDS.index(k), i)
    for g in range(len(cyl.names)):
        j = int(cyl.joint[g])
        ends = cyl.t_local[g] + np.outer([-1.0, 1.0], cyl.half_length[g] * cyl.R_local[g][:, 2])
        chain = []
        jj = j
        while jj > 0:
            chain.append(jj)
            jj = model.parents[jj]
        if j in by_joint:
            kind[g], leg[g] = by_joint[j]
            if BODY_KINDS[kind[g]] == "link3":
                f = model.frames[model.getFrameId(f"leg{leg[g] + 1}_S_on_link3")]
                if f.parentJoint != j:
                    raise NotImplementedError("S_i frame not on link i3")
                anchor = f.placement.translation
            elif BODY_KINDS[kind[g]] == "link1":
                anchor = np.zeros(3)  # the theta1 joint origin, on e_i1
            else:
                anchor = np.zeros(3)  # joint origin: F_i (theta2, theta3) or H_i (knee)
            reach[g] = float(np.max(np.linalg.norm(ends - anchor, axis=1)))
            if np.linalg.norm(ends[1] - anchor) < np.linalg.norm(ends[0] - anchor):
                piece_cuts[g] = 1.0 - piece_cuts[g][::-1]
            # the farthest point of a segment from a point is one of its ends
            dist = np.linalg.norm(ends[0] + np.outer(piece_cuts[g], ends[1] - ends[0]) - anchor, axis=1)
            piece_reach[g] = np.maximum(dist[:-1], dist[1:])
        elif root[0] in chain:
            kind[g] = BODY_KINDS.index("platform")
            # distance to the platform origin along the chain (triangle inequality: the beta and
            # jaw joints in between are held along a ray but their angles are arbitrary)
            below = chain[: chain.index(root[0])]
            reach[g] = float(np.max(np.linalg.norm(ends, axis=1))) + sum(float(np.linalg.norm(model.jointPlacements[jj].translation)) for jj in below)
            piece_reach[g] = reach[g]
        elif j == 0:
            kind[g] = -1  # fixed to the base
        else:
            raise NotImplementedError(f"cylinder {cyl.names[g]} on joint {model.names[j]}: no speed bound")
    return AnchorBounds(kind, leg, reach, h_radius, piece_reach, piece_cuts)


# ------------------------------------------------------------------------------ full model


def full_collision_model(robot) -> pin.GeometryModel:
    """The prototype's collision model: the URDF's link cylinders plus, per leg, the two motors
    at F_i (on link i1, axis e_i2), the counterweights on links i2, i6 (or i3/i7) with a rod where
    one sits behind its joint or past its link's end (positions ``params.inertia.counterweights``, so they
    follow the mass model), and a base stand under the motors. Pairs follow the loader's rule
    (bodies not directly connected).

    Sizes that the parameter set does not give are estimates: counterweight cylinders of radius
    20 mm and the length that holds their mass in steel (7850 kg/m^3); the stand a central disc
    of radius R_b / 2, 10 mm thick, its top 10 mm below the motor housings (a wider stand would
    touch the counterweights of links i2 at the reference pose).
    """
    from .loading import _adjacent_joint_pairs, _collision_pairs  # the loader's pair rule

    params = robot.params
    model = robot.model
    gm = robot.collision_model.copy()
    for cp in list(gm.collisionPairs):
        gm.removeCollisionPair(cp)
    motor = params.motor
    link_r = params.limits.link_radius
    steel = 7850.0
    cw_r = 0.020

    def add(name, joint_name, frame_name, shape, M):
        jid = model.getJointId(joint_name)
        fid = model.getFrameId(frame_name)
        gm.addGeometryObject(pin.GeometryObject(name, jid, fid, M, shape))

    along_x = pin.SE3(pin.rpy.rpyToMatrix(0.0, np.pi / 2, 0.0), np.zeros(3))  # cylinder z -> link x
    for i in (1, 2, 3):
        leg = f"leg{i}"
        # motors i2 and i3 on link i1, coaxial about e_i2 (the link2 joint axis, z of its frame),
        # one on each side of the five-bar plane
        j2 = model.getJointId(f"{leg}_theta2")
        Mj2 = model.jointPlacements[j2]  # in the link1 joint frame
        for side, name in ((+1, "motor2"), (-1, "motor3")):
            centre = Mj2.translation + side * (motor.thickness / 2 + link_r + 0.002) * Mj2.rotation[:, 2]
            add(f"{leg}_{name}", f"{leg}_theta1", f"{leg}_link1", coal.Cylinder(motor.radius, motor.thickness), pin.SE3(Mj2.rotation, centre))
        joints = {"link2": ("theta2", params.geometry.l2), "link6": ("theta3", params.geometry.l6),
                  "link3": ("elbow", params.geometry.l3)}
        for cw in params.inertia.counterweights:
            length = cw.mass / (steel * np.pi * cw_r**2)
            if cw.link not in joints:
                raise NotImplementedError(f"counterweight on {cw.link}")
            jname, link_length = joints[cw.link]
            jn, fr = f"{leg}_{jname}", f"{leg}_{cw.link}"
            if cw.position < 0.0 or cw.position > link_length:
                # a rod from the link's joint (behind it, or past the link's end) to the counterweight
                a, b = (cw.position, 0.0) if cw.position < 0.0 else (link_length, cw.position)
                add(f"{leg}_{cw.link}_rod", jn, fr, coal.Cylinder(link_r, b - a),
                    pin.SE3(along_x.rotation, np.array([(a + b) / 2, 0.0, 0.0])))
            add(f"{leg}_{cw.link}_counterweight", jn, fr, coal.Cylinder(cw_r, length),
                pin.SE3(along_x.rotation, np.array([cw.position, 0.0, 0.0])))
    g = params.geometry
    top = -(motor.radius + 0.010)
    add("base_stand", "universe", "universe", coal.Cylinder(0.5 * g.R_b, 0.010), pin.SE3(np.eye(3), np.array([0.0, 0.0, top - 0.005])))
    adjacency = _adjacent_joint_pairs(model, robot.closures, [model.getJointId(n) for n in ((robot.closure_data.get("gripper") or {}).get("coupling") or {})])
    _collision_pairs(gm, adjacency)
    return gm
