"""The workspace studies of Sec. VII as :class:`~sixplusthree.study.Study` objects.

* :data:`TRANSLATIONAL` (``workspace.translational``): the layers of Fig. 3, volume (m^3),
  convexity; files ``rays.csv`` (one row per ray: h_m, theta_c_deg, dp_max_m, the limit and
  pairs that stopped it), the PNG figures of :mod:`.figures`, ``report.md``, ``summary.json``.
* :data:`ORIENTATIONAL` (``workspace.orientational``): Figs. 4-5, the torsion span and the
  largest tilts (deg); the same files.
* :data:`COUNTERPART` (``workspace.counterpart``): the orientational study of the
  non-redundant counterpart (type II singularities stop the rays; Sec. IV-B).

``compute`` is :func:`.translational.compute` / :func:`.orientational.compute`; ``write`` lays
the result out through the output set given to it. The paper's figures quoted in the report
tables are those of :mod:`sixplusthree.paper`.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..io import OutputSet, csv_table
from ..model.loading import Robot
from ..study import Study
from . import orientational as ori
from . import translational as tra
from .figures import orientational_figures, translational_figures


def _fmt(v, unit="", digits=1) -> str:
    return "n/a" if v is None else f"{v:.{digits}f}{unit}"


def _deg(v, digits=0) -> str:
    """An angle of a summary (rad, or None) in deg for the text."""
    return _fmt(None if v is None else float(np.degrees(v)), " deg", digits)


def _counts_table(columns: dict[str, dict]) -> list[str]:
    """Blocks of counts (limit -> rays) as one Markdown table: a row per limit (most rays first), a column per block."""
    names = sorted({k for c in columns.values() for k in c}, key=lambda k: -sum(c.get(k, 0) for c in columns.values()))
    head = ["| limit that stopped the ray | " + " | ".join(columns) + " |", "|---|" + "---|" * len(columns)]
    return head + [f"| {k} | " + " | ".join(str(c.get(k, 0)) for c in columns.values()) + " |" for k in names]


def _heights(runs: list[list[float]]) -> str:
    """Runs of heights (m) as text in mm: ``0-150 mm, 200 mm``."""
    return ", ".join(f"{a * 1e3:.0f}-{b * 1e3:.0f} mm" if b > a else f"{a * 1e3:.0f} mm" for a, b in runs) or "none"


# ----------------------------------------------------------------------------- translational
def translational_csv(res: tra.TranslationalResult) -> bytes:
    """``rays.csv``: one row per (layer h_m, direction theta_c_deg): dp_max_m (-1 where the centre
    fails), the limit and the colliding pairs that stopped the ray, beta_i_rad with ``optimise_beta``."""
    L, T = res.last.shape
    H, TH = np.meshgrid(res.h, res.theta, indexing="ij")
    pairs = np.array([["; ".join("-".join(p) for p in res.pairs[j][t]) for t in range(T)] for j in range(L)], dtype=object).reshape(L, T)
    cols = {"h_m": H.ravel(), "theta_c_deg": np.degrees(TH).ravel(), "dp_max_m": res.dp_max.ravel(),
            "stopped_by": res.stopped_by.ravel(), "pairs": pairs.ravel() if L else np.zeros(0, dtype=object)}
    if res.beta_at_end is not None:
        for i in range(3):
            cols[f"beta{i + 1}_rad"] = res.beta_at_end[..., i].ravel()
    return csv_table(cols)


def translational_report(params_name: str, s: dict, figs: list[str]) -> str:
    """``report.md`` of the translational study: its table against the paper (Sec. VII-A), mm and dm^3."""
    r = s["resolution"]
    lines = [
        "## Translational workspace (paper Section VII-A, Fig. 3)",
        "",
        f"Parameter set `{params_name}`, Q = I, "
        + ("beta chosen per pose (redundancy used)" if s["optimise_beta"] else f"beta = {', '.join(f'{np.degrees(b):.1f}' for b in s['beta_rad'])} deg")
        + f"; collisions: {'ignored' if s['ignore_collisions'] else 'model ' + s['collision_model'] + ', platform bodies ' + s.get('platform_model', '')}. "
        f"Resolution: h step {r['step_m'] * 1e3:g} mm, d_p step {r['dp_step_m'] * 1e3:g} mm, theta_c step {np.degrees(r['step_rad']):g} deg; "
        f"{'refined (exact) march' if s['refined_march'] else 'plain march'}, {s['evaluations']} poses evaluated in {s['wall_time_s']:.1f} s.",
        "",
        "| quantity | ours | paper |",
        "|---|---|---|",
        f"| h_max at d_p = 0 | {_fmt(s['h_max_m'] and s['h_max_m'] * 1e3, ' mm', 0)} (stopped by {s['h_max_stopped_by']}) | not stated |",
        f"| lowest feasible centre | {_fmt(s['h_start_m'] and s['h_start_m'] * 1e3, ' mm', 0)} | base plane |",
        f"| volume | {s['volume_m3'] * 1e3:.2f} dm^3 | not stated |",
        f"| largest layer area | {s['max_area_m2'] * 1e4:.0f} cm^2 | not stated |",
        f"| convex layers (tolerance {s['convex_tolerance_m'] * 1e3:g} mm) | {s['convex_layers']} of {s['convex_layers'] + s['nonconvex_layers']} | convex for alpha = 180 deg |",
        "",
        f"Convex heights: {_heights(s['convex_heights_m'])}.",
        "",
        *_counts_table({"rays": s["stopped_by"]}),
        "",
    ]
    lines += [f"![{f}]({f})" for f in figs]
    lines.append("")
    return "\n".join(lines)


def write_translational(res: tra.TranslationalResult, out: OutputSet) -> None:
    """The translational study's files (module docstring) through ``out``."""
    figs = translational_figures(res)
    for name, data in figs.items():
        out.write(name, data)
    out.write("rays.csv", translational_csv(res))
    out.write("report.md", translational_report(res.params_name, res.summary(), list(figs)))


