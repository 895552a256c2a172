"""Set two in the space of the redundant angles (Sec. IV-B, Sec. VIII, Fig. 7, eq. 39).

The set-two line of leg i passes through S_i along s_i4, i.e. through the platform revolute
centre d_i with direction angle t_i = phi_i + beta_i in the platform plane. In planar Plücker
coordinates about O' it is the row (cos t_i, sin t_i, R_p sin beta_i); the three lines are
dependent (concurrent or parallel) iff

    f(beta) = det [cos t_i, sin t_i, sin beta_i]_{i=1..3} = 0            (R_p scales out).

f depends on beta only: neither the platform pose nor l4 enters (checked numerically against
the full J of eq. 31 by :func:`pose_independence`). Row i is cos(beta_i) v_1 + sin(beta_i) v_2,
so along each beta_i the determinant is a first harmonic a cos beta_i + c sin beta_i, with
a = f(beta_i = 0), c = f(beta_i = pi/2): for fixed other angles the locus has exactly one point
beta_i = atan2(-a, c) mod pi in [0, pi), unless a = c = 0, where the whole beta_i line is
singular (the two other lines coincide, or they meet at d_i, which every line of leg i passes
through). The locus is pi-periodic in each beta_i (beta_i and beta_i + pi give the same line), so
[0, pi]^3 holds all of it. :func:`locus_points` samples it through the three "graph"
parametrisations (solve for beta_1, beta_2 or beta_3), which together cover every point, the
degenerate lines of one parametrisation being regular points of another.

The largest symmetric singularity-free box [c - a, c + a]^3 (c = 90 deg) is the open box whose
half-width a* is the smallest Chebyshev distance max_i |beta_i - c| from c to the locus:
:func:`symmetric_free_box` minimises that distance over the locus samples and refines every
near-minimal sample by shrinking local grids; the locus points at distance a* are where the
closed box touches it. :func:`largest_free_box_grid` searches all axis-aligned boxes of grid
cells for the largest free volume (the general box, at the grid resolution).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..geometry import LEG_AZIMUTHS, REFERENCE_POSITION, RobotGeometry
from ..orientation import quaternion_to_rotation
from .measures import platform_measures, set_two_det, set_two_from_beta

CENTER = math.pi / 2


# --------------------------------------------------------------------------- the locus
def _with_axis(u: np.ndarray, v: np.ndarray, x: np.ndarray | float, axis: int) -> np.ndarray:
    """beta (..., 3) with beta[axis] = x and the two other angles (in order) u, v."""
    u, v = np.broadcast_arrays(np.asarray(u, float), np.asarray(v, float))
    x = np.broadcast_to(np.asarray(x, float), u.shape)
    cols = [u, v]
    cols.insert(axis, x)
    return np.stack(cols, axis=-1)


def graph_root(u: np.ndarray, v: np.ndarray, axis: int, phi: np.ndarray = LEG_AZIMUTHS,
               degenerate_tol: float = 1e-9) -> tuple[np.ndarray, np.ndarray]:
    """The locus point beta[axis] in [0, pi) for the other two angles (u, v) (rad, any shape).

    Returns (root, regular); ``regular`` is False where a = c = 0 (to ``degenerate_tol``), i.e.
    where every value of beta[axis] is singular.
    """
    a = set_two_det(_with_axis(u, v, 0.0, axis), phi)
    c = set_two_det(_with_axis(u, v, math.pi / 2, axis), phi)
    root = np.mod(np.arctan2(-a, c), math.pi)
    return root, np.hypot(a, c) > degenerate_tol


def locus_points(n: int = 181, phi: np.ndarray = LEG_AZIMUTHS) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Samples of the set-two locus in [0, pi]^3 through the three graph parametrisations on an
    n x n grid of the two other angles. Returns (points (K, 3) rad, solved axis (K,), (u, v) (K, 2))."""
    g = np.linspace(0.0, math.pi, n)
    U, V = np.meshgrid(g, g, indexing="ij")
    pts, axes, uv = [], [], []
    for axis in range(3):
        root, ok = graph_root(U, V, axis, phi)
        P = _with_axis(U, V, root, axis)[ok]
        pts.append(P)
        axes.append(np.full(len(P), axis))
        uv.append(np.stack([U[ok], V[ok]], axis=-1))
    return np.concatenate(pts), np.concatenate(axes), np.concatenate(uv)


