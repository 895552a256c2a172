"""Parts of the controllers: encoders, float IK, closed assembly, trajectories, the switch, the
walls, the user's hand, and the torque law's compiled route against the leg model's."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sixplusthree.control.controllers import ControllerOptions, Gains
from sixplusthree.control.switch import POSITION_CONTROL, USER_GUIDANCE, DoubleThresholdSwitch, SwitchThresholds
from sixplusthree.control.trajectory import Waypoint, quintic, sample
from sixplusthree.control.user import MinimumJerkTarget, Oscillation, OscillationTarget, SimulatedHand
from sixplusthree.control.walls import VirtualWalls
from sixplusthree.errors import ParameterError, UnreachablePoseError
from sixplusthree.geometry import REFERENCE_POSITION
from sixplusthree.kinematics.inverse import solve_batch
from sixplusthree.kinematics.inverse_fast import FastInverse
from sixplusthree.model.assembly import residual_norm
from sixplusthree.model.configuration import configuration_from_pose
from sixplusthree.orientation import rpy_matrix
from sixplusthree.simulation.encoder import COUNTS_PER_TURN, angle_from_counts, counts_from_angle
from sixplusthree.simulation.plant import ClosedAssembly, Friction


def test_encoder_round_trip_within_half_a_count():
    th = np.random.default_rng(0).uniform(-7, 7, 1000)
    c = counts_from_angle(th)
    assert c.dtype == np.int64
    err = np.abs(angle_from_counts(c) - th)
    assert err.max() <= math.pi / COUNTS_PER_TURN + 1e-15
    assert err.max() > 0.9 * math.pi / COUNTS_PER_TURN  # quantised, not a pass-through


def test_fast_inverse_equals_batch_ik(robot):
    rng = np.random.default_rng(1)
    fi = FastInverse(robot.geometry)
    lo, hi = robot.params.redundancy.beta_limits
    n = 0
    for _ in range(100):
        p = REFERENCE_POSITION + rng.uniform(-0.1, 0.1, 3)
        Q = rpy_matrix(*rng.uniform(-0.6, 0.6, 3))
        b = rng.uniform(lo, hi, 3)
        ref = solve_batch(robot.geometry, p, Q, b)
        if not ref.ok[0]:
            with pytest.raises(UnreachablePoseError):
                fi.solve(p, Q, b)
            continue
        n += 1
        assert np.abs(np.array(fi.solve(p, Q, b)) - ref.actuated[0]).max() < 1e-12
    assert n > 80


def test_compiled_fast_inverse_equals_python_route(robot):
    """The numba kernel against FastInverse's Python route on 600 poses, every branch of each leg
    and unreachable poses (the same leg and reason raised, never NaN)."""
    from sixplusthree.kinematics.inverse import BRANCHES

    rng = np.random.default_rng(3)
    lo, hi = robot.params.redundancy.beta_limits
    pairs = [(FastInverse(robot.geometry, compiled=False), FastInverse(robot.geometry))]
    pairs += [(FastInverse(robot.geometry, branch=br, compiled=False), FastInverse(robot.geometry, branch=br))
              for br in ((BRANCHES[1], BRANCHES[6], BRANCHES[3]), BRANCHES[5])]
    if not pairs[0][1].compiled:
        pytest.skip("numba is not installed")
    ok = failed = 0
    for k in range(600):
        py, jit = pairs[k % len(pairs)]
        p = REFERENCE_POSITION + rng.uniform(-0.25, 0.25, 3)
        Q = rpy_matrix(*rng.uniform(-0.8, 0.8, 3))
        b = rng.uniform(lo, hi, 3)
        try:
            ref = py.solve(p, Q, b)
        except UnreachablePoseError as exc:
            with pytest.raises(UnreachablePoseError) as got:
                jit.solve(p, Q, b)
            assert str(got.value) == str(exc) and got.value.leg == exc.leg and got.value.reason == exc.reason
            failed += 1
            continue
        out = jit.solve(p, Q, list(b))
        assert np.isfinite(out).all() and np.abs(out - np.array(ref)).max() < 1e-12
        ok += 1
    assert ok > 200 and failed > 50


def test_closed_assembly_closes_loops_and_matches_ik(robot):
    rng = np.random.default_rng(2)
    q0 = configuration_from_pose(robot, REFERENCE_POSITION, np.eye(3), np.full(3, math.pi / 2))
    asm = ClosedAssembly(robot, q0)
    for _ in range(5):
        p = REFERENCE_POSITION + rng.uniform(-0.03, 0.03, 3)
        Q = rpy_matrix(*rng.uniform(-0.15, 0.15, 3))
        b = np.full(3, math.pi / 2) + rng.uniform(-0.1, 0.1, 3)
        q_ik = configuration_from_pose(robot, p, Q, b)
        q = asm.update(q_ik[robot.actuated_q]).copy()
        assert asm.residual < 1e-12 and residual_norm(robot, q) < 1e-12
        np.testing.assert_allclose(asm.p, p, atol=1e-12)
        np.testing.assert_allclose(asm.Q, Q, atol=1e-12)
        np.testing.assert_allclose(q[robot.redundant_q], b, atol=1e-12)


def test_quintic_boundary_conditions_and_derivatives():
    s, ds, dds = quintic(np.array([0.0, 1.0]))
    np.testing.assert_allclose(s, [0, 1])
    np.testing.assert_allclose(ds, [0, 0])
    np.testing.assert_allclose(dds, [0, 0])
    tau = np.linspace(0.05, 0.95, 19)
    h = 1e-6
    np.testing.assert_allclose(quintic(tau)[1], (quintic(tau + h)[0] - quintic(tau - h)[0]) / (2 * h), atol=1e-7)
    np.testing.assert_allclose(quintic(tau)[2], (quintic(tau + h)[1] - quintic(tau - h)[1]) / (2 * h), atol=1e-6)


def test_trajectory_reference_is_continuous_and_reaches_waypoints(robot_proto):
    r = robot_proto
    p0 = REFERENCE_POSITION
    wps = [Waypoint(p0, np.eye(3), openings=(0.0125, 0.0125)),
           Waypoint(p0 + [0.05, 0, -0.03], rpy_matrix(0, 0.3, 0.2), openings=(0.025, 0.005), duration=0.5)]
    ref = sample(r, wps, 1e-3, hold_s=0.1)
    assert len(ref) == 601
    np.testing.assert_allclose(ref.position[-1], p0 + [0.05, 0, -0.03], atol=1e-12)
    np.testing.assert_allclose(ref.theta_dot[0], 0, atol=1e-4)  # one-sided 2nd-order difference at the start
    np.testing.assert_allclose(ref.theta_dot[-1], 0, atol=1e-12)  # held
    # eq. (40): the openings at the end give beta_1 = arccos(delta_1/A - 1/2), beta_3 = arccos(1/2 - delta_3/A)
    np.testing.assert_allclose(ref.beta[-1], [math.acos(1 - 0.5), math.pi / 2, math.acos(0.5 - 0.2)], atol=1e-12)
    # continuity: no motor angle jumps more than the motion allows
    assert np.abs(np.diff(ref.theta, axis=0)).max() < 0.01
    # the references of eq. (43) are consistent: integrating theta_d' gives theta_d
    integ = ref.theta[0] + np.cumsum(ref.theta_dot[:-1] + ref.theta_dot[1:], axis=0) * 0.5 * ref.dt
    assert np.abs(integ - ref.theta[1:]).max() < 1e-5


def test_trajectory_refuses_mixed_redundancy(robot_proto):
    p0 = REFERENCE_POSITION
    with pytest.raises(ParameterError):
        sample(robot_proto, [Waypoint(p0, np.eye(3), beta=np.full(3, 1.5)), Waypoint(p0, np.eye(3), openings=(0.01, 0.01))], 1e-3)


def test_switch_enters_on_both_thresholds_and_releases_after_quiet_time():
    dt = 5e-4
    sw = DoubleThresholdSwitch(SwitchThresholds(position_error_rad=0.002, velocity_rad_s=0.1, release_s=0.01), dt)
    z = np.zeros(9)
    big_e, fast = z.copy(), z.copy()
    big_e[4], fast[4] = 0.003, 0.5
    assert sw.update(big_e, z) == POSITION_CONTROL  # error without motion: a disturbance (gravity)
    assert sw.update(z, fast) == POSITION_CONTROL  # motion without error: not a guidance command
    assert sw.update(big_e, fast) == USER_GUIDANCE
    slow = z.copy()
    slow[7] = 0.2
    for _ in range(100):  # any moving actuator keeps the guidance, whatever the error
        assert sw.update(z, slow) == USER_GUIDANCE
    for _ in range(100):  # held away from the reference (a wall): still guidance
        assert sw.update(big_e, z) == USER_GUIDANCE
    modes = [sw.update(z, z) for _ in range(25)]
    assert modes[:19] == [USER_GUIDANCE] * 19 and modes[-1] == POSITION_CONTROL  # released after 20 quiet periods
    assert sw.switches == 2


def test_walls_clip_position_and_rpy():
    w = VirtualWalls(x=(-0.1, 0.05), roll=(-0.2, 0.2))
    p, Q, active = w.apply(np.array([0.07, 0.0, 0.3]), rpy_matrix(0.3, 0.1, -0.2))
    assert active
    np.testing.assert_allclose(p, [0.05, 0.0, 0.3])
    import pinocchio as pin

    np.testing.assert_allclose(pin.rpy.matrixToRpy(Q), [0.2, 0.1, -0.2], atol=1e-12)
    assert w.penetration(np.array([0.07, 0, 0])) == pytest.approx(0.02)
    p2, Q2, active2 = w.apply(np.array([0.0, 0.0, 0.3]), np.eye(3))
    assert not active2 and Q2 is not None
    with pytest.raises(ParameterError):
        VirtualWalls(x=(0.1, 0.0))


def test_hand_wrench_is_a_spring_damper_towards_the_target():
    tgt = OscillationTarget(np.zeros(3), [Oscillation(0, 0.15, 1.5, 0.0, 3.0, ramp=0.4)])
    x, v = tgt.at(1.0)
    h = 1e-6
    np.testing.assert_allclose(v, (tgt.at(1.0 + h)[0] - tgt.at(1.0 - h)[0]) / (2 * h), atol=1e-6)
    assert np.all(tgt.at(0.0)[0] == 0) and np.all(tgt.at(3.0)[0] == 0)
    hand = SimulatedHand(MinimumJerkTarget(np.zeros(3), np.array([0.1, 0, 0]), 0.0, 1.0), np.eye(3), release_s=2.0)
    w = hand.wrench(1.5, np.zeros(3), np.eye(3), np.zeros(6))
    np.testing.assert_allclose(w[:3], [hand.o.stiffness * 0.1, 0, 0])
    assert not np.any(hand.wrench(2.5, np.zeros(3), np.eye(3), np.zeros(6)))


def test_hand_identity_grasp_and_kept_target_equal_the_general_route():
    """The identity grasp's shortcut (Q_t Q^T taken as Q^T) gives the wrench of the general formula
    K_r log3(Q_t Q^T) - D_r omega bit for bit, and ``last_target`` is the target's position at t,
    held or released."""
    import pinocchio as pin

    rng = np.random.default_rng(3)
    tgt = OscillationTarget(np.array([0.0, 0.0, 0.3]), [Oscillation(0, 0.15, 1.5, 0.0, 3.0), Oscillation(2, 0.1, 2.3, 1.0, 3.0)])
    hand = SimulatedHand(tgt, np.eye(3), release_s=2.0)
    assert hand._identity and not SimulatedHand(tgt, rpy_matrix(0.0, 0.0, 1e-3))._identity
    o = hand.o
    for t in (0.0, 0.7, 1.5, 2.5):
        Q = rpy_matrix(*rng.normal(scale=0.2, size=3))
        p, tw = rng.normal(scale=0.01, size=3) + [0, 0, 0.3], rng.normal(size=6)
        w = hand.wrench(t, p, Q, tw).copy()
        x, v = tgt.at(t)
        assert np.array_equal(hand.last_target, x)
        if t < 2.0:
            assert np.array_equal(w[:3], o.stiffness * (x - p) + o.damping * (v - tw[:3]))
            assert np.array_equal(w[3:], o.rot_stiffness * pin.log3(np.eye(3) @ Q.T) - o.rot_damping * tw[3:])
        else:
            assert not w.any()


def test_settled_legends_draw_the_pixels_of_best():
    """control.figures._settle_legends fixes each "best" legend at the location matplotlib's search
    chooses: the PNG bytes equal those of the figure drawn with "best"."""
    from sixplusthree.control.figures import _settle_legends
    from sixplusthree.figures import figure
    from sixplusthree.io import png_bytes

    t = np.linspace(0.0, 1.0, 4000)

    def draw(settle, shift):
        fig = figure(figsize=(4.0, 3.0), dpi=80)
        axes = fig.subplots(2, 1)
        for k, ax in enumerate(axes):
            for j in range(3):
                ax.plot(t, np.sin(6 * t + j + shift + k) * (1 + j) + 3 * (t - shift) ** 2, lw=1.0, label=f"line {j}")
            ax.legend(fontsize=7)
        fig.tight_layout()
        fig.set_layout_engine(None)
        if settle:
            _settle_legends(fig)
        locs = [ax.get_legend()._loc for ax in axes]
        return png_bytes(fig), locs

    for shift in (0.0, 0.5, 1.0):
        ref, locs0 = draw(False, shift)
        got, locs = draw(True, shift)
        assert locs0 == [0, 0] and 0 not in locs
        assert got == ref


def test_friction_validation():
    f = Friction(viscous=0.01, coulomb=0.02)
    np.testing.assert_allclose(f.torque(np.full(9, 1.0)), 0.01 + 0.02 * np.tanh(1e3))
    with pytest.raises(ParameterError):
        Friction(viscous=-1.0)


@pytest.mark.parametrize("redundancy", ["singularity_avoidance", "gripper"])
def test_algorithm1_reference_is_ik_of_fk_with_walls_and_beta(robot_proto, redundancy):
    """One guidance cycle: the reference is the IK of the FK pose of the encoder counts, clipped
    by the walls, with beta -> 90 deg (or beta_1, beta_3 kept: the user's gripper opening)."""
    from sixplusthree.control.controllers import CollaborativeController, ControllerOptions

    r = robot_proto
    beta = np.radians([100.0, 85.0, 80.0])
    p = REFERENCE_POSITION + [0.07, 0.0, 0.0]
    Q = rpy_matrix(0.1, 0.0, 0.0)
    q = configuration_from_pose(r, p, Q, beta)
    walls = VirtualWalls(x=(-0.1, 0.05), roll=(-0.05, 0.05))
    opts = ControllerOptions(thresholds=SwitchThresholds(position_error_rad=-1.0, velocity_rad_s=-1.0), walls=walls,
                             redundancy=redundancy)
    ctrl = CollaborativeController(r, 5e-4, p, Q, opts)
    counts = counts_from_angle(q[r.actuated_q])
    ctrl.reset(counts)
    tau = ctrl.cycle(counts)
    assert ctrl.mode == USER_GUIDANCE and ctrl.wall_active and np.all(np.isfinite(tau))
    b_new = np.array([ctrl.beta[0], math.pi / 2, ctrl.beta[2]]) if redundancy == "gripper" else np.full(3, math.pi / 2)
    import pinocchio as pin

    p_new, Q_new, _ = walls.apply(ctrl.p, ctrl.Q)  # the FK pose of the counts, clipped
    assert p_new[0] == 0.05 and abs(pin.rpy.matrixToRpy(Q_new)[0] - 0.05) < 1e-12
    want = solve_batch(r.geometry, p_new, Q_new, b_new).actuated[0]
    assert np.abs(ctrl.theta_d - want).max() < 1e-12
    # the FK of the quantised counts is within the encoder resolution of the true pose
    assert np.abs(ctrl.beta - beta).max() < 5e-3 and np.linalg.norm(ctrl.p - p) < 5e-4


@pytest.mark.parametrize("forced", [True, False])
def test_compiled_collaborative_cycle_equals_numpy_route(robot_proto, forced):
    """CollaborativeController's compiled small steps (counts to angles, filters, wrapped errors;
    FK and IK kernels) against its numpy route over 400 cycles of a motion that pushes into the
    walls: the same torques, references and modes to 1e-12 (forced guidance, or the switch)."""
    from sixplusthree.control.controllers import CollaborativeController
    from sixplusthree.jit import HAVE_NUMBA

    if not HAVE_NUMBA:
        pytest.skip("numba not installed")
    r = robot_proto
    t = np.arange(400) * 5e-4
    P = REFERENCE_POSITION + np.outer(np.sin(2 * math.pi * 2.0 * t), [0.08, 0.02, 0.0])
    R = np.array([rpy_matrix(0.12 * math.sin(2 * math.pi * 3.0 * x), 0.0, 0.0) for x in t])
    B = np.radians([100.0, 85.0, 80.0]) + np.outer(t, [1.0, 0.0, -1.0])
    ik = solve_batch(r.geometry, P, R, B)
    assert ik.ok.all()
    counts = counts_from_angle(ik.actuated)
    th = SwitchThresholds(position_error_rad=-1.0, velocity_rad_s=-1.0) if forced else SwitchThresholds()
    for redundancy in ("singularity_avoidance", "gripper"):
        opts = ControllerOptions(thresholds=th, walls=VirtualWalls(x=(-0.05, 0.05), roll=(-0.08, 0.08)),
                                 redundancy=redundancy)
        a = CollaborativeController(r, 5e-4, P[0], R[0], opts)
        b = CollaborativeController(r, 5e-4, P[0], R[0], opts, compiled=False)
        assert a.compiled and not b.compiled
        a.reset(counts[0])
        b.reset(counts[0])
        modes, walls = set(), 0
        for c in counts:
            x, y = a.cycle(c).copy(), b.cycle(c).copy()
            assert np.abs(x - y).max() <= 1e-12 * max(1.0, np.abs(y).max())
            assert np.abs(a.theta_d - b.theta_d).max() <= 1e-12 and a.mode == b.mode
            modes.add(a.mode)
            walls += a.wall_active
        assert USER_GUIDANCE in modes and walls > 20 and a.ik_failures == b.ik_failures


def test_compiled_torque_law_equals_the_leg_model_route(robot):
    """LegTorqueLaw's compiled kernel (three legs in one call) = LegModel.evaluate's M_i u + tau_gi
    to 1e-12 relative, with and without the feed-forward (eqs. 43, 44) and with other gains; an
    open five-bar raises AssemblyError on both routes."""
    from sixplusthree.dynamics import kernels
    from sixplusthree.errors import AssemblyError

    if not kernels.HAVE_NUMBA:
        pytest.skip("numba not installed")
    from sixplusthree.control.controllers import LegTorqueLaw

    opts = ControllerOptions()
    fast, ref = LegTorqueLaw(robot, opts), LegTorqueLaw(robot, opts, compiled=False)
    assert fast.compiled and not ref.compiled
    rng = np.random.default_rng(7)
    th0 = configuration_from_pose(robot, REFERENCE_POSITION, np.eye(3), np.full(3, math.pi / 2))[robot.actuated_q]
    for _ in range(4):
        th = th0 + 0.15 * rng.normal(size=9)
        e, de, acc = rng.normal(size=9), rng.normal(size=9), rng.normal(size=9)
        for a, g in ((acc, None), (None, None), (None, Gains(bandwidth_hz=25.0))):
            x = fast.torques(th, None, e, de, a, g).copy()
            y = ref.torques(th, None, e, de, a, g).copy()
            assert np.abs(x - y).max() <= 1e-12 * np.abs(y).max()
    for t2, t3 in ((0.3, 0.3), (1.0, 1.0 + 1e-9)):  # links i2, i6 aligned: singular; just past it: open
        bad = th0.copy()
        bad[4], bad[5] = t2, t3  # leg 2
        for law in (fast, ref):
            with pytest.raises(AssemblyError):
                law.torques(bad, None, np.zeros(9), np.zeros(9))
