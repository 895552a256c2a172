"""The dynamics table (Sections IX-XII) computed: the exact 9 x 9 model, the paper's leg model
(eqs. 41-42), the felt inertia, static torques with and without counterweights and their
optimum, and the acceleration capability over a translational grid (Q = I) and a roll-pitch grid
at the reference position, plus the leg model over a grid of leg angles. :func:`compute` returns a
:class:`TableResult`; :mod:`.study` writes it (CSV, NPZ, figures, README, report).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ..errors import AssemblyError, ParameterError
from ..model.configuration import reference_configuration
from ..paper import DYNAMICS as PAPER
from ..progress import progress_bar
from .capability import DIRECTIONS
from .counterweights import optimise, rms, static_torques, with_counterweights
from .evaluate import PoseEvaluator
from .gravity import MOUNTINGS, gravity_vector
from .grids import PoseSet, orientational_grid, translational_grid
from .leg import LegModel
from .reflected import perceived_mass_breakdown

if TYPE_CHECKING:
    from ..model.loading import Robot

MAX_POSES = 200_000  # translational + orientational poses of one table (about 2.5 ms each)
MAX_LEG_SAMPLES = 100_000
MAX_ORIENT_DEG = 90.0  # roll-pitch range of the table's orientation grid (a tilt beyond 90 deg turns the platform over)


@dataclass(frozen=True)
class TableOptions:
    """Resolution and choices of the table (SI; angles of the grids in degrees)."""

    step_m: float = 0.05  # translational grid step over |x|, |y| <= xy_half_m, z in z_range_m (Q = I)
    xy_half_m: float = 0.30
    z_range_m: tuple[float, float] = (0.10, 0.50)
    layer_z_m: float = 0.35  # the layer drawn in the maps
    orient_step_deg: float = 10.0  # roll-pitch grid at the reference position
    orient_max_deg: float = 60.0
    leg_step_deg: float = 10.0  # grid of leg angles (leg 1) for the leg model table
    mounting: str = "upright"
    counterweight_r_max_m: float = 0.15
    beta_free_capability: bool = False  # also the LP with beta free at every pose (slow)

    def validate(self) -> None:
        """ParameterError naming the option for a non-positive step, an empty z range, an unknown
        mounting, or a grid over :data:`MAX_POSES` poses / :data:`MAX_LEG_SAMPLES` leg samples."""
        for name in ("step_m", "xy_half_m", "orient_step_deg", "orient_max_deg", "leg_step_deg", "counterweight_r_max_m"):
            v = getattr(self, name)
            if not np.isfinite(v) or v <= 0:
                raise ParameterError(f"{name} = {v!r} must be a positive finite number")
        lo, hi = self.z_range_m
        if not (np.isfinite(lo) and np.isfinite(hi) and 0 <= lo < hi):
            raise ParameterError(f"z_range_m = {self.z_range_m!r} must satisfy 0 <= low < high")
        gravity_vector(self.mounting)
        if self.orient_max_deg > MAX_ORIENT_DEG:
            raise ParameterError(f"orient_max_deg = {self.orient_max_deg:g} deg is beyond {MAX_ORIENT_DEG:g} deg (roll and pitch "
                                 "of the grid)")
        n = self.n_poses()
        if n > MAX_POSES:
            raise ParameterError(f"the grid has {n:.6g} poses, more than the limit of {MAX_POSES}: use a larger step")
        if self.n_leg_samples() > MAX_LEG_SAMPLES:
            raise ParameterError(f"the leg-angle grid has {self.n_leg_samples():.6g} samples, more than the limit of "
                                 f"{MAX_LEG_SAMPLES}: use a larger leg step")

    def n_poses(self) -> float:
        """Poses of the translational and the roll-pitch grid together (before the IK filter),
        counted in floating point (a step of 1e-320 gives inf, not an OverflowError); an
        integer-valued float."""
        nxy = math.floor(2 * self.xy_half_m / self.step_m + 1e-9) + 1 if math.isfinite(2 * self.xy_half_m / self.step_m) else math.inf
        dz = (self.z_range_m[1] - self.z_range_m[0]) / self.step_m
        nz = math.floor(dz + 1e-9) + 1 if math.isfinite(dz) else math.inf
        do = 2 * self.orient_max_deg / self.orient_step_deg
        no = math.floor(do + 1e-9) + 1 if math.isfinite(do) else math.inf
        return float(nxy) * nxy * nz + float(no) * no

    def n_leg_samples(self) -> float:
        """Samples of the leg-angle grid of :func:`leg_angle_table` (before the assembly filter),
        in floating point (as :meth:`n_poses`)."""
        a, b = 120.0 / self.leg_step_deg, 180.0 / self.leg_step_deg
        if not (math.isfinite(a) and math.isfinite(b)):
            return math.inf
        return float(math.ceil(a) + 1) * float(math.ceil(b) + 1) ** 2


def evaluate_poses(robot: Robot, poses: PoseSet, options: TableOptions, progress: bool = False,
                   desc: str = "poses") -> dict[str, np.ndarray]:
    """Arrays over the reachable poses of ``poses``: motor angles (rad), the exact 9 x 9 mass
    matrix (kg m^2), gravity torques (N m), the leg model, reflected inertias, perceived masses
    (kg), rotational inertias (kg m^2), accelerations (m/s^2, rad/s^2) and the leg-model errors
    (the columns of :func:`sixplusthree.dynamics.study.columns_readme`)."""
    ev = PoseEvaluator(robot, options.mounting)
    keys_scalar = {"perceived_mass_kg": "perceived_mass", "perceived_mass_beta_free_kg": "perceived_mass_free",
                   "rotational_inertia_kg_m2": "rotational_inertia"}
    acc = {"max_acceleration_peak_torque": "acc_peak", "max_acceleration_continuous_torque": "acc_cont"}
    if options.beta_free_capability:
        acc["max_acceleration_peak_torque_beta_free"] = "acc_peak_free"
    n = len(poses)
    out = {
        "position_m": poses.position, "rpy_rad": poses.rpy, "beta_rad": poses.beta,
        "actuated_rad": np.zeros((n, 9)), "mass_matrix": np.zeros((n, 9, 9)), "gravity_torques_nm": np.zeros((n, 9)),
        "leg_mass_matrices": np.zeros((n, 3, 3, 3)), "leg_gravity_torques_nm": np.zeros((n, 3, 3)),
        "reflected_inertia": np.zeros((n, 6, 6)), "reflected_inertia_beta_free": np.zeros((n, 6, 6)),
        "leg_mass_rel_error": np.zeros(n), "leg_gravity_abs_error_nm": np.zeros(n), "leg_accel_rel_error": np.zeros(n),
    }
    for v in keys_scalar.values():
        out[v] = np.zeros((n, 3))
    for v in acc.values():
        out[v] = np.zeros((n, len(DIRECTIONS)))
    for k in progress_bar(range(n), progress, desc, total=n, unit="pose"):
        r = ev.evaluate(poses.q[k], options.beta_free_capability)
        for name in ("actuated_rad", "mass_matrix", "gravity_torques_nm", "leg_mass_matrices", "leg_gravity_torques_nm",
                     "reflected_inertia", "reflected_inertia_beta_free"):
            out[name][k] = r[name]
        for src, dst in keys_scalar.items():
            out[dst][k] = [r[src][a] for a in "xyz"]
        for src, dst in acc.items():
            out[dst][k] = [r[src][d] for d in DIRECTIONS]
        e = r["leg_model_error"]
        out["leg_mass_rel_error"][k] = e["mass_rel"]
        out["leg_gravity_abs_error_nm"][k] = e["gravity_abs_nm"]
        out["leg_accel_rel_error"][k] = e["accel_rel"]
    return out


def leg_angle_table(robot: Robot, options: TableOptions, around: np.ndarray) -> dict[str, np.ndarray]:
    """The leg model of leg 1 on a grid of (theta1, theta2, theta3) (step options.leg_step_deg)
    centred on ``around`` (3,) rad: +-60 deg in theta1, +-90 deg in theta2 and theta3; samples
    where the five-bar cannot close are left out."""
    legs = LegModel(robot, options.mounting)
    s = np.deg2rad(options.leg_step_deg)
    t1 = around[0] + np.arange(-np.pi / 3, np.pi / 3 + 1e-9, s)
    t2 = around[1] + np.arange(-np.pi / 2, np.pi / 2 + 1e-9, s)
    t3 = around[2] + np.arange(-np.pi / 2, np.pi / 2 + 1e-9, s)
    rows = []
    for a in t1:
        for b in t2:
            for c in t3:
                th = np.array([a, b, c])
                try:
                    lt = legs.evaluate(0, th)
                except AssemblyError:
                    continue
                qe, qk = legs.passive(th, 0)
                # keep the assembly away from the five-bar's and the elbow's straight configurations
                if min(abs(np.sin(qe)), abs(np.sin(qk))) < np.sin(np.deg2rad(10.0)):
                    continue
                M = lt.M
                rows.append([a, b, c, M[0, 0], M[0, 1], M[0, 2], M[1, 1], M[1, 2], M[2, 2], *lt.tau_g])
    arr = np.array(rows).reshape(-1, 12)
    names = ["theta1_rad", "theta2_rad", "theta3_rad", "M11_kg_m2", "M12_kg_m2", "M13_kg_m2", "M22_kg_m2",
             "M23_kg_m2", "M33_kg_m2", "tau_g1_nm", "tau_g2_nm", "tau_g3_nm"]
    return {n: arr[:, k] for k, n in enumerate(names)}


def _range(a: np.ndarray) -> dict:
    if a.size == 0:
        return {"min": None, "max": None}
    return {"min": float(np.min(a)), "max": float(np.max(a))}


def peak_static_torque(robot: Robot, qs: np.ndarray, mounting: str = "upright") -> float:
    """Largest static motor torque |g_a| (N m, g_a = G^T g) of the nine motors over the assembled
    configurations ``qs`` (N, nq) with the robot's own counterweights; the table's
    ``peak_static_torque_nm`` of the ``file`` case, on any set of configurations."""
    return float(np.abs(static_torques(robot, qs, mounting, [robot])[0]).max())


FILES = ("README.md", "breakdown.csv", "counterweights.csv", "fig1_perceived_mass.png", "fig2_static_torques.png",
         "fig3_leg_model_error.png", "fig4_acceleration.png", "fig5_breakdown.png", "leg_model.csv", "leg_model.npz",
         "orientational.csv", "orientational.npz", "report.md", "summary.json", "translational.csv", "translational.npz")


def _grid_si(grid: dict) -> dict:
    """The table's options in SI: the angular steps and bounds (``*_deg`` fields, as the flags) in rad."""
    return {(k[:-4] + "_rad" if k.endswith("_deg") else k): (math.radians(v) if k.endswith("_deg") else v)
            for k, v in grid.items()}


