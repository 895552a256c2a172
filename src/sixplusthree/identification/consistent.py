"""A physically consistent full parameter set from estimated base parameters.

The estimate is a vector of base parameters beta (combinations of the bodies' parameters) with
standard deviations; a loadable parameter set needs every body's ten parameters with a positive
mass and a positive definite inertia. Parametrisation without LMIs: the log-Cholesky form of
the pseudo-inertia (Rucker and Wensing, "Smooth parameterization of rigid-body inertia", IEEE
RA-L 2022): per body J = L L^T, L lower triangular with diagonal exp(d_1..d_4), ten free reals
theta; J = [[Sigma, m c], [m c^T, m]] with Sigma = tr(I)/2 E - I (I at the joint frame origin),
so every theta gives a physically consistent body and every consistent body has a theta. Rotor
inertias are exp(rho) > 0.

First the linear solution of that objective without the consistency (:func:`ridge_parameters`);
if a body of it is not consistent, the full set minimises (``scipy.optimize.least_squares``, trust region, from that start)

    |U (B(pi(theta)) - beta_hat)|^2 + lam^2 sum_j ((pi_j(theta) - prior_j) / s_j)^2,

U the whitening of the estimate's covariance (U cov U^T = I: the base parameters held to their
estimate within its uncertainty, correlations included; with the diagonal alone a set within
3 standard deviations of every base parameter had gravity torques 0.56 N m off) and, with the small
weight ``lam`` (:data:`PRIOR_WEIGHT`), the parameters the torques do not see held to the prior
(s_j: each body's mass, m times 0.1 m for first moments, its largest inertia for the inertias).
The friction is taken from the estimate as is (every friction is a base parameter), floored at 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.optimize

from .base import BaseParameters
from .regressor import ParameterLayout

#: weight of the prior against the base parameters' standard deviations (see the module doc)
PRIOR_WEIGHT = 1e-2
#: the prior's weight on the parameters the torques do not see at all (see consistent_parameters)
UNSEEN_WEIGHT = 1.0
#: iterations of the consistent least squares (about 12 s on the prototype; the base parameters'
#: misfit is then within 4 standard deviations)
MAX_EVALUATIONS = 200
_TRIL = np.tril_indices(4)


def pseudo_inertia(p: np.ndarray) -> np.ndarray:
    """J (4, 4) of a body's ten dynamic parameters (Pinocchio's order)."""
    m, h = p[0], p[1:4]
    I = np.array([[p[4], p[5], p[7]], [p[5], p[6], p[8]], [p[7], p[8], p[9]]])
    J = np.empty((4, 4))
    J[:3, :3] = 0.5 * np.trace(I) * np.eye(3) - I
    J[:3, 3] = J[3, :3] = h
    J[3, 3] = m
    return J


def from_pseudo_inertia(J: np.ndarray) -> np.ndarray:
    """The ten dynamic parameters of a pseudo-inertia J (4, 4)."""
    S = J[:3, :3]
    I = np.trace(S) * np.eye(3) - S
    return np.array([J[3, 3], *J[:3, 3], I[0, 0], I[0, 1], I[1, 1], I[0, 2], I[1, 2], I[2, 2]])


def to_theta(p: np.ndarray) -> np.ndarray:
    """theta (10,) of a consistent body (Cholesky of J, log of the diagonal). A body on the
    boundary (J semidefinite: a planar lamina, whose Sigma_zz is 0) is moved inside by
    1e-6 of J's largest eigenvalue on the diagonal."""
    J = pseudo_inertia(p)
    w = np.linalg.eigvalsh(J)
    if w.min() <= 1e-9 * w.max():
        J = J + 1e-6 * w.max() * np.eye(4)
    L = np.linalg.cholesky(J)
    L[np.diag_indices(4)] = np.log(np.diag(L))
    return L[_TRIL]


def from_theta(theta: np.ndarray) -> np.ndarray:
    """The ten dynamic parameters of theta (10,): always physically consistent."""
    L = np.zeros((4, 4))
    L[_TRIL] = theta
    L[np.diag_indices(4)] = np.exp(np.diag(L))
    return from_pseudo_inertia(L @ L.T)


