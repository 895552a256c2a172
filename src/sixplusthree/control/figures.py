"""Figures and the report section of a scenario run (the paper's Figs. 15-17 style: end-effector
displacement, beta_i, interaction force over time; tracking errors for position control)."""

from __future__ import annotations

import math

import numpy as np

from ..figures import envelope, figure
from .switch import USER_GUIDANCE


def _shade_guidance(ax, res) -> None:
    g = res.mode == USER_GUIDANCE
    if not g.any():
        return
    edges = np.flatnonzero(np.diff(np.concatenate([[0], g.astype(int), [0]])))
    for a, b in zip(edges[::2], edges[1::2]):
        ax.axvspan(res.t[a], res.t[min(b, len(res.t) - 1)], color="0.92", lw=0, zorder=0)


def _fig(title: str):
    fig = figure(figsize=(7.0, 3.6), dpi=110)
    ax = fig.subplots()
    ax.set_title(title, fontsize=10)
    ax.grid(True, lw=0.3)
    return fig, ax


def scenario_figures(res) -> dict:
    """{file name: matplotlib Figure}."""
    figs = {}
    t = res.t
    p0 = res.position[0]
    who = res.summary.get("params", "") if isinstance(getattr(res, "summary", None), dict) else ""
    target = "reference" if res.reference is not None else "hand target"
    if res.target is not None:
        # the target lies within a millimetre of the robot: drawn in black on top, and the difference below
        fig = figure(figsize=(7.0, 5.0), dpi=110)
        ax, ax_d = fig.subplots(2, 1, sharex=True, height_ratios=[2, 1])
        ax.set_title(f"{res.name} ({who}): end-effector displacement (Fig. 15)", fontsize=10)
        ax.grid(True, lw=0.3)
        ax_d.grid(True, lw=0.3)
        _shade_guidance(ax_d, res)
    else:
        fig, ax = _fig(f"{res.name} ({who}): end-effector displacement (Fig. 15)")
    _shade_guidance(ax, res)
    for k, (ax_name, c) in enumerate(zip("xyz", ("C0", "C1", "C2"))):
        ax.plot(*envelope(t, (res.position[:, k] - p0[k]) * 1e3), c, lw=1.6, label=f"robot {ax_name}")
    if res.target is not None:
        for k, (ax_name, c) in enumerate(zip("xyz", ("C0", "C1", "C2"))):
            ax.plot(*envelope(t, (res.target[:, k] - p0[k]) * 1e3), "k", lw=0.8, ls="--", zorder=3,
                    label=f"{target} (all axes)" if k == 0 else None)
            ax_d.plot(*envelope(t, (res.position[:, k] - res.target[:, k]) * 1e3), c, lw=1.0, label=ax_name)
        ax_d.set_ylabel(f"robot - {target}\n(mm)", fontsize=8)
        ax_d.set_xlabel("t (s)")
        ax_d.legend(fontsize=7, ncol=3)
    else:
        ax.set_xlabel("t (s)")
    ax.set_ylabel("displacement (mm)")
    ax.legend(fontsize=8, title="grey: user guidance mode" if np.any(res.mode == USER_GUIDANCE) else None, title_fontsize=7)
    figs["fig15_displacement.png"] = fig

    fig, ax = _fig(f"{res.name}: redundant angles beta_i (Fig. 16)")
    _shade_guidance(ax, res)
    for k in range(3):
        ax.plot(*envelope(t, np.degrees(res.beta[:, k])), lw=1.0, label=f"beta_{k + 1}")
    ax.axhline(90.0, color="k", lw=0.5, ls=":")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("beta (deg)")
    ax.legend(fontsize=8)
    figs["fig16_beta.png"] = fig

    if np.any(res.wrench):
        fig, ax = _fig(f"{res.name}: force applied by the user (Fig. 17)")
        _shade_guidance(ax, res)
        for k, ax_name in enumerate("xyz"):
            ax.plot(*envelope(t, res.wrench[:, k]), lw=1.0, label=f"f_{ax_name}")
        ax.set_xlabel("t (s)")
        ax.set_ylabel("force (N)")
        ax.legend(fontsize=8, title="grey: user guidance mode", title_fontsize=7)
        figs["fig17_force.png"] = fig

    if res.reference is not None:
        from ..orientation import relative_rotation_angle

        ref = res.reference
        e = np.linalg.norm(res.position - ref.position[: len(t)], axis=1)
        ang = relative_rotation_angle(ref.rotation[: len(t)], res.rotation)
        fig, ax = _fig(f"{res.name}: tracking error (position control, eq. 43)")
        ax.plot(*envelope(t, e * 1e3), "C0", lw=1.0)
        ax.set_ylabel("position error (mm)", color="C0")
        ax2 = ax.twinx()
        ax2.plot(*envelope(t, np.degrees(ang)), "C1", lw=1.0)
        ax2.set_ylabel("orientation error (deg)", color="C1")
        ax.set_xlabel("t (s)")
        figs["tracking_error.png"] = fig

    # nine torques: one panel per leg, the command faint and its 50 ms moving mean on top (the encoder quantisation
    # makes the command noisy)
    fig = figure(figsize=(7.0, 6.0), dpi=110)
    axes = fig.subplots(3, 1, sharex=True)
    n = max(1, int(round(0.05 / (t[1] - t[0])))) if len(t) > 1 else 1
    kernel = np.ones(n) / n
    for leg, ax in enumerate(axes):
        for m in range(3):
            j = 3 * leg + m
            ax.plot(*envelope(t, res.tau[:, j]), f"C{m}", lw=0.5, alpha=0.2)
            mean = np.convolve(res.tau[:, j], kernel, mode="same") if len(t) >= n else res.tau[:, j]
            ax.plot(*envelope(t, mean), f"C{m}", lw=1.2, label=f"tau_{leg + 1}{m + 1}")
        ax.set_ylabel(f"leg {leg + 1} (N m)", fontsize=8)
        ax.grid(True, lw=0.3)
        ax.legend(fontsize=7, ncol=3, loc="upper right")
    axes[0].set_title(f"{res.name} ({who}): motor torques (faint: command, bold: {1e3 * n * (t[1] - t[0]) if len(t) > 1 else 0:.0f} ms "
                      "moving mean)", fontsize=10)
    axes[-1].set_xlabel("t (s)")
    figs["torques.png"] = fig
    for f in figs.values():
        f.tight_layout()
        # tight_layout leaves a placeholder layout engine, and savefig draws a figure with one twice (a
        # draw without rendering for the layout, then the rendering): without it, once (the same pixels)
        f.set_layout_engine(None)
        _settle_legends(f)
    return figs


