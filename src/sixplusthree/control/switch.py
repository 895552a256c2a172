"""The double-threshold switch between position control and user guidance (Sec. X-C).

Per actuator j, with the held reference theta_hold (position control) and the filtered motor
velocity w_j:

* a guidance command starts when |theta_hold_j - theta_j| > e_j (the position error threshold,
  above the largest error the position loop makes under gravity and other disturbances) while
  |w_j| > v_j (the velocity threshold);
* the signal of actuator j stays active while |w_j| > v_j or |theta_d_j - theta_j| > e_j (the
  user holds the robot away from its reference, e.g. pushing into a virtual wall); the mode is
  user guidance while at least one signal is active, and returns to position control (holding the configuration where
  the user left it) when no signal has been active for ``release_s`` (our choice: the paper does
  not say how it debounces; without it every turning point of an oscillating motion, where all
  velocities pass through zero together, would end the guidance).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..jit import HAVE_NUMBA, jit

POSITION_CONTROL = 0
USER_GUIDANCE = 1
MODE_NAMES = {POSITION_CONTROL: "position_control", USER_GUIDANCE: "user_guidance"}


@dataclass(frozen=True)
class SwitchThresholds:
    """Thresholds of the switch (per actuator, scalars broadcast)."""

    position_error_rad: float = 0.002  # e_j (about 0.6 mm at the 0.3 m links)
    velocity_rad_s: float = 0.1  # v_j (the 20 Hz filtered one-count flicker is 0.05 rad/s)
    release_s: float = 0.15  # no signal for this long: back to position control


class DoubleThresholdSwitch:
    """State machine of the switch (see the module doc); ``update`` once per control period."""

    def __init__(self, thresholds: SwitchThresholds, dt: float):
        self.th = thresholds
        self.e = np.broadcast_to(np.asarray(thresholds.position_error_rad, dtype=float), (9,))
        self.v = np.broadcast_to(np.asarray(thresholds.velocity_rad_s, dtype=float), (9,))
        self.release_steps = max(1, int(round(thresholds.release_s / dt)))
        self.mode = POSITION_CONTROL
        self.quiet = 0
        self.switches = 0
        self.signals = np.zeros(9, dtype=bool)
        self.compiled = HAVE_NUMBA
        self._ec, self._vc = np.ascontiguousarray(self.e), np.ascontiguousarray(self.v)

    def reset(self) -> None:
        """Back to position control, no quiet periods counted, no switches."""
        self.mode, self.quiet, self.switches = POSITION_CONTROL, 0, 0

    def update(self, position_error: np.ndarray, velocity: np.ndarray) -> int:
        """position_error = theta_d - theta (9,) rad (the held reference in position control, the
        last reference of Algorithm 1 in guidance), velocity (9,) rad/s. Returns the mode."""
        if self.compiled:
            signals = np.empty(9, dtype=np.bool_)
            any_moving, start, any_error = _flags(position_error, velocity, self._ec, self._vc, signals)
            self.signals = signals
            return self._advance(any_moving, start, any_error)
        moving = np.abs(velocity) > self.v
        self.signals = moving
        return self._advance(moving.any(), np.any(moving & (np.abs(position_error) > self.e)),
                             np.any(np.abs(position_error) > self.e))

    def update_from(self, reference: np.ndarray, theta: np.ndarray, velocity: np.ndarray) -> int:
        """:meth:`update` with position_error = reference - theta (9,) rad, the difference taken
        inside the compiled test where numba is installed."""
        if self.compiled:
            signals = np.empty(9, dtype=np.bool_)
            any_moving, start, any_error = _flags_from(reference, theta, velocity, self._ec, self._vc, signals)
            self.signals = signals
            return self._advance(any_moving, start, any_error)
        return self.update(reference - theta, velocity)

    def _advance(self, any_moving: bool, start: bool, any_error: bool) -> int:
        if self.mode == POSITION_CONTROL:
            if start:
                self.mode, self.quiet = USER_GUIDANCE, 0
                self.switches += 1
        else:
            # in guidance an error above e_j means the user still pushes (e.g. against a wall)
            if any_moving or any_error:
                self.quiet = 0
            else:
                self.quiet += 1
                if self.quiet >= self.release_steps:
                    self.mode = POSITION_CONTROL
                    self.switches += 1
        return self.mode


@jit
def _flags_from(reference, theta, velocity, e, v, signals):
    """(any |w_j| > v_j, any j with both |w_j| > v_j and |e_j| > e_j, any |e_j| > e_j) of the
    error e = reference - theta; signals (9,) bool gets |w_j| > v_j."""
    any_moving = start = any_error = False
    for j in range(9):
        moving = abs(velocity[j]) > v[j]
        big = abs(reference[j] - theta[j]) > e[j]
        signals[j] = moving
        any_moving = any_moving or moving
        any_error = any_error or big
        start = start or (moving and big)
    return any_moving, start, any_error


@jit
def _flags(position_error, velocity, e, v, signals):
    """:func:`_flags_from` of a given error (9,)."""
    any_moving = start = any_error = False
    for j in range(9):
        moving = abs(velocity[j]) > v[j]
        big = abs(position_error[j]) > e[j]
        signals[j] = moving
        any_moving = any_moving or moving
        any_error = any_error or big
        start = start or (moving and big)
    return any_moving, start, any_error
