"""Closed-loop scenarios on the simulated robot (Sec. X-XI): the controller reads encoder counts,
the plant integrates the dynamics, a simulated user's hand pushes on the end-effector.

Scenarios (``SCENARIOS``):

* ``trajectory``: position control (eq. 43) along a slow pose trajectory (translations of
  60 mm and rotations of 10-15 deg, quintic time law, beta of the parameter set);
* ``pickplace``: position control with the gripper (eq. 40): approach, open, descend, close,
  lift, move with a 30 deg torsion, place, open, return (a set with a gripper);
* ``rotation``: position control through a 90 deg tilt about the base y axis and a torsion
  sweep of +-60 deg about the platform normal;
* ``interaction``: the collaborative mode (eq. 44, Algorithm 1, the switch) with the hand
  oscillating +-150 mm in x, then y, at 1.5 Hz and +-100 mm in z at 2.3 Hz (Figs. 15-17), and
  the perceived inertia estimated as in Sec. XI;
* ``wall``: the hand pulls 10 mm beyond a virtual wall at x = +50 mm and back;
* ``letgo``: the hand drags the platform by (60, 40, 30) mm and lets go (0.1 s after its
  target stopped, or at ``release_s``); the robot must stop and hold where it was left;
* ``teach`` (``LESSONS``, a study of its own, :data:`sixplusthree.path.teach.TEACH`): the hand
  guides the robot through poses in the collaborative mode, the switch records each pause as a
  waypoint, and the recorded waypoints are replayed in position control.

:func:`run_scenario` returns a :class:`ScenarioResult` (time series and summary, the
measures of :mod:`.measures`); the loop itself is :func:`sixplusthree.simulation.loop.run_loop`.
``plant`` is injectable (any ``simulation.plant.Plant``, e.g. the MuJoCo plant), so the same
controller can run on a second engine. The study of the ``simulate`` command is
:mod:`.study` (with its meshcat animation, :mod:`sixplusthree.view.replay`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np

from ..errors import ParameterError
from ..geometry import REFERENCE_POSITION
from ..model.configuration import configuration_from_pose
from ..orientation import rpy_matrix
from ..simulation.loop import run_loop
from ..simulation.plant import Friction, PinocchioPlant
from .controllers import CollaborativeController, ControllerOptions, PositionController
from .measures import summarise
from .trajectory import Reference, Waypoint, sample
from .user import HandOptions, MinimumJerkTarget, Oscillation, OscillationTarget, SimulatedHand
from .walls import VirtualWalls

if TYPE_CHECKING:
    from ..model.loading import Robot

SCENARIOS = ("trajectory", "pickplace", "rotation", "interaction", "wall", "letgo")
POSITION_SCENARIOS = ("trajectory", "pickplace", "rotation")
LESSONS = ("teach",)  # scenarios with their own study and options (sixplusthree.path.teach), not run_scenario
DEFAULT_DURATION_S = {"trajectory": 4.0, "pickplace": 9.0, "rotation": 8.0, "interaction": 9.0, "wall": 3.0,
                      "letgo": 3.0}
MIN_DURATION_S = {"trajectory": 3.0, "pickplace": 6.0, "rotation": 5.0, "interaction": 1.5, "wall": 1.5,
                  "letgo": 1.5}
RATE_RANGE_HZ = (500.0, 10000.0)
MAX_STEPS = 40_000  # duration x rate budget: 20 s at 2 kHz (~2 ms per simulated step on one core)
INTERACTION_MIN_SEGMENT_S = 2.5  # s per axis of the interaction (shorter runs stop inside the x segment)
HOLD_S = 0.5  # position scenarios: the last pose is held this long
WALL_X = 0.05  # m, the wall scenario's wall at x = +50 mm
WALL_OVERSHOOT = 0.010  # m, how far beyond the wall the hand's target goes (about 15 N of push)


@dataclass(frozen=True)
class ScenarioOptions:
    """Options of a scenario run. duration_s None: the scenario's default."""

    duration_s: float | None = None
    rate_hz: float = 2000.0  # controller rate = plant step rate (the paper: 2 kHz)
    controller: ControllerOptions = ControllerOptions()
    hand: HandOptions = HandOptions()
    friction: Friction | None = None
    mounting: str = "upright"
    release_s: float | None = None  # letgo: when the hand lets go (None: 0.1 s after its target stopped)
    animation: bool = True  # the study's meshcat HTML (written by ``view.replay.SCENARIO``)
    animation_fps: float = 30.0  # frames per second of that animation