@dataclass
class TableResult:
    """Everything the dynamics table computed (SI): the per-pose arrays of both grids
    (:func:`evaluate_poses`), the static torques per mounting and counterweight case
    (``none``, ``file``, ``optimum``; N m), the counterweight optimum, the felt-mass breakdown at
    the reference pose (kg, kg m^2), the reference pose's quantities and the leg-angle table."""

    options: TableOptions
    params_name: str
    robot_numbers: dict  # moving and counterweight mass (kg), torque limits (N m), the file's counterweights
    n_translational: int
    n_orientational: int
    tr: dict
    ori: dict
    tau: dict  # mounting -> case -> (N, 9) N m over the translational grid
    tau_or: np.ndarray  # (2, M, 9) N m over the orientational grid: none, optimum
    optimum: object  # counterweights.Optimum
    breakdown: dict
    breakdown_rot: dict
    ref: dict
    legtab: dict
    counterweights: dict = field(default_factory=dict)  # case -> list of Counterweight (per leg)

    def summary(self) -> dict:
        """The table's headline numbers (SI, unit-suffixed keys) and the paper's (:mod:`sixplusthree.paper`)."""
        options, tr, ori, tau, ref, opt, breakdown = (self.options, self.tr, self.ori, self.tau, self.ref, self.optimum,
                                                      self.breakdown)
        legtab = self.legtab
        both = {"translational": tr, "orientational": ori}
        allpm = np.vstack([tr["perceived_mass"], ori["perceived_mass"]])
        return {
            "params": self.params_name,
            "mounting": options.mounting,
            "n_poses_translational": self.n_translational,
            "n_poses_orientational": self.n_orientational,
            "n_leg_samples": int(len(legtab["theta1_rad"])),
            "grid": _grid_si(dataclasses.asdict(options)),
            "moving_mass_kg": self.robot_numbers["moving_mass_kg"],
            "counterweight_mass_kg": self.robot_numbers["counterweight_mass_kg"],
            "reference_perceived_mass_kg": ref["perceived_mass_kg"],
            "reference_perceived_mass_beta_free_kg": ref["perceived_mass_beta_free_kg"],
            "reference_rotational_inertia_kg_m2": ref["rotational_inertia_kg_m2"],
            "perceived_mass_kg": {a: _range(allpm[:, k]) for k, a in enumerate("xyz")},
            "perceived_mass_translational_kg": {a: _range(tr["perceived_mass"][:, k]) for k, a in enumerate("xyz")},
            "perceived_mass_beta_free_kg": {a: _range(np.vstack([tr["perceived_mass_free"], ori["perceived_mass_free"]])[:, k])
                                            for k, a in enumerate("xyz")},
            "peak_static_torque_nm": {m: {c: float(np.abs(tau[m][c]).max()) for c in ("none", "file", "optimum")} for m in MOUNTINGS},
            "rms_static_torque_nm": {m: {c: rms(tau[m][c]) for c in ("none", "file", "optimum")} for m in MOUNTINGS},
            "counterweight_optimum": opt.summary(),
            "leg_model_error": {
                name: {"worst_mass_rel": float(d["leg_mass_rel_error"].max()) if len(d["leg_mass_rel_error"]) else None,
                       "median_mass_rel": float(np.median(d["leg_mass_rel_error"])) if len(d["leg_mass_rel_error"]) else None,
                       "worst_gravity_abs_nm": float(d["leg_gravity_abs_error_nm"].max()) if len(d["leg_gravity_abs_error_nm"]) else None,
                       "worst_accel_rel": float(d["leg_accel_rel_error"].max()) if len(d["leg_accel_rel_error"]) else None}
                for name, d in both.items()},
            "worst_leg_model_mass_rel_error": float(max(np.max(d["leg_mass_rel_error"]) for d in both.values() if len(d["leg_mass_rel_error"]))),
            # accelerations per direction: m/s^2 along +-x, +-y, +-z, rad/s^2 about +-rx, +-ry, +-rz (_si)
            "reference_max_acceleration_peak_torque_si": ref["max_acceleration_peak_torque"],
            "reference_max_acceleration_continuous_torque_si": ref["max_acceleration_continuous_torque"],
            "reference_max_acceleration_peak_torque_beta_free_si": ref["max_acceleration_peak_torque_beta_free"],
            "min_max_acceleration_continuous_torque_translational_si": dict(zip(DIRECTIONS, tr["acc_cont"].min(axis=0).tolist())),
            "min_max_acceleration_peak_torque_translational_si": dict(zip(DIRECTIONS, tr["acc_peak"].min(axis=0).tolist())),
            "breakdown_reference_kg": breakdown,
            "torque_limits_nm": self.robot_numbers["torque_limits_nm"],
            "paper": PAPER,
            "files": sorted(FILES),
        }


