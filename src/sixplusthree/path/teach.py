"""Teach and replay (Video-2, Sec. X-B, X-C): a simulated user guides the robot by hand through
a sequence of poses (position and orientation) in the collaborative mode (eq. 44, Algorithm 1),
pausing at each; the double-threshold switch sees each pause (no actuator above its thresholds
for ``release_s``) and returns to position control; the pose where the robot was left (the
forward kinematics of the encoder counts at that instant, as the controller knows it) is
recorded as a waypoint, with the beta the robot was at; the recorded waypoint file is then
replayed in position control (eq. 43) along the planned path (quintic, beta as recorded).

The user is the spring-damper hand of :mod:`sixplusthree.control.user`, here applying a wrench:
its target moves on minimum-jerk segments between the intended poses (position linearly,
orientation along the geodesic) and rests ``pause_s`` at each. The robot starts held in
position control at the first intended pose (beta 90 deg, the target of Algorithm 1); the hand
then takes it through the others. In the collaborative mode Algorithm 1 drives beta to 90 deg
(singularity avoidance), so a waypoint's beta or gripper opening is not taught: the recorded
beta is the robot's. Reported: the recorded poses against the intended ones (position and
orientation), and the replay's errors at the recorded poses (position, orientation, motor
angles against the switch's position threshold) and along the whole path.

:data:`TEACH` is the study (:mod:`sixplusthree.study` protocol); with the meshcat animation of the
taught run it is :data:`sixplusthree.view.replay.TEACH`, the study of ``simulate teach`` and
``path teach``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np

from ..control.controllers import CollaborativeController, ControllerOptions
from ..control.switch import POSITION_CONTROL, USER_GUIDANCE
from ..control.user import HandOptions, SimulatedHand
from ..errors import InputError, UnreachablePoseError
from ..orientation import relative_rotation_angle, rpy_matrix
from ..study import Study
from .waypoints import PathWaypoint

if TYPE_CHECKING:
    from ..io import OutputSet
    from ..model.loading import Robot


def _pose(position_mm, rpy_deg) -> tuple:
    return tuple(v * 1e-3 for v in position_mm), tuple(math.radians(v) for v in rpy_deg)


#: the default lesson, (position m, roll-pitch-yaw rad) per pose; the first is where the robot
#: starts (the reference pose): above a pick point tilted 10 deg about y, down to it and turned
#: 20 deg about the platform normal, up and level, across to a place point rolled -10 deg and
#: turned -20 deg, down to it
DEFAULT_LESSON = (_pose((0, 0, 350), (0, 0, 0)), _pose((60, 40, 350), (0, 10, 0)), _pose((60, 40, 310), (0, 10, 20)),
                  _pose((60, 40, 350), (0, 0, 20)), _pose((-60, -40, 350), (-10, 0, -20)),
                  _pose((-60, -40, 310), (-10, 0, -20)))
RATE_RANGE_HZ = (500.0, 10_000.0)
MAX_STEPS = 40_000  # teaching: poses x (move + pause) x rate, as the other scenarios' budget
MIN_MOVE_M, MIN_MOVE_RAD = 0.001, math.radians(1.0)  # successive poses closer than both are one pose


@dataclass(frozen=True)
class TeachOptions:
    """The lesson: intended ``poses`` ((x, y, z) m, (roll, pitch, yaw) rad, the first the start),
    or a ``waypoints`` file (YAML/CSV, :mod:`.waypoints`; its position_mm and rpy_deg are the
    poses, its other fields are not taught), the hand's move time and pause per pose (s), the
    control rate (Hz), the gravity ``mounting``, the plant's motor ``friction`` (None: none; the
    taught run and the replay), the replay's hold at the end (s), and whether the study with
    the viewer (:data:`sixplusthree.view.replay.TEACH`) writes the meshcat ``animation`` of the
    taught run (at ``animation_fps``)."""

    poses: tuple = DEFAULT_LESSON
    waypoints: str | None = None
    move_s: float = 0.8
    pause_s: float = 0.7
    rate_hz: float = 1000.0
    mounting: str = "upright"
    friction: object = None  # simulation.plant.Friction or None
    hold_s: float = 0.3
    animation: bool = True
    animation_fps: float = 30.0
    hand: HandOptions = HandOptions()
    controller: ControllerOptions = ControllerOptions()

    def intended(self) -> tuple[np.ndarray, np.ndarray]:
        """The intended positions (P, 3) m and rotations (P, 3, 3), from the file or ``poses``;
        InputError (one line naming the file and waypoint) on a bad file."""
        if self.waypoints is not None:
            from .waypoints import read_waypoints

            wps = read_waypoints(self.waypoints)
            return np.array([w.position for w in wps]), np.array([w.rotation for w in wps])
        P = np.array([p for p, _ in self.poses], dtype=float).reshape(-1, 3)
        R = np.array([rpy_matrix(*r) for _, r in self.poses]).reshape(-1, 3, 3)
        return P, R

    def validate(self) -> None:
        """Raise :class:`~sixplusthree.errors.InputError` naming the flag, in its units, when the
        poses are fewer than two or two in turn are the same pose (within 1 mm and 1 deg), or the
        move/pause durations (s), the rate (Hz) or the step budget are out of range. (Whether the
        switch sees a move depends on how hard the hand pulls the robot out of position control:
        the summary says how many pauses it saw.)"""
        for name in ("move_s", "pause_s"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and 0.2 <= v <= 10.0):
                raise InputError(f"--{name.replace('_', '-')} {v:g}: outside the allowed range [0.2, 10] s")
        lo, hi = RATE_RANGE_HZ
        if not (isinstance(self.rate_hz, (int, float)) and math.isfinite(self.rate_hz) and lo <= self.rate_hz <= hi):
            raise InputError(f"--rate-hz {self.rate_hz}: out of the allowed range [{lo:g}, {hi:g}] Hz")
        release = self.controller.thresholds.release_s
        if self.pause_s <= release + 0.1:
            raise InputError(f"--pause-s {self.pause_s:g}: too short for the switch (it releases after "
                             f"{release:g} s of rest; give at least {release + 0.1:g} s)")
        if not (isinstance(self.hold_s, (int, float)) and math.isfinite(self.hold_s) and 0.0 <= self.hold_s <= 10.0):
            raise InputError(f"--hold-s {self.hold_s:g}: outside the allowed range [0, 10] s")
        if not (isinstance(self.animation_fps, (int, float)) and math.isfinite(self.animation_fps)
                and 1.0 <= self.animation_fps <= 120.0):
            raise InputError(f"animation fps {self.animation_fps}: outside the allowed range [1, 120]")
        if self.mounting not in ("upright", "inverted"):
            raise InputError(f"--mounting {self.mounting!r}: allowed upright, inverted")
        P, R = self.intended()
        where = self.waypoints or "teach"
        if len(P) < 2:
            raise InputError(f"{where}: give at least two poses (the start and one to teach), got {len(P)}")
        for i in range(1, len(P)):
            d, a = float(np.linalg.norm(P[i] - P[i - 1])), float(relative_rotation_angle(R[i - 1], R[i]))
            if d < MIN_MOVE_M and a < MIN_MOVE_RAD:
                raise InputError(f"{where}: waypoint {i}: {d * 1e3:.3g} mm and {math.degrees(a):.3g} deg from waypoint "
                                 f"{i - 1}; successive poses must differ by at least {MIN_MOVE_M * 1e3:g} mm or "
                                 f"{math.degrees(MIN_MOVE_RAD):g} deg")
        steps = (len(P) - 1) * (self.move_s + self.pause_s) * self.rate_hz
        if round(steps) > MAX_STEPS:
            raise InputError(f"poses x (--move-s + --pause-s) x --rate-hz = {len(P) - 1} x {self.move_s + self.pause_s:g} s "
                             f"x {self.rate_hz:g} Hz = {steps:.6g} steps exceeds the budget of {MAX_STEPS} steps")

    def duration_s(self, poses: int) -> float:
        """The lesson's length, s, for ``poses`` intended poses (the start included): one move and
        one pause per taught pose."""
        return (poses - 1) * (self.move_s + self.pause_s)


class LessonTarget:
    """The hand's target: through the poses (``positions`` (P, 3) m, ``rotations`` (P, 3, 3))
    on minimum-jerk moves of ``move_s``, resting ``pause_s`` at each; ``at(t)`` -> (x (3,), x' (3,)),
    ``orientation_at(t)`` -> (Q (3, 3), omega (3,) rad/s, base axes) along the geodesic
    Q_a exp(s log(Q_a^T Q_b))."""

    def __init__(self, positions: np.ndarray, rotations: np.ndarray, move_s: float, pause_s: float):
        import pinocchio as pin

        self.points = np.asarray(positions, dtype=float)
        self.rotations = np.asarray(rotations, dtype=float)
        self.logs = np.array([pin.log3(a.T @ b) for a, b in zip(self.rotations[:-1], self.rotations[1:])]).reshape(-1, 3)
        self.move_s, self.pause_s = float(move_s), float(pause_s)

    def _segment(self, t: float) -> tuple[int, float, float]:
        k = int(t // (self.move_s + self.pause_s))
        if k >= len(self.points) - 1:
            return len(self.points) - 1, 0.0, 0.0
        tau = min((t - k * (self.move_s + self.pause_s)) / self.move_s, 1.0)
        return k, tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2), 30.0 * tau**2 * (1.0 - tau) ** 2 / self.move_s

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """The hand's target position (3,) m and velocity (3,) m/s at time ``t`` (s)."""
        k, s, ds = self._segment(t)
        if k == len(self.points) - 1:
            return self.points[-1].copy(), np.zeros(3)
        a, b = self.points[k], self.points[k + 1]
        return a + s * (b - a), ds * (b - a)

    def orientation_at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """The hand's target orientation (3, 3) and angular velocity (3,) rad/s (base axes) at ``t`` (s)."""
        import pinocchio as pin

        k, s, ds = self._segment(t)
        if k == len(self.points) - 1:
            return self.rotations[-1].copy(), np.zeros(3)
        Qa, r = self.rotations[k], self.logs[k]
        return Qa @ pin.exp3(s * r), ds * (Qa @ r)


@dataclass
class TeachResult:
    """The taught run, the recorded waypoints and the replay."""

    params: str
    options: TeachOptions
    intended_position: np.ndarray  # (P, 3) m, the first the start
    intended_rotation: np.ndarray  # (P, 3, 3)
    recorded: list[PathWaypoint]  # start + one per detected pause
    record_t: np.ndarray  # (R,) s, when the switch returned to position control (0 for the start)
    record_theta: np.ndarray  # (R, 9) rad, the motor angles (encoder) recorded
    teach: dict  # arrays of the taught run (run_loop)
    q0: np.ndarray | None = None  # the tree configuration the taught run started from
    switches: int = 0  # mode switches of the taught run
    threshold_rad: float = 0.0  # the switch's position error threshold e_j
    plan: object = None
    replay: object = None
    figures: dict = field(default_factory=dict)  # {file name: PNG bytes}

    def summary(self) -> dict:
        """The lesson's numbers (SI, unit-suffixed keys): :func:`summarise`."""
        return summarise(self)


def teach(robot: Robot, options: TeachOptions = TeachOptions(), progress: bool = False) -> TeachResult:
    """Run the lesson in the collaborative mode and record a waypoint at every pause.

    Raises InputError for bad options and UnreachablePoseError naming the waypoint when an
    intended pose has no inverse kinematics with beta at 90 deg."""
    from ..kinematics.forward_fast import FastForward
    from ..kinematics.inverse_fast import FastInverse
    from ..model.configuration import configuration_from_pose
    from ..simulation.encoder import angle_from_counts, nonzero_encoder_zeros, reading_counts
    from ..simulation.loop import run_loop
    from ..simulation.plant import PinocchioPlant

    options.validate()
    P, R = options.intended()
    beta90 = [math.pi / 2] * 3
    ik = FastInverse(robot.geometry)
    zero = nonzero_encoder_zeros(robot.geometry)
    for i, (p, Q) in enumerate(zip(P, R)):
        try:
            ik.solve(p, Q, beta90)
        except UnreachablePoseError as exc:
            raise UnreachablePoseError(f"{options.waypoints or 'teach'}: waypoint {i}: unreachable with beta at 90 deg "
                                       f"(the collaborative mode's): {exc}") from exc
    dt = 1.0 / options.rate_hz
    copts = replace(options.controller, mounting=options.mounting)
    q0 = configuration_from_pose(robot, P[0], R[0], np.full(3, math.pi / 2))
    plant = PinocchioPlant(robot, dt=dt, mounting=options.mounting, friction=options.friction)
    plant.reset(q0)
    ctrl = CollaborativeController(robot, dt, P[0], R[0], copts)
    ctrl.reset(plant.encoders())
    hand = SimulatedHand(LessonTarget(P, R, options.move_s, options.pause_s), R[0], options.hand)
    n = int(round(options.duration_s(len(P)) / dt))
    arrays = run_loop(plant, ctrl, n, hand=hand, progress=progress, label="teach")
    mode = arrays["mode"]
    ends = np.nonzero((mode[:-1] == USER_GUIDANCE) & (mode[1:] == POSITION_CONTROL))[0] + 1
    fk = FastForward(robot.geometry)
    cpt = copts.counts_per_turn
    recorded, thetas, times = [], [], []
    for i, k in enumerate([0, *ends]):
        th = angle_from_counts(reading_counts(arrays["theta"][k], zero, cpt), cpt)  # what the controller read
        if zero is not None:
            th = robot.geometry.joint_angles(th)
        p, Q, b = fk.solve(th, arrays["position"][k], arrays["rotation"][k])
        recorded.append(PathWaypoint(np.asarray(p), _rpy(Q), "beta", np.asarray(b), label="start" if i == 0 else f"taught {i}"))
        thetas.append(th)
        times.append(float(arrays["t"][k]))
    return TeachResult(robot.params.name, options, P, R, recorded, np.array(times), np.array(thetas), arrays, q0,
                       int(ctrl.switch.switches), float(np.max(copts.thresholds.position_error_rad)))


def _rpy(Q) -> np.ndarray:
    import pinocchio as pin

    return np.asarray(pin.rpy.matrixToRpy(np.asarray(Q)), dtype=float)


def replay(robot: Robot, result: TeachResult, progress: bool = False) -> TeachResult:
    """Plan the recorded waypoints (quintic, beta as recorded, at the lesson's rate) and track
    them in position control (eq. 43); fills ``plan`` and ``replay`` (left None when the switch
    saw no pause: nothing to replay)."""
    from .plan import PlanOptions, plan_path
    from .simulate import simulate_plan

    if len(result.recorded) < 2:
        return result
    o = result.options
    plan = plan_path(robot, result.recorded, PlanOptions(rate_hz=o.rate_hz, hold_s=o.hold_s, mounting=o.mounting))
    result.plan = plan
    result.replay = simulate_plan(robot, plan, o.controller, mounting=o.mounting, progress=progress, friction=o.friction)
    return result


def summarise(r: TeachResult) -> dict:
    """The lesson's summary (SI, unit-suffixed keys): the switch's pauses, the recorded against
    the intended poses (m, rad; None when the switch did not see one pause per taught pose) and
    the replay's errors at the recorded poses and along the path."""
    rec = r.recorded[1:]
    P = len(r.intended_position) - 1
    o = r.options
    s: dict = {"scenario": "teach", "params": r.params, "rate_hz": float(o.rate_hz), "move_s": float(o.move_s),
               "pause_s": float(o.pause_s), "mounting": o.mounting, "waypoints_file": o.waypoints,
               "friction": None if o.friction is None else {"coulomb_nm": float(o.friction.coulomb),
                                                            "viscous_nms": float(o.friction.viscous)},
               "n_taught_poses": P, "n_recorded_poses": len(rec), "all_poses_recorded": len(rec) == P,
               "n_mode_switches": r.switches,
               "teach_duration_s": float(o.duration_s(P + 1)), "record_t_s": [float(v) for v in r.record_t[1:]],
               "position_threshold_rad": float(r.threshold_rad)}
    s["recorded_position_error_m"] = s["recorded_orientation_error_rad"] = None
    s["recorded_position_error_max_m"] = s["recorded_orientation_error_max_rad"] = None
    if len(rec) == P:
        pe = np.linalg.norm(np.array([w.position for w in rec]) - r.intended_position[1:], axis=1)
        oe = relative_rotation_angle(r.intended_rotation[1:], np.array([w.rotation for w in rec]))
        s["recorded_position_error_m"] = [float(v) for v in pe]
        s["recorded_orientation_error_rad"] = [float(v) for v in np.atleast_1d(oe)]
        s["recorded_position_error_max_m"] = float(pe.max())
        s["recorded_orientation_error_max_rad"] = float(np.max(oe))
    s["recorded_beta_range_rad"] = [float(min(w.beta.min() for w in r.recorded)),
                                    float(max(w.beta.max() for w in r.recorded))]
    for k in ("replay_position_error_m", "replay_position_error_max_m", "replay_orientation_error_max_rad",
              "replay_joint_error_max_rad", "replay_tracking_error_max_m", "replay_tracking_error_rms_m",
              "replay_orientation_tracking_error_max_rad", "replay_duration_s", "replay_torque_peak_nm"):
        s[k] = None
    if r.replay is not None:
        pl, res = r.plan, r.replay
        idx = np.minimum(np.round(pl.waypoint_t / pl.reference.dt).astype(int), len(res.t) - 1)
        pe = np.linalg.norm(res.position[idx] - np.array([w.position for w in r.recorded]), axis=1)
        oe = relative_rotation_angle(np.array([w.rotation for w in r.recorded]), res.rotation[idx])
        je = np.abs(res.theta[idx] - r.record_theta).max(axis=1)
        s["replay_position_error_m"] = [float(v) for v in pe]
        s["replay_position_error_max_m"] = float(pe.max())
        s["replay_orientation_error_max_rad"] = float(np.max(oe))
        s["replay_joint_error_max_rad"] = float(je.max())
        s["replay_tracking_error_max_m"] = float(res.summary["tracking_error_max_m"])
        s["replay_tracking_error_rms_m"] = float(res.summary["tracking_error_rms_m"])
        s["replay_orientation_tracking_error_max_rad"] = float(res.summary["orientation_error_max_rad"])
        s["replay_duration_s"] = float(pl.duration_s)
        s["replay_torque_peak_nm"] = float(res.summary["torque_peak_nm"])
    s["figures"] = sorted(r.figures)
    return s


def figure(r: TeachResult):
    """The taught motion: position (mm from the start) and roll-pitch-yaw (deg) over time, the
    hand's target dashed, user guidance shaded, the recorded instants dotted."""
    import pinocchio as pin

    from ..figures import pyplot

    plt = pyplot()
    a = r.teach
    t = a["t"]
    step = max(1, len(t) // 2000)
    ts = t[::step]
    rpy = np.degrees([pin.rpy.matrixToRpy(Q) for Q in a["rotation"][::step]])
    target = LessonTarget(r.intended_position, r.intended_rotation, r.options.move_s, r.options.pause_s)
    trpy = np.degrees([pin.rpy.matrixToRpy(target.orientation_at(float(x))[0]) for x in ts])
    fig, axes = plt.subplots(2, 1, figsize=(8, 5.6), dpi=100, sharex=True)
    g = a["mode"] == USER_GUIDANCE
    edges = np.flatnonzero(np.diff(np.concatenate([[0], g.astype(int), [0]])))
    p0 = r.intended_position[0]
    for ax in axes:
        for i0, i1 in zip(edges[::2], edges[1::2]):
            ax.axvspan(t[i0], t[min(i1, len(t) - 1)], color="0.92", lw=0)
        for x in r.record_t[1:]:
            ax.axvline(x, color="C3", ls=":", lw=0.8)
        ax.grid(True, lw=0.3)
    for k, c in enumerate("xyz"):
        axes[0].plot(ts, (a["position"][::step, k] - p0[k]) * 1e3, f"C{k}", lw=0.9, label=c)
        axes[0].plot(ts, (a["target"][::step, k] - p0[k]) * 1e3, f"C{k}", lw=0.6, ls="--")
    for k, c in enumerate(("roll", "pitch", "yaw")):
        axes[1].plot(ts, rpy[:, k], f"C{k}", lw=0.9, label=c)
        axes[1].plot(ts, trpy[:, k], f"C{k}", lw=0.6, ls="--")
    axes[0].set_ylabel("mm from the start")
    axes[1].set_ylabel("deg")
    axes[1].set_xlabel("t (s)")
    axes[0].set_title("teaching: robot solid, hand's target dashed, user guidance shaded, recorded poses dotted",
                      fontsize=9)
    for ax in axes:
        ax.legend(fontsize=8, loc="upper right")
    fig.tight_layout()
    return fig


def report_markdown(s: dict) -> str:
    """The lesson's ``report.md`` text from its summary ``s``."""
    lines = [f"# Teach and replay ({s['params']})", "",
             f"The simulated user guided the robot from the start pose through {s['n_taught_poses']} poses in the "
             f"collaborative mode (eq. 44, Algorithm 1) at {s['rate_hz']:g} Hz; the double-threshold switch detected "
             f"{s['n_recorded_poses']} pauses at {', '.join(f'{t:.3f}' for t in s['record_t_s'])} s, recorded with the "
             "start in `waypoints.yaml`.", ""]
    if s["recorded_position_error_m"] is not None:
        lines.append("Recorded against intended poses: position (mm) "
                     + ", ".join(f"{v * 1e3:.3f}" for v in s["recorded_position_error_m"])
                     + "; orientation (deg) " + ", ".join(f"{math.degrees(v):.3f}" for v in s["recorded_orientation_error_rad"])
                     + ".")
    else:
        lines.append(f"The switch saw {s['n_recorded_poses']} pauses for {s['n_taught_poses']} taught poses: the recorded "
                     "poses are not compared one by one (a move the switch does not see is one where the hand does not "
                     "pull the robot out of position control: a larger or faster move, --move-s).")
    if s["replay_position_error_max_m"] is not None:
        lines += ["", f"Replay in position control (eq. 43, {s['replay_duration_s']:.3f} s): at the recorded poses the "
                  f"platform is within {s['replay_position_error_max_m'] * 1e3:.3f} mm and "
                  f"{math.degrees(s['replay_orientation_error_max_rad']):.3f} deg, the motors within "
                  f"{s['replay_joint_error_max_rad']:.2e} rad of the recorded angles (the switch's position "
                  f"threshold: {s['position_threshold_rad']:g} rad); largest tracking error along the path "
                  f"{s['replay_tracking_error_max_m'] * 1e3:.3f} mm, "
                  f"{math.degrees(s['replay_orientation_tracking_error_max_rad']):.3f} deg."]
    lines += [""] + [f"![{n[:-4]}]({n})" for n in s["figures"]] + [""]
    return "\n".join(lines)


def compute(robot: Robot, options: TeachOptions, progress: bool = False) -> TeachResult:
    """Teach (:func:`teach`), replay (:func:`replay`) and draw the figures (the taught motion,
    the replay's tracking error and torques)."""
    from ..control.figures import scenario_figures
    from ..figures import pyplot
    from ..io import png_bytes

    r = replay(robot, teach(robot, options, progress), progress)
    r.figures["teach.png"] = png_bytes(figure(r))
    for name, fig in (scenario_figures(r.replay) if r.replay is not None else {}).items():
        if name in ("tracking_error.png", "torques.png"):
            r.figures[f"replay_{name}"] = png_bytes(fig)
        else:
            pyplot().close(fig)
    return r


def write(r: TeachResult, out: OutputSet) -> None:
    """``waypoints.yaml`` (the recorded waypoints, the form ``path check`` reads), the time series
    of the taught run and of the replay (``teach_timeseries.csv``, ``replay_timeseries.csv``: the
    columns of the ``simulate`` scenarios, :func:`~sixplusthree.control.study.timeseries_columns`),
    the figures and ``report.md`` through the output set."""
    from ..control.study import timeseries_columns
    from ..io import csv_table
    from .waypoints import waypoints_yaml

    out.write("waypoints.yaml", waypoints_yaml(r.recorded).encode())
    out.write("teach_timeseries.csv", csv_table(timeseries_columns(taught_run(r))))
    if r.replay is not None:
        out.write("replay_timeseries.csv", csv_table(timeseries_columns(r.replay)))
    for name, data in r.figures.items():
        out.write(name, data)
    out.write("report.md", report_markdown(r.summary()).encode())


def taught_run(r: TeachResult):
    """The taught run as a :class:`~sixplusthree.control.scenarios.ScenarioResult` (its time
    series, the start configuration), for the scenarios' CSV columns and the animation."""
    from ..control.scenarios import ScenarioResult

    return ScenarioResult(name="teach", q0=r.q0, **r.teach)


#: the teach-and-replay study without its animation (see :data:`sixplusthree.view.replay.TEACH`,
#: the study of ``simulate teach`` and ``path teach``)
TEACH = Study("path.teach_without_animation", "Teach and replay (Sec. X-B, X-C, Video-2)", TeachOptions, compute, write)
