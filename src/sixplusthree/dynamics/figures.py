"""Figures of the dynamics table (Sections IX-XII): :func:`table_figures` turns a
:class:`.table.TableResult` into its PNG figures by file name; :mod:`.study` writes them."""

from __future__ import annotations

import numpy as np

from ..figures import pyplot
from ..io import png_bytes
from ..paper import PAPER
from .counterweights import rms
from .gravity import MOUNTINGS
from .reflected import CATEGORIES
from .table import TableResult


def table_figures(result: TableResult) -> dict[str, bytes]:
    """The dynamics table's five PNG figures by file name: the perceived mass on the drawn layer
    (kg), the static torques per counterweight case (N m), the leg model's error, the acceleration
    capability (m/s^2) and the felt-mass breakdown at the reference pose (kg)."""
    plt = pyplot()
    options, tr, ori, tau, breakdown = result.options, result.tr, result.ori, result.tau, result.breakdown
    name = result.params_name
    figs: dict[str, bytes] = {}
    p = tr["position_m"]
    layer = np.abs(p[:, 2] - options.layer_z_m) < 0.5 * options.step_m
    # fig 1: perceived mass on the layer
    fig = _layer_maps(plt, p[layer], [(tr["perceived_mass"][layer, k], f"perceived mass along {a}\n(beta held)") for k, a in
                                      enumerate("xyz")], "viridis", "kg")
    fig.suptitle(f"{name}: z = {options.layer_z_m * 1e3:.0f} mm, Q = I, the set's beta "
                 f"(paper: {PAPER['perceived_mass_xy_kg']:g} kg x-y, {PAPER['perceived_mass_z_kg']:g} kg z)")
    figs["fig1_perceived_mass.png"] = png_bytes(fig)
    plt.close(fig)
    # fig 2: static torques
    fig, axes = plt.subplots(1, 2, figsize=(12, 4))
    for ax, mount in zip(axes, MOUNTINGS):
        data = [np.abs(tau[mount][c]).max(axis=1) for c in ("none", "file", "optimum")]
        ax.boxplot(data, showfliers=True)
        ax.set_xticks([1, 2, 3], ["no counterweights", "parameter file", "optimum"])
        ax.set_yscale("log")
        ax.set_ylabel("peak static motor torque per pose (N m)")
        ax.set_title(f"{mount}: RMS " + " / ".join(f"{rms(tau[mount][c]):.3g}" for c in ("none", "file", "optimum"))
                     + " N m", fontsize=10)
    fig.suptitle(f"{name}: static torques over the translational grid (step {options.step_m * 1e3:.0f} mm)")
    fig.tight_layout()
    figs["fig2_static_torques.png"] = png_bytes(fig)
    plt.close(fig)
    # fig 3: leg model error
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    if layer.any():
        sc = axes[0].scatter(p[layer, 0] * 1e3, p[layer, 1] * 1e3, c=tr["leg_mass_rel_error"][layer], cmap="magma", s=30, marker="s")
        fig.colorbar(sc, ax=axes[0], label="||M_a - blockdiag M_i||_F / ||M_a||_F")
    axes[0].set_title(f"translation, z = {options.layer_z_m * 1e3:.0f} mm")
    axes[0].set_xlabel("x (mm)")
    axes[0].set_ylabel("y (mm)")
    axes[0].set_aspect("equal")
    if len(ori["rpy_rad"]):
        sc = axes[1].scatter(np.rad2deg(ori["rpy_rad"][:, 0]), np.rad2deg(ori["rpy_rad"][:, 1]), c=ori["leg_mass_rel_error"],
                             cmap="magma", s=30, marker="s")
        fig.colorbar(sc, ax=axes[1], label="relative error of M")
    axes[1].set_title("orientation at (0, 0, 350) mm")
    axes[1].set_xlabel("roll (deg)")
    axes[1].set_ylabel("pitch (deg)")
    fig.suptitle("error of the paper's leg model (eqs. 41-42) against the exact 9 x 9 model")
    fig.tight_layout()
    figs["fig3_leg_model_error.png"] = png_bytes(fig)
    plt.close(fig)
    # fig 4: acceleration capability
    fig = _layer_maps(plt, p[layer], [(tr["acc_cont"][layer, k], f"max acceleration {label}\n(continuous torque)") for k, label in
                                      ((0, "+x"), (4, "+z"), (5, "-z"))], "plasma", "m/s^2")
    fig.suptitle(f"{name}, {options.mounting}: z = {options.layer_z_m * 1e3:.0f} mm, Q = I, from rest, the set's beta held "
                 f"(paper: about {PAPER['acceleration_vertical_m_s2']:g} m/s^2 vertical, "
                 f"{PAPER['acceleration_horizontal_m_s2']:g} m/s^2 horizontal)")
    figs["fig4_acceleration.png"] = png_bytes(fig)
    plt.close(fig)
    # fig 5: breakdown
    fig, ax = plt.subplots(figsize=(9, 4))
    bottom = np.zeros(3)
    colours = plt.cm.tab20(np.linspace(0, 1, 20))
    for n_cat, cat in enumerate(CATEGORIES):
        vals = np.array([breakdown[a][cat] for a in "xyz"])
        if np.all(vals < 1e-6):
            continue
        ax.bar(["x", "y", "z"], vals, bottom=bottom, label=cat, color=colours[(2 * n_cat) % 20 + (2 * n_cat) // 20])
        bottom += vals
    ax.axhline(PAPER["perceived_mass_xy_kg"], color="k", ls="--", lw=0.8)
    ax.axhline(PAPER["perceived_mass_z_kg"], color="k", ls=":", lw=0.8)
    ax.set_ylabel("contribution to the perceived mass (kg)")
    ax.set_title("who the user feels at the reference pose (beta held); paper 0.5 (--), 0.35 (:) kg")
    ax.legend(ncol=2, fontsize=8)
    fig.tight_layout()
    figs["fig5_breakdown.png"] = png_bytes(fig)
    plt.close(fig)
    return figs


def _layer_maps(plt, points: np.ndarray, maps: list[tuple[np.ndarray, str]], cmap: str, unit: str):
    """One figure of three square-marker maps over the drawn layer: ``points`` (K, 3) m and, per
    map, the values (K,) in ``unit`` with the panel's title (no colour bar when the layer is empty)."""
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.4), layout="constrained")  # the colour bars keep clear of the titles
    for ax, (values, title) in zip(axes, maps):
        if len(points):
            sc = ax.scatter(points[:, 0] * 1e3, points[:, 1] * 1e3, c=values, cmap=cmap, s=30, marker="s")
            fig.colorbar(sc, ax=ax, label=unit)
        ax.set_title(title)
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm)")
        ax.set_aspect("equal")
    return fig
