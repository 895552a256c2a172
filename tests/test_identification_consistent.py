"""The log-Cholesky parametrisation of a body's pseudo-inertia and the consistent full set."""

from __future__ import annotations

import numpy as np

from sixplusthree.identification import consistent as C
from sixplusthree.identification.base import base_from_random_states
from sixplusthree.identification.measurement import perturbed_parameters
from sixplusthree.identification.regressor import ClosedLoopRegressor, parameter_vector


def test_log_cholesky_round_trip_and_jacobian(robot_proto):
    """theta -> pi -> theta round trip (1e-12) on every non-degenerate body of the prototype;
    random theta are always consistent; the analytic Jacobian against central differences."""
    R = ClosedLoopRegressor(robot_proto)
    pi = parameter_vector(R.model, robot_proto)
    for b in range(len(R.layout.bodies)):
        p = pi[10 * b : 10 * b + 10]
        w = np.linalg.eigvalsh(C.pseudo_inertia(p))
        if w.min() > 1e-9 * w.max():
            assert np.allclose(C.from_theta(C.to_theta(p)), p, rtol=1e-10, atol=1e-15)
    rng = np.random.default_rng(3)
    for _ in range(20):
        th = rng.normal(scale=2.0, size=10)
        assert C.is_consistent(C.from_theta(th))
        J = C.theta_jacobian(th)
        e = 1e-6
        Jn = np.array([(C.from_theta(th + e * u) - C.from_theta(th - e * u)) / (2 * e) for u in np.eye(10)]).T
        assert np.abs(J - Jn).max() <= 1e-6 * np.abs(J).max()


def test_pseudo_inertia_refuses_inconsistent_bodies():
    """A point mass on the x axis is consistent; a negative mass or an inertia that breaks the
    triangle inequality is not."""
    m, x = 2.0, 0.1
    point = np.array([m, m * x, 0, 0, 1e-6, 0, m * x * x + 1e-6, 0, 0, m * x * x + 1e-6])
    assert C.is_consistent(point)
    assert not C.is_consistent(np.r_[-m, point[1:]])
    rod = np.array([1.0, 0, 0, 0, 1.0, 0, 0.1, 0, 0, 0.1])  # Ixx > Iyy + Izz
    assert not C.is_consistent(rod)


def test_consistent_set_holds_the_base_parameters(robot_proto):
    """With the exact base parameters of a consistent truth (bodies scaled by 1 +- 20 %) and a
    covariance of 1e-4 of each, the consistent set reproduces them (whitened misfit below 1),
    every body consistent, the rotor inertias positive."""
    R = ClosedLoopRegressor(robot_proto)
    B = base_from_random_states(R, 30)
    prior = parameter_vector(R.model, robot_proto)
    truth = perturbed_parameters(robot_proto, 0.2, 4)
    beta = B.from_full(truth)
    std = 1e-4 * np.maximum(np.abs(beta), 1e-3 * np.abs(beta).max())
    cs = C.consistent_parameters(R.layout, B, beta, np.diag(std**2), prior)
    assert cs.misfit_rms < 1.0
    assert all(C.is_consistent(cs.pi[10 * b : 10 * b + 10]) for b in range(len(R.layout.bodies)))
    assert np.all(cs.pi[R.layout.rotor] > 0)
    assert np.allclose(cs.pi[R.layout.coulomb.start :], truth[R.layout.coulomb.start :], atol=1e-9)


def test_ridge_keeps_the_prior_when_the_estimate_is_the_prior(robot_proto):
    """Base parameters equal to the prior's: the linear step returns the prior (friction too)."""
    R = ClosedLoopRegressor(robot_proto)
    B = base_from_random_states(R, 30)
    prior = parameter_vector(R.model, robot_proto, 0.1, 0.02)
    beta = B.from_full(prior)
    pi = C.ridge_parameters(B, beta, np.eye(B.rank), prior, C._scales(R.layout, prior))
    assert np.allclose(pi, prior, rtol=1e-9, atol=1e-12)
