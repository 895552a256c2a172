"""The singularity studies as :class:`~sixplusthree.study.Study` objects.

* :data:`LOCUS` (``singularity.locus``) - set two in beta space (Fig. 7) and its largest free box
  (eq. 39): ``locus.png``, ``locus_slices.png``, ``locus_points.csv`` (deg), ``locus_grid.npz``
  (rad), ``report.md``, ``summary.json``.
* :data:`MAPS` (``singularity.maps``) - closeness to every singularity of Sec. IV over
  translational layers and orientations (Sec. VII), with the non-redundant counterpart: per beta
  ``translation_beta<B>.{csv,png}`` and ``orientation_beta<B>.{csv,png}``,
  ``nonredundant_orientation.{csv,png}``, ``report.md``, ``summary.json``.
* :data:`EQ35` (``singularity.eq35``) - the set-one design bound of eq. (35) on l4 (m) for the
  set's platform: ``report.md``, ``summary.json``.

Each takes a robot (only its parameters and geometry are used) and writes through the output
set given to it; every file is reproducible byte for byte from the same inputs (the encoders of
:mod:`sixplusthree.io`). Options are checked before anything is computed, against the budgets of
:data:`sixplusthree.validation.BUDGETS` with the command's checks (same messages); a bad value
raises :class:`~sixplusthree.errors.InputError`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..errors import InputError
from ..geometry import REFERENCE_POSITION
from ..io import OutputSet, csv_bytes, npz_bytes, png_bytes
from ..parameters import RobotParameters
from ..progress import progress_bar
from ..study import Study
from ..validation import (
    BUDGETS,
    beta_keys,
    check_beta,
    finite,
    grid_count,
    grid_points,
    in_range,
    int_in_range,
    list_values,
    position_mm,
)
from .measures import DEFAULT_TOLERANCE

if TYPE_CHECKING:  # type only: singularity never loads the Pinocchio model
    from ..model.loading import Robot


# ----------------------------------------------------------------------------------- options
@dataclass(frozen=True)
class LocusOptions:
    """Resolution of the locus study (only the robot's leg azimuths matter: the locus does not
    depend on the rest of the set)."""

    grid: int = 61  # samples per beta axis of the grid and the figure
    box_samples: int = 181  # locus samples per axis for the symmetric free box
    box_cells: int = 60  # cells per axis of the general largest-box search (0: skip)
    poses: int = 5  # platform poses of the pose-independence check

    def validate(self) -> None:
        """InputError (one line naming the flag) for a value outside its budget."""
        for flag, v, budget in (("--grid", self.grid, "locus_grid"),
                                ("--box-samples", self.box_samples, "locus_box_samples"),
                                ("--box-cells", self.box_cells, "locus_box_cells"),
                                ("--poses", self.poses, "locus_poses")):
            int_in_range(flag, v, *BUDGETS[budget])
        if 0 < self.box_cells < 6:
            raise InputError(f"--box-cells: {self.box_cells} must be 0 (skip) or at least 6")


@dataclass(frozen=True)
class MapOptions:
    """Grids of the map study, in the paper's units (the names say so); beta is held equal on the
    three legs at each value of ``beta_deg``."""

    beta_deg: tuple[float, ...] = (90.0, 97.0)
    xy_mm: tuple[float, float, float] = (-400.0, 400.0, 50.0)  # min, max, step of x and y
    heights_mm: tuple[float, ...] = (100.0, 200.0, 350.0, 500.0)
    position_mm: tuple[float, float, float] = tuple(1000.0 * REFERENCE_POSITION)  # orientational map
    azimuth_step_deg: float = 30.0
    tilt_step_deg: float = 10.0
    max_tilt_deg: float = 150.0
    torsion_step_deg: float = 30.0  # over [-180, 180] deg
    nonredundant: bool = True
    tolerance: float = DEFAULT_TOLERANCE  # singular when the smallest measure is below this

    def grids(self, params: RobotParameters | None = None) -> dict:
        """The SI grids (m, rad) and the file-name keys of the betas, after checking every option
        and the budgets (and, with ``params``, each beta against the set's ``beta_limits``)."""
        tol = check_tolerance(self.tolerance)
        if len(self.beta_deg) == 0:
            raise InputError("--beta-deg needs at least one value")
        keys = beta_keys(self.beta_deg)
        betas = list_values("--beta-deg", self.beta_deg)
        if params is not None:
            for b in betas:  # one beta held on all three legs: beta_2 of a gripper set is not held
                check_beta(params, np.radians([b, b, b]), hold_beta2=False)
        xy = finite("--xy-mm", self.xy_mm)
        if xy.shape != (3,):
            raise InputError(f"--xy-mm: need MIN MAX STEP, got {xy.size} values")
        position_mm("--xy-mm", xy[:2])
        nx = grid_count("--xy-mm", *xy)
        hs = position_mm("--heights-mm", list_values("--heights-mm", self.heights_mm))
        if hs.ndim != 1 or hs.size == 0:
            raise InputError("--heights-mm needs at least one value")
        pos = position_mm("--position-mm", self.position_mm)
        if pos.shape != (3,):
            raise InputError(f"--position-mm: need X Y Z, got {pos.size} values")
        max_tilt = float(in_range("--max-tilt-deg", [self.max_tilt_deg], 0.0, 180.0, "deg")[0])
        na = grid_count("--azimuth-step-deg", 0.0, 360.0 - 1e-9, self.azimuth_step_deg)
        nt = grid_count("--tilt-step-deg/--max-tilt-deg", 0.0, max_tilt, self.tilt_step_deg)
        nto = grid_count("--torsion-step-deg", -180.0, 180.0, self.torsion_step_deg)
        grid_points("translational map (--xy-mm, --heights-mm)", nx, nx, hs.size)
        grid_points("orientational map (azimuth, tilt and torsion steps)", na, nt, nto)
        return {"beta_deg": betas, "beta_keys": keys, "x_m": _axis(xy[0], xy[2], nx) / 1000.0, "h_m": hs,
                "position_m": pos, "azimuth_rad": np.radians(_axis(0.0, self.azimuth_step_deg, na)),
                "tilt_rad": np.radians(_axis(0.0, self.tilt_step_deg, nt)),
                "torsion_rad": np.radians(_axis(-180.0, self.torsion_step_deg, nto)), "tolerance": tol}

    def validate(self, params: RobotParameters | None = None) -> None:
        """InputError (one line naming the flag) for a bad grid, budget or, with ``params``, a
        beta outside the set's ``beta_limits``."""
        self.grids(params)


def check_tolerance(tolerance, flag: str = "--tolerance") -> float:
    """The singular threshold: a number within the ``tolerance`` budget ([0, 1], as the measures)."""
    return float(in_range(flag, [tolerance], *BUDGETS["tolerance"])[0])


def _axis(lo: float, step: float, n: int) -> np.ndarray:
    return np.round(lo + step * np.arange(n), 12)


# ----------------------------------------------------------------------------------- locus
LOCUS_FILES = ("locus.png", "locus_slices.png", "locus_points.csv", "locus_grid.npz", "report.md", "summary.json")


@dataclass
class LocusStudyResult:
    """The locus of set two (:class:`.locus.LocusResult`, rad) for one parameter set, with the
    options it was computed at."""

    locus: object  # LocusResult
    params_name: str
    options: LocusOptions

    def summary(self) -> dict:
        """The locus summary (free box in deg, eq. 39) with the set's name and the file list."""
        s = self.locus.summary()
        s["params"] = self.params_name
        s["files"] = list(LOCUS_FILES)
        return s


def compute_locus_study(robot: Robot, options: LocusOptions, progress: bool = False) -> LocusStudyResult:
    """Fig. 7 and eq. (39): the set-two locus of ``robot``'s geometry on a grid of [0, 180]^3 deg
    and its free boxes (:func:`.locus.compute_locus`)."""
    from .locus import compute_locus

    options.validate()
    bar = (lambda it: progress_bar(it, True, "largest box")) if progress else None
    res = compute_locus(robot.geometry, n_grid=options.grid, n_box=options.box_samples,
                        box_cells=options.box_cells or None, n_poses=options.poses, progress=bar)
    return LocusStudyResult(res, robot.params.name, options)


def write_locus_study(result: LocusStudyResult, out: OutputSet) -> None:
    """The locus study's files (module docstring) through ``out``."""
    from .figures import plot_locus, plot_locus_slices
    from .locus import locus_points

    res = result.locus
    pts, axis, _ = locus_points(res.n_grid, res.phi)
    order = np.lexsort((pts[:, 2], pts[:, 1], pts[:, 0], axis))
    rows = [[f"beta{int(a) + 1}"] + [f"{math.degrees(v):.9g}" for v in P] for a, P in zip(axis[order], pts[order])]
    out.write("locus.png", png_bytes(plot_locus(res)))
    out.write("locus_slices.png", png_bytes(plot_locus_slices(res)))
    out.write("locus_points.csv", csv_bytes(["solved_for", "beta1_deg", "beta2_deg", "beta3_deg"], rows))
    out.write("locus_grid.npz", npz_bytes({
        "beta_rad": res.beta_axis,
        "set_two_measure_signed": res.measure,
        "locus_points_rad": pts[order],
        "touching_points_rad": res.box.touching_points,
        "free_box_rad": np.array([res.box.low, res.box.high]),
    }))
    out.write("report.md", _locus_report(result.summary(), result.options))


def _locus_report(s: dict, opts: LocusOptions) -> str:
    lo, hi = np.degrees(s["free_box_rad"])
    agree = "agrees with eq. (39)" if s["agrees_with_paper_eq39"] else "differs from eq. (39)"
    lines = [
        "## Set-two singularities in the space of the redundant angles (Fig. 7, eq. 39)",
        "",
        f"Parameter set `{s['params']}`. The set-two locus det[cos t_i, sin t_i, sin beta_i] = 0 "
        f"(t_i = phi_i + beta_i) on a {opts.grid}^3 grid of [0, 180]^3 deg, the largest symmetric free box "
        f"from {opts.box_samples} locus samples per axis"
        + (f", and the largest free box of {opts.box_cells} cells per axis" if opts.box_cells else "") + ".",
        "",
        "| quantity | ours | paper |",
        "|---|---|---|",
        f"| largest symmetric free box (open) | ({lo:.6f}, {hi:.6f}) deg: {agree} | (30, 150) deg |",
        f"| singular edges of the closed box | {len(s['closed_box_singular_edges'])} | mixed corners only |",
        f"| largest deviation of the locus between platform poses | "
        f"{s['pose_independence']['max_deviation_between_poses']:.1e} over {s['pose_independence']['n_poses']} poses "
        "| independent of the pose |",
    ]
    if "largest_grid_box_rad" in s:
        box = "; ".join(f"beta_{i + 1} {a:.0f} to {b:.0f}" for i, (a, b) in enumerate(np.degrees(s["largest_grid_box_rad"])))
        lines.append(f"| largest free box of {np.degrees(s['largest_grid_box_cell_rad']):g}-deg cells | "
                     f"{box} deg ({len(s['largest_grid_box_ties_rad'])} tie(s)) | - |")
    lines += [
        "",
        "![set-two locus](locus.png)",
        "",
        "![sections at fixed beta_3](locus_slices.png)",
        "",
        "Data: `locus_points.csv` (locus samples, deg), `locus_grid.npz` (signed measure on the grid, rad), "
        "`summary.json`.",
        "",
    ]
    return "\n".join(lines)


# ----------------------------------------------------------------------------------- maps
@dataclass
class MapStudyResult:
    """The closeness maps of one run (:class:`.maps.MapResult` per beta and kind), the
    non-redundant scan (or None) and the run's summary."""

    maps: dict  # file key -> MapResult
    scan: object  # NonRedundantMap | None
    sections: list  # torsion indices of the non-redundant figure
    options: MapOptions
    summary_: dict

    def summary(self) -> dict:
        """Per map: reachable and singular counts, the smallest measure and its type; the
        non-redundant contrast; the tolerance and the file list."""
        return self.summary_


def compute_map_study(robot: Robot, options: MapOptions, progress: bool = False) -> MapStudyResult:
    """Closeness maps of Sec. VII and the non-redundant contrast for ``robot``'s geometry; the
    betas are checked against the set's ``beta_limits`` first."""
    from . import maps
    from . import nonredundant as nr

    params = robot.params
    g = options.grids(params)
    geom = robot.geometry
    results: dict = {}
    summary = {"params": params.name, "tolerance": g["tolerance"], "maps": {}}
    files = []
    for b, key in zip(g["beta_deg"], g["beta_keys"]):
        beta = np.radians([b, b, b])
        t = maps.translational_map(geom, beta, g["x_m"], g["x_m"], g["h_m"], progress=progress)
        o = maps.orientational_map(geom, beta, g["position_m"], g["azimuth_rad"], g["tilt_rad"], g["torsion_rad"],
                                   progress=progress)
        for name, m in ((f"translation_{key}", t), (f"orientation_{key}", o)):
            results[name] = m
            summary["maps"][name] = m.summary(g["tolerance"])
            files += [f"{name}.csv", f"{name}.png"]
    scan, secs = None, []
    if options.nonredundant:
        scan = nr.orientational_scan(geom, g["position_m"], g["azimuth_rad"], g["tilt_rad"], g["torsion_rad"],
                                     progress=progress)
        s = scan.summary()
        red = summary["maps"].get("orientation_beta90")
        if red is not None and red["measures"]:
            s["redundant_beta90_det_J_min"] = red["measures"]["platform.det_J"]["min"]
            s["redundant_beta90_det_J_max"] = red["measures"]["platform.det_J"]["max"]
            s["redundant_beta90_min_measure"] = red["minimum"]["measure"]
        summary["nonredundant"] = s
        secs = maps.torsion_sections(scan.axes["torsion_rad"])
        files += ["nonredundant_orientation.csv", "nonredundant_orientation.png"]
    summary["files"] = sorted([*files, "report.md", "summary.json"])
    return MapStudyResult(results, scan, secs, options, summary)


def write_map_study(result: MapStudyResult, out: OutputSet) -> None:
    """The map study's files (module docstring) through ``out``."""
    from . import maps
    from . import nonredundant as nr
    from .figures import plot_nonredundant, plot_orientational, plot_translational

    for name, m in result.maps.items():
        out.write(f"{name}.csv", csv_bytes(*maps.csv_rows(m)))
        plot = plot_translational if m.kind == "translation" else plot_orientational
        out.write(f"{name}.png", png_bytes(plot(m)))
    if result.scan is not None:
        s = result.summary_["nonredundant"]
        out.write("nonredundant_orientation.csv", csv_bytes(*nr.csv_rows(result.scan)))
        out.write("nonredundant_orientation.png",
                  png_bytes(plot_nonredundant(result.scan, result.sections, s.get("redundant_beta90_det_J_min"))))
    out.write("report.md", _map_report(result.summary_, result.options))


def _map_report(s: dict, opts: MapOptions) -> str:
    lo, hi, step = opts.xy_mm
    lines = [
        "## Closeness to the singularities over the workspace (Sec. IV, Sec. VII)",
        "",
        f"Parameter set `{s['params']}`, default IK branch, beta held at {', '.join(f'{b:g}' for b in opts.beta_deg)} deg "
        f"on the three legs. Translational layers: Q = I, x and y from {lo:g} to {hi:g} mm every {step:g} mm, "
        f"h = {', '.join(f'{h:g}' for h in opts.heights_mm)} mm. Orientations at p = "
        f"({', '.join(f'{v:g}' for v in opts.position_mm)}) mm: tilt-axis azimuth every {opts.azimuth_step_deg:g} deg, "
        f"tilt 0 to {opts.max_tilt_deg:g} deg every {opts.tilt_step_deg:g} deg, torsion every "
        f"{opts.torsion_step_deg:g} deg. Measures in [0, 1], 0 on the singularity; singular below {s['tolerance']:g}. "
        "Only IK reachability is checked (no joint ranges, no collisions).",
        "",
        "| map | reachable | smallest measure (type) | singular points |",
        "|---|---|---|---|",
    ]
    for name, m in s["maps"].items():
        mn = m["minimum"]
        txt = "-" if mn is None else f"{mn['measure']:.4f} ({mn['type']})"
        lines.append(f"| {name} | {m['n_reachable']}/{m['n_points']} | {txt} | {m['n_singular']} |")
    lines += ["", "The paper: the redundant robot has no singularity in its workspace at a suitable beta (Sec. VII); "
              "ours: the singular-point counts above.", ""]
    for name in s["maps"]:
        lines += [f"![{name}]({name}.png)", ""]
    if "nonredundant" in s:
        nrs = s["nonredundant"]
        lines += [
            "### Non-redundant counterpart 3-[R(RR-RRR)S] (our reading)",
            "",
            f"On the same orientations: {nrs.get('singular_fraction_sign_change', 0.0):.3f} of the reachable grid points "
            f"are next to a sign change of det J_nr, {nrs.get('opposite_sign_fraction', 0.0):.3f} have the sign opposite "
            "to the reference orientation; the paper: the counterpart has type II singularities inside the "
            "orientational workspace (Sec. IV-B).",
            "",
            "![non-redundant counterpart](nonredundant_orientation.png)",
            "",
        ]
    lines += ["Data: one CSV per map (measures per grid point, empty where unreachable), `summary.json`.", ""]
    return "\n".join(lines)


# ------------------------------------------------------------------------------------ eq. 35
@dataclass(frozen=True)
class Eq35Options:
    """Resolution of the eq. (35) scan: ``line_directions`` line directions over the half sphere
    (golden-section refinement and a bisection with the exact common-tangent test follow)."""

    line_directions: int = 3600

    def validate(self) -> None:
        """InputError for a direction count outside [36, 10^6]."""
        int_in_range("line_directions", self.line_directions, 36, 1_000_000)


@dataclass
class Eq35Result:
    """The eq. (35) bound of one platform (lengths in m; :func:`.set_one.design_condition`)."""

    values: dict

    def summary(self) -> dict:
        """``l4_bound_m``, its bisection check, ``l4_bound_over_R_p``, the set's ``l4_m``,
        ``margin_m``, ``satisfied`` and the paper's 3/4 R_p (``paper_bound_m``)."""
        return dict(self.values)


def compute_eq35(robot: Robot, options: Eq35Options, progress: bool = False) -> Eq35Result:
    """The set-one design bound of eq. (35) for ``robot``'s platform: the largest l4 (m) for
    which no line meets the three circles of radius l4 around the platform revolute centres d_i."""
    from .set_one import design_condition

    return Eq35Result(design_condition(robot.geometry, n_directions=int(options.line_directions)))


def write_eq35(result: Eq35Result, out: OutputSet) -> None:
    """``report.md`` of the eq. (35) study: the bound against the paper's 3/4 R_p, in mm."""
    s = result.values
    mm = {k: 1000.0 * v for k, v in s.items() if k.endswith("_m")}
    lines = [
        "## Set one: the design bound of eq. (35)",
        "",
        f"Largest l4 for which no straight line meets the three cylinders of radius l4 around the platform revolute "
        f"centres (a scan of {s['n_directions']} line directions with golden-section refinement, checked by bisection "
        "with an exact common-tangent test).",
        "",
        "| quantity | paper | ours |",
        "|---|---|---|",
        f"| bound on l4 | l4 < 3/4 R_p = {mm['paper_bound_m']:.3f} mm | {mm['l4_bound_m']:.6f} mm "
        f"(bisection {mm['l4_bound_bisection_m']:.6f} mm), {s['l4_bound_over_R_p']:.6f} R_p |",
        f"| this set's l4 | | {mm['l4_m']:.1f} mm: {'satisfied' if s['satisfied'] else 'VIOLATED'}, "
        f"margin {mm['margin_m']:.3f} mm |",
        "",
    ]
    out.write("report.md", "\n".join(lines) + "\n")


LOCUS = Study("singularity.locus", "Beta locus and free box (Fig. 7, eq. 39)", LocusOptions, compute_locus_study,
              write_locus_study)
MAPS = Study("singularity.maps", "Closeness maps and the non-redundant counterpart (Sec. IV, VII)", MapOptions,
             compute_map_study, write_map_study)
EQ35 = Study("singularity.eq35", "Set-one design bound (eq. 35)", Eq35Options, compute_eq35, write_eq35)
