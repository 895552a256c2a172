"""Identification end to end on the simulator: the planned excitation tracked by the position
controller on the exact plant of a perturbed truth, with the stated noise (16384-count encoders,
current noise 0.02 A at 0.231 N m/A, Coulomb 0.1 N m and viscous 0.02 N m s/rad friction); the
estimate against the truth, a second log (the random feasible trajectory) for validation, the
gravity torques over the workspace grid and the identified parameter set loaded and simulated."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from sixplusthree.dynamics.grids import translational_grid
from sixplusthree.errors import ParameterError
from sixplusthree.identification.base import base_from_random_states
from sixplusthree.identification.consistent import consistent_parameters, is_consistent
from sixplusthree.identification.controlled import controlled_log
from sixplusthree.identification.estimate import EstimateOptions, gravity_torques, regression_data, solve
from sixplusthree.identification.excitation import motor_angles
from sixplusthree.identification.measurement import (
    CURRENT_NOISE_A,
    TORQUE_CONSTANT,
    perturbed_parameters,
    robot_with_parameters,
)
from sixplusthree.identification.parameter_set import IDENTIFIABLE_REL_STD, identified_document
from sixplusthree.identification.plan import PlanOptions, plan_excitation
from sixplusthree.identification.regressor import ClosedLoopRegressor, parameter_vector

pytestmark = pytest.mark.slow

DURATION_S = 4.0
RATE_HZ = 2000.0


@pytest.fixture(scope="module")
def run(robot_proto):
    """4 s logs at 2 kHz of the plan and of the random candidate (3 candidates), one truth."""
    r = robot_proto
    R = ClosedLoopRegressor(r)
    B = base_from_random_states(R)
    plan = plan_excitation(r, B, PlanOptions(duration_s=DURATION_S, candidates=3, samples=30), R)
    t = np.arange(int(DURATION_S * RATE_HZ)) / RATE_HZ
    pi = perturbed_parameters(r, 0.2, 0)
    truth = robot_with_parameters(r, pi)
    logs = []
    for k, cand in enumerate((plan.best, plan.random)):
        theta, _, ok = motor_angles(r, cand.trajectory.evaluate(t)[0])
        assert ok.all()
        log, extras = controlled_log(r, truth, pi, t, theta, seed=k + 1)
        assert extras["saturated_samples"] == 0 and extras["tracking_error_max_rad"] < 0.02
        logs.append(log)
    opts = EstimateOptions()
    data = regression_data(r, logs[0], B, opts, R)
    est = solve(data, B.names())
    vdata = regression_data(r, logs[1], B, opts, R)
    prior = parameter_vector(R.model, r)
    cset = consistent_parameters(R.layout, B, est.beta, est.cov, prior)
    return dict(r=r, R=R, B=B, pi=pi, bt=B.from_full(pi), data=data, vdata=vdata, est=est, prior=prior, cset=cset)


def test_recovery_with_realistic_noise(run):
    """The identifiable base parameters (relative standard deviation <= 0.5 %) within 3 %; every
    base parameter within 6 of its standard deviations (the stated uncertainty is honest)."""
    est, bt = run["est"], run["bt"]
    ident = est.std <= IDENTIFIABLE_REL_STD * np.abs(est.beta)
    err = np.abs(est.beta - bt)
    print(f"{ident.sum()} identifiable of {len(bt)}: max relative error {np.max(err[ident] / np.abs(bt[ident])):.4f}; "
          f"all: max {np.max(err / est.std):.2f} standard deviations, median {np.median(err / est.std):.2f}")
    assert ident.sum() >= 5
    assert np.max(err[ident] / np.abs(bt[ident])) <= 0.03
    assert np.max(err / est.std) <= 6.0


def test_validation_residual_within_noise(run):
    """On the second log the identified set's torque residual is within 1.2 times the noise level (the
    truth's own residual on that log, through the same filters); the noise level is that of the
    stated current noise after the filters, well below the raw 4.6 mN m."""
    vdata, B, cset, bt, prior = run["vdata"], run["B"], run["cset"], run["bt"], run["prior"]
    y = vdata.tau.reshape(-1)
    noise = np.sqrt(np.mean((y - vdata.W @ bt) ** 2))
    resid = np.sqrt(np.mean((y - vdata.W @ B.from_full(cset.pi)) ** 2))
    print(f"validation residual {resid * 1e3:.4f} mN m, noise level {noise * 1e3:.4f} mN m, ratio {resid / noise:.3f}, "
          f"prior {np.sqrt(np.mean((y - vdata.W @ B.from_full(prior)) ** 2)) * 1e3:.4f} mN m")
    assert resid <= 1.2 * noise
    assert noise < CURRENT_NOISE_A * TORQUE_CONSTANT


def test_gravity_over_the_grid(run):
    """The identified (consistent) set's gravity torques against the truth's over the translational
    grid (0.1 m, the poses the IK reaches within limits): RMS error within the raw current noise of
    one sample (4.6 mN m), largest error within 5 times it, and a third of the prior's (a truth spread by 20 %: the
    counterweights balance the legs, so the prior's gravity error is only about 80 mN m)."""
    r, R, B, cset, bt, prior = run["r"], run["R"], run["B"], run["cset"], run["bt"], run["prior"]
    grid = translational_grid(r, 0.1)
    qs = grid.q[grid.ok]
    assert len(qs) > 100
    g_true = gravity_torques(R, B, bt, qs)
    dg = gravity_torques(R, B, B.from_full(cset.pi), qs) - g_true
    noise = CURRENT_NOISE_A * TORQUE_CONSTANT
    assert np.sqrt(np.mean(dg**2)) <= noise
    assert np.abs(dg).max() <= 5 * noise
    dg_prior = gravity_torques(R, B, B.from_full(prior), qs) - g_true
    print(f"gravity error over {len(qs)} poses: identified max {np.abs(dg).max() * 1e3:.3f} mN m, RMS "
          f"{np.sqrt(np.mean(dg**2)) * 1e3:.3f}; prior max {np.abs(dg_prior).max() * 1e3:.3f}")
    assert np.abs(dg_prior).max() > 3 * np.abs(dg).max()


