"""The identification model: per-leg IK residuals of measured poses (inverse, implicit-loop
calibration of a parallel robot).

For pose k the measurement gives the marker point y_k (and, for 6-D measurements, the
orientation); the setup (:class:`~.measurements.Setup`) turns it into the platform pose
p_k = R_M^T (y_k - t_M) - Q_k m, Q_k = R_M^T Q_meas R_K^T (positions only: Q_k is unknown, three
nuisance angles per pose). The redundant angles beta_k are never measured (three nuisance angles
per pose). The library's closed-form IK (eq. 36, Appendix B) with the per-leg geometry of the
deviation vector (:mod:`.sets`) gives the nine joint angles; the residual is the predicted
encoder reading (joint angle + encoder zero) minus the one read (rad). Leg i's three residuals
depend on leg i's parameters only (and on the setup and the pose): the Jacobian's sparsity says
so to the solver.

Frame convention: the base frame is fixed by F_1, the y and z of F_2 and the z of F_3 (six
entries of F_offset held at zero), the platform frame in the same way by d_1, the y of d_2 and
the z' of every d_i (three entries of d_offset and the three of d_offset_z: the platform plane is
the plane of the three revolute centres): without it a rigid motion of the base or of the
platform frame would be indistinguishable from a change of the measurement frame or of the
marker.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..geometry import RobotGeometry, rotation_vector_matrix
from ..kinematics.inverse import solve_batch
from ..orientation import wrap_angle
from ..parameters import RobotParameters
from . import sets
from .measurements import SETUP_NAMES, Measurements, Setup

#: entries of the deviation vector held at zero: they define the base and platform frames
FRAME_FIXED = ("leg1.F_offset.x", "leg1.F_offset.y", "leg1.F_offset.z", "leg2.F_offset.y", "leg2.F_offset.z",
               "leg3.F_offset.z", "leg1.d_offset.x", "leg1.d_offset.y", "leg2.d_offset.y",
               "leg1.d_offset_z", "leg2.d_offset_z", "leg3.d_offset_z")
UNREACHABLE_RESIDUAL = 1.0  # rad, the residual of a leg the IK cannot close (keeps the solver finite)


def random_truth(rng: np.random.Generator) -> np.ndarray:
    """A simulated "built robot": :func:`sets.random_deviation` (about +-1 mm, +-0.5 deg on axes,
    +-2 deg on encoder zeros) with the frame-defining entries (:data:`FRAME_FIXED`) at zero, the
    deviation vector (sets.SIZE,) SI that ``calibrate simulate`` draws."""
    dev = sets.random_deviation(rng)
    names = sets.names()
    dev[[names.index(n) for n in FRAME_FIXED]] = 0.0
    return dev


def typical_scale(names: list[str]) -> np.ndarray:
    """The size of a typical error of each named parameter (m or rad): 1 mm, 0.01 rad."""
    out = []
    for n in names:
        unit = "rad" if (".r." in n or "tilt" in n or n.startswith("encoder_zero")) else "m"
        out.append(1e-2 if unit == "rad" else 1e-3)
    return np.array(out)


def unit_name(name: str) -> str:
    """The name with its SI unit suffix, for JSON keys: ``leg1.F_offset.x_m``, ``frame.r.z_rad``."""
    return f"{name}_{'rad' if typical_scale([name])[0] == 1e-2 else 'm'}"


@dataclass
class IdentificationModel:
    """The residual function of N measured poses for a nominal parameter set.

    The unknowns are ``x = [robot (free entries of the deviation vector), setup (12 or 9 without
    orientations: no marker rotation), beta (3N), orientation rotation vectors (3N, positions
    only)]``; ``free`` selects the robot entries that are estimated (the others stay at their
    value in ``base_deviation``)."""

    params: RobotParameters
    meas: Measurements
    free: np.ndarray  # (sets.SIZE,) bool
    base_deviation: np.ndarray  # (sets.SIZE,)

    def __post_init__(self):
        self.n = len(self.meas)
        self.orient = self.meas.has_orientation
        self.n_setup = 12 if self.orient else 9
        self.n_robot = int(np.count_nonzero(self.free))
        self.n_nuisance = 3 * self.n * (1 if self.orient else 2)

    # ------------------------------------------------------------------ packing
    @property
    def size(self) -> int:
        """Length of x."""
        return self.n_robot + self.n_setup + self.n_nuisance

    def parameter_names(self) -> list[str]:
        """Names of the robot and setup entries of x (nuisances excluded)."""
        rob = [n for n, f in zip(sets.names(), self.free, strict=True) if f]
        return rob + list(SETUP_NAMES[:self.n_setup])

    def split(self, x: np.ndarray):
        """(deviation (SIZE,), setup, beta (N, 3), rotation vectors (N, 3) or None)."""
        dev = self.base_deviation.copy()
        dev[self.free] = x[:self.n_robot]
        o = self.n_robot
        s = np.zeros(12)
        s[:self.n_setup] = x[o:o + self.n_setup]
        o += self.n_setup
        beta = x[o:o + 3 * self.n].reshape(self.n, 3)
        o += 3 * self.n
        rv = None if self.orient else x[o:o + 3 * self.n].reshape(self.n, 3)
        return dev, Setup(s), beta, rv

    def pack(self, dev, setup: Setup, beta, rv=None) -> np.ndarray:
        """x of its parts (inverse of :meth:`split`)."""
        parts = [np.asarray(dev)[self.free], setup.vector[:self.n_setup], np.ravel(beta)]
        if not self.orient:
            parts.append(np.ravel(rv))
        return np.concatenate(parts)

    def geometry(self, dev) -> RobotGeometry:
        """The per-leg geometry of a deviation vector."""
        return RobotGeometry.from_parameters(sets.with_per_leg(self.params, dev))

    def poses(self, setup: Setup, rv=None):
        """(p (N, 3), Q (N, 3, 3)) of the measurements under ``setup``."""
        if self.orient:
            Q = np.swapaxes(setup.R_M, -1, -2) @ self.meas.orientations @ setup.R_K.T
        else:
            Q = rotation_vector_matrix(rv)
        w = (self.meas.points - setup.t_M) @ setup.R_M
        p = w - np.einsum("nij,j->ni", Q, setup.marker)
        return p, Q

    # ------------------------------------------------------------------ residuals
    def residuals(self, x: np.ndarray) -> np.ndarray:
        """(9N,) predicted minus read encoder readings (rad), pose-major, leg, joint."""
        dev, setup, beta, rv = self.split(x)
        geom = self.geometry(dev)
        p, Q = self.poses(setup, rv)
        ik = solve_batch(geom, p, Q, beta)
        r = wrap_angle(geom.readings(ik.actuated) - self.meas.readings).reshape(self.n, 3, 3)
        r = np.where((ik.status != 0)[..., None], UNREACHABLE_RESIDUAL, r)
        return r.ravel()

    def sparsity(self) -> np.ndarray:
        """(9N, size) bool: which unknown each residual depends on."""
        names = [n for n, f in zip(sets.names(), self.free, strict=True) if f]
        S = np.zeros((9 * self.n, self.size), dtype=bool)
        rows = np.arange(9 * self.n).reshape(self.n, 3, 3)
        for c, n in enumerate(names):
            if n.startswith("encoder_zero"):
                i, j = int(n[-2]) - 1, int(n[-1]) - 1
                S[rows[:, i, j], c] = True
            else:
                i = int(n[3]) - 1
                S[rows[:, i, :].ravel(), c] = True
        S[:, self.n_robot:self.n_robot + self.n_setup] = True
        o = self.n_robot + self.n_setup
        for k in range(self.n):
            for i in range(3):
                S[rows[k, i], o + 3 * k + i] = True
            if not self.orient:
                S[rows[k].ravel(), o + 3 * self.n + 3 * k:o + 3 * self.n + 3 * k + 3] = True
        return S

    def x_scale(self) -> np.ndarray:
        """The typical size of each unknown (m or rad), for the solver's scaling."""
        return np.concatenate([typical_scale(self.parameter_names()), np.full(self.n_nuisance, 1e-2)])

    def jacobian(self, x: np.ndarray, step: float = 1e-7) -> np.ndarray:
        """(9N, size) central-difference Jacobian, the columns grouped by :meth:`sparsity`
        (columns that share no residual are perturbed together)."""
        if getattr(self, "_groups", None) is None:
            self._S = self.sparsity()
            self._groups = _colour(self._S)
        S, groups = self._S, self._groups
        scale = self.x_scale()
        J = np.zeros(S.shape)
        for g in range(groups.max() + 1):
            cols = np.flatnonzero(groups == g)
            h = step * scale[cols]
            xp, xm = x.copy(), x.copy()
            xp[cols] += h
            xm[cols] -= h
            d = (self.residuals(xp) - self.residuals(xm))
            for c, hc in zip(cols, h, strict=True):
                rows = S[:, c]
                J[rows, c] = d[rows] / (2 * hc)
        return J


