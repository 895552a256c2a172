"""Set one (Sec. IV-A) and the design condition of eq. (35), by computation.

The set-one line of leg i is parallel to n and passes through S_i, which lies on the circle of
radius l_i4 around the platform revolute centre d_i (in the platform plane); so the line lies on
a cylinder of radius l4 about the revolute axis. The three parallel lines are dependent (set-one
type II singularity) exactly when they are coplanar, i.e. when S_1, S_2, S_3 are collinear in
the platform plane. Such a configuration exists for some beta iff a straight line of the plane
meets all three circles (equivalently discs: a line meets a circle iff its distance to the
centre is at most the radius). A line with unit normal nu(psi) = (cos psi, sin psi) and offset c
meets the disc of radius rho around d_i iff |nu . d_i - c| <= rho; the best offset is the middle
of the projections, so such a line exists for the direction psi iff the half-width

    w(psi) = (max_i nu(psi) . d_i - min_i nu(psi) . d_i) / 2 <= rho.

The largest l4 for which *no* line meets all three cylinders is therefore
l4* = min over psi in [0, pi) of w(psi) (strict inequality l4 < l4* required), which
:func:`line_free_radius` finds by a dense scan of psi and golden-section refinement, and
:func:`line_free_radius_bisection` cross-checks by bisection on the radius with an exact
feasibility test (common tangents of pairs of discs). The paper's closed form for an equilateral platform is l4 < 3/4 R_p.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..geometry import RobotGeometry

_GOLDEN = (math.sqrt(5.0) - 1.0) / 2.0


def half_width(d_xy: np.ndarray, psi: np.ndarray) -> np.ndarray:
    """w(psi) (m) for the centres d_xy (3, 2) m and normal directions psi (...) rad."""
    psi = np.asarray(psi, dtype=float)
    nu = np.stack([np.cos(psi), np.sin(psi)], axis=-1)
    proj = nu @ np.asarray(d_xy, dtype=float).T  # (..., 3)
    return 0.5 * (proj.max(axis=-1) - proj.min(axis=-1))


def _golden_min(fun, lo: np.ndarray, hi: np.ndarray, iters: int = 200) -> np.ndarray:
    """Vectorised golden-section minimisation of fun on the brackets [lo, hi]."""
    a, b = np.array(lo, dtype=float), np.array(hi, dtype=float)
    x1 = b - _GOLDEN * (b - a)
    x2 = a + _GOLDEN * (b - a)
    f1, f2 = fun(x1), fun(x2)
    for _ in range(iters):
        left = f1 <= f2
        b = np.where(left, x2, b)
        a = np.where(left, a, x1)
        x2n = np.where(left, x1, a + _GOLDEN * (b - a))
        x1n = np.where(left, b - _GOLDEN * (b - a), x2)
        f1n = np.where(left, fun(x1n), f2)
        f2n = np.where(left, f1, fun(x2n))
        x1, x2, f1, f2 = x1n, x2n, f1n, f2n
        if np.all(b - a < 1e-15):
            break
    return 0.5 * (a + b)


@dataclass(frozen=True)
class LineFreeRadius:
    """Result of :func:`line_free_radius`: l4* (m), the critical line (normal angle psi rad,
    offset c m: the line {x : nu(psi) . x = c} in the platform frame) and the scan size."""

    radius: float
    psi: float
    offset: float
    n_directions: int


def line_free_radius(d_xy: np.ndarray, n_directions: int = 3600) -> LineFreeRadius:
    """Largest radius rho such that no straight line meets all three discs of radius rho around
    d_xy (3, 2) m: min over line directions of the half-width w(psi) (module docstring).

    Scans ``n_directions`` normals in [0, pi), then refines every local minimum of the scan by
    golden section inside its two neighbouring scan intervals.
    """
    d_xy = np.asarray(d_xy, dtype=float)
    psi = np.linspace(0.0, np.pi, n_directions, endpoint=False)
    w = half_width(d_xy, psi)
    step = np.pi / n_directions
    local = (w <= np.roll(w, 1)) & (w <= np.roll(w, -1))
    cand = psi[local]
    refined = _golden_min(lambda x: half_width(d_xy, x), cand - step, cand + step)
    wr = half_width(d_xy, refined)
    k = int(np.argmin(wr))
    best_psi = float(refined[k] % np.pi)
    nu = np.array([math.cos(best_psi), math.sin(best_psi)])
    proj = d_xy @ nu
    return LineFreeRadius(
        radius=float(wr[k]), psi=best_psi, offset=float(0.5 * (proj.max() + proj.min())), n_directions=n_directions
    )


def line_meets_all_discs(d_xy: np.ndarray, radius: float, slack: float = 1e-12) -> bool:
    """True if some straight line meets the three discs of ``radius`` (m) around d_xy (3, 2) m.

    Exact test by common tangents: if a common transversal exists, one can be moved (translated,
    then turned about a touching point) until it is tangent to two of the discs while still
    meeting the third. So it suffices to test the (up to four) common tangents of each pair of
    equal discs: the two outer ones parallel to the centre segment at offset +-radius, and the
    two inner ones through the segment's midpoint when the discs are disjoint.
    """
    d_xy = np.asarray(d_xy, dtype=float)
    rho = float(radius)
    for a, b, c in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):
        A, B, C = d_xy[a], d_xy[b], d_xy[c]
        ab = B - A
        L = float(np.hypot(*ab))
        t = ab / L
        nrm = np.array([-t[1], t[0]])
        lines = [(nrm, float(nrm @ A) + s * rho) for s in (1.0, -1.0)]  # outer tangents
        if L >= 2.0 * rho:  # inner tangents through the midpoint M
            M = 0.5 * (A + B)
            g = math.asin(min(1.0, 2.0 * rho / L))
            for s in (1.0, -1.0):
                u = math.cos(s * g) * t + math.sin(s * g) * nrm
                nu = np.array([-u[1], u[0]])
                lines.append((nu, float(nu @ M)))
        for nu, off in lines:
            if abs(float(nu @ C) - off) <= rho + slack:
                return True
    return False


def line_free_radius_bisection(d_xy: np.ndarray, tol: float = 1e-12) -> float:
    """l4* (m) by bisection on the radius with the exact common-tangent feasibility test
    :func:`line_meets_all_discs` (no direction scan: an independent check of
    :func:`line_free_radius`)."""
    d_xy = np.asarray(d_xy, dtype=float)
    lo = 0.0
    # every line through the centroid meets all discs of radius max |d_i - centroid|
    hi = float(np.max(np.linalg.norm(d_xy - d_xy.mean(axis=0), axis=1)))
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if line_meets_all_discs(d_xy, mid, slack=0.0):
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def collinear_betas(geom: RobotGeometry, l4: float | None = None, n_directions: int = 3600,
                    choice: tuple[int, int, int] = (0, 0, 0)) -> np.ndarray | None:
    """Redundant angles beta (3,) rad placing S_1, S_2, S_3 on one straight line (a set-one
    singular configuration), for link length l4 (m, default the geometry's), or None if no line
    meets the three circles (l4 < l4*). Uses the critical line of :func:`line_free_radius`, whose
    distance to every d_i is at most l4*; ``choice`` picks one of the two intersections per leg.
    """
    l4 = geom.l4 if l4 is None else float(l4)
    d_xy = geom.d[:, :2]
    res = line_free_radius(d_xy, n_directions)
    if res.radius > l4:
        return None
    nu = np.array([math.cos(res.psi), math.sin(res.psi)])
    tangent = np.array([-nu[1], nu[0]])
    beta = np.zeros(3)
    for i in range(3):
        foot = d_xy[i] + (res.offset - d_xy[i] @ nu) * nu
        dist = abs(res.offset - d_xy[i] @ nu)
        half_chord = math.sqrt(max(l4 * l4 - dist * dist, 0.0))
        S = foot + (half_chord if choice[i] == 0 else -half_chord) * tangent
        v = S - d_xy[i]
        beta[i] = math.atan2(v[1], v[0]) - geom.phi[i]
    return (beta + np.pi) % (2 * np.pi) - np.pi


def design_condition(geom: RobotGeometry, n_directions: int = 3600) -> dict:
    """Eq. (35) for a geometry: the computed bound l4* against the paper's 3/4 R_p, in SI."""
    d_xy = geom.d[:, :2]
    res = line_free_radius(d_xy, n_directions)
    bis = line_free_radius_bisection(d_xy)
    paper = 0.75 * geom.R_p
    return {
        "R_p_m": geom.R_p,
        "l4_m": geom.l4,
        "l4_bound_m": res.radius,
        "l4_bound_bisection_m": bis,
        "l4_bound_over_R_p": res.radius / geom.R_p,
        "paper_bound_m": paper,
        "bound_minus_paper_m": res.radius - paper,
        "critical_line_normal_rad": float(res.psi),
        "critical_line_offset_m": res.offset,
        "satisfied": bool(geom.l4 < res.radius),
        "margin_m": res.radius - geom.l4,
        "n_directions": n_directions,
    }
