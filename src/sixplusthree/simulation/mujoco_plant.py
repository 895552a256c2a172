"""The robot simulated by MuJoCo on the exported MJCF, behind the Plant protocol of
:mod:`.plant` (nine motor torques in, encoder counts out), on the same :class:`.plant.PlantBase`
as PinocchioPlant (step, peak torques, encoder resolutions, input checks, saturation).

The controller code is the same as with ``simulation.plant.PinocchioPlant``; only the
integration differs:

* MuJoCo integrates the whole opened tree (nv = 28 prototype, 24 paper_workspace; the jaws are
  hinges coupled by joint equalities) with the loops held by the ``connect`` equalities of the
  MJCF (:mod:`.mjcf`), a *soft* constraint: MuJoCo's Gauss-principle solver with the equality
  ``solref`` (time constant 2 dt, damping ratio 1: the stiffest MuJoCo allows) and ``solimp``
  (impedance 0.9999, MuJoCo's maximum). The loops therefore drift a little and are pulled back
  by that spring-damper (``loop_drift`` measures it), where PinocchioPlant assembles the passive
  joints from the motor angles at every stage and has no drift.
* Solver settings: Newton, tolerance 1e-12, up to 100 iterations; integrator RK4 (MuJoCo's
  ``mj_RungeKutta``, the same order as PinocchioPlant's RK4) at ``dt``. Contacts between links
  and joint limits are off by default (``contacts=False``, ``limits=False``), as in
  PinocchioPlant, which has neither; the MJCF keeps both for other uses (a limit is an inelastic
  soft constraint in MuJoCo: with limits on, a free fall of the prototype loses energy when beta
  reaches the gripper's 60-120 deg stop).
* Torques: saturated at the sidecar's peak torques (the ``ctrlrange`` of the motor actuators),
  held over the step (zero-order hold). The external wrench [f; m] at the platform frame origin
  (base axes) is ``xfrc_applied`` of the platform body, whose centre of mass the wrench is moved
  to (m + (o - c) x f; the platform's centre of mass is its frame origin, so the shift is zero
  for both parameter sets).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ..dynamics.gravity import gravity_vector
from ..errors import ParameterError
from ..export.crosscheck import import_mujoco
from ..export.mjcf import ROOT_BALL, ROOT_SLIDES, MjcfOptions, build_model
from .encoder import reading_counts
from .plant import PlantBase

if TYPE_CHECKING:
    from ..model.loading import Robot


class MujocoPlant(PlantBase):
    """The closed-loop robot in MuJoCo (see the module doc); implements the Plant protocol.

    ``robot`` from ``model.loading.load_robot``; ``dt`` the step (s); ``mounting`` "upright" or
    "inverted" (``dynamics.gravity.gravity_vector``, as PinocchioPlant); ``gravity=False`` switches
    gravity off (energy checks); ``contacts=True`` enables the MJCF's link-link contact pairs,
    ``limits=True`` the joint ranges; ``friction`` a :class:`.plant.Friction` with viscous
    terms only (MuJoCo's joint ``damping`` on the motor joints, evaluated at every RK4 stage as
    PinocchioPlant does; MuJoCo has no smooth Coulomb model, so a Coulomb term is refused);
    ``integrator`` one of MuJoCo's ("RK4", "Euler", "implicit", "implicitfast").
    """

    def __init__(self, robot: Robot, dt: float = 5e-4, mounting: str = "upright", gravity: bool = True,
                 contacts: bool = False, limits: bool = False, integrator: str = "RK4", friction=None):
        super().__init__(robot, dt)
        mujoco = import_mujoco()
        self.mujoco = mujoco
        self.mjcf = build_model(robot, MjcfOptions(timestep=self.dt, integrator=integrator))
        m = self.model = mujoco.MjModel.from_xml_string(self.mjcf.xml)
        m.opt.gravity[:] = gravity_vector(mounting) if gravity else 0.0
        if not contacts:
            m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
        if not limits:
            m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_LIMIT)
        m.opt.enableflags |= int(mujoco.mjtEnableBit.mjENBL_ENERGY)
        self.data = mujoco.MjData(m)
        jid = lambda n: m.joint(n).id  # noqa: E731
        self.act_q = np.array([m.jnt_qposadr[jid(n)] for n in robot.actuated_names])
        self.act_v = np.array([m.jnt_dofadr[jid(n)] for n in robot.actuated_names])
        self.red_q = np.array([m.jnt_qposadr[jid(n)] for n in robot.redundant_names])
        root = robot.model.names[robot.root_joint]
        self.slide_q = np.array([m.jnt_qposadr[jid(f"{root}_{a}")] for a in ROOT_SLIDES])
        self.slide_v = np.array([m.jnt_dofadr[jid(f"{root}_{a}")] for a in ROOT_SLIDES])
        self.ball_q = m.jnt_qposadr[jid(f"{root}_{ROOT_BALL}")]
        self.ball_v = m.jnt_dofadr[jid(f"{root}_{ROOT_BALL}")]
        self.platform_body = m.body(robot.model.frames[robot.platform_frame].name).id
        self.actuator_ids = np.array([m.actuator(n).id for n in robot.actuated_names])
        self._connects = [(m.eq_obj1id[k], m.eq_obj2id[k]) for k in range(m.neq)
                          if m.eq_type[k] == mujoco.mjtEq.mjEQ_CONNECT]
        self._hinge_q = [(robot.joint_q_index(n), m.jnt_qposadr[jid(n)])
                         for n in self.mjcf.joint_order
                         if not n.startswith(root + "_") and n not in self.mjcf.coupling]
        if friction is not None:
            if np.any(np.asarray(friction.coulomb, dtype=float) != 0.0):
                raise ParameterError("MujocoPlant models viscous motor friction only (MuJoCo joint damping); "
                                     "the Coulomb term tau_c tanh(theta'/v_s) has no MuJoCo counterpart")
            m.dof_damping[self.act_v] = np.broadcast_to(np.asarray(friction.viscous, dtype=float), (9,))
        self._ready = False

    # ----------------------------------------------------------------- protocol
    def reset(self, q: np.ndarray) -> None:
        """Start at the assembled tree configuration q (nq,), zero velocity, t = 0."""
        q = self._checked_configuration(q)
        d = self.data
        self.mujoco.mj_resetData(self.model, d)
        d.qpos[:] = self.mjcf.qpos(self.robot, q)
        d.qvel[:] = 0.0
        self.mujoco.mj_forward(self.model, d)
        self.t = 0.0
        self._ready = True

    def step(self, tau: np.ndarray, wrench: np.ndarray | None = None) -> None:
        """Advance by dt with motor torques tau (9,) N m (saturated) and an optional wrench [f; m] (N, N m) at the platform frame origin, base axes."""
        if not self._ready:
            raise RuntimeError("call reset(q) before step()")
        d = self.data
        d.ctrl[self.actuator_ids] = self._saturate(tau)
        wrench = self._checked_wrench(wrench)
        b = self.platform_body
        if wrench is None:
            d.xfrc_applied[b] = 0.0
        else:
            f, mom = wrench[:3], wrench[3:]
            d.xfrc_applied[b, :3] = f
            d.xfrc_applied[b, 3:] = mom + np.cross(d.xpos[b] - d.xipos[b], f)
        self.mujoco.mj_step(self.model, d)
        self.t += self.dt

    def theta(self) -> np.ndarray:
        """(9,) motor angles, rad, paper order."""
        return self.data.qpos[self.act_q].copy()

    def theta_dot(self) -> np.ndarray:
        """(9,) motor velocities, rad/s."""
        return self.data.qvel[self.act_v].copy()

    def encoders(self) -> np.ndarray:
        """(9,) int64 encoder counts (16384 per turn) of the readings (joint angle + encoder zero)."""
        return reading_counts(self.data.qpos[self.act_q], self.encoder_zero, self.counts_per_turn)

    def platform_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """(p (3,) m, Q (3, 3)) of the platform frame."""
        b = self.platform_body
        return self.data.xpos[b].copy(), self.data.xmat[b].reshape(3, 3).copy()

    def platform_twist(self) -> np.ndarray:
        """(6,) [p' (m/s); omega (rad/s)] of the platform frame, base axes."""
        d = self.data
        R = d.xmat[self.platform_body].reshape(3, 3)
        return np.concatenate([d.qvel[self.slide_v], R @ d.qvel[self.ball_v : self.ball_v + 3]])

    def beta(self) -> np.ndarray:
        """(3,) redundant angles beta_i, rad."""
        return self.data.qpos[self.red_q].copy()

    def loop_drift(self) -> float:
        """Largest loop-closure error (m): components of p2 - p1 in the first cut frame's axes,
        as ``model.assembly.closure_residual``, over the six cuts."""
        d, worst = self.data, 0.0
        for s1, s2 in self._connects:
            e = d.site_xmat[s1].reshape(3, 3).T @ (d.site_xpos[s2] - d.site_xpos[s1])
            worst = max(worst, float(np.max(np.abs(e))))
        return worst

    # ----------------------------------------------------------------- extras (not in the protocol)
    def configuration(self) -> np.ndarray:
        """The current tree configuration q (nq,) of our model (mimic joints follow beta)."""
        robot, qpos = self.robot, self.data.qpos
        q = np.zeros(robot.nq)
        iq = robot.model.joints[robot.root_joint].idx_q
        q[iq : iq + 3] = qpos[self.slide_q]
        w, x, y, z = qpos[self.ball_q : self.ball_q + 4]
        q[iq + 3 : iq + 7] = np.array([x, y, z, w]) / math.sqrt(w * w + x * x + y * y + z * z)
        for i_ours, i_mj in self._hinge_q:
            q[i_ours] = qpos[i_mj]
        return q

    def coupling_drift(self) -> float:
        """Largest error of the gripper's joint couplings (rad); 0 without a gripper."""
        m, d, worst = self.model, self.data, 0.0
        for name, (primary, mult, offset) in self.mjcf.coupling.items():
            a = d.qpos[m.jnt_qposadr[m.joint(name).id]]
            b = d.qpos[m.jnt_qposadr[m.joint(primary).id]]
            worst = max(worst, abs(a - (offset + mult * b)))
        return worst

    def kinetic_energy(self) -> float:
        """1/2 v^T M v of the whole tree (J), MuJoCo's own (``energy[1]``)."""
        self.mujoco.mj_energyVel(self.model, self.data)
        return float(self.data.energy[1])

    def potential_energy(self) -> float:
        """Gravitational potential energy (J), MuJoCo's own (``energy[0]``)."""
        self.mujoco.mj_energyPos(self.model, self.data)
        return float(self.data.energy[0])