def test_identified_set_loads_and_simulates(run, tmp_path):
    """identified.yaml is a parameter set: it loads (every body consistent), the model carries its
    inertias and rotor inertias, the plant steps on it; an inconsistent body is refused."""
    from sixplusthree.model.loading import load_robot
    from sixplusthree.parameters import load_parameters
    from sixplusthree.simulation.plant import PinocchioPlant

    R, B, est, cset, prior = run["R"], run["B"], run["est"], run["cset"], run["prior"]
    nb = len(R.layout.bodies)
    assert all(is_consistent(cset.pi[10 * b : 10 * b + 10]) for b in range(nb))
    doc = identified_document("prototype", R.layout, B, est, cset.pi, prior, "log.csv")
    p = tmp_path / "identified.yaml"
    p.write_text(yaml.safe_dump(doc, sort_keys=False))
    params = load_parameters(p)
    assert params.name == "prototype_identified" and params.dynamics is not None
    assert all(f"dynamics.{n}" in params.sources for n in R.layout.names())
    r2 = load_robot(params)
    got = parameter_vector(ClosedLoopRegressor(r2).model, r2, cset.pi[R.layout.coulomb], cset.pi[R.layout.viscous])
    assert np.allclose(got, cset.pi, rtol=1e-12, atol=1e-15)
    plant = PinocchioPlant(r2)
    q0 = run["data"].qs[0]
    plant.reset(q0)
    for _ in range(20):
        plant.step(np.zeros(9))
    assert np.all(np.isfinite(plant.theta())) and plant.loop_drift() < 1e-9
    bad = dict(doc, dynamics=dict(doc["dynamics"], bodies=dict(doc["dynamics"]["bodies"])))
    body = R.layout.bodies[3]
    bad["dynamics"]["bodies"][body] = [-1.0] + doc["dynamics"]["bodies"][body][1:]
    p.write_text(yaml.safe_dump(bad, sort_keys=False))
    with pytest.raises(ParameterError, match=f"dynamics.bodies.{body}: not physically consistent") as exc:
        load_parameters(p)
    assert "\n" not in str(exc.value)
