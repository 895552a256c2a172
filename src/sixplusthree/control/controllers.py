"""The controllers of Sec. X: per-leg computed torque (eq. 43) and the collaborative mode
(eq. 44 with Algorithm 1 and the double-threshold switch of Sec. X-C).

A controller sees the robot only through the nine encoder counts (``cycle(counts)`` returns
the nine motor torques); it has its own copy of the models it needs: the paper's leg model
(``dynamics.leg.LegModel``: M_i, tau_gi of eq. 42, link masses plus 1/3 of the end-effector at
the tip of each leg), the 2 kHz forward kinematics (``FastForward``, warm-started at the
previous cycle) and the float inverse kinematics (:class:`~sixplusthree.kinematics.inverse_fast.FastInverse`).

Torque law per leg i (theta_i, w_i the measured angles and filtered velocities):

* position control, eq. (43): tau_i = M_i [theta_d'' + Kv (theta_d' - w_i) + Kp (theta_d - theta_i)] + tau_gi;
* collaborative mode, eq. (44): the same without theta_d'', plus the small damping -D w_i of
  Figs. 12-13, which acts in this mode only.

Gains: Kp = omega_n^2, Kv = 2 zeta omega_n (the closed loop of each motor is then
e'' + 2 zeta omega_n e' + omega_n^2 e = 0 where the leg model is exact); defaults omega_n =
2 pi 10 Hz, zeta = 1 (critically damped, 10 Hz bandwidth): Kp = 3948 s^-2, Kv = 125.7 s^-1.
Position errors are wrapped to (-pi, pi]. While a virtual wall acts, the collaborative PD uses
``wall_gains`` (25 Hz by default, our choice): the wall's stiffness is Kp times the inertia the
leg model gives the motion into the wall, and the 10 Hz loop alone is too soft to stop a hand
pushing 30 N within 5 mm.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..errors import AssemblyError, ForwardKinematicsError, ParameterError, UnreachablePoseError
from ..jit import HAVE_NUMBA, jit
from ..kinematics.forward_fast import FastForward
from ..kinematics.inverse_fast import FastInverse
from ..kinematics.redundancy import SINGULARITY_AVOIDANCE_BETA
from ..simulation.encoder import angle_from_counts, nonzero_encoder_zeros
from .estimation import DifferenceFilter
from .switch import POSITION_CONTROL, USER_GUIDANCE, DoubleThresholdSwitch, SwitchThresholds
from .trajectory import Reference
from .walls import VirtualWalls

if TYPE_CHECKING:
    from ..model.loading import Robot

_TWO_PI = 2.0 * math.pi
REDUNDANCY_MODES = ("singularity_avoidance", "gripper")


def wrap(a: np.ndarray) -> np.ndarray:
    """Angles (rad) wrapped into [-pi, pi)."""
    return a - _TWO_PI * np.floor((a + math.pi) / _TWO_PI)


@jit
def _front(counts, scale, zero, theta, f1_prev, f1_val, a1, g1, f2_prev, f2_val, a2, g2):
    """theta = counts * scale - zero (the readings' joint angles), then the two DifferenceFilter
    updates of theta in place (the numpy route's arithmetic, element by element: equal to the
    last bit)."""
    for j in range(9):
        x = counts[j] * scale - zero[j]
        theta[j] = x
        f1_val[j] = f1_val[j] * a1 + g1 * (x - f1_prev[j])
        f1_prev[j] = x
        f2_val[j] = f2_val[j] * a2 + g2 * (x - f2_prev[j])
        f2_prev[j] = x


@jit
def _follow(out, theta):
    """theta + wrap(out - theta): the IK angles on the turn of the measurement (a new array)."""
    theta_d = np.empty(9)
    for j in range(9):
        a = out[j] - theta[j]
        theta_d[j] = theta[j] + (a - _TWO_PI * math.floor((a + math.pi) / _TWO_PI))
    return theta_d


@jit
def _guidance_errors(theta_d, theta, w, r_prev, r_val, a, g, e, de):
    """The reference-rate filter's update of theta_d in place, e = wrap(theta_d - theta) and
    de = rate - w (into e, de)."""
    for j in range(9):
        x = theta_d[j]
        r_val[j] = r_val[j] * a + g * (x - r_prev[j])
        r_prev[j] = x
        b = x - theta[j]
        e[j] = b - _TWO_PI * math.floor((b + math.pi) / _TWO_PI)
        de[j] = r_val[j] - w[j]


@jit
def _damp(tau, damping, w):
    """tau -= damping * w in place."""
    for j in range(9):
        tau[j] -= damping * w[j]


@dataclass(frozen=True)
class Gains:
    """omega_n (rad/s) and zeta of every motor loop; Kp = omega_n^2, Kv = 2 zeta omega_n."""

    bandwidth_hz: float = 10.0
    damping_ratio: float = 1.0

    def __post_init__(self):
        for name in ("bandwidth_hz", "damping_ratio"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ParameterError(f"gain {name} must be a finite number >= 0, got {v!r}")

    @property
    def kp(self) -> float:
        """Proportional gain (1/s^2): (2 pi bandwidth)^2."""
        return (2.0 * math.pi * self.bandwidth_hz) ** 2

    @property
    def kv(self) -> float:
        """Derivative gain (1/s): 2 zeta (2 pi bandwidth)."""
        return 2.0 * self.damping_ratio * 2.0 * math.pi * self.bandwidth_hz


@dataclass(frozen=True)
class ControllerOptions:
    """Everything a controller is tuned by. Units rad, s, N m."""

    gains: Gains = Gains()  # the legs' PD: position control, eq. (43)
    # the PD of user guidance, eq. (44) (None: ``gains``). Its error theta_d - theta comes from FK then
    # IK, so it is a self-motion that drives beta back to its target: it sets how fast beta follows
    # and does not stiffen the platform (the user feels the beta-free inertia at any gain)
    guidance_gains: Gains | None = None
    velocity_cutoff_hz: float = 50.0  # filter of the encoder difference used in the D term (see estimation)
    switch_cutoff_hz: float = 20.0  # slower filter of the velocities the switch reads
    damping: float = 0.05  # N m s/rad per motor, collaborative mode only (Figs. 12-13)
    thresholds: SwitchThresholds = SwitchThresholds()
    walls: VirtualWalls | None = None
    wall_gains: Gains = Gains(bandwidth_hz=25.0)  # the PD while a wall acts: the wall's stiffness (ours)
    redundancy: str = "singularity_avoidance"  # beta -> 90 deg, or "gripper": keep beta_1, beta_3
    coriolis: bool = False  # eq. (42) drops c_i; True adds the leg model's c_i (eq. 41)
    mounting: str = "upright"
    counts_per_turn: int = 16384

    def __post_init__(self):
        if self.redundancy not in REDUNDANCY_MODES:
            raise ParameterError(f"redundancy must be one of {REDUNDANCY_MODES}, got {self.redundancy!r}")
        if not (self.damping >= 0 and math.isfinite(self.damping)):
            raise ParameterError(f"damping must be >= 0 N m s/rad, got {self.damping}")


class LegTorqueLaw:
    """Eqs. (43)-(44) for the three legs with the paper's leg model (owns its LegModel).

    Without the leg model's c_i (eq. 42, the default) and where numba is installed, the three
    legs' M_i u + tau_gi are one compiled kernel (:func:`~sixplusthree.dynamics.kernels.leg_torques`,
    equal to ``LegModel.evaluate`` to rounding, tests/test_control_parts.py); ``compiled=False``
    keeps the route through ``LegModel.evaluate``."""

    def __init__(self, robot: Robot, options: ControllerOptions, compiled: bool | None = None):
        from ..dynamics import kernels
        from ..dynamics.leg import LegModel

        self.model = LegModel(robot, mounting=options.mounting)
        self.kp = options.gains.kp
        self.kv = options.gains.kv
        self.coriolis = options.coriolis
        self.tau = np.zeros(9)
        # eq. (42) without c_i: the three legs in one compiled kernel (kernels.leg_torques)
        want = kernels.HAVE_NUMBA if compiled is None else bool(compiled and kernels.HAVE_NUMBA)
        self.compiled = want and not self.coriolis
        self._kernel = kernels.leg_torques
        self._tables = kernels.leg_tables(self.model.models, self.model.l2, self.model.l5, self.model.l6,
                                          self.model.l7) if self.compiled else None
        self._zero = np.zeros(9)

    def torques(self, theta: np.ndarray, w: np.ndarray, e: np.ndarray, de: np.ndarray,
                acc: np.ndarray | None = None, gains: Gains | None = None,
                feedforward: np.ndarray | None = None) -> np.ndarray:
        """tau (9,) for measured theta, velocity w, errors e = theta_d - theta, de = theta_d' - w,
        feed-forward acc = theta_d'' (None: eq. 44), ``gains`` instead of the options' (walls);
        ``feedforward`` (9,) N m, a planned torque (an exported trajectory's M_a theta'' + c_a + g_a)
        in place of the leg model's M_i theta_d'' + tau_gi (+ c_i): tau = tau_ff + M_i (Kp e + Kv de).
        Returns the internal array."""
        if self.compiled:
            kp, kv = (self.kp, self.kv) if gains is None else (gains.kp, gains.kv)
            status = self._kernel(theta, e, de, self._zero if acc is None else acc, kp, kv, self._tables, self.tau)
            if status:  # the Python route raises the leg model's AssemblyError with its message
                leg = (status - 1) % 3
                self.model.evaluate(leg, theta[3 * leg:3 * leg + 3])
                raise AssemblyError(f"the five-bar of leg {leg + 1} cannot close or is singular")
            return self.tau
        if gains is None:
            u = self.kp * e + self.kv * de
        else:
            u = gains.kp * e + gains.kv * de
        if acc is not None:
            u += acc
        tau = self.tau
        ev = self.model.evaluate
        coriolis = self.coriolis and feedforward is None
        for i in range(3):
            s = slice(3 * i, 3 * i + 3)
            terms = ev(i, theta[s], w[s] if coriolis else None)
            tau[s] = terms.M @ u[s] + (terms.tau_g if feedforward is None else feedforward[s])
            if coriolis:
                tau[s] += terms.c
        return tau


class PositionController:
    """Trajectory tracking by eq. (43): theta_d, theta_d', theta_d'' of a sampled
    :class:`~.trajectory.Reference`, one sample per cycle (held after its end).

    ``feedforward`` (N, 9) N m, one row per sample: the planned torques of an exported motor
    trajectory, played as a real-time controller would: tau = tau_ff + M_i (Kp e + Kv e') per leg
    (the leg model's M_i theta_d'' + tau_gi replaced by the file's torque)."""

    mode = POSITION_CONTROL

    def __init__(self, robot: Robot, reference: Reference, options: ControllerOptions = ControllerOptions(),
                 feedforward: np.ndarray | None = None):
        self.options = options
        self.ref = reference
        if feedforward is not None and np.shape(feedforward) != (len(reference), 9):
            raise ParameterError(f"feed-forward torques of shape {np.shape(feedforward)}: expected ({len(reference)}, 9), "
                                 "one row of nine torques per reference sample")
        self.feedforward = feedforward
        self.law = LegTorqueLaw(robot, options)
        self.dt = reference.dt
        self.vel = DifferenceFilter(9, self.dt, options.velocity_cutoff_hz)
        self.cpt = options.counts_per_turn
        self.geometry = robot.geometry
        self._offset = nonzero_encoder_zeros(robot.geometry) is not None
        self.k = 0
        self.theta_d = reference.theta[0].copy()

    def angles(self, counts: np.ndarray) -> np.ndarray:
        """Joint angles (9,) rad of encoder counts: readings, then
        :meth:`~sixplusthree.geometry.RobotGeometry.joint_angles` (the set's encoder zeros)."""
        theta = angle_from_counts(counts, self.cpt)
        return self.geometry.joint_angles(theta) if self._offset else theta

    def reset(self, counts: np.ndarray) -> None:
        """Start at the reference's first sample, the velocity filter at the motor angles of ``counts``."""
        self.vel.reset(self.angles(counts))
        self.k = 0

    def cycle(self, counts: np.ndarray) -> np.ndarray:
        """One control period: the motor torques (9,) N m of eq. (43) from the encoder counts (9,)."""
        theta = self.angles(counts)
        w = self.vel.update(theta)
        k = min(self.k, len(self.ref) - 1)
        self.k += 1
        self.theta_d = self.ref.theta[k]
        e = wrap(self.theta_d - theta)
        if self.feedforward is not None:
            return self.law.torques(theta, w, e, self.ref.theta_dot[k] - w, feedforward=self.feedforward[k])
        return self.law.torques(theta, w, e, self.ref.theta_dot[k] - w, self.ref.theta_ddot[k])


class CollaborativeController:
    """Algorithm 1 with the double-threshold switch (Sec. X-B, X-C), one call per period.

    Each cycle: motor angles from the counts; the platform pose and beta by the forward
    kinematics; the virtual walls; beta_new = 90 deg (singularity avoidance) or, in ``gripper``
    mode, (beta_1, 90 deg, beta_3) with beta_1, beta_3 as the user holds them; the switch; in
    user guidance the reference is the inverse kinematics of (p_new, Q_new, beta_new), in
    position control the previous reference is held; then eq. (44) (plus the damping in guidance).
    """

    def __init__(self, robot: Robot, dt: float, p0: np.ndarray, Q0: np.ndarray,
                 options: ControllerOptions = ControllerOptions(), compiled: bool | None = None):
        self.options = options
        # where numba is installed the cycle's small array steps (counts to angles, the filters,
        # the wrapped errors) are three compiled loops; ``compiled=False`` keeps the numpy route
        self.compiled = HAVE_NUMBA if compiled is None else bool(compiled and HAVE_NUMBA)
        self.dt = float(dt)
        self.law = LegTorqueLaw(robot, options)
        self.fk = FastForward(robot.geometry, compiled=self.compiled)
        self.ik = FastInverse(robot.geometry, compiled=self.compiled)
        self.walls = options.walls
        self.switch = DoubleThresholdSwitch(options.thresholds, dt)
        self.switch.compiled = self.switch.compiled and self.compiled
        self.vel = DifferenceFilter(9, dt, options.velocity_cutoff_hz)
        self.vel_switch = DifferenceFilter(9, dt, options.switch_cutoff_hz)
        self.ref_rate = DifferenceFilter(9, dt, options.velocity_cutoff_hz)
        self.cpt = options.counts_per_turn
        self.geometry = robot.geometry
        self._offset = nonzero_encoder_zeros(robot.geometry) is not None
        self._encoder_zero = np.array(robot.geometry.encoder_zero if self._offset else np.zeros(9), dtype=float)
        self.p = np.asarray(p0, dtype=float).copy()
        self.Q = np.asarray(Q0, dtype=float).copy()
        self.beta = np.zeros(3)
        self.gripper = options.redundancy == "gripper"
        lo, hi = robot.params.redundancy.beta_limits
        self.beta_limits = (float(lo), float(hi))
        self.theta_d = np.zeros(9)
        self.mode = POSITION_CONTROL
        self.wall_active = False
        self.ik_failures = 0
        self._zeros = np.zeros(9)
        self._scale = 2.0 * math.pi / float(self.cpt)
        self._e = np.zeros(9)
        self._de = np.zeros(9)

    def reset(self, counts: np.ndarray) -> None:
        """Start in position control holding the motor angles of ``counts`` (the platform pose by
        the forward kinematics), the filters at rest."""
        theta = self.angles(counts)
        self.vel.reset(theta)
        self.vel_switch.reset(theta)
        self.ref_rate.reset(theta)
        self.theta_d = theta.copy()
        self.p, self.Q, self.beta = self.fk.solve(theta, self.p, self.Q)
        self.switch.reset()
        self.mode = POSITION_CONTROL

    def angles(self, counts: np.ndarray) -> np.ndarray:
        """Joint angles (9,) rad of encoder counts: readings, then
        :meth:`~sixplusthree.geometry.RobotGeometry.joint_angles` (the set's encoder zeros)."""
        theta = angle_from_counts(counts, self.cpt)
        return self.geometry.joint_angles(theta) if self._offset else theta

    def _beta_new(self, beta: np.ndarray) -> np.ndarray:
        b = np.array(SINGULARITY_AVOIDANCE_BETA, dtype=float)
        if self.gripper:
            lo, hi = self.beta_limits
            b[0] = min(max(float(beta[0]), lo), hi)
            b[2] = min(max(float(beta[2]), lo), hi)
        return b

    def cycle(self, counts: np.ndarray) -> np.ndarray:
        """One control period of the collaborative mode: the motor torques (9,) N m of eq. (44) and
        Algorithm 1 (switch, walls, beta) from the encoder counts (9,)."""
        if self.compiled:
            theta = np.empty(9)
            f1, f2 = self.vel, self.vel_switch
            _front(np.asarray(counts), self._scale, self._encoder_zero, theta, f1.prev, f1.value, f1.a, (1.0 - f1.a) / f1.dt,
                   f2.prev, f2.value, f2.a, (1.0 - f2.a) / f2.dt)
            w, ws = f1.value, f2.value
        else:
            theta = self.angles(counts)
            w = self.vel.update(theta)
            ws = self.vel_switch.update(theta)
        try:
            self.p, self.Q, self.beta = self.fk.solve(theta, self.p, self.Q)
            fk_ok = True
        except ForwardKinematicsError:
            fk_ok = False
        previous = self.mode
        mode = self.switch.update_from(self.theta_d, theta, ws)
        if mode == USER_GUIDANCE and fk_ok:
            p_new, Q_new = self.p, self.Q
            self.wall_active = False
            if self.walls is not None:
                p_new, Q_new, self.wall_active = self.walls.apply(self.p, self.Q)
            try:
                out = self.ik.solve(p_new, Q_new, self._beta_new(self.beta))
                # the IK angles are wrapped; keep the reference on the turn of the measurement
                if self.compiled:
                    self.theta_d = _follow(out, theta)
                else:
                    self.theta_d = theta + wrap(np.array(out) - theta)
            except UnreachablePoseError:
                self.ik_failures += 1  # keep the previous output (Algorithm 1's else branch)
            if previous != USER_GUIDANCE:
                self.ref_rate.reset(self.theta_d, w)  # no spike from the jump of the reference
            if self.compiled:
                r = self.ref_rate
                e, de = self._e, self._de
                _guidance_errors(self.theta_d, theta, w, r.prev, r.value, r.a, (1.0 - r.a) / r.dt, e, de)
            else:
                rate = self.ref_rate.update(self.theta_d)
                e, de = wrap(self.theta_d - theta), rate - w
            gains = self.options.wall_gains if self.wall_active else self.options.guidance_gains
            tau = self.law.torques(theta, w, e, de, gains=gains)
            if self.compiled:
                _damp(tau, self.options.damping, w)
            else:
                tau -= self.options.damping * w
        else:
            if previous == USER_GUIDANCE:
                self.ref_rate.reset(self.theta_d)  # held reference: theta_d' = 0
            tau = self.law.torques(theta, w, wrap(self.theta_d - theta), self._zeros - w)
        self.mode = mode
        return tau
