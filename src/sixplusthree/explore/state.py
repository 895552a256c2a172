"""The explorer's state and its one update function (no GUI here).

:class:`Explorer` holds what one robot needs for fast updates, preallocated once: the
:class:`~sixplusthree.model.feasibility.FeasibilityChecker` (every limit of Section VII-A, the
first failing by name), the exact actuated dynamics of each mounting (gravity torques, eqs. of
:mod:`sixplusthree.dynamics.exact`; reflected inertia of Sec. XI, beta held and beta free) and the
Pinocchio data of the visual model. :class:`ExplorerState` (frozen) is the pose the robot is
shown at, always feasible. :func:`update` takes a state and a :class:`Request` (what the page
changed), and returns :class:`Readouts`: the margins of the *requested* pose, and, at the pose
now shown, the type II closeness of set one and set two (Sec. IV), the felt inertia, the nine
motors' gravity torques and the scene transforms. A request that is unreachable or outside a
limit leaves the state at the last feasible pose (``Readouts.state`` is the input state) and
``Readouts.reason`` says why.

Units: SI inside (m, rad, kg, N m); the request and the waypoint row in the paper's units (mm,
deg), as the flags of the command line.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ..dynamics.exact import ActuatedDynamics
from ..dynamics.gravity import MOUNTINGS
from ..errors import InputError
from ..geometry import REFERENCE_POSITION
from ..kinematics.inverse import BRANCHES, JOINTS, branch_label, solve_batch
from ..kinematics.leg import DEFAULT_BRANCH, OK
from ..kinematics.redundancy import gripper_openings, opening_range
from ..model.configuration import tree_configurations
from ..model.feasibility import LIMITS, FeasibilityChecker
from ..view.overlays import PluckerLine, closeness_colour, plucker_lines

if TYPE_CHECKING:
    from ..model.loading import Robot

BRANCH_LABELS = tuple(branch_label(k) for k in range(len(BRANCHES)))
DEFAULT_LABEL = "/".join(DEFAULT_BRANCH)
#: margins at or above these count as comfortable (green); 0 is red. In the limit's unit.
COMFORT = {"platform_z": 0.05, "type_I": 0.05, "s2_s7_angle": math.radians(20.0), "spherical_range": math.radians(20.0),
           "beta_range": math.radians(10.0), "collision": 0.02}
READOUT_LIMITS = tuple(k for k in LIMITS if k != "ik")
TITLES = {"platform_z": "platform height", "type_I": "type I distance (S_i to axis 1)", "s2_s7_angle": "s2-s7 angle",
          "spherical_range": "spherical joint angle", "beta_range": "beta range", "collision": "closest link pair"}
#: semi-axis (m) of the inertia ellipsoid per kg of felt mass
ELLIPSOID_M_PER_KG = 0.25


# ------------------------------------------------------------------------------------- pose, request
@dataclass(frozen=True)
class Pose:
    """A request's or the shown pose: p (m), rpy (rad, Q = Rz(yaw) Ry(pitch) Rx(roll)), beta
    (rad), one IK branch label per leg ("+/outer/p", :data:`BRANCH_LABELS`), the mounting."""

    position: tuple[float, float, float]
    rpy: tuple[float, float, float]
    beta: tuple[float, float, float]
    branches: tuple[str, str, str] = (DEFAULT_LABEL,) * 3
    mounting: str = "upright"

    @property
    def rotation(self) -> np.ndarray:
        """Q = Rz(yaw) Ry(pitch) Rx(roll) (``pin.rpy.rpyToMatrix``, the convention of the flags)."""
        return pin.rpy.rpyToMatrix(*self.rpy)

    def waypoint(self) -> dict:
        """The waypoint row of the path tools: position_mm, rpy_deg, beta_deg (rounded to 1e-6)."""
        r = lambda v, s: [round(float(x) * s, 6) + 0.0 for x in v]  # noqa: E731
        return {"position_mm": r(self.position, 1e3), "rpy_deg": r(np.degrees(self.rpy), 1.0),
                "beta_deg": r(np.degrees(self.beta), 1.0)}


@dataclass(frozen=True)
class Request:
    """What the page changed; None keeps the current value. Position in mm, angles in deg;
    ``gripper_mm`` (delta_1, delta_3) of eq. (40) instead of ``beta_deg`` on sets with a gripper
    (beta_2 held); ``branches`` one label per leg; ``reset`` returns to the reference pose."""

    position_mm: tuple[float, float, float] | None = None
    rpy_deg: tuple[float, float, float] | None = None
    beta_deg: tuple[float, float, float] | None = None
    gripper_mm: tuple[float, float] | None = None
    branches: tuple[str, str, str] | None = None
    mounting: str | None = None
    reset: bool = False


# ------------------------------------------------------------------------------------- readouts
@dataclass(frozen=True)
class Margin:
    """One limit's margin at the requested pose: ``value`` the quantity nearest its bound
    (limit's unit), ``margin`` (>= 0 inside), ``leg`` (1..3, 0 when not a leg's), ``fraction`` =
    margin / comfort clipped to [0, 1] (1 green, 0 red), ``detail`` (the link pair)."""

    name: str
    value: float
    margin: float
    unit: str
    ok: bool
    leg: int = 0
    detail: str = ""

    @property
    def fraction(self) -> float:
        """``margin`` over the limit's comfortable margin, clipped to [0, 1] (1 for an infinite margin)."""
        return float(np.clip(self.margin / COMFORT[self.name], 0.0, 1.0)) if math.isfinite(self.margin) else 1.0

    @property
    def colour(self) -> tuple[float, float, float]:
        """RGB in [0, 1] from green (comfortable) through yellow to red (at or past the limit)."""
        return closeness_colour(self.fraction)

    @property
    def evaluated(self) -> bool:
        """False where no leg had an IK solution to measure this limit on."""
        return math.isfinite(self.margin)

    def text(self) -> str:
        """'52.1 mm (margin 32.1 mm, leg 2)' in the paper's units."""
        if not self.evaluated:
            return "not evaluated (no leg has an IK solution)"
        s = 1e3 if self.unit == "m" else math.degrees(1.0)
        u = "mm" if self.unit == "m" else "deg"
        where = f", leg {self.leg}" if self.leg else ""
        detail = f", {self.detail}" if self.detail else ""
        return f"{self.value * s:.1f} {u} (margin {self.margin * s:+.1f} {u}{where}{detail})"


