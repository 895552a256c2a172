"""The simulated user of the interaction experiments (Sec. XI): a hand holding the end-effector,
modelled as a spring-damper between the platform frame and a moving target.

Wrench on the platform (at its origin, base axes):
f = K (x_t - p) + D (x_t' - p'), m = K_r log3(Q_t Q^T) + D_r (omega_t - omega) (the hand also
holds the orientation, as a hand grasping the end-effector does: Q_t is the grasp's fixed
orientation, omega_t = 0, or, for a target with ``orientation_at(t) -> (Q_t, omega_t)``, a
moving one: the hand then turns the platform too, as in teaching poses). The targets of the paper's experiment
(Figs. 15-17): oscillations of about +-150 mm in x, then y, at about 1.5 Hz, then +-100 mm in z
at about 2.3 Hz, each with raised-cosine ramps of the amplitude so that the hand starts and
stops smoothly. The hand can let go (zero wrench after ``release_s``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin


@dataclass(frozen=True)
class HandOptions:
    """Impedance of the hand (our estimate: a firm grasp, stiff enough to impose the motion on
    the robot's ~2.6 kg reflected mass at 1.5 Hz, K >> m omega^2 = 230 N/m)."""

    stiffness: float = 2000.0  # N/m
    damping: float = 60.0  # N s/m
    rot_stiffness: float = 5.0  # N m/rad
    rot_damping: float = 0.1  # N m s/rad
    # the interaction's strokes, per base axis x, y, z (Sec. XI, Figs. 15-17): amplitude (m, 0: the
    # axis is not driven) and frequency (Hz)
    amplitude_m: tuple[float, float, float] = (0.15, 0.15, 0.10)
    frequency_hz: tuple[float, float, float] = (1.5, 1.5, 2.3)

    def __post_init__(self):
        from ..errors import ParameterError

        for name, lo, hi in (("amplitude_m", 0.0, 0.3), ("frequency_hz", 0.1, 10.0)):
            v = getattr(self, name)
            if len(v) != 3 or not all(isinstance(x, (int, float)) and math.isfinite(x) and lo <= x <= hi for x in v):
                unit = "mm" if name == "amplitude_m" else "Hz"
                shown = [x * 1e3 for x in v] if name == "amplitude_m" else list(v)
                raise ParameterError(f"hand {name[:-2] if name == 'amplitude_m' else 'frequency'} {shown} {unit}: "
                                     f"three values (x, y, z) in [{lo * (1e3 if unit == 'mm' else 1):g}, "
                                     f"{hi * (1e3 if unit == 'mm' else 1):g}] {unit}")


@dataclass(frozen=True)
class Oscillation:
    """target = centre + axis * A sin(2 pi f (t - start)) * envelope, for start <= t < start + duration."""

    axis: int  # 0 x, 1 y, 2 z
    amplitude: float  # m
    frequency: float  # Hz
    start: float  # s
    duration: float  # s
    ramp: float = 0.4  # s, raised-cosine ramp of the amplitude at both ends


def _envelope(tau: float, duration: float, ramp: float) -> tuple[float, float]:
    """(e, e') of the raised-cosine envelope on [0, duration]."""
    if tau <= 0.0 or tau >= duration:
        return 0.0, 0.0
    r = min(ramp, 0.5 * duration)
    if tau < r:
        return 0.5 - 0.5 * math.cos(math.pi * tau / r), 0.5 * math.pi / r * math.sin(math.pi * tau / r)
    if tau > duration - r:
        u = duration - tau
        return 0.5 - 0.5 * math.cos(math.pi * u / r), -0.5 * math.pi / r * math.sin(math.pi * u / r)
    return 1.0, 0.0


class OscillationTarget:
    """Sum of :class:`Oscillation` about a centre; ``at(t)`` -> (x (3,), x' (3,))."""

    def __init__(self, centre: np.ndarray, oscillations: Sequence[Oscillation]):
        self.centre = np.asarray(centre, dtype=float)
        self.oscillations = list(oscillations)

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Target position (3,) m and velocity (3,) m/s of the hand at time t (s)."""
        x = self.centre.copy()
        v = np.zeros(3)
        for o in self.oscillations:
            if not 0.0 < t - o.start < o.duration:
                continue  # outside its window, where the envelope is zero
            e, de = _envelope(t - o.start, o.duration, o.ramp)
            if e == 0.0 and de == 0.0:
                continue
            w = 2.0 * math.pi * o.frequency
            s, c = math.sin(w * (t - o.start)), math.cos(w * (t - o.start))
            x[o.axis] += o.amplitude * e * s
            v[o.axis] += o.amplitude * (de * s + e * w * c)
        return x, v


class MinimumJerkTarget:
    """Target moving from ``start`` to ``end`` (m) along the quintic law between t0 and t1 s."""

    def __init__(self, start: np.ndarray, end: np.ndarray, t0: float, t1: float):
        self.a, self.b = np.asarray(start, dtype=float), np.asarray(end, dtype=float)
        self.t0, self.t1 = float(t0), float(t1)

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Target position (3,) m and velocity (3,) m/s at time t (s): the minimum-jerk (quintic)
        motion from ``start`` to ``end`` over [t0, t1], at rest outside."""
        T = self.t1 - self.t0
        tau = min(max((t - self.t0) / T, 0.0), 1.0)
        s = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)
        ds = 30.0 * tau**2 * (1.0 - tau) ** 2 / T
        return self.a + s * (self.b - self.a), ds * (self.b - self.a)


