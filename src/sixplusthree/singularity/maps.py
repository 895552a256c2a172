"""Closeness measures over the workspace (Sec. VII): translational layers and orientations.

* Translational layers (Sec. VII-A): Q = I, p = (x, y, h) on a grid of x, y (m) at a few heights
  h (m).
* Orientational workspace (Sec. VII-B): p fixed (default (0, 0, 0.35) m), Q from tilt-and-torsion
  angles (Bonev, paper ref. [26]; :func:`sixplusthree.orientation.tilt_torsion_matrix`): Q = Rz(phi) Ry(theta) Rz(sigma - phi), phi the
  azimuth of the tilt axis, theta the tilt, sigma the torsion (rad).

beta is held fixed over a map (the paper's 90 deg mid-range, or 97 deg of Sec. VII). The leg
configuration comes from the default IK branch of :func:`sixplusthree.kinematics.leg.leg_inverse`.
A grid point where a leg has no configuration (out of reach, five-bar cannot close) is
*unreachable*: its measures are masked (masked arrays here, empty CSV cells in the files), never
NaN. Only IK reachability is checked, not the joint ranges or collisions of Sec. VII-A.

The measures are those of :mod:`sixplusthree.singularity.measures` (all in [0, 1], 0 on the
singularity). Note that at fixed beta the platform measures (sets one and two) do not depend on
the pose at all: both sets of lines are fixed in the platform frame, so they are constant over
every map; only the leg measures vary.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..geometry import REFERENCE_POSITION, RobotGeometry
from ..kinematics.leg import DEFAULT_BRANCH, leg_inverse
from ..orientation import tilt_torsion_matrix
from .measures import (
    DEFAULT_TOLERANCE,
    LEG_TYPES,
    PLATFORM_TYPES,
    all_measure_names,
    assembled,
    evaluate_solution,
    first_min_index,
    measure_names,
)

# Default (coarse) grids; the analysis scripts pass finer ones.
DEFAULT_XY = np.round(np.arange(-0.40, 0.40 + 1e-9, 0.05), 10)  # m
DEFAULT_HEIGHTS = np.array([0.10, 0.20, 0.35, 0.50])  # m
DEFAULT_AZIMUTHS = np.deg2rad(np.arange(0.0, 360.0, 30.0))
DEFAULT_TILTS = np.deg2rad(np.arange(0.0, 150.0 + 1e-9, 10.0))
DEFAULT_TORSIONS = np.deg2rad(np.arange(-180.0, 180.0 + 1e-9, 30.0))

TYPE_NAMES = tuple(f"leg.{t}" for t in LEG_TYPES) + tuple(f"platform.{t}" for t in PLATFORM_TYPES)


# --------------------------------------------------------------------------- evaluation
@dataclass(frozen=True)
class MapResult:
    """Measures over a grid. ``axes`` is an ordered mapping name -> 1D grid (SI: m or rad) whose
    lengths give ``shape``; ``values`` (shape + (n,)) holds the measures in the order of
    :func:`all_measure_names` (meaningless where not ``reachable``); ``status`` (shape + (3,))."""

    kind: str  # "translation" | "orientation"
    beta: np.ndarray  # (3,) rad
    axes: dict[str, np.ndarray]
    values: np.ndarray
    status: np.ndarray
    fixed: dict[str, list[float]]  # the fixed part of the pose: Q (translation) or p (orientation)
    branch: tuple[str, str, str]

    @property
    def shape(self) -> tuple[int, ...]:
        """The grid shape (three axes)."""
        return self.status.shape[:-1]

    @property
    def reachable(self) -> np.ndarray:
        """Grid-shaped bool: the IK reaches the point on all three legs."""
        return assembled(self.status)

    def measure(self, name: str) -> np.ma.MaskedArray:
        """The measure ``name`` on the grid (masked where unreachable), in [0, 1]."""
        k = all_measure_names().index(name)
        return np.ma.masked_array(self.values[..., k], mask=~self.reachable)

    def minimum(self) -> np.ma.MaskedArray:
        """The smallest measure per grid point (masked where unreachable)."""
        n = len(measure_names())
        return np.ma.masked_array(self.values[..., :n].min(axis=-1), mask=~self.reachable)

    def nearest_index(self) -> np.ma.MaskedArray:
        """Index into :func:`measure_names` of the smallest primary measure, masked."""
        n = len(measure_names())
        return np.ma.masked_array(first_min_index(self.values[..., :n]), mask=~self.reachable)

    def nearest_type_index(self) -> np.ma.MaskedArray:
        """Index into :data:`TYPE_NAMES` (leg index dropped), masked."""
        idx = self.nearest_index()
        nl = len(LEG_TYPES)
        t = np.where(idx.data < 3 * nl, idx.data % nl, nl + idx.data - 3 * nl)
        return np.ma.masked_array(t, mask=idx.mask)

    def summary(self, tolerance: float = DEFAULT_TOLERANCE) -> dict:
        """JSON-ready numbers of a map: reachable count, per-measure min/max over the reachable
        points (and where the min is, on the grid's axes: m and rad), the smallest measure overall, how often each
        singularity type is the nearest, and the number of points closer than ``tolerance``."""
        reach = self.reachable
        n_reach = int(reach.sum())
        out = {
            "kind": self.kind,
            "beta_rad": np.asarray(self.beta, dtype=float).tolist(),
            "branch": list(self.branch),
            "grid_shape": list(self.shape),
            "axes": list(self.axes),
            "n_points": int(reach.size),
            "n_reachable": n_reach,
            "reachable_fraction": n_reach / reach.size if reach.size else 0.0,
            "tolerance": tolerance,
        }
        if n_reach == 0:
            out.update({"measures": {}, "minimum": None, "nearest_counts": {}, "n_singular": 0})
            return out
        measures = {}
        for name in all_measure_names():
            v = self.measure(name)
            k = int(np.argmin(v.filled(np.inf)))
            measures[name] = {"min": float(v.min()), "max": float(v.max()), "argmin": _point(self, k)}
        mins = self.minimum()
        k = int(np.argmin(mins.filled(np.inf)))
        nearest = self.nearest_type_index().compressed()
        counts = {TYPE_NAMES[t]: int(np.sum(nearest == t)) for t in range(len(TYPE_NAMES))}
        names = measure_names()
        out.update({
            "measures": measures,
            "minimum": {"measure": float(mins.min()), "at": _point(self, k), "type": names[int(self.nearest_index().data.flat[k])]},
            "nearest_counts": counts,
            "n_singular": int(np.sum(mins.filled(np.inf) < tolerance)),
            "platform_measures_constant": bool(
                all(measures[f"platform.{t}"]["max"] - measures[f"platform.{t}"]["min"] < 1e-9 for t in PLATFORM_TYPES)
            ),
        })
        return out


def _evaluate_flat(geom: RobotGeometry, p: np.ndarray, Q: np.ndarray, beta: np.ndarray, branch,
                   chunk: int, progress) -> tuple[np.ndarray, np.ndarray]:
    """Measures (N, n) and statuses (N, 3) for N poses, in chunks (memory), with a progress bar."""
    N = len(p)
    n = len(all_measure_names())
    values = np.zeros((N, n))
    status = np.zeros((N, 3), dtype=np.int64)
    starts = range(0, N, chunk)
    if progress is not None:
        starts = progress(starts, total=len(starts))
    for s in starts:
        e = min(N, s + chunk)
        b = np.broadcast_to(beta, (e - s, 3))
        _, r, _ = geom.platform_points(p[s:e], Q[s:e], b)
        sol = leg_inverse(geom, r, branch)
        m = evaluate_solution(geom, p[s:e], Q[s:e], b, sol)
        values[s:e] = m.stacked(include_info=True)
        status[s:e] = sol.status
    return values, status


def _progress(enabled: bool, desc: str):
    """A chunk-loop wrapper of the one progress bar (:mod:`sixplusthree.progress`), or None."""
    if not enabled:
        return None
    from ..progress import progress_bar

    return lambda it, total=None: progress_bar(it, True, desc, total=total, unit="chunk")


def translational_map(geom: RobotGeometry, beta, xs=DEFAULT_XY, ys=DEFAULT_XY, heights=DEFAULT_HEIGHTS,
                      branch=DEFAULT_BRANCH, chunk: int = 20000, progress: bool = False) -> MapResult:
    """Measures at p = (x, y, h) (m), Q = I, for one beta (3,) rad. Grid shape (len(heights),
    len(xs), len(ys)); axes 'h_m', 'x_m', 'y_m'."""
    beta = np.asarray(beta, dtype=float).reshape(3)
    H, X, Y = np.meshgrid(np.asarray(heights, float), np.asarray(xs, float), np.asarray(ys, float), indexing="ij")
    p = np.stack([X.ravel(), Y.ravel(), H.ravel()], axis=-1)
    Q = np.broadcast_to(np.eye(3), (len(p), 3, 3))
    values, status = _evaluate_flat(geom, p, Q, beta, branch, chunk, _progress(progress, "translation"))
    shape = H.shape
    return MapResult(
        kind="translation",
        beta=beta,
        axes={"h_m": np.asarray(heights, float), "x_m": np.asarray(xs, float), "y_m": np.asarray(ys, float)},
        values=values.reshape(shape + (-1,)),
        status=status.reshape(shape + (3,)),
        fixed={"Q": np.eye(3).tolist()},
        branch=tuple(branch),
    )


def orientational_map(geom: RobotGeometry, beta, position=REFERENCE_POSITION, azimuths=DEFAULT_AZIMUTHS,
                      tilts=DEFAULT_TILTS, torsions=DEFAULT_TORSIONS, branch=DEFAULT_BRANCH,
                      chunk: int = 20000, progress: bool = False) -> MapResult:
    """Measures at p = ``position`` (m), Q = tilt_torsion_matrix(phi, theta, sigma), for one beta
    (3,) rad. Grid shape (len(torsions), len(azimuths), len(tilts)); axes 'torsion_rad',
    'azimuth_rad', 'tilt_rad'."""
    beta = np.asarray(beta, dtype=float).reshape(3)
    S, A, T = np.meshgrid(np.asarray(torsions, float), np.asarray(azimuths, float), np.asarray(tilts, float), indexing="ij")
    Q = tilt_torsion_matrix(A.ravel(), T.ravel(), S.ravel())
    p = np.broadcast_to(np.asarray(position, float), (len(Q), 3))
    values, status = _evaluate_flat(geom, p, Q, beta, branch, chunk, _progress(progress, "orientation"))
    shape = S.shape
    return MapResult(
        kind="orientation",
        beta=beta,
        axes={"torsion_rad": np.asarray(torsions, float), "azimuth_rad": np.asarray(azimuths, float),
              "tilt_rad": np.asarray(tilts, float)},
        values=values.reshape(shape + (-1,)),
        status=status.reshape(shape + (3,)),
        fixed={"p_m": np.asarray(position, float).tolist()},
        branch=tuple(branch),
    )


# --------------------------------------------------------------------------- summaries, rows
def _point(m: MapResult, flat_index: int) -> dict:
    idx = np.unravel_index(flat_index, m.shape)
    return {name: float(axis[i]) for (name, axis), i in zip(m.axes.items(), idx)}  # the axes' names: x_m, tilt_rad, ...


def csv_rows(m: MapResult, digits: int = 9) -> tuple[list[str], list[list[str]]]:
    """(header, rows) of a map: grid coordinates (mm or deg), reachable, three leg statuses,
    every measure, the minimum and the nearest measure name; masked cells are empty strings."""
    coord_names = [(n[:-4] + "_deg") if n.endswith("_rad") else (n[:-2] + "_mm") for n in m.axes]
    scale = [180.0 / math.pi if n.endswith("_rad") else 1000.0 for n in m.axes]
    names = all_measure_names()
    header = coord_names + ["reachable", "status_leg1", "status_leg2", "status_leg3"] + list(names) + ["minimum", "nearest"]
    grids = np.meshgrid(*m.axes.values(), indexing="ij")
    reach = m.reachable.ravel()
    vals = m.values.reshape(-1, len(names))
    mins = m.minimum().data.ravel()
    near = m.nearest_index().data.ravel()
    st = m.status.reshape(-1, 3)
    fmt = f"{{:.{digits}g}}"
    cols = [g.ravel() * s for g, s in zip(grids, scale)]
    rows = []
    pnames = measure_names()
    for k in range(len(reach)):
        row = [fmt.format(round(float(c[k]), 9) + 0.0) for c in cols]
        row += ["1" if reach[k] else "0"] + [str(int(x)) for x in st[k]]
        if reach[k]:
            row += [fmt.format(float(v)) for v in vals[k]] + [fmt.format(float(mins[k])), pnames[int(near[k])]]
        else:
            row += [""] * (len(names) + 2)
        rows.append(row)
    return header, rows


def torsion_sections(torsions_rad: np.ndarray, wanted_deg=(-120.0, -60.0, 0.0, 60.0, 120.0)) -> list[int]:
    """Indices of the grid torsions (rad) closest to ``wanted_deg`` (unique, in order)."""
    tors = np.degrees(np.asarray(torsions_rad, dtype=float))
    out = []
    for w in wanted_deg:
        k = int(np.argmin(np.abs(tors - w)))
        if k not in out:
            out.append(k)
    return out
