"""The plan of the report: a table of (study, options per mode), in page order.

Each :class:`~.stage.Stage` names a :class:`~sixplusthree.study.Study` of the package that owns
it and the study's options per mode: ``tiny`` (tests, a smoke run), ``quick`` (the default, the
whole report within 10 minutes on 2 cores) and ``full`` (the paper's resolutions: 1 mm and 1 deg
steps). Two stages build their study's options in a small adapter: a control scenario (its
options nest the run options, :class:`~sixplusthree.control.study.ScenarioStudyOptions`) and the
MJCF export (the file pair of ``sixplusthree export mjcf``, named after the parameter set).
"""

from __future__ import annotations

import math
from pathlib import Path

from .. import io
from ..dynamics.study import TABLE
from ..hot_paths import HOT_PATHS
from ..model.summary import DESCRIPTION
from ..singularity.study import EQ35, LOCUS, MAPS
from ..study import run_study
from ..view.study import SCENE
from ..workspace.study import COUNTERPART, ORIENTATIONAL, TRANSLATIONAL
from .stage import Stage, StageContext, build_options


# ------------------------------------------------------------- stages whose options need an adapter
def _write_summary_and_report(out: Path, summary: dict, heading: str, lines: list[str]) -> dict:
    """summary.json and report.md beside the files an adapter's study wrote, through one output set."""
    s = io.clean(summary)
    with io.OutputSet.files([out / "report.md", out / "summary.json"]) as o:
        o.write("report.md", "\n".join([f"## {heading}", ""] + lines) + "\n")
        o.write("summary.json", io.json_bytes(s))
    return s


def run_mjcf(ctx: StageContext, out: Path, opts: dict) -> dict:
    """The MJCF export with its cross-check (:func:`sixplusthree.export.study.write_export`)."""
    from ..export.study import write_export

    xml = out / f"{ctx.params.name}.xml"
    s = dict(write_export(ctx.robot, xml) or {})
    s.setdefault("mjcf", xml.name)
    return _write_summary_and_report(out, s, "MJCF export (MuJoCo)", [
        f"The closed-loop robot as MJCF with equality constraints: [{xml.name}]({xml.name}).", "",
    ])


def run_axis_rotations(ctx: StageContext, out: Path, opts: dict) -> dict:
    """Sec. IX's rotations about x, y, z at the reference position (beta of the set): without
    collisions, with the URDF's cylinders and with the full collision model
    (:func:`sixplusthree.workspace.axis_rotations.largest_axis_rotations`)."""
    from ..workspace.axis_rotations import AxisRotationOptions, largest_axis_rotations

    step = float(opts.get("step_deg", 1.0))
    cases = {"no_collisions": {"ignore_collisions": True}, "with_collisions": {},
             "full_model": {"collision_model": "full"}}
    s = {k: largest_axis_rotations(ctx.robot, AxisRotationOptions(step_deg=step, **kw)) for k, kw in cases.items()}
    s["platform_model"] = ctx.params.limits.platform_model
    lines = [f"Largest turn about each base axis from Q = I at (0, 0, 350) mm, beta held at the set's values, "
             f"step {step:g} deg (the reach in each sense; the next step fails). Platform bodies: `{s['platform_model']}`.",
             "", "| collisions | about x (deg) | about y (deg) | about z (deg) | smallest +- reach |", "|---|---|---|---|---|"]
    for k in cases:
        r = s[k]
        cells = [f"{math.degrees(r[a]['min_rad']):.0f} .. {math.degrees(r[a]['max_rad']):.0f} ({', '.join(r[a]['stopped_by'])})"
                 if r[a]["min_rad"] is not None else "infeasible at Q = I" for a in "xyz"]
        reach = r["smallest_symmetric_reach_rad"]
        lines.append(f"| {k.replace('_', ' ')} | " + " | ".join(cells) + f" | {'n/a' if reach is None else f'{math.degrees(reach):.0f} deg'} |")
    lines.append("")
    return _write_summary_and_report(out, s, "Rotations about the base axes (Sec. IX)", lines)