def check_options(name: str, options: ScenarioOptions) -> float:
    """Validate before any computation; returns the duration (s). Raises ParameterError."""
    if name not in SCENARIOS:
        raise ParameterError(f"unknown scenario {name!r}; allowed: {', '.join(SCENARIOS)}")
    rate = options.rate_hz
    lo, hi = RATE_RANGE_HZ
    if not (isinstance(rate, (int, float)) and math.isfinite(rate) and lo <= rate <= hi):
        raise ParameterError(f"--rate-hz {rate} is out of range [{lo:g}, {hi:g}] Hz")
    d = DEFAULT_DURATION_S[name] if options.duration_s is None else options.duration_s
    if not (isinstance(d, (int, float)) and math.isfinite(d) and d >= MIN_DURATION_S[name]):
        raise ParameterError(f"--duration {d} s is too short for scenario {name!r} (at least {MIN_DURATION_S[name]:g} s)")
    r = options.release_s
    if r is not None and not (name == "letgo" and isinstance(r, (int, float)) and math.isfinite(r) and 0.0 < r < d):
        raise ParameterError(f"--release-s {r}: only for scenario 'letgo', inside (0, {d:g}) s")
    steps = d * rate  # in floating point before any int(): 1e308 s x 2000 Hz is inf
    if not math.isfinite(steps) or round(steps) > MAX_STEPS:
        raise ParameterError(f"--duration x --rate-hz = {d:g} s x {rate:g} Hz = {steps:.6g} steps exceeds the budget of "
                             f"{MAX_STEPS} steps")
    return float(d)


@dataclass
class ScenarioResult:
    """Time series (one row per control period) and the summary of a run."""

    name: str
    t: np.ndarray  # (N,) s
    theta: np.ndarray  # (N, 9) rad, true motor angles
    theta_d: np.ndarray  # (N, 9) rad, controller reference
    tau: np.ndarray  # (N, 9) N m, commanded (before the plant's saturation)
    position: np.ndarray  # (N, 3) m
    rotation: np.ndarray  # (N, 3, 3)
    twist: np.ndarray  # (N, 6)
    beta: np.ndarray  # (N, 3) rad
    wrench: np.ndarray  # (N, 6) hand wrench
    mode: np.ndarray  # (N,) int, 0 position control, 1 user guidance
    loop_drift: np.ndarray  # (N,) m
    cycle_us: np.ndarray  # (N,) controller cycle time
    target: np.ndarray | None = None  # (N, 3) hand target or reference position
    reference: Reference | None = None
    walls: VirtualWalls | None = None
    summary: dict = field(default_factory=dict)
    q0: np.ndarray | None = None


# ----------------------------------------------------------------------------------- scenario set-up
def _start_beta(robot: Robot, name: str) -> np.ndarray:
    if name in POSITION_SCENARIOS and name != "pickplace":
        return np.array(robot.params.redundancy.beta, dtype=float)
    return np.full(3, math.pi / 2)  # collaborative: Algorithm 1 drives beta to 90 deg; pickplace: mid-opening


def _waypoints(robot: Robot, name: str, duration: float) -> list[Waypoint]:
    p0 = REFERENCE_POSITION.copy()
    I = np.eye(3)
    d = math.radians
    if name == "trajectory":
        b = np.array(robot.params.redundancy.beta, dtype=float)
        poses = [(p0, I), (p0 + [0.06, 0.0, 0.03], rpy_matrix(0.0, d(10), 0.0)),
                 (p0 + [0.0, 0.06, -0.03], rpy_matrix(d(10), 0.0, d(15))),
                 (p0 + [-0.06, -0.03, 0.01], rpy_matrix(0.0, d(-10), d(-15))), (p0, I)]
        seg = (duration - HOLD_S) / (len(poses) - 1)
        return [Waypoint(p, Q, beta=b, duration=seg, label=f"w{k}") for k, (p, Q) in enumerate(poses)]
    if name == "rotation":
        b = np.array(robot.params.redundancy.beta, dtype=float)
        poses = [(I, "reference"), (rpy_matrix(0.0, d(90), 0.0), "tilt 90 deg about y"), (I, "reference"),
                 (rpy_matrix(0.0, 0.0, d(60)), "torsion +60 deg"), (rpy_matrix(0.0, 0.0, d(-60)), "torsion -60 deg"),
                 (I, "reference")]
        weights = [0.0, 1.0, 1.0, 0.7, 1.4, 0.7]  # segment durations by angle
        T = duration - HOLD_S
        return [Waypoint(p0, Q, beta=b, duration=max(w, 1e-9) * T / sum(weights), label=lab)
                for (Q, lab), w in zip(poses, weights)]
    if name == "pickplace":
        if not robot.params.has_gripper:
            raise ParameterError(f"scenario 'pickplace' needs a parameter set with a gripper; {robot.params.name!r} has none")
        mm = 1e-3
        pick, place = np.array([0.08, 0.05, 0.0]), np.array([-0.08, -0.05, 0.0])
        up, down = 0.32, 0.27
        tw = rpy_matrix(0.0, 0.0, d(30))
        mid, opened, closed = (12.5 * mm, 12.5 * mm), (24 * mm, 24 * mm), (5 * mm, 5 * mm)  # 24 mm: clear of the 60 deg stop
        steps = [(p0, I, mid, "home"), (pick + [0, 0, up], I, opened, "above pick, open"),
                 (pick + [0, 0, down], I, opened, "at pick"), (pick + [0, 0, down], I, closed, "grasp"),
                 (pick + [0, 0, up], I, closed, "lift"), (place + [0, 0, up], tw, closed, "above place"),
                 (place + [0, 0, down], tw, closed, "at place"), (place + [0, 0, down], tw, opened, "release"),
                 (place + [0, 0, up], tw, opened, "lift"), (p0, I, mid, "home")]
        seg = (duration - HOLD_S) / (len(steps) - 1)
        return [Waypoint(np.asarray(p, dtype=float), Q, openings=np.array(o), duration=seg, label=lab)
                for p, Q, o, lab in steps]
    raise ValueError(name)


