"""Figures of the singularity studies (matplotlib Agg, no pyplot): each function takes a result
of :mod:`.locus`, :mod:`.maps` or :mod:`.nonredundant` and returns a ``Figure`` that
:func:`sixplusthree.io.png_bytes` encodes. Kept apart from the maths, which never imports
matplotlib.
"""

from __future__ import annotations

import math

import numpy as np

from ..figures import tilt_polar_axes
from .locus import LocusResult, locus_triangles
from .maps import TYPE_NAMES, MapResult, torsion_sections
from .measures import set_two_det
from .nonredundant import NonRedundantMap


# --------------------------------------------------------------------------- Fig. 7
def plot_locus(res: LocusResult, elev: float = 22.0, azim: float = -60.0):
    """Fig. 7: the locus surface in (beta_1, beta_2, beta_3) (drawn in deg), coloured by beta_3, the free
    box in blue and the touching points in red. Returns a matplotlib Figure (Agg, no pyplot)."""
    from matplotlib import colormaps
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    fig = Figure(figsize=(7.0, 6.2), dpi=110)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(111, projection="3d")
    T = np.degrees(locus_triangles(res.n_grid, res.phi))  # the axes in deg, as the title and the paper
    colours = colormaps["viridis"](T[:, :, 2].mean(axis=1) / 180.0)
    colours[:, 3] = 0.45
    ax.add_collection3d(Poly3DCollection(T, facecolors=colours, edgecolors="none", linewidths=0.0))
    lo, hi = math.degrees(res.box.low), math.degrees(res.box.high)
    c = np.array([[lo, lo, lo], [hi, lo, lo], [hi, hi, lo], [lo, hi, lo], [lo, lo, hi], [hi, lo, hi], [hi, hi, hi], [lo, hi, hi]])
    for a, b in [(0, 1), (1, 2), (2, 3), (3, 0), (4, 5), (5, 6), (6, 7), (7, 4), (0, 4), (1, 5), (2, 6), (3, 7)]:
        ax.plot(*zip(c[a], c[b]), color="tab:blue", linewidth=2.0)
    tp = np.degrees(res.box.touching_points)
    if len(tp):
        ax.scatter(tp[:, 0], tp[:, 1], tp[:, 2], color="tab:red", s=5, depthshade=False)
    for set_lim, set_ticks in ((ax.set_xlim, ax.set_xticks), (ax.set_ylim, ax.set_yticks), (ax.set_zlim, ax.set_zticks)):
        set_lim(0, 180)
        set_ticks(np.arange(0, 181, 30))
    ax.set_xlabel(r"$\beta_1$ (deg)")
    ax.set_ylabel(r"$\beta_2$ (deg)")
    ax.set_zlabel(r"$\beta_3$ (deg)")
    ax.view_init(elev=elev, azim=azim)
    ax.set_title(
        "Set-two singularity locus (independent of the platform pose)\n"
        f"largest symmetric free box ({lo:.2f}, {hi:.2f}) deg per axis (blue), "
        "touching points (red)",
        fontsize=8.5,
    )
    return fig


