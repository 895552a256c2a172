"""The metric registry: name -> function(design context, resolution) -> float, with unit and goal.

Every metric calls the library's own study code for one design (no second implementation):
the workspace metrics call :mod:`sixplusthree.workspace` (``workspace_volume`` is the
``volume_m3`` of ``sixplusthree workspace translational`` at the same resolution), the dynamics
metrics :mod:`sixplusthree.dynamics`, the singularity margin :mod:`sixplusthree.singularity`.
A metric whose package is not part of this build is refused before the sweep starts
(:func:`resolve`). Adding a metric is one :func:`register` call::

    @register("my_metric", unit="m", goal="max", description="...")
    def my_metric(ctx: DesignContext, res: Resolution) -> float: ...

``goal`` says which way is better ("max" or "min"): it picks the best design per metric and the
Pareto front. A metric raises (any exception) when it is undefined for a design; the sweep then
records the design as ``failed`` with the message, and goes on.
"""

from __future__ import annotations

import importlib.util
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..errors import SweepError
from .design import DesignContext

# The fixed box of the IK grid metrics (m): the same for every design, so the numbers compare.
GRID_XY = 0.60  # |x|, |y| <= 0.60 m
GRID_Z = (0.0, 0.90)  # 0 < z <= 0.90 m (the base plane z = 0 is the lower workspace boundary)
MAX_GRID_POINTS = 4_000_000  # budget of the IK grid (poses per design)


def collision_models() -> tuple[str, ...]:
    """The collision models of the feasibility checker (the ``workspace`` command's choices)."""
    try:
        from ..model.feasibility import COLLISION_MODELS
    except ImportError:  # a build without the workspace package
        return ("paper",)
    return tuple(COLLISION_MODELS)


