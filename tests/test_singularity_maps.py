"""Workspace maps of the closeness measures and the non-redundant counterpart."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm

from sixplusthree.geometry import RobotGeometry
from sixplusthree.kinematics.jacobians import leg_jacobians, leg_vectors
from sixplusthree.kinematics.leg import leg_inverse
from sixplusthree.parameters import load_parameters
from sixplusthree.singularity import maps
from sixplusthree.singularity import nonredundant as nr
from sixplusthree.singularity.measures import all_measure_names, evaluate


@pytest.fixture(scope="module", params=["prototype", "paper_workspace"])
def geom(request):
    return RobotGeometry.from_parameters(load_parameters(request.param))


def skew(w):
    return np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])


def test_translational_map_matches_pointwise_evaluation_and_masks(geom):
    xs = np.linspace(-0.9, 0.9, 7)  # reaches far outside the workspace
    beta = np.radians([97.0] * 3)
    m = maps.translational_map(geom, beta, xs, xs, [0.2, 0.4])
    assert m.shape == (2, 7, 7)
    assert m.reachable.any() and not m.reachable.all()
    k = (1, 3, 3)
    ref = evaluate(geom, [xs[3], xs[3], 0.4], np.eye(3), beta)
    assert np.allclose(m.values[k], ref.stacked(True))
    for name in all_measure_names():
        v = m.measure(name)
        assert np.array_equal(np.ma.getmaskarray(v), ~m.reachable)
        assert np.all(np.isfinite(v.compressed()))
    s = m.summary()
    assert s["n_reachable"] == int(m.reachable.sum())
    assert s["platform_measures_constant"]  # sets one and two do not depend on the pose at fixed beta
    header, rows = maps.csv_rows(m)
    text = "\n".join(",".join(r) for r in rows).lower()
    assert "nan" not in text
    unreach = [r for r in rows if r[header.index("reachable")] == "0"]
    assert unreach and all(r[header.index("platform.set_two")] == "" for r in unreach)
    assert all(r[header.index("nearest")] != "" for r in rows if r[header.index("reachable")] == "1")


def test_orientational_map_reference_point(geom):
    beta = np.radians([90.0] * 3)
    o = maps.orientational_map(geom, beta, tilts=np.radians([0.0, 30.0]), azimuths=np.radians([0.0, 120.0]),
                               torsions=np.radians([-30.0, 0.0]))
    ref = evaluate(geom, maps.REFERENCE_POSITION, np.eye(3), beta)
    assert np.allclose(o.values[1, 0, 0], ref.stacked(True))
    Q = maps.tilt_torsion_matrix(math.radians(120), math.radians(30), math.radians(-30))
    assert np.allclose(o.values[0, 1, 1], evaluate(geom, maps.REFERENCE_POSITION, Q, beta).stacked(True))
    s = o.summary()
    assert s["n_singular"] == 0 and s["minimum"]["measure"] > 0.1


def test_nonredundant_jacobian_matches_finite_differences(geom):
    """J_nr t gives the actuated rates through rows 2, 3 of eq. (9): s3.rdot = w22 th2dot,
    -(l7/l3) s5.rdot = w32 th2dot + w33 th3dot, checked against central differences of the leg IK."""
    p = np.array([0.01, -0.02, 0.35])
    Q = maps.tilt_torsion_matrix(0.3, math.radians(35), -0.4)
    J, status = nr.nonredundant_jacobian(geom, p, Q)
    assert (status == 0).all()
    S = nr.platform_revolute_centres(geom, p, Q)
    sol = leg_inverse(geom, S)
    lv = leg_vectors(geom, sol.theta1, sol.theta2, sol.q_elbow, sol.theta3, sol.q_knee)
    _, W = leg_jacobians(geom, lv)
    k = geom.l7 / geom.l3
    rng = np.random.default_rng(1)
    for _ in range(3):
        t = rng.normal(size=6)
        h = 1e-6

        def act(s):
            pp, QQ = p + s * h * t[:3], expm(skew(s * h * t[3:])) @ Q
            so = leg_inverse(geom, nr.platform_revolute_centres(geom, pp, QQ))
            return np.stack([so.theta2, so.theta3], -1)

        th = (act(1) - act(-1)) / (2 * h)  # (3 legs, 2)
        Jt = (J @ t).reshape(3, 2)
        for i in range(3):
            assert abs(Jt[i, 0]) > 1e-3
            assert Jt[i, 0] == pytest.approx(W[i, 1, 1] * th[i, 0], abs=1e-6)
            assert Jt[i, 1] == pytest.approx((W[i, 2, 1] * th[i, 0] + W[i, 2, 2] * th[i, 1]) / (-k), abs=1e-6)


def test_nonredundant_is_singular_somewhere_redundant_is_not(geom):
    az = np.radians(np.arange(0, 360, 30.0))
    tl = np.radians(np.arange(0, 121, 10.0))
    to = np.radians(np.arange(-180, 181, 30.0))
    scan = nr.orientational_scan(geom, azimuths=az, tilts=tl, torsions=to)
    s = scan.summary()
    assert s["n_reachable"] == scan.measure.count() > 0
    assert 0.05 < s["opposite_sign_fraction"] < 0.95  # det J_nr changes sign inside the grid
    assert s["singular_fraction_sign_change"] > 0
    # at Q = I all six lines meet the z axis (they lie in the vertical leg planes): the torsion
    # twist is in the null space
    J, _ = nr.nonredundant_jacobian(geom, maps.REFERENCE_POSITION, np.eye(3))
    assert np.max(np.abs(J @ np.array([0, 0, 0, 0, 0, 1.0]))) < 1e-12
    assert s["singular_at_identity"]
    red = maps.orientational_map(geom, np.radians([90.0] * 3), azimuths=az, tilts=tl, torsions=to)
    det = red.measure("platform.det_J")
    assert det.min() > 0.5 and det.max() - det.min() < 1e-9
    header, rows = nr.csv_rows(scan)
    assert len(rows) == scan.measure.size and "nan" not in "".join(",".join(r) for r in rows).lower()