def plot_locus_slices(res: LocusResult, slices_deg=(0.0, 30.0, 60.0, 90.0, 120.0, 150.0), n: int = 241):
    """Sections of the locus at fixed beta_3 (deg): the curves f(beta_1, beta_2, beta_3) = 0 in the
    (beta_1, beta_2) plane (deg) with the free box's square. Returns a matplotlib Figure."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    g = np.linspace(0.0, math.pi, n)
    B1, B2 = np.meshgrid(g, g, indexing="ij")
    cols = 3
    rows = int(math.ceil(len(slices_deg) / cols))
    fig = Figure(figsize=(3.3 * cols, 3.3 * rows), dpi=100)
    FigureCanvasAgg(fig)
    lo, hi = math.degrees(res.box.low), math.degrees(res.box.high)
    for k, b3 in enumerate(slices_deg):
        ax = fig.add_subplot(rows, cols, k + 1)
        F = set_two_det(np.stack([B1, B2, np.full_like(B1, math.radians(b3))], axis=-1), res.phi)
        ax.contour(np.degrees(B1), np.degrees(B2), F, levels=[0.0], colors="k", linewidths=1.0)
        inside = lo <= b3 <= hi
        ax.plot([lo, hi, hi, lo, lo], [lo, lo, hi, hi, lo], color="tab:blue" if inside else "0.7", linewidth=1.5)
        ax.set_xlim(0, 180)
        ax.set_ylim(0, 180)
        ax.set_aspect("equal")
        ax.set_xticks([0, 30, 90, 150, 180])
        ax.set_yticks([0, 30, 90, 150, 180])
        ax.set_title(rf"$\beta_3$ = {b3:g} deg", fontsize=9)
        ax.set_xlabel(r"$\beta_1$ (deg)", fontsize=8)
        ax.set_ylabel(r"$\beta_2$ (deg)", fontsize=8)
        ax.tick_params(labelsize=7)
    fig.suptitle("Set-two locus, sections at fixed beta_3 (black), free box (blue)", fontsize=10)
    fig.tight_layout()
    return fig


# --------------------------------------------------------------------------- maps
_TYPE_COLOURS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b"]


def _type_cmap():
    from matplotlib.colors import BoundaryNorm, ListedColormap

    cmap = ListedColormap(_TYPE_COLOURS[: len(TYPE_NAMES)]).with_extremes(bad="0.85")
    return cmap, BoundaryNorm(np.arange(len(TYPE_NAMES) + 1) - 0.5, len(TYPE_NAMES))


def _value_cmap():
    from matplotlib import colormaps

    cmap = colormaps["viridis"].with_extremes(bad="0.85")
    return cmap


def _colorbars(fig, gs, n, ims) -> None:
    cb = fig.colorbar(ims[0], cax=fig.add_subplot(gs[0, n]))
    cb.set_label("smallest closeness measure", fontsize=8)
    cb.ax.tick_params(labelsize=7)
    cb = fig.colorbar(ims[1], cax=fig.add_subplot(gs[1, n]), ticks=range(len(TYPE_NAMES)))
    cb.ax.set_yticklabels(TYPE_NAMES, fontsize=7)


def plot_translational(m: MapResult):
    """Per height (columns): the smallest closeness measure (top) and the nearest singularity
    type (bottom) over x, y (mm); unreachable points grey. Returns a matplotlib Figure."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    hs, xs, ys = (m.axes[k] for k in ("h_m", "x_m", "y_m"))
    nh = len(hs)
    ncol = min(nh, 4)
    groups = int(math.ceil(nh / ncol))
    fig = Figure(figsize=(3.0 * ncol + 2.2, 3.3 * 2 * groups), dpi=100)
    FigureCanvasAgg(fig)
    gs = fig.add_gridspec(2 * groups, ncol + 1, width_ratios=[1.0] * ncol + [0.07], wspace=0.35, hspace=0.45)
    mins, types = m.minimum(), m.nearest_type_index()
    cmap_v, (cmap_t, norm_t) = _value_cmap(), _type_cmap()
    ims = [None, None]
    for j, h in enumerate(hs):
        grp, col = divmod(j, ncol)
        for row, (data, kw, what) in enumerate(((mins[j], dict(cmap=cmap_v, vmin=0.0, vmax=1.0), "smallest measure"),
                                                (types[j], dict(cmap=cmap_t, norm=norm_t), "nearest type"))):
            ax = fig.add_subplot(gs[2 * grp + row, col])
            ims[row] = ax.pcolormesh(1000 * xs, 1000 * ys, np.ma.masked_array(data).T, shading="nearest", **kw)
            ax.set_aspect("equal")
            ax.set_title(f"h = {1000 * h:.0f} mm: {what}", fontsize=8)
            ax.set_xlabel("x (mm)", fontsize=7)
            ax.set_ylabel("y (mm)", fontsize=7)
            ax.tick_params(labelsize=6)
    _colorbars(fig, gs, ncol, ims)
    fig.suptitle(
        f"Translational layers, Q = I, beta = {', '.join(f'{b:.0f}' for b in np.degrees(m.beta))} deg "
        "(grey: unreachable)", fontsize=10)
    return fig


