"""Scale-free closeness to every singularity of Section IV, vectorised over batches.

Every measure is a number in [0, 1]: 0 exactly on the singularity, larger is farther. All are
*normalised determinants* (Hadamard ratios): for a square matrix A with rows a_k,

    h(A) = |det A| / prod_k ||a_k||,

which is invariant to the scaling of each row, is 1 only for orthogonal rows, and vanishes exactly
when the rows are linearly dependent. For k < 6 Plücker lines (rows of a k x 6 matrix A) we use
the Gram form h(A) = sqrt(det(A A^T)) / prod_k ||a_k||, the k-volume spanned by the normalised
lines (computed as the product of the singular values of the row-normalised A). A Plücker line (u; m) (direction u, moment m about the platform origin O', eq. 31) is made
dimensionless by dividing the moment by a length L; we use L = R_p (platform circumradius, m).

Leg measures (per leg i, Section IV, eqs. 10-13; Fig. 2 vectors from
:func:`sixplusthree.kinematics.jacobians.leg_vectors`):

* ``type_I_axis``  = |w_i11| / (l_i2 + l_i3), w_i11 = (r_i - s_i1)^T (e_i2 x e_i1) (eq. 12): the
  distance of S_i from the axis of the first actuator, over the largest reach of links i2, i3.
  Zero when S_i lies on that axis (type I, W_i singular).
* ``type_I_elbow`` = |s_i3^T (e_i2 x s_i2)| / (l_i2 l_i3) = |sin angle(s_i2, s_i3)| (W_i(2,2),
  eq. 11). Zero when s_i3 is orthogonal to e_i2 x s_i2 (links i2, i3 aligned).
* ``type_I_knee``  = |s_i5^T (e_i3 x s_i6)| / (l_i5 l_i6) = |sin angle(s_i6, s_i5)| (W_i(3,3),
  eq. 11). Zero when s_i5 is orthogonal to e_i3 x s_i6 (links i6, i5 aligned).
* ``type_II``      = h(J_i) = |sin angle(s_i3, s_i5)|, J_i of eq. (10) (its first row e_i2 is
  orthogonal to the other two). Zero when links i5 and i7 (s_i7 = -(l7/l3) s_i3) are aligned:
  type II singularity of the leg.

Platform measures (type II of the platform, det J = 0 with J of eq. 31, split as in Sec. IV):

* ``set_one`` = Gram ratio of the three lines along n through S_i (rows 2, 4, 6 of eq. 31,
  (n; c_i x n), eqs. 25, 33), moments over L. In the platform plane this is
  |det [1, c_iy/L, -c_ix/L]| / prod sqrt(1 + |c_i|^2/L^2) = 2 area(S_1 S_2 S_3) / L^2 / prod(...):
  zero when the three parallel lines are coplanar (S_1, S_2, S_3 collinear).
* ``set_two`` = Gram ratio of the three coplanar lines along s_i4 (rows 1, 3, 5 of eq. 31,
  (s_i4; (Q d_i) x s_i4), eq. 34), moments over L. Zero when the three lines are concurrent or
  parallel. In the platform frame the line of leg i passes through d_i with direction angle
  phi_i + beta_i, so set_two = |det [cos t_i, sin t_i, (R_p/L) sin beta_i]| /
  prod sqrt(1 + (R_p/L)^2 sin^2 beta_i), t_i = phi_i + beta_i (see :func:`set_two_from_beta`).
* ``det_J`` = h(J) of the full 6x6 J of eq. (31) with moments over L. Because the two sets are
  independent (eqs. 33-34), det_J = set_one * set_two; it is reported for information and is
  not a separate singularity type.

``nearest`` is the measure with the smallest value among the leg measures and the two sets
(det_J excluded); values within :data:`TIE_TOLERANCE` of the smallest count as ties, resolved
by the order of :func:`measure_names` (so that mathematically equal measures, e.g. type_I_elbow,
type_I_knee and type_II of the paper's parallelogram five-bar, which coincide, do not flip with
rounding). A configuration is ``singular`` when the smallest value is below a tolerance
(default :data:`DEFAULT_TOLERANCE`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import UnreachablePoseError
from ..geometry import LEG_AZIMUTHS, RobotGeometry
from ..kinematics.jacobians import leg_jacobians, leg_vectors, platform_jacobian
from ..kinematics.leg import DEFAULT_BRANCH, FIVEBAR_OPEN, OK, OUT_OF_REACH, REASONS, TYPE_I, leg_inverse

DEFAULT_TOLERANCE = 1e-6
TIE_TOLERANCE = 1e-12

LEG_TYPES = ("type_I_axis", "type_I_elbow", "type_I_knee", "type_II")
PLATFORM_TYPES = ("set_one", "set_two")
INFO_MEASURES = ("det_J",)

DESCRIPTIONS = {
    "type_I_axis": "leg type I: S_i on the axis of the first actuator (w_i11 = 0, eq. 12)",
    "type_I_elbow": "leg type I: s_i3 orthogonal to e_i2 x s_i2 (links i2 and i3 aligned, eq. 11)",
    "type_I_knee": "leg type I: s_i5 orthogonal to e_i3 x s_i6 (links i6 and i5 aligned, eq. 11)",
    "type_II": "leg type II: J_i singular, links i5 and i7 aligned (eq. 10)",
    "set_one": "platform type II, set one: the three lines along n are coplanar (eq. 33)",
    "set_two": "platform type II, set two: the three coplanar lines along s_i4 are concurrent or parallel (eq. 34)",
    "det_J": "platform type II: det J = 0 (eq. 31), the product of set one and set two",
}

#: leg statuses for which the leg configuration exists (TYPE_I: S_i on the first axis, singular
#: but assembled); OUT_OF_REACH and FIVEBAR_OPEN have no configuration.
ASSEMBLED_STATUSES = (OK, TYPE_I)


def assembled(status: np.ndarray) -> np.ndarray:
    """(...) True where every leg of (..., 3) IK status codes has a configuration."""
    return np.isin(status, ASSEMBLED_STATUSES).all(axis=-1)
UNREACHABLE_STATUSES = (OUT_OF_REACH, FIVEBAR_OPEN)


def measure_names() -> tuple[str, ...]:
    """Flat names of the primary measures, in a fixed order: leg1.type_I_axis, ..., platform.set_two."""
    return tuple(f"leg{i + 1}.{t}" for i in range(3) for t in LEG_TYPES) + tuple(
        f"platform.{t}" for t in PLATFORM_TYPES
    )


def all_measure_names() -> tuple[str, ...]:
    """Primary measures followed by the informational ones (platform.det_J)."""
    return measure_names() + tuple(f"platform.{t}" for t in INFO_MEASURES)


def describe(name: str) -> str:
    """Human description of a flat measure name such as ``leg2.type_II``."""
    head, _, t = name.partition(".")
    text = DESCRIPTIONS[t]
    return f"{text}, leg i = {head[3:]}" if head.startswith("leg") else text


def first_min_index(values: np.ndarray, tie: float = TIE_TOLERANCE) -> np.ndarray:
    """Index of the smallest entry along the last axis, the first one among entries within
    ``tie`` of the minimum (deterministic tie-breaking)."""
    values = np.asarray(values, dtype=float)
    return np.argmax(values <= values.min(axis=-1, keepdims=True) + tie, axis=-1)


# --------------------------------------------------------------------------- normalised dets
def hadamard_ratio(A: np.ndarray, signed: bool = False) -> np.ndarray:
    """det(A) / prod of row norms for square A (..., n, n); |.| unless ``signed``. In [-1, 1]."""
    A = np.asarray(A, dtype=float)
    norms = np.prod(np.linalg.norm(A, axis=-1), axis=-1)
    det = np.linalg.det(A)
    out = det / np.where(norms > 0, norms, 1.0)
    out = np.where(norms > 0, out, 0.0)
    return out if signed else np.abs(out)


def gram_ratio(A: np.ndarray) -> np.ndarray:
    """sqrt(det(A A^T)) / prod of row norms for A (..., k, m), k <= m. In [0, 1]."""
    A = np.asarray(A, dtype=float)
    norms = np.linalg.norm(A, axis=-1, keepdims=True)
    U = A / np.where(norms > 0, norms, 1.0)
    # sqrt(det(U U^T)) = product of the singular values of U; computed from the SVD, which
    # keeps the absolute error near machine precision at singular configurations (the square
    # root of a Gram determinant would amplify 1e-16 to 1e-8).
    sv = np.linalg.svd(U, compute_uv=False)
    return np.where(np.all(norms[..., 0] > 0, axis=-1), np.prod(sv, axis=-1), 0.0)


def scale_moments(J: np.ndarray, length: float) -> np.ndarray:
    """Plücker rows (u; m) (..., k, 6) -> (u; m / length): dimensionless lines."""
    J = np.array(J, dtype=float, copy=True)
    J[..., 3:] /= length
    return J


# --------------------------------------------------------------------------- legs
def leg_measures(geom: RobotGeometry, lv) -> dict[str, np.ndarray]:
    """The four leg measures (module docstring), each (..., 3) (batch, leg); lv: LegVectors."""
    Ji, Wi = leg_jacobians(geom, lv)
    w11, w22, w33 = Wi[..., 0, 0], Wi[..., 1, 1], Wi[..., 2, 2]  # eqs. (11), (12)
    return {
        "type_I_axis": np.abs(w11) / (geom.l2 + geom.l3),
        "type_I_elbow": np.abs(w22) / (geom.l2 * geom.l3),
        "type_I_knee": np.abs(w33) / (geom.l5 * geom.l6),
        "type_II": hadamard_ratio(Ji),
    }


# --------------------------------------------------------------------------- platform
def platform_measures(p: np.ndarray, Q: np.ndarray, d: np.ndarray, r: np.ndarray, length: float,
                      axes: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """set_one, set_two and det_J (each (...)) from the full J of eq. (31).

    p (..., 3) m, Q (..., 3, 3), d (3, 3) platform revolute centres in O' (m), r = S_i (..., 3, 3)
    m, ``length`` L (m) for the moments. The sets are read off the rows of J as the paper
    orders them (rows 1, 3, 5: lines along s_i4 = set two; rows 2, 4, 6: lines along n = set
    one), without using the block structure of eqs. (33)-(34), so that the split can be checked.
    ``axes`` (3, 3): the platform revolute axes in O' of a robot with tilted ones
    (``RobotGeometry.platform_axes``; None: z').
    """
    J = scale_moments(platform_jacobian(np.asarray(p, float), np.asarray(Q, float), d, np.asarray(r, float), axes),
                      length)
    return {
        "set_one": gram_ratio(J[..., 1::2, :]),
        "set_two": gram_ratio(J[..., 0::2, :]),
        "det_J": hadamard_ratio(J),
    }


def set_two_from_beta(beta: np.ndarray, R_p: float = 1.0, length: float | None = None,
                      phi: np.ndarray = LEG_AZIMUTHS, signed: bool = False) -> np.ndarray:
    """Set-two measure from the redundant angles alone (Fig. 7), (...) for beta (..., 3) rad.

    The set-two line of leg i lies in the platform plane, passes through d_i = R_p (cos phi_i,
    sin phi_i) and S_i, with direction angle t_i = phi_i + beta_i. Its planar Plücker
    coordinates about O' are (cos t_i, sin t_i, R_p sin beta_i / L); the measure is the
    Hadamard ratio of the 3x3 matrix of these rows (signed if asked). It does not depend on the
    platform pose nor on l4 (the line is the same wherever S_i sits on it).
    """
    beta = np.asarray(beta, dtype=float)
    L = R_p if length is None else length
    t = phi + beta
    A = np.stack([np.cos(t), np.sin(t), (R_p / L) * np.sin(beta)], axis=-1)
    return hadamard_ratio(A, signed=signed)


def set_two_det(beta: np.ndarray, phi: np.ndarray = LEG_AZIMUTHS) -> np.ndarray:
    """Unnormalised det [cos t_i, sin t_i, sin beta_i] (R_p = L = 1). Linear in (cos b_i, sin b_i)
    of each row i, so along each beta_i it is a first harmonic a cos b_i + c sin b_i."""
    beta = np.asarray(beta, dtype=float)
    t = phi + beta
    sb = np.sin(beta)
    t1, t2, t3 = t[..., 0], t[..., 1], t[..., 2]
    # cofactor expansion along the third column: sum_i sin(beta_i) sin(t_k - t_j), (i, j, k) cyclic
    return sb[..., 0] * np.sin(t3 - t2) + sb[..., 1] * np.sin(t1 - t3) + sb[..., 2] * np.sin(t2 - t1)


def set_one_from_beta(beta: np.ndarray, R_p: float, l4: float, length: float | None = None,
                      phi: np.ndarray = LEG_AZIMUTHS, signed: bool = False) -> np.ndarray:
    """Set-one measure from beta (..., 3) rad, R_p and l4 (m), in the platform plane.

    S_i = d_i + l4 (cos t_i, sin t_i) in O'; the line along n through S_i has planar
    coordinates (1, c_iy / L, -c_ix / L) with c_i = S_i (eq. 25); Hadamard ratio of the 3 rows.
    Zero iff S_1, S_2, S_3 are collinear. Like set two, it depends on beta only, not on the pose.
    """
    beta = np.asarray(beta, dtype=float)
    L = R_p if length is None else length
    t = phi + beta
    cx = R_p * np.cos(phi) + l4 * np.cos(t)
    cy = R_p * np.sin(phi) + l4 * np.sin(t)
    A = np.stack([np.ones_like(cx), cy / L, -cx / L], axis=-1)
    return hadamard_ratio(A, signed=signed)


# --------------------------------------------------------------------------- whole robot
@dataclass(frozen=True)
class SingularityMeasures:
    """All closeness measures of a batch of configurations (batch shape ``shape``).

    ``leg[t]`` (..., 3) and ``platform[t]`` (...) are plain arrays; values at poses where a leg
    has no configuration (``reachable`` False) are meaningless and are masked by :meth:`flat`.
    """

    leg: dict[str, np.ndarray]
    platform: dict[str, np.ndarray]
    status: np.ndarray  # (..., 3) leg IK status codes (kinematics.leg)

    @property
    def shape(self) -> tuple[int, ...]:
        """The batch shape of the measures."""
        return self.status.shape[:-1]

    @property
    def reachable(self) -> np.ndarray:
        """(...) True where every leg has a configuration (status OK or TYPE_I)."""
        return assembled(self.status)

    def stacked(self, include_info: bool = False) -> np.ndarray:
        """(..., n) values in the order of :func:`measure_names` (+ det_J if ``include_info``)."""
        cols = [self.leg[t][..., i] for i in range(3) for t in LEG_TYPES]
        cols += [self.platform[t] for t in PLATFORM_TYPES]
        if include_info:
            cols += [self.platform[t] for t in INFO_MEASURES]
        return np.stack(cols, axis=-1)

    def flat(self, include_info: bool = True) -> dict[str, np.ma.MaskedArray]:
        """Name -> masked array (...), masked where the pose is unreachable."""
        names = all_measure_names() if include_info else measure_names()
        vals = self.stacked(include_info)
        mask = ~self.reachable
        return {n: np.ma.masked_array(vals[..., k], mask=mask) for k, n in enumerate(names)}

    def minimum(self) -> np.ma.MaskedArray:
        """Smallest primary measure (...), masked where unreachable."""
        return np.ma.masked_array(self.stacked().min(axis=-1), mask=~self.reachable)

    def nearest_index(self) -> np.ma.MaskedArray:
        """Index into :func:`measure_names` of the smallest primary measure (...), masked."""
        return np.ma.masked_array(first_min_index(self.stacked()), mask=~self.reachable)

    def nearest(self) -> np.ndarray:
        """Name of the nearest singularity per pose (object array), '' where unreachable."""
        names = np.array(measure_names(), dtype=object)
        idx = self.nearest_index()
        out = names[idx.filled(0)]
        return np.where(self.reachable, out, "")

    def singular(self, tolerance: float = DEFAULT_TOLERANCE) -> np.ma.MaskedArray:
        """(batch,) bool: the smallest measure below ``tolerance`` (measures in [0, 1], 0 on the singularity)."""
        return self.minimum() < tolerance


def evaluate_solution(geom: RobotGeometry, p, Q, beta, sol, length: float | None = None) -> SingularityMeasures:
    """Measures for given leg joint angles ``sol`` (anything with theta1, theta2, q_elbow, theta3,
    q_knee, status of shape (..., 3)) at platform pose (p, Q) and redundant angles beta (rad)."""
    L = geom.R_p if length is None else length
    p = np.asarray(p, dtype=float)
    Q = np.asarray(Q, dtype=float)
    lv = leg_vectors(geom, sol.theta1, sol.theta2, sol.q_elbow, sol.theta3, sol.q_knee)
    _, r, _ = geom.platform_points(p, Q, np.asarray(beta, dtype=float))
    return SingularityMeasures(
        leg=leg_measures(geom, lv),
        platform=platform_measures(p, Q, geom.d, r, L, None if geom.planar_platform else geom.platform_axes),
        status=np.asarray(sol.status),
    )


def evaluate(geom: RobotGeometry, p, Q, beta, branch=DEFAULT_BRANCH, length: float | None = None) -> SingularityMeasures:
    """Every measure at platform poses p (..., 3) m, Q (..., 3, 3) and beta (..., 3) rad.

    The leg configuration comes from the closed-form leg inverse kinematics (Appendix B) with
    r_i of eq. (36), one branch for all legs (default: the working mode). Broadcasts p, Q, beta.
    """
    p = np.asarray(p, dtype=float)
    Q = np.asarray(Q, dtype=float)
    beta = np.asarray(beta, dtype=float)
    batch = np.broadcast_shapes(p.shape[:-1], Q.shape[:-2], beta.shape[:-1])
    p = np.broadcast_to(p, batch + (3,))
    Q = np.broadcast_to(Q, batch + (3, 3))
    beta = np.broadcast_to(beta, batch + (3,))
    _, r, _ = geom.platform_points(p, Q, beta)
    sol = leg_inverse(geom, r, branch)
    return evaluate_solution(geom, p, Q, beta, sol, length)


def check_pose(geom: RobotGeometry, p, Q, beta, branch=DEFAULT_BRANCH,
               tolerance: float = DEFAULT_TOLERANCE) -> dict:
    """One pose: {'singular', 'nearest', 'nearest_description', 'minimum', 'measures', 'tolerance'}.

    Raises UnreachablePoseError naming the first leg without a configuration.
    """
    m = evaluate(geom, np.asarray(p, float), np.asarray(Q, float), np.asarray(beta, float), branch)
    status = np.asarray(m.status).reshape(3)
    for i in range(3):
        if int(status[i]) in UNREACHABLE_STATUSES:
            reason = REASONS[int(status[i])]
            raise UnreachablePoseError(f"leg {i + 1}: {reason}", leg=i + 1, reason=reason)
    vals = m.stacked(include_info=True).reshape(-1)
    names = all_measure_names()
    measures = {n: float(v) for n, v in zip(names, vals)}
    primary = {n: measures[n] for n in measure_names()}
    nearest = measure_names()[int(first_min_index(np.array(list(primary.values()))))]
    return {
        "singular": bool(primary[nearest] < tolerance),
        "nearest": nearest,
        "nearest_description": describe(nearest),
        "minimum": primary[nearest],
        "measures": measures,
        "tolerance": float(tolerance),
    }
