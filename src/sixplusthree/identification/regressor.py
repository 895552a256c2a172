"""The closed-loop torque regressor: the nine motor torques linear in the dynamic parameters.

The tree dynamics of the opened tree are linear in the ten dynamic parameters of every body,
tau_tree = Y(q, v, a) pi (Pinocchio's convention: pi_j = ``model.inertias[j].toDynamicParameters()``
= [m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz], the inertia at the joint frame
origin, in joint axes). Projected on the closed loops by the actuation map G (as
:mod:`sixplusthree.dynamics.exact`: v = G theta', a = G theta'' + G' theta', the loop forces
vanish through G^T), the motor torques are

    tau_a = G^T Y(q, v, a) pi + J_r theta'' + F_c tanh(theta' / eps) + F_v theta',

with J_r the rotor inertia of each motor (``model.armature`` of its joint; on a motor joint
(G^T diag(armature) a)_k = J_r,k theta''_k because G[actuated] = I and the bias acceleration has
no actuated part), F_c the Coulomb and F_v the viscous friction of each motor, and a smooth sign
tanh(theta' / eps), eps = :data:`COULOMB_SMOOTHING` rad/s by default (0.1 rad/s: the
simulated truth uses the same smoothing; with a sharper sign, 1e-3 rad/s, the friction's slope
F_c / eps = 100 N m s/rad makes the 0.5 ms Runge-Kutta step of the simulator unstable near
zero speed, the motor velocity chatters through zero and no smooth model fits those samples).

``pin.computeJointTorqueRegressor`` refuses the prototype's mimic joints (the gripper jaws) and
leaves out ``model.armature`` (so does ``jointBodyRegressor``), so Y is built body by body: after
``rnea(q, v, a)`` (which fills the body velocities ``data.v`` and the accelerations with gravity
``data.a_gf``, in joint axes), body j contributes J_j^T ``bodyRegressor(v_j, a_gf_j)`` (J_j its
LOCAL joint Jacobian, exact with mimic joints: the jaw's columns land on its driving beta joint
with the mimic ratio). On the model without mimic joints
this equals ``computeJointTorqueRegressor`` (tested), and on both models Y_a pi equals the torque
of :class:`~sixplusthree.dynamics.exact.ActuatedDynamics` (tested, 1e-10 relative).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ..dynamics.exact import ActuatedDynamics

if TYPE_CHECKING:
    from ..model.loading import Robot

#: names of the ten dynamic parameters of a body, Pinocchio's order (kg, kg m, kg m^2)
INERTIAL_NAMES = ("m", "mx", "my", "mz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")
#: default smoothing velocity of the Coulomb sign, rad/s (see the module doc)
COULOMB_SMOOTHING = 0.1


def body_names(model: pin.Model) -> list[str]:
    """The name of each moving body j = 1 .. njoints-1: the first URDF link carried by joint j
    (its child link, e.g. ``leg1_link2``); the joint name where the joint carries no link frame."""
    names = []
    for j in range(1, model.njoints):
        link = next((f.name for f in model.frames if f.type == pin.FrameType.BODY and f.parentJoint == j), None)
        names.append(link or model.names[j])
    return names


@dataclass(frozen=True)
class ParameterLayout:
    """The columns of the regressor: 10 per body, then 9 rotor inertias (kg m^2), 9 Coulomb
    frictions (N m) and 9 viscous frictions (N m s/rad), motors in the paper's order."""

    bodies: tuple[str, ...]
    motors: tuple[str, ...]

    @property
    def n_inertial(self) -> int:
        """Number of inertial columns, 10 per body."""
        return 10 * len(self.bodies)

    @property
    def n(self) -> int:
        """Number of columns: the inertial ones and 3 per motor."""
        return self.n_inertial + 3 * len(self.motors)

    @property
    def rotor(self) -> slice:
        """The columns of the nine rotor inertias, kg m^2."""
        return slice(self.n_inertial, self.n_inertial + 9)

    @property
    def coulomb(self) -> slice:
        """The columns of the nine Coulomb frictions, N m."""
        return slice(self.n_inertial + 9, self.n_inertial + 18)

    @property
    def viscous(self) -> slice:
        """The columns of the nine viscous frictions, N m s/rad."""
        return slice(self.n_inertial + 18, self.n_inertial + 27)

    def names(self) -> list[str]:
        """``body.param`` for the inertial columns, ``motor.rotor``, ``motor.coulomb``,
        ``motor.viscous`` for the motor columns."""
        out = [f"{b}.{p}" for b in self.bodies for p in INERTIAL_NAMES]
        for kind in ("rotor", "coulomb", "viscous"):
            out += [f"{m}.{kind}" for m in self.motors]
        return out