def chebyshev(points: np.ndarray, center: float = CENTER) -> np.ndarray:
    """max_i |beta_i - center| (rad) of points (..., 3)."""
    return np.max(np.abs(np.asarray(points) - center), axis=-1)


# --------------------------------------------------------------------------- symmetric box
@dataclass(frozen=True)
class TouchSet:
    """Locus points at distance a* from the centre, grouped by which coordinates sit on the box
    bounds: ``bounds`` maps coordinate index -> 'low' | 'high'; ``free`` gives, for each other
    coordinate, the [min, max] (deg) over the touching samples of the group."""

    bounds: dict[int, str]
    free: dict[int, tuple[float, float]]
    count: int

    def label(self) -> str:
        """A one-line description of where the locus touches the box (deg)."""
        parts = []
        for k in range(3):
            if k in self.bounds:
                parts.append(f"beta{k + 1} = {self.bounds[k]}")
            else:
                lo, hi = self.free[k]
                parts.append(f"beta{k + 1} in [{lo:.3f}, {hi:.3f}] deg")
        return ", ".join(parts)


@dataclass(frozen=True)
class SymmetricBox:
    """Largest symmetric singularity-free box (open): (center - a, center + a)^3, rad."""

    center: float
    half_width: float
    grid_half_width: float  # before refinement (rad)
    touching_points: np.ndarray  # (K, 3) rad, refined locus points at distance a*
    touch_sets: list[TouchSet]
    n_grid: int
    inside_min_measure: float  # min set-two measure on a grid of the box shrunk by shrink_deg
    inside_sign_constant: bool
    closed_box_min_measure: float  # min |measure| at the touching points (~ 0)
    shrink_deg: float
    check_n: int

    @property
    def low(self) -> float:
        """Lower bound (rad) of the open free box (pi/2 - half width)."""
        return self.center - self.half_width

    @property
    def high(self) -> float:
        """Upper bound (rad) of the open free box (pi/2 + half width)."""
        return self.center + self.half_width


def _refine(axis: np.ndarray, uv: np.ndarray, h0: float, center: float, phi, iters: int = 40,
            m: int = 7, shrink: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    """Minimise the Chebyshev distance along each sample's own parametrisation by shrinking
    m x m grids (vectorised over samples). Returns (points (K, 3), distance (K,))."""
    uv = uv.copy()
    h = h0
    offs = np.linspace(-1.0, 1.0, m)
    du, dv = np.meshgrid(offs, offs, indexing="ij")
    du, dv = du.ravel(), dv.ravel()
    K = len(uv)
    best_d = np.full(K, np.inf)
    for _ in range(iters):
        U = np.clip(uv[:, :1] + h * du, 0.0, math.pi)
        V = np.clip(uv[:, 1:] + h * dv, 0.0, math.pi)
        D = np.full(U.shape, np.inf)
        P_all = np.zeros(U.shape + (3,))
        for ax in range(3):
            sel = axis == ax
            if not np.any(sel):
                continue
            root, ok = graph_root(U[sel], V[sel], ax, phi)
            P = _with_axis(U[sel], V[sel], root, ax)
            P_all[sel] = P
            D[sel] = np.where(ok, chebyshev(P, center), np.inf)
        k = np.argmin(D, axis=1)
        rows = np.arange(K)
        better = D[rows, k] <= best_d
        uv[better, 0] = U[rows, k][better]
        uv[better, 1] = V[rows, k][better]
        best_d = np.where(better, D[rows, k], best_d)
        h *= shrink
    pts = np.zeros((K, 3))
    for ax in range(3):
        sel = axis == ax
        root, _ = graph_root(uv[sel, 0], uv[sel, 1], ax, phi)
        pts[sel] = _with_axis(uv[sel, 0], uv[sel, 1], root, ax)
    return pts, chebyshev(pts, center)


def _touch_sets(points: np.ndarray, a: float, center: float, tol: float) -> list[TouchSet]:
    groups: dict[tuple, list[np.ndarray]] = {}
    for P in points:
        sig = []
        for k in range(3):
            if P[k] - center <= -a + tol:
                sig.append((k, "low"))
            elif P[k] - center >= a - tol:
                sig.append((k, "high"))
        groups.setdefault(tuple(sig), []).append(P)
    out = []
    for sig in sorted(groups):
        G = np.array(groups[sig])
        bounds = dict(sig)
        free = {k: (float(np.degrees(G[:, k].min())), float(np.degrees(G[:, k].max()))) for k in range(3) if k not in bounds}
        out.append(TouchSet(bounds=bounds, free=free, count=len(G)))
    return out


def box_grid_check(low: float, high: float, n: int = 61, phi=LEG_AZIMUTHS) -> tuple[float, bool]:
    """(min set-two measure, sign of f constant) on an n^3 grid of the closed box [low, high]^3 (rad)."""
    g = np.linspace(low, high, n)
    B = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1)
    s = set_two_from_beta(B, phi=phi, signed=True)
    return float(np.abs(s).min()), bool(np.all(s > 0) or np.all(s < 0))


