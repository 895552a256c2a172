"""Translational workspace, paper Section VII-A (Fig. 3).

Q = I, beta fixed (the set's, 97 deg for ``paper_workspace``) or chosen per pose
(``optimise_beta``, :mod:`.beta`). First h_max: marching up from h = 0 at d_p = 0 (from the
lowest feasible height when h = 0 itself fails), the last feasible height before the first
failure. Then, for each layer h = 0, step, .., h_max and each direction theta_c, the largest
d_p reached marching outwards from d_p = 0 before the first failure, p = (d_p cos theta_c,
d_p sin theta_c, h) (eq. 37). A ray's d_p,max is its last feasible step; it records the limit
that stopped it. Layer area: the polygon through the ray ends; volume: sum of areas x h step.
A layer is convex when every ray end lies within ``CONVEX_TOL_STEPS`` d_p steps of the convex
hull's boundary (the march quantises each end by up to one step).

The march is :func:`.march.march` (refined by default, equal to the plain march: tested).
"""

from __future__ import annotations

import time
from collections import Counter
from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ..errors import ParameterError
from .march import RAYS_PER_CHUNK, RayRates, march
from .parallel import map_chunks

if TYPE_CHECKING:
    from ..model.loading import Robot

CONVEX_TOL_STEPS = 2.0
MAX_RAYS = 5_000_000  # budget: layers x directions
H_CAP_M = 1.5  # no layer above this (the legs reach about 0.7 m)
DP_CAP_M = 1.0


@dataclass(frozen=True)
class TranslationalOptions:
    """Resolution and choices of the translational workspace (Sec. VII-A): the h and d_p steps (m), the theta_c step
    (deg), a fixed beta (rad) or beta chosen per pose, the collision model, the worker count and the march
    (refined or plain).

    Example (a step outside its range is refused with the unit):

    >>> s3.TranslationalOptions(step_m=0.02, step_deg=10.0).dp_step
    0.02
    >>> s3.TranslationalOptions(step_m=0.0).validate()
    Traceback (most recent call last):
    ...
    sixplusthree.errors.ParameterError: step 0 outside [0.0001, 0.1] (m)
    """
    step_m: float = 0.001  # h and d_p step
    dp_step_m: float | None = None  # d_p step alone (None: step_m)
    step_deg: float = 1.0  # theta_c step
    beta: tuple[float, float, float] | None = None  # rad; None: the parameter set's
    optimise_beta: bool = False
    ignore_collisions: bool = False
    collision_model: str = "paper"
    jobs: int = 2
    refine: bool = True  # the exact coarse-and-refine march (False: plain march)
    beta_candidates: int = 25  # optimise_beta: grid of beta per leg inside the free box

    @property
    def dp_step(self) -> float:
        """The d_p step (m): ``dp_step_m``, else ``step_m``."""
        return float(self.dp_step_m if self.dp_step_m is not None else self.step_m)

    def validate(self) -> None:
        """ParameterError naming the option for a step outside its range (m, deg), a ray count over the budget or a
        worker count outside [1, 64]."""
        for name, v, lo, hi in (("step", self.step_m, 1e-4, 0.1), ("d_p step", self.dp_step, 1e-4, 0.1), ("theta_c step", self.step_deg, 0.1, 90.0)):
            if not np.isfinite(v) or not lo <= v <= hi:
                raise ParameterError(f"{name} {v:g} outside [{lo:g}, {hi:g}] ({'deg' if 'theta' in name else 'm'})")
        n_dir = int(round(360.0 / self.step_deg))
        n_layers = int(H_CAP_M / self.step_m) + 1
        if n_dir * n_layers > MAX_RAYS:
            raise ParameterError(f"{n_layers} layers x {n_dir} directions = {n_dir * n_layers} rays exceeds the budget of {MAX_RAYS}")
        if self.jobs < 1 or self.jobs > 64:
            raise ParameterError(f"jobs {self.jobs} outside [1, 64]")

    def checker_kwargs(self) -> dict:
        """The FeasibilityChecker arguments of these options (collision model, collisions ignored)."""
        return {"collision_model": self.collision_model, "ignore_collisions": self.ignore_collisions}


