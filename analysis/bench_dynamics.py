"""Dynamics benchmark (not a test): the leg model, the exact 9 x 9 model and the reflected
inertia per call, against a plain route, at assembled configurations of a 2 kHz trajectory.

Run: .venv/bin/python analysis/bench_dynamics.py [--params prototype] [--n 200] [--repeat 5] [--baseline REV] [--json PATH]

Pinned to one core (sched_setaffinity, BLAS threads 1). Each figure is the median over all
calls (n configurations x repeat) of one call's duration in microseconds:

* leg model: ``LegModel.evaluate(leg, theta)`` (M_i and tau_gi of one leg, eq. 42), and with
  theta' (c_i too, eq. 41);
* exact model: ``ActuatedDynamics.evaluate(q, theta')`` (M_a, c_a, g_a, G);
* reflected inertia: ``ActuatedDynamics.reflected_inertia(q)`` after evaluate (beta held, shares
  the closure Jacobian and crba), the standalone ``reflected.reflected_inertia``, and exact +
  reflected together (the controller's cycle; goal <= 200 us);
* plain route (baseline for the ratio): the closure Jacobian, scipy's null space of it
  parametrised by the motor velocities (N N[act]^-1), crba on the tree and G^T M G, G^T g;
  and, for the leg, the same null-space route on the 5-joint leg model with its Pinocchio
  frame Jacobians;
* ``--baseline REV``: the same benchmark with the library of git revision REV (unpacked as
  ``bench_workspace.baseline_source`` does, run in a fresh interpreter after this one's figures),
  its figures under ``baseline`` and the ratios baseline / this checkout under ``ratio_baseline_over_this``.
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--params", default="prototype")
    ap.add_argument("--n", type=int, default=200)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--json")
    ap.add_argument("--baseline", default=None, help="git revision to time against (same run, fresh interpreter)")
    args = ap.parse_args()
    try:
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    except (AttributeError, OSError):
        pass
    import pinocchio as pin
    import scipy.linalg

    from sixplusthree.dynamics.exact import ActuatedDynamics
    from sixplusthree.timing import per_call as per_call_s

    def per_call(fn, args_list, repeat):  # microseconds
        return 1e6 * per_call_s(fn, args_list, repeat)

    from sixplusthree.dynamics.leg import LegModel
    from sixplusthree.dynamics.reflected import reflected_inertia
    from sixplusthree.geometry import REFERENCE_POSITION
    from sixplusthree.kinematics.inverse import solve_batch
    from sixplusthree.model.assembly import closure_residual
    from sixplusthree.model.configuration import tree_configurations
    from sixplusthree.model.loading import load_robot
    from sixplusthree.orientation import rpy_matrix

    robot = load_robot(args.params)
    t = np.arange(args.n) * 5e-4
    p = REFERENCE_POSITION + 0.05 * np.stack([np.sin(2 * np.pi * t), np.cos(2 * np.pi * t) - 1, 0.5 * np.sin(4 * np.pi * t)], 1)
    Q = rpy_matrix(0.2 * np.sin(2 * np.pi * t), 0.1 * np.cos(2 * np.pi * t), 0 * t)
    beta = np.tile(robot.params.redundancy.beta, (args.n, 1))
    qs = tree_configurations(robot, solve_batch(robot.geometry, p, Q, beta))
    rng = np.random.default_rng(0)
    tds = rng.normal(size=(args.n, 9))
    legs = LegModel(robot)
    exact = ActuatedDynamics(robot)
    exact_ref = ActuatedDynamics(robot, route="reference")  # the same run's baseline (frame by frame)
    data = robot.create_data()
    model = robot.model
    act = robot.actuated_v

    def plain_exact(q, td):
        _, Jc = closure_residual(robot, data, q)
        N = scipy.linalg.null_space(Jc)
        G = N @ np.linalg.inv(N[act])
        M = pin.crba(model, data, q)
        g = pin.computeGeneralizedGravity(model, data, q)
        return G.T @ M @ G, G.T @ g

    lm, ld = legs.models[0], legs.datas[0]
    f3, f5 = lm.getFrameId("G3"), lm.getFrameId("G5")

    def plain_leg(theta):
        q5 = legs.configuration(theta)
        pin.computeJointJacobians(lm, ld, q5)
        pin.updateFramePlacements(lm, ld)
        J = (pin.getFrameJacobian(lm, ld, f5, pin.LOCAL_WORLD_ALIGNED)[:3]
             - pin.getFrameJacobian(lm, ld, f3, pin.LOCAL_WORLD_ALIGNED)[:3])
        N = scipy.linalg.null_space(J)
        G = N @ np.linalg.inv(N[[0, 1, 3]])
        M = pin.crba(lm, ld, q5)
        return G.T @ M @ G, G.T @ pin.computeGeneralizedGravity(lm, ld, q5)

    thetas = [q[robot.actuated_q[:3]] for q in qs]
    # the plain route gives the same numbers (checked here, once)
    for th in thetas[:3]:
        a, b = plain_leg(th), legs.evaluate(0, th)
        assert np.allclose(a[0], b.M, atol=1e-12) and np.allclose(a[1], b.tau_g, atol=1e-12)
    for q in qs[:3]:
        a, b = plain_exact(q, None), exact.evaluate(q, np.zeros(9))
        assert np.allclose(a[0], b.M, atol=1e-10) and np.allclose(a[1], b.g, atol=1e-10)

    def both(q, td):
        exact.evaluate(q, td)
        exact.reflected_inertia(q)

    def refl_after(q, td):
        exact.evaluate(q, np.zeros(9))
        t0 = time.perf_counter()
        exact.reflected_inertia(q)
        return time.perf_counter() - t0

    r_after = []
    for _ in range(args.repeat):
        for q, td in zip(qs, tds):
            r_after.append(refl_after(q, td))
    res = {
        "params": args.params,
        "n": args.n,
        "repeat": args.repeat,
        "machine": platform.processor() or platform.machine(),
        "loadavg": os.getloadavg(),
        "leg_model_M_tau_g_us": per_call(lambda th: legs.evaluate(0, th), [(th,) for th in thetas], args.repeat),
        "leg_model_M_c_tau_g_us": per_call(lambda th, td: legs.evaluate(0, th, td), list(zip(thetas, tds[:, :3])), args.repeat),
        "leg_plain_nullspace_us": per_call(plain_leg, [(th,) for th in thetas], args.repeat),
        "exact_evaluate_us": per_call(exact.evaluate, list(zip(qs, tds)), args.repeat),
        "exact_evaluate_no_velocity_us": per_call(lambda q: exact.evaluate(q, np.zeros(9)), [(q,) for q in qs], args.repeat),
        "exact_plain_nullspace_us": per_call(plain_exact, list(zip(qs, tds)), args.repeat),
        "reflected_after_evaluate_us": float(np.median(r_after)) * 1e6,
        "reflected_standalone_us": per_call(lambda q: reflected_inertia(robot, data, q), [(q,) for q in qs], args.repeat),
        "exact_plus_reflected_us": per_call(both, list(zip(qs, tds)), args.repeat),
        "exact_route": exact.route,
        "exact_evaluate_reference_route_us": per_call(exact_ref.evaluate, list(zip(qs, tds)), args.repeat),
        "exact_plus_reflected_reference_route_us": per_call(
            lambda q, td: (exact_ref.evaluate(q, td), exact_ref.reflected_inertia(q)), list(zip(qs, tds)), args.repeat),
    }
    res["ratio_leg_plain_over_leg"] = res["leg_plain_nullspace_us"] / res["leg_model_M_tau_g_us"]
    res["ratio_exact_reference_route_over_exact"] = res["exact_evaluate_reference_route_us"] / res["exact_evaluate_us"]
    res["ratio_exact_plain_over_exact"] = res["exact_plain_nullspace_us"] / res["exact_evaluate_no_velocity_us"]
    if args.baseline:
        res["baseline"] = baseline_figures(args)
        res["baseline"]["revision"] = args.baseline
        res["ratio_baseline_over_this"] = {k: res["baseline"][k] / v for k, v in res.items()
                                           if k.endswith("_us") and isinstance(res["baseline"].get(k), float)}
        res["loadavg_end"] = os.getloadavg()
    print(json.dumps(res, indent=2))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(res, f, indent=2)


def baseline_figures(args) -> dict:
    """This script's figures with the library of revision ``args.baseline`` (PYTHONPATH of its
    unpacked sources, a fresh interpreter, the same sizes)."""
    import sys

    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    from bench_workspace import baseline_script_figures

    return baseline_script_figures(args.baseline, __file__, ["--params", args.params, "--n", str(args.n), "--repeat", str(args.repeat)])


if __name__ == "__main__":
    main()
