"""Errors of a parameter set on measured poses: forward kinematics (Sec. VI) of the readings
turned into joint angles by the set's encoder zeros, the marker point and orientation in the
measurement frame, the setup registered by least squares (the setup is a property of the
measurement, not of the robot: 12 unknowns, or 9 without orientations, against 3 or 6 numbers
per pose), then the position error per pose (m) and the orientation error angle (rad).

``calibrate evaluate`` is the study :data:`EVALUATE` (:mod:`sixplusthree.study`): options the
measurements, compute the errors of the robot's set, ``summary.json`` its only file."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..errors import ForwardKinematicsError, InputError
from ..geometry import RobotGeometry
from ..kinematics.forward_global import select_working, solutions
from ..study import Study
from .measurements import MIN_POSES, Measurements, Setup

if TYPE_CHECKING:
    from ..model.loading import Robot

ORIENTATION_WEIGHT_M = 0.1  # m per rad: a 0.01 deg error weighs like 17 um in the registration


def forward_poses(geom: RobotGeometry, readings: np.ndarray, beta_limits=(0.0, np.pi)) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(p (N, 3), Q (N, 3, 3), beta (N, 3)) of readings (N, 9): every real FK solution (the
    sextic of :mod:`~sixplusthree.kinematics.forward_global`), the working one chosen by
    :func:`~sixplusthree.kinematics.forward_global.select_working` (beta within its limits, the
    smallest tilt); InputError naming the first pose without a solution."""
    th = geom.joint_angles(readings)
    n = th.shape[0]
    p, Q, beta = np.zeros((n, 3)), np.zeros((n, 3, 3)), np.zeros((n, 3))
    for k in range(n):
        try:
            sols, _ = solutions(geom, th[k])
            j = select_working(sols, beta_limits)
        except (ForwardKinematicsError, ValueError):
            raise InputError(f"measured pose {k + 1}: the forward kinematics of its readings has no solution "
                             "with this parameter set") from None
        p[k], Q[k], beta[k] = sols[j].position, sols[j].rotation, sols[j].beta
    return p, Q, beta


def kabsch(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(R, t) minimising sum |R a_k + t - b_k|^2 (points (N, 3))."""
    ca, cb = a.mean(axis=0), b.mean(axis=0)
    H = (a - ca).T @ (b - cb)
    U, _, Vt = np.linalg.svd(H)
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(Vt.T @ U.T))])
    R = Vt.T @ D @ U.T
    return R, cb - R @ ca


def _rotvec(R: np.ndarray) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    return Rotation.from_matrix(R).as_rotvec()


def initial_setup(p: np.ndarray, Q: np.ndarray, meas: Measurements) -> Setup:
    """A first setup: the measurement frame by Kabsch with the marker at the platform centre,
    the marker rotation from the first pose."""
    R, t = kabsch(p, meas.points)
    v = np.zeros(12)
    v[0:3], v[3:6] = t, _rotvec(R)
    if meas.has_orientation:
        v[9:12] = _rotvec((R @ Q[0]).T @ meas.orientations[0])
    return Setup(v)


def pose_errors(setup: Setup, p, Q, meas: Measurements) -> tuple[np.ndarray, np.ndarray | None]:
    """Position error vectors (N, 3) m and orientation error angles (N,) rad (None without them)."""
    dp = setup.point(p, Q) - meas.points
    if not meas.has_orientation:
        return dp, None
    E = np.swapaxes(meas.orientations, -1, -2) @ setup.orientation(Q)
    return dp, np.linalg.norm(_rotvec(E), axis=-1)


def register(p, Q, meas: Measurements, setup: Setup | None = None) -> Setup:
    """The setup that best fits the predicted poses (p, Q) to the measurements (least squares)."""
    from scipy.optimize import least_squares

    s0 = initial_setup(p, Q, meas) if setup is None else setup
    m = 12 if meas.has_orientation else 9

    def f(x):
        v = s0.vector.copy()
        v[:m] = x
        s = Setup(v)
        dp = (s.point(p, Q) - meas.points).ravel()
        if not meas.has_orientation:
            return dp
        E = np.swapaxes(meas.orientations, -1, -2) @ s.orientation(Q)
        return np.concatenate([dp, ORIENTATION_WEIGHT_M * _rotvec(E).ravel()])

    sol = least_squares(f, s0.vector[:m], method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=2000)
    v = s0.vector.copy()
    v[:m] = sol.x
    return Setup(v)


@dataclass(frozen=True)
class Errors:
    """Per-pose errors of a parameter set on measurements."""

    position: np.ndarray  # (N,) m, |predicted - measured marker|
    orientation: np.ndarray | None  # (N,) rad
    setup: Setup

    def summary(self) -> dict:
        """position_error_rms_m, position_error_max_m, orientation_error_rms_rad (with orientations)."""
        out = {"position_error_rms_m": float(np.sqrt(np.mean(self.position ** 2))),
               "position_error_max_m": float(np.max(self.position)), "poses_count": int(self.position.size)}
        if self.orientation is not None:
            out["orientation_error_rms_rad"] = float(np.sqrt(np.mean(self.orientation ** 2)))
        return out


def evaluate(geom: RobotGeometry, meas: Measurements, setup: Setup | None = None, refit: bool = True,
             beta_limits=(0.0, np.pi)) -> Errors:
    """The errors of ``geom`` on ``meas`` (setup registered unless ``refit`` is False)."""
    p, Q, _ = forward_poses(geom, meas.readings, beta_limits)
    s = register(p, Q, meas, setup) if (refit or setup is None) else setup
    dp, dq = pose_errors(s, p, Q, meas)
    return Errors(np.linalg.norm(dp, axis=-1), dq, s)


@dataclass(frozen=True)
class EvaluateOptions:
    """``measurements``: the measured poses (:func:`~.measurements.read_measurements` of the
    file); ``refit``: register the setup to the set's poses (True) or take ``setup``."""

    measurements: Measurements
    setup: Setup | None = None
    refit: bool = True

    def validate(self) -> None:
        """At least MIN_POSES poses (InputError naming --measurements otherwise)."""
        if len(self.measurements) < MIN_POSES:
            raise InputError(f"--measurements: {len(self.measurements)} pose(s); at least {MIN_POSES} are needed")


@dataclass(frozen=True)
class EvaluateResult:
    """The errors of the named set on the measurements."""

    name: str
    errors: Errors

    def summary(self) -> dict:
        """:meth:`Errors.summary`: position_error_rms_m, position_error_max_m, poses_count,
        orientation_error_rms_rad (with orientations)."""
        return self.errors.summary()


def compute(robot: Robot, options: EvaluateOptions, progress: bool = False) -> EvaluateResult:
    """:func:`evaluate` of ``robot``'s geometry (its per-leg values and encoder zeros)."""
    err = evaluate(robot.geometry, options.measurements, options.setup, options.refit,
                   beta_limits=robot.params.redundancy.beta_limits)
    return EvaluateResult(robot.params.name, err)


def write(result: EvaluateResult, out) -> None:
    """No file beside summary.json (written last by :func:`~sixplusthree.study.run_study`)."""


EVALUATE = Study("calibrate.evaluate", "Errors of a parameter set on measured poses", EvaluateOptions, compute, write)
