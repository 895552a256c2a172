"""Orientational workspace, paper Section VII-B (Figs. 4 and 5).

At p = (0, 0, 350) mm (an option), in tilt-and-torsion angles Q = Rz(phi) Ry(theta)
Rz(sigma - phi) (:func:`sixplusthree.orientation.tilt_torsion_matrix`): for each torsion sigma in [-180, 180) and tilt-axis azimuth
phi in [0, 360), the largest tilt theta reached from theta = 0 before the first failure (the
last feasible step), scanned up to 180 deg. The torsion span is the length of the connected arc
of sigma around 0 that is feasible at theta = 0 (periodic).

``counterpart=True`` evaluates the non-redundant counterpart of
:mod:`sixplusthree.singularity.nonredundant` instead (S_i = p + Q d_i, no link i4): the same leg
limits (type I, s2-s7 angle, spherical joint between link i3 and the platform normal n, 0 when
aligned), plus its type II singularity: a ray stops where the signed closeness det(J_L) /
prod ||rows|| changes sign from its value at theta = 0 or falls below
``COUNTERPART_THRESHOLD`` in magnitude. Collisions are not modelled for the counterpart (it
has no collision model); its march is plain (every step).
"""

from __future__ import annotations

import time
from collections import Counter
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ..errors import ParameterError
from ..geometry import REFERENCE_POSITION
from ..orientation import tilt_torsion_matrix
from ..validation import POSITION_LIMIT_MM
from .march import RAYS_PER_CHUNK, RayRates, march
from .parallel import map_chunks

if TYPE_CHECKING:
    from ..model.loading import Robot

COUNTERPART_THRESHOLD = 0.05  # |signed Hadamard closeness| below this counts as type II singular
MAX_RAYS = 2_000_000


@dataclass(frozen=True)
class OrientationalOptions:
    """Resolution and choices of the orientational workspace (Sec. VII-B): the platform position (m), one angle step
    (deg) for torsion, azimuth and tilt, a fixed beta (rad) or beta chosen per pose, the non-redundant
    counterpart, the collision model, the worker count and the march.

    Example (see :func:`sixplusthree.api.orientational_workspace`):

    >>> s3.OrientationalOptions(step_deg=0.01).validate()
    Traceback (most recent call last):
    ...
    sixplusthree.errors.ParameterError: step 0.01 deg outside [0.1, 45] deg
    """
    position_m: tuple[float, float, float] = tuple(REFERENCE_POSITION)
    step_deg: float = 1.0  # sigma, phi and theta steps
    beta: tuple[float, float, float] | None = None
    optimise_beta: bool = False
    counterpart: bool = False
    ignore_collisions: bool = False
    collision_model: str = "paper"
    jobs: int = 2
    refine: bool = True
    beta_candidates: int = 25

    def validate(self) -> None:
        """ParameterError naming the option for a step or position outside its range, a ray count over the budget, or the
        counterpart with beta options."""
        if not np.isfinite(self.step_deg) or not 0.1 <= self.step_deg <= 45.0:
            raise ParameterError(f"step {self.step_deg:g} deg outside [0.1, 45] deg")
        n = int(round(360 / self.step_deg)) ** 2
        if n > MAX_RAYS:
            raise ParameterError(f"{n} rays (torsions x azimuths) exceeds the budget of {MAX_RAYS}")
        p = np.asarray(self.position_m, float)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise ParameterError(f"position must be three finite numbers (m), got {self.position_m!r}")
        if np.any(np.abs(p) > POSITION_LIMIT_MM * 1e-3):  # the command line's +-10000 mm
            raise ParameterError(f"position {p.tolist()} m outside +-{POSITION_LIMIT_MM * 1e-3:g} m")
        if self.jobs < 1 or self.jobs > 64:
            raise ParameterError(f"jobs {self.jobs} outside [1, 64]")
        if self.counterpart and self.optimise_beta:
            raise ParameterError("the counterpart has no beta: --counterpart excludes --optimise-beta")

    def checker_kwargs(self) -> dict:
        """The FeasibilityChecker arguments (the counterpart ignores collisions: its type II singularities stop the
        rays)."""
        return {"collision_model": self.collision_model, "ignore_collisions": self.ignore_collisions or self.counterpart}