def _hand(name: str, duration: float, options: ScenarioOptions, p0: np.ndarray):
    o = options.hand
    if name == "interaction":
        axes = [k for k in range(3) if o.amplitude_m[k] > 0.0]
        T = max(duration / max(len(axes), 1), INTERACTION_MIN_SEGMENT_S)  # a short run covers the first axes only
        osc = [Oscillation(k, o.amplitude_m[k], o.frequency_hz[k], j * T, T) for j, k in enumerate(axes)
               if j * T < duration]
        return SimulatedHand(OscillationTarget(p0, osc), np.eye(3), o), None
    if name == "wall":
        walls = VirtualWalls(x=(-math.inf, WALL_X))
        far = p0 + [WALL_X + WALL_OVERSHOOT, 0.0, 0.0]
        T = duration

        class _Out:  # out to beyond the wall, hold, back
            a, b = MinimumJerkTarget(p0, far, 0.1, 0.45 * T), MinimumJerkTarget(far, p0, 0.6 * T, 0.95 * T)

            def at(self, t):
                return self.a.at(t) if t < 0.6 * T else self.b.at(t)

        return SimulatedHand(_Out(), np.eye(3), o), walls
    if name == "letgo":
        end = p0 + [0.06, 0.04, 0.03]
        t1 = 0.45 * duration
        release = t1 + 0.1 if options.release_s is None else options.release_s
        return SimulatedHand(MinimumJerkTarget(p0, end, 0.1, t1), np.eye(3), o, release_s=release), None
    raise ValueError(name)


# ----------------------------------------------------------------------------------- the run
def run_scenario(robot: Robot, name: str, options: ScenarioOptions = ScenarioOptions(), plant=None,
                 progress: bool = False) -> ScenarioResult:
    """Run one scenario (see the module doc); ``plant`` None builds a :class:`PinocchioPlant`."""
    duration = check_options(name, options)
    dt = 1.0 / options.rate_hz
    if plant is None:
        plant = PinocchioPlant(robot, dt=dt, friction=options.friction, mounting=options.mounting)
    elif abs(plant.dt - dt) > 1e-12:
        raise ParameterError(f"the plant's step {plant.dt} s differs from the control period {dt} s (--rate-hz)")
    n = int(round(duration / dt))
    p0 = REFERENCE_POSITION.copy()
    copts = replace(options.controller, mounting=options.mounting)
    reference = hand = walls = None
    if name in POSITION_SCENARIOS:
        reference = sample(robot, _waypoints(robot, name, duration), dt, hold_s=HOLD_S + 2 * dt)
        q0 = configuration_from_pose(robot, reference.position[0], reference.rotation[0], reference.beta[0])
    else:
        q0 = configuration_from_pose(robot, p0, np.eye(3), _start_beta(robot, name))
        hand, walls = _hand(name, duration, options, p0)
        if walls is not None:
            copts = replace(copts, walls=walls)
    plant.reset(q0)
    if reference is not None:
        ctrl = PositionController(robot, reference, copts)
    else:
        ctrl = CollaborativeController(robot, dt, p0, np.eye(3), copts)
    ctrl.reset(plant.encoders())

    arrays = run_loop(plant, ctrl, n, hand=hand, reference=reference, progress=progress, label=name)
    res = ScenarioResult(name=name, reference=reference, walls=walls, q0=q0, **arrays)
    res.summary = summarise(robot, res, ctrl, hand)
    asm = getattr(plant, "_assembly", None)
    res.summary["assembly_newton_polishes"] = None if asm is None else int(asm.polished)
    return res