def _beta(robot: Robot, options) -> np.ndarray:
    b = np.asarray(robot.params.redundancy.beta if options.beta is None else options.beta, dtype=float)
    if b.shape != (3,) or not np.all(np.isfinite(b)):
        raise ParameterError(f"beta must be three finite angles, got {b!r}")
    return b


@dataclass
class TranslationalResult:
    """The translational workspace: per layer h (m) and direction theta_c (rad) the last feasible d_p step, the limit
    (and colliding pairs) that stopped the ray, the heights h_start and h_max (m) at d_p = 0, and with
    ``optimise_beta`` the beta (rad) chosen at each ray end."""
    options: TranslationalOptions
    beta: np.ndarray  # (3,) rad (fixed beta)
    h: np.ndarray  # (L,) m, layers 0..h_max
    h_start_m: float | None  # lowest feasible height at d_p = 0
    h_max_m: float | None
    h_stopped_by: str
    theta: np.ndarray  # (T,) rad
    last: np.ndarray  # (L, T) int (-1: the layer's centre fails)
    stopped_by: np.ndarray  # (L, T) str
    pairs: list = field(repr=False, default_factory=list)  # (L, T) colliding pairs at the stop
    beta_at_end: np.ndarray | None = None  # (L, T, 3) rad, optimise_beta: beta chosen at each ray end
    evaluations: int = 0
    anomalies: int = 0
    wall_s: float = 0.0
    params_name: str = ""  # the parameter set's name (for the report)
    footprint_m: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)), repr=False)  # (3, 3) base anchors F_i
    platform_model: str = ""  # the platform's collision bodies (limits.platform_model)

    @property
    def dp_max(self) -> np.ndarray:
        """(L, T) m, -1 where the layer's centre is infeasible."""
        return np.where(self.last >= 0, self.last * self.options.dp_step, -1.0)

    def layer_polygon(self, j: int) -> np.ndarray:
        """(T, 2) m: the ray ends of layer ``j`` in the base x-y plane (d_p >= 0)."""
        d = np.maximum(self.dp_max[j], 0.0)
        return np.stack([d * np.cos(self.theta), d * np.sin(self.theta)], axis=-1)

    def areas(self) -> np.ndarray:
        """(L,) m^2: the area of each layer's ray-end polygon (0 for a layer whose centre fails)."""
        out = np.zeros(len(self.h))
        for j in range(len(self.h)):
            if np.all(self.last[j] >= 0):
                P = self.layer_polygon(j)
                x, y = P[:, 0], P[:, 1]
                out[j] = 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))
        return out

    def convexity(self) -> tuple[np.ndarray, np.ndarray]:
        """(convex (L,) bool, max distance (m) of a ray end inside the hull boundary (L,))."""
        tol = CONVEX_TOL_STEPS * self.options.dp_step
        conv = np.zeros(len(self.h), dtype=bool)
        dev = np.zeros(len(self.h))
        for j in range(len(self.h)):
            if not np.all(self.last[j] >= 0):
                continue
            dev[j] = hull_deviation(self.layer_polygon(j))
            conv[j] = dev[j] <= tol
        return conv, dev

    def summary(self) -> dict:
        """Heights (m), volume (m^3), layer areas (m^2) and convexity, the limits that stopped the rays, the resolution
        and the march's counts."""
        areas = self.areas()
        conv, dev = self.convexity()
        step_h = self.options.step_m
        layers = []
        for j, hj in enumerate(self.h):
            layers.append({
                "h_m": float(hj), "area_m2": float(areas[j]), "convex": bool(conv[j]),
                "hull_deviation_m": float(dev[j]),
                "stopped_by": dict(sorted(Counter(self.stopped_by[j].tolist()).items())),
                "dp_max_m": {"min": float(self.dp_max[j].min()), "max": float(self.dp_max[j].max())},
            })
        with_area = areas > 0
        convex_h = [float(h) for h, c, a in zip(self.h, conv, with_area) if c and a]
        total = Counter(self.stopped_by.ravel().tolist())
        return {
            "h_max_m": self.h_max_m,
            "h_start_m": self.h_start_m,
            "h_max_stopped_by": self.h_stopped_by,
            "volume_m3": float(areas.sum() * step_h),
            "max_area_m2": float(areas.max()) if areas.size else 0.0,
            "layers": layers,
            "convex_layers": int(np.sum(conv & with_area)),
            "nonconvex_layers": int(np.sum(~conv & with_area)),
            "convex_heights_m": _ranges(convex_h, step_h),
            "convex_tolerance_m": CONVEX_TOL_STEPS * self.options.dp_step,
            "stopped_by": dict(sorted(total.items())),
            "resolution": {"step_m": step_h, "dp_step_m": self.options.dp_step, "step_rad": float(np.radians(self.options.step_deg))},
            "beta_rad": [float(b) for b in self.beta] if not self.options.optimise_beta else None,
            "optimise_beta": self.options.optimise_beta,
            "collision_model": self.options.collision_model,
            "platform_model": self.platform_model,  # the platform's collision bodies (limits.platform_body, plate)
            "ignore_collisions": self.options.ignore_collisions,
            "refined_march": self.options.refine,
            "evaluations": int(self.evaluations),
            "march_anomalies": int(self.anomalies),
            "wall_time_s": float(self.wall_s),
        }