def compute(robot: Robot, options: TableOptions, progress: bool = False) -> TableResult:
    """The dynamics table of ``robot`` at the resolution of ``options`` (module docstring); a
    grid with no reachable translational pose is a ParameterError."""
    options.validate()
    tr_set = translational_grid(robot, options.step_m, options.xy_half_m, options.z_range_m)
    or_set = orientational_grid(robot, options.orient_step_deg, options.orient_max_deg)
    tr_set, or_set = tr_set.select(tr_set.ok), or_set.select(or_set.ok)
    if len(tr_set) == 0:
        raise ParameterError("no reachable pose on the translational grid")
    tr = evaluate_poses(robot, tr_set, options, progress, "translation")
    ori = evaluate_poses(robot, or_set, options, progress, "orientation")
    # counterweights: the optimum over the translational grid (the same for both mountings)
    opt = optimise(robot, tr_set.q, options.mounting, options.counterweight_r_max_m)
    none = with_counterweights(robot, [])
    best = with_counterweights(robot, opt.counterweights)
    tau = {}
    for mount in MOUNTINGS:
        T = static_torques(robot, tr_set.q, mount, [none, robot, best])
        tau[mount] = {"none": T[0], "file": T[1], "optimum": T[2]}
    tau_or = static_torques(robot, or_set.q, options.mounting, [none, best]) if len(or_set) else np.zeros((2, 0, 9))
    # breakdown at the reference pose
    data = robot.create_data()
    qref = reference_configuration(robot)
    breakdown = {a: perceived_mass_breakdown(robot, data, qref, k) for k, a in enumerate("xyz")}
    breakdown_rot = {a: perceived_mass_breakdown(robot, data, qref, 3 + k) for k, a in enumerate("xyz")}
    ref = PoseEvaluator(robot, options.mounting).evaluate(qref, beta_free_capability=True)
    # leg model over leg angles
    legtab = leg_angle_table(robot, options, qref[robot.actuated_q[:3]])

    return TableResult(
        options, robot.params.name,
        {"moving_mass_kg": robot.moving_mass(), "counterweight_mass_kg": robot.counterweight_mass(),
         "torque_limits_nm": {"peak": robot.params.motor.torque_peak, "continuous": robot.params.motor.torque_continuous}},
        len(tr_set), len(or_set), tr, ori, tau, tau_or, opt, breakdown, breakdown_rot, ref, legtab,
        {"none": [], "file": list(robot.params.inertia.counterweights), "optimum": list(opt.counterweights)})
