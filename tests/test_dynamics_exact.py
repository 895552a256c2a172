"""The exact 9 x 9 dynamics of the closed-loop robot in the actuated coordinates, against
independent evidence: body-by-body energies, finite differences through the assembly,
Pinocchio's constraintDynamics (no mimic joints) and its explicit KKT solve (the prototype's
gripper as joint couplings instead of mimic joints), and energy conservation."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

from sixplusthree.dynamics.energy import kinetic_energy, potential_energy
from sixplusthree.dynamics.exact import ActuatedDynamics, closure_drift
from sixplusthree.model.assembly import closure_residual
from sixplusthree.model.configuration import reference_configuration

from .dynamics_helpers import assembled, random_configurations
from .finite_differences import derivative, jacobian


def test_kinetic_energy_body_by_body(robot):
    """1/2 theta'^T M_a theta' = sum over bodies of 1/2 v_b^T I_b v_b + rotors (12 digits)."""
    D = ActuatedDynamics(robot)
    rng = np.random.default_rng(10)
    for q in random_configurations(robot, 4, seed=11):
        td = rng.normal(size=9)
        t = D.evaluate(q, td)
        assert np.isclose(0.5 * td @ t.M @ td, kinetic_energy(D.model, D.data, q, t.G @ td), rtol=1e-12)
        assert np.allclose(t.M, t.M.T, atol=1e-14)


@pytest.mark.parametrize("mounting", ["upright", "inverted"])
def test_gravity_is_gradient_of_potential(robot, mounting):
    """g_a = dV/dtheta along the closed loops (central differences through the assembly, 1e-7)."""
    D = ActuatedDynamics(robot, mounting)
    q = random_configurations(robot, 1, seed=12)[0]
    th = q[robot.actuated_q]
    V = lambda x: np.array([potential_energy(D.model, D.data, assembled(robot, x, q))])
    fd = jacobian(V, th, h=1e-5)[0]
    g = D.evaluate(q, np.zeros(9)).g
    assert np.allclose(g, fd, atol=1e-7 * max(1.0, np.abs(g).max()))
    assert not np.allclose(g, 0.0)


def test_coriolis_from_lagrange_and_skew_symmetry(robot):
    """c_a = M_a' theta' - dT/dtheta (Lagrange's equations), with M_a' and dT/dtheta by central
    differences through the assembly; hence theta'^T (M_a' - 2 C) theta' = 0 (skew symmetry)."""
    D = ActuatedDynamics(robot)
    q = random_configurations(robot, 1, seed=13)[0]
    th = q[robot.actuated_q]
    td = np.random.default_rng(14).normal(size=9)
    Ma = lambda x: D.evaluate(assembled(robot, x, q), np.zeros(9)).M
    Mdot = derivative(lambda s: Ma(th + s * td), h=1e-4, richardson=True)
    dT = jacobian(lambda x: np.array([0.5 * td @ Ma(x) @ td]), th, h=1e-4, richardson=True)[0]
    c = D.evaluate(q, td).c
    scale = np.abs(c).max()
    assert np.allclose(c, Mdot @ td - dT, atol=1e-8 * scale)
    assert abs(td @ Mdot @ td - 2.0 * td @ c) < 1e-8 * scale * np.abs(td).sum()


def test_closure_drift_is_jacobian_rate(robot):
    """gamma = d/ds [Jc(q(s)) v] along the motion: central differences of the closure Jacobian."""
    D = ActuatedDynamics(robot)
    q = random_configurations(robot, 1, seed=15)[0]
    td = np.random.default_rng(16).normal(size=9)
    Jc, G = D.kinematics(q)
    v = G @ td
    data = robot.create_data()
    fd = derivative(lambda s: closure_residual(robot, data, pin.integrate(robot.model, q, s * v))[1] @ v, h=1e-6)
    assert np.allclose(closure_drift(robot, D.model, D.data, q, v), fd, atol=1e-7)


