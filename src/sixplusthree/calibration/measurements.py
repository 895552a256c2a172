"""Pose measurements for calibration: the measurement setup, simulated measurements of a known
("true") robot, and the CSV file of measurements (written and read, with one-line errors).

One row per pose: the nine encoder readings ``theta_11 .. theta_33`` (rad, as read: quantised
at the encoder's counts per turn, offset by the encoder zeros), the marker point ``x_m, y_m,
z_m`` in the measurement frame (m), and optionally the platform orientation ``qx, qy, qz, qw``
in that frame (unit quaternion).

The setup (:class:`Setup`): the measurement frame (a laser tracker or camera: y = R_M w + t_M for
a point w of the base frame), the marker point on the platform (platform frame, m) and, for a
6-D probe, the marker's orientation (Q_meas = R_M Q R_K).
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..geometry import RobotGeometry, rotation_vector_matrix

THETA_COLUMNS = tuple(f"theta_{i}{j}" for i in (1, 2, 3) for j in (1, 2, 3))
POSITION_COLUMNS = ("x_m", "y_m", "z_m")
QUATERNION_COLUMNS = ("qx", "qy", "qz", "qw")
MIN_POSES = 4  # a pose adds at least 3 equations; fewer cannot register the measurement frame
MAX_BYTES = 64 << 20
MAX_POSES = 5000  # simulated poses (calibrate simulate --poses)


def check_simulation_inputs(noise_mm: float, noise_deg: float, n_poses: int | None = None) -> None:
    """The bounds of ``calibrate simulate`` (and :func:`sixplusthree.api.simulated_calibration`):
    noise 0-10 mm and 0-5 deg, finite, and MIN_POSES to MAX_POSES poses; an InputError naming the
    flag, in its unit, otherwise."""
    from ..validation import finite

    finite("--noise-mm", [noise_mm])
    finite("--noise-deg", [noise_deg])
    if not 0.0 <= noise_mm <= 10.0:
        raise InputError(f"--noise-mm {noise_mm:g}: allowed [0, 10] mm")
    if not 0.0 <= noise_deg <= 5.0:
        raise InputError(f"--noise-deg {noise_deg:g}: allowed [0, 5] deg")
    if n_poses is not None and not (isinstance(n_poses, (int, np.integer)) and MIN_POSES <= n_poses <= MAX_POSES):
        raise InputError(f"--poses {n_poses!r}: allowed a whole number of poses from {MIN_POSES} to {MAX_POSES}")

SETUP_NAMES = ("frame.t.x", "frame.t.y", "frame.t.z", "frame.r.x", "frame.r.y", "frame.r.z",
               "marker.x", "marker.y", "marker.z", "marker.r.x", "marker.r.y", "marker.r.z")


@dataclass(frozen=True)
class Setup:
    """Measurement frame (t_M m, rotation vector r_M rad), marker point (platform frame, m) and
    marker rotation vector r_K (rad). As a vector: :data:`SETUP_NAMES` (12,)."""

    vector: np.ndarray

    @property
    def R_M(self) -> np.ndarray:
        """Rotation of the base frame into the measurement frame."""
        return rotation_vector_matrix(self.vector[3:6])

    @property
    def t_M(self) -> np.ndarray:
        """The base frame's origin in the measurement frame (m)."""
        return self.vector[0:3]

    @property
    def marker(self) -> np.ndarray:
        """The marker point in the platform frame (m)."""
        return self.vector[6:9]

    @property
    def R_K(self) -> np.ndarray:
        """The marker's orientation in the platform frame."""
        return rotation_vector_matrix(self.vector[9:12])

    def point(self, p: np.ndarray, Q: np.ndarray) -> np.ndarray:
        """Marker points (N, 3) in the measurement frame of platform poses p (N, 3), Q (N, 3, 3)."""
        w = p + np.einsum("nij,j->ni", Q, self.marker)
        return w @ self.R_M.T + self.t_M

    def orientation(self, Q: np.ndarray) -> np.ndarray:
        """Marker orientations (N, 3, 3) in the measurement frame."""
        return self.R_M @ Q @ self.R_K


