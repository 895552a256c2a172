"""The one-pose entry points of the curated API (``import sixplusthree as s3``).

These functions take a :class:`~sixplusthree.model.loading.Robot` and a pose in SI units
(position in m, rotation matrix, redundant angles beta in rad) and apply the same checks as the
command line (:mod:`sixplusthree.validation`): finite numbers, a position within 10 m, a proper
rotation, beta within the set's ``beta_limits`` and, on a set with a gripper, beta_2 held at
``gripper.beta_2``. A refused input raises :class:`~sixplusthree.errors.InputError` with the
command line's message; an unreachable pose raises
:class:`~sixplusthree.errors.UnreachablePoseError`.

The pairs mirror each other::

    import numpy as np
    import sixplusthree as s3

    robot = s3.load_robot("prototype")
    theta = s3.inverse_kinematics(robot, [0.0, 0.0, 0.35])   # (9,) motor angles, rad
    pose = s3.forward_kinematics(robot, theta)                # Pose(position, rotation, beta)
    assert np.allclose(s3.inverse_kinematics(robot, *pose), theta)

The batch solvers keep their module names: :func:`sixplusthree.kinematics.inverse.solve_batch`,
:func:`sixplusthree.kinematics.forward.forward_kinematics` (warm-started Newton),
:func:`sixplusthree.kinematics.forward_global.forward_kinematics_all` (every real solution).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from .errors import InputError
from .validation import POSITION_LIMIT_MM, actuated_rad, check_beta, finite

if TYPE_CHECKING:
    from .geometry import RobotGeometry
    from .model.loading import Robot


class Pose(NamedTuple):
    """A platform pose: ``position`` (3,) m of O' in the base frame, ``rotation`` (3, 3) Q (the
    platform frame in the base frame), ``beta`` (3,) rad the redundant angles. Unpacks into the
    arguments of :func:`inverse_kinematics`: ``s3.inverse_kinematics(robot, *pose)``.

    Example:

    >>> robot = s3.load_robot("prototype")
    >>> pz = s3.pose(robot, [0.0, 0.0, 0.35])
    >>> pz.position.tolist(), np.degrees(pz.beta).round(1).tolist()
    ([0.0, 0.0, 0.35], [90.0, 90.0, 90.0])
    """

    position: np.ndarray
    rotation: np.ndarray
    beta: np.ndarray


def pose(robot: Robot, position, rotation=None, beta=None) -> Pose:
    """The checked :class:`Pose` of ``position`` (3,) m, ``rotation`` (3, 3) (default identity)
    and ``beta`` (3,) rad (default: the parameter set's beta), with the command line's checks.

    Example (the position in m, beta in rad; a beta outside the set's limits is an InputError):

    >>> robot = s3.load_robot("prototype")
    >>> pz = s3.pose(robot, [0, 0, 0.35], beta=np.deg2rad([80, 90, 100]))
    >>> np.degrees(pz.beta).round(1).tolist()
    [80.0, 90.0, 100.0]
    """
    from .kinematics.inverse import check_rotation

    p = finite("position", position).reshape(-1)
    if p.shape != (3,):
        raise InputError(f"position: need 3 coordinates in m, got {p.size}")
    if np.max(np.abs(p)) > POSITION_LIMIT_MM * 1e-3:
        raise InputError(f"position: {p.tolist()} m is beyond the sane range of +-{POSITION_LIMIT_MM * 1e-3:g} m")
    Q = np.eye(3) if rotation is None else finite("rotation", rotation)
    if Q.shape != (3, 3):
        raise InputError(f"rotation: need a 3 x 3 matrix, got shape {Q.shape}")
    check_rotation(Q)  # InputError unless a proper rotation
    params = robot.params
    b = np.array(params.redundancy.beta, dtype=float) if beta is None else check_beta(params, beta, "beta")
    return Pose(p, Q, b)


def inverse_kinematics(robot: Robot, position, rotation=None, beta=None, branch="+/outer/p") -> np.ndarray:
    """The nine motor angles (rad, paper order: leg 1 theta_11..13, leg 2, leg 3) of a platform
    pose: closed-form IK (Sec. V, eq. 36, App. B) in ``branch`` (one label for all legs).

    ``position`` (3,) m, ``rotation`` (3, 3) (default identity), ``beta`` (3,) rad (default the
    set's). Raises UnreachablePoseError (leg, reason) or InputError. Mirrors
    :func:`forward_kinematics`. The tree configuration and residual: :func:`solve_pose`.

    Example (the reference pose; the three legs are alike there):

    >>> robot = s3.load_robot("prototype")
    >>> theta = s3.inverse_kinematics(robot, [0.0, 0.0, 0.35])
    >>> theta.shape, theta[:3].round(4).tolist()
    ((9,), [-0.1419, 1.015, -0.3353])
    >>> tilted = s3.inverse_kinematics(robot, [0.01, 0, 0.33], s3.rotation_rpy(0.1, 0, 0))
    """
    from .kinematics.inverse import BRANCHES, branch_index
    from .kinematics.inverse import inverse_kinematics as ik

    pz = pose(robot, position, rotation, beta)
    label = BRANCHES[branch_index(branch)] if isinstance(branch, str) else branch
    return np.array(ik(robot.geometry, pz.position, pz.rotation, pz.beta, label).actuated, dtype=float)


def forward_kinematics(robot: Robot, actuated, fivebar: str = "p") -> Pose:
    """The working platform pose of nine motor angles (rad, paper order): the global forward
    kinematics (Sec. VI) gives every real solution; the one returned has beta within the set's
    limits, then the smallest rotation from Q = I, then is nearest the reference position (as
    ``sixplusthree fk``). Returns a :class:`Pose` (m, rotation matrix, rad). Mirrors
    :func:`inverse_kinematics`; the tree configuration: :func:`configuration_from_actuated`.

    Example (the round trip of :func:`inverse_kinematics`):

    >>> robot = s3.load_robot("prototype")
    >>> theta = s3.inverse_kinematics(robot, [0.01, 0.0, 0.33])
    >>> back = s3.forward_kinematics(robot, theta)
    >>> bool(np.allclose(back.position, [0.01, 0.0, 0.33], atol=1e-9)), np.degrees(back.beta).round(3).tolist()
    (True, [90.0, 90.0, 90.0])
    """
    from .model.configuration import configuration_from_actuated

    th = actuated_rad("actuated", actuated)
    if fivebar not in ("p", "x"):
        raise InputError(f"fivebar: {fivebar!r} is not an assembly mode; allowed: p (parallelogram), x (crossed)")
    _, sols, _, k = configuration_from_actuated(robot, th, fivebar)
    s = sols[k]
    return Pose(np.array(s.position, dtype=float), np.array(s.rotation, dtype=float), np.array(s.beta, dtype=float))


def rotation_rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Q = Rz(yaw) Ry(pitch) Rx(roll) (rad), Pinocchio's ``rpy.rpyToMatrix``.

    Example (10 deg of pitch):

    >>> s3.rotation_rpy(0.0, np.deg2rad(10), 0.0).round(4)
    array([[ 0.9848,  0.    ,  0.1736],
           [ 0.    ,  1.    ,  0.    ],
           [-0.1736,  0.    ,  0.9848]])
    """
    from .orientation import rpy_matrix

    return np.asarray(rpy_matrix(float(roll), float(pitch), float(yaw)), dtype=float)


def check_pose(robot: Robot | RobotGeometry, position, rotation=None, beta=None, tolerance: float | None = None) -> dict:
    """Closeness to every singularity of Sec. IV at one pose (``position`` (3,) m, ``rotation``
    (3, 3), ``beta`` (3,) rad), as ``sixplusthree singularity check --json``: ``singular`` (bool), ``nearest`` (measure name), ``minimum``, ``measures``
    (each in [0, 1]: 0 singular, 1 far) and ``tolerance`` (default 1e-6).

    ``robot`` a Robot (or a bare :class:`~sixplusthree.geometry.RobotGeometry`: then beta, which
    has no set limits to be checked against, is required). Example (the prototype's reference pose):

    >>> robot = s3.load_robot("prototype")
    >>> c = s3.check_pose(robot, [0, 0, 0.35])
    >>> c["singular"], c["nearest"], round(c["minimum"], 2)
    (False, 'leg1.type_I_axis', 0.59)
    """
    from .geometry import RobotGeometry
    from .singularity.measures import DEFAULT_TOLERANCE
    from .singularity.measures import check_pose as measures_check
    from .singularity.study import check_tolerance

    tol = check_tolerance(DEFAULT_TOLERANCE if tolerance is None else tolerance)
    if isinstance(robot, RobotGeometry):
        return measures_check(robot, np.asarray(position, float), np.eye(3) if rotation is None else rotation,
                              beta, tolerance=tol)
    pz = pose(robot, position, rotation, beta)
    return measures_check(robot.geometry, pz.position, pz.rotation, pz.beta, tolerance=tol)


@dataclass(frozen=True)
class Feasibility:
    """The limits of Sec. VII-A at one pose: ``ok``; ``failed`` the first limit that fails
    (None when the pose passes); ``tightest`` the limit nearest to failing; ``margins`` every
    limit's margin (m or rad; negative: violated); ``pairs`` colliding link pairs.

    Example (a pose beyond the spherical joints' range fails there; see :func:`check_feasibility`):

    >>> robot = s3.load_robot("prototype")
    >>> f = s3.check_feasibility(robot, [0, 0, 0.35], s3.rotation_rpy(0, 0, np.pi / 2))
    >>> f.ok, f.failed, f.margins["spherical_range"] < 0
    (False, 'spherical_range', True)
    """

    ok: bool
    failed: str | None
    tightest: str
    margins: dict[str, float]
    pairs: list[tuple[str, str]]


def check_feasibility(robot: Robot, position, rotation=None, beta=None, collision_model: str = "paper",
                      ignore_collisions: bool = False) -> Feasibility:
    """The workspace limits (Sec. VII-A: platform above z = 0, type I distance, s2-s7 angle,
    spherical-joint range, beta range) and the collisions at one pose, as the workspace studies
    judge a pose (:class:`~sixplusthree.model.feasibility.FeasibilityChecker`; for many poses
    build the checker once and call ``check_poses``).

    Example (the reference pose passes; the collision margin is nearest to failing, in m):

    >>> robot = s3.load_robot("prototype")
    >>> f = s3.check_feasibility(robot, [0, 0, 0.35])
    >>> f.ok, f.failed, f.tightest, round(1000 * f.margins["collision"], 1)
    (True, None, 'collision', 5.8)
    """
    from .model.feasibility import FeasibilityChecker

    pz = pose(robot, position, rotation, beta)
    res = FeasibilityChecker(robot, collision_model, ignore_collisions).check_poses(
        pz.position[None], pz.rotation[None], pz.beta[None], all_limits=True)
    failed = res.failed[0]
    return Feasibility(ok=bool(res.ok[0]), failed=None if failed is None else str(failed), tightest=str(res.tightest[0]),
                       margins={k: float(np.asarray(v).reshape(-1)[0]) for k, v in res.margins.items()},
                       pairs=[tuple(p) for p in res.pairs[0]])


def perceived_mass(robot: Robot, position, rotation=None, beta=None, beta_held: bool = True) -> dict[str, float]:
    """The mass (kg) a hand feels pushing the platform along x, y and z at one pose (Sec. X,
    1 / (Lambda^-1)_kk of the reflected inertia at the platform frame), beta held (the motors
    hold it) or free. The paper's prototype: about 0.5 kg in x-y and 0.35 kg in z.

    Example (kg at the reference pose, beta held):

    >>> robot = s3.load_robot("prototype")
    >>> {k: round(v, 2) for k, v in s3.perceived_mass(robot, [0, 0, 0.35]).items()}
    {'x': 0.59, 'y': 0.59, 'z': 0.3}
    """
    from .dynamics.reflected import perceived_mass_kg, reflected_inertia
    from .model.configuration import configuration_from_pose

    pz = pose(robot, position, rotation, beta)
    q = configuration_from_pose(robot, pz.position, pz.rotation, pz.beta)
    return perceived_mass_kg(reflected_inertia(robot, robot.create_data(), q, beta_held=beta_held))


def translational_workspace(robot: Robot, options=None, progress: bool = False):
    """The translational workspace (Sec. VII-B, Fig. 3): per height h the largest radius d_p of
    every direction, volume, convexity, as ``sixplusthree workspace translational``.

    ``options`` a :class:`~sixplusthree.workspace.translational.TranslationalOptions` (steps in
    m and deg; the paper's 1 mm, 1 deg is slow: use 20 mm and 10 deg to try). Example (100 mm and 45 deg steps,
    a fraction of a second; the summary is SI):

    >>> robot = s3.load_robot("prototype")
    >>> res = s3.translational_workspace(robot, s3.TranslationalOptions(step_m=0.1, step_deg=45.0, jobs=1))
    >>> s = res.summary()
    >>> s["h_max_m"], s["volume_m3"] > 0.1
    (0.5, True)
    """
    from .workspace.translational import TranslationalOptions, compute

    opts = TranslationalOptions() if options is None else options
    opts.validate()
    return compute(robot, opts, progress=progress)


def orientational_workspace(robot: Robot, options=None, progress: bool = False):
    """The orientational workspace (Sec. VII-C, Figs. 4-5) at one position: largest tilt per
    azimuth and torsion, torsion span, as ``sixplusthree workspace orientational``.

    ``options`` an :class:`~sixplusthree.workspace.orientational.OrientationalOptions` (position
    in m, step in deg). Example (30 deg steps; the summary's angles are in rad):

    >>> robot = s3.load_robot("prototype")
    >>> res = s3.orientational_workspace(robot, s3.OrientationalOptions(step_deg=30.0, jobs=1))
    >>> round(float(np.degrees(res.summary()["torsion_span_rad"])))
    210
    """
    from .workspace.orientational import OrientationalOptions, compute

    opts = OrientationalOptions() if options is None else options
    opts.validate()
    return compute(robot, opts, progress=progress)


def simulated_calibration(robot: Robot, n_poses: int = 20, seed: int = 0, noise_mm: float = 0.02,
                          noise_deg: float = 0.005, orientation: bool = True, quantise: bool = True):
    """A kinematic-calibration test case, as ``sixplusthree calibrate simulate``: a perturbed
    "true" robot (about +-1 mm on positions and lengths, +-0.5 deg on axes, +-2 deg on encoder
    zeros) and its measurements at ``n_poses`` random feasible poses: the nine encoder readings
    (rad, quantised at the set's counts per turn unless ``quantise`` is False), a marker point in
    the tracker frame (m, Gaussian noise ``noise_mm`` mm per axis) and, with ``orientation``, the
    platform orientation (noise ``noise_deg`` deg per axis). Returns ``(truth, measurements)``:
    a :class:`~sixplusthree.parameters.RobotParameters` with the true ``per_leg`` section and a
    :class:`~sixplusthree.calibration.measurements.Measurements`. The flags' bounds apply
    (noise 0-10 mm and 0-5 deg, 4 to 5000 poses).

    Example (noise-free, four poses; the true robot's F_2 sits a fraction of a mm off nominal):

    >>> robot = s3.load_robot("prototype")
    >>> truth, meas = s3.simulated_calibration(robot, n_poses=4, noise_mm=0, noise_deg=0)
    >>> len(meas), meas.readings.shape, abs(truth.per_leg.F_offset[1][0]) < 1e-3
    (4, (4, 9), True)
    """
    from .calibration import measurements as M
    from .calibration import poses, sets
    from .calibration.model import random_truth
    from .geometry import RobotGeometry

    M.check_simulation_inputs(noise_mm, noise_deg, n_poses)
    params = robot.params
    dev = random_truth(np.random.default_rng(seed))
    truth = sets.with_per_leg(params, dev)
    rng = np.random.default_rng(seed + 1)
    setup = M.simulated_setup(np.random.default_rng(seed + 1000))
    P = poses.random_feasible(robot, int(n_poses), rng)
    counts = params.motor.encoder_counts if quantise else 0
    meas = M.simulate(RobotGeometry.from_parameters(truth), setup, P.p, P.Q, P.beta, counts, rng,
                      noise_mm * 1e-3, np.deg2rad(noise_deg), orientation=orientation)
    return truth, meas


def calibrate_kinematics(robot: Robot, measurements, progress: bool = False):
    """Kinematic calibration from measured poses (``sixplusthree calibrate identify``): the
    per-leg geometry and encoder zeros of ``robot``'s set, the tracker frame and the marker
    offset, by Levenberg-Marquardt on the legs' IK residuals, the unidentifiable entries named
    and held at nominal. ``measurements``: a measurement CSV path (``calibrate simulate``'s
    format, checked as the command checks it) or a
    :class:`~sixplusthree.calibration.measurements.Measurements`. Returns the
    :class:`~sixplusthree.calibration.identify.IdentifyResult`: ``summary()`` (SI keys:
    ``position_error_rms_after_m``, ``unidentifiable_parameters``, ...) and ``deviation`` (the
    per-leg deviations, SI); ``s3.run_study(IDENTIFY, ...)`` also writes ``calibrated.yaml``.

    Example (noise-free measurements of eight poses: the marker error drops from millimetres to
    below a micrometre):

    >>> robot = s3.load_robot("prototype")
    >>> _, meas = s3.simulated_calibration(robot, n_poses=8, noise_mm=0, noise_deg=0, quantise=False)
    >>> s = s3.calibrate_kinematics(robot, meas).summary()
    >>> s["position_error_rms_before_m"] > 1e-3, s["position_error_rms_after_m"] < 1e-6
    (True, True)
    """
    from .calibration.identify import IdentifyOptions, compute
    from .calibration.measurements import Measurements, read_measurements

    meas = measurements if isinstance(measurements, Measurements) else read_measurements(measurements)
    opts = IdentifyOptions(meas)
    opts.validate()
    return compute(robot, opts, progress=progress)


def kinematic_errors(robot: Robot, measurements) -> dict[str, float]:
    """The errors of ``robot``'s parameter set on measured poses (``sixplusthree calibrate
    evaluate``): the forward kinematics of the readings, the tracker frame and marker fitted, then
    ``position_error_rms_m``, ``position_error_max_m`` and (with orientations)
    ``orientation_error_rms_rad``, SI. ``measurements`` as in :func:`calibrate_kinematics`.

    Example (the nominal robot on a perturbed one's poses: millimetres off):

    >>> robot = s3.load_robot("prototype")
    >>> _, meas = s3.simulated_calibration(robot, n_poses=6, noise_mm=0, noise_deg=0)
    >>> s3.kinematic_errors(robot, meas)["position_error_rms_m"] > 1e-3
    True
    """
    from .calibration.evaluate import evaluate
    from .calibration.measurements import Measurements, read_measurements

    meas = measurements if isinstance(measurements, Measurements) else read_measurements(measurements)
    return evaluate(robot.geometry, meas, beta_limits=robot.params.redundancy.beta_limits).summary()


def identify_dynamics(robot: Robot, log, options=None):
    """The base inertial parameters and motor friction of ``robot`` from a motor log
    (``sixplusthree identify estimate``, without the files): the closed-loop regressor
    tau_a = G^T Y(q, v, a) pi plus Coulomb and viscous friction, its base parameters by QR, the
    encoder angles filtered and differentiated (zero-phase), weighted least squares. ``log``: a
    log CSV path (``t_s``, nine ``theta_*_rad``, nine ``tau_*_nm``; checked as the command checks
    it) or a :class:`~sixplusthree.identification.log.MotorLog`; ``options`` an
    :class:`~sixplusthree.identification.estimate.EstimateOptions` (cut-offs in Hz). Returns the
    :class:`~sixplusthree.identification.estimate.Estimate`: ``names``, ``beta`` (base parameters,
    SI), ``std``, ``residual_rms_nm`` (N m per motor), ``condition_number``.

    Example (a noise-free log of the exact model, 2 s at 500 Hz around the reference pose: the
    fit leaves no torque residual; about 15 s):

    >>> from sixplusthree.identification.synthetic import synthetic_log
    >>> robot = s3.load_robot("prototype")
    >>> t = np.arange(0.0, 2.0, 1 / 500)
    >>> w = 2 * np.pi * np.array([0.5, 0.7, 0.9, 0.6, 0.8, 1.0, 0.55, 0.75, 0.95])   # rad/s
    >>> th = s3.inverse_kinematics(robot, [0, 0, 0.35]) + 0.1 * np.sin(np.outer(t, w))
    >>> log, _ = synthetic_log(robot, t, th, 0.1 * w * np.cos(np.outer(t, w)), -0.1 * w**2 * np.sin(np.outer(t, w)),
    ...                        coulomb=0.1, viscous=0.02)
    >>> opts = s3.EstimateOptions(differentiation_cutoff_hz=100.0, zero_order_hold=False)
    >>> est = s3.identify_dynamics(robot, log, opts)
    >>> len(est.names), est.residual_rms_overall_nm < 1e-9
    (112, True)
    """
    from .identification.base import base_from_random_states
    from .identification.estimate import EstimateOptions, estimate
    from .identification.log import MotorLog, read_log
    from .identification.regressor import ClosedLoopRegressor

    motor_log = log if isinstance(log, MotorLog) else read_log(log)
    regressor = ClosedLoopRegressor(robot)
    return estimate(robot, motor_log, base_from_random_states(regressor), options or EstimateOptions(), regressor)