class SimulatedHand:
    """The spring-damper hand (see the module doc) pulling the platform towards ``target``."""

    def __init__(self, target, Q_target: np.ndarray, options: HandOptions = HandOptions(),
                 release_s: float = math.inf):
        self.target = target
        self.Q_target = np.asarray(Q_target, dtype=float)
        self.o = options
        self.release_s = float(release_s)
        self.w = np.zeros(6)
        self.last_target = None  # (3,) m: the target position of the last wrench call
        # the grasp's orientation is the identity in every scenario: Q_t Q^T is then Q^T itself
        self._identity = bool(np.array_equal(self.Q_target, np.eye(3)))

    def holding(self, t: float) -> bool:
        """True while the hand holds the platform (before ``release_s``)."""
        return t < self.release_s

    def wrench(self, t: float, p: np.ndarray, Q: np.ndarray, twist: np.ndarray) -> np.ndarray:
        """[f; m] (6,) on the platform at time t (zero once released); :attr:`last_target` is
        then the target position (3,) m at t."""
        w = self.w
        if not self.holding(t):
            w[:] = 0.0
            self.last_target = self.target.at(t)[0]
            return w
        x, v = self.target.at(t)
        self.last_target = x
        o = self.o
        turning = getattr(self.target, "orientation_at", None)
        if turning is None:
            # on Python floats (the same operations, in the same order, as on the arrays: the same
            # bits, at a third of the cost of numpy's calls on 3-vectors, a share of every step)
            K, D, Kr, Dr = o.stiffness, o.damping, o.rot_stiffness, o.rot_damping
            x0, x1, x2 = x.tolist()
            v0, v1, v2 = v.tolist()
            p0, p1, p2 = p.tolist()
            t0, t1, t2, t3, t4, t5 = twist.tolist()
            r0, r1, r2 = pin.log3(Q.T if self._identity else self.Q_target @ Q.T).tolist()
            w[:] = (K * (x0 - p0) + D * (v0 - t0), K * (x1 - p1) + D * (v1 - t1), K * (x2 - p2) + D * (v2 - t2),
                    Kr * r0 - Dr * t3, Kr * r1 - Dr * t4, Kr * r2 - Dr * t5)
        else:
            w[:3] = o.stiffness * (x - p) + o.damping * (v - twist[:3])
            Qt, wt = turning(t)
            w[3:] = o.rot_stiffness * pin.log3(Qt @ Q.T) + o.rot_damping * (wt - twist[3:])
        return w
