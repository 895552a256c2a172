"""Inverse kinematics (eq. 36, Appendix B): branches, tree configuration, failures, redundancy modes."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sixplusthree.errors import InputError, UnreachablePoseError
from sixplusthree.geometry import REFERENCE_POSITION
from sixplusthree.kinematics import redundancy
from sixplusthree.kinematics.inverse import (
    BRANCHES,
    branch_index,
    inverse_kinematics,
    inverse_kinematics_all,
    solve_all_branches,
    solve_batch,
    solve_nearest,
    track,
)
from sixplusthree.kinematics.leg import DEFAULT_BRANCH, FIVEBAR_OPEN, OK, OUT_OF_REACH, TYPE_I, leg_inverse
from sixplusthree.model.assembly import closure_residual
from sixplusthree.model.configuration import closure_residuals, configuration_from_pose, solve_pose, tree_configurations
from sixplusthree.orientation import rotation_to_quaternion

from .kinematics_samples import random_poses, reachable_poses

REF = REFERENCE_POSITION


def test_default_branch_is_first_and_labels_round_trip():
    assert BRANCHES[0] == DEFAULT_BRANCH == ("+", "outer", "p")
    assert len(set(BRANCHES)) == 8
    for k, b in enumerate(BRANCHES):
        assert branch_index(b) == k == branch_index("/".join(b))
    with pytest.raises(ValueError, match="allowed"):
        branch_index("+/up/p")


def test_quaternion_matches_pinocchio():
    rng = np.random.default_rng(3)
    Q = np.array([pin.exp3(rng.normal(size=3) * s) for s in rng.uniform(0, 3.1, 500)])
    Q[:3] = [np.eye(3), np.diag([1.0, -1, -1]), np.diag([-1.0, 1, -1])]  # trace <= 0 branches
    ref = np.array([pin.Quaternion(x).coeffs() for x in Q])
    np.testing.assert_allclose(rotation_to_quaternion(Q), ref, atol=1e-15)


def test_every_branch_closes_the_loops_of_the_model(robot):
    """Each of the 8 branches, through inverse_kinematics and through configuration_from_pose."""
    params = robot.params
    p, Q, beta, _ = reachable_poses(params, robot.geometry, 12, seed=5)
    data = robot.create_data()
    n_checked = 0
    for k in range(len(p)):
        allb = inverse_kinematics_all(robot, p[k], Q[k], beta[k])
        for j, br in enumerate(BRANCHES):
            if not all(allb[i][j].status == OK for i in range(3)):
                continue
            res = solve_pose(robot, p[k], Q[k], beta[k], branch=br)
            assert res.residual < 1e-10
            q_ref = configuration_from_pose(robot, p[k], Q[k], beta[k], br)
            np.testing.assert_allclose(res.q, q_ref, atol=1e-14)
            assert np.max(np.abs(closure_residual(robot, data, q_ref, jacobian=False))) < 1e-10
            np.testing.assert_allclose(res.q[robot.actuated_q], res.actuated, atol=0)
            n_checked += 1
    assert n_checked >= 8 * len(p) // 2  # most poses have all 8 branches


def test_branches_are_distinct_and_labelled(robot_paper):
    g = robot_paper.geometry
    p, Q, beta, _ = reachable_poses(robot_paper.params, g, 200, seed=6)
    allb = solve_all_branches(g, p, Q, beta)
    both = np.all(allb.status == OK, axis=1)  # (N, 3) legs with all 8 branches
    act = allb.actuated  # (N, 8, 3, 3)
    for a in range(8):
        for b in range(a + 1, 8):
            diff = np.abs((act[:, a] - act[:, b] + np.pi) % (2 * np.pi) - np.pi).max(axis=-1)
            assert np.all(diff[both] > 1e-6)
    # numeric side of the labels: q_elbow > 0 exactly for +/outer and -/inner
    for j, (b1, be, _) in enumerate(BRANCHES):
        qe = allb.q_elbow[:, j][both]
        assert np.all(qe > 0) if (be == "outer") == (b1 == "+") else np.all(qe < 0)


def test_batch_equals_per_pose_calls(robot_proto):
    g = robot_proto.geometry
    p, Q, beta = random_poses(robot_proto.params, 300, seed=7)
    batch = solve_batch(g, p, Q, beta)
    for k in range(0, 300, 7):
        one = solve_batch(g, p[k], Q[k], beta[k])
        np.testing.assert_array_equal(one.actuated[0], batch.actuated[k])
        np.testing.assert_array_equal(one.status[0], batch.status[k])
    assert np.all(np.isfinite(batch.actuated)) and 0 < batch.ok.mean() < 1


def test_unreachable_pose_names_leg_and_reason(robot_paper):
    with pytest.raises(UnreachablePoseError) as exc:
        inverse_kinematics(robot_paper, [0.0, 0.0, 1.5], np.eye(3), np.deg2rad([97.0] * 3))
    assert exc.value.leg == 1 and "out of reach" in exc.value.reason and "leg 1" in str(exc.value)
    # only leg 3 out of reach: the platform pushed towards leg 1
    p = np.array([0.55, 0.0, 0.05])
    sol = solve_batch(robot_paper.geometry, p, np.eye(3), np.deg2rad([97.0] * 3))
    bad = np.flatnonzero(sol.status[0] != OK) + 1
    assert bad.tolist() == [3] and sol.status[0, 2] == OUT_OF_REACH
    with pytest.raises(UnreachablePoseError) as exc:
        inverse_kinematics(robot_paper, p, np.eye(3), np.deg2rad([97.0] * 3))
    assert exc.value.leg == bad[0] and f"leg {bad[0]}" in str(exc.value)


def test_type_one_configuration_is_reported(robot_proto):
    """S_1 on the axis of the first actuator (alpha = 180 deg: the radial line z = 0)."""
    g = robot_proto.geometry
    S1 = g.F[0] - 0.4 * g.e1[0]
    beta = np.deg2rad([90.0, 90.0, 90.0])
    c1 = g.d[0] + g.l4 * np.array([np.cos(beta[0]), np.sin(beta[0]), 0.0])
    p = S1 - c1
    sol = solve_batch(g, p, np.eye(3), beta)
    assert sol.status[0, 0] == TYPE_I
    with pytest.raises(UnreachablePoseError) as exc:
        inverse_kinematics(robot_proto, p, np.eye(3), beta)
    assert exc.value.leg == 1 and "type I" in exc.value.reason


def test_fivebar_that_cannot_close_is_reported(robot_paper):
    g0 = robot_paper.geometry
    g = dataclasses.replace(g0, dimensions=dataclasses.replace(g0.dimensions, l5=0.2), legs=dataclasses.replace(g0.legs, l5=np.full(3, 0.2)))  # not a parallelogram
    p, Q, beta = random_poses(robot_paper.params, 2000, seed=8)
    sol = solve_batch(g, p, Q, beta)
    assert np.any(sol.status == FIVEBAR_OPEN)
    assert np.all(np.isfinite(sol.actuated)) and np.all(sol.actuated[np.repeat(sol.status != OK, 3, axis=1)] == 0)
    # where it closes, the loop G5 = G holds
    ok = sol.status == OK
    pts = g.leg_points(sol.theta1, sol.theta2, sol.q_elbow, sol.theta3, sol.q_knee)
    assert np.max(np.linalg.norm(pts["G"] - pts["G5"], axis=-1)[ok]) < 1e-12


def test_nearest_branch_follows_previous_angles(robot_proto):
    g = robot_proto.geometry
    beta = np.deg2rad([90.0, 90.0, 90.0])
    for br in BRANCHES:
        prev = inverse_kinematics(g, REF, np.eye(3), beta, branch=br).actuated
        nxt = solve_nearest(g, REF + [0.002, -0.001, 0.001], pin.rpy.rpyToMatrix(0.01, 0, 0.02), beta, prev)
        assert nxt.ok[0] and nxt.branch_labels(0) == ("/".join(br),) * 3
        assert np.max(np.abs(nxt.actuated[0] - prev)) < 0.05


def test_track_is_continuous_and_vectorised(robot_proto):
    g = robot_proto.geometry
    t = np.linspace(0.0, 1.0, 400)
    p = np.stack([0.08 * np.cos(2 * np.pi * t), 0.08 * np.sin(2 * np.pi * t), 0.3 + 0.05 * t], -1)
    Q = np.array([pin.rpy.rpyToMatrix(0.4 * np.sin(6 * x), 0.3 * np.cos(4 * x), 0.5 * x) for x in t])
    beta = np.deg2rad(90.0 + 20.0 * np.sin(2 * np.pi * t))[:, None] * np.ones(3)
    for start in (DEFAULT_BRANCH, ("-", "outer", "x")):
        tr = track(g, p, Q, beta, start=start)
        assert tr.ok.all()
        assert np.all(tr.branch == branch_index(start))
        step = np.abs((np.diff(tr.actuated, axis=0) + np.pi) % (2 * np.pi) - np.pi)
        assert step.max() < 0.05
    # start from motor angles: same as the label start
    a0 = inverse_kinematics(g, p[0], Q[0], beta[0], branch=("+", "inner", "p")).actuated
    tr = track(g, p, Q, beta, start=a0)
    assert np.all(tr.branch == branch_index(("+", "inner", "p")))


def test_tree_configurations_vectorised_match_assembly(robot):
    p, Q, beta, sol = reachable_poses(robot.params, robot.geometry, 30, seed=9)
    q = tree_configurations(robot, sol)
    for k in range(0, 30, 5):
        np.testing.assert_allclose(q[k], configuration_from_pose(robot, p[k], Q[k], beta[k]), atol=1e-14)
    assert np.max(closure_residuals(robot, q)) < 1e-10


def test_bad_inputs_are_value_errors(robot_proto):
    g = robot_proto.geometry
    with pytest.raises(ValueError, match="non-finite"):
        solve_batch(g, [0, 0, np.nan], np.eye(3), [1.5, 1.5, 1.5])
    with pytest.raises(ValueError, match="shape"):
        solve_batch(g, [0, 0], np.eye(3), [1.5, 1.5, 1.5])
    with pytest.raises(ValueError, match="rotation matrix"):
        inverse_kinematics(g, REF, 2 * np.eye(3), [1.5, 1.5, 1.5])


# ------------------------------------------------------------------------ redundancy modes
def test_redundancy_modes(robot_proto, robot_paper):
    np.testing.assert_allclose(redundancy.resolve_beta(robot_paper.params), np.deg2rad([97.0] * 3), atol=1e-15)
    np.testing.assert_allclose(redundancy.resolve_beta(robot_paper.params, "singularity_avoidance"), [np.pi / 2] * 3)
    np.testing.assert_allclose(redundancy.resolve_beta(robot_proto.params), [np.pi / 2] * 3)
    # eq. (40): closed fingers beta_1 = 120, beta_3 = 60 deg; open the reverse; beta_2 = 90 deg
    proto = robot_proto.params
    np.testing.assert_allclose(redundancy.beta_from_gripper(proto, 0.0, 0.0), np.deg2rad([120.0, 90.0, 60.0]), atol=1e-12)
    np.testing.assert_allclose(redundancy.beta_from_gripper(proto, 0.025, 0.025), np.deg2rad([60.0, 90.0, 120.0]),
                               atol=1e-12)
    assert redundancy.opening_range(proto) == pytest.approx((0.0, 0.025), abs=1e-15)
    d = np.random.default_rng(1).uniform(0, 0.025, (50, 2))
    b = redundancy.resolve_beta(proto, "gripper", openings=d)
    np.testing.assert_allclose(redundancy.gripper_openings(proto, b), d, atol=1e-15)
    assert np.all((b >= np.deg2rad(60) - 1e-15) & (b <= np.deg2rad(120) + 1e-15))


@pytest.mark.parametrize("d1, d3, name", [(0.0251, 0.01, "delta_1"), (0.01, -0.001, "delta_3")])
def test_gripper_out_of_range_says_the_range(robot_proto, d1, d3, name):
    with pytest.raises(ValueError) as exc:
        redundancy.beta_from_gripper(robot_proto.params, d1, d3)
    msg = str(exc.value)
    assert name in msg and "[0, 25] mm" in msg and "[60, 120] deg" in msg


def test_beta_limits_and_gripper_only_with_gripper(robot_proto, robot_paper):
    with pytest.raises(ValueError, match=r"beta_2 = 130 deg .*\[60, 120\] deg"):
        redundancy.check_beta(robot_proto.params, np.deg2rad([90.0, 130.0, 90.0]))
    with pytest.raises(ValueError, match="no gripper"):
        redundancy.beta_from_gripper(robot_paper.params, 0.01, 0.01)
    with pytest.raises(ValueError, match="unknown redundancy mode"):
        redundancy.resolve_beta(robot_paper.params, "free")


# ------------------------------------------------------------------------ properties
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    xyz=st.tuples(*(st.floats(-0.8, 0.8),) * 2, st.floats(-0.3, 1.2)),
    rpy=st.tuples(*(st.floats(-np.pi, np.pi),) * 3),
    beta=st.tuples(*(st.floats(-np.pi, np.pi),) * 3),
)
def test_batch_never_returns_nan_and_status_matches_geometry(robot_paper, xyz, rpy, beta):
    """Anywhere (even far out of the workspace): finite outputs; OK legs reproduce S_i."""
    g = robot_paper.geometry
    Q = pin.rpy.rpyToMatrix(*rpy)
    allb = solve_all_branches(g, np.array(xyz), Q, np.array(beta))
    assert np.all(np.isfinite(allb.actuated))
    for j, _br in enumerate(BRANCHES):
        ok = allb.status[0, j] == OK
        pts = g.leg_points(allb.theta1[0, j], allb.theta2[0, j], allb.q_elbow[0, j], allb.theta3[0, j],
                           allb.q_knee[0, j])
        err = np.linalg.norm(pts["S"] - allb.r[0], axis=-1)
        assert np.all(err[ok] < 1e-12)
        # out of reach exactly when |S - F| is outside [|l2 - l3|, l2 + l3]
        reach = np.linalg.norm(allb.r[0] - g.F, axis=-1)
        far = (reach > g.l2 + g.l3 + 1e-12) | (reach < abs(g.l2 - g.l3) - 1e-12)
        assert np.all(allb.status[0, j][far] == OUT_OF_REACH)


def test_leg_inverse_reproduces_points_on_all_branches(robot):
    g = robot.geometry
    p, Q, beta, sol = reachable_poses(robot.params, g, 500, seed=10)
    for br in BRANCHES:
        s = leg_inverse(g, sol.r, br)
        pts = g.leg_points(s.theta1, s.theta2, s.q_elbow, s.theta3, s.q_knee)
        ok = s.status == OK
        assert np.max(np.linalg.norm(pts["S"] - sol.r, axis=-1)[ok]) < 1e-12
        assert np.max(np.linalg.norm(pts["G"] - pts["G5"], axis=-1)[ok]) < 1e-12


def test_spherical_centres_are_eq_36_of_the_geometry(robot):
    from sixplusthree.kinematics.inverse import spherical_centres_from_pose

    p, Q, beta = random_poses(robot.params, 200, seed=12)
    np.testing.assert_allclose(spherical_centres_from_pose(robot.geometry, p, Q, beta),
                               robot.geometry.platform_points(p, Q, beta)[1], atol=1e-15)


def _leg_points(g, sol, k):
    """Joint points (N, 3 legs, 3) of branch k: elbow E, S_i, five-bar joints H (i5-i6) and G (i3-i5)."""
    from sixplusthree.geometry import rotate

    t1, t2, qe, t3, qk = (getattr(sol, j)[:, k] for j in ("theta1", "theta2", "q_elbow", "theta3", "q_knee"))
    u = rotate(np.broadcast_to(g.e1, t1.shape + (3,)), t1, np.broadcast_to(g.u_0, t1.shape + (3,)))

    def direction(a):
        return np.cos(a)[..., None] * g.e1 + np.sin(a)[..., None] * u

    E = g.F + g.l2 * direction(t2)
    S = E + g.l3 * direction(t2 + qe)
    H = g.F + g.l6 * direction(t3)
    G = H + g.l5 * direction(t3 + qk)
    return E, S, H, G


def test_branch_labels_say_where_the_joints_are(robot):
    """elbow 'outer': E on the side of the line F_i S_i where e_i1 continues beyond F_i; 'p': the
    five-bar is a parallelogram (G - E = H - F); +/e/f and -/e/f: the same joint points, with
    theta_i1 + pi and the five-bar angles mirrored."""
    from sixplusthree.kinematics.inverse import SAME_POINTS
    from sixplusthree.kinematics.leg import same_points

    g = robot.geometry
    p, Q, beta, _ = reachable_poses(robot.params, g, 300, seed=11)
    allb = solve_all_branches(g, p, Q, beta)
    ok = allb.status == OK  # (N, 8, 3)
    for k, (t, e, f) in enumerate(BRANCHES):
        E, S, H, G = _leg_points(g, allb, k)
        np.testing.assert_allclose(S[ok[:, k]], allb.r[ok[:, k]], atol=1e-9)  # the leg reaches S_i
        side = np.einsum("...i,...i", np.cross(S - g.F, E - g.F), np.cross(S - g.F, g.e1))
        assert np.all(side[ok[:, k]] > 0) if e == "outer" else np.all(side[ok[:, k]] < 0), (t, e, f)
        gap = np.linalg.norm((G - E) - (H - g.F), axis=-1)[ok[:, k]]
        assert np.all(gap < 1e-9) if f == "p" else np.all(gap > 1e-6), (t, e, f)
        j = SAME_POINTS[k]
        assert BRANCHES[j] == same_points(BRANCHES[k]) and BRANCHES[j][1:] == (e, f) and BRANCHES[j][0] != t
        both = ok[:, k] & ok[:, j]
        assert both.sum() > 100
        for P, P2 in zip((E, S, H, G), _leg_points(g, allb, j)):
            np.testing.assert_allclose(P[both], P2[both], atol=1e-9)
        a, a2 = allb.actuated[:, k][both], allb.actuated[:, j][both]
        wrap = lambda x: (x + np.pi) % (2 * np.pi) - np.pi  # noqa: E731
        np.testing.assert_allclose(wrap(a2[:, 0] - a[:, 0] - np.pi), 0.0, atol=1e-9)
        np.testing.assert_allclose(wrap(a2[:, 1:] + a[:, 1:]), 0.0, atol=1e-9)
    # the 4 groups of joint points differ from each other
    E = [_leg_points(g, allb, k)[0] for k in range(4)]
    allok = np.all(ok[:, :4], axis=1)
    for a in range(4):
        for b in range(a + 1, 4):
            if BRANCHES[a][1] != BRANCHES[b][1]:
                assert np.all(np.linalg.norm(E[a] - E[b], axis=-1)[allok] > 1e-6)


def test_unknown_branch_labels_are_refused_naming_the_allowed_ones():
    from sixplusthree.kinematics.leg import canonical_branch

    assert canonical_branch("-/outer/x") == ("-", "outer", "x") == canonical_branch(("-", "outer", "x"))
    for bad in ("-/in/p", "+/out/p", "+/outer", "+/outer/p/x"):
        with pytest.raises(InputError, match="unknown branch .* allowed"):
            canonical_branch(bad)
