"""Counterweights and static motor torques (Section IX: 2.8 kg of counterweights "used to
minimize the static torques on the actuators").

The static torque that holds a pose is g_a = G^T g(q) (:mod:`.exact`). It is linear in every
body's mass and first moment, so with a counterweight j of mass m_j at position r_j along the
axis of its link (the same on all three legs), g_a = g_none + sum_j (m_j A_j + m_j r_j B_j),
A_j, B_j computed once per pose from a unit point mass at 0 and at 1 m on that link. The optimum
minimises the RMS static torque over a pose sample (all nine motors) for a given total mass
(the parameter set's), with |r_j| <= r_max, by SLSQP on (m_j, m_j r_j). Counterweights on links
whose joint origin is fixed in space (links i2 and i6 pivot at F_i, on the first axis) have
A_j = 0: their statics depends on the moment m_j r_j only, and the split of the mass between
them is chosen to minimise the felt mass (x + y + z at the reference pose, beta free: what the collaborative mode renders).
Upside down (``mounting="inverted"``) every static torque changes sign, so the optimum is the
same (tested).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin
from scipy.optimize import minimize

from ..model.actuation import actuation_map
from ..model.configuration import reference_configuration
from ..parameters import Counterweight
from .gravity import set_model_gravity
from .reflected import perceived_mass_kg, reflected_inertia

if TYPE_CHECKING:
    from ..model.loading import Robot

STEEL_DENSITY = 7850.0  # kg/m^3, the counterweights of xacro/parts.xacro


def sphere_inertia(mass: float, position: float) -> pin.Inertia:
    """Steel sphere of ``mass`` (kg) at ``position`` (m) on the link's x axis (as parts.xacro)."""
    if mass <= 0.0:
        return pin.Inertia.Zero()
    rs = (3.0 * mass / (4.0 * np.pi * STEEL_DENSITY)) ** (1.0 / 3.0)
    return pin.Inertia(mass, np.array([position, 0.0, 0.0]), 0.4 * mass * rs * rs * np.eye(3))


def _link_joint(robot: Robot, leg: int, link: str) -> int:
    return robot.model.frames[robot.model.getFrameId(f"leg{leg + 1}_{link}", pin.FrameType.BODY)].parentJoint


def with_counterweights(robot: Robot, counterweights: Sequence[Counterweight]) -> Robot:
    """A copy of the robot (own pin.Model) with the parameter set's counterweights replaced by
    ``counterweights`` (on every leg). The URDF text and parameters are not changed."""
    model = pin.Model(robot.model)
    for leg in range(3):
        for c in robot.params.inertia.counterweights:
            j = _link_joint(robot, leg, c.link)
            model.inertias[j] = model.inertias[j] - sphere_inertia(c.mass, c.position)
        for c in counterweights:
            j = _link_joint(robot, leg, c.link)
            model.inertias[j] = model.inertias[j] + sphere_inertia(c.mass, c.position)
    return dataclasses.replace(robot, model=model)


def static_torques(robot: Robot, qs: np.ndarray, mounting: str = "upright",
                   variants: Sequence[Robot] | None = None) -> np.ndarray:
    """(len(variants), N, 9) static motor torques g_a (N m) at the assembled configurations qs
    (N, nq) for each robot variant (default: the robot itself); G is computed once per pose."""
    variants = [robot] if variants is None else list(variants)
    models = []
    for v in variants:
        m = pin.Model(v.model)
        set_model_gravity(m, mounting)
        models.append((m, m.createData()))
    data = robot.create_data()
    out = np.zeros((len(variants), len(qs), 9))
    for k, q in enumerate(qs):
        G = actuation_map(robot, data, q)
        for i, (m, d) in enumerate(models):
            out[i, k] = G.T @ pin.computeGeneralizedGravity(m, d, q)
    return out


def rms(tau: np.ndarray) -> float:
    """Root mean square over poses and motors (N m)."""
    return float(np.sqrt(np.mean(np.square(tau))))


@dataclass(frozen=True)
class CounterweightOptimum:
    """The optimum and the static torques (N, 9) without, with the file's and with the optimum."""

    counterweights: tuple[Counterweight, ...]
    tau_none: np.ndarray
    tau_file: np.ndarray
    tau_optimum: np.ndarray
    felt_mass_file_kg: dict
    felt_mass_optimum_kg: dict

    def summary(self) -> dict:
        """The optimum's counterweights per leg (link, kg, m), its RMS and peak static torques (N m) and the felt mass at
        the reference (kg)."""
        return {
            "rms_static_torque_none_nm": rms(self.tau_none),
            "rms_static_torque_file_nm": rms(self.tau_file),
            "rms_static_torque_optimum_nm": rms(self.tau_optimum),
            "peak_static_torque_none_nm": float(np.abs(self.tau_none).max()),
            "peak_static_torque_file_nm": float(np.abs(self.tau_file).max()),
            "peak_static_torque_optimum_nm": float(np.abs(self.tau_optimum).max()),
            "optimum": [{"link": c.link, "position_m": c.position, "mass_kg": c.mass} for c in self.counterweights],
            "optimum_total_mass_kg": 3.0 * sum(c.mass for c in self.counterweights),
            "felt_mass_file_kg": self.felt_mass_file_kg,
            "felt_mass_optimum_kg": self.felt_mass_optimum_kg,
        }