def test_constraint_dynamics_paper_workspace(robot_paper):
    """Same accelerations as Pinocchio's constraintDynamics on the full tree (no mimic joints):
    motors 1e-8 and every tree coordinate (q'' = G theta'' + G' theta')."""
    r = robot_paper
    D = ActuatedDynamics(r)
    rng = np.random.default_rng(17)
    model, data = D.model, r.model.createData()
    rms = r.rigid_constraint_models
    rds = [c.createData() for c in rms]
    pin.initConstraintDynamics(model, data, rms, rds)
    prox = pin.ProximalSettings(1e-14, 1e-8, 20)
    for q in random_configurations(r, 3, seed=18):
        td, tau = rng.normal(size=9), rng.normal(size=9)
        thdd = D.acceleration(q, td, tau)
        tt = np.zeros(r.nv)
        tt[r.actuated_v] = tau
        v = D.evaluate(q, td).G @ td
        ddq = pin.constraintDynamics(model, data, q, v, tt, rms, rds, prox)
        assert np.abs(ddq[r.actuated_v] - thdd).max() < 1e-8
        assert np.abs(ddq - D.tree_acceleration(q, td, thdd)).max() < 1e-8


def _without_mimic(robot):
    """The prototype's URDF loaded with mimic=False (cranks and jaws independent joints) and
    the jaw coupling as 4 linear joint constraints; returns (robot', map q -> q', map v -> v',
    coupling rows (4 x nv'))."""
    model = pin.buildModelFromXML(robot.urdf_text, mimic=False)
    for name in robot.actuated_names:
        jid = model.getJointId(name)
        model.armature[model.joints[jid].idx_v] = robot.model.armature[robot.model.joints[robot.model.getJointId(name)].idx_v]
    closures = [dataclasses.replace(c, frame1_id=model.getFrameId(c.frame1), frame2_id=model.getFrameId(c.frame2)) for c in robot.closures]
    r2 = dataclasses.replace(robot, model=model, closures=closures)
    coupling = robot.closure_data["gripper"]["coupling"]
    rows = []
    for name, spec in coupling.items():
        row = np.zeros(model.nv)
        row[model.joints[model.getJointId(name)].idx_v] = 1.0
        row[model.joints[model.getJointId(spec["mimic"])].idx_v] = -float(spec["multiplier"])
        rows.append(row)
    src = robot.model

    def conv(x, v: bool):
        out = np.zeros(model.nv if v else model.nq)
        for j in range(1, model.njoints):
            name = model.names[j]
            js = src.joints[src.getJointId(name)]
            jd = model.joints[j]
            i_d = jd.idx_v if v else jd.idx_q
            n = jd.nv if v else jd.nq
            if name in coupling:
                k = src.joints[src.getJointId(coupling[name]["mimic"])]
                out[i_d] = float(coupling[name]["multiplier"]) * x[k.idx_v if v else k.idx_q]
            else:
                i_s = js.idx_v if v else js.idx_q
                out[i_d : i_d + n] = x[i_s : i_s + n]
        return out

    return r2, lambda q: conv(q, False), lambda v: conv(v, True), np.array(rows)


def test_prototype_against_kkt_without_mimic(robot_proto):
    """The prototype's gripper modelled without mimic joints (jaw couplings as 4 extra linear
    constraints), solved by Pinocchio's own KKT forwardDynamics: the motor accelerations equal
    ours from the mimic model (1e-8). Also crba/rnea/gravity with mimic joints are therefore
    trusted: the two models share no mimic code path."""
    r = robot_proto
    assert "gripper" in r.closure_data and r.closure_data["gripper"]["coupling"]
    D = ActuatedDynamics(r)
    r2, qmap, vmap, C = _without_mimic(r)
    m2 = r2.model
    d2 = m2.createData()
    rng = np.random.default_rng(19)
    for q in random_configurations(r, 3, seed=20):
        td, tau = rng.normal(size=9), rng.normal(size=9)
        thdd = D.acceleration(q, td, tau)
        q2, v2 = qmap(q), vmap(D.evaluate(q, td).G @ td)
        e, Jc = closure_residual(r2, d2, q2)
        assert np.abs(e).max() < 1e-12
        J = np.vstack([Jc, C])
        assert np.abs(J @ v2).max() < 1e-12
        gamma = np.concatenate([closure_drift(r2, m2, d2, q2, v2), np.zeros(len(C))])
        tt = np.zeros(m2.nv)
        for k, name in enumerate(r.actuated_names):
            tt[m2.joints[m2.getJointId(name)].idx_v] = tau[k]
        ddq = pin.forwardDynamics(m2, d2, q2, v2, tt, J, gamma, 1e-12)
        idx = [m2.joints[m2.getJointId(n)].idx_v for n in r.actuated_names]
        assert np.abs(ddq[idx] - thdd).max() < 1e-8


