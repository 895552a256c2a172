"""Batch collision distances of the robot's cylinders: numpy bounds first, Coal only near the margin.

The collision bodies are the cylinders of a Pinocchio ``GeometryModel`` (the URDF's collision
model, radius 7.5 mm, paper Section VII-A; or the ``full`` model of
:func:`~sixplusthree.model.collision_models.full_collision_model`,
which adds the prototype's motors, counterweights, rods and a base stand). For N tree
configurations at once:

1. :class:`~sixplusthree.model.tree_kinematics.TreeKinematics` places every joint by a
   vectorised forward kinematics of the opened tree (free-flyer root and revolute / mimic
   joints, read from the Pinocchio model, checked against ``pin.forwardKinematics`` in the
   tests), so no Python loop over configurations;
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

from .tree_kinematics import TreeKinematics

#: configurations per block of the pair bounds (their temporaries then stay in the CPU caches:
#: about 1.5x faster than one block of 4000, ``analysis/bench_workspace.py``)
CHUNK = 1000
#: m; margin of the float32 sphere bound (CollisionChecker._sphere_bound)
SPHERE_TOL = 1e-5
#: m; Coal's GJK cylinder distance differs from the exact one by at most ~1e-6 m
#: (Coal's default GJK tolerance): bounds closer than this to the margin go to Coal.
GJK_BAND = 1e-5


class LazyKernels:
    """Stands for :mod:`.capsules` (the compiled kernels) in a module's namespace until its first
    attribute is read, which imports the kernels and puts the module in this stand-in's place.
    Importing numba and loading its cached kernels costs about a second, more than the whole
    work of a command that checks one configuration, so a checker built with
    ``compiled=False`` never imports them."""

    def __init__(self, namespace: dict):
        self._namespace = namespace

    def __getattr__(self, name: str):
        from . import capsules as kernels

        self._namespace["capsules"] = kernels
        return getattr(kernels, name)


capsules = LazyKernels(globals())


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
        """Number of registered pairs P."""
        return int(self.first.size)

    def pair_bodies(self, k: int) -> tuple[str, str]:
        """Link (frame) names of the two cylinders of pair ``k``."""
        return self.bodies[self.first[k]], self.bodies[self.second[k]]


def cylinder_set(model: pin.Model, gmodel: pin.GeometryModel) -> CylinderSet:
    """The :class:`CylinderSet` of a collision model: every geometry must be a Coal cylinder
    (NotImplementedError otherwise); pairs as registered in ``gmodel.collisionPairs``."""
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
    #: (N,) per configuration (dense compiled route and evaluated entries): the smallest distance
    #: that decides the verdict (Coal's where exact, else upper where close, else lower; inf where
    #: no pair was evaluated) and whether any pair is close
    row_min: np.ndarray | None = None
    row_close: np.ndarray | None = None
    #: where only some entries were evaluated (``pairs``): their configuration and pair indices,
    #: (E,) each, by configuration (the order of ``np.nonzero(pairs)``)
    entries: tuple[np.ndarray, np.ndarray] | None = None

    def rows(self, idx: np.ndarray) -> PairDistances:
        """The configurations ``idx`` of these distances."""
        seg = (None, None) if self.start is None else (self.start[:, :, idx], self.direction[:, :, idx])
        rows = (None, None) if self.row_min is None else (self.row_min[idx], self.row_close[idx])
        return PairDistances(self.lower[idx], self.upper[idx], self.exact[idx], self.close[idx], 0, *seg, *rows)


def _kernel_tables(kin: TreeKinematics, cyl: CylinderSet) -> tuple:
    """The arrays :func:`.capsules.tree_segments` reads: the joints of ``kin`` (parent, kind 0
    free flyer / 1 revolute, q index, axis, angle scale, placement) and the cylinders."""
    nj = kin.model.njoints
    parent = np.zeros(nj, dtype=np.int64)
    kind = np.ones(nj, dtype=np.int64)
    iq = np.zeros(nj, dtype=np.int64)
    axis = np.zeros((nj, 3))
    scale = np.zeros(nj)
    Rp = np.tile(np.eye(3), (nj, 1, 1))
    tp = np.zeros((nj, 3))
    for jt in kin.joints:
        parent[jt.index], iq[jt.index], scale[jt.index] = jt.parent, jt.iq, jt.scale
        kind[jt.index] = 0 if jt.kind == "free" else 1
        axis[jt.index] = jt.axis
        Rp[jt.index] = jt.placement.rotation
        tp[jt.index] = jt.placement.translation
    if np.any(parent[1:] >= np.arange(1, nj)):
        raise NotImplementedError("joints must come after their parents")
    return (parent, kind, iq, axis, scale, Rp, tp, cyl.joint.astype(np.int64), np.ascontiguousarray(cyl.R_local),
            np.ascontiguousarray(cyl.t_local), np.ascontiguousarray(cyl.half_length))


class CollisionChecker:
    """Distances of every registered pair of cylinders for N tree configurations at once.

    ``compiled``: None (default) the compiled kernels of :mod:`.capsules` where numba is
    installed; False the numpy route and Coal (no numba import: what a command that checks one
    configuration once per process wants).
    """

    def __init__(self, model: pin.Model, gmodel: pin.GeometryModel, safety_distance: float, kinematics: TreeKinematics | None = None,
                 compiled: bool | None = None):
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
        #: the compiled kernels of :mod:`.capsules` (same bounds, tested equal); False: the numpy route
        self.compiled = capsules.HAVE_NUMBA if compiled is None or compiled else False
        self._tables = _kernel_tables(self.kin, self.cyl)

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

    def segments(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """World axis segments of every cylinder at tree configurations q (N, nq): start, direction
        (start + t direction, t in [0, 1]), unit axis and centre, each (3, G, N) (compiled
        :func:`.capsules.tree_segments`)."""
        return tuple(x.transpose(2, 1, 0) for x in self._segments(q))

    def _segments(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`segments` in the kernels' layout, each (N, G, 3) contiguous."""
        q = np.ascontiguousarray(np.atleast_2d(np.asarray(q, dtype=float)))
        G, n = self.cyl.radius.size, q.shape[0]
        out = [np.empty((n, G, 3)) for _ in range(4)]
        capsules.tree_segments(q, *self._tables, *out)
        return out[0], out[1], out[2], out[3]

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
        if self.compiled:
            return self._compiled_distances(q, exact, pairs, tight)
        return self._numpy_distances(q, exact, pairs, tight)

    def _compiled_distances(self, q, exact: str, pairs, tight: float) -> PairDistances:
        """:meth:`distances` with the compiled kernels: every bound of every entry in one pass."""
        c = self.cyl
        q = np.ascontiguousarray(np.atleast_2d(np.asarray(q, dtype=float)))
        n = q.shape[0]
        start, d, axis, cen = self._segments(q)
        geo = (c.radius, self._sphere, self._inner_radius, self._inner_half, SPHERE_TOL, self._reach(exact, tight),
               self.safety + GJK_BAND)
        if pairs is not None:
            pairs = np.asarray(pairs, dtype=bool)
            if pairs.shape != (n, c.n_pairs):
                raise ValueError(f"pair mask of shape {pairs.shape}, expected {(n, c.n_pairs)}")
            en, ep = np.nonzero(pairs)
            lo = np.empty(en.size)
            up = np.empty(en.size)
            capsules.pair_bounds_entries(start, d, axis, cen, en, ep, c.first, c.second, *geo, lo, up)
            return self._finish_entries(q, n, en, ep, lo, up, exact, start.transpose(2, 1, 0), d.transpose(2, 1, 0))
        lower = np.empty((n, c.n_pairs))
        upper = np.empty((n, c.n_pairs))
        ask = np.empty((n, c.n_pairs), dtype=bool)
        close = np.empty((n, c.n_pairs), dtype=bool)
        row_min = np.empty(n)
        row_close = np.empty(n, dtype=bool)
        asked = capsules.pair_bounds_dense(start, d, axis, cen, c.first, c.second, *geo, lower, upper, ask, close, self.safety,
                                           GJK_BAND, exact != "margin", row_min, row_close)
        if asked:
            rows, ks = np.nonzero(ask)
            lower[rows, ks] = upper[rows, ks] = dc = self._coal_distances(q, rows, ks)
            close[rows, ks] = hit = dc < self.safety
            np.minimum.at(row_min, rows, dc)
            row_close[rows[hit]] = True
        return PairDistances(lower, upper, ask, close, int(asked), row_min=row_min, row_close=row_close)

    def _numpy_distances(self, q, exact: str, pairs, tight: float) -> PairDistances:
        """:meth:`distances` on the numpy route (the reference of the compiled one)."""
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
        G = c.radius.size
        return self._finish_entries(q, n, en, ep, lo, up, exact, start.reshape(3, G, n), d.reshape(3, G, n))

    def _finish_entries(self, q, n: int, en, ep, lo, up, exact: str, start, d) -> PairDistances:
        """Coal where the bounds of the entries (configuration en, pair ep) straddle the margin,
        the verdicts, and the (N, P) arrays (inf where not evaluated) with the axis segments and
        the per-configuration ``row_min``, ``row_close`` (compiled: one pass,
        :func:`.capsules.scatter_entries`)."""
        P = self.cyl.n_pairs
        ask = self._ask(lo, up, exact)
        ex = np.zeros(lo.shape, dtype=bool)
        calls = 0
        e = np.nonzero(ask)[0]  # entries by configuration
        lo[e] = up[e] = self._coal_distances(q, en[e], ep[e])
        ex[e] = True
        calls += e.size
        close = np.where(ex, lo < self.safety, up < self.safety - GJK_BAND)
        lower = np.empty((n, P))
        upper = np.empty((n, P))
        exact_mask = np.empty((n, P), dtype=bool)
        close_mask = np.empty((n, P), dtype=bool)
        row_min = np.empty(n)
        row_close = np.empty(n, dtype=bool)
        if self.compiled:
            capsules.scatter_entries(en, ep, lo, up, ex, close, lower, upper, exact_mask, close_mask, row_min, row_close)
        else:
            lower.fill(np.inf)
            upper.fill(np.inf)
            exact_mask.fill(False)
            close_mask.fill(False)
            lower[en, ep] = lo
            upper[en, ep] = up
            exact_mask[en, ep] = ex
            close_mask[en, ep] = close
            row_min.fill(np.inf)
            np.minimum.at(row_min, en, np.where(ex, lo, np.where(close, up, lo)))
            row_close.fill(False)
            row_close[en[close]] = True
        return PairDistances(lower, upper, exact_mask, close_mask, calls, start, d, row_min, row_close, (en, ep))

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

    def coal_distances(self, q: np.ndarray, ks) -> np.ndarray:
        """Coal's distances (m) of the pairs ``ks`` at one tree configuration q (nq,): the values
        of all-pairs ``pin.computeDistances`` for those pairs (same requests, no cached guess)."""
        ks = np.asarray(ks, dtype=np.int64).reshape(-1)
        q1 = np.atleast_2d(np.asarray(q, dtype=float))
        return self._coal_distances(q1, np.zeros(ks.size, dtype=np.int64), ks)

    def pair_distances(self, q: np.ndarray) -> np.ndarray:
        """Coal's distance (m) of every registered pair (P,) at one tree configuration q (nq,):
        one all-pairs ``pin.computeDistances`` on the preallocated data (the requests of
        :func:`geometry_data`), the reference of the bounds routes, without a compiled kernel."""
        pin.computeDistances(self.model, self._data, self.gmodel, self._gdata, np.asarray(q, dtype=float).reshape(-1))
        return np.array([r.min_distance for r in self._gdata.distanceResults])

    def nearest_pair(self, q: np.ndarray) -> tuple[int, float]:
        """(pair index, Coal's distance m) of the nearest pair at one tree configuration q (nq,):
        the argmin of all-pairs Coal (:meth:`pair_distances`; the first of equal minima). The
        compiled route asks Coal only for the pairs whose capsule lower bound is within two GJK
        bands of the smallest Coal distance found (the others cannot be nearer: Coal's cylinder
        distance is within GJK_BAND of the true one, which the capsule bound does not exceed)."""
        if not self.compiled:
            d = self.pair_distances(np.atleast_2d(np.asarray(q, dtype=float))[0])
            k = int(np.argmin(d))
            return k, float(d[k])
        c = self.cyl
        q1 = np.ascontiguousarray(np.atleast_2d(np.asarray(q, dtype=float))[:1])
        start, d, axis, cen = self._segments(q1)
        P = c.n_pairs
        lo = np.empty(P)
        up = np.empty(P)
        capsules.pair_bounds_entries(start, d, axis, cen, np.zeros(P, dtype=np.int64), np.arange(P, dtype=np.int64), c.first,
                                     c.second, c.radius, self._sphere, self._inner_radius, self._inner_half, SPHERE_TOL, np.inf,
                                     -np.inf, lo, up)
        k0 = int(np.argmin(lo))
        d0 = float(self.coal_distances(q1, [k0])[0])
        cand = np.nonzero((lo < d0 + 2 * GJK_BAND) | (np.arange(P) == k0))[0]
        vals = self.coal_distances(q1, cand)
        i = int(np.argmin(vals))
        return int(cand[i]), float(vals[i])

    def pair_names(self, close_row: np.ndarray) -> list[tuple[str, str]]:
        """Link names of the pairs flagged in one row of ``PairDistances.close``."""
        return [self.cyl.pair_bodies(int(k)) for k in np.nonzero(close_row)[0]]