def theta_jacobian(theta: np.ndarray) -> np.ndarray:
    """d from_theta / d theta (10, 10): from_pseudo_inertia is linear in J = L L^T, and
    dJ = dL L^T + L dL^T."""
    L = np.zeros((4, 4))
    L[_TRIL] = theta
    L[np.diag_indices(4)] = np.exp(np.diag(L))
    out = np.empty((10, 10))
    for k, (i, j) in enumerate(zip(*_TRIL, strict=True)):
        dL = np.zeros((4, 4))
        dL[i, j] = L[i, j] if i == j else 1.0
        out[:, k] = from_pseudo_inertia(dL @ L.T + L @ dL.T)
    return out


def is_consistent(p: np.ndarray) -> bool:
    """Mass > 0 and pseudo-inertia positive definite (smallest eigenvalue above 1e-12 of the largest)."""
    w = np.linalg.eigvalsh(pseudo_inertia(p))
    return bool(p[0] > 0 and w.min() > 1e-12 * w.max())


@dataclass
class ConsistentSet:
    """pi (layout.n,) physically consistent, the base parameters it has, how far they are from
    the estimate (RMS of the whitened difference: about 1 when the consistent set is as likely
    as the estimate's own noise allows), and the optimiser's evaluations."""

    pi: np.ndarray
    beta: np.ndarray
    misfit_rms: float
    evaluations: int


def _scales(layout: ParameterLayout, prior: np.ndarray) -> np.ndarray:
    """s (layout.n,): each body's mass, 0.1 m times it for the first moments, its largest inertia
    for the inertias; the prior's rotor inertias; 0.1 N m and 0.1 N m s/rad for the friction."""
    s = np.empty(layout.n)
    for b in range(len(layout.bodies)):
        p = prior[10 * b : 10 * b + 10]
        m = max(abs(p[0]), 1e-6)
        s[10 * b : 10 * b + 10] = [m, *(0.1 * m,) * 3, *(max(np.abs(p[4:]).max(), 1e-9),) * 6]
    s[layout.rotor] = np.maximum(prior[layout.rotor], 1e-9)
    s[layout.rotor.stop :] = 0.1
    return s


def _map(base: BaseParameters, n: int) -> np.ndarray:
    """M (r, n): beta = M pi."""
    M = np.zeros((base.rank, n))
    M[np.arange(base.rank), base.independent] = 1.0
    M[:, base.dependent] = base.K
    return M


def ridge_parameters(base: BaseParameters, beta: np.ndarray, white: np.ndarray, prior: np.ndarray, scale: np.ndarray,
                     prior_weight: float = PRIOR_WEIGHT) -> np.ndarray:
    """The full pi minimising |U (M pi - beta)|^2 + w^2 |(pi - prior) / scale|^2 (linear, M the
    map pi -> beta, U the whitening of the estimate's covariance): the objective of the module
    doc without the consistency, which spreads each base parameter's change over the bodies it
    combines."""
    M = _map(base, len(prior))
    A = np.vstack([white @ M * scale, prior_weight * np.eye(len(prior))])
    y = np.concatenate([white @ (np.asarray(beta, dtype=float) - M @ prior), np.zeros(len(prior))])
    return prior + scale * np.linalg.lstsq(A, y, rcond=None)[0]


def whitening(cov: np.ndarray) -> np.ndarray:
    """U (r, r) with U cov U^T = I (inverse Cholesky factor of the covariance, scaled to unit
    diagonal first so that parameters of very different sizes do not spoil it)."""
    d = np.sqrt(np.maximum(np.diag(cov), 1e-300))
    C = cov / np.outer(d, d) + 1e-12 * np.eye(len(d))
    Lc = np.linalg.cholesky(C)
    return np.linalg.solve(Lc, np.diag(1.0 / d))