@dataclass(frozen=True)
class Inertia:
    """The felt translational inertia at the platform frame (Sec. XI): M_lin = ((Lambda^-1)_lin)^-1
    (3, 3) kg, so that 1 / (e^T M_lin^-1 e) is the perceived mass along e with the rotation left
    free; ``principal_kg`` its eigenvalues (ascending), ``axes`` (3, 3) its eigenvectors (columns)."""

    matrix: np.ndarray
    principal_kg: np.ndarray
    axes: np.ndarray

    @classmethod
    def from_lambda(cls, Lambda: np.ndarray) -> Inertia:
        """The felt inertia of the operational-space inertia ``Lambda`` (6, 6): M_lin (3, 3) kg, its
        eigenvalues (kg, ascending) and eigenvectors (a right-handed frame)."""
        M = np.linalg.inv(np.linalg.inv(Lambda)[:3, :3])
        M = 0.5 * (M + M.T)
        w, V = np.linalg.eigh(M)
        if np.linalg.det(V) < 0:
            V[:, 2] = -V[:, 2]
        return cls(M, w, V)

    def ellipsoid(self, scale: float = ELLIPSOID_M_PER_KG) -> tuple[np.ndarray, np.ndarray]:
        """(semi-axes (3,) m, rotation (3, 3)) of the drawn ellipsoid: ``scale`` m per kg."""
        return scale * self.principal_kg, self.axes


@dataclass(frozen=True)
class Shown:
    """What is drawn at the shown (feasible) pose."""

    q: np.ndarray  # tree configuration
    visuals: dict[str, np.ndarray]  # visual geometry name -> 4x4 placement (m)
    platform: np.ndarray  # 4x4 placement of the platform frame
    lines: list[PluckerLine]  # Sec. IV, with their closeness (the set measure)
    closeness: tuple[float, float]  # (set one, set two), 0 singular .. 1 far
    inertia_held: Inertia
    inertia_free: Inertia
    gravity_nm: np.ndarray  # (9,) motor torques holding the robot against gravity, paper order
    torque_continuous_nm: float


