"""Identification logs through the controller and the plant: the planned motor trajectory
tracked by the position controller of eq. (43) (:class:`~sixplusthree.control.controllers.PositionController`,
the prior's leg model, reading only the encoder counts) on the exact simulator
(:class:`~sixplusthree.simulation.plant.PinocchioPlant`: RK4 at the log's period, the true mass
model, the true friction F_c tanh(theta' / eps) + F_v theta' with the regressor's smoothing eps).

The log is what the drives would record: at every period t_k the encoder angle (16384 counts per
turn, Sec. IX, the plant's quantisation) and the measured torque of the command applied from
t_k to t_k+1 (zero-order hold), k_t (i_k + n_k) with i_k = tau_k / k_t and n_k white Gaussian
current noise (:mod:`.measurement`). Noise-free: the plant's exact angles and torques.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..errors import InputError
from .log import MotorLog
from .measurement import CURRENT_NOISE_A, TORQUE_CONSTANT
from .regressor import COULOMB_SMOOTHING, ClosedLoopRegressor
from .synthetic import assemble_along

if TYPE_CHECKING:
    from ..model.loading import Robot


def controlled_log(prior: Robot, truth: Robot, pi: np.ndarray, t: np.ndarray, theta: np.ndarray, noise: bool = True,
                   seed: int = 0, current_noise_a: float = CURRENT_NOISE_A, torque_constant: float = TORQUE_CONSTANT,
                   progress=None) -> tuple[MotorLog, dict]:
    """(measured log, extras) of the motor trajectory theta (N, 9) rad at times t (N,) s (uniform,
    the control period) tracked on the plant of ``truth`` (its model carries the inertial part of
    pi; friction from pi) by the position controller of ``prior``. ``extras``: ``theta_true``
    (N, 9) rad, ``tracking_error_max_rad``, ``saturated_samples``. ``progress(k)`` is called every
    500 periods."""
    from ..control.controllers import PositionController
    from ..control.trajectory import Reference
    from ..simulation.encoder import angle_from_counts, nonzero_encoder_zeros
    from ..simulation.plant import Friction, PinocchioPlant
    from .estimate import central_difference

    t = np.asarray(t, dtype=float)
    theta = np.asarray(theta, dtype=float)
    h = float(np.median(np.diff(t)))
    if not 0.0 < h <= 0.01:
        raise InputError(f"--trajectory: period {h:g} s; the simulator needs a control period in (0, 0.01] s")
    td = central_difference(theta, h)
    tdd = central_difference(td, h)
    n = len(t)
    z3 = np.zeros((n, 3))
    ref = Reference(t - t[0], z3, np.broadcast_to(np.eye(3), (n, 3, 3)), z3, theta, td, tdd,
                    np.zeros((n, 3), dtype=int), ("identification",) * n)
    L = ClosedLoopRegressor(prior).layout
    fc, fv = pi[L.coulomb], pi[L.viscous]
    if np.any(fc < 0) or np.any(fv < 0):
        raise InputError("--truth: the simulator needs friction values >= 0 (coulomb N m, viscous N m s/rad)")
    plant = PinocchioPlant(truth, dt=h, friction=Friction(viscous=tuple(fv), coulomb=tuple(fc), smoothing=COULOMB_SMOOTHING))
    plant.reset(assemble_along(prior, theta[:1])[0], td[0])
    ctrl = PositionController(prior, ref)
    ctrl.reset(plant.encoders())
    th_log = np.empty((n, 9))
    th_true = np.empty((n, 9))
    tau = np.empty((n, 9))
    saturated = 0
    cpt = plant.counts_per_turn
    zero = nonzero_encoder_zeros(prior.geometry)
    for k in range(n):
        counts = plant.encoders()
        command = ctrl.cycle(counts)
        th_true[k] = plant.theta()
        th_log[k] = (angle_from_counts(counts, cpt) if zero is None else prior.geometry.joint_angles(
            angle_from_counts(counts, cpt))) if noise else th_true[k]  # the joint angles of the readings
        plant.step(command)
        tau[k] = plant.last_tau
        saturated += bool(plant.saturated.any())
        if progress is not None and k % 500 == 0:
            progress(k)
    if noise:
        rng = np.random.default_rng(seed)
        tau = torque_constant * (tau / torque_constant + rng.normal(0.0, current_noise_a, tau.shape))
    extras = {"theta_true": th_true, "tracking_error_max_rad": float(np.abs(th_true - theta).max()),
              "saturated_samples": saturated}
    return MotorLog(t, th_log, tau, list(prior.actuated_names)), extras
