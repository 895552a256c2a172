"""Feasibility of platform poses and configurations: the limits of Section VII-A, batch-first.

:class:`FeasibilityChecker` owns its Pinocchio Data, the collision model (``paper``: the URDF's
link cylinders; ``full``: :func:`~sixplusthree.model.collision_models.full_collision_model`) and the
safety margin, set once from the parameter set. For N poses (p, Q, beta) in one numpy call it
evaluates, in this order (``LIMITS``), the first failure naming the limit:

``ik``               every leg closable (closed-form IK, Appendix B, working branch);
``platform_z``       platform centre at or above ``limits.platform_min_z`` (m);
``type_I``           S_i at least ``limits.min_S_to_axis1`` from its first actuated axis (m);
``s2_s7_angle``      angle between s_i2 and s_i7 in ``limits.s2_s7_angle`` (rad);
``spherical_range``  angle between link i3 (E_i -> S_i) and link i4 (S_i -> D_i), 0 when
                     aligned (conventions.md), at most ``limits.spherical_range`` (rad);
``beta_range``       beta_i within ``redundancy.beta_limits`` (rad);
``collision``        no registered pair (links not directly connected) closer than
                     ``limits.safety_distance`` (m): numpy capsule bounds, Coal near the margin
                     (:mod:`sixplusthree.model.collision`).

Margins are in the limit's unit, positive inside. The s2-s7 angle psi and |S_i - F_i| = rho
are tied by the law of cosines (rho^2 = l2^2 + l3^2 - 2 l2 l3 cos psi), so the angle limit is
also a distance limit on rho, which is 1-Lipschitz in S_i: the workspace marches use that.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ..errors import ParameterError
from ..geometry import cross, dot
from ..kinematics.inverse import solve_batch
from ..kinematics.leg import DEFAULT_BRANCH, OK
from .collision import CollisionChecker, LazyKernels, PairDistances
from .collision_models import full_collision_model
from .configuration import JOINT_NAMES, joints_from_configuration, tree_configurations
from .tree_kinematics import TreeKinematics

capsules = LazyKernels(globals())  # imported where a compiled route runs (compiled=False: never)

if TYPE_CHECKING:
    from .loading import Robot

LIMITS = ("ik", "platform_z", "type_I", "s2_s7_angle", "spherical_range", "beta_range", "collision")
UNITS = {"ik": "", "platform_z": "m", "type_I": "m", "s2_s7_angle": "rad", "spherical_range": "rad", "beta_range": "rad", "collision": "m"}
COLLISION_MODELS = ("paper", "full")
#: the size of one unit of margin per limit, for the ``tightest`` limit (m for lengths, rad for angles)
_SCALE = {"ik": 1.0, "platform_z": 0.1, "type_I": 0.1, "s2_s7_angle": 1.0, "spherical_range": 1.0, "beta_range": 1.0, "collision": 0.1}


def _angle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angle (rad) between vectors (..., 3), robust near 0 and pi."""
    return np.arctan2(np.linalg.norm(cross(a, b), axis=-1), dot(a, b))


@dataclass
class LegState:
    """Per pose and leg (N, 3): the quantities of the leg limits."""

    axis_distance: np.ndarray  # m, S_i to the first actuated axis
    rho: np.ndarray  # m, |S_i - F_i|
    s2_s7: np.ndarray  # rad
    spherical: np.ndarray  # rad
    ik_ok: np.ndarray  # bool
    #: (N, 3, 3) unit vectors: the five-bar plane's normal e_i2 and the directions of links i2
    #: (F -> E) and i3 (E -> S), for the direction-aware rate bounds of the workspace march
    normal: np.ndarray | None = None
    link2: np.ndarray | None = None
    link3: np.ndarray | None = None