def test_pinocchio_refuses_mimic_in_constraint_dynamics(robot_proto):
    """Why the prototype needs the projected route: constraintDynamics refuses mimic joints."""
    r = robot_proto
    data = r.model.createData()
    rds = [c.createData() for c in r.rigid_constraint_models]
    with pytest.raises(Exception, match="[Mm]imic"):
        pin.initConstraintDynamics(r.model, data, r.rigid_constraint_models, rds)
        q = random_configurations(r, 1)[0]
        pin.constraintDynamics(r.model, data, q, np.zeros(r.nv), np.zeros(r.nv), r.rigid_constraint_models, rds,
                               pin.ProximalSettings(1e-12, 1e-6, 3))


def test_wrench_enters_as_jacobian_transpose(robot):
    """A wrench at the platform frame does the same power as G^T Jp^T w on the motors."""
    D = ActuatedDynamics(robot)
    q = random_configurations(robot, 1, seed=21)[0]
    rng = np.random.default_rng(22)
    td, w = rng.normal(size=9), rng.normal(size=6)
    t = D.evaluate(q, td)
    pin.computeJointJacobians(D.model, D.data, q)
    Jp = pin.getFrameJacobian(D.model, D.data, robot.platform_frame, pin.LOCAL_WORLD_ALIGNED)
    assert np.isclose(td @ D.generalized_wrench(q, t.G, w), w @ (Jp @ t.G @ td), rtol=1e-12)
    a0 = D.acceleration(q, td, np.zeros(9))
    a1 = D.acceleration(q, td, np.zeros(9), w)
    assert np.allclose(t.M @ (a1 - a0), D.generalized_wrench(q, t.G, w), atol=1e-10)


def test_free_motion_conserves_energy(robot_proto):
    """No torque, no gravity: RK4 on (q, theta') with q' = G(q) theta' (pin.integrate) and
    theta'' = M_a^-1 (-c_a), 2 s at 0.5 ms: kinetic energy constant to 1e-6 relative, loops
    stay closed (residual < 1e-9 m); the passive Jacobian stays well conditioned (< 1e3)."""
    r = robot_proto
    D = ActuatedDynamics(r)
    D.model.gravity = pin.Motion.Zero()
    q = reference_configuration(r)
    td = np.random.default_rng(24).normal(size=9)
    td *= 0.2 / np.linalg.norm(td)  # rad/s; stays away from singular configurations for 2 s
    dt, n = 5e-4, 4000
    worst = 0.0

    def f(q, w):
        t = D.evaluate(q, w)
        return t.G @ w, np.linalg.solve(t.M, -t.c)

    def energy(q, w):
        return 0.5 * w @ D.evaluate(q, np.zeros(9)).M @ w

    E0 = energy(q, td)
    for _ in range(n):
        v1, a1 = f(q, td)
        v2, a2 = f(pin.integrate(r.model, q, 0.5 * dt * v1), td + 0.5 * dt * a1)
        v3, a3 = f(pin.integrate(r.model, q, 0.5 * dt * v2), td + 0.5 * dt * a2)
        v4, a4 = f(pin.integrate(r.model, q, dt * v3), td + dt * a3)
        q = pin.integrate(r.model, q, dt / 6.0 * (v1 + 2 * v2 + 2 * v3 + v4))
        td = td + dt / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4)
        if _ % 500 == 0:
            worst = max(worst, np.linalg.cond(D.kinematics(q)[0][:, r.passive_v]))
    assert worst < 1e3
    assert abs(energy(q, td) - E0) / E0 < 1e-6
    assert np.abs(closure_residual(r, D.data, q, jacobian=False)).max() < 1e-9