@dataclass(frozen=True)
class ExplorerState:
    """The pose the robot is shown at (always feasible), its drawing, and the explorer (models
    and preallocated data) that computed it."""

    explorer: Explorer = field(repr=False, compare=False)
    pose: Pose
    shown: Shown = field(repr=False)


@dataclass(frozen=True)
class Readouts:
    """Result of :func:`update`. ``accepted``: the request was feasible and is now shown;
    otherwise ``reason`` says why and ``state`` is the previous one. ``margins`` and ``failed``
    (first failing limit in :data:`~sixplusthree.model.feasibility.LIMITS` order, "" if none)
    are those of the *requested* pose."""

    state: ExplorerState
    requested: Pose
    accepted: bool
    reason: str
    failed: str
    margins: list[Margin]

    @property
    def shown(self) -> Shown:
        """What is drawn at the shown pose (always feasible: the last accepted request's)."""
        return self.state.shown

    def margin(self, name: str) -> Margin:
        """The margin of the limit ``name``."""
        return next(m for m in self.margins if m.name == name)

    def summary(self) -> dict:
        """SI, unit-suffixed keys (the page's panel, the snapshot's comment, ``--json``-style)."""
        s = self.shown
        return {
            "accepted": self.accepted, "reason": self.reason, "failed": self.failed,
            "margins": {m.name: {"value": m.value, "margin": m.margin, "unit": m.unit, "ok": m.ok, "leg": m.leg,
                                 **({"detail": m.detail} if m.detail else {})} for m in self.margins},
            "closeness_set_one": s.closeness[0], "closeness_set_two": s.closeness[1],
            "felt_mass_beta_held_kg": s.inertia_held.principal_kg.tolist(),
            "felt_mass_beta_free_kg": s.inertia_free.principal_kg.tolist(),
            "gravity_torques_nm": s.gravity_nm.tolist(),
            "torque_continuous_nm": s.torque_continuous_nm,
        }