def _scenario(name: str):
    """The control scenario ``name``: :data:`sixplusthree.view.replay.SCENARIO` (the control
    study with its animation) run into the stage's folder."""
    def run(ctx: StageContext, out: Path, opts: dict) -> dict:
        from ..control.scenarios import ScenarioOptions
        from ..control.study import ScenarioStudyOptions
        from ..view.replay import SCENARIO

        options = ScenarioStudyOptions(name, build_options(ScenarioOptions, opts))
        return run_study(SCENARIO, ctx.robot, options, io.OutputSet.directory(out), progress=ctx.progress)

    run.__name__ = f"run_scenario_{name}"
    return run


# -------------------------------------------------------------------------------- the list
_W_TINY_T = {"step_m": 0.025, "step_deg": 30.0}
_W_QUICK_T = {"step_m": 0.01, "step_deg": 10.0}
_W_TINY_O = {"step_deg": 30.0}
_W_QUICK_O = {"step_deg": 10.0}


def default_stages() -> list[Stage]:
    """Every stage of the report, in page order."""
    ws = ("sixplusthree.workspace",)
    stages = [
        Stage("description", "model", "Model, parameters and URDF", DESCRIPTION,
              {"tiny": {}, "quick": {}, "full": {}}, depends=("sixplusthree.model.summary",)),
        Stage("mjcf", "model", "MJCF export", None, {}, depends=("sixplusthree.export",), run=run_mjcf),
        Stage("locus", "singularity", "Beta locus and free box (Fig. 7, eq. 39)", LOCUS, {
            "tiny": {"grid": 21, "box_samples": 61, "box_cells": 0, "poses": 2},
            "quick": {"grid": 41, "box_samples": 181, "box_cells": 30, "poses": 5},
            "full": {"grid": 121, "box_samples": 721, "box_cells": 90, "poses": 10},
        }, depends=("sixplusthree.singularity",)),
        Stage("eq35", "singularity", "Set-one design bound (eq. 35)", EQ35, {
            "tiny": {"line_directions": 360}, "quick": {"line_directions": 3600}, "full": {"line_directions": 36000},
        }, depends=("sixplusthree.singularity",)),
        Stage("maps", "singularity", "Closeness maps and the non-redundant counterpart", MAPS, {
            "tiny": {"beta_deg": [90.0], "xy_mm": [-400.0, 400.0, 200.0], "heights_mm": [350.0], "azimuth_step_deg": 90.0,
                     "tilt_step_deg": 45.0, "torsion_step_deg": 90.0},
            "quick": {"beta_deg": [90.0, 97.0]},
            "full": {"beta_deg": [90.0, 97.0], "xy_mm": [-400.0, 400.0, 10.0],
                     "heights_mm": [50.0 * k for k in range(1, 13)], "azimuth_step_deg": 5.0, "tilt_step_deg": 5.0,
                     "torsion_step_deg": 10.0},
        }, depends=("sixplusthree.singularity",)),
        Stage("translational", "workspace", "Translational workspace with collisions (Fig. 3)", TRANSLATIONAL,
              {"tiny": _W_TINY_T, "quick": _W_QUICK_T, "full": {}}, depends=ws, jobs=True),
        Stage("translational_no_collisions", "workspace", "Translational workspace, kinematic limits only", TRANSLATIONAL,
              {m: {**o, "ignore_collisions": True} for m, o in (("tiny", _W_TINY_T), ("quick", _W_QUICK_T), ("full", {}))},
              depends=ws, jobs=True),
        Stage("translational_beta", "workspace", "Translational workspace, beta chosen per pose", TRANSLATIONAL,
              {m: {**o, "optimise_beta": True} for m, o in (("tiny", _W_TINY_T), ("quick", _W_QUICK_T), ("full", {}))},
              depends=ws, jobs=True),
        Stage("orientational", "workspace", "Orientational workspace with collisions (Figs. 4-5)", ORIENTATIONAL,
              {"tiny": _W_TINY_O, "quick": _W_QUICK_O, "full": {}}, depends=ws, jobs=True),
        Stage("orientational_no_collisions", "workspace", "Orientational workspace, kinematic limits only", ORIENTATIONAL,
              {m: {**o, "ignore_collisions": True} for m, o in (("tiny", _W_TINY_O), ("quick", _W_QUICK_O), ("full", {}))},
              depends=ws, jobs=True),
        Stage("orientational_beta", "workspace", "Orientational workspace, beta chosen per pose", ORIENTATIONAL,
              {m: {**o, "optimise_beta": True} for m, o in (("tiny", _W_TINY_O), ("quick", _W_QUICK_O), ("full", {}))},
              depends=ws, jobs=True),
        Stage("counterpart", "workspace", "Non-redundant counterpart, orientational workspace", COUNTERPART,
              {m: {**o, "counterpart": True} for m, o in (("tiny", _W_TINY_O), ("quick", _W_QUICK_O), ("full", {}))},
              depends=ws, jobs=True),
        Stage("axis_rotations", "workspace", "Rotations about the base axes (Sec. IX)", None,
              {"tiny": {"step_deg": 10.0}, "quick": {"step_deg": 2.0}, "full": {"step_deg": 1.0}}, depends=ws,
              run=run_axis_rotations),
    ]
    # dynamics.table.TableOptions: quick = its defaults
    dyn = {"tiny": {"step_m": 0.15, "orient_step_deg": 30.0, "leg_step_deg": 30.0}, "quick": {},
           "full": {"step_m": 0.02, "orient_step_deg": 5.0, "leg_step_deg": 5.0}}
    stages += [
        Stage("table", "dynamics", "Leg model vs exact, perceived mass, counterweights, acceleration capability",
              TABLE, dyn, depends=("sixplusthree.dynamics",)),
        Stage("table_inverted", "dynamics", "The same, mounted upside down (Fig. 14)", TABLE,
              {m: {**o, "mounting": "inverted"} for m, o in dyn.items()}, depends=("sixplusthree.dynamics",)),
    ]
    for name, title, tiny_s, quick_s in (("trajectory", "Position control: tracking", 3.0, 3.0),
                                         ("interaction", "Collaborative mode: simulated user", 1.5, 7.5),
                                         ("wall", "Virtual wall", 1.5, 2.0), ("letgo", "Let go: the robot holds", 1.5, 2.0)):
        # quick: the shortest runs that show each behaviour (interaction: 2.5 s per axis) at 2 kHz, the paper's rate;
        # full: the scenarios' own durations (control.scenarios.DEFAULT_DURATION_S) at the paper's 2 kHz
        stages.append(Stage(name, "control", title, None, {
            "tiny": {"duration_s": tiny_s, "rate_hz": 500.0, "animation": False},
            "quick": {"duration_s": quick_s, "rate_hz": 2000.0}, "full": {}},
                            depends=("sixplusthree.control", "sixplusthree.simulation", "sixplusthree.dynamics"),
                            run=_scenario(name)))
    stages += [
        Stage("scene", "views", "3D view (meshcat)", SCENE, {
            "tiny": {"poses_rpy_deg": [[0.0, 0.0, 0.0]], "window": [800, 600]},
            "quick": {"poses_rpy_deg": [[0.0, 0.0, 0.0], [0.0, 45.0, 0.0]], "window": [1000, 750]},
            "full": {"poses_rpy_deg": [[0.0, 0.0, 0.0], [0.0, 45.0, 0.0], [0.0, 0.0, 60.0]], "window": [1200, 900]},
        }, depends=("sixplusthree.view",)),
        Stage("timing", "performance", "Timings of the hot paths", HOT_PATHS, {
            "tiny": {"repeat": 3, "n_batch": 1000},
            "quick": {"repeat": 5, "n_batch": 10000},
            "full": {"repeat": 9, "n_batch": 100000},
        }, depends=("sixplusthree.hot_paths", "sixplusthree.timing", "sixplusthree.dynamics", "sixplusthree.control",
                    "sixplusthree.simulation")),
    ]
    return stages


def stage_by_key(stages, key: str) -> Stage:
    """The stage of ``key`` (``section/name``) or of ``name``; KeyError when there is none."""
    for s in stages:
        if s.key == key or s.name == key:
            return s
    raise KeyError(key)