def _felt(robot: Robot) -> dict:
    # beta free: what the collaborative mode renders (its PD error is a self-motion, Sec. X-B)
    return perceived_mass_kg(reflected_inertia(robot, robot.create_data(), reference_configuration(robot), beta_held=False))


def optimise(robot: Robot, qs: np.ndarray, mounting: str = "upright", r_max: float = 0.15,
             total_mass: float | None = None) -> CounterweightOptimum:
    """Counterweights on the parameter set's links (same links, per leg) minimising the RMS
    static torque over the configurations qs, total mass ``total_mass`` (kg, all legs; default
    the set's), positions |r| <= r_max (m). See the module doc."""
    slots = [c.link for c in robot.params.inertia.counterweights]
    n = len(slots)
    total = robot.counterweight_mass() if total_mass is None else float(total_mass)
    m_leg = total / 3.0
    none = with_counterweights(robot, [])
    basis = [none]
    for link in slots:
        basis.append(with_counterweights(robot, [Counterweight(link, 0.0, 1.0)]))
        basis.append(with_counterweights(robot, [Counterweight(link, 1.0, 1.0)]))
    # point masses for the statics (a sphere's rotational inertia has no static effect)
    T = static_torques(robot, qs, mounting, basis + [robot])
    t0 = T[0].ravel()
    A = np.stack([(T[1 + 2 * j] - T[0]).ravel() for j in range(n)], axis=1)
    B = np.stack([(T[2 + 2 * j] - T[1 + 2 * j]).ravel() for j in range(n)], axis=1)
    X = np.hstack([A, B])  # unknowns [m (n); mu = m r (n)]
    scale = 1.0 / len(t0)  # mean square: keeps SLSQP's tolerances meaningful for any grid size
    H = scale * (X.T @ X)
    f = scale * (X.T @ t0)
    c0 = scale * float(t0 @ t0)

    def obj(z):
        return float(z @ H @ z + 2 * f @ z + c0)

    def grad(z):
        return 2 * (H @ z + f)

    cons = [{"type": "eq", "fun": lambda z: np.sum(z[:n]) - m_leg, "jac": lambda z: np.r_[np.ones(n), np.zeros(n)]}]
    for j in range(n):
        e_m, e_mu = np.zeros(2 * n), np.zeros(2 * n)
        e_m[j], e_mu[n + j] = 1.0, 1.0
        cons.append({"type": "ineq", "fun": lambda z, j=j: r_max * z[j] - z[n + j], "jac": lambda z, a=r_max * e_m - e_mu: a})
        cons.append({"type": "ineq", "fun": lambda z, j=j: r_max * z[j] + z[n + j], "jac": lambda z, a=r_max * e_m + e_mu: a})
    # start: equal masses, moments from the unconstrained least squares (clipped to the rods)
    m0 = np.full(n, m_leg / n)
    mu0 = np.linalg.lstsq(B, -(t0 + A @ m0), rcond=None)[0]
    z0 = np.r_[m0, np.clip(mu0, -r_max * m0, r_max * m0)]
    res = minimize(obj, z0, jac=grad, constraints=cons, bounds=[(0.0, m_leg)] * n + [(None, None)] * n,
                   method="SLSQP", options={"ftol": 1e-16, "maxiter": 1000})
    if not res.success and obj(res.x) > obj(z0):
        raise RuntimeError(f"counterweight optimisation failed: {res.message}")
    z = res.x if obj(res.x) <= obj(z0) else z0
    # split of the mass between slots whose statics depends on the moment only (A_j = 0)
    free = [j for j in range(n) if np.linalg.norm(A[:, j]) < 1e-9 * max(1.0, np.linalg.norm(B[:, j]))]
    if len(free) >= 2:
        mu = z[n:]
        fixed = m_leg - sum(z[j] for j in range(n) if j not in free)
        need = np.array([abs(mu[j]) / r_max for j in free])

        def cws(mf):
            m = z[:n].copy()
            m[free] = mf
            return [Counterweight(slots[j], float(mu[j] / m[j]) if m[j] > 0 else 0.0, float(m[j])) for j in range(n)]

        def felt_sum(x):
            mf = need + (fixed - need.sum()) * np.abs(x) / max(np.abs(x).sum(), 1e-12)
            return sum(_felt(with_counterweights(robot, cws(mf))).values())

        x0 = np.abs(mu[free]) + 1e-6
        r2 = minimize(felt_sum, x0 / x0.sum(), method="Nelder-Mead", options={"xatol": 1e-4, "fatol": 1e-6, "maxiter": 200})
        x = np.abs(r2.x)
        z[free] = need + (fixed - need.sum()) * x / x.sum()
    opt = tuple(Counterweight(slots[j], float(z[n + j] / z[j]) if z[j] > 0 else 0.0, float(z[j])) for j in range(n))
    tau_opt = T[0] + sum(c.mass * (T[1 + 2 * j] - T[0]) + c.mass * c.position * (T[2 + 2 * j] - T[1 + 2 * j])
                         for j, c in enumerate(opt))
    best = with_counterweights(robot, opt)
    return CounterweightOptimum(opt, T[0], T[-1], tau_opt, _felt(robot), _felt(best))
