"""Workspace benchmark (not a test): the feasibility check's cost and the studies' wall time.

Run: .venv/bin/python analysis/bench_workspace.py [--params paper_workspace] [--n 5000] [--repeat 5]
     [--studies none|coarse|paper] [--baseline REV] [--json PATH]

In one run, on the same random tree configurations (medians over ``--repeat`` runs):

* collision verdict per configuration: the fast route (``CollisionChecker.distances``: numpy
  capsule bounds for all pairs of all configurations, Coal only near the margin; timed with
  glibc's default allocator and with ``sixplusthree.memory.keep_freed_memory()``, which the
  command line and the study workers set) against plain
  all-pairs Coal (``pin.computeDistances`` with preallocated Data/GeometryData, one call per
  configuration) and ``pin.computeCollisions`` (preallocated, margin set, stop at first = False);
  the ratio plain / fast is the speed goal of the fast route (>= 10x);
* the whole check per pose (``FeasibilityChecker.check_poses``: IK, every limit, collisions);
* one configuration per call (:func:`single_configuration`): ``check_configuration``,
  ``limits_report`` and all-pairs ``pin.computeDistances`` alone, wall and CPU (thread) time,
  medians over 500 configurations (the IK-solved poses above, and 500 random ones), with the
  verdicts against the batch route and all-pairs Coal;
* ``--studies paper``: wall time of the translational (1 mm, 1 deg) and orientational (1 deg)
  workspaces on ``--jobs`` processes (goals 120 s and 60 s); ``coarse``: at 5 mm / 5 deg;
  ``--baseline REV`` (a git revision, e.g. ``f6d5241``, before the per-pair proofs of the march)
  times the same studies with that revision's library in a subprocess, in the same run, and
  checks that both give the same rays (last step, stopping limit, colliding pairs); each
  study's time with collisions over its kinematic-only time (goal <= 2), for both libraries.

The machine load (os.getloadavg) is printed before and after: other jobs share the cores.
"""

from __future__ import annotations

import argparse
import json
import os

import numpy as np
import pinocchio as pin

from sixplusthree.timing import median_time  # noqa: E402


def random_configurations(robot, n, seed=0):
    from sixplusthree.model.configuration import reference_configuration

    rng = np.random.default_rng(seed)
    q0 = reference_configuration(robot)
    q = np.tile(q0, (n, 1))
    for i in (1, 2, 3):
        j = robot.joint_q_index(f"leg{i}_theta1")
        q[:, j : j + 5] += rng.normal(0.0, 0.6, (n, 5))
    q[:, robot.redundant_q] += rng.normal(0.0, 0.4, (n, 3))
    return q


STUDY_CODE = """
import json, sys, time
from sixplusthree.model.loading import load_robot
from sixplusthree.workspace.orientational import OrientationalOptions, compute as ocompute
from sixplusthree.workspace.translational import TranslationalOptions, compute as tcompute
params, fine, jobs, out = sys.argv[1], sys.argv[2] == "1", int(sys.argv[3]), sys.argv[4]
robot = load_robot(params)
res = {}
for ic in (False, True):
    tag = "no_collisions" if ic else "collisions"
    for kind in "to":
        t0 = time.perf_counter()
        if kind == "t":
            r = tcompute(robot, TranslationalOptions(step_m=0.001 if fine else 0.005, step_deg=1.0 if fine else 5.0, jobs=jobs, ignore_collisions=ic))
            name = "translational"
        else:
            r = ocompute(robot, OrientationalOptions(step_deg=1.0 if fine else 5.0, jobs=jobs, ignore_collisions=ic))
            name = "orientational"
        res[f"{name}_{tag}_wall_s"] = time.perf_counter() - t0
        res[f"{name}_{tag}_evaluations"] = int(r.evaluations)
        res[f"{name}_{tag}_rays"] = [r.last.tolist(), r.stopped_by.tolist(), [[list(map(list, p)) for p in row] for row in r.pairs]]
json.dump(res, open(out, "w"))
"""


def run_studies(src: str | None, params: str, fine: bool, jobs: int) -> dict:
    """Time both studies (with and without collisions) with the library at ``src`` (None: this
    checkout) in a fresh interpreter; returns wall times, evaluations and the rays."""
    import subprocess
    import sys
    import tempfile

    env = dict(os.environ)
    if src is not None:
        env["PYTHONPATH"] = src
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "res.json")
        subprocess.run([sys.executable, "-c", STUDY_CODE, params, "1" if fine else "0", str(jobs), out], check=True, env=env)
        with open(out) as f:
            return json.load(f)


