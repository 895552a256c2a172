"""The batch collision distances (model/collision.py) and the tree kinematics behind them
(model/tree_kinematics.py), against Pinocchio and all-pairs Coal."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from sixplusthree.model.collision import geometry_data
from sixplusthree.model.configuration import reference_configuration
from sixplusthree.model.feasibility import FeasibilityChecker
from sixplusthree.model.tree_kinematics import TreeKinematics


def _random_tree_configurations(robot, n, seed, spread=0.6):
    rng = np.random.default_rng(seed)
    q0 = reference_configuration(robot)
    q = np.tile(q0, (n, 1))
    legs = np.concatenate([np.arange(robot.model.joints[robot.model.getJointId(f"leg{i}_theta1")].idx_q,
                                     robot.model.joints[robot.model.getJointId(f"leg{i}_theta1")].idx_q + 5) for i in (1, 2, 3)])
    q[:, legs] += rng.normal(0.0, spread, (n, legs.size))
    q[:, robot.redundant_q] += rng.normal(0.0, 0.4, (n, 3))
    iq = robot.model.joints[robot.root_joint].idx_q
    q[:, iq : iq + 3] += rng.normal(0.0, 0.03, (n, 3))
    return q


def test_tree_kinematics_matches_pinocchio(robot):
    kin = TreeKinematics(robot.model)
    q = _random_tree_configurations(robot, 20, 1)
    R, t = kin.placements(q)
    data = robot.create_data()
    for n in range(len(q)):
        pin.forwardKinematics(robot.model, data, q[n])
        for j in range(robot.model.njoints):
            assert np.allclose(data.oMi[j].rotation, R[j, n], atol=1e-12)
            assert np.allclose(data.oMi[j].translation, t[j, n], atol=1e-12)


@pytest.mark.parametrize("model_name", ["paper", "full"])
def test_fast_collision_route_equals_all_pairs_coal(robot_paper, robot_proto, model_name):
    """The numpy bounds + Coal-near-the-margin verdict equals all-pairs ``pin.computeDistances``
    (distance < safety distance) for every pair of 20,000 random configurations (10,000 per
    robot) with the paper model (3,000 with the full model), many pairs within 1 mm of the margin.
    Both with the same Coal requests (``geometry_data``: no GJK guess cached between calls)."""
    near = 0
    n_cfg = 10_000 if model_name == "paper" else 1_500
    for robot, seed in ((robot_paper, 2), (robot_proto, 3)):
        ch = FeasibilityChecker(robot, collision_model=model_name)
        q = _random_tree_configurations(robot, n_cfg, seed)
        fast = ch.collisions.distances(q)
        gdata = geometry_data(ch.gmodel)
        data = robot.create_data()
        ref = np.empty_like(fast.lower)
        for n in range(len(q)):
            pin.computeDistances(robot.model, data, ch.gmodel, gdata, q[n])
            ref[n] = [r.min_distance for r in gdata.distanceResults]
        margin = robot.params.limits.safety_distance
        np.testing.assert_array_equal(fast.close, ref < margin)
        sep = ref > 0
        assert np.all(fast.lower[sep] <= ref[sep] + 2e-6) and np.all(fast.upper >= ref - 2e-6)
        near += int(np.sum(np.abs(ref - margin) < 1e-3))
        assert fast.n_coal_calls < (0.01 if model_name == "paper" else 0.05) * fast.lower.size
    assert near >= (300 if model_name == "paper" else 30)


@pytest.mark.parametrize("model_name", ["paper", "full"])
def test_masked_collision_distances_equal_the_dense_route(robot_proto, model_name):
    """The refined march asks for some pairs only (``pairs`` mask): on those entries the numpy
    bounds and the choice of Coal calls are bit-identical to the dense route, Coal's distances
    agree within its GJK tolerance (Coal warm-starts GJK from its previous call of a pair, so
    its last digits depend on the call history), and so do the verdicts away from that band;
    the other entries are inf and not close."""
    ch = FeasibilityChecker(robot_proto, collision_model=model_name)
    q = _random_tree_configurations(robot_proto, 2_000, 5)
    dense = ch.collisions.distances(q)
    mask = np.random.default_rng(6).random(dense.lower.shape) < 0.3
    masked = ch.collisions.distances(q, pairs=mask)
    np.testing.assert_array_equal(masked.exact[mask], dense.exact[mask])
    bounds = mask & ~dense.exact
    for f in ("lower", "upper", "close"):
        np.testing.assert_array_equal(getattr(masked, f)[bounds], getattr(dense, f)[bounds])
    coal = mask & dense.exact
    np.testing.assert_allclose(masked.lower[coal], dense.lower[coal], rtol=0, atol=2e-6)
    clear_of_band = coal & (np.abs(dense.lower - robot_proto.params.limits.safety_distance) > 2e-6)
    np.testing.assert_array_equal(masked.close[clear_of_band], dense.close[clear_of_band])
    assert np.all(np.isinf(masked.lower[~mask])) and not masked.close[~mask].any() and not masked.exact[~mask].any()
    assert dense.close[mask].any() and masked.n_coal_calls == int(dense.exact[mask].sum()) > 0


@pytest.mark.parametrize("model_name", ["paper", "full"])
def test_compiled_kernels_equal_the_numpy_route(robot_proto, model_name):
    """The compiled kernels (model/capsules.py) against the numpy route on 2,000 random
    configurations: the cylinders' axis segments to 1e-12 m, every pair's bounds to 1e-12 m
    where both routes use the capsules (the numpy sphere bound is float32: within SPHERE_TOL
    there), the same Coal calls, and the same verdicts, dense and masked."""
    from sixplusthree.model import capsules
    from sixplusthree.model.collision import SPHERE_TOL

    if not capsules.HAVE_NUMBA:
        pytest.skip("numba not installed: the numpy route is the only one")
    ch = FeasibilityChecker(robot_proto, collision_model=model_name)
    cc = ch.collisions
    q = _random_tree_configurations(robot_proto, 2_000, 11, spread=0.4)
    start, d, axis, cen = cc.segments(q)
    R, t = cc.placements(q)
    np.testing.assert_allclose(np.moveaxis(cen, 0, -1), np.swapaxes(t, 0, 1), rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.moveaxis(axis, 0, -1), np.swapaxes(R[..., 2], 0, 1), rtol=0, atol=1e-12)
    for exact in ("margin", "all"):
        cc.compiled = True
        fast = cc.distances(q, exact=exact)
        cc.compiled = False
        ref = cc.distances(q, exact=exact)
        cc.compiled = True
        np.testing.assert_array_equal(fast.exact, ref.exact)
        np.testing.assert_array_equal(fast.close, ref.close)
        assert fast.n_coal_calls == ref.n_coal_calls
        capsule = np.isfinite(ref.upper) | ref.exact
        np.testing.assert_allclose(fast.lower[capsule], ref.lower[capsule], rtol=0, atol=1e-12)
        np.testing.assert_allclose(fast.upper[capsule], ref.upper[capsule], rtol=0, atol=1e-12)
        assert np.all(np.abs(fast.lower - ref.lower)[~capsule] <= SPHERE_TOL)
    mask = np.random.default_rng(12).random(fast.lower.shape) < 0.3
    fm = cc.distances(q, pairs=mask, tight=0.1)
    cc.compiled = False
    rm = cc.distances(q, pairs=mask, tight=0.1)
    cc.compiled = True
    np.testing.assert_array_equal(fm.close, rm.close)
    np.testing.assert_array_equal(fm.exact, rm.exact)
    np.testing.assert_allclose(fm.start, rm.start, rtol=0, atol=1e-12)
    np.testing.assert_allclose(fm.direction, rm.direction, rtol=0, atol=1e-12)
    assert fast.close.any() and fast.n_coal_calls > 0


def test_nearest_pair_is_the_argmin_of_all_pairs_coal(robot_proto):
    """``nearest_pair`` (Coal only for the pairs whose capsule bound comes within two GJK bands
    of the nearest) gives the pair and Coal distance of all-pairs Coal's minimum, on 300
    configurations near the reference and 100 random ones."""
    ch = FeasibilityChecker(robot_proto, collision_model="full")
    q = np.vstack([_random_tree_configurations(robot_proto, 300, 13, spread=0.08),
                   _random_tree_configurations(robot_proto, 100, 14)])
    for k in range(len(q)):
        ref = ch.collisions.distances(q[k : k + 1], exact="all").lower[0]
        i = int(np.argmin(ref))
        assert ch.collisions.nearest_pair(q[k]) == (i, ref[i])
