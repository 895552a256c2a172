"""Simulated measurements for identification: a perturbed "true" mass model, encoder
quantisation and motor-current noise.

Noise model (stated, not measured on the robot): the encoder angles are quantised to
``motor.encoder_counts`` per turn (Sec. IX: 16384, one count 3.8e-4 rad); the motor torque is
k_t i with k_t = :data:`TORQUE_CONSTANT` (maxon EC 90 flat 500267 data sheet, 231 mN m/A) and the
measured current carries white Gaussian noise of standard deviation :data:`CURRENT_NOISE_A`
(0.02 A, an estimate: a few counts of a 12-bit current sense over +-20 A), so the torque noise is
4.6 mN m per sample. Friction (estimates, no data sheet value): Coulomb 0.1 N m, viscous
0.02 N m s/rad per motor, with the regressor's smooth sign tanh(theta' / 0.1 rad/s).

The truth: every body's ten dynamic parameters scaled by one factor 1 + d_j, d_j uniform in
+-``spread`` (a uniform scaling keeps an inertia physically consistent), rotor inertias likewise.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ..simulation.encoder import angle_from_counts, counts_from_angle
from .log import MotorLog
from .regressor import ClosedLoopRegressor, parameter_vector, set_parameters

if TYPE_CHECKING:
    from ..model.loading import Robot

TORQUE_CONSTANT = 0.231  # N m / A, maxon EC 90 flat 500267 data sheet
CURRENT_NOISE_A = 0.02  # A, standard deviation, estimate
COULOMB_NM = 0.1  # N m, estimate
VISCOUS_NM_S = 0.02  # N m s/rad, estimate


def perturbed_parameters(robot: Robot, spread: float = 0.2, seed: int = 0) -> np.ndarray:
    """pi (layout.n,) of a perturbed truth (see the module doc), friction the module's."""
    R = ClosedLoopRegressor(robot)
    rng = np.random.default_rng(seed)
    pi = parameter_vector(R.model, robot, COULOMB_NM, VISCOUS_NM_S)
    nb = len(R.layout.bodies)
    factors = 1.0 + rng.uniform(-spread, spread, nb)
    pi[: 10 * nb] *= np.repeat(factors, 10)
    pi[R.layout.rotor] *= 1.0 + rng.uniform(-spread, spread, 9)
    return pi


def robot_with_parameters(robot: Robot, pi: np.ndarray):
    """A copy of ``robot`` whose model carries the inertial and rotor parts of pi."""
    r = dataclasses.replace(robot, model=pin.Model(robot.model))
    set_parameters(r.model, r, pi)
    return r


def measured(log: MotorLog, counts_per_turn: int, current_noise_a: float = CURRENT_NOISE_A,
             torque_constant: float = TORQUE_CONSTANT, seed: int = 0) -> MotorLog:
    """The log as the drives measure it: quantised angles, torques k_t (i + noise)."""
    rng = np.random.default_rng(seed)
    theta = angle_from_counts(counts_from_angle(log.theta, counts_per_turn), counts_per_turn)
    current = log.tau / torque_constant + rng.normal(0.0, current_noise_a, log.tau.shape)
    return MotorLog(log.t, theta, torque_constant * current, log.motors)