# ------------------------------------------------------------------------------------- engine
class Explorer:
    """Preallocated models and data of one robot for :func:`update` (see the module doc)."""

    def __init__(self, robot: Robot, collision_model: str = "paper"):
        self.robot = robot
        self.params = robot.params
        self.checker = FeasibilityChecker(robot, collision_model=collision_model)
        self._dynamics: dict[str, ActuatedDynamics] = {}
        self.data = robot.create_data()
        self.vdata = pin.GeometryData(robot.visual_model)
        self.visual_names = [g.name for g in robot.visual_model.geometryObjects]
        self.beta_limits = tuple(float(b) for b in self.params.redundancy.beta_limits)
        g = self.params.gripper
        self.gripper = g is not None
        self.beta2_held = float(g.beta_2) if g is not None else None
        self.opening_range = opening_range(self.params) if g is not None else None
        self.torque_continuous = float(self.params.motor.torque_continuous)

    def dynamics(self, mounting: str) -> ActuatedDynamics:
        """The actuated dynamics for ``mounting`` (upright or inverted), built once and cached; an unknown
        mounting is an :class:`~sixplusthree.errors.InputError`."""
        if mounting not in MOUNTINGS:
            raise InputError(f"mounting {mounting!r} unknown; allowed: {', '.join(MOUNTINGS)}")
        if mounting not in self._dynamics:
            self._dynamics[mounting] = ActuatedDynamics(self.robot, mounting)
        return self._dynamics[mounting]

    def layer_checker(self) -> FeasibilityChecker:
        """The checker of the workspace layers (working branch on every leg, as the studies)."""
        return self.checker

    def reference_pose(self, mounting: str = "upright") -> Pose:
        """p = (0, 0, 350) mm, Q = I, beta of the set, working branch on every leg."""
        return Pose(tuple(map(float, REFERENCE_POSITION)), (0.0, 0.0, 0.0), tuple(map(float, self.params.redundancy.beta)),
                    (DEFAULT_LABEL,) * 3, mounting)

    def openings(self, beta) -> tuple[float, float] | None:
        """Finger openings (delta_1, delta_3) in m of eq. (40), None without a gripper."""
        return tuple(float(x) for x in gripper_openings(self.params, np.asarray(beta))) if self.gripper else None

    # ------------------------------------------------------------------ the pieces of update
    def evaluate(self, pose: Pose) -> tuple[str, str, list[Margin], np.ndarray | None]:
        """(failed, reason, margins, q or None when the IK fails) of a pose: every limit."""
        p = np.asarray(pose.position, dtype=float)[None]
        Q = pose.rotation[None]
        b = np.asarray(pose.beta, dtype=float)[None]
        ch = self.checker
        ik = solve_batch(ch.geometry, p, Q, b, list(pose.branches))
        joints = {k: getattr(ik, k) for k in JOINTS}
        legs = ch.leg_state(ik.position, ik.rotation, ik.beta, joints, ik.status == OK)
        lim = ch.limits
        lo, hi = lim.s2_s7_angle
        lo_b, hi_b = ch.beta_limits
        ok_legs = ik.status[0] == OK
        margins: list[Margin] = []

        def leg_entry(name, values, margin_values, unit):
            m = np.where(ok_legs, margin_values, np.inf)  # a leg without IK has no joint values to measure
            i = int(np.argmin(m))
            if not np.isfinite(m[i]):
                margins.append(Margin(name, math.nan, math.inf, unit, True, 0))
                return
            margins.append(Margin(name, float(values[i]), float(m[i]), unit, bool(m[i] >= 0.0), i + 1))

        z = float(p[0, 2])
        margins.append(Margin("platform_z", z, z - lim.platform_min_z, "m", z >= lim.platform_min_z))
        a = legs.axis_distance[0]
        leg_entry("type_I", a, a - lim.min_S_to_axis1, "m")
        s = legs.s2_s7[0]
        leg_entry("s2_s7_angle", s, np.minimum(s - lo, hi - s), "rad")
        sp = legs.spherical[0]
        leg_entry("spherical_range", sp, lim.spherical_range - sp, "rad")
        mb = np.minimum(b[0] - lo_b, hi_b - b[0]) + 1e-9
        i = int(np.argmin(mb))
        margins.append(Margin("beta_range", float(b[0, i]), float(mb[i]), "rad", bool(mb[i] >= 0.0), i + 1))
        q = None
        if ik.ok[0]:
            q = tree_configurations(self.robot, ik)[0]
            if not ch.ignore_collisions:
                # the verdict of all-pairs Coal and its nearest pair, Coal asked only near the margin
                k, dmin = ch.collisions.nearest_pair(q)
                pair = " - ".join(ch.collisions.cyl.pair_bodies(k))
                hit = bool(ch.collisions.distances(q[None]).close[0].any())
                margins.append(Margin("collision", dmin, dmin - lim.safety_distance, "m", not hit, 0, pair))
        if not ik.ok[0]:
            leg, why = ik.failures(0)[0]
            return "ik", f"unreachable: leg {leg} ({pose.branches[leg - 1]}): {why}", margins, None
        for m in margins:  # LIMITS order: platform_z, type_I, s2_s7_angle, spherical_range, beta_range, collision
            if not m.ok:
                return m.name, f"outside a limit: {TITLES[m.name]} {m.text()}", margins, q
        return "", "", margins, q

    def draw(self, pose: Pose, q: np.ndarray) -> Shown:
        """Everything drawn at a feasible pose: transforms, Plücker lines, inertia, gravity."""
        model, data, vdata = self.robot.model, self.data, self.vdata
        pin.framesForwardKinematics(model, data, q)
        pin.updateGeometryPlacements(model, data, self.robot.visual_model, vdata)
        visuals = {n: vdata.oMg[k].homogeneous.copy() for k, n in enumerate(self.visual_names)}
        platform = data.oMf[self.robot.platform_frame].homogeneous.copy()
        p, Q, b = np.asarray(pose.position), pose.rotation, np.asarray(pose.beta)
        lines = plucker_lines(self.robot.geometry, p, Q, b)
        closeness = (lines[0].closeness, lines[3].closeness)
        dyn = self.dynamics(pose.mounting)
        terms = dyn.evaluate(q, np.zeros(9))
        held = Inertia.from_lambda(dyn.reflected_inertia(q, True))
        free = Inertia.from_lambda(dyn.reflected_inertia(q, False))
        return Shown(q.copy(), visuals, platform, lines, closeness, held, free, terms.g.copy(), self.torque_continuous)

    # ------------------------------------------------------------------ request -> pose
    def requested_pose(self, current: Pose, request: Request) -> Pose:
        """The pose a request asks for (InputError for malformed values: non-finite numbers,
        unknown branch or mounting, openings on a set without a gripper)."""
        base = self.reference_pose(request.mounting or current.mounting) if request.reset else current
        pos, rpy, beta = base.position, base.rpy, base.beta
        if request.position_mm is not None:
            pos = tuple(float(x) * 1e-3 for x in _finite("position (mm)", request.position_mm, 3))
        if request.rpy_deg is not None:
            rpy = tuple(math.radians(float(x)) for x in _finite("rpy (deg)", request.rpy_deg, 3))
        if request.beta_deg is not None and request.gripper_mm is not None:
            raise InputError("give either beta or the gripper openings, not both")
        if request.beta_deg is not None:
            beta = tuple(math.radians(float(x)) for x in _finite("beta (deg)", request.beta_deg, 3))
            if self.beta2_held is not None and abs(beta[1] - self.beta2_held) > 1e-9:
                raise InputError(f"beta_2 = {math.degrees(beta[1]):.6g} deg, but parameter set {self.params.name!r} holds "
                                 f"beta_2 at {math.degrees(self.beta2_held):.6g} deg (gripper on legs 1 and 3)")
        if request.gripper_mm is not None:
            if not self.gripper:
                raise InputError(f"parameter set {self.params.name!r} has no gripper: give beta instead of openings")
            d1, d3 = (float(x) * 1e-3 for x in _finite("gripper openings (mm)", request.gripper_mm, 2))
            A = self.params.gripper.A
            # eq. (40) inverted; an opening past the mechanical range gives beta outside its limits
            beta = (math.acos(float(np.clip(d1 / A - 0.5, -1, 1))), self.beta2_held, math.acos(float(np.clip(0.5 - d3 / A, -1, 1))))
            lo, hi = self.opening_range
            for name, d in (("delta_1", d1), ("delta_3", d3)):
                if not lo - 1e-12 <= d <= hi + 1e-12:
                    raise InputError(f"gripper opening {name} = {d * 1e3:.6g} mm is out of range [{lo * 1e3:.6g}, {hi * 1e3:.6g}] mm")
        branches = base.branches
        if request.branches is not None:
            branches = tuple(str(x) for x in request.branches)
            if len(branches) != 3 or any(x not in BRANCH_LABELS for x in branches):
                raise InputError(f"branches {request.branches!r}: need one per leg from {', '.join(BRANCH_LABELS)}")
        mounting = request.mounting or base.mounting
        if mounting not in MOUNTINGS:
            raise InputError(f"mounting {mounting!r} unknown; allowed: {', '.join(MOUNTINGS)}")
        return Pose(pos, rpy, beta, branches, mounting)


