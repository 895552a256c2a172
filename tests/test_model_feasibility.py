"""The feasibility checker (model/feasibility.py): each limit of Sec. VII-A and the collisions
at their boundaries, the beta range, and its violation list against its pose route."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from sixplusthree.model.collision import geometry_data
from sixplusthree.model.configuration import configuration_from_pose, reference_configuration
from sixplusthree.model.feasibility import FeasibilityChecker
from sixplusthree.workspace.translational import TranslationalOptions
from sixplusthree.workspace.translational import compute as translational

BETA97 = np.full(3, np.deg2rad(97.0))


@pytest.fixture(scope="module")
def checker(robot_paper):
    return FeasibilityChecker(robot_paper)


def test_two_links_pushed_into_each_other_fail_with_that_pair(robot_paper, checker):
    """Turn leg 1's first joint from the reference until the checker reports a collision: the
    pair it names is the pair that all-pairs Coal finds closer than the safety distance."""
    q0 = reference_configuration(robot_paper)
    j = robot_paper.joint_q_index("leg1_theta1")
    angles = np.linspace(0.0, 2.5, 501)
    qs = np.tile(q0, (angles.size, 1))
    qs[:, j] += angles
    res = checker.check_configurations(qs)
    hit = np.nonzero(res.failed == "collision")[0]
    assert hit.size, "no collision found turning theta11"
    k = int(hit[0])
    assert res.ok[k - 1] or res.failed[k - 1] != "collision"
    gdata = geometry_data(checker.gmodel)
    pin.computeDistances(robot_paper.model, robot_paper.create_data(), checker.gmodel, gdata, qs[k])
    cm = checker.gmodel
    ref = {tuple(sorted((robot_paper.model.frames[cm.geometryObjects[cp.first].parentFrame].name,
                         robot_paper.model.frames[cm.geometryObjects[cp.second].parentFrame].name)))
           for cp, r in zip(cm.collisionPairs, gdata.distanceResults) if r.min_distance < 0.005}
    assert {tuple(sorted(p)) for p in res.pairs[k]} == ref and ref
    rep = checker.limits_report(qs[k])
    assert not rep["within_limits"] and "collision" in rep["failed"] and rep["collisions"]


def _boundary(ch, pose_of, lo, hi, iters=50):
    """Bisection on t in [lo, hi] (lo feasible, hi not) for the first failure of pose_of(t)."""
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        p, Q, b = pose_of(mid)
        if ch.check_poses(p[None], Q[None], b[None]).ok[0]:
            lo = mid
        else:
            hi = mid
    return lo, hi


@pytest.mark.parametrize("limit", ["type_I", "s2_s7_angle", "spherical_range", "collision", "platform_z"])
def test_just_past_each_limit_fails_with_it(robot_paper, checker, limit):
    """Find a translational ray stopped by ``limit``, bisect its boundary: just inside passes,
    just past fails with that limit, and the limit's margin there is about zero."""
    if limit == "platform_z":
        def pose_of(t):
            return np.array([0.0, 0.0, 0.1 - t]), np.eye(3), BETA97
        lo, hi = 0.0, 0.2
    else:
        res = translational(robot_paper, TranslationalOptions(step_m=0.05, dp_step_m=0.005, step_deg=15, jobs=1))
        js, ts = np.nonzero(res.stopped_by == limit)
        assert js.size, f"no ray stopped by {limit}"
        j, t = int(js[0]), int(ts[0])
        h, th = res.h[j], res.theta[t]

        def pose_of(d):
            return np.array([d * np.cos(th), d * np.sin(th), h]), np.eye(3), BETA97
        lo, hi = res.dp_max[j, t], res.dp_max[j, t] + 0.005
    lo, hi = _boundary(checker, pose_of, lo, hi)
    assert hi - lo < 1e-9
    p, Q, b = pose_of(lo - 1e-7)
    inside = checker.check_poses(p[None], Q[None], b[None])
    p, Q, b = pose_of(hi + 1e-7)
    past = checker.check_poses(p[None], Q[None], b[None])
    assert inside.ok[0]
    assert not past.ok[0] and past.failed[0] == limit
    assert abs(past.margins[limit][0]) < 1e-5
    if limit == "collision":
        assert past.pairs[0]


