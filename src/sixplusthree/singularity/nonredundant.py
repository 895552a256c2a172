"""The non-redundant counterpart 3-[R(RR-RRR)S] (paper Sec. IV-B, Sec. VII, refs. [15], [16]).

**This formulation is our reading of the paper**, which does not give the counterpart's model:

* The spherical joints sit on the platform at the former revolute centres: S_i = p + Q d_i;
  there is no link i4 and no angle beta_i.
* In each leg the first joint (about e_i1) is *passive* and the two five-bar motors (i2, i3)
  are actuated: six actuators for six platform DOF, as the paper says "the six Plücker lines are
  associated with the six actuated input angles".
* With motors i2 and i3 locked, rows 2 and 3 of eq. (9) (J_i rdot_i = W_i thetadot_i, J_i of
  eq. 10) give s_i3^T rdot_i = w_i22 thetadot_i2 and -(l7/l3) s_i5^T rdot_i = w_i32 thetadot_i2 +
  w_i33 thetadot_i3, while row 1 (e_i2) only determines the passive thetadot_i1. With
  rdot_i = pdot + omega x (Q d_i), each leg contributes two wrench lines through S_i, along s_i3
  and along s_i5, and the 6x6 Jacobian of the platform is

      J_nr = [ s_i3^T  ((Q d_i) x s_i3)^T ;  s_i5^T  ((Q d_i) x s_i5)^T ],  i = 1, 2, 3

  (rows in that order, moments about O', t = [pdot; omega] as in eq. 30).
* The leg configuration comes from :func:`sixplusthree.kinematics.leg.leg_inverse` with r = S_i
  (default branch); the geometry (R_b, R_p, lengths, alpha) is the redundant robot's.

Its type II singularities are det J_nr = 0. Unlike the redundant robot, whose det J at fixed beta
is the same at every pose (and nonzero for beta = 90 deg), det J_nr depends on the pose and
changes sign inside the orientational workspace. The closeness measure is the signed Hadamard
ratio det(J_L) / prod ||rows|| with moments over L = R_p (as in
:mod:`sixplusthree.singularity.measures`), in [-1, 1].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..geometry import REFERENCE_POSITION, RobotGeometry
from ..kinematics.jacobians import leg_vectors
from ..kinematics.leg import DEFAULT_BRANCH, leg_inverse
from ..orientation import tilt_torsion_matrix
from .maps import DEFAULT_AZIMUTHS, DEFAULT_TILTS, DEFAULT_TORSIONS
from .measures import assembled, hadamard_ratio, scale_moments


def platform_revolute_centres(geom: RobotGeometry, p, Q) -> np.ndarray:
    """The platform revolute centres p + Q d_i (..., 3, 3) m for p (..., 3) m, Q (..., 3, 3): where the
    counterpart's spherical joints S_i sit."""
    p = np.asarray(p, dtype=float)
    Q = np.asarray(Q, dtype=float)
    return p[..., None, :] + np.einsum("...jk,ik->...ij", Q, geom.d)


def nonredundant_jacobian(geom: RobotGeometry, p, Q, branch=DEFAULT_BRANCH) -> tuple[np.ndarray, np.ndarray]:
    """(J_nr (..., 6, 6), leg status (..., 3)) at poses p (..., 3) m, Q (..., 3, 3) (module doc)."""
    p = np.asarray(p, dtype=float)
    Q = np.asarray(Q, dtype=float)
    S = platform_revolute_centres(geom, p, Q)
    sol = leg_inverse(geom, S, branch)
    lv = leg_vectors(geom, sol.theta1, sol.theta2, sol.q_elbow, sol.theta3, sol.q_knee)
    Qd = S - p[..., None, :]
    row3 = np.concatenate([lv.s3, np.cross(Qd, lv.s3)], axis=-1)
    row5 = np.concatenate([lv.s5, np.cross(Qd, lv.s5)], axis=-1)
    J = np.stack([row3, row5], axis=-2)  # (..., 3 legs, 2, 6)
    return J.reshape(J.shape[:-3] + (6, 6)), sol.status


