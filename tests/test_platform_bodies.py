"""The platform's collision bodies (``limits.platform_body``, ``limits.platform_plate``): the
cylinders each model puts on the platform, the pairs Coal then checks, and a pose where the
models disagree (a link i3 crossing an edge of the triangle between two d_i)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
import yaml

from sixplusthree.errors import ParameterError
from sixplusthree.model.feasibility import FeasibilityChecker
from sixplusthree.model.loading import load_robot
from sixplusthree.parameters import load_parameters, resolve_path
from sixplusthree.workspace.axis_rotations import AxisRotationOptions, axis_rotation, largest_axis_rotations

PLATE = {"radius": 0.08, "thickness": 0.006}


def _variant(tmp_path, body, plate=None, base="paper_workspace"):
    data = yaml.safe_load(resolve_path(base).read_text())
    data["limits"]["platform_body"] = body
    data["limits"]["platform_plate"] = plate
    data["name"] = f"{base}_{body}{'_plate' if plate else ''}"
    path = tmp_path / f"{data['name']}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return load_robot(load_parameters(path, warn=False))


@pytest.fixture(scope="module")
def models(tmp_path_factory):
    d = tmp_path_factory.mktemp("platform")
    return {"none": _variant(d, "none"), "spokes": _variant(d, "spokes"), "triangle": _variant(d, "triangle"),
            "plate": _variant(d, "spokes", PLATE)}


def _platform_cylinders(robot):
    out = []
    for g in robot.collision_model.geometryObjects:
        if robot.model.frames[g.parentFrame].name == "platform":
            axis = g.placement.rotation[:, 2]
            h = g.geometry.halfLength
            c = g.placement.translation
            out.append((g.name, c - h * axis, c + h * axis, g.geometry.radius))
    return out


def _pairs(robot):
    gos = robot.collision_model.geometryObjects
    body = {k: robot.model.frames[g.parentFrame].name for k, g in enumerate(gos)}
    return sorted(tuple(sorted((body[cp.first], body[cp.second]))) for cp in robot.collision_model.collisionPairs)


def _d(robot):
    Rp = robot.params.geometry.R_p
    return [Rp * np.array([np.cos(a), np.sin(a), 0.0]) for a in (0.0, 2 * np.pi / 3, 4 * np.pi / 3)]


def _same_segment(a0, a1, b0, b1):
    return (np.allclose(a0, b0, atol=1e-12) and np.allclose(a1, b1, atol=1e-12)) or (
        np.allclose(a0, b1, atol=1e-12) and np.allclose(a1, b0, atol=1e-12))


def test_each_model_puts_its_cylinders_on_the_platform(models):
    d = _d(models["spokes"])
    rad = models["spokes"].params.limits.link_radius
    assert _platform_cylinders(models["none"]) == []
    spokes = _platform_cylinders(models["spokes"])
    assert len(spokes) == 3 and all(r == rad for *_, r in spokes)
    for di in d:  # one cylinder from the centre O' to each d_i
        assert sum(_same_segment(a, b, np.zeros(3), di) for _, a, b, _ in spokes) == 1
    tri = _platform_cylinders(models["triangle"])
    assert len(tri) == 3
    for i, j in ((0, 1), (1, 2), (2, 0)):  # one bar between each two d_i
        assert sum(_same_segment(a, b, d[i], d[j]) for _, a, b, _ in tri) == 1
    plate = _platform_cylinders(models["plate"])
    assert len(plate) == 4
    disc = [c for c in plate if c[3] == PLATE["radius"]]
    assert len(disc) == 1
    _, a, b, _ = disc[0]  # axis along the platform normal, below the spokes' cylinders
    np.testing.assert_allclose(np.abs(b - a), [0, 0, PLATE["thickness"]], atol=1e-12)
    assert max(a[2], b[2]) == pytest.approx(-rad)


def test_pairs_per_platform_model(models):
    spokes, tri, none, plate = (_pairs(models[k]) for k in ("spokes", "triangle", "none", "plate"))
    assert spokes == tri  # the same bodies: three cylinders on the platform either way
    with_platform = [p for p in spokes if "platform" in p]
    # the platform's cylinders pair with every body not connected to it: links i1-i3, i5, i6 of each leg
    partners = sorted({b for p in with_platform for b in p if b != "platform"})
    assert partners == sorted(f"leg{i}_{k}" for i in (1, 2, 3) for k in ("link1", "link2", "link3", "link5", "link6"))
    assert len(with_platform) == 3 * len(partners)
    assert none == [p for p in spokes if "platform" not in p]  # none: exactly those pairs gone
    assert sorted(set(plate) - set(spokes)) == [] and len(plate) == len(spokes) + len(partners)
    assert len(models["spokes"].collision_model.collisionPairs) - len(models["none"].collision_model.collisionPairs) == 45


def test_a_torsion_where_the_triangle_stops_and_the_spokes_do_not(models):
    """At a torsion of -170 deg (Q = Rz) the links i3 cross the triangle's edge (a body the
    prototype does not have): infeasible with the triangle, feasible with spokes or none."""
    verdict = {}
    for k in ("none", "spokes", "triangle"):
        r = models[k]
        chk = FeasibilityChecker(r)
        res = chk.check_poses(np.array([[0.0, 0.0, 0.35]]), pin.rpy.rpyToMatrix(0, 0, np.radians(-170.0))[None],
                              np.array([r.params.redundancy.beta]))
        verdict[k] = (bool(res.ok[0]), res.pairs[0])
    assert verdict["none"][0] and verdict["spokes"][0]
    assert not verdict["triangle"][0]
    assert any("platform" in p for p in verdict["triangle"][1])


def test_platform_body_is_checked(tmp_path):
    data = yaml.safe_load(resolve_path("prototype").read_text())
    data["limits"]["platform_body"] = "hexagon"
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ParameterError, match="limits.platform_body = 'hexagon'; allowed: none, spokes, triangle"):
        load_parameters(path)


def test_the_shipped_sets_use_spokes():
    for name in ("prototype", "paper_workspace"):
        p = load_parameters(name, warn=False)
        assert p.limits.platform_body == "spokes" and p.limits.platform_plate is None


def test_axis_rotations_of_the_prototype(robot_proto):
    """Sec. IX's rotations about x, y, z at the reference position: a grid reading at 5 deg,
    each reach feasible and the next step beyond it not (checked pose by pose)."""
    s = largest_axis_rotations(robot_proto, AxisRotationOptions(step_deg=5.0))
    chk = FeasibilityChecker(robot_proto)
    beta = np.array([robot_proto.params.redundancy.beta])
    p = np.array([[0.0, 0.0, 0.35]])
    for k, a in enumerate("xyz"):
        R = axis_rotation(k, np.array([0.3]))[0]
        w = pin.log3(R)
        np.testing.assert_allclose(w, 0.3 * np.eye(3)[k], atol=1e-12)  # a right-handed turn about the axis
        for key, sense in (("min_rad", -1), ("max_rad", 1)):
            ang = np.degrees(s[a][key])
            rpy = np.zeros(3)
            rpy[k] = np.radians(ang)
            assert chk.check_poses(p, pin.rpy.rpyToMatrix(rpy)[None], beta).ok[0]
            if abs(ang) < 180.0:
                rpy[k] = np.radians(ang + sense * 5.0)
                assert not chk.check_poses(p, pin.rpy.rpyToMatrix(rpy)[None], beta).ok[0]


def test_workspace_studies_name_the_platform_model(models):
    from sixplusthree.workspace import orientational as ori
    from sixplusthree.workspace.study import orientational_report

    assert models["spokes"].params.limits.platform_model == "spokes"
    assert models["plate"].params.limits.platform_model == "spokes + plate r 80 mm, t 6 mm"
    res = ori.compute(models["plate"], ori.OrientationalOptions(step_deg=30.0, jobs=1))
    s = res.summary()
    assert s["platform_model"] == "spokes + plate r 80 mm, t 6 mm"
    assert "platform bodies spokes + plate r 80 mm, t 6 mm" in orientational_report(res.params_name, s, [])