def parameter_vector(model: pin.Model, robot: Robot, coulomb=0.0, viscous=0.0) -> np.ndarray:
    """pi (layout.n,) of a model: the bodies' dynamic parameters, the rotor inertias of the nine
    motor joints (``model.armature``), Coulomb (N m) and viscous (N m s/rad) friction (one or
    nine values)."""
    inertial = np.concatenate([model.inertias[j].toDynamicParameters() for j in range(1, model.njoints)])
    rotor = np.asarray(model.armature)[robot.actuated_v]
    fc = np.broadcast_to(np.asarray(coulomb, dtype=float), (9,))
    fv = np.broadcast_to(np.asarray(viscous, dtype=float), (9,))
    return np.concatenate([inertial, rotor, fc, fv])


def set_parameters(model: pin.Model, robot: Robot, pi: np.ndarray) -> None:
    """Write the inertial and rotor parts of pi into ``model`` (inertias, armature); the inverse
    of :func:`parameter_vector` for those columns. Raises ValueError for an inertia Pinocchio
    cannot represent (it does not check physical consistency)."""
    for k, j in enumerate(range(1, model.njoints)):
        model.inertias[j] = pin.Inertia.FromDynamicParameters(np.asarray(pi[10 * k : 10 * k + 10], dtype=float))
    arm = np.array(model.armature)
    arm[robot.actuated_v] = pi[10 * (model.njoints - 1) : 10 * (model.njoints - 1) + 9]
    model.armature = arm


class ClosedLoopRegressor:
    """Y_a(q, theta', theta'') (9 x layout.n) of the module doc, with its own
    :class:`ActuatedDynamics` (model copy with the mounting's gravity, preallocated data)."""

    def __init__(self, robot: Robot, mounting: str = "upright", coulomb_smoothing: float = COULOMB_SMOOTHING):
        if not coulomb_smoothing > 0:
            raise ValueError(f"coulomb_smoothing must be > 0 rad/s, got {coulomb_smoothing}")
        self.robot = robot
        self.dyn = ActuatedDynamics(robot, mounting)
        self.model, self.data = self.dyn.model, self.dyn.data
        self.eps = float(coulomb_smoothing)
        self.layout = ParameterLayout(tuple(body_names(self.model)), tuple(robot.actuated_names))
        self._joints = range(1, self.model.njoints)

    def tree_regressor(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        """Y (nv x 10 nb) with rnea(q, v, a) = Y pi_inertial + armature * a (no mimic restriction).
        Needs the joint Jacobians of q in ``self.data`` (``computeJointJacobians``)."""
        model, data = self.model, self.data
        pin.rnea(model, data, q, v, a)
        Y = np.empty((model.nv, 10 * (model.njoints - 1)))
        for k, j in enumerate(self._joints):
            Jj = pin.getJointJacobian(model, data, j, pin.LOCAL)
            Y[:, 10 * k : 10 * k + 10] = Jj.T @ pin.bodyRegressor(data.v[j], data.a_gf[j])
        return Y

    def rows(self, q: np.ndarray, theta_dot: np.ndarray, theta_ddot: np.ndarray) -> np.ndarray:
        """Y_a (9 x layout.n) at the assembled configuration q with motor velocities theta'
        (rad/s) and accelerations theta'' (rad/s^2): tau_a = Y_a pi."""
        td = np.asarray(theta_dot, dtype=float)
        tdd = np.asarray(theta_ddot, dtype=float)
        Jc, G = self.dyn.kinematics(q)  # leaves the joint Jacobians of q in data
        v = G @ td
        a = G @ tdd + self.dyn.bias_acceleration(q, Jc, v)
        out = np.zeros((9, self.layout.n))
        out[:, : self.layout.n_inertial] = G.T @ self.tree_regressor(q, v, a)
        idx = np.arange(9)
        out[idx, self.layout.rotor.start + idx] = tdd
        out[idx, self.layout.coulomb.start + idx] = np.tanh(td / self.eps)
        out[idx, self.layout.viscous.start + idx] = td
        return out

    def stack(self, qs: np.ndarray, theta_dot: np.ndarray, theta_ddot: np.ndarray) -> np.ndarray:
        """(9 N x layout.n): :meth:`rows` of N samples stacked sample by sample (rows 9 i .. 9 i + 8
        are sample i's motors in the paper's order)."""
        return np.vstack([self.rows(q, td, tdd) for q, td, tdd in zip(qs, theta_dot, theta_ddot, strict=True)])