def _ranges(values: list[float], step: float) -> list[list[float]]:
    """Consecutive runs of grid values as [first, last] pairs."""
    out: list[list[float]] = []
    for v in values:
        if out and abs(v - out[-1][1] - step) < 1e-9:
            out[-1][1] = v
        else:
            out.append([v, v])
    return out


def hull_deviation(P: np.ndarray) -> float:
    """Largest distance (m) from a point of P (n, 2) to the boundary of its convex hull."""
    from scipy.spatial import ConvexHull, QhullError

    try:
        hull = ConvexHull(P)
    except QhullError:
        return 0.0
    V = P[hull.vertices]
    A, B = V, np.roll(V, -1, axis=0)
    AB = B - A
    t = np.clip(np.einsum("pk,ek->pe", P, AB) - np.einsum("ek,ek->e", A, AB)[None, :], 0, None) / np.maximum(np.einsum("ek,ek->e", AB, AB), 1e-300)
    t = np.clip(t, 0, 1)
    C = A[None] + t[..., None] * AB[None]
    d = np.linalg.norm(P[:, None, :] - C, axis=-1).min(axis=1)
    return float(d.max())


# ----------------------------------------------------------------------------- workers
def _layer_chunk(robot: Robot, checker, payload):
    """March the rays of a chunk of layers (payload: heights, thetas, beta, options)."""
    hs, theta, beta, opts = payload
    n_t = theta.size
    n_rays = hs.size * n_t
    c, s = np.cos(theta), np.sin(theta)
    dp = opts.dp_step
    n_steps = int(np.floor(DP_CAP_M / dp))

    def pose(rays, k):
        j, t = np.divmod(rays, n_t)
        d = k * dp
        p = np.stack([d * c[t], d * s[t], hs[j]], axis=-1)
        return p, np.broadcast_to(np.eye(3), (rays.size, 3, 3))

    if opts.optimise_beta:
        from .beta import OptimisedBeta

        ob = OptimisedBeta(checker, opts.beta_candidates)
        res = march(checker, pose, beta, n_rays, n_steps, dp, None, refine=False, evaluate_fn=ob.evaluate)
        b_end = ob.beta_at(pose, np.arange(n_rays), np.maximum(res.last, 0), beta)
    else:
        t = np.arange(n_rays) % n_t
        # Q = I and beta held: every S_i moves with the platform, at (cos theta_c, sin theta_c, 0)
        rates = RayRates(np.ones((n_rays, 3)), np.ones(n_rays), np.zeros(n_rays), np.zeros(n_rays),
                         np.stack([c[t], s[t], np.zeros(n_rays)], axis=-1))
        res = march(checker, pose, beta, n_rays, n_steps, dp, rates, refine=opts.refine)
        b_end = None
    shape = (hs.size, n_t)
    pairs = [res.pairs[i] for i in range(n_rays)]
    return (res.last.reshape(shape), res.stopped_by.reshape(shape), pairs, None if b_end is None else b_end.reshape(shape + (3,)),
            res.evaluations, res.anomalies)