@dataclass
class FeasibilityResult:
    """Per pose: ``ok``, the first failed limit (None when ok), its margin (for ok poses the
    margin of ``tightest``, the limit nearest to failing relative to its scale), every limit's
    margin (``margins[name]`` (N,)), and the colliding pairs by link name."""

    ok: np.ndarray  # (N,) bool
    failed: np.ndarray  # (N,) object: the limit's name, None when ok
    margin: np.ndarray  # (N,) in the unit of the failed (or tightest) limit
    tightest: np.ndarray  # (N,) str
    margins: dict[str, np.ndarray]
    pairs: list[list[tuple[str, str]]]
    legs: LegState | None = None
    distances: PairDistances | None = field(default=None, repr=False)
    distance_rows: np.ndarray | None = field(default=None, repr=False)  # rows of ``distances``

    def __len__(self) -> int:
        return int(self.ok.size)


@dataclass(frozen=True)
class Violation:
    """Something to highlight in a configuration: a pair of links too close, or a joint outside
    its range (Section VII-A)."""

    kind: str  # "collision", "spherical_range", "s2_s7_angle", "S_to_axis1", "beta_range", "platform_z"
    frames: tuple[str, ...]  # link (body frame) names to highlight
    value: float  # the measured distance (m) or angle (rad)
    limit: tuple[float, float]  # allowed interval, same unit
    message: str
    geometries: tuple[int, ...] = field(default=())  # collision-geometry indices, for collisions


