"""Per-leg geometry: a parameter set with per_leg corrections is validated, and IK, FK (numpy,
the fast Python route and the compiled kernel, the global sextic), the URDF and the Pinocchio
model all use the same per-leg values."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sixplusthree.calibration import sets
from sixplusthree.errors import ParameterError
from sixplusthree.geometry import REFERENCE_POSITION, RobotGeometry
from sixplusthree.kinematics.forward import forward_kinematics
from sixplusthree.kinematics.forward_fast import FastForward
from sixplusthree.kinematics.forward_global import solutions
from sixplusthree.kinematics.inverse import solve_batch
from sixplusthree.kinematics.inverse_fast import FastInverse
from sixplusthree.parameters import load_parameters

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def per_leg_file(tmp_path_factory):
    base = load_parameters("prototype")
    dev = sets.random_deviation(np.random.default_rng(7))
    text = sets.parameter_text(base, dev, "built_robot", "a perturbed prototype", "test: random perturbation")
    path = tmp_path_factory.mktemp("perleg") / "built_robot.yaml"
    path.write_text(text)
    return path, dev


def _poses(n, seed=3):
    rng = np.random.default_rng(seed)
    import pinocchio as pin

    p = REFERENCE_POSITION + rng.uniform(-0.06, 0.06, (n, 3))
    Q = np.array([pin.rpy.rpyToMatrix(*rng.uniform(-0.25, 0.25, 3)) for _ in range(n)])
    beta = rng.uniform(np.deg2rad(70), np.deg2rad(110), (n, 3))
    return p, Q, beta


def test_per_leg_round_trip_and_vector(per_leg_file):
    path, dev = per_leg_file
    params = load_parameters(path)
    assert np.allclose(sets.to_vector(params.per_leg), dev, rtol=0, atol=1e-15)
    g = RobotGeometry.from_parameters(params)
    g0 = RobotGeometry.from_parameters(load_parameters("prototype"))
    assert not g.symmetric and g0.symmetric
    assert np.allclose(g.F - g0.F, dev[:9].reshape(3, 3))
    assert np.allclose(np.linalg.norm(g.e1, axis=1), 1) and np.allclose(np.sum(g.e1 * g.e2_0, axis=1), 0)
    assert np.allclose(g.legs.l2 - g0.legs.l2, dev[18:21])
    th = np.arange(9.0)
    assert np.allclose(g.readings(g.joint_angles(th)), th) and np.allclose(g.joint_angles(th), th - dev[-9:])


def test_per_leg_ik_fk_round_trip(per_leg_file):
    path, _ = per_leg_file
    g = RobotGeometry.from_parameters(load_parameters(path))
    p, Q, beta = _poses(20)
    ik = solve_batch(g, p, Q, beta)
    assert ik.ok.all()
    fk = forward_kinematics(g, ik.actuated, p, Q)
    assert np.max(np.abs(fk.position - p)) < 1e-9 and np.max(np.abs(fk.rotation - Q)) < 1e-9
    assert np.max(np.abs(fk.beta - beta)) < 1e-9
    for compiled in (False, True):
        fast_inv = FastInverse(g, compiled=compiled)
        ff = FastForward(g, compiled=compiled)
        for k in range(5):
            assert np.allclose(fast_inv.solve(p[k], Q[k], beta[k]), ik.actuated[k], rtol=0, atol=1e-12)
            pk, Qk, bk = ff.solve(ik.actuated[k], p[k] + 1e-3, Q[k])
            assert np.max(np.abs(pk - p[k])) < 1e-9 and np.max(np.abs(Qk - Q[k])) < 1e-9
    sols, _ = solutions(g, ik.actuated[0])
    assert min(np.max(np.abs(s.position - p[0])) for s in sols) < 1e-9
    # the per-leg values matter: the nominal model misses these poses by about a millimetre
    g0 = RobotGeometry.from_parameters(load_parameters("prototype"))
    fk0 = forward_kinematics(g0, ik.actuated, p, Q)
    assert np.max(np.abs(fk0.position - p)) > 1e-4


def test_per_leg_urdf_closure(per_leg_file):
    from sixplusthree.model.configuration import solve_pose
    from sixplusthree.model.loading import load_robot

    path, _ = per_leg_file
    robot = load_robot(path)
    p, Q, beta = _poses(5, seed=11)
    for k in range(5):
        res = solve_pose(robot, p[k], Q[k], beta[k])
        assert res.residual < 1e-10


def test_nominal_urdf_unchanged():
    from sixplusthree.description.urdf import build_description

    for name in ("prototype", "paper_workspace"):
        assert build_description(name).urdf == (REPO / "urdf" / f"{name}.urdf").read_text()


@pytest.mark.parametrize("edit, words", [
    (lambda d: d["per_leg"].update(l2=[0.0, 0.0]), "per_leg.l2 must be a list of 3 numbers"),
    (lambda d: d["per_leg"].update(l2=[0.0, 0.3, 0.0]), "per_leg.l2[1] = 0.3 m is out of the allowed range"),
    (lambda d: d["per_leg"]["e1_tilt"].__setitem__(0, [0.5, 0.0]), "per_leg.e1_tilt[0][0] = 0.5 rad"),
    (lambda d: d["per_leg"].pop("encoder_zero"), "missing key(s) in 'per_leg': encoder_zero"),
    (lambda d: d["sources"].pop("per_leg"), "sources.per_leg is missing"),
    (lambda d: d["per_leg"].update(F_offset="x"), "per_leg.F_offset must be a list of 3 lists"),
])
def test_per_leg_validation(per_leg_file, tmp_path, edit, words):
    import yaml

    path, _ = per_leg_file
    data = yaml.safe_load(path.read_text())
    edit(data)
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(data))
    with pytest.raises(ParameterError) as exc:
        load_parameters(bad)
    assert words in str(exc.value) and "\n" not in str(exc.value)