def _heights(robot: Robot, checker, options, beta) -> tuple[float | None, float | None, str]:
    """(h_start, h_max, limit that stopped the climb) at d_p = 0, marching up."""
    step = options.step_m
    n = int(np.floor(H_CAP_M / step)) + 1
    h = np.arange(n) * step
    p = np.stack([np.zeros(n), np.zeros(n), h], axis=-1)
    Q = np.broadcast_to(np.eye(3), (n, 3, 3))
    if options.optimise_beta:
        from .beta import OptimisedBeta

        res = OptimisedBeta(checker, options.beta_candidates).evaluate(p, Q, np.broadcast_to(beta, (n, 3)))
    else:
        res = checker.check_poses(p, Q, np.broadcast_to(beta, (n, 3)))
    ok = res.ok
    if not ok.any():
        return None, None, str(res.failed[0])
    k0 = int(np.argmax(ok))
    bad = np.nonzero(~ok[k0:])[0]
    k1 = k0 + (int(bad[0]) - 1 if bad.size else n - 1 - k0)
    stop = str(res.failed[k1 + 1]) if k1 + 1 < n else "max"
    return float(h[k0]), float(h[k1]), stop


def compute(robot: Robot, options: TranslationalOptions = TranslationalOptions(), progress: bool = False, checker=None) -> TranslationalResult:
    """The translational workspace (module docstring)."""
    options.validate()
    beta = _beta(robot, options)
    t0 = time.perf_counter()
    if checker is None:
        from ..model.feasibility import FeasibilityChecker

        checker = FeasibilityChecker(robot, **options.checker_kwargs())
    h_start, h_max, h_stop = _heights(robot, checker, options, beta)
    theta = np.deg2rad(np.arange(0.0, 360.0 - 1e-9, options.step_deg))
    if h_max is None:
        L = 0
        hs = np.zeros(0)
    else:
        L = int(round(h_max / options.step_m)) + 1
        hs = np.arange(L) * options.step_m
    n_t = theta.size
    last = np.full((L, n_t), -1, dtype=int)
    stopped = np.full((L, n_t), "", dtype=object)
    pairs: list = [[[] for _ in range(n_t)] for _ in range(L)]
    b_end = np.zeros((L, n_t, 3)) if options.optimise_beta else None
    # layers below the lowest feasible centre: their rays fail at d_p = 0
    lo = int(round((h_start or 0.0) / options.step_m))
    todo = np.arange(lo, L)
    per_chunk = max(1, int(np.ceil(RAYS_PER_CHUNK / max(n_t, 1))))
    chunks = [todo[i : i + per_chunk] for i in range(0, todo.size, per_chunk)]
    payloads = [(hs[c], theta, beta, options) for c in chunks]
    outs = map_chunks(robot, options.checker_kwargs(), _layer_chunk, payloads, options.jobs, progress, "layers", checker)
    evals = anomalies = 0
    for c, (l_, s_, pr, be, ne, na) in zip(chunks, outs):
        last[c] = l_
        stopped[c] = s_
        for r, j in enumerate(c):
            pairs[j] = pr[r * n_t : (r + 1) * n_t]
        if b_end is not None and be is not None:
            b_end[c] = be
        evals += ne
        anomalies += na
    if lo > 0:
        below = checker.check_poses(np.stack([np.zeros(lo), np.zeros(lo), hs[:lo]], -1), np.broadcast_to(np.eye(3), (lo, 3, 3)), np.broadcast_to(beta, (lo, 3)))
        stopped[:lo] = below.failed[:, None]
    return TranslationalResult(options, beta, hs, h_start, h_max, h_stop, theta, last, stopped.astype(str), pairs, b_end,
                               evals, anomalies, time.perf_counter() - t0, robot.params.name, np.array(robot.geometry.F),
                               platform_model=robot.params.limits.platform_model)


def options_dict(options: TranslationalOptions) -> dict:
    """The options as a plain dict (for a summary or a cache key)."""
    return asdict(options)
