"""The exact dynamics of the closed-loop robot in its nine actuated coordinates.

Every admissible tree velocity is q' = G(q) theta' (G = :func:`~sixplusthree.model.actuation.
actuation_map`, from the project's closure Jacobian Jc, exact also with the prototype's mimic
joints), and every admissible acceleration q'' = G theta'' + G' theta', where the bias
G' theta' solves Jc[:, passive] (G' theta')[passive] = -gamma, (G' theta')[actuated] = 0, with
gamma = Jc' q' the closure's acceleration drift. The principle of virtual work on the opened
tree (tree dynamics M q'' + h(q, q') = g-free torques, h = nle) projected by G^T gives

    M_a theta'' + c_a + g_a = tau + G^T Jp^T w,
    M_a = G^T M G,  c_a = G^T (M G' theta' + nle(q, q') - g(q)),  g_a = G^T g(q),

with M the tree mass matrix (crba, rotor armature on the nine motor joints), g(q) the
generalized gravity of the tree (as a torque: ``computeGeneralizedGravity``), tau the nine motor
torques (N m) and w a wrench [f; m] applied at the ``platform`` frame origin in base axes
(Jp its LOCAL_WORLD_ALIGNED Jacobian). M G' theta' + nle - g is one ``rnea(q, G theta',
G' theta')`` minus g. Trusted Pinocchio algorithms with mimic joints (tests/test_dynamics_exact.py):
forwardKinematics with velocities and accelerations, frame Jacobians, crba, rnea,
computeGeneralizedGravity; not PointAnchor Jacobians, constraintDynamics or computeKineticEnergy.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ..model.actuation import actuation_map_from_closure, platform_jacobian
from .closure import ClosureJacobian, _support_mask
from .gravity import set_model_gravity

if TYPE_CHECKING:
    from ..model.loading import Robot

_LWA = pin.LOCAL_WORLD_ALIGNED


@dataclass(frozen=True)
class ActuatedTerms:
    """M_a (9, 9) kg m^2, c_a (9,) N m, g_a (9,) N m, G (nv, 9) at one configuration."""

    M: np.ndarray
    c: np.ndarray
    g: np.ndarray
    G: np.ndarray


def closure_drift(robot: Robot, model: pin.Model, data: pin.Data, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """gamma = Jc' v (rows of :func:`~sixplusthree.model.assembly.closure_residual`): the second
    time derivative of the closure error e = R1^T (p2 - p1) at zero joint acceleration, at an
    assembled configuration q with an admissible velocity v (Jc v = 0).

    With d = p2 - p1 and w1 the angular velocity of frame 1,
    e'' = R1^T (d'' - w1' x d - 2 w1 x d' + w1 x (w1 x d)); assembled, d = 0 and d' = 0, so
    gamma = R1^T (a2 - a1) with a the classical accelerations of the two frame origins.
    Runs forwardKinematics(q, v, 0) on ``data``.
    """
    pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
    out = []
    for c in robot.closures:
        R1 = pin.updateFramePlacement(model, data, c.frame1_id).rotation
        a1 = pin.getFrameClassicalAcceleration(model, data, c.frame1_id, _LWA).linear
        a2 = pin.getFrameClassicalAcceleration(model, data, c.frame2_id, _LWA).linear
        out.append(R1.T @ (a2 - a1))
    return np.concatenate(out)[robot.row_mask]


_JOINT_TYPES = {"JointModelRX": 0, "JointModelRY": 1, "JointModelRZ": 2, "JointModelFreeFlyer": 3}


def _se3_row(M: pin.SE3) -> list[float]:
    return [*np.asarray(M.rotation, dtype=float).ravel(), *np.asarray(M.translation, dtype=float)]


class StageTables:
    """The model as the compiled stage reads it (:func:`.kernels.stage_position`), packed into
    one int64 array ``I`` and one float64 array ``W`` (layout: the slot constants of
    :mod:`.kernels`), with numpy views of the results in ``W``: ``Jc``, ``G``, ``Ma``, ``cb``
    (c_a + g_a), ``Jp``, ``v``, ``acc``, ``e``.

    The "chain" is every joint that carries a cut frame or the platform frame, with its
    ancestors; :meth:`build` returns None when one of them is not RX, RY, RZ or a free flyer on
    the world, or the closure rows are not square in the passive joints."""

    def __init__(self, I: np.ndarray, W: np.ndarray, views: dict):
        self.I, self.W = I, W
        for k, v in views.items():
            setattr(self, k, v)

    @classmethod
    def build(cls, robot: Robot, model: pin.Model, rows: np.ndarray) -> StageTables | None:
        """The tables of the robot's closures (``rows``: the kept rows, 3 k + axis)."""
        from . import kernels as K

        cut_joints = [(model.frames[c.frame1_id].parentJoint, model.frames[c.frame2_id].parentJoint)
                      for c in robot.closures]
        pf_frame = model.frames[robot.platform_frame]

        def support(j):
            out = []
            while j > 0:
                out.append(j)
                j = model.parents[j]
            return out

        chain = sorted({a for pair in cut_joints for j in pair for a in support(j)} | set(support(pf_frame.parentJoint)))
        local = {j: n for n, j in enumerate(chain)}
        chain_i, chain_f = [], []
        for j in chain:
            kind = _JOINT_TYPES.get(model.joints[j].shortname())
            par = model.parents[j]
            if kind is None or (kind == 3 and par != 0):
                return None
            chain_i.append([local[par] if par > 0 else -1, kind, model.joints[j].idx_q, model.joints[j].idx_v])
            chain_f.append(_se3_row(model.jointPlacements[j]))
        act = np.asarray(robot.actuated_v, dtype=np.int64)
        pas = np.asarray(robot.passive_v, dtype=np.int64)
        if len(rows) != len(pas):
            return None

        def dofs(j):
            return 6 if model.joints[j].shortname() == "JointModelFreeFlyer" else 1

        rows_i, ent_i, ent_c = [], [], []
        for flat in rows:
            k = int(flat) // 3
            s1, s2 = set(support(cut_joints[k][0])), set(support(cut_joints[k][1]))
            rows_i.append([k, int(flat) % 3, len(ent_i)])
            for j, sign in [(j, 1.0) for j in sorted(s2 - s1)] + [(j, -1.0) for j in sorted(s1 - s2)]:
                for d in range(dofs(j)):
                    ent_i.append([local[j], d, model.joints[j].idx_v + d])
                    ent_c.append(sign)
        pf_i = [[local[j], d, model.joints[j].idx_v + d] for j in support(pf_frame.parentJoint) for d in range(dofs(j))]
        frame_i = [[local.get(a, -1), local.get(b, -1)] for a, b in cut_joints]
        frame_f = [_se3_row(model.frames[c.frame1_id].placement) + _se3_row(model.frames[c.frame2_id].placement)
                   for c in robot.closures]
        pff = _se3_row(pf_frame.placement) + [float(local.get(pf_frame.parentJoint, -1))]
        nch, ncut, nr, nv, na, npas, nent = len(chain), len(cut_joints), len(rows), model.nv, len(act), len(pas), len(ent_i)
        ints = [(K._O_CHAIN, chain_i, 4), (K._O_CUT, frame_i, 2), (K._O_ROW, rows_i, 3), (K._O_ENT, ent_i, 3),
                (K._O_ACT, act, 1), (K._O_PAS, pas, 1), (K._O_PIV, np.zeros(npas), 1), (K._O_PIVA, np.zeros(na), 1),
                (K._O_PF, pf_i, 3)]
        floats = [(K._W_CHAINF, np.ravel(chain_f)), (K._W_CUTF, np.ravel(frame_f)), (K._W_ENTC, ent_c),
                  (K._W_PFF, pff), (K._W_RW, nch * 9), (K._W_TW, nch * 3), (K._W_R1, ncut * 9), (K._W_P1, ncut * 3),
                  (K._W_P2, ncut * 3), (K._W_E, nr), (K._W_JC, nr * nv), (K._W_LU, nr * npas), (K._W_X, nr * na),
                  (K._W_G, nv * na), (K._W_MG, nv * na), (K._W_MA, na * na), (K._W_V, nv), (K._W_ACC, na),
                  (K._W_CB, na), (K._W_JP, 6 * nv), (K._W_KIN, nch * 12), (K._W_GAM, npas), (K._W_H, nv),
                  (K._W_LUA, na * na), (K._W_RHS, na)]
        head = np.zeros(K._NH, dtype=np.int64)
        head[[K._NCH, K._NCUT, K._NR, K._NV, K._NA, K._NPAS, K._NENT, K._NPF]] = nch, ncut, nr, nv, na, npas, nent, len(pf_i)
        parts, o = [head], K._NH
        for slot, x, _ in ints:
            x = np.asarray(x, dtype=np.int64).ravel()
            head[slot] = o
            parts.append(x)
            o += len(x)
        I = np.concatenate(parts)
        I[: K._NH] = head
        wparts, o = [], 0
        for slot, x in floats:
            x = np.zeros(x) if isinstance(x, int) else np.asarray(x, dtype=float).ravel()
            I[slot] = o
            wparts.append(x)
            o += len(x)
        W = np.concatenate(wparts)

        def view(slot, *shape):
            n = int(np.prod(shape))
            return W[I[slot]: I[slot] + n].reshape(shape)

        views = dict(Jc=view(K._W_JC, nr, nv), G=view(K._W_G, nv, na), Ma=view(K._W_MA, na, na), cb=view(K._W_CB, na),
                     Jp=view(K._W_JP, 6, nv), v=view(K._W_V, nv), acc=view(K._W_ACC, na), e=view(K._W_E, nr))
        return cls(I, W, views)