def test_vectorised_closure_jacobian_equals_assembly(robot):
    """dynamics.closure (extended columns folded through the mimic scalings) = model.assembly's."""
    from sixplusthree.dynamics.closure import ClosureJacobian

    C = ClosureJacobian(robot)
    data = robot.create_data()
    for q in random_configurations(robot, 3, seed=40):
        _, J = closure_residual(robot, data, q)
        pin.computeJointJacobians(robot.model, data, q)
        assert np.abs(C.compute(data) - J).max() < 1e-12


def test_crba_rnea_gravity_with_mimic_equal_the_model_without(robot_proto):
    """Why crba, rnea and computeGeneralizedGravity are trusted with mimic joints: with T the
    map v (mimic model) -> v' (the same URDF without mimic joints), M = T^T M' T,
    rnea(q, v, a) = T^T rnea'(q', T v, T a) and g = T^T g' (1e-12)."""
    r = robot_proto
    r2, qmap, vmap, _ = _without_mimic(r)
    m, d = r.model, r.model.createData()
    m2, d2 = r2.model, r2.model.createData()
    T = np.stack([vmap(e) for e in np.eye(r.nv)], axis=1)
    rng = np.random.default_rng(41)
    for q in random_configurations(r, 2, seed=42):
        q2 = qmap(q)
        v, a = rng.normal(size=r.nv), rng.normal(size=r.nv)
        assert np.allclose(pin.crba(m, d, q), T.T @ pin.crba(m2, d2, q2) @ T, atol=1e-12)
        assert np.allclose(pin.rnea(m, d, q, v, a), T.T @ pin.rnea(m2, d2, q2, T @ v, T @ a), atol=1e-11)
        assert np.allclose(pin.computeGeneralizedGravity(m, d, q), T.T @ pin.computeGeneralizedGravity(m2, d2, q2), atol=1e-12)


@pytest.mark.parametrize("route", ["compiled", "numpy"])
def test_fast_routes_equal_the_reference(robot, route):
    """The compiled kernels and the numpy batch route give the reference's M_a, c_a, g_a, G, the
    cached Jc and Jp, and closure_residual's residual, at random assembled configurations with
    random motor velocities (and off the manifold for the residual)."""
    from sixplusthree.dynamics import kernels

    if route == "compiled" and not kernels.HAVE_NUMBA:
        pytest.skip("numba not installed")
    fast, ref = ActuatedDynamics(robot, route=route), ActuatedDynamics(robot, route="reference")
    rng = np.random.default_rng(41)
    data = robot.create_data()
    for q in random_configurations(robot, 4, seed=41):
        for th in (np.zeros(9), rng.normal(size=9)):
            a, b = fast.evaluate(q, th), ref.evaluate(q, th)
            for name in ("M", "c", "g", "G"):
                x, y = getattr(a, name), getattr(b, name)
                assert np.abs(x - y).max() <= 1e-12 * max(1.0, np.abs(y).max()), name
            fast.evaluate(q, th)
            Jc_f, _, _, Jp_f = fast._cache
            assert np.abs(Jc_f - closure_residual(robot, data, q)[1]).max() < 1e-12
            assert np.abs(Jp_f - ref._cache[3]).max() < 1e-14
        e = closure_residual(robot, data, q, jacobian=False)
        assert abs(fast.residual - np.abs(e).max()) < 1e-15
    q = random_configurations(robot, 1, seed=42)[0]
    q[robot.passive_v[0]] += 0.01  # off the manifold: residual and Jc still the reference's
    fast.evaluate(q, np.zeros(9))
    e, J = closure_residual(robot, data, q)
    assert abs(fast.residual - np.abs(e).max()) < 1e-15 and np.abs(fast._cache[0] - J).max() < 1e-12