@dataclass
class OrientationalResult:
    """The orientational workspace: per torsion sigma and azimuth phi (rad) the last feasible tilt step, the limit
    (and pairs) that stopped the ray, feasibility at zero tilt, and with ``optimise_beta`` the beta (rad)
    chosen at each ray end."""
    options: OrientationalOptions
    beta: np.ndarray
    sigma: np.ndarray  # (S,) rad, torsions in [-pi, pi)
    phi: np.ndarray  # (A,) rad
    step: float  # rad
    feasible_at_zero_tilt: np.ndarray  # (S,) bool
    last: np.ndarray  # (S, A) int, last feasible tilt index (-1: theta = 0 fails)
    stopped_by: np.ndarray  # (S, A) str
    pairs: list = field(default_factory=list, repr=False)
    beta_at_end: np.ndarray | None = None
    evaluations: int = 0
    anomalies: int = 0
    wall_s: float = 0.0
    params_name: str = ""  # the parameter set's name (for the report)
    platform_model: str = ""  # the platform's collision bodies (limits.platform_model)

    @property
    def max_tilt(self) -> np.ndarray:
        """(S, A) rad, -1 where theta = 0 is infeasible."""
        return np.where(self.last >= 0, self.last * self.step, -1.0)

    def torsion_interval(self) -> tuple[float, float] | None:
        """(lo, hi) rad of the connected feasible arc around sigma = 0 at theta = 0."""
        f = self.feasible_at_zero_tilt
        n = f.size
        i0 = int(np.argmin(np.abs(self.sigma)))
        if not f[i0]:
            return None
        if f.all():
            return (-np.pi, np.pi)
        hi = 0
        while f[(i0 + hi + 1) % n]:
            hi += 1
        lo = 0
        while f[(i0 - lo - 1) % n]:
            lo += 1
        return (self.sigma[i0] - lo * self.step, self.sigma[i0] + hi * self.step)

    def summary(self) -> dict:
        """The torsion span and interval (rad), the largest tilts at zero torsion by azimuth (rad), the best torsion
        section, the limits that stopped the rays (counts), the resolution and the march's counts."""
        iv = self.torsion_interval()
        i0 = int(np.argmin(np.abs(self.sigma)))
        zt = self.max_tilt[i0]
        ok0 = bool(self.last[i0].min() >= 0)
        counts = Counter(self.stopped_by.ravel().tolist())
        # the torsion section with the largest worst-azimuth tilt (the counterpart is singular
        # at Q = I, so its zero-torsion section is empty: this is where it is best)
        worst = np.where(self.last.min(axis=1) >= 0, self.max_tilt.min(axis=1), -1.0)
        kb = int(np.argmax(worst))
        best = None
        if worst[kb] >= 0:
            best = {"torsion_rad": float(self.sigma[kb]), "max_tilt_rad": float(self.max_tilt[kb].max()),
                    "min_tilt_rad": float(worst[kb])}
        zero_counts = Counter(self.stopped_by[i0].tolist())
        return {
            "position_m": [float(x) for x in self.options.position_m],
            "torsion_span_rad": float(iv[1] - iv[0]) if iv else 0.0,
            "torsion_interval_rad": [float(iv[0]), float(iv[1])] if iv else None,
            "zero_torsion_max_tilt_rad": float(zt.max()) if ok0 else None,
            "zero_torsion_min_tilt_rad": float(zt.min()) if ok0 else None,
            "zero_torsion_best_azimuth_rad": float(self.phi[int(np.argmax(zt))]) if ok0 else None,
            "zero_torsion_worst_azimuth_rad": float(self.phi[int(np.argmin(zt))]) if ok0 else None,
            "tilt_by_azimuth": [{"azimuth_rad": float(a), "max_tilt_rad": float(t) if t >= 0 else None}
                                for a, t in zip(self.phi, zt)],
            "zero_torsion_stopped_by": dict(sorted(zero_counts.items())),
            "best_torsion_section": best,
            "max_tilt_any_rad": float(self.max_tilt.max()) if (self.last >= 0).any() else None,
            "stopped_by": dict(sorted(counts.items())),
            "resolution": {"step_rad": float(self.step)},
            "beta_rad": [float(b) for b in self.beta] if not (self.options.optimise_beta or self.options.counterpart) else None,
            "optimise_beta": self.options.optimise_beta,
            "counterpart": self.options.counterpart,
            "counterpart_threshold": COUNTERPART_THRESHOLD if self.options.counterpart else None,
            "collision_model": self.options.collision_model,
            "platform_model": self.platform_model,  # the platform's collision bodies (limits.platform_body, plate)
            "ignore_collisions": bool(self.options.ignore_collisions or self.options.counterpart),
            "refined_march": bool(self.options.refine and not (self.options.counterpart or self.options.optimise_beta)),
            "evaluations": int(self.evaluations),
            "march_anomalies": int(self.anomalies),
            "wall_time_s": float(self.wall_s),
        }


