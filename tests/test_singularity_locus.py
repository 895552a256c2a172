"""Set two in beta space (Fig. 7): the locus, its independence from the pose, the free box."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sixplusthree.geometry import RobotGeometry
from sixplusthree.parameters import load_parameters
from sixplusthree.singularity.locus import (
    CENTER,
    box_edges_and_corners,
    box_grid_check,
    chebyshev,
    graph_root,
    largest_free_box_grid,
    locus_points,
    pose_independence,
    sample_poses,
    singular_cells,
    symmetric_free_box,
)
from sixplusthree.singularity.measures import platform_measures, set_two_det, set_two_from_beta


@pytest.fixture(scope="module")
def geom():
    return RobotGeometry.from_parameters(load_parameters("prototype"))


@pytest.fixture(scope="module")
def box():
    return symmetric_free_box(n=61, check_n=41)


def test_graph_roots_are_on_the_locus():
    rng = np.random.default_rng(0)
    u, v = rng.uniform(0, math.pi, (2, 500))
    for axis in range(3):
        root, ok = graph_root(u, v, axis)
        assert ok.all() and np.all((root >= 0) & (root < math.pi))
        cols = [u, v]
        cols.insert(axis, root)
        assert np.max(set_two_from_beta(np.stack(cols, -1))) < 1e-12
    # the root is the only one in [0, pi): f changes sign exactly once along the solved axis
    x = np.linspace(0, math.pi, 2001)[:-1]
    F = set_two_det(np.stack(np.broadcast_arrays(u[:50, None], v[:50, None], x[None, :]), -1))
    assert np.all(np.sum(np.sign(F[:, 1:]) != np.sign(F[:, :-1]), axis=1) <= 1)


def test_locus_is_independent_of_the_platform_pose(geom):
    pts, _, _ = locus_points(21)
    poses = sample_poses(6, seed=3)
    # the locus points are zeros of the set-two measure of the full J of eq. (31) at every pose
    for p, Q in poses:
        P = np.broadcast_to(p, pts.shape)
        QQ = np.broadcast_to(Q, pts.shape[:-1] + (3, 3))
        _, r, _ = geom.platform_points(P, QQ, pts)
        assert np.max(platform_measures(P, QQ, geom.d, r, geom.R_p)["set_two"]) < 1e-12
    g = np.linspace(0, math.pi, 13)
    betas = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    res = pose_independence(geom, betas, poses)
    assert res["max_deviation_from_formula"] < 1e-12
    assert res["max_deviation_between_poses"] < 1e-12


@pytest.mark.slow
def test_symmetric_box_is_free_and_touches_the_locus(box):
    a = box.half_width
    assert 0 < a < math.pi / 2
    assert box.grid_half_width >= a - 1e-12
    # no singular point inside: a fine grid of the box (shrunk by 0.05 deg) has one sign of f
    mn, constant = box_grid_check(box.low + math.radians(0.05), box.high - math.radians(0.05), n=81)
    assert constant and mn > 0
    assert box.inside_sign_constant and box.inside_min_measure > 0
    # touching: locus points at Chebyshev distance a, on the closed box
    tp = box.touching_points
    assert len(tp) > 0
    assert np.max(set_two_from_beta(tp)) < 1e-12
    assert np.max(np.abs(chebyshev(tp) - a)) < 1e-7
    # a slightly larger box is not free
    _, constant_big = box_grid_check(box.low - math.radians(0.5), box.high + math.radians(0.5), n=81)
    assert not constant_big


def test_no_locus_sample_is_closer_than_the_box(box):
    pts, _, _ = locus_points(121)
    assert chebyshev(pts).min() >= box.half_width - 1e-9


def test_box_agrees_with_eq39_and_touches_the_mixed_edges(box):
    """The paper's (39): 30 < beta_i < 150 deg; the closed box meets the locus along the six
    edges whose two fixed coordinates differ (they include the mixed corners such as (30, 30, 150))."""
    assert math.degrees(box.low) == pytest.approx(30.0, abs=1e-6)
    assert math.degrees(box.high) == pytest.approx(150.0, abs=1e-6)
    edges, corners = box_edges_and_corners(box.low, box.high, n=61)
    singular = [e for e in edges if e["singular_along_whole_edge"]]
    assert len(singular) == 6
    for e in singular:
        vals = sorted(round(math.degrees(v)) for v in e["fixed_rad"].values())
        assert vals == [30, 150]
    for e in edges:
        if e not in singular:
            assert e["max_measure"] > 0.1
    sing_c = [tuple(round(math.degrees(v)) for v in c["beta_rad"]) for c in corners if c["singular"]]
    assert len(sing_c) == 6 and (30, 30, 150) in sing_c
    assert (30, 30, 30) not in sing_c and (150, 150, 150) not in sing_c
    # the touching sets found by the search are those edges
    edge_sets = [t for t in box.touch_sets if len(t.bounds) == 2]
    assert len(edge_sets) == 6
    for t in edge_sets:
        assert sorted(t.bounds.values()) == ["high", "low"]


def test_general_grid_box_agrees_with_the_symmetric_box(box):
    gb = largest_free_box_grid(30)
    cells = singular_cells(30)
    lo, hi = (np.round(gb.bounds_deg / gb.cell_deg).astype(int)).T
    assert not cells[lo[0]:hi[0], lo[1]:hi[1], lo[2]:hi[2]].any()
    assert np.allclose(gb.bounds_deg, [[math.degrees(box.low), math.degrees(box.high)]] * 3, atol=gb.cell_deg)
    # maximal: growing any face by one cell meets a crossing cell
    for k in range(3):
        for side in (0, 1):
            l2, h2 = lo.copy(), hi.copy()
            if side == 0 and l2[k] > 0:
                l2[k] -= 1
            elif side == 1 and h2[k] < 30:
                h2[k] += 1
            else:
                continue
            assert cells[l2[0]:h2[0], l2[1]:h2[1], l2[2]:h2[2]].any()


def test_locus_center_is_far_from_singular():
    assert set_two_from_beta(np.full(3, CENTER)) > 0.5