def box_edges_and_corners(low: float, high: float, n: int = 181, phi=LEG_AZIMUTHS,
                          tol: float = 1e-9) -> tuple[list[dict], list[dict]]:
    """Set-two measure along the 12 edges (n samples each) and at the 8 corners of the closed
    box [low, high]^3 (rad). An edge/corner is 'singular' when its largest/its measure is < tol."""
    lo_hi = (low, high)
    edges, corners = [], []
    s = np.linspace(low, high, n)
    for free in range(3):
        fixed = [k for k in range(3) if k != free]
        for a in (0, 1):
            for b in (0, 1):
                B = np.empty((n, 3))
                B[:, free] = s
                B[:, fixed[0]] = lo_hi[a]
                B[:, fixed[1]] = lo_hi[b]
                m = set_two_from_beta(B, phi=phi)
                edges.append({
                    "fixed_rad": {f"beta{fixed[0] + 1}": float(lo_hi[a]), f"beta{fixed[1] + 1}": float(lo_hi[b])},
                    "free": f"beta{free + 1}",
                    "max_measure": float(m.max()),
                    "min_measure": float(m.min()),
                    "singular_along_whole_edge": bool(m.max() < tol),
                })
    for c in range(8):
        beta = np.array([lo_hi[(c >> 2) & 1], lo_hi[(c >> 1) & 1], lo_hi[c & 1]])
        m = float(set_two_from_beta(beta, phi=phi))
        corners.append({"beta_rad": beta.tolist(), "measure": m, "singular": bool(m < tol)})
    return edges, corners


def symmetric_free_box(n: int = 181, center: float = CENTER, phi=LEG_AZIMUTHS, refine_iters: int = 32,
                       candidate_steps: float = 3.0, max_candidates: int = 1500, touch_tol: float = 1e-7,
                       check_n: int = 61, shrink_deg: float = 0.25) -> SymmetricBox:
    """Largest symmetric box (center - a*, center + a*)^3 free of set-two singularities (rad).

    a* = min over the locus of max_i |beta_i - center|: grid of n x n samples per
    parametrisation, then every sample within ``candidate_steps`` grid steps of the grid minimum
    is refined (:func:`_refine`; at most ``max_candidates``, thinned evenly in sample order,
    always keeping the grid minimiser). The touching points are the refined samples within
    ``touch_tol`` (rad) of a*. The result is checked on a check_n^3 grid of the box shrunk by
    ``shrink_deg`` (no sign change of f, positive minimum measure).
    """
    pts, axis, uv = locus_points(n, phi)
    D = chebyshev(pts, center)
    step = math.pi / (n - 1)
    d0 = float(D.min())
    cand = np.flatnonzero(D <= d0 + candidate_steps * step)
    if len(cand) > max_candidates:
        keep = cand[np.linspace(0, len(cand) - 1, max_candidates).round().astype(int)]
        cand = np.union1d(keep, [int(np.argmin(D))])
    rp, rd = _refine(axis[cand], uv[cand], step, center, phi, iters=refine_iters)
    a = float(min(rd.min(), d0))
    touch = rp[rd <= a + touch_tol]
    # de-duplicate (samples of different parametrisations converge to the same points)
    key = np.round(touch / 1e-6).astype(np.int64)
    _, first = np.unique(key, axis=0, return_index=True)
    touch = touch[np.sort(first)]
    order = np.lexsort(touch.T[::-1])
    touch = touch[order]
    shrink = math.radians(shrink_deg)
    inside_min, constant = box_grid_check(center - a + shrink, center + a - shrink, check_n, phi)
    closed_min = float(np.abs(set_two_from_beta(touch, phi=phi)).max()) if len(touch) else float("inf")
    return SymmetricBox(
        center=center,
        half_width=a,
        grid_half_width=d0,
        touching_points=touch,
        touch_sets=_touch_sets(touch, a, center, 1e-6),
        n_grid=n,
        inside_min_measure=inside_min,
        inside_sign_constant=constant,
        closed_box_min_measure=closed_min,
        shrink_deg=shrink_deg,
        check_n=check_n,
    )


