"""Figures of the workspace studies (Sec. VII, Figs. 3-5): each function takes a result of
:mod:`.translational` or :mod:`.orientational` and returns its PNG figures by file name, which
:mod:`.study` writes through the study's output set. Kept apart from the march, which never
imports matplotlib.
"""

from __future__ import annotations

import numpy as np

from ..figures import limit_colour, pyplot, tilt_polar_axes
from ..io import png_bytes
from .orientational import OrientationalResult
from .translational import TranslationalResult


def _setting(res, position: bool = False) -> str:
    """What a figure shows, for its title: the parameter set, beta (held at its values, chosen per pose, or the
    non-redundant counterpart) and, for the orientational study, the platform position."""
    o = res.options
    if getattr(o, "counterpart", False):
        beta = "non-redundant counterpart"
    elif o.optimise_beta:
        beta = "beta chosen per pose"
    else:
        beta = "beta = (" + ", ".join(f"{b:.0f}" for b in np.degrees(res.beta)) + ") deg"
    where = f", p = ({', '.join(f'{1e3 * v:g}' for v in o.position_m)}) mm" if position else ""
    collisions = "no collisions" if (o.ignore_collisions or getattr(o, "counterpart", False)) else f"collision model {o.collision_model}"
    return f"{res.params_name or 'robot'}{where}, {beta}, {collisions}"


def translational_figures(res: TranslationalResult) -> dict[str, bytes]:
    """The translational study's PNG figures by file name: Fig. 3 (a few layers over the
    footprint triangle F_i, m), the boundary points of the layers, the limit that stopped each ray
    per layer with the layer areas (m^2), the causes on the largest layer and, with
    ``optimise_beta``, the redundant angles chosen at its ray ends (deg)."""
    plt = pyplot()
    figs: dict[str, bytes] = {}
    areas = res.areas()
    have = np.nonzero(areas > 0)[0]
    # Fig. 3: a few layers and the footprint triangle
    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(projection="3d")
    F = np.vstack([res.footprint_m, res.footprint_m[:1]])
    ax.plot(F[:, 0], F[:, 1], F[:, 2], "k-", lw=2, label="footprint (F_i)")
    if have.size:
        pick = have[np.linspace(0, have.size - 1, min(8, have.size)).round().astype(int)]
        cmap = plt.get_cmap("viridis")
        for n, j in enumerate(pick):
            P = res.layer_polygon(j)
            P = np.vstack([P, P[:1]])
            ax.plot(P[:, 0], P[:, 1], np.full(len(P), res.h[j]), color=cmap(n / max(1, len(pick) - 1)), lw=1.2)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("h (m)")
    ax.set_title(f"Translational workspace layers (cf. paper Fig. 3)\n{_setting(res)}, Q = I", fontsize=10)
    ax.legend(loc="upper left")
    figs["fig3_layers.png"] = png_bytes(fig)
    plt.close(fig)
    # 3D view of the volume: ray ends as a point cloud
    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(projection="3d")
    for j in have[:: max(1, have.size // 40)]:
        P = res.layer_polygon(j)
        ax.plot(P[:, 0], P[:, 1], np.full(len(P), res.h[j]), ".", ms=1, color="tab:blue")
    ax.plot(F[:, 0], F[:, 1], F[:, 2], "k-", lw=2)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("h (m)")
    ax.set_title(f"Translational workspace: boundary points of the layers\n{_setting(res)}, Q = I", fontsize=10)
    figs["translational_volume.png"] = png_bytes(fig)
    plt.close(fig)
    # limiting causes per layer and area
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.5))
    causes = sorted({c for c in np.unique(res.stopped_by)})
    bottom = np.zeros(len(res.h))
    for c in causes:
        cnt = (res.stopped_by == c).sum(axis=1)
        a1.barh(res.h, cnt, left=bottom, height=res.options.step_m, label=c, color=limit_colour(c))
        bottom += cnt
    a1.set_xlabel("rays")
    a1.set_ylabel("h (m)")
    a1.set_title("Limit that stopped each ray")
    a1.legend(fontsize=8)
    conv, _ = res.convexity()
    a2.plot(areas, res.h, "k-")
    a2.plot(areas[conv & (areas > 0)], res.h[conv & (areas > 0)], "g.", ms=3, label="convex layer")
    a2.set_xlabel("layer area (m$^2$)")
    a2.set_ylabel("h (m)")
    a2.legend()
    a2.set_title("Layer areas")
    fig.suptitle(f"{_setting(res)}, Q = I", fontsize=10)
    fig.tight_layout()
    figs["translational_causes.png"] = png_bytes(fig)
    plt.close(fig)
    # layer map: top view of the cause at each ray end
    if have.size:
        j = have[np.argmax(areas[have])]
        fig, ax = plt.subplots(figsize=(6, 6))
        P = res.layer_polygon(j)
        for c in causes:
            m = res.stopped_by[j] == c
            if m.any():
                ax.plot(P[m, 0], P[m, 1], ".", label=c, color=limit_colour(c))
        ax.plot(F[:, 0], F[:, 1], "k-")
        ax.set_aspect("equal")
        ax.set_title(f"Largest layer, h = {res.h[j] * 1e3:.0f} mm: limit at each ray end\n{_setting(res)}", fontsize=9)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.legend(fontsize=8)
        figs["translational_largest_layer.png"] = png_bytes(fig)
        plt.close(fig)
    if res.beta_at_end is not None and have.size:
        j = have[np.argmax(areas[have])]
        fig, ax = plt.subplots(figsize=(7, 4))
        for i in range(3):
            ax.plot(np.degrees(res.theta), np.degrees(res.beta_at_end[j, :, i]), label=f"beta_{i + 1}")
        ax.set_xlabel("theta_c (deg)")
        ax.set_ylabel("beta chosen at the ray end (deg)")
        ax.set_title(f"Redundancy used, layer h = {res.h[j] * 1e3:.0f} mm ({res.params_name})")
        ax.legend()
        figs["translational_beta.png"] = png_bytes(fig)
        plt.close(fig)
    return figs