def orientational_csv(res: ori.OrientationalResult) -> bytes:
    """``rays.csv``: one row per (torsion_deg, azimuth_deg): max_tilt_deg (negative where theta = 0
    fails), the limit and pairs that stopped the ray, beta_i_rad with ``optimise_beta``."""
    S, A = np.meshgrid(res.sigma, res.phi, indexing="ij")
    pairs = np.array(["; ".join("-".join(p) for p in pr) for pr in res.pairs], dtype=object) if res.pairs else np.full(S.size, "", dtype=object)
    cols = {"torsion_deg": np.degrees(S).ravel(), "azimuth_deg": np.degrees(A).ravel(), "max_tilt_deg": np.degrees(res.max_tilt).ravel(),
            "stopped_by": res.stopped_by.ravel(), "pairs": pairs}
    if res.beta_at_end is not None:
        for i in range(3):
            cols[f"beta{i + 1}_rad"] = res.beta_at_end[..., i].ravel()
    return csv_table(cols)


def orientational_report(params_name: str, s: dict, figs: list[str]) -> str:
    """``report.md`` of the orientational study: its table against the paper (Sec. VII-B), deg."""
    what = "non-redundant counterpart" if s["counterpart"] else ("beta chosen per pose" if s["optimise_beta"] else
                                                                 f"beta = {', '.join(f'{np.degrees(b):.1f}' for b in s['beta_rad'])} deg")
    iv = s["torsion_interval_rad"]
    interval = f" (from {np.degrees(iv[0]):.0f} to {np.degrees(iv[1]):.0f} deg)" if iv else ""
    lines = [
        "## Orientational workspace (paper Section VII-B, Figs. 4-5)",
        "",
        f"Parameter set `{params_name}`, p = ({', '.join(f'{x * 1e3:g}' for x in s['position_m'])}) mm, {what}; collisions: "
        f"{'ignored' if s['ignore_collisions'] else 'model ' + s['collision_model'] + ', platform bodies ' + s.get('platform_model', '')}. Tilt-and-torsion Q = Rz(phi) Ry(theta) Rz(sigma - phi), "
        f"step {np.degrees(s['resolution']['step_rad']):g} deg in sigma, phi and theta; {s['evaluations']} poses evaluated in {s['wall_time_s']:.1f} s."
        + (f" Type II stop: sign change or |closeness| < {s['counterpart_threshold']}." if s["counterpart"] else ""),
        "",
        "| quantity | ours | paper |",
        "|---|---|---|",
        f"| torsion span at zero tilt | {_deg(s['torsion_span_rad'])}{interval} | about 220 deg |",
        f"| largest tilt, best azimuth, zero torsion | {_deg(s['zero_torsion_max_tilt_rad'])} | more than 135 deg |",
        f"| largest tilt, worst azimuth, zero torsion | {_deg(s['zero_torsion_min_tilt_rad'])} | much larger than 90 deg |",
    ]
    b = s.get("best_torsion_section")
    if b:
        lines.append(f"| best torsion section (sigma = {np.degrees(b['torsion_rad']):.0f} deg): tilt worst / best azimuth | "
                     f"{np.degrees(b['min_tilt_rad']):.0f} / {np.degrees(b['max_tilt_rad']):.0f} deg | |")
    if s["counterpart"]:
        lines.append("| counterpart's tilt | rows above | about 40 deg ([16]); Gough-Stewart about 45 deg |")
    lines += ["", *_counts_table({"rays": s["stopped_by"], "rays at zero torsion": s["zero_torsion_stopped_by"]}), ""]
    lines += [f"![{f}]({f})" for f in figs]
    lines.append("")
    return "\n".join(lines)


def write_orientational(res: ori.OrientationalResult, out: OutputSet) -> None:
    """The orientational study's files (module docstring) through ``out``."""
    figs = orientational_figures(res)
    for name, data in figs.items():
        out.write(name, data)
    out.write("rays.csv", orientational_csv(res))
    out.write("report.md", orientational_report(res.params_name, res.summary(), list(figs)))


def _compute_counterpart(robot: Robot, options: ori.OrientationalOptions, progress: bool = False) -> ori.OrientationalResult:
    """The orientational workspace of the non-redundant counterpart (``counterpart=True``)."""
    return ori.compute(robot, replace(options, counterpart=True), progress)


TRANSLATIONAL = Study("workspace.translational", "Translational workspace (Sec. VII-A, Fig. 3)",
                      tra.TranslationalOptions, tra.compute, write_translational)
ORIENTATIONAL = Study("workspace.orientational", "Orientational workspace (Sec. VII-B, Figs. 4-5)",
                      ori.OrientationalOptions, ori.compute, write_orientational)
COUNTERPART = Study("workspace.counterpart", "Non-redundant counterpart, orientational workspace (Sec. IV-B)",
                    ori.OrientationalOptions, _compute_counterpart, write_orientational)
