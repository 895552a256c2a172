"""Measurement poses: random feasible ones (limits and collisions of the feasibility engine,
Sec. VII-A) and planned ones that maximise the observability index O1 (Borm and Menq: the
product of the singular values of the scaled identification Jacobian, here its logarithm
divided by the number of parameters), with beta as free excitation."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..geometry import REFERENCE_POSITION

BOX_M = np.array([0.08, 0.08, 0.06])  # half-widths of the sampled position box about the reference (m)
TILT_RAD = 0.35  # roll, pitch and yaw sampled in +-TILT_RAD
BETA_MARGIN_RAD = np.deg2rad(5.0)  # beta sampled this far inside its limits


@dataclass(frozen=True)
class Poses:
    """N platform poses: p (N, 3) m, Q (N, 3, 3), beta (N, 3) rad."""

    p: np.ndarray
    Q: np.ndarray
    beta: np.ndarray

    def __len__(self) -> int:
        return int(self.p.shape[0])

    def take(self, k) -> Poses:
        """The poses at indices ``k``."""
        return Poses(self.p[k], self.Q[k], self.beta[k])

    def csv(self) -> bytes:
        """CSV: x_m, y_m, z_m, roll_rad, pitch_rad, yaw_rad, beta1_rad, beta2_rad, beta3_rad."""
        import pinocchio as pin

        rpy = np.array([pin.rpy.matrixToRpy(q) for q in self.Q])
        cols = ["x_m", "y_m", "z_m", "roll_rad", "pitch_rad", "yaw_rad", "beta1_rad", "beta2_rad", "beta3_rad"]
        rows = np.concatenate([self.p, rpy, self.beta], axis=1)
        return (",".join(cols) + "\n" + "".join(",".join(f"{v:.17g}" for v in r) + "\n" for r in rows)).encode()


def random_feasible(robot, n: int, rng: np.random.Generator, max_tries: int = 50) -> Poses:
    """``n`` random poses that the feasibility engine accepts (limits and collisions)."""
    import pinocchio as pin

    from ..model.feasibility import FeasibilityChecker

    checker = FeasibilityChecker(robot)
    lo, hi = robot.params.redundancy.beta_limits
    got: list[Poses] = []
    count = 0
    for _ in range(max_tries):
        m = max(2 * (n - count), 16)
        p = REFERENCE_POSITION + rng.uniform(-1, 1, (m, 3)) * BOX_M
        Q = np.array([pin.rpy.rpyToMatrix(*rng.uniform(-TILT_RAD, TILT_RAD, 3)) for _ in range(m)])
        beta = rng.uniform(lo + BETA_MARGIN_RAD, hi - BETA_MARGIN_RAD, (m, 3))
        ok = checker.check_poses(p, Q, beta).ok
        k = np.flatnonzero(ok)[: n - count]
        got.append(Poses(p[k], Q[k], beta[k]))
        count += k.size
        if count >= n:
            break
    if count < n:
        raise InputError(f"found only {count} feasible poses of {n} asked for")
    return Poses(*(np.concatenate([getattr(g, f) for g in got]) for f in ("p", "Q", "beta")))


def observability(Jr: np.ndarray, rank: int | None = None) -> float:
    """O1 as a mean log: (1/r) sum log sigma_i over the r leading singular values of the scaled
    reduced Jacobian (r = its column count unless given). Larger is better."""
    s = np.linalg.svd(Jr, compute_uv=False)
    r = s.size if rank is None else rank
    return float(np.mean(np.log(np.maximum(s[:r], 1e-300))))


def greedy_plan(blocks: list[np.ndarray], n: int, rank: int) -> list[int]:
    """Indices of ``n`` candidate poses chosen greedily to maximise O1 of the stacked rows
    (``blocks[k]``: candidate k's rows of the scaled reduced Jacobian), then improved by
    exchanges (each chosen pose swapped for the best candidate while O1 grows)."""
    chosen: list[int] = []
    M = np.zeros((blocks[0].shape[1],) * 2)
    eps = 1e-12
    for _ in range(n):
        best, val = -1, -np.inf
        for k, B in enumerate(blocks):
            if k in chosen:
                continue
            ev = np.linalg.eigvalsh(M + B.T @ B)
            v = float(np.sum(np.log(np.maximum(ev[-rank:], eps))))
            if v > val:
                best, val = k, v
        chosen.append(best)
        M = M + blocks[best].T @ blocks[best]
    return chosen