def simulated_setup(rng: np.random.Generator) -> Setup:
    """A plausible setup: a tracker about 2 m away, turned by up to 180 deg about z and 10 deg
    about x, y; the marker a few centimetres off the platform centre, turned by up to 20 deg."""
    t = np.array([1.5, -0.8, 0.4]) + rng.uniform(-0.2, 0.2, 3)
    r = np.array([rng.uniform(-0.17, 0.17), rng.uniform(-0.17, 0.17), rng.uniform(-math.pi, math.pi)])
    marker = np.array([0.02, -0.01, 0.04]) + rng.uniform(-0.01, 0.01, 3)
    rk = rng.uniform(-0.35, 0.35, 3)
    return Setup(np.concatenate([t, r, marker, rk]))


@dataclass(frozen=True)
class Measurements:
    """N measured poses: readings (N, 9) rad, marker points (N, 3) m, orientations (N, 3, 3) or None."""

    readings: np.ndarray
    points: np.ndarray
    orientations: np.ndarray | None

    def __len__(self) -> int:
        return int(self.readings.shape[0])

    @property
    def has_orientation(self) -> bool:
        """True when the file has the quaternion columns."""
        return self.orientations is not None

    def subset(self, k) -> Measurements:
        """The poses at indices ``k``."""
        return Measurements(self.readings[k], self.points[k], None if self.orientations is None else self.orientations[k])

    def csv(self) -> bytes:
        """The CSV text of these measurements (17 significant digits)."""
        cols = list(THETA_COLUMNS) + list(POSITION_COLUMNS) + (list(QUATERNION_COLUMNS) if self.has_orientation else [])
        rows = np.concatenate([self.readings, self.points] + ([quaternions(self.orientations)] if self.has_orientation else []),
                              axis=1)
        out = io.StringIO()
        out.write(",".join(cols) + "\n")
        for r in rows:
            out.write(",".join(f"{v:.17g}" for v in r) + "\n")
        return out.getvalue().encode()


def quaternions(R: np.ndarray) -> np.ndarray:
    """Unit quaternions (N, 4) (x, y, z, w), w >= 0, of rotations (N, 3, 3)."""
    from scipy.spatial.transform import Rotation

    q = Rotation.from_matrix(R).as_quat()
    return np.where(q[:, 3:] < 0, -q, q)


def rotations(q: np.ndarray) -> np.ndarray:
    """Rotations (N, 3, 3) of unit quaternions (N, 4) (x, y, z, w)."""
    from scipy.spatial.transform import Rotation

    return Rotation.from_quat(q).as_matrix()


def simulate(truth: RobotGeometry, setup: Setup, p: np.ndarray, Q: np.ndarray, beta: np.ndarray, counts: int,
             rng: np.random.Generator, noise_m: float, noise_rad: float, orientation: bool = True) -> Measurements:
    """Measurements of poses (p, Q, beta) of the true robot: the IK's joint angles turned into
    readings (plus the encoder zeros, quantised at ``counts`` per turn), the marker point with
    isotropic Gaussian noise of ``noise_m`` per axis, the orientation turned by a random rotation
    vector of ``noise_rad`` per axis. Raises InputError if a pose is out of the true robot's reach."""
    from ..kinematics.inverse import solve_batch
    from ..simulation.encoder import angle_from_counts, counts_from_angle

    ik = solve_batch(truth, p, Q, beta)
    if not ik.ok.all():
        k = int(np.argmin(ik.ok))
        raise InputError(f"pose {k + 1} is out of reach of the true robot: {ik.failures(k)[0][1]}")
    readings = truth.readings(ik.actuated)
    if counts:
        readings = angle_from_counts(counts_from_angle(readings, counts), counts)
    points = setup.point(p, Q) + rng.normal(0.0, noise_m, p.shape)
    R = None
    if orientation:
        R = setup.orientation(Q) @ rotation_vector_matrix(rng.normal(0.0, noise_rad, p.shape))
    return Measurements(readings, points, R)