def test_compiled_kernels_equal_their_python_originals(robot_proto):
    """numba's compilation changes nothing: the two stage kernels = their Python originals (py_func)
    on the same packed tables, off the manifold too (the residual)."""
    from sixplusthree.dynamics import kernels

    if not kernels.HAVE_NUMBA:
        pytest.skip("numba not installed")
    d = ActuatedDynamics(robot_proto, route="compiled")
    t = d._tables
    q = random_configurations(robot_proto, 1, seed=43)[0]
    q[robot_proto.passive_v[0]] += 1e-3
    model, data = d.model, d.data
    M = pin.crba(model, data, q)
    th, tau, w = np.linspace(-1, 1, 9), np.linspace(2, -1, 9), np.array([1.0, -2.0, 3.0, 0.1, 0.2, -0.3])
    out, W0 = {}, t.W.copy()
    for name, pos, vel in (("compiled", kernels.stage_position, kernels.stage_velocity),
                           ("python", kernels.stage_position.py_func, kernels.stage_velocity.py_func)):
        t.W[:] = W0
        res = pos(q, M, th, t.I, t.W)
        vel(q, M, pin.nonLinearEffects(model, data, q, t.v), tau, w, t.I, t.W)
        out[name] = (res, t.Jc.copy(), t.G.copy(), t.Ma.copy(), t.Jp.copy(), t.cb.copy(), t.acc.copy())
    assert out["compiled"][0] > 1e-5  # off the manifold
    for x, y in zip(out["compiled"], out["python"]):
        assert np.abs(np.asarray(x) - np.asarray(y)).max() <= 1e-13 * max(1.0, np.abs(y).max())


def test_compiled_stage_equals_the_reference_acceleration(robot):
    """ActuatedDynamics.stage (compiled route: the loops' joints placed in the kernel, crba and
    nonLinearEffects only from Pinocchio) and terms_acceleration on its stage_terms give the
    reference route's theta'' with a wrench, and the residual of closure_residual."""
    from sixplusthree.dynamics import kernels

    if not kernels.HAVE_NUMBA:
        pytest.skip("numba not installed")
    fast, ref = ActuatedDynamics(robot, route="compiled"), ActuatedDynamics(robot, route="reference")
    assert fast.route == "compiled"
    rng = np.random.default_rng(45)
    data = robot.create_data()
    for q in random_configurations(robot, 3, seed=45):
        th, tau, w = rng.normal(size=9), rng.normal(size=9), rng.normal(size=6)
        a_ref = ref.acceleration(q, th, tau, w)
        scale = np.abs(a_ref).max()
        assert np.abs(fast.stage(q, th, tau, w) - a_ref).max() <= 1e-12 * scale
        assert abs(fast.residual - np.abs(closure_residual(robot, data, q, jacobian=False)).max()) < 1e-15
        fast.stage(q, th, np.zeros(9), None)
        assert np.abs(fast.terms_acceleration(fast.stage_terms(), tau, w) - a_ref).max() <= 1e-12 * scale


def test_compiled_reflected_inertia_equals_the_numpy_one(robot):
    """ActuatedDynamics.reflected_inertia on the compiled route (one kernel) = lambda_from_terms."""
    from sixplusthree.dynamics import kernels
    from sixplusthree.dynamics.reflected import lambda_from_terms

    if not kernels.HAVE_NUMBA:
        pytest.skip("numba not installed")
    d = ActuatedDynamics(robot, route="compiled")
    for q in random_configurations(robot, 3, seed=44):
        L = d.reflected_inertia(q)
        Jc, G, M, Jp = d._cache
        ref = lambda_from_terms(robot, Jc, G, M, Jp, True)
        assert np.abs(L - ref).max() <= 1e-10 * np.abs(ref).max()
        assert np.abs(d.reflected_inertia(q, beta_held=False) - lambda_from_terms(robot, Jc, G, M, Jp, False)).max() < 1e-12