def baseline_source(rev: str, tmp: str) -> str:
    """The library of git revision ``rev`` unpacked under ``tmp`` (``src`` plus the xacro
    sources as the ``sixplusthree.model_sources`` package, as a wheel lays them out)."""
    import shutil
    import subprocess

    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    archive = subprocess.run(["git", "-C", root, "archive", rev, "src", "xacro"], check=True, capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", tmp], input=archive, check=True)
    shutil.move(os.path.join(tmp, "xacro"), os.path.join(tmp, "src", "sixplusthree", "model_sources"))
    open(os.path.join(tmp, "src", "sixplusthree", "model_sources", "__init__.py"), "w").close()
    return os.path.join(tmp, "src")


def baseline_script_figures(rev: str, script: str, argv: list[str]) -> dict:
    """The JSON figures of benchmark ``script`` run with ``argv + ["--json", FILE]`` in a fresh
    interpreter on the library of git revision ``rev`` (:func:`baseline_source`)."""
    import subprocess
    import sys
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, PYTHONPATH=baseline_source(rev, tmp))
        out = os.path.join(tmp, "baseline.json")
        subprocess.run([sys.executable, os.path.abspath(script), *argv, "--json", out], check=True, env=env,
                       stdout=subprocess.DEVNULL)
        with open(out) as f:
            return json.load(f)


def _per_call(fn, qs, repeat: int) -> tuple[float, float]:
    """Medians over every call (``qs`` run ``repeat`` times) of one call's wall and CPU time (us)."""
    import time

    wall, cpu = [], []
    for _ in range(repeat):
        for qk in qs:
            t0, c0 = time.perf_counter(), time.thread_time()
            fn(qk)
            c1, t1 = time.thread_time(), time.perf_counter()
            wall.append(t1 - t0)
            cpu.append(c1 - c0)
    return float(np.median(wall)) * 1e6, float(np.median(cpu)) * 1e6