def _settle_legends(fig) -> None:
    """Give every legend of ``fig`` placed at "best" the fixed location that matplotlib's search
    chooses now that the layout is final: the same pixels, but the search (which tests every
    line's thousands of vertices against nine candidate boxes) runs once instead of at every
    extent query of the drawing (two per legend and draw). Uses matplotlib's own search and anchoring
    (private methods of ``Legend``); where they are missing the legend stays at "best"."""
    from matplotlib.legend import Legend
    from matplotlib.transforms import Bbox

    legends = [ax.get_legend() for ax in fig.axes]
    legends = [leg for leg in legends if leg is not None and getattr(leg, "_loc", None) == 0]
    if not legends:
        return
    try:
        renderer = fig._get_renderer()
        names = {code: name for name, code in Legend.codes.items()}
        for leg in legends:
            box = leg._legend_box.get_bbox(renderer)
            w, h = box.width, box.height
            chosen = leg._find_best_position(w, h, renderer)
            anchor = leg.get_bbox_to_anchor()
            for code in range(1, len(Legend.codes)):
                if tuple(leg._get_anchored_bbox(code, Bbox.from_bounds(0, 0, w, h), anchor, renderer)) == tuple(chosen):
                    leg.set_loc(names[code])
                    break
    except (AttributeError, TypeError, ValueError, KeyError):
        return


def _fmt(v, scale=1.0, unit="", nd=3) -> str:
    if v is None:
        return "n/a"
    if isinstance(v, dict):
        return ", ".join(f"{k} {_fmt(x, scale, unit, nd)}" for k, x in v.items())
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_fmt(x, scale, "", nd) for x in v) + "]" + (f" {unit}" if unit else "")
    return f"{v * scale:.{nd}g}{(' ' + unit) if unit else ''}"


def report_markdown(res, figure_names: list[str]) -> str:
    """The ``report.md`` of a scenario run: its summary against the paper's numbers (Sec. XI,
    Figs. 15-17) and the figures ``figure_names``."""
    s = res.summary
    lines = [f"## Simulation: scenario `{res.name}` ({s['params']})", "",
             f"{s['steps']} control periods of {1e3 / s['rate_hz']:.3g} ms ({s['duration_s']:.3g} s) on the simulated "
             "robot (exact actuated dynamics, RK4, encoders at 16384 counts/turn); the controller reads only the "
             "encoder counts.", "",
             "| quantity | ours | paper |", "|---|---|---|",
             f"| tracking error RMS / max | {_fmt(s['tracking_error_rms_m'], 1e3, 'mm')} / "
             f"{_fmt(s['tracking_error_max_m'], 1e3, 'mm')} | - |",
             f"| orientation error max | {_fmt(s['orientation_error_max_rad'], 180 / math.pi, 'deg')} | - |",
             f"| loop drift max | {_fmt(s['loop_drift_max_m'], 1.0, 'm')} | - |",
             f"| beta range | {math.degrees(s['beta_range_rad'][0]):.1f} to {math.degrees(s['beta_range_rad'][1]):.1f} deg "
             "| near 90 deg (Fig. 16) |",
             f"| mode switches | {s['mode_switches']} | - |",
             f"| peak user force | {_fmt(s['peak_force_n'], 1.0, 'N')} | < 6 N (x, y), < 8 N (z) |",
             f"| perceived mass (fit F = m a + F0) | {_fmt(s['perceived_mass_kg'], 1.0, 'kg')} | 0.5 (x, y), 0.35 (z) kg |",
             ]
    if s.get("reflected_mass_kg"):
        lines.append(f"| reflected mass at the start pose, beta held / free | {_fmt(s['reflected_mass_kg'], 1.0, 'kg')} / "
                     f"{_fmt(s['reflected_mass_beta_free_kg'], 1.0, 'kg')} | - |")
    lines.append(f"| wall penetration max | {_fmt(s['wall_penetration_max_m'], 1e3, 'mm')} | - |")
    lines.append(f"| controller cycle median / p99 | {_fmt(s['controller_cycle_median_s'], 1e6, 'us')} / "
                 f"{_fmt(s['controller_cycle_p99_s'], 1e6, 'us')} | period 500 us |")
    lines.append("")
    for f in figure_names:
        lines.append(f"![{f}]({f})")
    lines.append("")
    return "\n".join(lines)