def _finite(what: str, values, n: int) -> np.ndarray:
    v = np.asarray(values, dtype=float).reshape(-1)
    if v.size != n or not np.all(np.isfinite(v)):
        raise InputError(f"{what}: need {n} finite numbers, got {list(np.asarray(values).reshape(-1))}")
    return v


def initial_state(explorer: Explorer, pose: Pose | None = None) -> ExplorerState:
    """The state at ``pose`` (default: the reference pose); InputError when it is infeasible."""
    pose = pose or explorer.reference_pose()
    failed, reason, _, q = explorer.evaluate(pose)
    if failed:
        raise InputError(f"the start pose is not feasible: {reason}")
    return ExplorerState(explorer, pose, explorer.draw(pose, q))


def update(state: ExplorerState, request: Request) -> Readouts:
    """The one update the page's callbacks call: evaluate the requested pose (IK in the legs'
    branches, assembly, every limit and link pair); if it is feasible draw it (transforms,
    closeness, felt inertia, gravity torques) and return the new state, otherwise keep ``state``
    and say why. A malformed request (InputError) is reported the same way."""
    explorer = state.explorer
    try:
        pose = explorer.requested_pose(state.pose, request)
    except InputError as exc:
        return Readouts(state, state.pose, False, f"invalid request: {exc}", "input", [])
    failed, reason, margins, q = explorer.evaluate(pose)
    if failed:
        return Readouts(state, pose, False, reason, failed, margins)
    if pose.mounting != state.pose.mounting or q is None or not np.array_equal(q, state.shown.q):
        state = ExplorerState(explorer, pose, explorer.draw(pose, q))
    else:
        state = dataclasses.replace(state, pose=pose)
    return Readouts(state, pose, True, "", "", margins)