def single_configuration(robot, ch, qs, data, gdata, repeat: int) -> dict:
    """One configuration per call on the configurations ``qs``: ``check_configuration`` (every
    limit and every pair), ``limits_report`` (what ik, fk and view print), all-pairs
    ``pin.computeDistances`` alone (the baseline), and the verdicts of the first two against
    the batch route and all-pairs Coal."""
    cm = ch.gmodel
    margin = robot.params.limits.safety_distance
    ch.check_configuration(qs[0])  # compile (or load the cached kernels)
    res: dict = {"single_configurations": int(len(qs)), "single_feasible": int(ch.check_configurations(qs).ok.sum())}
    for name, fn in (("single_configuration_check", ch.check_configuration),
                     ("limits_report", ch.limits_report),
                     ("computeDistances_one_configuration", lambda qk: pin.computeDistances(robot.model, data, cm, gdata, qk))):
        w, c = _per_call(fn, qs, max(1, repeat // 3))
        res[f"{name}_us"] = w
        res[f"{name}_cpu_us"] = c
    res["ratio_computeDistances_over_single_check_cpu"] = res["computeDistances_one_configuration_cpu_us"] / res["single_configuration_check_cpu_us"]
    batch = ch.check_configurations(qs)
    same = 0
    coal_same = 0
    for k, qk in enumerate(qs):
        one = ch.check_configuration(qk)
        same += bool(one.ok[0] == batch.ok[k] and one.failed[0] == batch.failed[k])
        pin.computeDistances(robot.model, data, cm, gdata, qk)
        ref = np.array([r.min_distance for r in gdata.distanceResults]) < margin
        coal_same += bool(np.array_equal(one.distances.close[0], ref))
    res["single_verdicts_equal_batch"] = f"{same}/{len(qs)}"
    res["single_pair_verdicts_equal_all_pairs_coal"] = f"{coal_same}/{len(qs)}"
    return res


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--params", default="paper_workspace")
    ap.add_argument("--n", type=int, default=5000)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--studies", choices=("none", "coarse", "paper"), default="coarse")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--baseline", default=None, help="git revision to time the studies against (same run)")
    ap.add_argument("--json", default=None)
    args = ap.parse_args()

    from sixplusthree.model.collision import geometry_data
    from sixplusthree.model.feasibility import FeasibilityChecker
    from sixplusthree.model.loading import load_robot

    out: dict = {"load_before": os.getloadavg(), "params": args.params, "n": args.n}
    robot = load_robot(args.params)
    ch = FeasibilityChecker(robot)
    q = random_configurations(robot, args.n)
    cm = ch.gmodel
    data = robot.create_data()
    gdata = geometry_data(cm)  # the checker's Coal requests (no cached GJK guess)
    margin = robot.params.limits.safety_distance
    for req in gdata.collisionRequests:
        req.security_margin = margin
        req.enable_contact = False

    def plain_distances():
        for k in range(len(q)):
            pin.computeDistances(robot.model, data, cm, gdata, q[k])

    def plain_collisions():
        for k in range(len(q)):
            pin.computeCollisions(robot.model, data, cm, gdata, q[k], False)

    fast = lambda: ch.collisions.distances(q)  # noqa: E731
    # the fast route allocates and frees about 35 MB per call: first with glibc's defaults (it
    # returns those blocks to the kernel, so every call page-faults them in again), then with
    # sixplusthree.memory.keep_freed_memory(), the setting of the command line and the workers
    t_fast_default = median_time(fast, args.repeat) / len(q) * 1e6
    from sixplusthree.memory import keep_freed_memory

    out["keep_freed_memory"] = keep_freed_memory()
    t_fast = median_time(fast, args.repeat) / len(q) * 1e6
    t_dist = median_time(plain_distances, max(1, args.repeat // 2)) / len(q) * 1e6
    t_coll = median_time(plain_collisions, max(1, args.repeat // 2)) / len(q) * 1e6
    d = ch.collisions.distances(q)
    ref = np.empty_like(d.lower)
    for k in range(len(q)):
        pin.computeDistances(robot.model, data, cm, gdata, q[k])
        ref[k] = [r.min_distance for r in gdata.distanceResults]
    out.update({
        "pairs": int(ch.collisions.cyl.n_pairs),
        "fast_route_us_per_configuration": t_fast,
        "fast_route_default_allocator_us_per_configuration": t_fast_default,
        "ratio_computeDistances_over_fast_default_allocator": t_dist / t_fast_default,
        "computeDistances_all_pairs_us_per_configuration": t_dist,
        "computeCollisions_all_pairs_us_per_configuration": t_coll,
        "ratio_computeDistances_over_fast": t_dist / t_fast,
        "ratio_computeCollisions_over_fast": t_coll / t_fast,
        "coal_calls_per_configuration": d.n_coal_calls / len(q),
        "verdicts_equal": bool(np.array_equal(d.close, ref < margin)),
    })
    # the whole check per pose, at poses of the translational workspace
    rng = np.random.default_rng(1)
    n = args.n
    p = np.column_stack([rng.uniform(-0.15, 0.15, (n, 2)), rng.uniform(0.1, 0.55, n)])
    Q = np.broadcast_to(np.eye(3), (n, 3, 3))
    beta = np.broadcast_to(np.asarray(robot.params.redundancy.beta), (n, 3))
    out["check_poses_us_per_pose"] = median_time(lambda: ch.check_poses(p, Q, beta), args.repeat) / n * 1e6
    kin = FeasibilityChecker(robot, ignore_collisions=True)
    out["check_poses_kinematic_only_us_per_pose"] = median_time(lambda: kin.check_poses(p, Q, beta), args.repeat) / n * 1e6
    # one configuration at a time (ik, fk, view, the explorer): the compiled one-configuration
    # route against all-pairs Coal on the same configurations, wall and CPU time per call, at
    # the workspace poses above (IK solved; what the commands see) and at random joint angles
    from sixplusthree.kinematics.inverse import solve_batch
    from sixplusthree.model.configuration import tree_configurations

    ik = solve_batch(robot.geometry, p, Q, beta, ch.branch)
    qw = tree_configurations(robot, ik)[ik.ok][:500]
    for tag, qs in (("workspace_poses", qw), ("random_configurations", q[:500])):
        out.update({f"{k}_{tag}": v for k, v in single_configuration(robot, ch, qs, data, gdata, args.repeat).items()})
    if args.studies != "none":
        import tempfile

        fine = args.studies == "paper"
        out["studies_resolution"] = "paper (1 mm, 1 deg)" if fine else "coarse (5 mm, 5 deg)"
        now = run_studies(None, args.params, fine, args.jobs)
        base = None
        if args.baseline:
            out["baseline_revision"] = args.baseline
            with tempfile.TemporaryDirectory() as tmp:
                base = run_studies(baseline_source(args.baseline, tmp), args.params, fine, args.jobs)
        for key, v in now.items():
            if key.endswith("_rays"):
                if base is not None:
                    out[key.replace("_rays", "_rays_equal_baseline")] = v == base[key]
                continue
            out[key] = v
            if base is not None:
                out[f"baseline_{key}"] = base[key]
                if key.endswith("_wall_s"):
                    out[key.replace("_wall_s", "_speedup")] = base[key] / v
        # the speed goal: each study with collisions at most 2x its kinematic-only time, same run
        for name in ("translational", "orientational"):
            for pre in ("", "baseline_"):
                if f"{pre}{name}_collisions_wall_s" in out:
                    out[f"{pre}{name}_ratio_collisions_over_kinematic_only"] = (out[f"{pre}{name}_collisions_wall_s"]
                                                                               / out[f"{pre}{name}_no_collisions_wall_s"])
    out["load_after"] = os.getloadavg()
    print(json.dumps(out, indent=2))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(out, f, indent=2)


if __name__ == "__main__":
    main()