def orientational_figures(res: OrientationalResult) -> dict[str, bytes]:
    """The orientational study's PNG figures by file name: Fig. 4 (largest tilt per azimuth, one
    curve per torsion, deg), Fig. 5 (the zero-torsion section), the limit that stopped each ray,
    the map of the largest tilt and, with ``optimise_beta``, the redundant angles chosen at
    zero torsion (deg)."""
    plt = pyplot()
    figs: dict[str, bytes] = {}
    tilt = res.max_tilt  # (S, A)
    ok = res.last >= 0
    # Fig. 4: cylindrical plot: radius tilt, angle azimuth, height torsion
    fig = plt.figure(figsize=(7.6, 7))
    ax = fig.add_subplot(projection="3d")
    rows = np.nonzero(ok.all(axis=1))[0]
    cmap = plt.get_cmap("viridis")
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize

    fig.colorbar(ScalarMappable(Normalize(-180, 180), cmap), ax=ax, shrink=0.6, pad=0.1, label="torsion sigma (deg)",
                 ticks=np.arange(-180, 181, 60))
    for i in rows[:: max(1, rows.size // 60)]:
        t = np.degrees(np.append(tilt[i], tilt[i, :1]))
        ph = np.append(res.phi, res.phi[:1])
        z = np.degrees(res.sigma[i])
        ax.plot(t * np.cos(ph), t * np.sin(ph), np.full(t.size, z), color=cmap((z + 180) / 360), lw=0.8)
    ax.set_xlabel("tilt cos(phi) (deg)")
    ax.set_ylabel("tilt sin(phi) (deg)")
    ax.set_zlabel("torsion sigma (deg)")
    ax.set_zlim(-180, 180)
    ax.set_title("Orientational workspace: largest tilt (radius) per azimuth,\none curve per torsion (cf. paper Fig. 4)\n"
                 + _setting(res, position=True), fontsize=10)
    figs["fig4_orientational.png"] = png_bytes(fig)
    plt.close(fig)
    # Fig. 5: zero-torsion section
    i0 = int(np.argmin(np.abs(res.sigma)))
    fig = plt.figure(figsize=(6, 6))
    ax = fig.add_subplot(projection="polar")
    t0 = np.degrees(np.where(ok[i0], tilt[i0], 0.0))
    ax.plot(np.append(res.phi, res.phi[:1]), np.append(t0, t0[:1]), "b-")
    ax.set_title(f"Largest tilt at zero torsion (deg, cf. paper Fig. 5)\n{_setting(res, position=True)}", fontsize=10)
    tilt_polar_axes(ax, 180.0)
    figs["fig5_zero_torsion.png"] = png_bytes(fig)
    plt.close(fig)
    # limiting causes map
    fig, ax = plt.subplots(figsize=(8, 5))
    causes = sorted(np.unique(res.stopped_by))
    code = np.zeros(res.stopped_by.shape)
    for n, c in enumerate(causes):
        code[res.stopped_by == c] = n
    from matplotlib.colors import ListedColormap

    im = ax.pcolormesh(np.degrees(res.phi), np.degrees(res.sigma), code, cmap=ListedColormap([limit_colour(c) for c in causes]), vmin=-0.5,
                       vmax=len(causes) - 0.5, shading="nearest")
    cb = fig.colorbar(im, ax=ax, ticks=range(len(causes)))
    cb.ax.set_yticklabels(causes)
    ax.set_xlabel("tilt azimuth phi (deg)")
    ax.set_ylabel("torsion sigma (deg)")
    ax.set_title(f"Limit that stopped each ray\n{_setting(res, position=True)}", fontsize=10)
    figs["orientational_causes.png"] = png_bytes(fig)
    plt.close(fig)
    # max tilt map
    fig, ax = plt.subplots(figsize=(8, 5))
    im = ax.pcolormesh(np.degrees(res.phi), np.degrees(res.sigma), np.degrees(np.where(ok, tilt, np.nan)), shading="nearest")
    fig.colorbar(im, ax=ax, label="largest tilt (deg)")
    ax.set_title(f"Largest tilt per torsion and azimuth\n{_setting(res, position=True)}", fontsize=10)
    ax.set_xlabel("tilt azimuth phi (deg)")
    ax.set_ylabel("torsion sigma (deg)")
    figs["orientational_tilt_map.png"] = png_bytes(fig)
    plt.close(fig)
    if res.beta_at_end is not None:
        fig, ax = plt.subplots(figsize=(7, 4))
        for i in range(3):
            ax.plot(np.degrees(res.phi), np.degrees(res.beta_at_end[i0, :, i]), label=f"beta_{i + 1}")
        ax.set_xlabel("tilt azimuth phi (deg)")
        ax.set_ylabel("beta chosen at the largest tilt (deg)")
        ax.set_title(f"Redundancy used, zero torsion ({res.params_name})")
        ax.legend()
        figs["orientational_beta.png"] = png_bytes(fig)
        plt.close(fig)
    return figs