@dataclass(frozen=True)
class Resolution:
    """Resolution of the per-design studies (the ``workspace`` command's options, same meaning).

    step_mm: translational layer / radial step (mm); dp_step_mm: radial step if different
    (None = step_mm); step_deg: angular step of the translational directions and of the
    orientational grid (deg); ignore_collisions, collision_model: as in ``workspace``;
    grid_step_mm: spacing of the fixed IK grid of ``reachable_fraction`` (mm);
    torque_step_mm: spacing of the grid of ``peak_static_torque`` (mm).
    """

    step_mm: float = 10.0
    dp_step_mm: float | None = None
    step_deg: float = 5.0
    ignore_collisions: bool = False
    collision_model: str = "paper"
    grid_step_mm: float = 20.0
    torque_step_mm: float = 50.0

    def check(self) -> Resolution:
        """InputError naming the option for a step outside its range."""
        for name in ("step_mm", "step_deg", "grid_step_mm", "torque_step_mm"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise SweepError(f"--{name.replace('_', '-')} must be a positive number, got {v!r}")
        if self.dp_step_mm is not None and not (math.isfinite(self.dp_step_mm) and self.dp_step_mm > 0):
            raise SweepError(f"--dp-step-mm must be a positive number, got {self.dp_step_mm!r}")
        for name, lo in (("step_mm", 0.5), ("grid_step_mm", 2.0), ("torque_step_mm", 5.0), ("step_deg", 0.25)):
            if getattr(self, name) < lo:
                raise SweepError(f"--{name.replace('_', '-')} {getattr(self, name)!r} is below the sweep's limit {lo}")
        if self.dp_step_mm is not None and self.dp_step_mm < 0.5:
            raise SweepError(f"--dp-step-mm {self.dp_step_mm!r} is below the sweep's limit 0.5")
        if self.collision_model not in collision_models():
            raise SweepError(f"--collision-model {self.collision_model!r}; allowed: {', '.join(collision_models())}")
        return self

    def translational_options(self):
        """The options of ``sixplusthree workspace translational`` at this resolution; jobs = 1
        because the sweep runs designs in parallel (and a Dask worker process may not fork)."""
        from ..workspace.translational import TranslationalOptions

        return TranslationalOptions(
            step_m=self.step_mm * 1e-3,
            dp_step_m=None if self.dp_step_mm is None else self.dp_step_mm * 1e-3,
            step_deg=self.step_deg,
            ignore_collisions=self.ignore_collisions,
            collision_model=self.collision_model,
            jobs=1,
        )

    def orientational_options(self):
        """The options of ``sixplusthree workspace orientational`` (reference position), jobs = 1."""
        from ..workspace.orientational import OrientationalOptions

        return OrientationalOptions(step_deg=self.step_deg, ignore_collisions=self.ignore_collisions,
                                    collision_model=self.collision_model, jobs=1)

    def check_workspace(self) -> None:
        """The workspace studies' own validation of these options (their budgets and ranges)."""
        from ..errors import ParameterError

        try:
            self.translational_options().validate()
            self.orientational_options().validate()
        except ParameterError as exc:
            raise SweepError(f"workspace resolution: {exc}") from None


@dataclass(frozen=True)
class Metric:
    """A registered metric: its name, unit, goal (min or max), description, function(design context, resolution) ->
    float and the modules it needs."""
    name: str
    unit: str
    goal: str  # "max" or "min"
    description: str
    fn: Callable[[DesignContext, Resolution], float]
    requires: tuple[str, ...] = ()  # modules that must be importable

    def available(self) -> bool:
        """Whether every module the metric needs imports."""
        return all(importlib.util.find_spec(m) is not None for m in self.requires)

    def describe(self) -> dict:
        """The metric as a JSON-able dict (name, unit, goal, description)."""
        return {"unit": self.unit, "goal": self.goal, "description": self.description}


METRICS: dict[str, Metric] = {}


def register(name: str, unit: str, goal: str, description: str, requires: tuple[str, ...] = ()):
    """Decorator: register a metric function under ``name`` with its unit, goal and description."""
    if goal not in ("max", "min"):
        raise ValueError(f"goal must be 'max' or 'min', got {goal!r}")

    def deco(fn):
        METRICS[name] = Metric(name, unit, goal, description, fn, tuple(requires))
        return fn

    return deco


def resolve(names: list[str] | tuple[str, ...]) -> list[Metric]:
    """The metrics named (in order); unknown or unavailable ones are a one-line SweepError.
    A :class:`Metric` instance passes as it is (a metric of a script, shipped to the workers by
    value)."""
    if not names:
        raise SweepError("--metrics: name at least one metric")
    out = []
    for n in names:
        if isinstance(n, Metric):
            out.append(n)
            continue
        if n not in METRICS:
            raise SweepError(f"--metrics: unknown metric {n!r}; known: {', '.join(sorted(METRICS))}")
        m = METRICS[n]
        if not m.available():
            raise SweepError(f"--metrics: {n!r} needs {', '.join(m.requires)}, which this build does not have")
        if m in out:
            raise SweepError(f"--metrics: {n!r} named twice")
        out.append(m)
    return out


def evaluate(metric: Metric, ctx: DesignContext, res: Resolution) -> float:
    """The value of ``metric`` for one design (a finite float; a non-finite value is refused)."""
    v = metric.fn(ctx, res)
    v = float(v)
    if not math.isfinite(v):
        raise ValueError(f"{metric.name} is not finite ({v})")
    return v


# ------------------------------------------------------------------ metrics of the model and singularities
@register("singularity_margin", unit="m", goal="max",
          description="eq. (35) margin l4* - l4: the largest l4 with no set-one line (3/4 R_p on an equilateral platform) minus l4")
def singularity_margin(ctx: DesignContext, res: Resolution) -> float:
    """Eq. (35) margin (m): the largest l4 with no set-one line minus the design's l4."""
    from ..singularity.set_one import line_free_radius

    g = ctx.geometry
    return line_free_radius(g.d[:, :2]).radius - g.l4


@register("set_two_measure", unit="1", goal="max",
          description="set-two closeness (Fig. 7) at the design's beta, 0 singular, 1 far; pose-independent")
def set_two_measure(ctx: DesignContext, res: Resolution) -> float:
    """Set-two closeness (in [0, 1], 0 singular) at the design's beta (Fig. 7)."""
    from ..singularity.measures import set_two_from_beta

    return float(set_two_from_beta(np.array(ctx.params.redundancy.beta), ctx.params.geometry.R_p))


@register("moving_mass", unit="kg", goal="min", description="total mass of the moving bodies (robot.moving_mass())")
def moving_mass(ctx: DesignContext, res: Resolution) -> float:
    """Moving mass of the design (kg)."""
    return ctx.robot.moving_mass()


def ik_grid_size(step: float) -> float:
    """Poses of :func:`ik_grid` at ``step`` (m), in floating point (no allocation, no int() of
    an overflow): checked against :data:`MAX_GRID_POINTS` before a sweep dispatches a design."""
    n_xy = math.floor(GRID_XY / step + 1e-9) if math.isfinite(GRID_XY / step) else math.inf
    n_z = math.floor((GRID_Z[1] - GRID_Z[0]) / step + 1e-9) if math.isfinite(GRID_Z[1] / step) else math.inf
    return float(2 * n_xy + 1) ** 2 * float(n_z)


# the metrics that evaluate the fixed grid, by the resolution field that spaces it
GRID_METRICS = {"grid_step_mm": ("reachable_fraction", "reachable_volume"), "torque_step_mm": ("peak_static_torque",)}


def check_grids(res: Resolution, names) -> None:
    """The workers' own budget of the fixed grid (:data:`MAX_GRID_POINTS` poses per design),
    applied before any design is dispatched, for the metrics in ``names`` that use it."""
    for field_name, users in GRID_METRICS.items():
        used = [n for n in names if n in users]
        if not used:
            continue
        step_mm = getattr(res, field_name)
        total = ik_grid_size(step_mm * 1e-3)
        if total > MAX_GRID_POINTS:
            raise SweepError(f"--{field_name.replace('_', '-')} {step_mm:g} mm: the grid of {', '.join(used)} would have "
                             f"{total:.0f} poses per design, more than the budget of {MAX_GRID_POINTS}; use a coarser step")


def ik_grid(step: float) -> np.ndarray:
    """The fixed grid of positions (N, 3) m of the IK metrics: |x|, |y| <= GRID_XY,
    GRID_Z[0] < z <= GRID_Z[1], spacing ``step`` (m), centred on the z axis."""
    total = ik_grid_size(step)
    if total > MAX_GRID_POINTS:
        raise SweepError(f"the IK grid at {step * 1e3:g} mm has {total:.0f} poses, more than the budget of {MAX_GRID_POINTS}")
    n_xy = int(math.floor(GRID_XY / step + 1e-9))
    xy = np.arange(-n_xy, n_xy + 1) * step
    n_z = int(math.floor((GRID_Z[1] - GRID_Z[0]) / step + 1e-9))
    z = GRID_Z[0] + np.arange(1, n_z + 1) * step
    X, Y, Z = np.meshgrid(xy, xy, z, indexing="ij")
    return np.stack([X.ravel(), Y.ravel(), Z.ravel()], axis=-1)


def _reachable(ctx: DesignContext, step: float) -> tuple[np.ndarray, np.ndarray]:
    from ..kinematics.inverse import solve_batch

    key = ("ik_grid", step)
    if key not in ctx.cache:
        p = ik_grid(step)
        beta = np.array(ctx.params.redundancy.beta)
        ok = np.zeros(len(p), dtype=bool)
        chunk = 200_000
        for a in range(0, len(p), chunk):
            ok[a:a + chunk] = solve_batch(ctx.geometry, p[a:a + chunk], np.eye(3), beta).ok
        ctx.cache[key] = (p, ok)
    return ctx.cache[key]


@register("reachable_fraction", unit="1", goal="max",
          description="fraction of the fixed grid (|x|,|y| <= 0.6 m, 0 < z <= 0.9 m, Q = I, the design's beta) where the "
                      "closed-form IK of the working branch exists (no joint limits, no collisions)")
def reachable_fraction(ctx: DesignContext, res: Resolution) -> float:
    """Fraction of the fixed grid the closed-form IK reaches (1)."""
    p, ok = _reachable(ctx, res.grid_step_mm * 1e-3)
    return float(ok.mean())


@register("reachable_volume", unit="m^3", goal="max",
          description="volume of the IK-reachable points of the fixed grid (count x step^3), Q = I, no limits")
def reachable_volume(ctx: DesignContext, res: Resolution) -> float:
    """Volume of the IK-reachable grid points (m^3)."""
    step = res.grid_step_mm * 1e-3
    p, ok = _reachable(ctx, step)
    return float(ok.sum()) * step**3


# ------------------------------------------------------------- metrics of the workspace studies
def _translational(ctx: DesignContext, res: Resolution):
    if "translational" not in ctx.cache:
        from ..workspace import translational

        ctx.cache["translational"] = translational.compute(ctx.robot, res.translational_options()).summary()
    return ctx.cache["translational"]


def _orientational(ctx: DesignContext, res: Resolution):
    if "orientational" not in ctx.cache:
        from ..workspace import orientational

        ctx.cache["orientational"] = orientational.compute(ctx.robot, res.orientational_options()).summary()
    return ctx.cache["orientational"]


@register("workspace_volume", unit="m^3", goal="max", requires=("sixplusthree.workspace.translational",),
          description="translational workspace volume (volume_m3 of `sixplusthree workspace translational`, Q = I, "
                      "limits and collisions of Sec. VII-A) at the sweep's resolution")
def workspace_volume(ctx: DesignContext, res: Resolution) -> float:
    """Translational workspace volume (m^3) of the translational study at the sweep's resolution."""
    return _translational(ctx, res)["volume_m3"]


def _translational_value(ctx: DesignContext, res: Resolution, key: str) -> float:
    v = _translational(ctx, res)[key]
    if v is None:
        raise ValueError(f"{key} is undefined: no feasible height at d_p = 0")
    return v


@register("h_max", unit="m", goal="max", requires=("sixplusthree.workspace.translational",),
          description="highest feasible platform height at d_p = 0 (h_max_m of the translational workspace)")
def h_max(ctx: DesignContext, res: Resolution) -> float:
    """Highest feasible platform height at d_p = 0 (m)."""
    return _translational_value(ctx, res, "h_max_m")


@register("h_start", unit="m", goal="min", requires=("sixplusthree.workspace.translational",),
          description="lowest feasible platform height at d_p = 0 (h_start_m; 0 when the base plane is reached)")
def h_start(ctx: DesignContext, res: Resolution) -> float:
    """Lowest feasible platform height at d_p = 0 (m)."""
    return _translational_value(ctx, res, "h_start_m")


@register("nonconvex_layers", unit="1", goal="min", requires=("sixplusthree.workspace.translational",),
          description="translational layers that are not convex (nonconvex_layers; Sec. VII-A: alpha = pi makes them convex)")
def nonconvex_layers(ctx: DesignContext, res: Resolution) -> float:
    """Number of non-convex translational layers."""
    return float(_translational(ctx, res)["nonconvex_layers"])


@register("type_one_rays", unit="1", goal="min", requires=("sixplusthree.workspace.translational",),
          description="fraction of the translational rays stopped by the type I limit (S_i within 20 mm of the first axis)")
def type_one_rays(ctx: DesignContext, res: Resolution) -> float:
    """Fraction of the translational rays stopped by the type I limit (1)."""
    counts = _translational(ctx, res)["stopped_by"]
    total = sum(counts.values())
    return counts.get("type_I", 0) / total if total else 0.0


@register("min_tilt", unit="rad", goal="max", requires=("sixplusthree.workspace.orientational",),
          description="worst-direction largest tilt at zero torsion, p = (0, 0, 350) mm (zero_torsion_min_tilt_rad, Fig. 5)")
def min_tilt(ctx: DesignContext, res: Resolution) -> float:
    """Worst-azimuth largest tilt at zero torsion (rad, Fig. 5)."""
    v = _orientational(ctx, res)["zero_torsion_min_tilt_rad"]
    if v is None:
        raise ValueError("the zero-torsion section is infeasible at the reference position")
    return float(v)


@register("torsion_span", unit="rad", goal="max", requires=("sixplusthree.workspace.orientational",),
          description="span of reachable torsion at p = (0, 0, 350) mm (torsion_span_rad, Fig. 4; paper 220 deg)")
def torsion_span(ctx: DesignContext, res: Resolution) -> float:
    """Torsion span at the reference position (rad, Fig. 4)."""
    return float(_orientational(ctx, res)["torsion_span_rad"])


# --------------------------------------------------------------- metrics of the dynamics study
@register("perceived_mass", unit="kg", goal="min", requires=("sixplusthree.dynamics.reflected",),
          description="largest of the perceived masses along x, y, z (1 / (Lambda^-1)_kk, beta held) at the reference pose")
def perceived_mass(ctx: DesignContext, res: Resolution) -> float:
    """Largest perceived mass along x, y, z at the reference pose (kg, beta held)."""
    from ..dynamics.reflected import perceived_mass_kg, reflected_inertia
    from ..model.configuration import reference_configuration

    robot = ctx.robot
    q = reference_configuration(robot)
    m = perceived_mass_kg(reflected_inertia(robot, robot.create_data(), q, beta_held=True))
    return max(m["x"], m["y"], m["z"])


@register("peak_static_torque", unit="N m", goal="min",
          requires=("sixplusthree.dynamics.table", "sixplusthree.dynamics.grids", "sixplusthree.model.feasibility"),
          description="largest |gravity torque| of the nine motors (g_a = G^T g, upright; dynamics.table."
                      "peak_static_torque) over the feasible points (FeasibilityChecker: limits of Sec. VII-A and "
                      "collisions as the resolution says) of the fixed grid at torque_step_mm, Q = I, the design's beta")
def peak_static_torque(ctx: DesignContext, res: Resolution) -> float:
    """Peak static motor torque (N m) over the feasible points of the sweep's torque grid."""
    from ..dynamics.grids import configurations
    from ..dynamics.table import peak_static_torque as peak
    from ..model.feasibility import FeasibilityChecker

    robot = ctx.robot
    p = ik_grid(res.torque_step_mm * 1e-3)
    beta = np.array(ctx.params.redundancy.beta)
    checker = FeasibilityChecker(robot, collision_model=res.collision_model, ignore_collisions=res.ignore_collisions)
    ok = checker.check_poses(p, np.eye(3), beta).ok
    if not ok.any():
        raise ValueError("no point of the torque grid is feasible")
    n = int(ok.sum())
    return peak(robot, configurations(robot, p[ok], np.zeros((n, 3)), np.tile(beta, (n, 1))).q)