def plot_orientational(m: MapResult, sections: list[int] | None = None):
    """Polar maps (angle: tilt-axis azimuth phi, radius: tilt theta in deg) at a few torsion
    sections: smallest closeness measure (top), nearest type (bottom). Returns a Figure."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    sections = torsion_sections(m.axes["torsion_rad"]) if sections is None else sections
    az, tl, tors = m.axes["azimuth_rad"], m.axes["tilt_rad"], m.axes["torsion_rad"]
    n = len(sections)
    fig = Figure(figsize=(2.9 * n + 2.2, 6.4), dpi=100)
    FigureCanvasAgg(fig)
    gs = fig.add_gridspec(2, n + 1, width_ratios=[1.0] * n + [0.07], wspace=0.3, hspace=0.35)
    mins, types = m.minimum(), m.nearest_type_index()
    cmap_v, (cmap_t, norm_t) = _value_cmap(), _type_cmap()
    # close the azimuth circle for drawing
    az_c = np.append(az, az[0] + 2 * np.pi) if len(az) > 1 else az
    ims = [None, None]
    for j, k in enumerate(sections):
        for row, (data, kw) in enumerate(((mins[k], dict(cmap=cmap_v, vmin=0.0, vmax=1.0)),
                                          (types[k], dict(cmap=cmap_t, norm=norm_t)))):
            ax = fig.add_subplot(gs[row, j], projection="polar")
            d = np.ma.masked_array(data)
            d = np.ma.concatenate([d, d[:1]], axis=0) if len(az) > 1 else d
            ims[row] = ax.pcolormesh(az_c, np.degrees(tl), d.T, shading="nearest", **kw)
            ax.set_title(f"torsion {math.degrees(tors[k]):.0f} deg", fontsize=9)
            tilt_polar_axes(ax, float(np.degrees(tl.max())) if len(tl) else 90.0, labelsize=6)
    _colorbars(fig, gs, n, ims)
    p = m.fixed.get("p_m", [0, 0, 0])
    fig.suptitle(
        f"Orientations at p = ({', '.join(f'{1000 * v:.0f}' for v in p)}) mm, beta = "
        f"{', '.join(f'{b:.0f}' for b in np.degrees(m.beta))} deg; angle: tilt azimuth, radius: tilt (deg); grey: unreachable",
        fontsize=9)
    return fig


# --------------------------------------------------------------------------- non-redundant counterpart
def plot_nonredundant(scan: NonRedundantMap, sections: list[int], redundant_min: float | None = None):
    """Polar maps of the signed measure (angle: tilt azimuth, radius: tilt deg) at torsion
    sections, with the zero contour (the singular configurations) in black. Returns a Figure."""
    from matplotlib import colormaps
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    az, tl, tors = scan.axes["azimuth_rad"], scan.axes["tilt_rad"], scan.axes["torsion_rad"]
    n = len(sections)
    fig = Figure(figsize=(2.9 * n + 1.6, 3.6), dpi=100)
    FigureCanvasAgg(fig)
    gs = fig.add_gridspec(1, n + 1, width_ratios=[1.0] * n + [0.07], wspace=0.3)
    cmap = colormaps["RdBu"].with_extremes(bad="0.85")
    vmax = float(np.abs(scan.measure).max()) if scan.measure.count() else 1.0
    az_c = np.append(az, az[0] + 2 * np.pi)
    im = None
    for j, k in enumerate(sections):
        ax = fig.add_subplot(gs[0, j], projection="polar")
        d = np.ma.concatenate([scan.measure[k], scan.measure[k][:1]], axis=0)
        im = ax.pcolormesh(az_c, np.degrees(tl), d.T, shading="nearest", cmap=cmap, vmin=-vmax, vmax=vmax)
        if d.count() and d.min() < 0 < d.max() and len(tl) > 1 and len(az) > 1:
            A, T = np.meshgrid(az_c, np.degrees(tl), indexing="ij")
            ax.contour(A, T, d, levels=[0.0], colors="k", linewidths=1.2)
        ax.set_title(f"torsion {math.degrees(tors[k]):.0f} deg", fontsize=9)
        tilt_polar_axes(ax, float(np.degrees(tl.max())) if len(tl) else 90.0, labelsize=6)
    cb = fig.colorbar(im, cax=fig.add_subplot(gs[0, n]))
    cb.set_label("signed normalised det J_nr", fontsize=8)
    cb.ax.tick_params(labelsize=7)
    extra = "" if redundant_min is None else f"; redundant robot (beta = 90 deg): min det measure {redundant_min:.3f}"
    fig.suptitle(
        f"Non-redundant 3-[R(RR-RRR)S] (our reading) at p = ({', '.join(f'{1000 * v:.0f}' for v in scan.position)}) mm: "
        f"black = det J_nr = 0{extra}", fontsize=9)
    return fig
