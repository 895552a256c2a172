"""Incremental motor encoders: quantisation of the motor angles (Sec. IX: 16384 counts per turn
with quadrature, Maxon EC 90 flat).

Counts are the nearest integer to reading / (2 pi) * counts_per_turn (int64, signed). An
encoder counts from its own zero, not from the model's: its reading is the joint angle plus the
encoder zero of the parameter set (``per_leg.encoder_zero``,
:meth:`~sixplusthree.geometry.RobotGeometry.readings`; zero on a set without per-leg
corrections), and the calibration jig of Sec. X-C finds those zeros. The simulators report the
counts of the readings (:func:`reading_counts`); a controller turns counts into readings,
counts * 2 pi / counts_per_turn, and readings into joint angles at the one boundary,
:meth:`~sixplusthree.geometry.RobotGeometry.joint_angles`. The quantisation error is at most
half a count, pi / 16384 = 1.92e-4 rad.
"""

from __future__ import annotations

import math

import numpy as np

COUNTS_PER_TURN = 16384  # Sec. IX


def counts_from_angle(theta: np.ndarray, counts_per_turn: int | np.ndarray = COUNTS_PER_TURN) -> np.ndarray:
    """int64 counts of motor angles (rad)."""
    return np.rint(np.asarray(theta, dtype=float) * (np.asarray(counts_per_turn) / (2.0 * math.pi))).astype(np.int64)


def reading_counts(theta: np.ndarray, encoder_zero: np.ndarray | None = None,
                   counts_per_turn: int | np.ndarray = COUNTS_PER_TURN) -> np.ndarray:
    """int64 counts the encoders report at joint angles ``theta`` (..., 9) rad: those of the
    readings theta + encoder_zero (rad; None: the encoders zeroed at the model's zero)."""
    t = np.asarray(theta, dtype=float)
    return counts_from_angle(t if encoder_zero is None else t + encoder_zero, counts_per_turn)


def nonzero_encoder_zeros(geometry) -> np.ndarray | None:
    """The nine encoder zeros (rad) of a :class:`~sixplusthree.geometry.RobotGeometry`, or None
    where they are all zero (the simulators and controllers then skip the offset: the readings
    are the joint angles)."""
    z = getattr(geometry, "encoder_zero", None)
    return None if z is None or not np.any(z) else np.asarray(z, dtype=float)


def angle_from_counts(counts: np.ndarray, counts_per_turn: int | np.ndarray = COUNTS_PER_TURN) -> np.ndarray:
    """Motor angles (rad) of encoder counts."""
    return np.asarray(counts, dtype=float) * (2.0 * math.pi / np.asarray(counts_per_turn, dtype=float))


def resolution(counts_per_turn: int = COUNTS_PER_TURN) -> float:
    """One count in rad."""
    return 2.0 * math.pi / counts_per_turn