# --------------------------------------------------------------------------- general box
def singular_cells(n_cells: int, phi=LEG_AZIMUTHS, zero_tol: float = 1e-12) -> np.ndarray:
    """(n, n, n) bool: grid cells of [0, pi]^3 whose 8 corner values of f take both strict signs
    (a corner value within ``zero_tol`` of 0 counts as neither), i.e. cells the locus crosses."""
    g = np.linspace(0.0, math.pi, n_cells + 1)
    F = set_two_det(np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1), phi)
    pos, neg = F > zero_tol, F < -zero_tol

    def any8(a):
        out = np.zeros((n_cells,) * 3, bool)
        for i in (0, 1):
            for j in (0, 1):
                for k in (0, 1):
                    out |= a[i : i + n_cells, j : j + n_cells, k : k + n_cells]
        return out

    return any8(pos) & any8(neg)


@dataclass(frozen=True)
class GridBox:
    """Largest free axis-aligned box of grid cells: bounds (3, 2) deg, volume (deg^3), all ties."""

    bounds_deg: np.ndarray
    volume_deg3: float
    ties: list[np.ndarray] = field(default_factory=list)
    cell_deg: float = 0.0
    periodic: bool = False


def largest_free_box_grid(n_cells: int = 60, periodic: bool = False, phi=LEG_AZIMUTHS,
                          progress=None) -> GridBox:
    """Largest-volume box made of grid cells of [0, pi]^3 that no locus sheet crosses.

    For every range of beta_1 cells the crossing cells are OR-reduced to a (beta_2, beta_3)
    mask, and the largest empty rectangle of that mask is found by the histogram method
    (vectorised over the rectangle's first column). ``periodic``: boxes may wrap around
    beta_i = pi (the locus is pi-periodic), with sides of at most pi. ``progress``: optional
    callable wrapping the outer iterable (e.g. tqdm).
    """
    sing = singular_cells(n_cells, phi)
    M = n_cells
    if periodic:
        sing = np.tile(sing, (2, 2, 2))
    W = sing.shape[1]
    best_vol = 0
    ties: list[tuple] = []
    outer = range(M)
    if progress is not None:
        outer = progress(outer)
    for lo in outer:
        acc = np.zeros((W, W), bool)
        for hi in range(lo, min(lo + M, sing.shape[0])):
            acc |= sing[hi]
            w = hi - lo + 1
            if w * M * M < best_vol:
                continue
            free = ~acc
            h = np.zeros((W, W), dtype=np.int64)
            run = np.zeros(W, dtype=np.int64)
            for j in range(W):
                run = np.where(free[j], np.minimum(run + 1, M), 0)
                h[j] = run
            k0_range = range(M) if periodic else range(W)
            for k0 in k0_range:
                cm = np.minimum.accumulate(h[:, k0 : k0 + M], axis=1)
                area = cm * np.arange(1, cm.shape[1] + 1)
                amax = int(area.max())
                vol = amax * w
                if vol < best_vol or vol == 0:
                    continue
                for j, dk in zip(*np.nonzero(area == amax)):
                    hh = int(cm[j, dk])
                    j0 = int(j) - hh + 1
                    shift = (j0 // M) * M if periodic else 0  # same box one period later
                    box = (lo, hi + 1, j0 - shift, int(j) + 1 - shift, k0, k0 + int(dk) + 1)
                    if vol > best_vol:
                        best_vol, ties = vol, []
                    if box not in ties:
                        ties.append(box)
    cell = 180.0 / M
    arr = [np.array([[b[0], b[1]], [b[2], b[3]], [b[4], b[5]]], dtype=float) * cell for b in sorted(ties)]
    return GridBox(bounds_deg=arr[0], volume_deg3=float(best_vol) * cell**3, ties=arr, cell_deg=cell, periodic=periodic)


# --------------------------------------------------------------------------- pose independence
def pose_independence(geom: RobotGeometry, betas: np.ndarray, poses: list[tuple[np.ndarray, np.ndarray]]) -> dict:
    """Set-two measure from the full J of eq. (31) at several poses vs. the beta-only formula.

    betas (K, 3) rad; poses: list of (p (3,) m, Q (3, 3)). For each pose S_i comes from eq. (36)
    and J from :func:`sixplusthree.kinematics.jacobians.platform_jacobian`; no leg IK is involved
    (set two only depends on the platform side). Returns the largest absolute deviation per pose
    and over all poses, and the largest deviation between poses.
    """
    betas = np.asarray(betas, dtype=float)
    ref = set_two_from_beta(betas, geom.R_p, phi=geom.phi)
    per_pose, vals = [], []
    for p, Q in poses:
        p = np.broadcast_to(np.asarray(p, float), betas.shape)
        Q = np.broadcast_to(np.asarray(Q, float), betas.shape[:-1] + (3, 3))
        _, r, _ = geom.platform_points(p, Q, betas)
        m = platform_measures(p, Q, geom.d, r, geom.R_p)["set_two"]
        vals.append(m)
        per_pose.append(float(np.max(np.abs(m - ref))))
    V = np.array(vals)
    return {
        "max_deviation_from_formula": float(max(per_pose)),
        "per_pose_deviation": per_pose,
        "max_deviation_between_poses": float(np.max(V.max(axis=0) - V.min(axis=0))),
        "n_betas": int(len(betas)),
        "n_poses": len(poses),
    }


def sample_poses(n: int = 5, seed: int = 0) -> list[tuple[np.ndarray, np.ndarray]]:
    """n platform poses: the reference position (0, 0, 0.35) m with Q = I, then random positions (m) and
    random rotations (unit quaternions), reproducible from ``seed``."""
    rng = np.random.default_rng(seed)
    poses = [(REFERENCE_POSITION.copy(), np.eye(3))]
    for _ in range(n - 1):
        p = rng.uniform([-0.2, -0.2, 0.1], [0.2, 0.2, 0.6])
        w, x, y, z = rng.normal(size=4)
        Q = quaternion_to_rotation([x, y, z, w])
        poses.append((p, Q))
    return poses


# --------------------------------------------------------------------------- all of Fig. 7
@dataclass(frozen=True)
class LocusResult:
    """The set-two locus of Fig. 7 (eq. 39): the signed measure on the beta grid (rad), the largest symmetric free
    box and its touching points, the optional largest grid box, and the pose-independence check."""
    n_grid: int
    beta_axis: np.ndarray  # (n,) rad
    measure: np.ndarray  # (n, n, n) signed set-two measure on the grid
    surface: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]  # B1, B2 (m, m), B3 root, regular
    box: SymmetricBox
    grid_box: GridBox | None
    independence: dict
    phi: np.ndarray = field(default_factory=lambda: LEG_AZIMUTHS.copy())

    def summary(self) -> dict:
        """JSON-ready headline numbers (SI: angles in rad, measures unitless), written as summary.json."""
        b = self.box
        edges, corners = box_edges_and_corners(b.low, b.high, phi=self.phi)
        out = {
            "free_box_rad": [float(b.low), float(b.high)],
            "free_box_open": True,
            "free_box_half_width_rad": float(b.half_width),
            "free_box_half_width_grid_rad": float(b.grid_half_width),
            "free_box_samples_per_axis": b.n_grid,
            "touching": [
                {
                    "description": t.label(),
                    "at_bounds": {f"beta{k + 1}": v for k, v in sorted(t.bounds.items())},
                    "free_range_rad": {f"beta{k + 1}": [math.radians(x) for x in v] for k, v in sorted(t.free.items())},
                    "n_samples": t.count,
                }
                for t in b.touch_sets
            ],
            "touching_points_rad": b.touching_points[:: max(1, len(b.touching_points) // 24)].round(8).tolist(),
            "n_touching_points": int(len(b.touching_points)),
            "max_measure_at_touching_points": b.closed_box_min_measure,
            "closed_box_edges": edges,
            "closed_box_singular_edges": [{"fixed_rad": e["fixed_rad"], "free": e["free"]} for e in edges if e["singular_along_whole_edge"]],
            "closed_box_corners": corners,
            "closed_box_singular_corners_rad": [c["beta_rad"] for c in corners if c["singular"]],
            "inside_check": {
                "box_rad": [b.low + math.radians(b.shrink_deg), b.high - math.radians(b.shrink_deg)],
                "grid_per_axis": b.check_n,
                "min_measure": b.inside_min_measure,
                "sign_constant": b.inside_sign_constant,
            },
            "paper_box_rad": [math.radians(30.0), math.radians(150.0)],
            "agrees_with_paper_eq39": bool(abs(math.degrees(b.low) - 30.0) < 1e-6 and abs(math.degrees(b.high) - 150.0) < 1e-6),
            "pose_independence": self.independence,
            "grid_n": self.n_grid,
            "measure_definition": "Hadamard ratio of the planar Pluecker rows (cos t_i, sin t_i, sin beta_i), t_i = phi_i + beta_i",
        }
        if self.grid_box is not None:
            gb = self.grid_box
            out["largest_grid_box_rad"] = np.radians(gb.bounds_deg).tolist()
            out["largest_grid_box_ties_rad"] = [np.radians(t).tolist() for t in gb.ties]
            out["largest_grid_box_cell_rad"] = math.radians(gb.cell_deg)
            out["largest_grid_box_volume_rad3"] = gb.volume_deg3 * math.radians(1.0) ** 3
        return out


def compute_locus(geom: RobotGeometry, n_grid: int = 61, n_box: int = 181, box_cells: int | None = 60,
                  n_poses: int = 5, progress=None) -> LocusResult:
    """Everything behind Fig. 7: the signed measure on an n_grid^3 grid of [0, pi]^3, the locus
    surface beta_3(beta_1, beta_2) on an n_grid^2 grid, the symmetric free box (n_box samples per
    axis), the general grid box (``box_cells`` cells per axis, None to skip) and the
    pose-independence check (n_poses poses, the n_grid^3 grid thinned to <= 20^3 betas)."""
    phi = geom.phi
    g = np.linspace(0.0, math.pi, n_grid)
    B = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1)
    measure = set_two_from_beta(B, phi=phi, signed=True)
    B1, B2 = np.meshgrid(g, g, indexing="ij")
    root, ok = graph_root(B1, B2, 2, phi)
    box = symmetric_free_box(n_box, phi=phi)
    grid_box = largest_free_box_grid(box_cells, phi=phi, progress=progress) if box_cells else None
    stride = max(1, int(math.ceil(n_grid / 20)))
    sub = B[::stride, ::stride, ::stride].reshape(-1, 3)
    independence = pose_independence(geom, sub, sample_poses(n_poses))
    return LocusResult(n_grid, g, measure, (B1, B2, root, ok), box, grid_box, independence, phi)


def locus_triangles(n: int = 61, phi=LEG_AZIMUTHS, min_normal: float = 0.55) -> np.ndarray:
    """Triangulated locus surface (T, 3, 3) rad for plotting: each graph parametrisation is
    triangulated on its n x n grid, and a triangle is kept where that parametrisation is well
    conditioned (the solved axis carries at least ``min_normal`` of the unit normal; some axis
    always carries >= 1/sqrt(3)), dropping triangles across the wrap beta = 0 / pi."""
    g = np.linspace(0.0, math.pi, n)
    U, V = np.meshgrid(g, g, indexing="ij")
    tris = []
    for axis in range(3):
        root, ok = graph_root(U, V, axis, phi)
        P = _with_axis(U, V, root, axis)
        a, b, c, d = P[:-1, :-1], P[1:, :-1], P[1:, 1:], P[:-1, 1:]
        oa, ob, oc, od = ok[:-1, :-1], ok[1:, :-1], ok[1:, 1:], ok[:-1, 1:]
        for T, o in ((np.stack([a, b, c], -2), oa & ob & oc), (np.stack([a, c, d], -2), oa & oc & od)):
            T = T.reshape(-1, 3, 3)
            o = o.reshape(-1)
            span = T[:, :, axis].max(axis=1) - T[:, :, axis].min(axis=1)
            nrm = np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0])
            nn = np.linalg.norm(nrm, axis=-1)
            good = o & (span < math.pi / 4) & (nn > 0)
            good &= np.abs(nrm[:, axis]) >= min_normal * np.where(nn > 0, nn, 1.0)
            tris.append(T[good])
    return np.concatenate(tris)