# ----------------------------------------------------------------------------- counterpart
class CounterpartEvaluator:
    """Feasibility of the non-redundant counterpart (module docstring) for the march."""

    def __init__(self, checker, reference_sign: np.ndarray | None = None):
        self.checker = checker
        self.sign0 = reference_sign

    def measure(self, p, Q):
        """The counterpart's type II measure (det J_nr normalised) at the poses p (N, 3) m, Q (N, 3, 3)."""
        from ..singularity.nonredundant import nonredundant_measure

        return nonredundant_measure(self.checker.geometry, p, Q)

    def evaluate(self, p, Q, beta, rays_sign=None):
        """Feasibility of the poses for the march: reachable and no sign change or closeness below the threshold of the
        type II measure."""
        from dataclasses import replace

        from ..kinematics.leg import OK, leg_inverse
        from ..singularity.nonredundant import platform_revolute_centres

        ch = self.checker
        g = ch.geometry
        S = platform_revolute_centres(g, p, Q)
        sol = leg_inverse(g, S, ch.branch)
        ok_leg = sol.status == OK
        joints = {k: np.where(ok_leg, getattr(sol, k), 0.0) for k in ("theta1", "theta2", "q_elbow", "theta3", "q_knee")}
        pts = g.leg_points(joints["theta1"], joints["theta2"], joints["q_elbow"], joints["theta3"], joints["q_knee"])
        from ..model.feasibility import LegState, _angle

        n = Q[..., :, 2]
        legs = LegState(g.axis_distance(pts["S"]), np.linalg.norm(pts["S"] - pts["F"], axis=-1),
                        _angle(pts["E"] - pts["F"], pts["G"] - pts["E"]),
                        _angle(pts["S"] - pts["E"], np.broadcast_to(n[:, None, :], pts["S"].shape)), ok_leg)
        res = ch._finish(p, np.broadcast_to(np.full(3, np.mean(ch.beta_limits)), (p.shape[0], 3)), legs, None, False, False)
        m, _ = self.measure(p, Q)
        sign = np.sign(m) if rays_sign is None else rays_sign
        singular = (np.abs(m) < COUNTERPART_THRESHOLD) | (np.sign(m) != sign)
        bad = singular & res.ok
        failed = res.failed.copy()
        failed[bad] = "type_II"
        return replace(res, ok=res.ok & ~singular, failed=failed)