def test_beta_range_limit(robot_proto):
    ch = FeasibilityChecker(robot_proto, ignore_collisions=True)
    lo, hi = robot_proto.params.redundancy.beta_limits
    p = np.array([[0.0, 0.0, 0.35]] * 2)
    Q = np.broadcast_to(np.eye(3), (2, 3, 3))
    b = np.array([[lo + 1e-6, np.pi / 2, np.pi / 2], [lo - 1e-6, np.pi / 2, np.pi / 2]])
    res = ch.check_poses(p, Q, b)
    assert res.ok[0] and res.failed[1] == "beta_range"


def test_limits_agree_with_the_overlay_checks(robot_paper, checker):
    """The kinematic limits of the checker's pose route and its violation list (what the viewer
draws) agree on 150 random poses."""
    from sixplusthree.orientation import rpy_matrix

    rng = np.random.default_rng(5)
    n = 400
    p = rng.uniform([-0.25, -0.25, 0.05], [0.25, 0.25, 0.6], (n, 3))
    Q = rpy_matrix(*rng.uniform(-1.2, 1.2, (3, n)))
    res = checker.check_poses(p, Q, np.broadcast_to(BETA97, (n, 3)), all_limits=True)
    names = {"S_to_axis1": "type_I"}
    viewer = FeasibilityChecker(robot_paper)
    checked = 0
    for k in np.nonzero(res.failed != "ik")[0][:150]:
        q = configuration_from_pose(robot_paper, p[k], Q[k], BETA97)
        ov = {names.get(v.kind, v.kind) for v in viewer.limit_violations(q)}
        mine = {x for x in ("platform_z", "type_I", "s2_s7_angle", "spherical_range") if res.margins[x][k] < 0}
        assert mine == ov
        checked += 1
    assert checked >= 100


@pytest.mark.parametrize("model_name", ["paper", "full"])
def test_one_configuration_route_equals_the_batch(robot_proto, model_name):
    """``check_configuration`` (compiled kernels, Python floats) gives, configuration by
    configuration, the batch route's verdict, failed and tightest limit, margins, pairs and
    leg state on 600 configurations (near the reference and random, a third feasible), and the
    batch's compiled leg kernel equals the numpy leg state (to 1e-12)."""
    from sixplusthree.model import capsules

    ch = FeasibilityChecker(robot_proto, collision_model=model_name)
    rng = np.random.default_rng(21)
    q0 = reference_configuration(robot_proto)
    legs = np.array([robot_proto.joint_q_index(f"leg{i}_{j}") for i in (1, 2, 3)
                     for j in ("theta1", "theta2", "elbow", "theta3", "knee")])
    q = np.tile(q0, (600, 1))
    spread = np.where(np.arange(600) < 300, 0.1, 0.6)[:, None]
    q[:, legs] += rng.normal(0.0, 1.0, (600, legs.size)) * spread
    q[:, robot_proto.redundant_q] += rng.normal(0.0, 0.3, (600, 3))
    batch = ch.check_configurations(q)
    assert 0.2 < batch.ok.mean() < 0.8 and set(batch.failed) >= {None, "collision", "spherical_range"}
    assert all((f is None) == bool(ok) for f, ok in zip(batch.failed, batch.ok))  # None exactly on a pass
    for k in range(len(q)):
        one = ch.check_configuration(q[k])
        assert (one.ok[0], one.failed[0], one.tightest[0], one.margin[0], one.pairs[0]) == (
            batch.ok[k], batch.failed[k], batch.tightest[k], batch.margin[k], batch.pairs[k])
        assert all(one.margins[n][0] == batch.margins[n][k] for n in batch.margins)
    if capsules.HAVE_NUMBA:
        p, beta, fast = ch.configuration_legs(q)
        ch.compiled = False
        p0, beta0, ref = ch.configuration_legs(q)
        ch.compiled = True
        np.testing.assert_allclose(p, p0, rtol=0, atol=1e-12)
        np.testing.assert_allclose(beta, beta0, rtol=0, atol=1e-12)
        for f in ("axis_distance", "rho", "s2_s7", "spherical", "normal", "link2", "link3"):
            np.testing.assert_allclose(getattr(fast, f), getattr(ref, f), rtol=0, atol=1e-12)