def _colour(S: np.ndarray) -> np.ndarray:
    """Greedy column grouping: columns in one group share no row of S."""
    groups = np.full(S.shape[1], -1)
    used: list[np.ndarray] = []
    for c in range(S.shape[1]):
        for g, rows in enumerate(used):
            if not np.any(rows & S[:, c]):
                groups[c] = g
                used[g] = rows | S[:, c]
                break
        else:
            groups[c] = len(used)
            used.append(S[:, c].copy())
    return groups


def reduced_jacobian(model: IdentificationModel, J: np.ndarray) -> np.ndarray:
    """The Jacobian of the robot and setup unknowns with the nuisance angles eliminated
    (projected out), columns scaled by their typical size: what identifiability depends on."""
    m = model.n_robot + model.n_setup
    Jp = J[:, :m] * model.x_scale()[:m]
    Jn = J[:, m:]
    coef, *_ = np.linalg.lstsq(Jn, Jp, rcond=None)
    return Jp - Jn @ coef


@dataclass(frozen=True)
class Identifiability:
    """Singular values of the scaled reduced Jacobian, the rank, and which named unknowns are
    identifiable (QR with column pivoting) and which are not (fixed at nominal)."""

    singular_values: np.ndarray
    rank: int
    identifiable: list[str]
    unidentifiable: list[str]
    condition_number: float
    combinations: list[str]  # the null directions, each as its largest components


def identifiability(names: list[str], Jr: np.ndarray, rcond: float = 1e-4) -> Identifiability:
    """Rank by the singular values (relative threshold ``rcond``), then the pivoted QR names the
    columns that span the identifiable space; the rest are unidentifiable given them."""
    import scipy.linalg

    s = np.linalg.svd(Jr, compute_uv=False)
    rank = int(np.count_nonzero(s > rcond * s[0]))
    _, _, piv = scipy.linalg.qr(Jr, mode="economic", pivoting=True)
    good = sorted(piv[:rank])
    bad = sorted(piv[rank:])
    _, _, Vt = np.linalg.svd(Jr)
    combos = []
    for v in Vt[rank:]:
        top = np.argsort(-np.abs(v))[:4]
        top = [t for t in top if abs(v[t]) > 0.1]
        combos.append(" + ".join(f"{v[t]:+.2f} {names[t]}" for t in top))
    return Identifiability(singular_values=s, rank=rank, identifiable=[names[i] for i in good],
                           unidentifiable=[names[i] for i in bad],
                           condition_number=float(s[0] / s[rank - 1]), combinations=combos)