# ----------------------------------------------------------------------------- workers
def _torsion_chunk(robot: Robot, checker, payload):
    sig, phi, step, position, beta, opts = payload
    n_a = phi.size
    n_rays = sig.size * n_a
    n_steps = int(round(np.pi / step))
    pos = np.asarray(position, float)

    def pose(rays, k):
        i, a = np.divmod(rays, n_a)
        Q = tilt_torsion_matrix(phi[a], k * step, sig[i])
        return np.broadcast_to(pos, (rays.size, 3)), Q

    b_end = None
    if opts.counterpart:
        ce = CounterpartEvaluator(checker)
        rays = np.arange(n_rays)
        p0, Q0 = pose(rays, np.zeros(n_rays, int))
        m0, _ = ce.measure(p0, Q0)
        sign0 = np.sign(m0)

        state: dict = {}

        def pose_c(rays_, k):
            state["sign"] = sign0[rays_]  # the march evaluates right after asking the poses
            return pose(rays_, k)

        def ev_fn(p, Q, b):
            return ce.evaluate(p, Q, b, state["sign"])

        res = march(checker, pose_c, beta, n_rays, n_steps, step, None, refine=False, evaluate_fn=ev_fn)
    elif opts.optimise_beta:
        from .beta import OptimisedBeta

        ob = OptimisedBeta(checker, opts.beta_candidates)
        res = march(checker, pose, beta, n_rays, n_steps, step, None, refine=False, evaluate_fn=ob.evaluate)
        b_end = ob.beta_at(pose, np.arange(n_rays), np.maximum(res.last, 0), beta)
    else:
        g = checker.geometry
        ang = g.phi + beta
        w = g.d + g.l4 * np.stack([np.cos(ang), np.sin(ang), np.zeros(3)], -1)
        vS = np.broadcast_to(np.linalg.norm(w, axis=-1), (n_rays, 3))
        rates = RayRates(np.array(vS), np.zeros(n_rays), np.zeros(n_rays), np.ones(n_rays))
        res = march(checker, pose, beta, n_rays, n_steps, step, rates, refine=opts.refine)
    shape = (sig.size, n_a)
    return (res.last.reshape(shape), res.stopped_by.reshape(shape), list(res.pairs),
            None if b_end is None else b_end.reshape(shape + (3,)), res.evaluations, res.anomalies)


def compute(robot: Robot, options: OrientationalOptions = OrientationalOptions(), progress: bool = False, checker=None) -> OrientationalResult:
    """The orientational workspace of ``robot`` at ``options.position_m`` (module docstring): one tilt march per
    torsion and azimuth (worker processes by ``options.jobs``); ``checker`` reuses a FeasibilityChecker."""
    options.validate()
    from .translational import _beta

    beta = _beta(robot, options)
    t0 = time.perf_counter()
    step = np.deg2rad(options.step_deg)
    n = int(round(360.0 / options.step_deg))
    sigma = -np.pi + np.arange(n) * step
    # put sigma = 0 exactly on the grid
    sigma = sigma - sigma[int(np.argmin(np.abs(sigma)))]
    sigma = np.sort(np.mod(sigma + np.pi, 2 * np.pi) - np.pi)
    phi = np.arange(n) * step
    per_chunk = max(1, int(np.ceil(RAYS_PER_CHUNK / n)))
    chunks = [np.arange(i, min(n, i + per_chunk)) for i in range(0, n, per_chunk)]
    payloads = [(sigma[c], phi, step, options.position_m, beta, options) for c in chunks]
    outs = map_chunks(robot, options.checker_kwargs(), _torsion_chunk, payloads, options.jobs, progress, "torsions", checker)
    last = np.full((n, n), -1, dtype=int)
    stopped = np.full((n, n), "", dtype=object)
    pairs: list = []
    b_end = np.zeros((n, n, 3)) if options.optimise_beta else None
    evals = anomalies = 0
    for c, (l_, s_, pr, be, ne, na) in zip(chunks, outs):
        last[c] = l_
        stopped[c] = s_
        pairs.extend(pr)
        if b_end is not None and be is not None:
            b_end[c] = be
        evals += ne
        anomalies += na
    feasible0 = last.max(axis=1) >= 0
    return OrientationalResult(options, beta, sigma, phi, step, feasible0, last, stopped.astype(str), pairs, b_end, evals,
                               anomalies, time.perf_counter() - t0, robot.params.name,
                               platform_model=robot.params.limits.platform_model)