@pytest.mark.parametrize("compiled", [None, False])
def test_limits_report_collision_block_is_all_pairs_coal(robot_proto, compiled):
    """The ``collision`` entry of ``limits_report`` (nearest pair and its distance, colliding
    pairs and their distances) is what all-pairs Coal gives (every pair's distance by
    ``CollisionChecker.distances(exact="all")``), at a clear and a colliding configuration, on
    the compiled and the numpy route."""
    ch = FeasibilityChecker(robot_proto, compiled=compiled)
    q0 = reference_configuration(robot_proto)
    qs = np.tile(q0, (126, 1))
    qs[:, robot_proto.joint_q_index("leg1_theta1")] += np.linspace(0.0, 2.5, 126)
    q1 = qs[int(np.argmax(ch.check_configurations(qs).failed == "collision"))]
    seen_hit = False
    for q in (q0, q1):
        rep = ch.limits_report(q)
        ref = ch.collisions.distances(q[None], exact="all")
        k = int(np.argmin(ref.lower[0]))
        assert rep["collision"]["value"] == ref.lower[0, k]
        assert rep["collision"]["nearest_pair"] == list(ch.collisions.cyl.pair_bodies(k))
        hits = [{"links": list(ch.collisions.cyl.pair_bodies(int(j))), "distance_m": float(ref.lower[0, j])}
                for j in np.nonzero(ref.close[0])[0]]
        assert rep["collisions"] == hits
        seen_hit |= bool(hits)
    assert seen_hit


@pytest.fixture(scope="module")
def built_robot(tmp_path_factory):
    """A perturbed prototype (every per-leg correction drawn, seed 7), loaded."""
    from sixplusthree.calibration import sets
    from sixplusthree.model.loading import load_robot
    from sixplusthree.parameters import load_parameters

    path = tmp_path_factory.mktemp("built") / "built_robot.yaml"
    path.write_text(sets.parameter_text(load_parameters("prototype"), sets.random_deviation(np.random.default_rng(7)),
                                        "built_robot", "a perturbed prototype", "test: random perturbation"))
    return load_robot(path)


def test_compiled_legs_and_segments_follow_a_calibrated_geometry(built_robot):
    """With per-leg corrections (a perturbed prototype), the compiled leg kernel equals the
    numpy leg state and the compiled cylinders' verdicts equal the numpy route's, on 300
    configurations: the kernels read the calibrated per-leg geometry and URDF."""
    from sixplusthree.model import capsules

    if not capsules.HAVE_NUMBA:
        pytest.skip("numba not installed: the numpy route is the only one")
    robot = built_robot
    ch = FeasibilityChecker(robot)
    rng = np.random.default_rng(31)
    q = np.tile(reference_configuration(robot), (300, 1))
    legs = np.array([robot.joint_q_index(f"leg{i}_{j}") for i in (1, 2, 3) for j in ("theta1", "theta2", "elbow", "theta3", "knee")])
    q[:, legs] += rng.normal(0.0, 0.3, (300, legs.size))
    p, beta, fast = ch.configuration_legs(q)
    ch.compiled = False
    _, _, ref = ch.configuration_legs(q)
    ch.compiled = True
    for f in ("axis_distance", "rho", "s2_s7", "spherical", "normal", "link2", "link3"):
        np.testing.assert_allclose(getattr(fast, f), getattr(ref, f), rtol=0, atol=1e-12)
    a = ch.check_configurations(q)
    ch.compiled = ch.collisions.compiled = False
    b = ch.check_configurations(q)
    assert np.array_equal(a.ok, b.ok) and list(a.failed) == list(b.failed) and 0 < a.ok.sum() < 300


