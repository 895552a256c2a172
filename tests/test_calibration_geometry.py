"""Per-leg geometry: a parameter set with per_leg corrections is validated, and IK, FK (numpy,
the fast Python route and the compiled kernel, the global sextic), the Jacobians, the URDF and
the Pinocchio model all use the same per-leg values. The random set has every deviation
non-zero, the out-of-plane ones too (tilted e_i2, S_i off the five-bar plane, tilted platform
revolutes, d_i off the platform plane: about 1 mm and 0.5 deg)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sixplusthree.calibration import sets
from sixplusthree.errors import ParameterError
from sixplusthree.geometry import REFERENCE_POSITION, RobotGeometry
from sixplusthree.kinematics.forward import forward_kinematics, leg_forward, platform_residual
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
    ez = np.array(sets.kind_of()) == "encoder_zero"
    assert np.allclose(g.readings(g.joint_angles(th)), th) and np.allclose(g.joint_angles(th), th - dev[ez])
    # the out-of-plane deviations: all drawn, all non-zero, in the geometry
    block = {k: dev[np.array(sets.kind_of()) == k] for k, _, _ in sets.KINDS}
    for k in ("e2_tilt", "S_offset", "d_axis_tilt", "d_offset_z"):
        assert np.all(block[k] != 0.0), k
    assert not g.planar_legs and not g.planar_platform
    assert np.array_equal(g.e2_tilt, block["e2_tilt"]) and np.array_equal(g.S_offset, block["S_offset"])
    assert np.allclose(g.d[:, 2], block["d_offset_z"], rtol=0, atol=1e-15)
    n = g.platform_axes
    assert np.allclose(np.linalg.norm(n, axis=1), 1) and np.all(np.degrees(np.arccos(n[:, 2])) < 0.75)
    e2, u, a = g.plane_frame(np.zeros(3))
    assert np.allclose(np.sum(e2 * g.e1, axis=1), np.sin(block["e2_tilt"]), rtol=0, atol=1e-15)
    assert np.allclose(np.sum(a * e2, axis=1), 0, atol=1e-15) and np.allclose(np.sum(u * e2, axis=1), 0, atol=1e-15)


def test_per_leg_file_without_the_new_keys_loads_as_before(per_leg_file, tmp_path):
    """A per_leg section of the first files (no e2_tilt, S_offset, d_axis_tilt, d_offset_z) is
    the robot without out-of-plane deviations: the planar routes, bit for bit those of the same
    deviations with explicit zeros; a zero per_leg section gives the nominal IK bit for bit."""
    import yaml

    from sixplusthree.parameters import PER_LEG_OPTIONAL

    path, _ = per_leg_file
    data = yaml.safe_load(path.read_text())
    for k in PER_LEG_OPTIONAL:
        data["per_leg"].pop(k)
    old = tmp_path / "old.yaml"
    old.write_text(yaml.safe_dump(data))
    g = RobotGeometry.from_parameters(load_parameters(old))
    assert g.planar_legs and g.planar_platform and np.all(g.e2_tilt == 0) and np.all(g.d[:, 2] == 0)
    for k in PER_LEG_OPTIONAL:
        data["per_leg"][k] = [[0.0, 0.0] for _ in range(3)] if k == "d_axis_tilt" else [0.0] * 3
    old.write_text(yaml.safe_dump(data))
    gz = RobotGeometry.from_parameters(load_parameters(old))
    p, Q, beta = _poses(10)
    a, b = solve_batch(g, p, Q, beta), solve_batch(gz, p, Q, beta)
    assert np.array_equal(a.actuated, b.actuated) and np.array_equal(a.r, b.r)
    # the nominal robot: a per_leg section of zeros changes no bit of the IK, fast or numpy
    base = load_parameters("prototype")
    g0 = RobotGeometry.from_parameters(base)
    g00 = RobotGeometry.from_parameters(sets.with_per_leg(base, np.zeros(sets.SIZE)))
    a0, b0 = solve_batch(g0, p, Q, beta), solve_batch(g00, p, Q, beta)
    assert np.array_equal(a0.actuated, b0.actuated) and np.array_equal(a0.q_knee, b0.q_knee)
    for compiled in (False, True):
        assert np.array_equal(np.asarray(FastInverse(g0, compiled=compiled).solve(p[0], Q[0], beta[0])),
                              np.asarray(FastInverse(g00, compiled=compiled).solve(p[0], Q[0], beta[0])))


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
    for k in range(3):  # the nominal-plane sextic, polished on the full equations
        sols, _ = solutions(g, ik.actuated[k])
        assert min(np.max(np.abs(s.position - p[k])) + np.max(np.abs(s.beta - beta[k])) for s in sols) < 1e-9
        for s in sols:
            assert np.max(np.abs(platform_residual(g, ik.r[k], s.position, s.rotation))) <= 1e-12
    lf = leg_forward(g, ik.actuated)
    assert np.max(np.abs(lf.r - ik.r)) < 1e-12 and np.all(lf.labels() == "+/outer/p")
    # every IK branch closes the leg at S_i (the closed form of theta_i1 has two roots: + and -)
    from sixplusthree.kinematics.inverse import solve_all_branches

    allb = solve_all_branches(g, p, Q, beta)
    assert np.all(allb.status == 0)
    for k in range(allb.status.shape[1]):
        pts = g.leg_points(*(getattr(allb, j)[:, k] for j in ("theta1", "theta2", "q_elbow", "theta3", "q_knee")))
        assert np.max(np.abs(pts["S"] - allb.r)) < 1e-12
        assert np.max(np.abs(np.linalg.norm(pts["G5"] - pts["G"], axis=-1))) < 1e-12
    # the per-leg values matter: the nominal model misses these poses by about a millimetre
    g0 = RobotGeometry.from_parameters(load_parameters("prototype"))
    fk0 = forward_kinematics(g0, ik.actuated, p, Q)
    assert np.max(np.abs(fk0.position - p)) > 1e-4


def test_per_leg_jacobians_against_finite_differences(per_leg_file):
    """M_i = dS_i/dtheta_i (eq. 16) against the leg FK, and J t = K thetadot (eq. 30) against the
    IK of a pose moved along a random twist (central differences, h = 1e-6)."""
    from sixplusthree.geometry import rotation_vector_matrix
    from sixplusthree.kinematics.inverse import JOINTS
    from sixplusthree.kinematics.velocity import FastJacobians, jacobians_at_pose

    path, _ = per_leg_file
    g = RobotGeometry.from_parameters(load_parameters(path))
    p, Q, beta = _poses(6, seed=5)
    vj = jacobians_at_pose(g, p, Q, beta)
    ik = solve_batch(g, p, Q, beta)
    assert np.max(np.abs(vj.Wi[..., 1:, 0])) > 1e-6  # theta_i1 now moves S_i in the five-bar plane too
    h = 1e-6
    th = ik.actuated.reshape(-1, 3, 3)
    M = np.zeros_like(vj.M)
    for j in range(3):
        tp, tm = th.copy(), th.copy()
        tp[..., j] += h
        tm[..., j] -= h
        M[..., j] = (leg_forward(g, tp.reshape(-1, 9)).r - leg_forward(g, tm.reshape(-1, 9)).r) / (2 * h)
    assert np.max(np.abs(M - vj.M)) < 1e-8
    rng = np.random.default_rng(0)
    t, bd = rng.normal(size=(6, 6)), rng.normal(size=(6, 3))

    def ik_at(s):
        return solve_batch(g, p + s * t[:, :3], rotation_vector_matrix(s * t[:, 3:]) @ Q, beta + s * bd).actuated

    thd = (ik_at(h) - ik_at(-h)) / (2 * h)
    assert np.max(np.abs(np.einsum("nij,nj->ni", vj.J, t) - np.einsum("nij,nj->ni", vj.K, thd))) < 1e-8
    J, K = FastJacobians(g).evaluate(p[0], Q[0], *(getattr(ik, j)[0] for j in JOINTS))
    assert np.allclose(J, vj.J[0], rtol=0, atol=1e-14) and np.allclose(K, vj.K[0], rtol=0, atol=1e-14)


def test_noise_free_identification_with_the_out_of_plane_deviations():
    """The identification estimates the out-of-plane deviations too: noise-free, 16 poses, a
    random truth that has them; the residual vanishes and they are recovered."""
    from sixplusthree.calibration import measurements as M
    from sixplusthree.calibration import model as MO
    from sixplusthree.calibration.identify import IdentifyOptions, compute
    from sixplusthree.model.loading import load_robot

    robot = load_robot("prototype")
    rng = np.random.default_rng(21)
    truth = MO.random_truth(rng)
    g = RobotGeometry.from_parameters(sets.with_per_leg(robot.params, truth))
    p, Q, beta = _poses(16, seed=8)
    meas = M.simulate(g, M.simulated_setup(rng), p, Q, beta, 0, rng, 0.0, 0.0)
    res = compute(robot, IdentifyOptions(meas, truth=truth))
    s = res.summary()
    assert s["position_error_rms_before_m"] > 5e-4 and s["position_error_max_after_m"] < 1e-9
    new = [n for n, k in zip(sets.names(), sets.kind_of(), strict=True)
           if k in ("e2_tilt", "S_offset", "d_axis_tilt") and n not in MO.FRAME_FIXED]
    assert set(new).isdisjoint(s["unidentifiable_parameters"])
    pe = s["parameter_error_max"]
    assert pe["e2_tilt_rad"] < 1e-7 and pe["d_axis_tilt_rad"] < 1e-7 and pe["S_offset_m"] < 1e-10, pe
    assert {"leg1.d_offset_z", "leg2.d_offset_z", "leg3.d_offset_z"} <= set(MO.FRAME_FIXED)


def test_per_leg_urdf_closure(per_leg_file):
    from sixplusthree.model.configuration import solve_pose
    from sixplusthree.model.loading import load_robot

    path, _ = per_leg_file
    robot = load_robot(path)
    p, Q, beta = _poses(5, seed=11)
    for k in range(5):
        res = solve_pose(robot, p[k], Q[k], beta[k])
        assert res.residual < 1e-10
    # the simulator's assembly (compiled FastForward kernel, the full platform equations; and the
    # Python route) closes the loops without a Newton polish
    from sixplusthree.simulation.plant import ClosedAssembly

    th = solve_batch(robot.geometry, p, Q, beta).actuated
    for compiled in (True, False):
        asm = ClosedAssembly(robot, solve_pose(robot, p[0], Q[0], beta[0]).q, compiled=compiled)
        for k in range(1, 5):
            asm.update(th[0] + 0.02 * (th[k] - th[0]))
            assert asm.residual < 1e-10 and asm.polished == 0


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
    (lambda d: d["per_leg"].update(e2_tilt=[0.0, 0.3, 0.0]), "per_leg.e2_tilt[1] = 0.3 rad is out of the allowed range"),
    (lambda d: d["per_leg"].update(S_offset=[0.0, 0.0, 0.1]), "per_leg.S_offset[2] = 0.1 m is out of the allowed range"),
    (lambda d: d["per_leg"].update(d_axis_tilt=[0.0, 0.0, 0.0]), "per_leg.d_axis_tilt[0] must be a list of 2 numbers"),
    (lambda d: d["per_leg"].update(d_offset_z="1 mm"), "per_leg.d_offset_z must be a list of 3 numbers"),
    (lambda d: d["per_leg"].update(S_ofset=[0.0] * 3), "unknown key(s) in 'per_leg': S_ofset"),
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
