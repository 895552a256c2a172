"""Matplotlib for the toolkit's figures: the headless Agg backend, selected in one place.

Every study that draws with ``pyplot`` takes it from :func:`pyplot` (no display is needed, and
the backend is chosen once per process), or makes its figures with :func:`figure`, which needs
no pyplot at all; figures are encoded to PNG bytes by
:func:`sixplusthree.io.png_bytes` and written through the study's output set.
"""

from __future__ import annotations


def pyplot():
    """``matplotlib.pyplot`` on the Agg backend (selected on the first call)."""
    import matplotlib

    if matplotlib.get_backend().lower() != "agg":
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def figure(**kwargs):
    """A ``matplotlib.figure.Figure`` (keyword arguments as its constructor's: ``figsize`` in,
    ``dpi``) outside pyplot: no backend machinery is imported (pyplot's import costs a good part
    of a second on a busy machine) and nothing keeps the figure alive; ``savefig`` draws it with
    Agg, byte for byte as a pyplot figure on the Agg backend is drawn."""
    from matplotlib.figure import Figure

    return Figure(**kwargs)


#: One colour per limit that can stop a workspace ray (the limits of Sec. VII-A in the order of
#: :data:`sixplusthree.model.feasibility.LIMITS`, then the counterpart's type II stop and the end of
#: the ray's range), so that a limit has the same colour in every figure of every study.
LIMIT_COLOURS = {
    "ik": "tab:blue", "platform_z": "tab:brown", "type_I": "tab:red", "s2_s7_angle": "tab:orange",
    "spherical_range": "tab:green", "beta_range": "tab:purple", "collision": "tab:pink", "type_II": "tab:olive",
    "max": "tab:gray", "range": "tab:gray",
}


def limit_colour(name: str) -> str:
    """The colour of the limit ``name`` (:data:`LIMIT_COLOURS`; black for a name not listed)."""
    return LIMIT_COLOURS.get(str(name), "black")


def tilt_polar_axes(ax, r_max_deg: float, labelsize: float | None = None) -> None:
    """A polar axes of tilt (radius, deg) against azimuth (angle): radial ticks every 45 deg (30 deg
    below 90) labelled with a degree sign away from the azimuth labels, azimuth ticks every 45 deg."""
    import numpy as np

    step = 45.0 if r_max_deg > 90.0 else 30.0
    ticks = np.arange(step, r_max_deg + 1e-9, step)
    ax.set_rlim(0.0, r_max_deg)
    ax.set_rticks(ticks)
    ax.set_yticklabels([f"{t:.0f}°" for t in ticks])
    ax.set_rlabel_position(67.5)  # between the 45 and 90 deg azimuth labels
    ax.set_thetagrids(np.arange(0.0, 360.0, 45.0))
    if labelsize is not None:
        ax.tick_params(labelsize=labelsize)



def envelope(t, y, buckets: int = 1500):
    """(t, y) thinned for a line plot: the samples split into ``buckets`` runs of equal length
    (the remainder a last run) and each run kept as its minimum and maximum in time order, with
    the first and last samples, so a line of 18,000 samples is drawn with about 3,000 points and
    every peak of it stays. 1500 buckets are about two per pixel column of a 7 in figure at
    110 dpi: the eye cannot tell the two drawings apart. Shorter signals are returned as they are."""
    import numpy as np

    t, y = np.asarray(t), np.asarray(y)
    n = len(t)
    m = n // buckets if buckets > 0 else 0
    if m < 3:
        return t, y
    runs = y[: buckets * m].reshape(buckets, m)
    start = np.arange(buckets) * m
    idx = [start + np.argmin(runs, axis=1), start + np.argmax(runs, axis=1), [0, n - 1]]
    if n > buckets * m:
        tail = y[buckets * m:]
        idx.append([buckets * m + int(np.argmin(tail)), buckets * m + int(np.argmax(tail))])
    keep = np.unique(np.concatenate(idx))
    return t[keep], y[keep]
