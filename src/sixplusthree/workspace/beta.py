"""Using the redundancy: beta chosen per pose to maximise the margin.

beta_i moves only S_i (eq. 36), so the leg limits of leg i depend on beta_i alone: each leg
is optimised on its own, a 1-D search over ``n`` candidates inside the singularity-free box
30 deg < beta_i < 150 deg (eq. 39) intersected with the set's ``beta_limits``. The
score of a leg is the distance (m) that S_i could move before one of its limits could fail
(type I and rho margins, 1-Lipschitz; the spherical margin over its rate bound, see
:mod:`.march`): a margin in one unit for all leg limits. Collisions couple the legs: the
``TOP`` best candidates of each leg are combined (TOP^3 beta vectors, plus the set's fixed
beta), every combination is checked with all limits and collisions, and the feasible one with
the largest smallest leg score is chosen (the pose is infeasible when none is feasible; its
failure is then the one of the leg-wise best combination).
"""

from __future__ import annotations

import numpy as np

from ..kinematics.inverse import solve_batch
from ..kinematics.leg import OK

FREE_BOX = (np.deg2rad(30.0), np.deg2rad(150.0))
TOP = 2


class OptimisedBeta:
    """Beta chosen per pose inside the free box (module docstring): the candidates per leg and the evaluator that
    picks the combination with the largest smallest leg margin (m)."""
    def __init__(self, checker, n: int = 25):
        self.checker = checker
        lo = max(FREE_BOX[0], checker.beta_limits[0])
        hi = min(FREE_BOX[1], checker.beta_limits[1])
        pad = 0.5 * (hi - lo) / n
        self.candidates = np.linspace(lo + pad, hi - pad, n)

    def leg_scores(self, p, Q) -> np.ndarray:
        """(N, n, 3) score (m) of each candidate per pose and leg (-inf: the leg cannot close)."""
        ch = self.checker
        g = ch.geometry
        lim = ch.limits
        rho_lo, rho_hi = ch.rho_limits
        N = p.shape[0]
        out = np.empty((N, self.candidates.size, 3))
        for c, b in enumerate(self.candidates):
            beta = np.full((N, 3), b)
            ik = solve_batch(g, p, Q, beta, ch.branch)
            joints = {k: getattr(ik, k) for k in ("theta1", "theta2", "q_elbow", "theta3", "q_knee")}
            L = ch.leg_state(ik.position, ik.rotation, ik.beta, joints, ik.status == OK)
            sinpsi = np.maximum(np.sin(L.s2_s7), 1e-9)
            rate = 1.0 / np.maximum(L.axis_distance, 1e-9) + 1.0 / (ch.leg_lengths("l3")[0] * sinpsi)
            score = np.minimum.reduce([L.axis_distance - lim.min_S_to_axis1, L.rho - rho_lo, rho_hi - L.rho,
                                       (lim.spherical_range - L.spherical) / rate])
            out[:, c, :] = np.where(L.ik_ok, score, -np.inf)
        return out

    def choose(self, p, Q) -> np.ndarray:
        """(N, 3) rad: per pose and leg the candidate of largest score (legs alone)."""
        s = self.leg_scores(p, Q)
        return self.candidates[np.argmax(s, axis=1)]

    def select(self, p, Q, beta_fixed):
        """(FeasibilityResult, beta (N, 3)) of the best feasible combination (module docstring)."""
        import itertools
        from dataclasses import replace

        s = self.leg_scores(p, Q)  # (N, n, 3)
        order = np.argsort(-s, axis=1)[:, :TOP, :]  # (N, TOP, 3)
        N = p.shape[0]
        rows = np.arange(N)
        combos = []
        for c in itertools.product(range(TOP), repeat=3):
            idx = np.stack([order[:, c[i], i] for i in range(3)], axis=1)  # (N, 3)
            beta = self.candidates[idx]
            score = np.min(np.stack([s[rows, idx[:, i], i] for i in range(3)], axis=1), axis=1)
            combos.append((beta, score))
        bf = np.broadcast_to(np.asarray(beta_fixed, float), (N, 3))
        combos.append((np.array(bf), np.full(N, -1e9)))
        best = None
        best_score = np.full(N, -np.inf)
        chosen = combos[0][0].copy()
        for beta, score in combos:
            res = self.checker.check_poses(p, Q, beta)
            if best is None:
                best = res
                ok = res.ok.copy()
                failed = res.failed.copy()
                pairs = list(res.pairs)
            take = res.ok & (score > best_score)
            if np.any(take):
                best_score[take] = score[take]
                chosen[take] = beta[take]
                ok[take] = True
                failed[take] = None
                for j in np.nonzero(take)[0]:
                    pairs[j] = []
        return replace(best, ok=ok, failed=failed, pairs=pairs, distances=None, distance_rows=None), chosen

    def evaluate(self, p, Q, beta_fixed):
        """Feasibility of the poses p (N, 3) m, Q (N, 3, 3) with the best beta of each pose."""
        return self.select(p, Q, beta_fixed)[0]

    def beta_at(self, pose, rays, k, beta_fixed=None) -> np.ndarray:
        """(N, 3) rad: the beta chosen at the poses p, Q."""
        p, Q = pose(rays, k)
        bf = self.checker.robot.params.redundancy.beta if beta_fixed is None else beta_fixed
        return self.select(p, Q, bf)[1]