def nonredundant_measure(geom: RobotGeometry, p, Q, branch=DEFAULT_BRANCH, length: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(signed closeness det(J_L)/prod||rows|| in [-1, 1] (...), reachable (...))."""
    J, status = nonredundant_jacobian(geom, p, Q, branch)
    L = geom.R_p if length is None else length
    m = hadamard_ratio(scale_moments(J, L), signed=True)
    return m, assembled(status)


@dataclass(frozen=True)
class NonRedundantMap:
    """Signed measure over the tilt-and-torsion grid, shape (torsions, azimuths, tilts)."""

    axes: dict[str, np.ndarray]
    measure: np.ma.MaskedArray
    position: np.ndarray
    branch: tuple[str, str, str]

    @property
    def reachable(self) -> np.ndarray:
        """Grid-shaped bool: the counterpart's IK reaches the orientation."""
        return ~np.ma.getmaskarray(self.measure)

    def summary(self, thresholds=(0.01, 0.05), identity_tol: float = 1e-9) -> dict:
        """Numbers of the contrast with the redundant robot (angles in deg):

        * ``measure_at_identity``: the signed measure at Q = I (tilt 0, torsion 0), if on the grid;
        * ``reference``: the grid orientation at tilt 0 with the largest |measure| (a pure torsion
          sigma*), used as the start of the following two;
        * ``opposite_sign_fraction``: reachable orientations whose det J_nr has the sign opposite to
          the reference's: none of them can be reached from the reference without crossing a type II
          singularity;
        * ``first_singular_tilt_at_reference_torsion``: per tilt azimuth, the first tilt where det
          J_nr changes sign along increasing tilt at sigma* (min / max over azimuths);
        * ``singular_fraction_sign_change``: the fraction of reachable grid points that have a
          reachable grid neighbour of opposite sign (grid points next to the singular surface; depends
          on the resolution), and ``below_threshold_fraction``: |measure| below each threshold.
        """
        m = self.measure
        reach = self.reachable
        n_reach = int(reach.sum())
        tors, az, tl = self.axes["torsion_rad"], self.axes["azimuth_rad"], self.axes["tilt_rad"]
        t0 = int(np.argmin(np.abs(tl)))
        out = {
            "formulation": "our reading: passive first joints, actuated five-bar motors, S_i = p + Q d_i, "
                           "wrench lines through S_i along s_i3 and s_i5 (nonredundant.py)",
            "position_mm": (1000.0 * self.position).tolist(),
            "grid_shape": list(m.shape),
            "axes": list(self.axes),
            "n_points": int(m.size),
            "n_reachable": n_reach,
        }
        if n_reach == 0:
            return out
        k_id = int(np.argmin(np.abs(tors)))
        if abs(tl[t0]) < 1e-12 and abs(tors[k_id]) < 1e-12 and not np.ma.is_masked(m[k_id, 0, t0]):
            v = float(m[k_id, 0, t0])
            out["measure_at_identity"] = v
            out["singular_at_identity"] = bool(abs(v) < identity_tol)
        col = m[:, 0, t0]  # tilt 0: Q = Rz(sigma), independent of the azimuth
        k_ref = int(np.argmax(np.abs(col.filled(0.0))))
        ref = float(col[k_ref])
        out["reference"] = {"torsion_rad": float(tors[k_ref]), "tilt_rad": float(tl[t0]), "measure": ref}
        out["measure_vs_torsion_at_tilt0"] = {f"{math.degrees(t):.6g}": (None if np.ma.is_masked(v) else float(v))
                                              for t, v in zip(tors, col)}
        vals = m.compressed()
        near_change = _sign_change_points(m) & reach
        out.update({
            "min_abs_measure": float(np.abs(vals).min()),
            "max_abs_measure": float(np.abs(vals).max()),
            "opposite_sign_fraction": float(np.sum(np.sign(vals) == -np.sign(ref))) / n_reach,
            "singular_fraction_sign_change": int(near_change.sum()) / n_reach,
            "below_threshold_fraction": {f"{t:g}": float(np.mean(np.abs(vals) < t)) for t in thresholds},
        })
        ft = first_singular_tilt(self, k_ref)
        out["first_singular_tilt_at_reference_torsion"] = {
            "torsion_rad": float(tors[k_ref]),
            "min_rad": float(ft.min()) if ft.count() else None,
            "max_rad": float(ft.max()) if ft.count() else None,
            "azimuths_with_crossing": int(ft.count()),
            "n_azimuths": int(ft.size),
            # keyed by the azimuth in deg (a label), the tilt in rad
            "per_azimuth_rad": {f"{math.degrees(a):.6g}": (None if np.ma.is_masked(v) else float(v))
                                for a, v in zip(az, ft)},
        }
        return out


def orientational_scan(geom: RobotGeometry, position=REFERENCE_POSITION, azimuths=DEFAULT_AZIMUTHS,
                       tilts=DEFAULT_TILTS, torsions=DEFAULT_TORSIONS, branch=DEFAULT_BRANCH,
                       chunk: int = 20000, progress: bool = False) -> NonRedundantMap:
    """J_nr over Q = Rz(phi) Ry(theta) Rz(sigma - phi) at p = ``position`` (m); masked where a
    leg cannot reach S_i. Axes as in :func:`sixplusthree.singularity.maps.orientational_map`."""
    S_, A, T = np.meshgrid(np.asarray(torsions, float), np.asarray(azimuths, float), np.asarray(tilts, float), indexing="ij")
    Qs = tilt_torsion_matrix(A.ravel(), T.ravel(), S_.ravel())
    N = len(Qs)
    vals = np.zeros(N)
    ok = np.zeros(N, bool)
    starts = range(0, N, chunk)
    if progress:
        from ..progress import progress_bar

        starts = progress_bar(starts, True, "non-redundant", unit="chunk")
    pos = np.asarray(position, float)
    for s in starts:
        e = min(N, s + chunk)
        m, r = nonredundant_measure(geom, np.broadcast_to(pos, (e - s, 3)), Qs[s:e], branch)
        vals[s:e], ok[s:e] = m, r
    shape = S_.shape
    return NonRedundantMap(
        axes={"torsion_rad": np.asarray(torsions, float), "azimuth_rad": np.asarray(azimuths, float),
              "tilt_rad": np.asarray(tilts, float)},
        measure=np.ma.masked_array(vals.reshape(shape), mask=~ok.reshape(shape)),
        position=pos,
        branch=tuple(branch),
    )


def _sign_change_points(m: np.ma.MaskedArray, periodic_axes=(1,)) -> np.ndarray:
    """Grid points that have a reachable neighbour (along any axis) with the opposite sign."""
    d = m.filled(0.0)
    ok = ~np.ma.getmaskarray(m)
    sgn = np.sign(d)
    flag = np.zeros(d.shape, bool)
    for ax in range(d.ndim):
        a = np.moveaxis(sgn, ax, 0)
        o = np.moveaxis(ok, ax, 0)
        f = np.moveaxis(flag, ax, 0)
        ch = (a[1:] * a[:-1] < 0) & o[1:] & o[:-1]
        f[1:] |= ch
        f[:-1] |= ch
        if ax in periodic_axes and a.shape[0] > 2:
            chw = (a[0] * a[-1] < 0) & o[0] & o[-1]
            f[0] |= chw
            f[-1] |= chw
    return flag


def first_singular_tilt(scan: NonRedundantMap, torsion_index: int) -> np.ma.MaskedArray:
    """Per azimuth: the tilt (rad) where det J_nr first changes sign along increasing tilt from
    the first grid tilt, linearly interpolated; masked where no change occurs within the grid
    (or a point on the way is unreachable). Shape (n_azimuths,)."""
    d = scan.measure[torsion_index]  # (azimuths, tilts)
    tl = scan.axes["tilt_rad"]
    out = np.ma.masked_all(d.shape[0])
    for a in range(d.shape[0]):
        row = d[a]
        for k in range(1, len(tl)):
            if np.ma.is_masked(row[k]) or np.ma.is_masked(row[k - 1]):
                break
            if row[k] == 0.0 or row[k] * row[k - 1] < 0:
                f0, f1 = float(row[k - 1]), float(row[k])
                out[a] = tl[k - 1] + (tl[k] - tl[k - 1]) * f0 / (f0 - f1) if f0 != f1 else tl[k]
                break
    return out


def csv_rows(scan: NonRedundantMap, digits: int = 9) -> tuple[list[str], list[list[str]]]:
    """(header, rows): torsion_deg, azimuth_deg, tilt_deg, reachable, signed measure (empty if
    unreachable)."""
    header = ["torsion_deg", "azimuth_deg", "tilt_deg", "reachable", "nonredundant_det_measure"]
    G = np.meshgrid(*scan.axes.values(), indexing="ij")
    vals = scan.measure.filled(0.0).ravel()
    ok = scan.reachable.ravel()
    fmt = f"{{:.{digits}g}}"
    rows = []
    for k in range(len(vals)):
        row = [fmt.format(round(math.degrees(float(g.flat[k])), 9) + 0.0) for g in G]
        row += ["1" if ok[k] else "0", fmt.format(float(vals[k])) if ok[k] else ""]
        rows.append(row)
    return header, rows
