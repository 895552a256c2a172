"""Timings of a few hot paths of the library as a :class:`~sixplusthree.study.Study`:
:data:`HOT_PATHS` (``performance.hot_paths``, the report's performance section) measures medians
over repeated calls on one thread (:mod:`sixplusthree.timing`) and writes ``report.md`` and
``summary.json``. The larger benchmarks are the ``analysis/bench_*.py`` scripts; this study is
the small, always-present version of them, measured in the run that reports it.
"""

from __future__ import annotations

import os
import platform
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .errors import InputError
from .io import OutputSet
from .study import Study
from .timing import median_time, per_call

if TYPE_CHECKING:
    from .model.loading import Robot


def measure(robot: Robot, repeat: int = 5, n_batch: int = 10000, seed: int = 0) -> dict:
    """Median timings (us per call or per pose) of batch IK, the 2 kHz FK, J and K, the
    actuation map, the Coal collision check, and when present the feasibility checker and the
    dynamics models. Returns the performance summary (``timings`` rows, ``unavailable`` rows)."""
    import pinocchio as pin

    from .kinematics.forward_fast import FastForward
    from .kinematics.inverse import JOINTS, solve_batch, track
    from .kinematics.velocity import FastJacobians
    from .model.actuation import actuation_map
    from .model.configuration import configuration_from_pose

    geom = robot.geometry
    rng = np.random.default_rng(seed)
    beta0 = np.array(robot.params.redundancy.beta)
    rows, missing = [], []

    def row(what, median, unit, n):
        # SI in the summary: seconds per call or per pose (``per``); the report prints us
        rows.append({"what": what, "median_s": 1e-6 * float(median), "per": unit.split("/")[1], "n_calls": int(n)})

    # batch IK
    p = np.array([0.0, 0.0, 0.35]) + rng.uniform(-0.08, 0.08, (n_batch, 3))
    Q = np.array([pin.rpy.rpyToMatrix(*x) for x in rng.uniform(-0.4, 0.4, (n_batch, 3))])
    beta = np.broadcast_to(beta0, (n_batch, 3)).copy()
    solve_batch(geom, p[:10], Q[:10], beta[:10])
    t = median_time(lambda: solve_batch(geom, p, Q, beta), repeat)
    row(f"batch IK, {n_batch} poses, one branch", 1e6 * t / n_batch, "us/pose", n_batch)

    # FK warm start along a 2 kHz trajectory, and J, K
    T = np.arange(0.0, 0.25, 1.0 / 2000.0)
    pt = np.stack([0.05 * np.cos(2 * np.pi * T), 0.05 * np.sin(2 * np.pi * T), 0.35 + 0.02 * np.sin(4 * np.pi * T)], -1)
    Qt = np.array([pin.rpy.rpyToMatrix(0.2 * np.sin(2 * np.pi * s), 0.2 * np.cos(2 * np.pi * s), 0.0) for s in T])
    bt = np.broadcast_to(beta0, (len(T), 3)).copy()
    tr = track(geom, pt, Qt, bt)
    fk = FastForward(geom)
    act = tr.actuated.tolist()
    calls = [(act[k], pt[k - 1], Qt[k - 1]) for k in range(1, len(T))]
    row("FK with a warm start (FastForward.solve), 2 kHz trajectory", 1e6 * per_call(fk.solve, calls, repeat),
        "us/call", len(calls))
    fj = FastJacobians(geom)
    jcalls = [(pt[k], Qt[k], *(getattr(tr, j)[k] for j in JOINTS)) for k in range(0, len(T), 5)]
    row("J and K of eqs. (30-32) (FastJacobians.evaluate)", 1e6 * per_call(fj.evaluate, jcalls, repeat),
        "us/call", len(jcalls))

    # Pinocchio: actuation map and collisions at assembled configurations
    data = robot.create_data()
    qs = [configuration_from_pose(robot, pt[k], Qt[k], beta0) for k in range(0, len(T), 25)]
    row("actuation map G (closure Jacobian, null space)", 1e6 * per_call(lambda q: actuation_map(robot, data, q),
                                                                                 [(q,) for q in qs], repeat), "us/call", len(qs))
    gdata = pin.GeometryData(robot.collision_model)

    def collide(q):
        pin.updateGeometryPlacements(robot.model, data, robot.collision_model, gdata, q)
        pin.computeCollisions(robot.collision_model, gdata, False)

    row(f"Coal collision check, {len(robot.collision_model.collisionPairs)} pairs (computeCollisions)",
        1e6 * per_call(collide, [(q,) for q in qs], repeat), "us/call", len(qs))

    # the feasibility checker and the dynamics models
    from .dynamics.exact import ActuatedDynamics
    from .dynamics.leg import LegModel
    from .dynamics.reflected import reflected_inertia
    from .model.feasibility import FeasibilityChecker

    chk = FeasibilityChecker(robot)
    n = 200
    P, QQ, B = p[:n], Q[:n], beta[:n]
    t = median_time(lambda: chk.check_poses(P, QQ, B), repeat)
    row(f"feasibility check (limits and collisions), batch of {n} poses", 1e6 * t / n, "us/pose", n)
    leg = LegModel(robot)
    th = [(k % 3, np.asarray(qs[k // 3][robot.actuated_q][3 * (k % 3):3 * (k % 3) + 3])) for k in range(3 * len(qs))]
    row("leg model M_i, tau_gi (LegModel.evaluate)", 1e6 * per_call(leg.evaluate, th, repeat), "us/call", len(th))
    ex = ActuatedDynamics(robot)
    z = np.zeros(9)
    row("exact 9 x 9 model (ActuatedDynamics.evaluate)", 1e6 * per_call(ex.evaluate, [(q, z) for q in qs], repeat),
        "us/call", len(qs))
    row("reflected inertia at the platform", 1e6 * per_call(lambda q: reflected_inertia(robot, data, q),
                                                                    [(q,) for q in qs], repeat), "us/call", len(qs))
    td = np.linspace(-1.0, 1.0, 9)
    row("exact model with theta' and the reflected inertia after it (ActuatedDynamics, the controller's pair)",
        1e6 * per_call(lambda q: (ex.evaluate(q, td), ex.reflected_inertia(q)), [(q,) for q in qs], repeat),
        "us/call", len(qs))

    return {
        "timings": rows,
        "unavailable": missing,
        "repeat": repeat,
        "params": robot.params.name,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "machine": platform.processor() or platform.machine(),
        "cpu_count": os.cpu_count(),
        "load_average": list(os.getloadavg()) if hasattr(os, "getloadavg") else [0.0, 0.0, 0.0],
        "source": "measured in this report run (sixplusthree.hot_paths)",
    }


@dataclass(frozen=True)
class HotPathOptions:
    """``repeat`` repetitions of every call (the median is reported) and ``n_batch`` poses of
    the batch IK."""

    repeat: int = 5
    n_batch: int = 10000

    def validate(self) -> None:
        """InputError for ``repeat`` outside [1, 1000] or ``n_batch`` outside [10, 10^6]."""
        for name, v, lo, hi in (("repeat", self.repeat, 1, 1000), ("n_batch", self.n_batch, 10, 1_000_000)):
            if not isinstance(v, int) or not lo <= v <= hi:
                raise InputError(f"{name}: {v!r} must be an integer in [{lo}, {hi}]")


@dataclass
class HotPathResult:
    """The timing rows of :func:`measure` (medians; ``unit`` per row) and the machine."""

    values: dict

    def summary(self) -> dict:
        """``timings`` (what, median_s, per call or pose, n_calls), ``unavailable``, ``repeat``, the machine and its load."""
        return self.values


def compute_hot_paths(robot: Robot, options: HotPathOptions, progress: bool = False) -> HotPathResult:
    """:func:`measure` at the options' sizes."""
    return HotPathResult(measure(robot, repeat=options.repeat, n_batch=options.n_batch))


def write_hot_paths(result: HotPathResult, out: OutputSet) -> None:
    """``report.md``: one row per hot path (median, unit, calls per run)."""
    s = result.values
    rows = ["| hot path | median | unit | calls per run |", "|---|---|---|---|"]
    for r in s["timings"]:
        rows.append(f"| {r['what']} | {1e6 * r['median_s']:.4g} | us/{r['per']} | {r['n_calls']} |")
    for r in s["unavailable"]:
        rows.append(f"| {r['what']} | not measured | | {r['reason']} |")
    lines = [
        "## Performance of the library's hot paths",
        "",
        f"Measured in this report run ({s['machine']}, Python {s['python']}, numpy {s['numpy']}, load average "
        f"{s['load_average'][0]:.2f} at the start), medians over {s['repeat']} repetitions of every call, in the report's "
        "process. The analysis/bench_*.py scripts measure the same paths at larger sizes for the README; these figures "
        "are the ones of this run and of this machine's load.",
        "",
        *rows,
        "",
    ]
    out.write("report.md", "\n".join(lines) + "\n")


HOT_PATHS = Study("performance.hot_paths", "Timings of the hot paths", HotPathOptions, compute_hot_paths, write_hot_paths)