class ActuatedDynamics:
    """Exact 9 x 9 dynamics of the robot in the motor coordinates (see the module doc), with its
    own copy of the model (gravity of ``mounting``) and preallocated data.

    ``route`` chooses how :meth:`evaluate` computes the same terms:

    * "compiled": two numba kernels (:mod:`.kernels`) around Pinocchio's crba and
      nonLinearEffects on the preallocated data: the joints that carry the cut frames and the
      platform frame are placed, differentiated and their bias accelerations computed in the
      kernels (:class:`StageTables`); where one of them is not a revolute about a joint axis or
      a free flyer on the world, the route falls back to "numpy";
    * "numpy": the same formulas as numpy batch operations (the fallback without numba);
    * "reference": :meth:`evaluate_reference`, frame by frame, as first written;
    * "fast" (default): "compiled" where numba is installed, else "numpy".

    All agree to rounding (tests/test_dynamics_exact.py). The fast routes also leave the closure
    residual of q in :attr:`residual` (max |e|, m).
    """

    def __init__(self, robot: Robot, mounting: str = "upright", route: str = "fast"):
        from . import kernels

        if route not in ("fast", "compiled", "numpy", "reference"):
            raise ValueError(f"route must be 'fast', 'compiled', 'numpy' or 'reference', got {route!r}")
        if route == "fast":
            route = "compiled" if kernels.HAVE_NUMBA else "numpy"
        self.robot = robot
        self.route = route
        self.model = pin.Model(robot.model)
        set_model_gravity(self.model, mounting)
        self.data = self.model.createData()
        self.closure = ClosureJacobian(robot, self.model)
        self.act = robot.actuated_v
        self.pas = robot.passive_v
        self._cache_q: np.ndarray | None = None  # q of the last evaluate, with its Jc, G, M
        self._cache: tuple = ()
        self.residual = float("nan")
        model = self.model
        # fast routes: row r (cut k, axis i of frame c1): R1[:, i]^T [I, -[p2]x] ((m2 - m1) * J)
        cl = robot.closures
        self._f1 = [c.frame1_id for c in cl]
        self._f2 = [c.frame2_id for c in cl]
        self._m1 = np.array([_support_mask(model, c.joint1) for c in cl])  # (cuts, nvE)
        self._m2 = np.array([_support_mask(model, c.joint2) for c in cl])
        rows = np.flatnonzero(robot.row_mask)
        self._row_cut, self._row_axis = rows // 3, rows % 3
        self._D = (self._m2 - self._m1)[self._row_cut]  # (rows, nvE) in {-1, 0, 1}
        self._E = self.closure.E.copy()
        self._nv = model.nv
        self._act_eye = np.eye(len(self.act))
        self._kernels = kernels
        self._zero_nv = np.zeros(model.nv)
        self._zero_jp = np.zeros((6, model.nv))
        self._zero_w = np.zeros(6)
        self._zero_a = np.zeros(len(self.act))
        self._red_v = np.asarray(robot.redundant_v, dtype=np.int64)
        if self.route == "compiled":
            self._tables = StageTables.build(robot, model, rows)
            if self._tables is None:  # a cut frame on a joint the kernels do not place
                self.route = "numpy"

    def evaluate(self, q: np.ndarray, theta_dot: np.ndarray) -> ActuatedTerms:
        """M_a, c_a, g_a and G at the assembled configuration q with motor velocities theta'."""
        if self.route == "compiled":
            return self._evaluate_compiled(q, theta_dot)
        if self.route == "numpy":
            return self._evaluate_numpy(q, theta_dot)
        return self.evaluate_reference(q, theta_dot)

    def _cut_frames(self) -> tuple[np.ndarray, np.ndarray]:
        """(H1 (cuts, 4, 4) placements of the frames c1, p2 (cuts, 3) origins of the frames c2)
        from the joint placements in ``data``."""
        model, data, upd = self.model, self.data, pin.updateFramePlacement
        H1 = np.array([upd(model, data, f).homogeneous for f in self._f1])
        P2 = np.array([upd(model, data, f).translation for f in self._f2])
        return H1, P2

    def _position(self, q: np.ndarray, theta_dot: np.ndarray) -> np.ndarray:
        """crba and :func:`.kernels.stage_position` at q: M, with Jc, G, M_a, Jp, v = G theta' and
        the residual in the tables (:attr:`residual`)."""
        t = self._tables
        M = pin.crba(self.model, self.data, q)
        self.residual = self._kernels.stage_position(q, M, theta_dot, t.I, t.W)
        return M

    def _velocity(self, q: np.ndarray, M: np.ndarray, tau: np.ndarray, w: np.ndarray) -> None:
        """nonLinearEffects at (q, v) and :func:`.kernels.stage_velocity`: theta'' for tau and
        the wrench w into the tables' ``acc``, the bias c_a + g_a into ``cb``."""
        t = self._tables
        nle = pin.nonLinearEffects(self.model, self.data, q, t.v)
        self._kernels.stage_velocity(q, M, nle, tau, w, t.I, t.W)

    def _evaluate_compiled(self, q: np.ndarray, theta_dot: np.ndarray) -> ActuatedTerms:
        t = self._tables
        theta_dot = np.asarray(theta_dot, dtype=float)
        M = self._position(q, theta_dot)
        g = pin.computeGeneralizedGravity(self.model, self.data, q)
        G, Ma = t.G.copy(), t.Ma.copy()
        self._cache_q, self._cache = np.array(q, dtype=float), (t.Jc.copy(), G, M, t.Jp.copy())
        self._cache_Ma = Ma
        ga = G.T @ g
        if not theta_dot.any():
            return ActuatedTerms(Ma, np.zeros(len(self.act)), ga, G)
        self._velocity(q, M, self._zero_a, self._zero_w)
        return ActuatedTerms(Ma, t.cb - ga, ga, G)

    def stage(self, q: np.ndarray, theta_dot: np.ndarray, tau: np.ndarray, wrench: np.ndarray | None = None,
              jacobian: bool = False) -> np.ndarray:
        """theta'' (9,) of M_a theta'' + c_a + g_a = tau + G^T Jp^T w at the assembled q: the
        simulator's stage (compiled route: crba, two Pinocchio kinematic calls and two kernels;
        the other routes go through :meth:`evaluate`). ``tau`` the motor torques minus friction
        (N m), ``wrench`` (6,) or None; g_a enters through nonLinearEffects (a model with zero
        gravity gives none). Afterwards :attr:`residual` is the closure residual of q (m) and
        :meth:`stage_terms` the terms of this stage (``jacobian`` is for the other routes, which
        compute the platform Jacobian anyway)."""
        if self.route != "compiled":
            t = self.evaluate(q, theta_dot)
            rhs = tau - t.c - t.g
            if wrench is not None:
                rhs = rhs + t.G.T @ (self._cache[3].T @ wrench)
            self._stage_terms = (t.M, t.c + t.g, t.G, self._cache[3])
            return np.linalg.solve(t.M, rhs)
        M = self._position(q, theta_dot)
        self._velocity(q, M, tau, self._zero_w if wrench is None else wrench)
        return self._tables.acc.copy()

    def stage_terms(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(M_a, cb = c_a + g_a, G, Jp) of the last :meth:`stage`, as copies;
        :meth:`terms_acceleration` turns them into theta'' for any torque."""
        if self.route != "compiled":
            return self._stage_terms
        t = self._tables
        return t.Ma.copy(), t.cb.copy(), t.G.copy(), t.Jp.copy()

    def terms_acceleration(self, terms: tuple, tau: np.ndarray, wrench: np.ndarray | None = None) -> np.ndarray:
        """theta'' = M_a^-1 (tau - cb + G^T Jp^T w) from :meth:`stage_terms` (one small kernel)."""
        Ma, cb, G, Jp = terms
        if self.route != "compiled":
            rhs = tau - cb
            if wrench is not None:
                rhs = rhs + G.T @ (Jp.T @ wrench)
            return np.linalg.solve(Ma, rhs)
        return self._kernels.terms_acceleration(Ma, cb, tau, G, Jp, self._zero_w if wrench is None else wrench)

    def _evaluate_numpy(self, q: np.ndarray, theta_dot: np.ndarray) -> ActuatedTerms:
        model, data = self.model, self.data
        act, pas = self.act, self.pas
        pin.computeJointJacobians(model, data, q)
        H1, P2 = self._cut_frames()
        C = H1[self._row_cut, :3, self._row_axis]  # (rows, 3): R1[:, i] of each row
        Pr = P2[self._row_cut]
        A = np.hstack([C, -np.cross(C, Pr)])  # R1[:, i]^T [I, -[p2]x]
        Jc = ((A @ data.J) * self._D) @ self._E
        e = np.einsum("rj,rj->r", C, Pr - H1[self._row_cut, :3, 3])
        self.residual = float(np.abs(e).max())
        Jp = pin.getFrameJacobian(model, data, self.robot.platform_frame, _LWA)
        M = pin.crba(model, data, q)
        Jinv = np.linalg.inv(Jc[:, pas])
        G = np.empty((self._nv, len(act)))
        G[act] = self._act_eye
        G[pas] = -(Jinv @ Jc[:, act])
        self._cache_q, self._cache = np.array(q, dtype=float), (Jc, G, M, Jp)
        g = pin.computeGeneralizedGravity(model, data, q)
        Ma = G.T @ M @ G
        ga = G.T @ g
        theta_dot = np.asarray(theta_dot, dtype=float)
        if not theta_dot.any():
            return ActuatedTerms(Ma, np.zeros(len(act)), ga, G)
        v = G @ theta_dot
        pin.computeJointJacobiansTimeVariation(model, data, q, v)
        ve = self._E @ v
        J, dJ = data.J, data.dJ
        gamma = ((A @ dJ) * self._D) @ ve
        w2 = (J[3:] @ (self._m2 * ve).T).T  # (cuts, 3)
        w = (J[3:] @ ((self._m2 - self._m1) * ve).T).T
        vp = (J[:3] @ (self._m2 * ve).T).T + np.cross(w2, P2)
        gamma = gamma + np.einsum("rj,rj->r", C, np.cross(w, vp)[self._row_cut])
        a_pas = -(Jinv @ gamma)
        ca = G.T @ (M[:, pas] @ a_pas + pin.nonLinearEffects(model, data, q, v) - g)
        return ActuatedTerms(Ma, ca, ga, G)

    def kinematics(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(Jc, G) at q; leaves the joint Jacobians of q in ``self.data``."""
        pin.computeJointJacobians(self.model, self.data, q)
        Jc = self.closure.compute(self.data)
        return Jc, actuation_map_from_closure(self.robot, Jc)

    def bias_acceleration(self, q: np.ndarray, Jc: np.ndarray, v: np.ndarray) -> np.ndarray:
        """G' theta' (nv,) for the admissible velocity v = G theta'."""
        gamma = closure_drift(self.robot, self.model, self.data, q, v)
        a = np.zeros(self.model.nv)
        a[self.pas] = -np.linalg.solve(Jc[:, self.pas], gamma)
        return a

    def evaluate_reference(self, q: np.ndarray, theta_dot: np.ndarray) -> ActuatedTerms:
        """:meth:`evaluate` frame by frame (the reference route; see the class doc)."""
        model, data = self.model, self.data
        Jc, G = self.kinematics(q)
        Jp = platform_jacobian(self.robot, data)
        M = pin.crba(model, data, q)
        self._cache_q, self._cache = np.array(q, dtype=float), (Jc, G, M, Jp)
        g = pin.computeGeneralizedGravity(model, data, q).copy()
        Ma = G.T @ M @ G
        ga = G.T @ g
        theta_dot = np.asarray(theta_dot, dtype=float)
        if not np.any(theta_dot):
            return ActuatedTerms(Ma, np.zeros(9), ga, G)
        v = G @ theta_dot
        a = self.bias_acceleration(q, Jc, v)
        ca = G.T @ (pin.rnea(model, data, q, v, a) - g)
        return ActuatedTerms(Ma, ca, ga, G)

    def reflected_inertia(self, q: np.ndarray, beta_held: bool = True) -> np.ndarray:
        """Lambda (6, 6) as :func:`.reflected.reflected_inertia`, reusing Jc, G and M of the
        last :meth:`evaluate` when it was at the same q (the controller's cycle: evaluate, then
        the reflected inertia, 1 closure Jacobian and 1 crba for both)."""
        from .reflected import lambda_from_terms

        if self._cache_q is None or not np.array_equal(self._cache_q, q):
            self.evaluate(q, np.zeros(9))
        Jc, G, M, Jp = self._cache
        if beta_held and self.route == "compiled" and len(self.robot.redundant_v) + 6 == len(self.act):
            return self._kernels.reflected_from_actuated(G, self._cache_Ma, Jp, self._red_v)
        return lambda_from_terms(self.robot, Jc, G, M, Jp, beta_held)

    def platform_jacobian(self, q: np.ndarray) -> np.ndarray:
        """Jp (6 x nv, LOCAL_WORLD_ALIGNED) of the platform frame at q (cached by evaluate)."""
        if self._cache_q is None or not np.array_equal(self._cache_q, q):
            self.evaluate(q, np.zeros(9))
        return self._cache[3]

    def generalized_wrench(self, q: np.ndarray, G: np.ndarray, wrench: np.ndarray) -> np.ndarray:
        """G^T Jp^T w (9,): the motor torques equivalent to a wrench w = [f; m] at the platform
        frame origin in base axes (N, N m)."""
        pin.computeJointJacobians(self.model, self.data, q)
        Jp = platform_jacobian(self.robot, self.data)
        return G.T @ (Jp.T @ np.asarray(wrench, dtype=float))

    def acceleration(self, q: np.ndarray, theta_dot: np.ndarray, tau: np.ndarray, wrench: np.ndarray | None = None) -> np.ndarray:
        """theta'' (9,) from M_a theta'' + c_a + g_a = tau + G^T Jp^T w."""
        t = self.evaluate(q, theta_dot)
        rhs = np.asarray(tau, dtype=float) - t.c - t.g
        if wrench is not None:
            rhs = rhs + self.generalized_wrench(q, t.G, wrench)
        return np.linalg.solve(t.M, rhs)

    def tree_acceleration(self, q: np.ndarray, theta_dot: np.ndarray, theta_ddot: np.ndarray) -> np.ndarray:
        """q'' = G theta'' + G' theta' (nv,) of the tree."""
        Jc, G = self.kinematics(q)
        v = G @ np.asarray(theta_dot, dtype=float)
        return G @ np.asarray(theta_ddot, dtype=float) + self.bias_acceleration(q, Jc, v)