def test_rho_limits_use_each_legs_own_link_lengths(built_robot):
    """The s2-s7 angle limit as an interval of rho = |S_i - F_i| (what the workspace marches
    bound) follows each leg's calibrated l2, l3: on 4000 configurations of a perturbed
    prototype with the elbows spread over a turn, the angle is inside its limits exactly where
    rho is inside ``rho_limits`` of its leg (with the nominal lengths 166 leg states disagree)."""
    robot = built_robot
    ch = FeasibilityChecker(robot)
    assert np.ptp(robot.geometry.legs.l2) > 1e-4  # the legs differ
    rng = np.random.default_rng(31)
    q = np.tile(reference_configuration(robot), (4000, 1))
    q[:, [robot.joint_q_index(f"leg{i}_elbow") for i in (1, 2, 3)]] = rng.uniform(-np.pi, np.pi, (4000, 3))
    _, _, L = ch.configuration_legs(q)
    lo, hi = robot.params.limits.s2_s7_angle
    inside_angle = (L.s2_s7 >= lo) & (L.s2_s7 <= hi)
    inside_rho = (L.rho >= ch.rho_limits[0]) & (L.rho <= ch.rho_limits[1])
    assert np.array_equal(inside_angle, inside_rho) and 0.5 < inside_angle.mean() < 0.99
    g = robot.geometry
    nominal = np.sqrt(g.l2**2 + g.l3**2 - 2 * g.l2 * g.l3 * np.cos([lo, hi]))
    assert np.sum(inside_angle != ((L.rho >= nominal[0]) & (L.rho <= nominal[1]))) > 0


@pytest.mark.parametrize("model_name", ["paper", "full"])
def test_one_shot_route_equals_the_compiled_route(robot_proto, model_name):
    """The route of the one-configuration commands (``compiled=False``: numpy leg quantities and
    one all-pairs Coal pass, no numba) gives, on 300 configurations (near the reference and
    random, some feasible, some colliding, some past a joint limit), the compiled route's
    verdict, the first failed limit, every kinematic margin (to 1e-12 in m or rad), the
    colliding pairs, and the nearest pair with its Coal distance (to 1e-12 m; the compiled
    :meth:`CollisionChecker.nearest_pair` asks Coal for a few candidate pairs only)."""
    from sixplusthree.model.feasibility import LIMITS

    one = FeasibilityChecker(robot_proto, collision_model=model_name, compiled=False)
    ref = FeasibilityChecker(robot_proto, collision_model=model_name)
    assert not one.compiled and not one.collisions.compiled
    rng = np.random.default_rng(23)
    q0 = reference_configuration(robot_proto)
    legs = np.array([robot_proto.joint_q_index(f"leg{i}_{j}") for i in (1, 2, 3)
                     for j in ("theta1", "theta2", "elbow", "theta3", "knee")])
    n = 300
    q = np.tile(q0, (n, 1))
    q[:, legs] += rng.normal(0.0, 1.0, (n, legs.size)) * np.where(np.arange(n) < 150, 0.1, 0.6)[:, None]
    q[:, robot_proto.redundant_q] += rng.normal(0.0, 0.3, (n, 3))
    seen = set()
    for k in range(n):
        rep = one.limits_report(q[k])
        res = ref.check_configuration(q[k])
        assert rep["within_limits"] == bool(res.ok[0])
        assert rep["failed"][:1] == ([] if res.ok[0] else [res.failed[0]])
        assert set(rep["failed"]) == {x for x in LIMITS[1:-1] if res.margins[x][0] < 0} | ({"collision"} if res.pairs[0] else set())
        for x in LIMITS[1:-1]:
            assert rep[x]["margin"] == pytest.approx(res.margins[x][0], abs=1e-12)
        assert [tuple(c["links"]) for c in rep["collisions"]] == res.pairs[0]
        i, d = ref.collisions.nearest_pair(q[k])
        assert rep["collision"]["nearest_pair"] == list(ref.collisions.cyl.pair_bodies(i))
        assert rep["collision"]["value"] == pytest.approx(d, abs=1e-12)
        seen.add(res.failed[0])
    assert seen >= {None, "collision", "spherical_range"}
