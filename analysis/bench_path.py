"""Benchmark of the path check: samples checked per second on a 10 s path at 2 kHz (20,001
samples): the Sec. VII-A limits and collisions (the feasibility engine in batch), the
singularity closeness (from the engine's leg state, and the general route of
singularity.measures for comparison), the exact-model torques (nodes every 1/30 of the shortest segment within 5-50 ms, interpolated),
the whole ``check_plan`` (with the exact minimum clearance) and ``check_and_torques`` (the two
together: what ``path check`` does per sample after the IK). Baseline in the same run: the same work one
sample at a time (``check_configuration`` and ``ActuatedDynamics.evaluate`` per sample) on a
subset of samples.

Usage: ``.venv/bin/python analysis/bench_path.py [--params prototype] [--repeat 3] [--baseline 400]
[--baseline-rev REV] [--json PATH]``; ``--baseline-rev`` also times the stages with the library of
git revision REV in a subprocess of the same run (ratios printed).
Prints a table and a JSON line with the load average; nothing is asserted.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

import numpy as np

PATH = """waypoints:
  - {position_mm: [0, 0, 350]}
  - {position_mm: [80, 0, 330], rpy_deg: [0, 10, 0], time_s: 2}
  - {position_mm: [0, 80, 370], rpy_deg: [10, 0, 20], time_s: 4}
  - {position_mm: [-80, -40, 320], rpy_deg: [0, -10, -20], time_s: 6}
  - {position_mm: [40, -60, 340], rpy_deg: [-8, 5, 10], time_s: 8}
  - {position_mm: [0, 0, 350], time_s: 10}
"""


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--params", default="prototype")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--baseline", type=int, default=400, help="samples of the one-at-a-time baseline")
    ap.add_argument("--rate-hz", type=float, default=2000.0)
    ap.add_argument("--baseline-rev", default=None,
                    help="git revision whose library runs the same stages in a subprocess of this run")
    ap.add_argument("--json", default=None, help="also write the JSON line to this file")
    args = ap.parse_args()

    from sixplusthree.dynamics.exact import ActuatedDynamics
    from sixplusthree.model.configuration import tree_configurations
    from sixplusthree.model.feasibility import FeasibilityChecker
    from sixplusthree.model.loading import load_robot
    from sixplusthree.path.check import check_plan
    from sixplusthree.path.evaluate import CHUNK, closeness_measures
    from sixplusthree.path.plan import PlanOptions, plan_path, torque_node_s
    from sixplusthree.path.torques import path_torques
    from sixplusthree.path.waypoints import read_waypoints
    from sixplusthree.singularity.measures import evaluate_solution
    from sixplusthree.timing import median_time

    robot = load_robot(args.params)
    with tempfile.TemporaryDirectory() as d:
        f = Path(d) / "path.yaml"
        f.write_text(PATH)
        wps = read_waypoints(f, robot.params)
    checker = FeasibilityChecker(robot)
    dyn = ActuatedDynamics(robot)
    opts = PlanOptions(rate_hz=args.rate_hz)
    t0 = time.perf_counter()
    plan = plan_path(robot, wps, opts, checker=checker, dynamics=dyn)
    t_plan = time.perf_counter() - t0
    n = len(plan)
    ik, ref = plan.ik, plan.reference

    def engine():
        for s in range(0, n, CHUNK):
            sub = type(ik)(**{k: getattr(ik, k)[s : s + CHUNK] for k in ik.__dataclass_fields__})
            checker.check_configurations(tree_configurations(robot, sub))

    legs = checker.check_configurations(plan.q, collisions=False).legs

    def closeness():
        closeness_measures(checker, ik, legs)

    def closeness_general():
        evaluate_solution(robot.geometry, ik.position, ik.rotation, ik.beta, ik)

    def torques():
        path_torques(dyn, plan.q, ref.theta_dot, ref.theta_ddot, ref.dt, torque_node_s(plan.waypoint_t, opts))

    def whole():
        check_plan(robot, plan, checker)

    times = {name: median_time(fn, args.repeat) for name, fn in
             (("limits_collisions", engine), ("closeness", closeness), ("closeness_general", closeness_general),
              ("torques", torques), ("check_plan", whole))}
    times["check_and_torques"] = times["check_plan"] + times["torques"]
    sub = np.linspace(0, n - 1, args.baseline).astype(int)

    def baseline_engine():
        for k in sub:
            checker.check_configuration(plan.q[k])

    def baseline_torques():
        for k in sub:
            t = dyn.evaluate(plan.q[k], ref.theta_dot[k])
            _ = t.M @ ref.theta_ddot[k] + t.c + t.g

    b_engine = median_time(baseline_engine, 1) / len(sub)
    b_torque = median_time(baseline_torques, 1) / len(sub)
    rate = {k: n / v for k, v in times.items()}
    base_rate = 1.0 / (b_engine + b_torque)
    load = os.getloadavg()
    print(f"path: {n} samples ({plan.duration_s:g} s at {args.rate_hz:g} Hz), planned in {t_plan:.2f} s (IK, "
          f"differences, torques)")
    print(f"{'stage':<20}{'median s':>10}{'samples/s':>14}{'us/sample':>11}")
    for k, v in times.items():
        print(f"{k:<20}{v:>10.3f}{rate[k]:>14,.0f}{1e6 * v / n:>11.2f}")
    print(f"{'baseline (1 by 1)':<20}{'':>10}{base_rate:>14,.0f}{1e6 / base_rate:>11.2f}"
          f"   engine {1e6 * b_engine:.1f} us + exact torque {1e6 * b_torque:.1f} us per sample")
    print(f"check_and_torques / baseline: {rate['check_and_torques'] / base_rate:.1f}x; load average {load[0]:.2f} {load[1]:.2f}")
    out = {"samples": n, "seconds": times, "samples_per_s": rate, "baseline_samples_per_s": base_rate,
           "baseline_us": {"engine": 1e6 * b_engine, "torque": 1e6 * b_torque},
           "ratio_check_vs_baseline": rate["check_and_torques"] / base_rate, "loadavg": load, "plan_s": t_plan}
    if args.baseline_rev:
        out["revision_baseline"] = rev = revision_baseline(args)
        print(f"revision {args.baseline_rev} in the same run (load {rev['loadavg'][0]:.2f}):")
        for k, v in rev["samples_per_s"].items():
            print(f"{k:<20}{v:>14,.0f} samples/s   this checkout / it: {rate[k] / v:.2f}x")
    print(json.dumps(out))
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2))


def revision_baseline(args) -> dict:
    """The stage timings of git revision ``args.baseline_rev`` (its library unpacked as
    ``bench_workspace.baseline_source`` does), this script in a subprocess."""
    import subprocess
    import sys

    from bench_workspace import baseline_source

    with tempfile.TemporaryDirectory() as tmp:
        src = baseline_source(args.baseline_rev, tmp)
        out = Path(tmp) / "rev.json"
        cmd = [sys.executable, __file__, "--params", args.params, "--repeat", str(args.repeat), "--baseline", "20",
               "--rate-hz", str(args.rate_hz), "--json", str(out)]
        subprocess.run(cmd, check=True, env={**os.environ, "PYTHONPATH": src}, stdout=subprocess.DEVNULL)
        return json.loads(out.read_text())


if __name__ == "__main__":
    main()
