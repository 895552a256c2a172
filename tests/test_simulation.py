"""The simulator and the closed loops on it, at short durations.

Bounds stated here (and in the README):
* energy: zero torque, no gravity, RK4 at 0.5 ms over 2 s: |dE/E| < 1e-6 (RK4's error is
  O(dt^4); measured 1e-12 over 0.2 s);
* loop drift: the passive joints are assembled from the motor angles at every step, < 1e-9 m;
* hold: gravity compensation and the switch, no user, 2 s, off the (balanced) reference pose: the
  platform sags < 0.5 mm (the leg model's gravity error) and then moves < 0.05 mm in the second second;
* tracking: a 60 mm / 10 deg move in 0.6 s: RMS error < 1 mm at the default 10 Hz
  bandwidth, and smaller at 20 Hz than at 5 Hz;
* wall: penetration <= 5 mm; interaction: beta inside the singularity-free box (30, 150) deg.
The switch entering guidance and returning to position control on let-go is in
tests/test_cli_simulate.py (the letgo scenario through the command) and test_control_parts.py.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sixplusthree.control.controllers import CollaborativeController, ControllerOptions, Gains, PositionController
from sixplusthree.control.scenarios import ScenarioOptions, run_scenario
from sixplusthree.control.switch import POSITION_CONTROL, USER_GUIDANCE
from sixplusthree.control.trajectory import Waypoint, sample
from sixplusthree.geometry import REFERENCE_POSITION
from sixplusthree.kinematics.redundancy import SINGULARITY_FREE_BOX
from sixplusthree.model.configuration import configuration_from_pose
from sixplusthree.orientation import rpy_matrix
from sixplusthree.simulation.loop import run_loop
from sixplusthree.simulation.plant import PinocchioPlant, Plant


def _q_ref(robot):
    return configuration_from_pose(robot, REFERENCE_POSITION, np.eye(3), np.full(3, math.pi / 2))


def test_plant_implements_the_protocol(robot_proto):
    assert isinstance(PinocchioPlant(robot_proto), Plant)


def test_energy_is_conserved_without_torque_and_gravity(robot_proto):
    pl = PinocchioPlant(robot_proto, dt=5e-4, gravity=False)
    pl.reset(_q_ref(robot_proto), np.random.default_rng(3).normal(size=9) * 0.03)  # beta swings freely: faster and it reaches a type II singularity in 2 s
    e0 = pl.kinetic_energy()
    drift = 0.0
    for _ in range(4000):  # 2 s
        pl.step(np.zeros(9))
        drift = max(drift, pl.loop_drift())
    assert abs(pl.kinetic_energy() / e0 - 1.0) < 1e-6
    assert drift < 1e-9
    assert np.abs(pl.theta() - _q_ref(robot_proto)[robot_proto.actuated_q]).max() > 0.02  # it did move


def test_wrench_saturation_and_encoders(robot_proto):
    r = robot_proto
    pl = PinocchioPlant(r, gravity=False)
    q0 = _q_ref(r)
    pl.reset(q0)
    pl.step(np.full(9, 1e3))
    np.testing.assert_array_equal(pl.last_tau, pl.tau_max)  # saturated at the sidecar's peak torque
    pl.reset(q0)
    for _ in range(20):
        pl.step(np.zeros(9), np.array([5.0, 0, 0, 0, 0, 0]))
    tw = pl.platform_twist()
    assert tw[0] > 0 and abs(tw[0]) > 10 * max(abs(tw[1]), abs(tw[2]))  # pushed along +x, moves along +x
    c = pl.encoders()
    assert c.dtype == np.int64
    np.testing.assert_allclose(c * 2 * math.pi / 16384, pl.theta(), atol=math.pi / 16384 + 1e-15)


def test_hold_with_gravity_compensation_and_no_user(robot):
    """No user force, gravity compensation on: the switch stays in position control, the pose holds."""
    dt = 5e-4
    pl = PinocchioPlant(robot, dt=dt)
    p0, Q0 = REFERENCE_POSITION + [0.06, 0.04, -0.04], rpy_matrix(0.2, -0.15, 0.3)  # off the balanced reference
    pl.reset(configuration_from_pose(robot, p0, Q0, np.full(3, math.pi / 2)))
    ctrl = CollaborativeController(robot, dt, p0, Q0)
    ctrl.reset(pl.encoders())
    out = run_loop(pl, ctrl, 4000)  # 2 s
    moved = np.linalg.norm(out["position"] - out["position"][0], axis=1).max()
    assert moved < 5e-4, moved  # the sag under the leg model's gravity error (the prototype: 0.28 mm)
    late = np.linalg.norm(out["position"][2000:] - out["position"][2000], axis=1).max()
    assert late < 5e-5, late  # and then it holds: no drift in the second second
    assert np.all(out["mode"] == POSITION_CONTROL)
    assert out["loop_drift"].max() < 1e-9


def test_hold_inverted_mounting(robot_proto):
    """Hung from a gantry (Fig. 14): gravity flips in the plant and in the leg model together."""
    dt = 5e-4
    pl = PinocchioPlant(robot_proto, dt=dt, mounting="inverted")
    pl.reset(_q_ref(robot_proto))
    opts = ControllerOptions(mounting="inverted")
    ctrl = CollaborativeController(robot_proto, dt, REFERENCE_POSITION, np.eye(3), opts)
    ctrl.reset(pl.encoders())
    out = run_loop(pl, ctrl, 2000)  # 1 s
    assert np.linalg.norm(out["position"] - out["position"][0], axis=1).max() < 2e-4
    assert np.all(out["mode"] == POSITION_CONTROL)


def _tracking_rms(robot, bandwidth_hz: float) -> float:
    dt = 5e-4
    p0 = REFERENCE_POSITION
    b = np.array(robot.params.redundancy.beta)
    ref = sample(robot, [Waypoint(p0, np.eye(3), beta=b),
                         Waypoint(p0 + [0.06, 0.0, 0.02], rpy_matrix(0.0, math.radians(10), 0.0), beta=b, duration=0.6)],
                 dt, hold_s=0.1)
    pl = PinocchioPlant(robot, dt=dt)
    pl.reset(configuration_from_pose(robot, ref.position[0], ref.rotation[0], ref.beta[0]))
    ctrl = PositionController(robot, ref, ControllerOptions(gains=Gains(bandwidth_hz)))
    ctrl.reset(pl.encoders())
    out = run_loop(pl, ctrl, len(ref) - 1, reference=ref)
    e = np.linalg.norm(out["position"] - ref.position[: len(out["t"])], axis=1)
    return float(np.sqrt(np.mean(e**2)))


def test_position_control_tracks_and_error_shrinks_with_gain(robot_proto):
    rms = {bw: _tracking_rms(robot_proto, bw) for bw in (5.0, 10.0, 20.0)}
    assert rms[10.0] < 1e-3, rms
    assert rms[20.0] < rms[10.0] < rms[5.0], rms


def test_wall_is_not_crossed_by_more_than_5_mm(robot_proto):
    res = run_scenario(robot_proto, "wall", ScenarioOptions(duration_s=1.5))
    s = res.summary
    assert s["wall_penetration_max_m"] <= 5e-3, s["wall_penetration_max_m"]
    assert s["wall_force_at_max_n"] > 5.0  # the hand really pushed into the wall
    assert res.position[:, 0].max() > 0.045  # and the robot reached it


def test_interaction_keeps_beta_in_the_singularity_free_box(robot_proto):
    res = run_scenario(robot_proto, "interaction", ScenarioOptions(duration_s=1.5))
    lo, hi = SINGULARITY_FREE_BOX
    assert lo < res.beta.min() and res.beta.max() < hi, np.degrees([res.beta.min(), res.beta.max()])
    assert np.mean(res.mode == USER_GUIDANCE) > 0.5
    assert np.ptp(res.position[:, 0]) > 0.1  # the hand moved it along x
    assert res.summary["loop_drift_max_m"] < 1e-9


def _route_trajectories(robot, steps):
    """The fast and the reference plant on the same held, pushed motion (PD on the motors
    about the reference pose, gravity compensation, a sine torque and a varying wrench)."""
    from sixplusthree.dynamics.exact import ActuatedDynamics

    q0 = _q_ref(robot)
    th0 = q0[robot.actuated_q]
    g0 = ActuatedDynamics(robot).evaluate(q0, np.zeros(9)).g
    out = {}
    for route in ("fast", "reference"):
        pl = PinocchioPlant(robot, route=route)
        pl.reset(q0, 0.05 * np.sin(np.arange(9)))
        rows = []
        for k in range(steps):
            tau = g0 + 30.0 * (th0 - pl.theta()) - 0.5 * pl.theta_dot() + 0.3 * np.sin(2 * np.pi * 3 * k * pl.dt + np.arange(9))
            pl.step(tau, np.array([3.0 * np.sin(k * 1e-3), 0.0, 2.0, 0.0, 0.1, 0.0]))
            p, Q = pl.platform_pose()
            rows.append(np.concatenate([pl.theta(), pl.theta_dot(), p, Q.ravel(), pl.platform_twist(), pl.beta()]))
            assert pl.loop_drift() < 1e-12
        out[route] = np.array(rows)
    return out, th0


def test_fast_plant_equals_the_reference_route(robot):
    """0.25 s (500 steps): the fast route's trajectory = the reference route's to 1e-9 (the
    2 s comparison is the slow test below); both keep the loops closed below 1e-12 m."""
    out, th0 = _route_trajectories(robot, 500)
    assert np.abs(out["fast"][:, :9] - th0).max() > 1e-3  # it moved
    assert np.abs(out["fast"] - out["reference"]).max() < 1e-9


@pytest.mark.slow
def test_fast_plant_equals_the_reference_route_over_two_seconds(robot_proto):
    out, _ = _route_trajectories(robot_proto, 4000)
    assert np.abs(out["fast"] - out["reference"]).max() < 1e-9


def test_energy_is_conserved_on_the_reference_route_too(robot_proto):
    """The energy balance of the default route (above) holds on the reference route (0.25 s)."""
    pl = PinocchioPlant(robot_proto, dt=5e-4, gravity=False, route="reference")
    pl.reset(_q_ref(robot_proto), np.random.default_rng(3).normal(size=9) * 0.03)
    e0 = pl.kinetic_energy()
    for _ in range(500):
        pl.step(np.zeros(9))
    assert abs(pl.kinetic_energy() / e0 - 1.0) < 1e-8 and pl.loop_drift() < 1e-12


def test_assembly_failure_is_reported_on_both_routes(robot_proto):
    """Motor angles far from any assembly near the previous pose: AssemblyError, compiled or not."""
    from sixplusthree.errors import AssemblyError
    from sixplusthree.simulation.plant import ClosedAssembly

    q0 = _q_ref(robot_proto)
    bad = q0[robot_proto.actuated_q].copy()
    bad[0::3] += np.array([1.2, -1.2, 0.0])  # the three S_i collinear or unreachable: no platform
    for compiled in (None, False):
        asm = ClosedAssembly(robot_proto, q0, compiled=compiled)
        with pytest.raises(AssemblyError):
            for s in np.linspace(0.0, 1.0, 6)[1:]:
                asm.update(q0[robot_proto.actuated_q] + s * (bad - q0[robot_proto.actuated_q]), check=False)


def test_compiled_plant_equals_the_numpy_fallback_with_friction(robot_proto, monkeypatch):
    """The plant built where numba is missing (ActuatedDynamics on its numpy route, the torques
    through numpy) gives the compiled plant's trajectory to 1e-12 with friction and a wrench (0.3 s)."""
    from sixplusthree.dynamics import kernels
    from sixplusthree.dynamics.exact import ActuatedDynamics
    from sixplusthree.simulation.plant import Friction

    if not kernels.HAVE_NUMBA:
        pytest.skip("numba not installed")
    r = robot_proto
    q0 = _q_ref(r)
    th0 = q0[r.actuated_q]
    g0 = ActuatedDynamics(r).evaluate(q0, np.zeros(9)).g
    out = {}
    for numba in (True, False):
        monkeypatch.setattr(kernels, "HAVE_NUMBA", numba)
        pl = PinocchioPlant(r, friction=Friction(viscous=0.01, coulomb=0.02))
        assert (pl._stage_dyn is not None) == numba and pl.dyn.route == ("compiled" if numba else "numpy")
        pl.reset(q0, 0.05 * np.sin(np.arange(9)))
        rows = []
        for k in range(600):
            tau = g0 + 30.0 * (th0 - pl.theta()) - 0.5 * pl.theta_dot() + 0.3 * np.sin(np.arange(9) + 0.01 * k)
            pl.step(tau, np.array([1.0, 0.0, 2.0, 0.0, 0.1, 0.0]))
            rows.append(np.concatenate([pl.theta(), pl.theta_dot(), pl.platform_twist(), [pl.kinetic_energy()]]))
        out[numba] = np.array(rows)
    assert np.abs(out[True][:, :9] - th0).max() > 1e-2  # it moved
    assert np.abs(out[True] - out[False]).max() < 1e-12
