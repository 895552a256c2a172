"""The paper's numbers beside ours: every number the paper states about the robot (the values
from :mod:`sixplusthree.paper`), each beside ours read from the stage summaries by key path.

A :class:`Claim` names the paper's statement and value, where it is said, the key paths of our
value (``section.stage.key...``; alternatives are tried in order, ``[k]`` indexes a list), an
optional ``derive`` that turns the value found into the compared number, and a ``check`` that
says whether ours agrees: ``(">", 135)``, ``("<", 6)``, ``("~", 11.2, 0.05)`` (relative
tolerance), ``("in", 30, 150, 0.5)`` (an interval, absolute tolerance), ``("=", 16384)``.
A claim whose stage did not run or failed reads "not computed", with the reason; a claim whose
``requires`` is false in this run (say, a z stroke the tiny mode does not drive) reads "not run in this
mode". A graded row's ``grade`` says why (``30% below 145; within 15% agrees``). Only ``result`` claims about the report's own parameter set are graded: a claim about the
other set is listed with our value, not graded; ``model`` rows (our reflected inertias) and
``context`` rows (figures of other robots, from the literature) are never graded.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from dataclasses import dataclass, field

from ..paper import PAPER as P

NOT_COMPUTED = "not computed"
NOT_RUN = "not run in this mode"


@dataclass(frozen=True)
class Claim:
    """One number of the paper beside ours: the statement and where it is, the key paths of our value in the stage
    summaries, how to derive and format it, and the check that grades it."""
    id: str
    quantity: str
    paper: str  # as the paper says it
    where: str  # section / figure / equation of the paper
    robot: str  # the paper's robot for this number: "prototype" or "paper_workspace" (Sec. VII)
    paths: tuple[str, ...] = ()
    unit: str = ""
    derive: Callable | None = None
    fmt: str = "{:.3g}"
    check: tuple | None = None
    kind: str = "result"  # "result" (computed by a study), "input" (a number we take from the paper: shown, not graded), "model" (a
    # quantity of our model shown beside the paper's, not graded) or "context" (another robot's figure)
    note: str = ""
    paper_value: object = field(default=None)
    requires: tuple[str, ...] = ()  # key paths that must be true in this run (a stroke that ran), else "not run in this mode"


def _deg(v):
    return [math.degrees(x) for x in v] if isinstance(v, (list, tuple)) else math.degrees(v)


# "about X" of a figure read from a video (Sec. XII): within 15 % of X. A 30 % band graded 102 rad/s^2 as
# agreeing with "about 145"; 15 % keeps the rounding of a spoken figure and no more.
ABOUT = 0.15

_ACC_NOTE = ("reference pose, continuous motor torque, gravity included, the smaller of the two senses "
             "(peak-torque figures in the dynamics section)")


def _all_convex(layers):
    n = len(layers)
    k = sum(1 for L in layers if L.get("convex"))
    return f"{k} of {n} layers convex"


CLAIMS: tuple[Claim, ...] = (
    # ----------------------------------------------------------------- prototype, Sec. IX
    Claim("moving_mass", "total moving mass (six of nine motors included)", "about 11.2 kg", "Sec. IX", "prototype",
          ("model.description.moving_mass_kg",), "kg", fmt="{:.3f}", check=("~", P["moving_mass_kg"], 0.05), paper_value=P["moving_mass_kg"]),
    Claim("counterweights", "counterweight mass", "2.8 kg", "Sec. IX", "prototype",
          ("model.description.counterweight_mass_kg",), "kg", fmt="{:.3f}", check=("~", P["counterweight_mass_kg"], 0.02), paper_value=P["counterweight_mass_kg"]),
    Claim("moving_motors", "motors that move", "six of the nine", "Sec. IX", "prototype",
          ("model.description.moving_motors",), "", fmt="{:d}", check=("=", P["moving_motors"]), kind="input", paper_value=P["moving_motors"]),
    Claim("encoder", "encoder resolution", "16384 counts per turn", "Sec. IX", "prototype",
          ("model.description.encoder_counts",), "counts/turn", fmt="{:d}", check=("=", P["encoder_counts"]), kind="input",
          paper_value=P["encoder_counts"]),
    Claim("gripper_A", "maximum opening of each finger A", "25 mm", "Sec. VIII, eq. (40)", "prototype",
          ("model.description.gripper_A_m",), "mm", derive=lambda v: 1000 * v, fmt="{:.1f}", check=("=", 1000 * P["gripper_A_m"]),
          kind="input", paper_value=1000 * P["gripper_A_m"]),
    # ----------------------------------------------------------------- singularities, Sec. IV, VIII
    Claim("eq35", "set-one design bound on l4 (eq. 35)", "l4 < 3/4 R_p", "Sec. IV-A, eq. (35)", "paper_workspace",
          ("singularity.eq35.l4_bound_over_R_p",), "R_p", fmt="{:.6f}", check=("~", P["l4_bound_over_R_p"], 1e-4), paper_value=P["l4_bound_over_R_p"]),
    Claim("free_box", "singularity-free box of the redundant angles (eq. 39)", "30 deg < beta_i < 150 deg",
          "Sec. VIII, Fig. 7, eq. (39)", "paper_workspace", ("singularity.locus.free_box_rad",), "deg",
          fmt="{}", derive=lambda v: f"({math.degrees(v[0]):.3f}, {math.degrees(v[1]):.3f})", check=("box", P["free_box_low_deg"], P["free_box_high_deg"], 1e-3),
          paper_value=[P["free_box_low_deg"], P["free_box_high_deg"]]),
    Claim("singularity_free", "type II singularities in the workspace maps", "none (singularity-free)",
          "Sec. VII-A", "paper_workspace", ("singularity.maps.maps",), "points",
          derive=lambda maps: sum(int(m["n_singular"]) for m in maps.values()), fmt="{:d}", check=("=", 0), paper_value=0),
    # ----------------------------------------------------------------- workspace, Sec. VII
    Claim("torsion_span", "torsion span at the reference position", "220 deg", "Sec. VII-B, Fig. 4", "paper_workspace",
          ("workspace.orientational.torsion_span_rad",), "deg", derive=_deg, fmt="{:.1f}", check=("~", P["torsion_span_deg"], 0.1), paper_value=P["torsion_span_deg"]),
    Claim("torsion_span_free", "torsion span, kinematic limits only (no collisions)", "(220 deg with collisions)",
          "Sec. VII-B", "paper_workspace", ("workspace.orientational_no_collisions.torsion_span_rad",), "deg",
          derive=_deg, fmt="{:.1f}", paper_value=P["torsion_span_deg"]),
    Claim("tilt_best", "largest tilt at zero torsion, best direction", "more than 135 deg", "Sec. VII-B, Fig. 5",
          "paper_workspace", ("workspace.orientational.zero_torsion_max_tilt_rad",), "deg", derive=_deg, fmt="{:.1f}",
          check=(">", P["zero_torsion_max_tilt_deg"]), paper_value=P["zero_torsion_max_tilt_deg"]),
    Claim("tilt_worst", "largest tilt at zero torsion, worst direction", "much larger than 90 deg", "Sec. VII-B, Fig. 5",
          "paper_workspace", ("workspace.orientational.zero_torsion_min_tilt_rad",), "deg", derive=_deg, fmt="{:.1f}",
          check=(">", P["zero_torsion_min_tilt_deg"]), paper_value=P["zero_torsion_min_tilt_deg"]),
    Claim("tilt_best_beta", "largest tilt at zero torsion, beta chosen per pose", "(beta held in the paper)",
          "Sec. VII-B", "paper_workspace", ("workspace.orientational_beta.zero_torsion_max_tilt_rad",), "deg", derive=_deg, fmt="{:.1f}"),
    Claim("counterpart_tilt", "largest tilt of the non-redundant counterpart [16] (any torsion: our reading is singular at Q = I, so its zero-torsion section is empty)",
          "about 40 deg", "Sec. VII-B",
          "paper_workspace", ("workspace.counterpart.max_tilt_any_rad",), "deg", derive=_deg, fmt="{:.1f}",
          kind="context", paper_value=P["counterpart_tilt_deg"], note="the figure of another robot (ref. [16]), shown as context"),
    Claim("gough_stewart", "largest tilt of a Gough-Stewart platform", "about 45 deg in most cases", "Sec. VII-B",
          "-", (), "deg", kind="context", note="quoted from the literature; no Gough-Stewart model here",
          paper_value=P["gough_stewart_tilt_deg"]),
    Claim("h_max", "height of the translational workspace h_max", "(Fig. 3, not stated)", "Sec. VII-A, Fig. 3",
          "paper_workspace", ("workspace.translational.h_max_m",), "mm", derive=lambda v: 1000 * v, fmt="{:.0f}"),
    Claim("volume", "volume of the translational workspace", "(Fig. 3, not stated)", "Sec. VII-A, Fig. 3",
          "paper_workspace", ("workspace.translational.volume_m3",), "m^3", fmt="{:.4f}"),
    Claim("convex", "translational workspace convex when alpha = 180 deg", "convex", "Sec. VII-A", "prototype",
          ("workspace.translational.layers",), "", derive=_all_convex, fmt="{}"),
    Claim("rotations_90", "smallest of the +- reaches about x, y and z at the reference position (collisions: URDF cylinders)",
          "+-90 deg about each Cartesian axis (in a significant portion of the workspace)", "Sec. IX", "prototype",
          ("workspace.axis_rotations.with_collisions.smallest_symmetric_reach_rad",), "deg", derive=_deg, fmt="{:.0f}",
          check=(">=", 90.0), paper_value=90.0,
          note="the reference position only; rows x, y, z of the workspace/axis_rotations stage give each axis"),
    Claim("rotations_90_free", "the same, kinematic limits only (no collisions)", "(+-90 deg)", "Sec. IX", "prototype",
          ("workspace.axis_rotations.no_collisions.smallest_symmetric_reach_rad",), "deg", derive=_deg, fmt="{:.0f}",
          check=(">=", 90.0), paper_value=90.0),
    # ----------------------------------------------------------------- dynamics, Sec. XI-XII
    Claim("perceived_xy_sim", "felt mass in x-y, simulated experiment read the paper's way (peak force over peak acceleration per stroke, median)",
          "about 0.5 kg (5 N at 10 m/s^2; with its +-150 mm at 1.5 Hz = 13.3 m/s^2 the same 5 N is 0.375 kg)",
          "Sec. XI", "prototype", ("control.interaction.perceived_mass_paper_way_kg",), "kg",
          derive=lambda v: max(v["x"], v["y"]) if v.get("x") is not None and v.get("y") is not None else None,
          fmt="{:.3f}", check=("~", 0.375, 0.1), paper_value=0.375,
          requires=("control.interaction.stroke_run.x", "control.interaction.stroke_run.y"),
          note="graded against the self-consistent 0.375 kg (the paper's text says 0.5 kg)"),
    Claim("perceived_z_sim", "felt mass in z, simulated experiment read the paper's way", "about 0.35 kg (7 N at 20 m/s^2)",
          "Sec. XI", "prototype", ("control.interaction.perceived_mass_paper_way_kg.z",), "kg", fmt="{:.3f}",
          check=("in", 0.335, P["perceived_mass_z_kg"], 0.01), paper_value=P["perceived_mass_z_kg"], requires=("control.interaction.stroke_run.z",)),
    Claim("perceived_fit_x", "felt mass in x, least-squares fit F = m a + F0 of the simulated experiment", "(about 0.5 kg)",
          "Sec. XI", "prototype", ("control.interaction.perceived_mass_kg.x",), "kg", fmt="{:.3f}", kind="model",
          requires=("control.interaction.stroke_run.x",)),
    Claim("reflected_free", "reflected inertia, beta free, reference pose (what eq. 44 renders: its PD error is a self-motion)",
          "(0.35-0.5 kg)", "Sec. X-B, XI", "prototype",
          ("dynamics.table.reference_perceived_mass_beta_free_kg", "control.interaction.reflected_mass_beta_free_kg"), "kg",
          derive=lambda v: f"x {v['x']:.3f}, y {v['y']:.3f}, z {v['z']:.3f}", fmt="{}", kind="model"),
    Claim("reflected_held", "reflected inertia, beta held, reference pose (not what the user feels in collaborative mode)",
          "(0.35-0.5 kg)", "Sec. X-B", "prototype",
          ("dynamics.table.reference_perceived_mass_kg", "control.interaction.reflected_mass_kg"), "kg",
          derive=lambda v: f"x {v['x']:.3f}, y {v['y']:.3f}, z {v['z']:.3f}", fmt="{}", kind="model"),
    Claim("acc_z", "largest vertical acceleration", "about 25 m/s^2", "Sec. XII (Video 1)", "prototype",
          ("dynamics.table.reference_max_acceleration_continuous_torque_si",), "m/s^2",
          derive=lambda a: min(a["+z"], a["-z"]), fmt="{:.1f}", check=("~", P["acceleration_vertical_m_s2"], ABOUT), paper_value=P["acceleration_vertical_m_s2"], note=_ACC_NOTE),
    Claim("acc_xy", "largest horizontal acceleration", "about 10 m/s^2", "Sec. XII (Video 1)", "prototype",
          ("dynamics.table.reference_max_acceleration_continuous_torque_si",), "m/s^2",
          derive=lambda a: min(a["+x"], a["-x"], a["+y"], a["-y"]), fmt="{:.1f}", check=("~", P["acceleration_horizontal_m_s2"], ABOUT), paper_value=P["acceleration_horizontal_m_s2"],
          note=_ACC_NOTE),
    Claim("acc_ang", "largest angular acceleration", "about 145 rad/s^2", "Sec. XII (Video 1)", "prototype",
          ("dynamics.table.reference_max_acceleration_continuous_torque_si",), "rad/s^2",
          derive=lambda a: min(a[k] for k in ("+rx", "-rx", "+ry", "-ry", "+rz", "-rz")), fmt="{:.0f}",
          check=("~", P["acceleration_angular_rad_s2"], ABOUT), paper_value=P["acceleration_angular_rad_s2"], note=_ACC_NOTE),
    # ----------------------------------------------------------------- control, Sec. X-XI
    Claim("force_xy", "largest user force, x and y oscillations", "less than 6 N", "Sec. XI, Fig. 17", "prototype",
          ("control.interaction.stroke_peak_force_n",), "N", derive=lambda f: max(f["x"], f["y"]), fmt="{:.2f}",
          check=("<", P["peak_force_xy_n"]), paper_value=P["peak_force_xy_n"],
          requires=("control.interaction.stroke_run.x", "control.interaction.stroke_run.y")),
    Claim("force_z", "largest user force, z oscillation", "less than 8 N", "Sec. XI, Fig. 17", "prototype",
          ("control.interaction.stroke_peak_force_n.z",), "N", fmt="{:.2f}",
          check=("<", P["peak_force_z_n"]), paper_value=P["peak_force_z_n"], requires=("control.interaction.stroke_run.z",)),
    Claim("amplitude_xy", "oscillation amplitude of the end-effector, x and y", "about +-150 mm at about 1.5 Hz",
          "Sec. XI, Fig. 15", "prototype", ("control.interaction.displacement_amplitude_m",), "mm",
          derive=lambda a: 1000 * max(a["x"], a["y"]), fmt="{:.0f}", kind="input",
          requires=("control.interaction.stroke_run.x", "control.interaction.stroke_run.y"),
          note="driven by the simulated user (its target: the paper's amplitudes and frequencies)"),
    Claim("amplitude_z", "oscillation amplitude of the end-effector, z", "about +-100 mm at about 2.3 Hz",
          "Sec. XI, Fig. 15", "prototype", ("control.interaction.displacement_amplitude_m.z",), "mm",
          derive=lambda a: 1000 * a, fmt="{:.0f}", kind="input", note="driven by the simulated user",
          requires=("control.interaction.stroke_run.z",)),
    Claim("acc_user_xy", "acceleration during the x-y interaction", "about 10 m/s^2 (with a force of 5 N)", "Sec. XI",
          "prototype", ("control.interaction.peak_acceleration_m_s2",), "m/s^2", derive=lambda a: max(a["x"], a["y"]),
          fmt="{:.1f}", requires=("control.interaction.stroke_run.x", "control.interaction.stroke_run.y")),
    Claim("acc_user_z", "acceleration during the z interaction", "about 20 m/s^2 (with a force of 7 N)", "Sec. XI",
          "prototype", ("control.interaction.peak_acceleration_m_s2.z",), "m/s^2", fmt="{:.1f}",
          requires=("control.interaction.stroke_run.z",)),
    Claim("beta_held", "redundant angles during the interaction", "close to 90 deg (Fig. 16)", "Sec. XI, Fig. 16",
          "prototype", ("control.interaction.beta_range_rad",), "deg", derive=lambda v: f"{_deg(v[0]):.1f} to {_deg(v[1]):.1f}",
          fmt="{}"),
    Claim("rate", "controller rate", "2 kHz (T_s = 0.5 ms)", "Sec. XI", "prototype",
          ("control.trajectory.rate_hz", "control.interaction.rate_hz"), "Hz", fmt="{:.0f}", kind="input",
          paper_value=P["control_rate_hz"], note="the simulations' rate in this report's mode (2 kHz in --quick and --full, 500 Hz in --tiny)"),
    Claim("cycle", "controller cycle time (median) within the 0.5 ms period", "(runs at 2 kHz)", "Sec. XI", "prototype",
          ("control.interaction.controller_cycle_median_s", "control.trajectory.controller_cycle_median_s"),
          "us", derive=lambda v: 1e6 * v, fmt="{:.0f}", check=("<", 1e6 * P["control_period_s"]), paper_value=1e6 * P["control_period_s"], note="measured in the simulation (Python)"),
    Claim("tracking", "position tracking error (RMS), default trajectory", "(not stated)", "Sec. X-A", "prototype",
          ("control.trajectory.tracking_error_rms_m",), "mm", derive=lambda v: 1000 * v, fmt="{:.3f}"),
    Claim("wall", "virtual wall penetration", "sharp contacts (Video 2)", "Sec. X-C, XII", "prototype",
          ("control.wall.wall_penetration_max_m",), "mm", derive=lambda v: 1000 * v, fmt="{:.2f}"),
)


_TOKEN = re.compile(r"([^.\[\]]+)|\[(\d+)\]")


def lookup(summary: dict, path: str):
    """Value at ``section.stage.key...`` in the report summary (``[k]`` indexes a list).
    Returns (value, None) or (None, reason)."""
    parts = [(m.group(1), m.group(2)) for m in _TOKEN.finditer(path)]
    if len(parts) < 2:
        return None, f"bad path {path!r}"
    (section, _), (stage, _) = parts[0], parts[1]
    rec = summary.get(section, {}).get(stage)
    if rec is None:
        return None, f"stage {section}/{stage} not run"
    if rec.get("status") != "ok":
        return None, f"stage {section}/{stage} failed: {rec.get('error', '')}"
    node = rec.get("summary", {})
    for name, index in parts[2:]:
        try:
            node = node[int(index)] if index is not None else node[name]
        except (KeyError, IndexError, TypeError):
            return None, f"no {path.split('.', 2)[2]} in the {section}/{stage} summary"
    return node, None


def _verdict(check, v) -> tuple[str, str]:
    """(verdict, its reason) of value ``v`` under ``check``; ("", "") when nothing is graded."""
    if check is None or not isinstance(v, (int, float)):
        return "", ""
    op, ref = check[0], check[1]
    if op in (">", "<", ">="):
        ok = v > ref if op == ">" else v < ref if op == "<" else v >= ref
        word = {">": "above", "<": "below", ">=": "at least"}[op]
        return ("agrees" if ok else "differs"), f"{'' if ok else 'not '}{word} {ref:g}"
    if op == "=":
        return ("agrees", "equal") if v == ref else ("differs", f"not equal to {ref:g}")
    if op == "~":
        dev = (v - ref) / abs(ref)
        side = "above" if dev > 0 else "below"
        ok = abs(v - ref) <= check[2] * abs(ref)
        if dev == 0:
            off = f"equal to {ref:g}"
        else:
            off = f"{abs(dev):.0%} {side} {ref:g}" if abs(dev) >= 0.005 else f"{100 * abs(dev):.2g}% {side} {ref:g}"
        return ("agrees" if ok else "differs"), f"{off}; within {100 * check[2]:g}% agrees"
    if op == "in":
        ok = ref - check[3] <= v <= check[2] + check[3]
        return ("agrees" if ok else "differs"), f"{'inside' if ok else 'outside'} [{ref:g}, {check[2]:g}] +- {check[3]:g}"
    return "", ""


def _not_run_reason(missing: list[str]) -> str:
    """Why a claim's run did not happen, in words: ``this mode drives no y stroke``."""
    strokes = [p.rsplit(".", 1)[-1] for p in missing if ".stroke_run." in p]
    if strokes and len(strokes) == len(missing):
        return f"this mode drives no {' or '.join(strokes)} stroke"
    return "this mode does not run " + ", ".join(missing)