def read_measurements(path: str | Path, flag: str = "--measurements") -> Measurements:
    """Read a measurement CSV; every problem is one InputError naming the file, the row or column
    and what is allowed."""
    name = str(path)
    try:
        raw = Path(path).read_bytes()[:MAX_BYTES + 1]
    except FileNotFoundError:
        raise InputError(f"{flag} {name}: no such file") from None
    except IsADirectoryError:
        raise InputError(f"{flag} {name}: is a directory, not a CSV file") from None
    except OSError as exc:
        raise InputError(f"{flag} {name}: cannot read it: {exc.strerror}") from None
    if len(raw) > MAX_BYTES:
        raise InputError(f"{flag} {name}: larger than {MAX_BYTES >> 20} MiB")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise InputError(f"{flag} {name}: not UTF-8 text") from None
    rows = [r for r in csv.reader(io.StringIO(text)) if r and any(c.strip() for c in r)]
    if not rows:
        raise InputError(f"{flag} {name}: empty; need a header {','.join(THETA_COLUMNS[:2])},..,x_m,y_m,z_m and rows")
    header = [c.strip() for c in rows[0]]
    needed = list(THETA_COLUMNS) + list(POSITION_COLUMNS)
    missing = [c for c in needed if c not in header]
    if missing:
        raise InputError(f"{flag} {name}: missing column(s) {', '.join(missing)}; need {', '.join(needed)} "
                         f"(and optionally {', '.join(QUATERNION_COLUMNS)})")
    quat = [c for c in QUATERNION_COLUMNS if c in header]
    if quat and len(quat) != 4:
        raise InputError(f"{flag} {name}: has {', '.join(quat)} but not all of {', '.join(QUATERNION_COLUMNS)}")
    cols = needed + (list(QUATERNION_COLUMNS) if quat else [])
    idx = [header.index(c) for c in cols]
    data = np.empty((len(rows) - 1, len(cols)))
    for r, row in enumerate(rows[1:]):
        if len(row) != len(header):
            raise InputError(f"{flag} {name}: row {r + 2} has {len(row)} fields, the header {len(header)}")
        for j, k in enumerate(idx):
            try:
                v = float(row[k])
            except ValueError:
                raise InputError(f"{flag} {name}: row {r + 2}, column {cols[j]}: {row[k]!r} is not a number") from None
            if not math.isfinite(v):
                raise InputError(f"{flag} {name}: row {r + 2}, column {cols[j]}: {row[k]!r}; values must be finite")
            data[r, j] = v
    if data.shape[0] < MIN_POSES:
        raise InputError(f"{flag} {name}: {data.shape[0]} pose(s); at least {MIN_POSES} are needed")
    if np.any(np.abs(data[:, :9]) > 4 * math.pi):
        r = int(np.argmax(np.any(np.abs(data[:, :9]) > 4 * math.pi, axis=1)))
        raise InputError(f"{flag} {name}: row {r + 2}: an encoder reading beyond +-4 pi rad (readings are in rad)")
    R = None
    if quat:
        q = data[:, 12:16]
        nrm = np.linalg.norm(q, axis=1)
        if np.any(np.abs(nrm - 1.0) > 1e-6):
            r = int(np.argmax(np.abs(nrm - 1.0) > 1e-6))
            raise InputError(f"{flag} {name}: row {r + 2}: quaternion norm {nrm[r]:.6g}; need a unit quaternion (x, y, z, w)")
        R = rotations(q / nrm[:, None])
    return Measurements(data[:, :9].copy(), data[:, 9:12].copy(), R)