def consistent_parameters(layout: ParameterLayout, base: BaseParameters, beta: np.ndarray, cov: np.ndarray,
                          prior: np.ndarray, prior_weight: float = PRIOR_WEIGHT) -> ConsistentSet:
    """The full consistent set of the module doc (prior: a consistent full pi, e.g. the URDF's).
    Starts from :func:`ridge_parameters`; when every body of that is consistent it is the
    answer (misfit 0), else the log-Cholesky least squares starts from it, each inconsistent
    body's pseudo-inertia moved inside the cone (eigenvalues floored at 1e-6 of the largest)."""
    nb = len(layout.bodies)
    rot = layout.rotor
    prior = np.asarray(prior, dtype=float)
    beta = np.asarray(beta, dtype=float)
    scale = _scales(layout, prior)
    U = whitening(np.asarray(cov, dtype=float))
    pi0 = ridge_parameters(base, beta, U, prior, scale, prior_weight)
    pi0[rot.stop :] = np.maximum(pi0[rot.stop :], 0.0)
    if all(is_consistent(pi0[10 * b : 10 * b + 10]) for b in range(nb)) and np.all(pi0[rot] > 0):
        b0 = base.from_full(pi0)
        return ConsistentSet(pi0, b0, float(np.sqrt(np.mean((U @ (b0 - beta)) ** 2))), 0)
    friction = pi0[rot.stop :]
    # a parameter the torques do not see at all (a dependent one with no share in any base
    # parameter, e.g. the mass of link i1 on its fixed axis) is held to the prior 100 times harder:
    # with the light weight alone the optimiser grew such masses (60 kg) to make a body consistent
    seen = np.ones(layout.n, dtype=bool)
    Km = np.abs(base.K).max(axis=0) if base.K.size else np.zeros(0)
    seen[base.dependent[Km <= 1e-12]] = False
    weight = np.where(seen, prior_weight, UNSEEN_WEIGHT)[: rot.stop]

    def full(x):
        pi = prior.copy()
        for b in range(nb):
            pi[10 * b : 10 * b + 10] = from_theta(x[10 * b : 10 * b + 10])
        pi[rot] = np.exp(x[10 * nb :])
        pi[rot.stop :] = friction
        return pi

    M = U @ _map(base, layout.n)[:, : rot.stop]
    const = U @ (_map(base, layout.n)[:, rot.stop :] @ friction - beta)
    n = rot.stop

    def residual(x):
        pi = full(x)
        return np.concatenate([M @ pi[:n] + const, weight * (pi[:n] - prior[:n]) / scale[:n]])

    def jacobian(x):
        D = np.zeros((n, n))
        for b in range(nb):
            D[10 * b : 10 * b + 10, 10 * b : 10 * b + 10] = theta_jacobian(x[10 * b : 10 * b + 10])
        D[rot, rot] = np.diag(np.exp(x[10 * nb :]))
        return np.vstack([M @ D, (weight / scale[:n])[:, None] * D])

    def inside(p, floor=1e-6):
        w, V = np.linalg.eigh(pseudo_inertia(p))
        return from_pseudo_inertia((V * np.maximum(w, floor * w.max())) @ V.T)

    x0 = np.concatenate([to_theta(inside(pi0[10 * b : 10 * b + 10])) for b in range(nb)]
                        + [np.log(np.maximum(pi0[rot], 1e-3 * prior[rot]))])
    with np.errstate(over="ignore", invalid="ignore"):
        # lsmr: the dense SVD of the exact trust-region solver is slow where BLAS threads contend
        sol = scipy.optimize.least_squares(residual, x0, jac=jacobian, method="trf", tr_solver="lsmr", x_scale="jac",
                                           max_nfev=MAX_EVALUATIONS)
    pi = full(sol.x)
    # exp of a very negative diagonal is positive but below the round-off of J's eigenvalues
    for b in range(nb):
        if not is_consistent(pi[10 * b : 10 * b + 10]):
            pi[10 * b : 10 * b + 10] = inside(pi[10 * b : 10 * b + 10], 1e-9)
    b1 = base.from_full(pi)
    return ConsistentSet(pi, b1, float(np.sqrt(np.mean((U @ (b1 - beta)) ** 2))), int(sol.nfev))