def compare(summary: dict, params_name: str, claims=CLAIMS) -> list[dict]:
    """Rows of the paper-vs-ours table for a report summary of parameter set ``params_name``."""
    rows = []
    for c in claims:
        value, reason = None, "no study computes this" if not c.paths else None
        first_reason = None
        for p in c.paths:
            value, reason = lookup(summary, p)
            if reason is None:
                break
            first_reason = first_reason or reason
        if reason is not None and first_reason is not None:
            reason = first_reason
        row = {
            "id": c.id, "quantity": c.quantity, "paper": c.paper, "paper_value": c.paper_value, "where": c.where,
            "paper_robot": c.robot, "kind": c.kind, "unit": c.unit, "path": " or ".join(c.paths), "note": c.note,
            "this_report_robot": params_name, "grade": "",
        }
        missing = [r for r in c.requires if lookup(summary, r)[0] is not True] if reason is None else []
        if missing:
            row.update({"ours": None, "ours_text": NOT_RUN, "reason": _not_run_reason(missing), "verdict": ""})
        elif reason is not None or value is None:
            row.update({"ours": None, "ours_text": NOT_COMPUTED, "reason": reason or "no value", "verdict": ""})
        else:
            try:
                shown = c.derive(value) if c.derive else value
                text = c.fmt.format(shown)
            except (TypeError, ValueError, IndexError, KeyError) as exc:
                row.update({"ours": None, "ours_text": NOT_COMPUTED, "reason": f"value {value!r}: {exc}", "verdict": ""})
                rows.append(row)
                continue
            verdict, grade = _verdict(c.check, shown)
            if c.check and c.check[0] == "box" and isinstance(value, list):  # value in rad, the check in deg
                lo, hi = _deg(value)
                ok = abs(lo - c.check[1]) <= c.check[3] and abs(hi - c.check[2]) <= c.check[3]
                verdict, grade = ("agrees" if ok else "differs"), f"each end within {c.check[3]:g} of ({c.check[1]:g}, {c.check[2]:g})"
            if c.kind in ("model", "context", "input"):  # shown, never graded: an input agrees by construction
                verdict, grade = "", ""
            elif verdict and c.robot not in ("-", params_name):
                verdict, grade = f"not graded: a claim about the {c.robot} set", ""
            row.update({"ours": shown if isinstance(shown, (int, float, str)) else str(shown), "ours_text": text,
                        "reason": "", "verdict": verdict, "grade": grade})
        rows.append(row)
    return rows


def verdict_text(row: dict) -> str:
    """The verdict cell of a row: the verdict with its reason (``differs (30% below 145; within 15% agrees)``), "-"
    for a row not graded."""
    v = row.get("verdict") or "-"
    return f"{v} ({row['grade']})" if row.get("grade") and v in ("agrees", "differs") else v
