"""The simulated robot (the plant) behind the one interface a controller may use.

:class:`Plant` is the protocol every simulator implements (this module's
:class:`PinocchioPlant`; the MuJoCo plant of :mod:`.mujoco_plant`). A controller
reads only :meth:`Plant.encoders` (int64 counts, 16384 per turn, Sec. IX) and writes only the
motor torques; the other readers (``theta``, ``platform_pose``, ...) are the ground truth that the
scenario runner logs, for the figures and the error measures.

:class:`PinocchioPlant` integrates the exact actuated model of the closed-loop robot
(``dynamics.exact.ActuatedDynamics``: M_a(q) theta'' + c_a(q, theta') + g_a(q) = tau + G^T Jp^T w,
the Lagrangian of the whole opened tree reduced onto the nine motor angles by q' = G theta') in
the actuated coordinates (theta, theta'), the state of a 9-DOF system. The passive joints are
not integrated: at every stage they are *assembled* from theta (:class:`ClosedAssembly`: the
2 kHz forward kinematics ``kinematics.forward_fast.FastForward`` warm-started from the previous
pose, then the five-bar and platform joints in closed form; Newton on the passive joints,
``model.assembly.solve_closure``, only if that residual exceeds 1e-10 m). So the loops are
closed to rounding (~1e-15 m) at every step, not held by a Baumgarte term, and there is no drift
to correct: that is why this route and not constrained forward dynamics of the 24-DOF tree
(``pin.constraintDynamics`` refuses the prototype's mimic joints anyway: Pinocchio 4.1 raises
"This algorithm does not support Joint Mimic type in the model").

Integrator: classical Runge-Kutta of order 4 on (theta, theta'), fixed step ``dt`` (0.5 ms,
2 kHz, by default), torque and wrench held over the step (zero-order hold, as a digital
controller applies them). Torques are saturated at the motors' peak torques of the closure
sidecar (``motors.<name>.torque_peak``). Optional friction per motor: viscous b theta' and a
Coulomb term tau_c tanh(theta' / v_s) (smoothed so that RK4 keeps its order).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np
import pinocchio as pin

from ..errors import AssemblyError, ForwardKinematicsError, ParameterError
from ..jit import jit
from ..kinematics.forward_fast import FastForward, assemble_in_place, assemble_kernel
from ..model.assembly import closure_residual, solve_closure
from ..orientation import quaternion_to_rotation
from .encoder import COUNTS_PER_TURN, nonzero_encoder_zeros, reading_counts

if TYPE_CHECKING:
    from ..model.loading import Robot

DEFAULT_DT = 5e-4  # s, the paper's 2 kHz controller period (Sec. XI)
POLISH_TOL = 1e-10  # m: above this closed-form residual, Newton polishes the passive joints


@runtime_checkable
class Plant(Protocol):
    """A simulated robot: nine motor torques in, encoder counts out (see the module doc)."""

    dt: float  # s, one step
    t: float  # s, simulated time

    def reset(self, q: np.ndarray) -> None:
        """Start at the assembled tree configuration q (nq,), zero velocity, t = 0."""

    def step(self, tau: np.ndarray, wrench: np.ndarray | None = None) -> None:
        """Advance by dt with motor torques tau (9,) N m (saturated by the plant) and an external
        wrench [f (N); m (N m)] (6,) at the platform frame origin, base axes."""

    def theta(self) -> np.ndarray:
        """(9,) motor angles, rad, paper order."""

    def theta_dot(self) -> np.ndarray:
        """(9,) motor velocities, rad/s."""

    def encoders(self) -> np.ndarray:
        """(9,) int64 encoder counts (16384 per turn)."""

    def platform_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """(p (3,) m, Q (3, 3)) of the platform frame."""

    def platform_twist(self) -> np.ndarray:
        """(6,) [p' (m/s); omega (rad/s)] of the platform frame, base axes."""

    def beta(self) -> np.ndarray:
        """(3,) redundant angles beta_i, rad."""

    def loop_drift(self) -> float:
        """Largest loop-closure error of the current configuration, m."""


@dataclass(frozen=True)
class Friction:
    """Motor friction, per motor (scalars broadcast): tau_f = b theta' + tau_c tanh(theta' / v_s)."""

    viscous: float | tuple = 0.0  # b, N m s/rad
    coulomb: float | tuple = 0.0  # tau_c, N m
    smoothing: float = 1e-3  # v_s, rad/s

    def torque(self, theta_dot: np.ndarray) -> np.ndarray:
        """Friction torque (9,) N m at motor velocities theta_dot (rad/s): viscous theta_dot + coulomb tanh(theta_dot / smoothing), which the plant subtracts from the motor torque."""
        b = np.broadcast_to(np.asarray(self.viscous, dtype=float), (9,))
        c = np.broadcast_to(np.asarray(self.coulomb, dtype=float), (9,))
        return b * theta_dot + c * np.tanh(theta_dot / self.smoothing)

    def __post_init__(self):
        for name in ("viscous", "coulomb"):
            v = np.asarray(getattr(self, name), dtype=float)
            if v.shape not in ((), (9,)) or not np.all(np.isfinite(v)) or np.any(v < 0):
                raise ParameterError(f"friction {name} must be one or nine finite values >= 0, got {v!r}")
        if not (self.smoothing > 0 and math.isfinite(self.smoothing)):
            raise ParameterError(f"friction smoothing must be > 0 rad/s, got {self.smoothing}")


def motor_table(robot: Robot, key: str) -> np.ndarray:
    """(9,) value ``key`` of the sidecar's ``motors`` block in paper order (torque_peak, ...)."""
    motors = robot.closure_data["motors"]
    return np.array([float(motors[n][key]) for n in robot.actuated_names])


class ClosedAssembly:
    """Tree configurations q of nine motor angles, closed to rounding, continuous in time.

    The platform pose and beta come from ``FastForward`` warm-started at the previous pose (so
    the assembly mode cannot jump); the passive leg joints follow in closed form: elbow from the
    direction of link i3 (E -> S), knee from the direction of link i5 (H -> G), with G the
    five-bar point of ``FastForward``. Owns its ``pin.Data``.
    """

    def __init__(self, robot: Robot, q0: np.ndarray, compiled: bool | None = None):
        self.robot = robot
        self.data = robot.create_data()
        self.fk = FastForward(robot.geometry, compiled=compiled)
        self.q = np.array(q0, dtype=float)
        iq = robot.model.joints[robot.root_joint].idx_q
        self._iq = iq
        jq = robot.joint_q_index
        self._elbow = [jq(f"leg{i + 1}_elbow") for i in range(3)]
        self._knee = [jq(f"leg{i + 1}_knee") for i in range(3)]
        self.p = self.q[iq : iq + 3].copy()
        self.Q = quaternion_to_rotation(self.q[iq + 3 : iq + 7])
        self._idx = np.concatenate([robot.actuated_q, robot.redundant_q, self._elbow, self._knee, [iq]]).astype(np.int64)
        self.residual = 0.0
        self.polished = 0  # how many times Newton had to polish the closed form (residual > 1e-10 m)

    def _passive_legs(self, th) -> None:
        fk, q = self.fk, self.q
        cos, sin, atan2 = math.cos, math.sin, math.atan2
        for i in range(3):
            l2, l6 = fk.l2[i], fk.l6[i]  # per leg
            t2, t3 = th[3 * i + 1], th[3 * i + 2]
            Ex, Ey = l2 * cos(t2), l2 * sin(t2)
            Hx, Hy = l6 * cos(t3), l6 * sin(t3)
            if fk.parallelogram[i] and fk.want_p[i]:
                Gx, Gy = Ex + Hx, Ey + Hy
            else:
                Gx, Gy = fk._fivebar_general(i, t3, Ex, Ey, Hx, Hy)
            # link i3 points from E away from G (s_i7 = -(l7/l3) s_i3)
            q[self._elbow[i]] = math.remainder(atan2(Ey - Gy, Ex - Gx) - t2, 2.0 * math.pi)
            q[self._knee[i]] = math.remainder(atan2(Gy - Hy, Gx - Hx) - t3, 2.0 * math.pi)

    def update(self, theta: np.ndarray, check: bool = True) -> np.ndarray:
        """Assemble at motor angles theta (9,) rad; returns the (internal) q. Raises AssemblyError
        when the forward kinematics fails (singular or unassemblable motor angles)."""
        robot, q = self.robot, self.q
        if self.fk.compiled:
            status, leg, it, p, Q = assemble_kernel(theta, self.p, self.Q, self.fk._consts, q, self._idx)
            if status:
                self.fail(status, leg)
            self.fk.iterations = it
            self.p, self.Q = p, Q
        else:
            self._assemble_python(theta)
        if check:
            e = closure_residual(robot, self.data, q, jacobian=False)
            self.check(float(np.max(np.abs(e))))
        return q

    def _assemble_python(self, theta: np.ndarray) -> None:
        robot, q = self.robot, self.q
        th = theta.tolist()
        try:
            p, Q, beta = self.fk.solve(th, self.p, self.Q)
        except ForwardKinematicsError as exc:
            raise AssemblyError(f"the simulated robot cannot assemble: {exc}") from exc
        q[robot.actuated_q] = theta
        q[robot.redundant_q] = beta
        self._passive_legs(th)
        iq = self._iq
        q[iq : iq + 3] = p
        q[iq + 3 : iq + 7] = pin.Quaternion(Q).coeffs()  # x y z w (3x faster than the batch helper here)
        self.p, self.Q = p, Q

    def fail(self, status: int, leg: int) -> None:
        """Raise the AssemblyError of a compiled assembly's failure status (and leg)."""
        try:
            self.fk._raise(status, leg)
        except ForwardKinematicsError as exc:
            raise AssemblyError(f"the simulated robot cannot assemble: {exc}") from exc

    def check(self, residual: float) -> bool:
        """Record the closure residual (m) of the current q; above 1e-10 m, polish the passive
        joints by Newton (``model.assembly.solve_closure``) and return True."""
        self.residual = residual
        if residual <= POLISH_TOL:
            return False
        self.polished += 1
        q2, self.residual, _ = solve_closure(self.robot, self.q, self.robot.passive_v, tol=1e-13)
        self.q[:] = q2
        return True


@jit
def _rk4_advance(X, a, s, h, p, Q, C, q, idx):
    """Classical RK4 bookkeeping after the acceleration a (9,) of stage s (1-4), in place on
    X (6, 9) = [theta, theta', sum of the stage velocities (1, 2, 2, 1), sum of the stage
    accelerations (1, 2, 2, 1), the stage's theta, the stage's theta']: the next stage's
    (theta, theta') or, after stage 4, the step's new state (also as the next stage). Then the
    configuration q at the next stage's theta (:func:`~sixplusthree.kinematics.forward_fast.
    assemble_in_place`, warm start p, Q). Returns (status, leg, iterations) of the assembly."""
    w = 1.0 if s == 1 or s == 4 else 2.0
    c = 0.5 * h if s < 3 else h
    for i in range(9):
        vs = X[5, i]
        if s == 1:
            X[2, i] = vs
            X[3, i] = a[i]
        else:
            X[2, i] += w * vs
            X[3, i] += w * a[i]
        if s < 4:
            X[4, i] = X[0, i] + c * vs
            X[5, i] = X[1, i] + c * a[i]
        else:
            X[0, i] = X[0, i] + (h / 6.0) * X[2, i]
            X[1, i] = X[1, i] + (h / 6.0) * X[3, i]
            X[4, i] = X[0, i]
            X[5, i] = X[1, i]
    return assemble_in_place(X[4], p, Q, C, q, idx)


class PlantBase:
    """What every simulator of the Plant protocol shares: the step ``dt`` (s, in (0, 0.01]), the
    motors' peak torques (``tau_max``) and encoder resolutions (``counts_per_turn``, 16384 where
    the sidecar has no ``encoder_counts``) of the closure sidecar, the checks of the inputs, the
    saturation of the torques (``last_tau``, ``saturated``) and the encoder reading."""

    def __init__(self, robot: Robot, dt: float):
        if not (isinstance(dt, (int, float)) and math.isfinite(dt) and 0.0 < dt <= 0.01):
            raise ParameterError(f"simulator step dt must be in (0, 0.01] s, got {dt!r}")
        self.robot = robot
        self.dt = float(dt)
        self.t = 0.0
        self.tau_max = motor_table(robot, "torque_peak")
        self._neg_tau_max = -self.tau_max
        try:
            self.counts_per_turn = motor_table(robot, "encoder_counts").astype(np.int64)
        except KeyError:
            self.counts_per_turn = np.full(9, COUNTS_PER_TURN, dtype=np.int64)
        self.encoder_zero = nonzero_encoder_zeros(robot.geometry)  # (9,) rad or None: readings = joint angles + zeros
        self.last_tau = np.zeros(9)  # the saturated torque applied in the last step
        self.saturated = np.zeros(9, dtype=bool)

    def _checked_configuration(self, q) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        if q.shape != (self.robot.nq,) or not np.all(np.isfinite(q)):
            raise ValueError(f"reset needs a finite tree configuration of size {self.robot.nq}")
        return q

    def _saturate(self, tau) -> np.ndarray:
        """tau (9,) N m checked and clipped at the peak torques (recorded in last_tau, saturated)."""
        tau = np.asarray(tau, dtype=float)
        # a finite sum means finite terms (nan and inf propagate): cheaper than isfinite, which
        # decides only when the sum is not finite (huge finite torques can overflow it)
        if tau.shape != (9,) or (not math.isfinite(tau.sum()) and not np.all(np.isfinite(tau))):
            raise ValueError(f"tau must be 9 finite torques (N m), got {tau!r}")
        tau_s = np.minimum(np.maximum(tau, self._neg_tau_max), self.tau_max)
        self.saturated = tau_s != tau
        self.last_tau = tau_s
        return tau_s

    @staticmethod
    def _checked_wrench(wrench) -> np.ndarray | None:
        """The wrench [f; m] (6,) checked; None for None or all zeros."""
        if wrench is None:
            return None
        wrench = np.asarray(wrench, dtype=float)
        if wrench.shape != (6,) or (not math.isfinite(wrench.sum()) and not np.all(np.isfinite(wrench))):
            raise ValueError(f"wrench must be 6 finite values [f; m], got {wrench!r}")
        return wrench if wrench.any() else None

    def encoders(self) -> np.ndarray:
        """(9,) int64 encoder counts of the motor angles' readings (joint angle + the set's
        encoder zero, :func:`~.encoder.reading_counts`)."""
        return reading_counts(self.theta(), self.encoder_zero, self.counts_per_turn)


class PinocchioPlant(PlantBase):
    """The closed-loop robot simulated on the exact actuated model (see the module doc).

    ``robot`` from ``model.loading.load_robot``; ``dt`` the step (s); ``friction`` a
    :class:`Friction` or None; ``mounting`` "upright" or "inverted" (gravity of
    ``dynamics.gravity.gravity_vector``); ``gravity=False`` switches gravity off (energy checks).
    ``route`` "fast" (default: ``ActuatedDynamics`` and ``FastForward`` on their compiled or
    numpy batch routes, the closure residual of each step taken from the evaluation that the
    next step needs anyway; compiled, a stage is crba, nonLinearEffects, two kernels of
    ``ActuatedDynamics.stage`` and one kernel for the RK4 bookkeeping and the next assembly) or "reference" (the frame-by-frame dynamics, the Python-float
    forward kinematics and a separate residual check, as first written): the same trajectories
    to rounding (tests/test_simulation.py).
    """

    def __init__(self, robot: Robot, dt: float = DEFAULT_DT, friction: Friction | None = None, mounting: str = "upright",
                 gravity: bool = True, route: str = "fast"):
        from ..dynamics import kernels
        from ..dynamics.exact import ActuatedDynamics

        if route not in ("fast", "reference"):
            raise ValueError(f"route must be 'fast' or 'reference', got {route!r}")
        super().__init__(robot, dt)
        self.route = route
        self.friction = friction
        self.mounting = mounting
        self.gravity = bool(gravity)
        self.dyn = ActuatedDynamics(robot, mounting=mounting, route="fast" if route == "fast" else "reference")
        self._solve = kernels.solve if (route == "fast" and kernels.HAVE_NUMBA) else np.linalg.solve
        # compiled route: every stage in ActuatedDynamics.stage (gravity through the model's own,
        # zero when off), the step-end stage's terms kept for the next step's first stage
        self._stage_dyn = None
        if route == "fast" and self.dyn.route == "compiled":
            self._stage_dyn = self.dyn
            if not self.gravity:
                self._stage_dyn = ActuatedDynamics(robot, mounting=mounting, route="compiled")
                self._stage_dyn.model.gravity = pin.Motion.Zero()
        self._stage_terms = None  # (M_a, c_a + g_a, G, Jp) at the current state (compiled route)
        self._X = np.zeros((6, 9))  # RK4 state of the compiled route (see _rk4_advance)
        self._zero_tau = np.zeros(9)
        self._theta = np.zeros(9)
        self._theta_dot = np.zeros(9)
        self._assembly: ClosedAssembly | None = None
        self._terms = None  # actuated terms at the current state (lazy)

    # ----------------------------------------------------------------- protocol
    def reset(self, q: np.ndarray, theta_dot: np.ndarray | None = None) -> None:
        """The protocol's reset; ``theta_dot`` (9,) rad/s optionally starts with a velocity."""
        q = self._checked_configuration(q)
        self._assembly = ClosedAssembly(self.robot, q, compiled=None if self.route == "fast" else False)
        self._theta = q[self.robot.actuated_q].copy()
        self._theta_dot = np.zeros(9) if theta_dot is None else np.array(theta_dot, dtype=float).reshape(9)
        self._assembly.update(self._theta)
        self._terms = None
        if self._stage_dyn is not None:
            self._end_stage()
        self.t = 0.0

    def _terms_now(self):
        """The actuated terms at the current state, evaluated once per step: they serve the
        first RK4 stage of the next step and ``platform_twist`` (G)."""
        if self._terms is None:
            self._terms = self.dyn.evaluate(self._assembly.q, self._theta_dot)
        return self._terms

    def _end_stage(self) -> None:
        """The stage at the current (assembled) state with zero torque: its terms serve the next
        step's first stage, the twist and the energy; its residual is the loop drift (above 1e-10 m
        Newton polishes q and the stage is evaluated again there)."""
        dyn = self._stage_dyn
        dyn.stage(self._assembly.q, self._theta_dot, self._zero_tau, None, jacobian=True)
        if self._assembly.check(dyn.residual):
            dyn.stage(self._assembly.q, self._theta_dot, self._zero_tau, None, jacobian=True)
        self._stage_terms = dyn.stage_terms()

    def _step_compiled(self, tau_s: np.ndarray, wrench) -> None:
        """RK4 on the compiled route: stage 1 from the kept terms, stages 2-4 by
        ``ActuatedDynamics.stage``; after each stage one kernel (:func:`_rk4_advance`) does the
        RK4 bookkeeping and assembles the next stage's configuration."""
        h, fr, dyn, asm = self.dt, self.friction, self._stage_dyn, self._assembly
        X, q, p, Q, C, idx = self._X, asm.q, asm.p, asm.Q, asm.fk._consts, asm._idx
        X[0] = self._theta
        X[1] = self._theta_dot
        X[5] = self._theta_dot
        a = dyn.terms_acceleration(self._stage_terms, tau_s if fr is None else tau_s - fr.torque(X[5]), wrench)
        for s in (1, 2, 3, 4):
            if s > 1:
                a = dyn.stage(q, X[5], tau_s if fr is None else tau_s - fr.torque(X[5]), wrench)
            status, leg, it = _rk4_advance(X, a, s, h, p, Q, C, q, idx)
            if status:
                asm.fail(status, leg)
            asm.fk.iterations = it
        self._theta, self._theta_dot = X[0].copy(), X[1].copy()
        self._end_stage()
        self.t += h

    def _accel(self, theta: np.ndarray, theta_dot: np.ndarray, tau: np.ndarray, wrench, terms=None) -> np.ndarray:
        if terms is None:
            q = self._assembly.update(theta, check=False)
            terms = self.dyn.evaluate(q, theta_dot)
        else:
            q = self._assembly.q
        rhs = tau - terms.c
        if self.gravity:
            rhs = rhs - terms.g
        if self.friction is not None:
            rhs = rhs - self.friction.torque(theta_dot)
        if wrench is not None:
            Jp = self._platform_jacobian(q)
            rhs = rhs + terms.G.T @ (Jp.T @ wrench)
        return self._solve(terms.M, rhs)

    def _platform_jacobian(self, q: np.ndarray) -> np.ndarray:
        """6 x nv Jacobian [linear; angular] of the platform frame, base axes (the one the last
        ``evaluate`` at q computed)."""
        return self.dyn.platform_jacobian(q)

    def step(self, tau: np.ndarray, wrench: np.ndarray | None = None) -> None:
        """Advance by dt with motor torques tau (9,) N m (saturated) and an optional wrench [f; m] (N, N m) at the platform frame origin, base axes."""
        if self._assembly is None:
            raise RuntimeError("call reset(q) before step()")
        tau_s = self._saturate(tau)
        wrench = self._checked_wrench(wrench)
        if self._stage_dyn is not None:
            return self._step_compiled(tau_s, wrench)
        h = self.dt
        x, v = self._theta, self._theta_dot
        a1 = self._accel(x, v, tau_s, wrench, self._terms_now())
        x2, v2 = x + 0.5 * h * v, v + 0.5 * h * a1
        a2 = self._accel(x2, v2, tau_s, wrench)
        x3, v3 = x + 0.5 * h * v2, v + 0.5 * h * a2
        a3 = self._accel(x3, v3, tau_s, wrench)
        x4, v4 = x + h * v3, v + h * a3
        a4 = self._accel(x4, v4, tau_s, wrench)
        self._theta = x + (h / 6.0) * (v + 2.0 * v2 + 2.0 * v3 + v4)
        self._theta_dot = v + (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
        self._terms = None
        if self.route == "reference":
            self._assembly.update(self._theta, check=True)
        else:
            # the next step's first stage needs the terms here anyway; they carry the residual
            self._assembly.update(self._theta, check=False)
            self._terms = self.dyn.evaluate(self._assembly.q, self._theta_dot)
            if self._assembly.check(self.dyn.residual):
                self._terms = None  # q was polished: evaluate again there
        self.t += h

    def theta(self) -> np.ndarray:
        """(9,) motor angles, rad, paper order."""
        return self._theta.copy()

    def theta_dot(self) -> np.ndarray:
        """(9,) motor velocities, rad/s."""
        return self._theta_dot.copy()

    def platform_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """(p (3,) m, Q (3, 3)) of the platform frame."""
        return self._assembly.p.copy(), self._assembly.Q.copy()

    def platform_twist(self) -> np.ndarray:
        """(6,) [p' (m/s); omega (rad/s)] of the platform frame, base axes."""
        if self._stage_terms is not None:
            _, _, G, Jp = self._stage_terms
            return Jp @ (G @ self._theta_dot)
        return self._platform_jacobian(self._assembly.q) @ (self._terms_now().G @ self._theta_dot)

    def beta(self) -> np.ndarray:
        """(3,) redundant angles beta_i, rad."""
        return self._assembly.q[self.robot.redundant_q].copy()

    def loop_drift(self) -> float:
        """Largest loop-closure error of the current configuration, m."""
        return self._assembly.residual

    # ----------------------------------------------------------------- extras (not in the protocol)
    def configuration(self) -> np.ndarray:
        """The current tree configuration q (nq,), closed."""
        return self._assembly.q.copy()

    def kinetic_energy(self) -> float:
        """1/2 theta'^T M_a theta' (J)."""
        M = self._stage_terms[0] if self._stage_terms is not None else self._terms_now().M
        return 0.5 * float(self._theta_dot @ M @ self._theta_dot)