class FeasibilityChecker:
    """Section VII-A limits and collisions of a robot; see the module docstring.

    ``collision_model`` "paper" (the URDF's link cylinders) or "full" (adds motors,
    counterweights, rods, base stand); ``ignore_collisions`` checks the kinematic limits alone.
    ``branch`` is the IK branch (default the working mode). ``compiled``: None (default) the
    compiled kernels of :mod:`.capsules` where numba is installed (the batch studies, the
    marches, the explorer); False the numpy route and Coal, without importing numba (importing
    it and loading its cached kernels costs about a second: what ``ik``, ``fk`` and ``view``,
    which check one configuration once per process, do not pay). Both give the same verdicts.
    """

    def __init__(self, robot: Robot, collision_model: str = "paper", ignore_collisions: bool = False, branch=DEFAULT_BRANCH,
                 compiled: bool | None = None):
        if collision_model not in COLLISION_MODELS:
            raise ParameterError(f"collision model {collision_model!r} unknown; choose one of {', '.join(COLLISION_MODELS)}")
        self.robot = robot
        self.geometry = robot.geometry
        self.collision_model_name = collision_model
        self.ignore_collisions = bool(ignore_collisions)
        self.branch = branch
        lim = robot.params.limits
        if lim.spherical_angle_convention != "link3_link4":
            raise ParameterError(f"spherical_angle_convention {lim.spherical_angle_convention!r} is not supported (only link3_link4)")
        self.limits = lim
        self.beta_limits = tuple(robot.params.redundancy.beta_limits)
        self.data = robot.create_data()
        self.gmodel = robot.collision_model if collision_model == "paper" else full_collision_model(robot)
        self.kinematics = TreeKinematics(robot.model)
        self.collisions = CollisionChecker(robot.model, self.gmodel, lim.safety_distance, self.kinematics, compiled=compiled)
        g = self.geometry
        # the s2-s7 angle interval as an interval of rho = |S_i - F_i| (law of cosines), per
        # leg with its own link lengths: (lo (3,), hi (3,)) m
        lo, hi = lim.s2_s7_angle
        l2, l3 = (np.array(v) for v in self.leg_lengths("l2", "l3"))
        self.rho_limits = (np.sqrt(l2**2 + l3**2 - 2 * l2 * l3 * np.cos(lo)), np.sqrt(l2**2 + l3**2 - 2 * l2 * l3 * np.cos(hi)))
        self.parallelogram = bool(np.isclose(g.l5, g.l2) and np.isclose(g.l6, g.l7))
        #: the compiled leg kernel (:func:`.capsules.leg_quantities`) for tree configurations;
        #: False: joints_from_configuration + :meth:`leg_state` (numpy, the reference)
        #: the compiled kernel has the five-bar plane normal to e_i2 through F_i with S_i in it and
        #: e_i2 _|_ e_i1: a robot with out-of-plane per-leg deviations takes the numpy route
        self.compiled = self.collisions.compiled and getattr(g, "planar_legs", True)
        model = robot.model
        per_leg = lambda v: np.ascontiguousarray(np.broadcast_to(np.asarray(v, dtype=float), (3,)))  # noqa: E731
        self._leg_tables = (
            int(model.joints[robot.root_joint].idx_q),
            np.array([[robot.joint_q_index(f"leg{i + 1}_{JOINT_NAMES[a]}") for a in ("theta1", "theta2", "q_elbow", "theta3", "q_knee")]
                      for i in range(3)], dtype=np.int64),
            np.asarray(robot.redundant_q, dtype=np.int64),
            *(np.ascontiguousarray(np.broadcast_to(np.asarray(v, dtype=float), (3, 3))) for v in (g.F, g.e1, g.e2_0, g.u_0, g.d)),
            per_leg(g.phi), *(per_leg(v) for v in self.leg_lengths("l2", "l3", "l7", "l4")),
        )

    # -------------------------------------------------------------------- leg limits
    def leg_lengths(self, *names: str) -> list[np.ndarray]:
        """Per-leg link lengths (3,) m (the geometry's calibrated ``legs``, else its dimensions)."""
        legs = getattr(self.geometry, "legs", None)
        return [np.broadcast_to(np.asarray(getattr(legs if legs is not None else self.geometry, k), dtype=float), (3,)) for k in names]

    def leg_state(self, p, Q, beta, joints: dict[str, np.ndarray], ik_ok: np.ndarray) -> LegState:
        """Leg limit quantities from the leg joint angles (N, 3) of :mod:`sixplusthree.kinematics`."""
        g = self.geometry
        pts = g.leg_points(joints["theta1"], joints["theta2"], joints["q_elbow"], joints["theta3"], joints["q_knee"])
        S, E, F = pts["S"], pts["E"], pts["F"]
        D, _, _ = g.platform_points(p, Q, beta)
        s2 = E - F
        s7 = pts["G"] - E
        l2, l3 = self.leg_lengths("l2", "l3")
        return LegState(
            axis_distance=g.axis_distance(S),
            rho=np.linalg.norm(S - F, axis=-1),
            s2_s7=_angle(s2, s7),
            spherical=_angle(S - E, D - S),
            ik_ok=ik_ok,
            normal=pts["e2"],
            link2=s2 / l2[:, None],  # per leg: unit vectors with calibrated lengths too
            link3=(S - E) / l3[:, None],
        )

    def _leg_margins(self, legs: LegState) -> dict[str, np.ndarray]:
        lim = self.limits
        lo, hi = lim.s2_s7_angle
        bad = ~legs.ik_ok
        m = {
            "type_I": legs.axis_distance - lim.min_S_to_axis1,
            "s2_s7_angle": np.minimum(legs.s2_s7 - lo, hi - legs.s2_s7),
            "spherical_range": lim.spherical_range - legs.spherical,
        }
        # a leg without IK has no meaningful joint values: its margins do not count
        return {k: np.where(bad, np.inf, v).min(axis=-1) for k, v in m.items()}

    # -------------------------------------------------------------------- poses
    def check_poses(self, p, Q, beta, collisions: bool | None = None, all_limits: bool = False,
                    pairs=None, tight: float = 0.0) -> FeasibilityResult:
        """Feasibility of N poses: p (N, 3) m, Q (N, 3, 3), beta (N, 3) rad (broadcast).

        Collisions are checked for poses that pass every kinematic limit (all poses with
        ``all_limits=True``), unless ``collisions`` is False or the checker ignores them.
        ``pairs`` (N, P) bool: evaluate only these pairs (the caller proved the others clear,
        :meth:`CollisionChecker.distances`); or a function of the result of the kinematic limits
        alone (a :class:`FeasibilityResult` without collisions) returning that mask, so the
        caller can choose the pairs from the kinematic margins. ``tight``: see
        :meth:`CollisionChecker.distances`.
        """
        ik = solve_batch(self.geometry, p, Q, beta, self.branch)
        joints = {k: getattr(ik, k) for k in ("theta1", "theta2", "q_elbow", "theta3", "q_knee")}
        legs = self.leg_state(ik.position, ik.rotation, ik.beta, joints, ik.status == OK)
        q = None
        if self._collisions_on(collisions):
            q = tree_configurations(self.robot, ik)
        return self._finish(ik.position, ik.beta, legs, q, all_limits, collisions, pairs, tight)

    def configuration_legs(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, LegState]:
        """(p (N, 3) m, beta (N, 3) rad, :class:`LegState`) of tree configurations q (N, nq): the
        compiled :func:`.capsules.leg_quantities` (``compiled``), else the leg joints of q through
        :meth:`leg_state` (the same formulas in numpy; tested equal to 1e-12)."""
        q = np.ascontiguousarray(np.atleast_2d(np.asarray(q, dtype=float)))
        n = q.shape[0]
        if not self.compiled:
            p, Q, joints = joints_from_configuration(self.robot, q)
            beta = q[:, self.robot.redundant_q]
            return p, beta, self.leg_state(p, Q, beta, joints, np.ones((n, 3), dtype=bool))
        a, rho, s27, sph = (np.empty((n, 3)) for _ in range(4))
        normal, link2, link3 = (np.empty((n, 3, 3)) for _ in range(3))
        p, beta = np.empty((n, 3)), np.empty((n, 3))
        capsules.leg_quantities(q, *self._leg_tables, a, rho, s27, sph, normal, link2, link3, p, beta)
        return p, beta, LegState(a, rho, s27, sph, np.ones((n, 3), dtype=bool), normal, link2, link3)

    def check_configurations(self, q: np.ndarray, collisions: bool | None = None) -> FeasibilityResult:
        """Feasibility of tree configurations q (N, nq) or (nq,) (e.g. from the FK), every limit evaluated."""
        q = np.ascontiguousarray(np.atleast_2d(np.asarray(q, dtype=float)))
        p, beta, legs = self.configuration_legs(q)
        if q.shape[0] == 1:
            return self._finish_one(p, beta, legs, q, collisions)
        return self._finish(p, beta, legs, q, True, collisions)

    def check_configuration(self, q: np.ndarray) -> FeasibilityResult:
        """:meth:`check_configurations` of one configuration (N = 1): the compiled kernels and
        :meth:`_finish_one` on Python floats, no batch machinery (the same verdicts and margins)."""
        return self.check_configurations(np.asarray(q, dtype=float)[None, :])

    def _finish_one(self, p, beta, legs: LegState, q, collisions: bool | None) -> FeasibilityResult:
        """:meth:`_finish` of one configuration with every limit evaluated, on Python floats (the
        same operations in the same order, so the same margins, verdict and tightest limit)."""
        lim = self.limits
        inf = float("inf")
        m: dict[str, float] = {"ik": inf, "platform_z": float(p[0, 2]) - lim.platform_min_z}
        lo, hi = lim.s2_s7_angle
        a, s27, sph = legs.axis_distance[0].tolist(), legs.s2_s7[0].tolist(), legs.spherical[0].tolist()
        m["type_I"] = min(v - lim.min_S_to_axis1 for v in a)
        m["s2_s7_angle"] = min(min(v - lo, hi - v) for v in s27)
        m["spherical_range"] = min(lim.spherical_range - v for v in sph)
        lo_b, hi_b = self.beta_limits
        m["beta_range"] = min(min(v - lo_b, hi_b - v) for v in beta[0].tolist()) + 1e-9
        m["collision"] = inf
        colliding = False
        pairs: list[tuple[str, str]] = []
        dist = None
        if self._collisions_on(collisions):
            dist = self.collisions.distances(q)
            close = dist.close[0]
            if dist.row_min is not None:
                slack, colliding = float(dist.row_min[0]) - self.limits.safety_distance, bool(dist.row_close[0])
            else:
                slack = float(np.where(dist.exact[0] | ~close, dist.lower[0], dist.upper[0]).min()) - self.limits.safety_distance
                colliding = bool(close.any())
            m["collision"] = min(slack, -0.0) if colliding else max(slack, 0.0)
            if colliding:
                pairs = self.collisions.pair_names(close)
        failed, margin = None, 0.0
        for k in LIMITS:
            if (colliding if k == "collision" else m[k] < 0.0):
                failed, margin = k, m[k]
                break
        ok = failed is None
        tightest, tm = LIMITS[0], inf
        for k in LIMITS:
            r = m[k] / _SCALE[k]
            if r < tm:  # the first smallest, as np.argmin
                tightest, tm = k, r
        if ok:
            margin = m[tightest]
        if not math.isfinite(margin):
            margin = 0.0
        out = np.empty(1, dtype=object)
        out[0] = failed
        return FeasibilityResult(np.array([ok]), out, np.array([margin]), np.array([tightest], dtype="<U16"),
                                 {k: np.array([v]) for k, v in m.items()}, [pairs], legs, dist,
                                 np.zeros(1, dtype=np.int64) if dist is not None else None)

    def _collisions_on(self, collisions: bool | None) -> bool:
        return (not self.ignore_collisions) if collisions is None else bool(collisions) and not self.ignore_collisions

    def _finish(self, p, beta, legs: LegState, q, all_limits: bool, collisions: bool | None, pair_mask=None,
                tight: float = 0.0) -> FeasibilityResult:
        n = p.shape[0]
        margins: dict[str, np.ndarray] = {"ik": np.where(np.all(legs.ik_ok, axis=-1), np.inf, -1.0)}
        margins["platform_z"] = p[:, 2] - self.limits.platform_min_z
        margins.update(self._leg_margins(legs))
        lo_b, hi_b = self.beta_limits
        margins["beta_range"] = np.minimum(beta - lo_b, hi_b - beta).min(axis=-1) + 1e-9
        kin_ok = np.ones(n, dtype=bool)
        for k in LIMITS[:-1]:
            kin_ok &= margins[k] >= 0.0
        pairs: list[list[tuple[str, str]]] = [[] for _ in range(n)]
        colliding = np.zeros(n, dtype=bool)
        dist = None
        sel = None
        margins["collision"] = np.full(n, np.inf)
        if q is not None and self._collisions_on(collisions):
            sel = np.arange(n) if all_limits else np.nonzero(kin_ok)[0]
            if callable(pair_mask):
                kin = FeasibilityResult(kin_ok, np.full(n, None, dtype=object), np.zeros(n), np.full(n, "", dtype="<U16"),
                                        dict(margins), [[] for _ in range(n)], legs)
                pair_mask = pair_mask(kin)
            if sel.size:
                dist = self.collisions.distances(q[sel], pairs=None if pair_mask is None else np.asarray(pair_mask, dtype=bool)[sel], tight=tight)
                if dist.row_min is not None:
                    smin, hit = dist.row_min - self.limits.safety_distance, dist.row_close
                else:
                    slack = np.where(dist.exact, dist.lower, np.where(dist.close, dist.upper, dist.lower)) - self.limits.safety_distance
                    smin, hit = slack.min(axis=1), dist.close.any(axis=1)
                margins["collision"][sel] = np.where(hit, np.minimum(smin, -0.0), np.maximum(smin, 0.0))
                colliding[sel] = hit
                for row in np.nonzero(hit)[0]:
                    pairs[sel[row]] = self.collisions.pair_names(dist.close[row])
        ok = np.ones(n, dtype=bool)
        failed = np.full(n, None, dtype=object)
        margin = np.zeros(n)
        for k in LIMITS:
            bad = (colliding if k == "collision" else margins[k] < 0.0) & ok
            failed[bad] = k
            margin[bad] = margins[k][bad]
            ok &= ~bad
        M = np.stack([margins[k] for k in LIMITS], axis=0)
        rel = M / np.array([_SCALE[k] for k in LIMITS])[:, None]
        t_idx = np.argmin(rel, axis=0)
        tightest = np.array(LIMITS)[t_idx]
        tm = np.take_along_axis(M, t_idx[None, :], axis=0)[0]
        margin = np.where(ok, tm, margin)
        margin = np.where(np.isfinite(margin), margin, 0.0)
        return FeasibilityResult(ok, failed, margin, tightest, margins, pairs, legs, dist,
                                 sel if dist is not None else None)

    # -------------------------------------------------------------------- report
    def limits_report(self, q: np.ndarray) -> dict:
        """The ``limits`` block that ``ik``, ``fk``, ``view`` and the studies print: per limit the
        value closest to its bound, the bound, the margin (limit's unit, >= 0 inside) and
        ``ok``; ``within_limits``; ``failed`` (names); ``collisions`` (link pairs, distance).

        One configuration q (nq,), one pass: the leg quantities of :meth:`configuration_legs`
        (numpy with ``compiled=False``) and every pair's Coal distance from one all-pairs
        ``pin.computeDistances`` (:meth:`CollisionChecker.pair_distances`), so the verdicts are
        those of :meth:`check_configuration` (tested equal) and the collision numbers all-pairs
        Coal's.
        """
        q = np.asarray(q, dtype=float)
        _, _, legs = self.configuration_legs(q)
        lim = self.limits
        lo, hi = lim.s2_s7_angle
        block: dict = {}

        def entry(name, value, bound, margin, unit, leg=None):
            e = {"value": float(value), "limit": bound, "margin": float(margin), "unit": unit, "ok": bool(margin >= 0.0)}
            if leg is not None:
                e["leg"] = int(leg)
            block[name] = e

        z = float(q[self._leg_tables[0] + 2])  # the platform joint's z
        entry("platform_z", z, {"min": lim.platform_min_z}, z - lim.platform_min_z, "m")
        # on Python floats (first extreme, as np.argmin / np.argmax)
        first_min = lambda v: min(range(len(v)), key=v.__getitem__)  # noqa: E731
        a = legs.axis_distance[0].tolist()
        i = first_min(a)
        entry("type_I", a[i], {"min": lim.min_S_to_axis1}, a[i] - lim.min_S_to_axis1, "m", i + 1)
        s27 = legs.s2_s7[0].tolist()
        m = [min(v - lo, hi - v) for v in s27]
        i = first_min(m)
        entry("s2_s7_angle", s27[i], {"min": lo, "max": hi}, m[i], "rad", i + 1)
        s = legs.spherical[0].tolist()
        i = max(range(3), key=s.__getitem__)
        entry("spherical_range", s[i], {"max": lim.spherical_range}, lim.spherical_range - s[i], "rad", i + 1)
        b = q[self.robot.redundant_q].tolist()
        lo_b, hi_b = self.beta_limits
        mb = [min(v - lo_b, hi_b - v) + 1e-9 for v in b]
        i = first_min(mb)
        entry("beta_range", b[i], {"min": lo_b, "max": hi_b}, mb[i], "rad", i + 1)
        collisions = []
        if not self.ignore_collisions:
            d = self.collisions.pair_distances(q)
            k = int(np.argmin(d))  # the first nearest, as CollisionChecker.nearest_pair
            dmin = float(d[k])
            close = np.nonzero(d < self.collisions.safety)[0].tolist()  # the verdict of CollisionChecker.distances
            block["collision"] = {
                "value": dmin, "limit": {"min": lim.safety_distance}, "margin": dmin - lim.safety_distance, "unit": "m",
                "ok": not close, "nearest_pair": list(self.collisions.cyl.pair_bodies(k)),
                "model": self.collision_model_name,
            }
            collisions = [{"links": list(self.collisions.cyl.pair_bodies(j)), "distance_m": float(d[j])} for j in close]
        failed = [k for k, v in block.items() if not v["ok"]]
        return {"within_limits": not failed, "failed": failed, "collisions": collisions,
                "ignore_collisions": self.ignore_collisions, **block}

    # -------------------------------------------------------------------- violations
    def collision_violations(self, q: np.ndarray) -> list[Violation]:
        """Pairs of links closer than ``limits.safety_distance`` at the tree configuration q, one
        entry per pair of links with their closest distance (m; Coal's, every pair exact: one
        all-pairs :meth:`CollisionChecker.pair_distances`, no compiled kernel)."""
        margin = float(self.limits.safety_distance)
        exact = self.collisions.pair_distances(np.asarray(q, dtype=float))
        cyl = self.collisions.cyl
        by_links: dict[tuple[str, str], tuple[float, set[int]]] = {}
        for k in np.nonzero(exact < self.collisions.safety)[0]:
            key = cyl.pair_bodies(int(k))
            dist = float(exact[k])
            d0, geoms = by_links.get(key, (np.inf, set()))
            by_links[key] = (min(d0, dist), geoms | {int(cyl.first[k]), int(cyl.second[k])})
        return [
            Violation("collision", (fa, fb), dist, (margin, np.inf),
                      f"links {fa} and {fb} are {dist * 1e3:.1f} mm apart (safety distance {margin * 1e3:.1f} mm)",
                      tuple(sorted(geoms)))
            for (fa, fb), (dist, geoms) in by_links.items()
        ]

    def limit_violations(self, q: np.ndarray) -> list[Violation]:
        """Joint-range violations of Section VII-A at the tree configuration q, per leg:
        spherical joint (angle between link i3 and link i4, 0 when aligned), s_i2-s_i7 angle, S_i
        to the first actuator axis, beta_i within ``redundancy.beta_limits``, platform above
        ``limits.platform_min_z`` (values in m or rad, messages in mm and degrees)."""
        lim = self.limits
        q = np.asarray(q, dtype=float)
        res = self.check_configurations(q[None, :], collisions=False)
        L = res.legs
        out: list[Violation] = []
        lo_b, hi_b = self.robot.params.redundancy.beta_limits
        lo, hi = lim.s2_s7_angle
        for i in (1, 2, 3):
            leg = f"leg{i}"
            ang_s = float(L.spherical[0, i - 1])
            if ang_s > lim.spherical_range:
                out.append(Violation("spherical_range", (f"{leg}_link3", f"{leg}_link4"), ang_s, (0.0, lim.spherical_range),
                                     f"leg {i}: spherical joint at {np.degrees(ang_s):.1f} deg (range {np.degrees(lim.spherical_range):.0f} deg)"))
            ang_e = float(L.s2_s7[0, i - 1])
            if not lo <= ang_e <= hi:
                out.append(Violation("s2_s7_angle", (f"{leg}_link2", f"{leg}_link3"), ang_e, (lo, hi),
                                     f"leg {i}: angle between s_i2 and s_i7 is {np.degrees(ang_e):.1f} deg "
                                     f"(allowed [{np.degrees(lo):.0f}, {np.degrees(hi):.0f}] deg)"))
            dist = float(L.axis_distance[0, i - 1])
            if dist < lim.min_S_to_axis1:
                out.append(Violation("S_to_axis1", (f"{leg}_link1", f"{leg}_link3"), dist, (lim.min_S_to_axis1, np.inf),
                                     f"leg {i}: S_i is {dist * 1e3:.1f} mm from the first actuator axis (minimum {lim.min_S_to_axis1 * 1e3:.0f} mm)"))
            b = float(q[self.robot.redundant_q[i - 1]])
            if not lo_b - 1e-9 <= b <= hi_b + 1e-9:
                out.append(Violation("beta_range", (f"{leg}_link4",), b, (lo_b, hi_b),
                                     f"leg {i}: beta = {np.degrees(b):.1f} deg outside [{np.degrees(lo_b):.0f}, {np.degrees(hi_b):.0f}] deg"))
        z = float(res.margins["platform_z"][0] + lim.platform_min_z)
        if z < lim.platform_min_z:
            out.append(Violation("platform_z", ("platform",), z, (lim.platform_min_z, np.inf),
                                 f"platform centre at z = {z * 1e3:.1f} mm, below {lim.platform_min_z * 1e3:.0f} mm"))
        return out

    def violations(self, q: np.ndarray, collisions: bool = True, limits: bool = True) -> list[Violation]:
        """All violations at the tree configuration q: collisions (:meth:`collision_violations`)
        and joint limits (:meth:`limit_violations`), what the viewer highlights."""
        out: list[Violation] = []
        if collisions:
            out += self.collision_violations(q)
        if limits:
            out += self.limit_violations(q)
        return out

    def robot_platform_z(self, q: np.ndarray) -> float:
        """Height (m) of the platform centre at the tree configuration q."""
        p, _, _ = joints_from_configuration(self.robot, q)
        return float(p[0, 2])
