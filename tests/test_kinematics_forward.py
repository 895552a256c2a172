"""Forward kinematics (Section VI): legs, Newton with a warm start, the global sextic method."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sixplusthree.geometry import REFERENCE_POSITION
from sixplusthree.kinematics.forward import (
    COLLINEAR,
    FIVEBAR_OPEN,
    ForwardKinematicsError,
    forward_kinematics,
    leg_forward,
    platform_newton,
)
from sixplusthree.kinematics.forward_fast import FastForward
from sixplusthree.kinematics.forward_global import (
    forward_kinematics_all,
    select_working,
    sextic_coefficients,
    sextic_value,
    solutions,
    solve_planes,
)
from sixplusthree.kinematics.inverse import BRANCHES, solve_batch, spherical_centres_from_pose
from sixplusthree.kinematics.leg import OK, leg_inverse

from .kinematics_samples import reachable_poses

N_POSES = 10_000


@pytest.fixture(scope="module", params=["prototype", "paper_workspace"])
def cloud(request, robot_proto, robot_paper):
    """10,000 seeded reachable poses over the workspace and their IK (default branch)."""
    robot = robot_proto if request.param == "prototype" else robot_paper
    p, Q, beta, sol = reachable_poses(robot.params, robot.geometry, N_POSES, seed=11)
    return robot, p, Q, beta, sol


def _wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


def test_leg_forward_inverts_every_ik_branch(cloud):
    robot, p, Q, beta, sol = cloud
    g = robot.geometry
    for br in BRANCHES:
        s = leg_inverse(g, sol.r, br)
        ok = s.status == OK
        lf = leg_forward(g, s.actuated, br[2])
        assert np.all(lf.status[ok] == OK)
        assert np.max(np.linalg.norm(lf.r - sol.r, axis=-1)[ok]) < 1e-11
        assert np.all(lf.labels()[ok] == "/".join(br))  # same labels as leg_inverse
        assert np.max(np.abs(_wrap(lf.q_elbow - s.q_elbow))[ok]) < 1e-9
        assert np.max(np.abs(_wrap(lf.q_knee - s.q_knee))[ok]) < 1e-9


def test_ik_then_newton_fk_returns_pose_and_beta(cloud):
    """10,000 poses, warm start ~1 mm and ~0.5 deg away (vectorised Newton). (Another assembly
    mode can lie only ~2.5 deg away when beta is near the edges of the box, so the warm start
    of a control loop, one 0.5 ms step away, is what Newton is for.)"""
    robot, p, Q, beta, sol = cloud
    rng = np.random.default_rng(12)
    Q0 = np.array([pin.exp3(w) for w in rng.normal(size=(len(p), 3)) * np.deg2rad(0.5) / np.sqrt(3)]) @ Q
    p0 = p + rng.normal(size=p.shape) * 0.001 / np.sqrt(3)
    fk = forward_kinematics(robot.geometry, sol.actuated, p0, Q0)
    assert np.all(fk.ok)
    assert np.max(np.abs(fk.position - p)) < 1e-9
    assert np.max(np.abs(fk.rotation - Q)) < 1e-9
    assert np.max(np.abs(_wrap(fk.beta - beta))) < 1e-9


@pytest.mark.slow
def test_ik_then_global_fk_finds_the_pose_among_its_solutions(cloud):
    robot, p, Q, beta, sol = cloud
    res = forward_kinematics_all(robot.geometry, sol.actuated)
    assert np.all(res.status == OK)
    err = (np.abs(res.position - p[:, None]).max(-1) + np.abs(res.rotation - Q[:, None]).max((-2, -1))
           + np.abs(_wrap(res.beta - beta[:, None])).max(-1))
    err = np.where(res.valid, err, np.inf)
    assert np.max(err.min(axis=1)) < 1e-9
    # every solution is a genuine one: its S_i are the legs' S_i, Q is a rotation
    v = res.valid
    r_sol = spherical_centres_from_pose(robot.geometry, res.position[v], res.rotation[v], res.beta[v])
    assert np.max(np.abs(r_sol - np.repeat(res.r[:, None], 12, axis=1)[v])) < 1e-10
    QtQ = np.einsum("nji,njk->nik", res.rotation[v], res.rotation[v])
    assert np.max(np.abs(QtQ - np.eye(3))) < 1e-12 and np.all(np.linalg.det(res.rotation[v]) > 0)
    assert np.all(res.count <= 12) and np.all(res.count >= 1)
    # away from singularities the real roots come in pairs per sign of n (sum is even)
    assert np.mean(res.count % 2 == 0) > 0.999


def test_fast_fk_matches_and_converges_from_a_warm_start(cloud):
    robot, p, Q, beta, sol = cloud
    fk = FastForward(robot.geometry)
    rng = np.random.default_rng(13)
    for k in rng.choice(len(p), 400, replace=False):
        Q0 = pin.exp3(rng.normal(size=3) * 0.005) @ Q[k]
        pk, Qk, bk = fk.solve(sol.actuated[k], p[k] + rng.normal(size=3) * 0.0005, Q0)
        assert np.max(np.abs(pk - p[k])) < 1e-9 and np.max(np.abs(Qk - Q[k])) < 1e-9
        assert np.max(np.abs(_wrap(bk - beta[k]))) < 1e-9
        assert fk.iterations <= 6


def test_compiled_fast_fk_equals_the_python_route(cloud):
    """FastForward's numba kernel and its Python-float route: the same poses, beta and Newton
    iterations (bit for bit in practice; 1e-14 asserted), and the same failures."""
    from sixplusthree.jit import HAVE_NUMBA

    if not HAVE_NUMBA:
        pytest.skip("numba not installed")
    robot, p, Q, beta, sol = cloud
    fc, fp = FastForward(robot.geometry), FastForward(robot.geometry, compiled=False)
    assert fc.compiled and not fp.compiled
    rng = np.random.default_rng(15)
    for k in rng.choice(len(p), 300, replace=False):
        Q0 = pin.exp3(rng.normal(size=3) * 0.005) @ Q[k]
        p0 = p[k] + rng.normal(size=3) * 0.0005
        a, b = fc.solve(sol.actuated[k], p0, Q0), fp.solve(sol.actuated[k], p0, Q0)
        for x, y in zip(a, b):
            assert np.max(np.abs(x - y)) < 1e-14
        assert fc.iterations == fp.iterations
    failures = 0
    for k in range(60):  # far from the guess: some fail, and both the same way
        th = sol.actuated[k] + rng.normal(size=9) * 0.6
        out = []
        for f in (fc, fp):
            try:
                out.append(f.solve(th, p[k], Q[k]))
            except ForwardKinematicsError as exc:
                out.append(str(exc))
        if isinstance(out[0], str):
            failures += 1
            assert out[0] == out[1]
        else:
            assert not isinstance(out[1], str)
            assert max(np.max(np.abs(x - y)) for x, y in zip(*out)) < 1e-14
    assert failures > 0


def test_sextic_has_degree_three_and_its_real_roots_are_the_poses(robot_paper):
    """16 samples show that the degree-4..7 Fourier terms vanish (so 8 samples are exact)."""
    g = robot_paper.geometry
    p, Q, beta, sol = reachable_poses(robot_paper.params, g, 50, seed=14)
    from sixplusthree.kinematics.forward import plane_problem

    pp = plane_problem(sol.r, 1.0)
    d, l4 = g.d[:, :2] / g.R_p, g.l4 / g.R_p
    rho = pp.rho / g.R_p
    phis = 2 * np.pi * np.arange(16) / 16
    P16, _ = sextic_value(d, l4, rho, np.broadcast_to(phis, (50, 16)))
    C16 = np.fft.fft(P16, axis=-1) / 16
    assert np.max(np.abs(C16[:, 4:13])) < 1e-12 * np.max(np.abs(C16))
    C = sextic_coefficients(d, l4, rho)
    np.testing.assert_allclose(C, np.concatenate([C16[:, 13:], C16[:, :4]], axis=1), atol=1e-13)
    # the true in-plane angle is a root
    x0 = Q[:, :, 0]
    phi_true = np.arctan2(np.sum(x0 * pp.b, -1), np.sum(x0 * pp.a, -1))
    up = np.sum(pp.n * Q[:, :, 2], -1) > 0
    Pt, _ = sextic_value(d, l4, rho, phi_true[:, None])
    assert np.max(np.abs(Pt[up, 0])) < 1e-10 * np.max(np.abs(C))


def test_collinear_spherical_centres_are_an_error(robot_paper):
    g = robot_paper.geometry
    r = np.array([[[0.0, 0.0, 0.3], [0.1, 0.0, 0.3], [0.2, 0.0, 0.3]]])
    res = solve_planes(g, r)
    assert res.status[0] == COLLINEAR and res.count[0] == 0 and np.all(res.position == 0)
    p, Q, beta, st_, err = platform_newton(g, r, np.zeros((1, 3)), np.eye(3)[None])
    assert st_[0] == COLLINEAR


def test_fivebar_open_names_the_leg(robot_paper):
    g0 = robot_paper.geometry
    g = dataclasses.replace(g0, dimensions=dataclasses.replace(g0.dimensions, l5=0.2), legs=dataclasses.replace(g0.legs, l5=np.full(3, 0.2)))
    th = np.tile([0.0, 0.0, np.pi], 3)  # E and H opposite: |EH| = 450 mm > l5 + l7
    th[0:3] = [0.0, 1.0, 1.2]
    with pytest.raises(ForwardKinematicsError) as exc:
        solutions(g, th)
    assert exc.value.leg == 2 and "five-bar cannot close" in str(exc.value)
    res = forward_kinematics_all(g, th)
    assert res.status[0] == FIVEBAR_OPEN and res.count[0] == 0
    with pytest.raises(ForwardKinematicsError, match="leg 2"):
        FastForward(g).solve(th, np.zeros(3), np.eye(3))


def test_congruent_triangle_reports_the_singular_family(robot_paper):
    """beta_i = arccos(-l4 / 2 R_p) for all legs: the S_i triangle is congruent to the d_i one, so
    besides isolated poses the platform has a one-parameter family (all s_i4 parallel)."""
    g = robot_paper.geometry
    b = np.arccos(-g.l4 / (2 * g.R_p))
    p, Q = np.array([0.01, 0.02, 0.3]), pin.rpy.rpyToMatrix(0.1, 0.2, 0.3)
    sol = solve_batch(g, p, Q, np.full(3, b))
    sols, raw = solutions(g, sol.actuated[0])
    assert raw.degenerate[0]
    assert min(np.abs(s.position - p).max() + np.abs(s.rotation - Q).max() for s in sols) < 1e-9
    # a generic pose has no such family
    sols, raw = solutions(g, solve_batch(g, p, Q, np.full(3, 1.7)).actuated[0])
    assert not raw.degenerate[0]


def test_working_solution_is_selected_without_guess(robot_proto):
    g = robot_proto.geometry
    rng = np.random.default_rng(15)
    for _ in range(20):
        p = REFERENCE_POSITION + rng.uniform(-0.08, 0.08, 3)
        Q = pin.rpy.rpyToMatrix(*np.deg2rad(rng.uniform(-25, 25, 3)))
        beta = np.deg2rad(rng.uniform(65, 115, 3))
        sols, _ = solutions(g, solve_batch(g, p, Q, beta).actuated[0])
        k = select_working(sols, robot_proto.params.redundancy.beta_limits)
        np.testing.assert_allclose(sols[k].position, p, atol=1e-10)
        np.testing.assert_allclose(sols[k].beta, beta, atol=1e-10)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    tilt=st.floats(0.0, np.deg2rad(80.0)),
    axis=st.floats(-np.pi, np.pi),
    torsion=st.floats(-np.pi, np.pi),
    beta=st.tuples(*(st.floats(np.deg2rad(31.0), np.deg2rad(149.0)),) * 3),
    xyz=st.tuples(st.floats(-0.15, 0.15), st.floats(-0.15, 0.15), st.floats(0.1, 0.5)),
)
def test_property_round_trip_large_tilts_and_any_beta_in_the_box(robot_paper, tilt, axis, torsion, beta, xyz):
    """Tilts up to 80 deg, any torsion, beta anywhere in the singularity-free box (eq. 39)."""
    g = robot_paper.geometry
    from sixplusthree.orientation import tilt_torsion_matrix

    Q = tilt_torsion_matrix(np.array(axis), np.array(tilt), np.array(torsion))
    p, b = np.array(xyz), np.array(beta)
    sol = solve_batch(g, p, Q, b)
    if not sol.ok[0]:
        return
    res = forward_kinematics_all(g, sol.actuated)
    err = np.abs(res.position[0] - p).max(-1) + np.abs(res.rotation[0] - Q).max((-2, -1)) + np.abs(
        _wrap(res.beta[0] - b)).max(-1)
    assert np.min(np.where(res.valid[0], err, np.inf)) < 1e-8
