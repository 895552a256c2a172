"""Benchmark of the 2 kHz controller cycle (Algorithm 1) and of one simulator step.

One controller cycle = what a real-time controller runs every 0.5 ms: nine encoder counts to
angles, velocity filters, forward kinematics (FastForward, warm start), the virtual walls, beta
to 90 deg, the inverse kinematics (FastInverse), the switch and the torque law of eq. (44) for
the three legs (the paper's leg model, 3 LegModel.evaluate). It is timed on recorded encoder
counts of the interaction scenario, in user-guidance mode (the most expensive branch), over
20,000 cycles; also the position-control cycle (eq. 43) and the parts of the cycle.

One simulator step = PinocchioPlant.step (RK4: 4 evaluations of the exact actuated model and
4 closed-form assemblies), timed in closed loop under the position controller. The real-time factor is dt / (step time).

Usage: ``.venv/bin/python analysis/bench_control.py [--params prototype] [--cycles 20000] [--baseline REV]``.
Prints a table and a JSON line; nothing is asserted. ``--baseline REV`` runs the same benchmark
with the library of git revision REV (unpacked as ``bench_workspace.baseline_source`` does) in a
fresh interpreter after this one, and prints its figures and the ratios beside these.
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np


def _stats(us: np.ndarray) -> dict:
    return {"median_us": float(np.median(us)), "p99_us": float(np.percentile(us, 99)), "n": int(len(us))}


def _time_calls(fn, inputs, clock=time.perf_counter_ns) -> np.ndarray:
    """The time (us, by ``clock``) of each call fn(x), x in inputs (fetched outside the timing)."""
    ts = np.empty(len(inputs))
    for k, x in enumerate(inputs):
        t0 = clock()
        fn(x)
        ts[k] = (clock() - t0) * 1e-3
    return ts


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--params", default="prototype")
    ap.add_argument("--cycles", type=int, default=20000)
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--baseline", default=None, help="git revision to time against (same run, fresh interpreter)")
    ap.add_argument("--json", default=None)
    args = ap.parse_args()

    from sixplusthree.control.controllers import CollaborativeController, ControllerOptions, PositionController
    from sixplusthree.control.scenarios import ScenarioOptions, run_scenario
    from sixplusthree.control.switch import SwitchThresholds
    from sixplusthree.control.trajectory import Waypoint, sample
    from sixplusthree.geometry import REFERENCE_POSITION
    from sixplusthree.model.configuration import configuration_from_pose
    from sixplusthree.model.loading import load_robot
    from sixplusthree.simulation.encoder import counts_from_angle
    from sixplusthree.simulation.plant import PinocchioPlant

    robot = load_robot(args.params)
    dt = 5e-4
    perf = time.perf_counter_ns

    # recorded motion: the interaction scenario's motor angles (x oscillation), as encoder counts
    rec = run_scenario(robot, "interaction", ScenarioOptions(duration_s=2.0, animation=False))
    counts = counts_from_angle(rec.theta)
    n_rec = len(counts)

    # collaborative cycle, forced into user guidance (thresholds 0): FK, walls, beta, IK, torques
    from sixplusthree.control.walls import VirtualWalls

    opts = ControllerOptions(thresholds=SwitchThresholds(position_error_rad=-1.0, velocity_rad_s=-1.0),
                             walls=VirtualWalls(x=(-0.3, 0.3), roll=(-1.0, 1.0)))
    def collaborative() -> CollaborativeController:  # each timing from the same start
        ctrl = CollaborativeController(robot, dt, REFERENCE_POSITION, np.eye(3), opts)
        ctrl.reset(counts[0])
        return ctrl

    cycle_counts = [counts[k % n_rec] for k in range(args.cycles)]
    guidance = _stats(_time_calls(collaborative().cycle, cycle_counts))
    # the same cycles timed by this thread's CPU clock: a wait for the core (the p99 of the wall
    # clock on a loaded machine) is not in it; each reading costs about a microsecond more
    guidance_cpu = _stats(_time_calls(collaborative().cycle, cycle_counts, time.thread_time_ns))

    # position-control cycle (eq. 43) along a trajectory
    p0 = REFERENCE_POSITION
    b = np.array(robot.params.redundancy.beta)
    ref = sample(robot, [Waypoint(p0, np.eye(3), beta=b), Waypoint(p0 + [0.05, 0, 0], np.eye(3), beta=b, duration=2.0)], dt)
    pc = PositionController(robot, ref)
    pc.reset(counts_from_angle(ref.theta[0]))
    ref_counts = counts_from_angle(ref.theta)
    position = _stats(_time_calls(pc.cycle, [ref_counts[k % len(ref_counts)] for k in range(args.cycles)]))

    # parts of the cycle
    from sixplusthree.dynamics.leg import LegModel
    from sixplusthree.kinematics.forward_fast import FastForward
    from sixplusthree.kinematics.inverse_fast import FastInverse

    fk, ik, lm = FastForward(robot.geometry), FastInverse(robot.geometry), LegModel(robot)
    th = rec.theta[n_rec // 2]
    p_prev, Q_prev = rec.position[n_rec // 2 - 1], rec.rotation[n_rec // 2 - 1]  # warm start: the previous period
    p, Q, beta = fk.solve(th, p_prev, Q_prev)
    parts = {}
    for name, fn in (("forward kinematics (FastForward, previous-period start)", lambda _: fk.solve(th, p_prev, Q_prev)),
                     ("inverse kinematics (FastInverse)", lambda _: ik.solve(p, Q, beta)),
                     ("leg model, one leg (LegModel.evaluate)", lambda _: lm.evaluate(0, th[:3]))):
        parts[name] = _stats(_time_calls(fn, [None] * 3000))

    # simulator step, in closed loop with the position controller along the 50 mm move; the
    # plant's reference route (the implementation before its compiled kernels) is the baseline
    def simulator_steps(route: str) -> dict:
        plant = PinocchioPlant(robot, dt=dt, route=route)
        plant.reset(configuration_from_pose(robot, ref.position[0], ref.rotation[0], ref.beta[0]))
        pc2 = PositionController(robot, ref)
        pc2.reset(plant.encoders())
        ts = np.empty(args.steps)
        for k in range(args.steps):
            tau = pc2.cycle(plant.encoders())
            t0 = perf()
            plant.step(tau)
            ts[k] = (perf() - t0) * 1e-3
        out = _stats(ts)
        out["real_time_factor"] = float(dt * 1e6 / out["median_us"])
        return out

    step = simulator_steps("fast")
    step_ref = simulator_steps("reference")

    load = os.getloadavg()
    print(f"{'what':58s} {'median us':>10s} {'p99 us':>10s}")
    print(f"{'collaborative cycle (Algorithm 1, guidance)':58s} {guidance['median_us']:10.1f} {guidance['p99_us']:10.1f}")
    print(f"{'  the same, CPU time of the thread':58s} {guidance_cpu['median_us']:10.1f} {guidance_cpu['p99_us']:10.1f}")
    print(f"{'position-control cycle (eq. 43)':58s} {position['median_us']:10.1f} {position['p99_us']:10.1f}")
    for k, v in parts.items():
        print(f"{'  ' + k:58s} {v['median_us']:10.1f} {v['p99_us']:10.1f}")
    print(f"{'simulator step (RK4, dt 0.5 ms)':58s} {step['median_us']:10.1f} {step['p99_us']:10.1f}")
    print(f"{'simulator step, reference route (baseline, same run)':58s} {step_ref['median_us']:10.1f} {step_ref['p99_us']:10.1f}")
    print(f"real-time factor of the simulator: {step['real_time_factor']:.3f} (1 = real time); "
          f"reference route {step_ref['real_time_factor']:.3f}")
    print(f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    res = {"params": args.params, "collaborative_cycle": guidance, "collaborative_cycle_cpu": guidance_cpu,
           "position_cycle": position,
           "parts": parts, "simulator_step": step, "simulator_step_reference_route": step_ref, "loadavg": load}
    if args.baseline:
        base = baseline_figures(args)
        res["baseline"] = dict(base, revision=args.baseline)
        res["loadavg_end"] = os.getloadavg()
        for key in ("collaborative_cycle", "position_cycle", "simulator_step"):
            b, n = base[key], res[key]
            print(f"{key:30s} baseline {args.baseline}: median {b['median_us']:.1f} us, p99 {b['p99_us']:.1f} us; "
                  f"baseline / this: {b['median_us'] / n['median_us']:.2f} (median)")
    print(json.dumps(res))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(res, f)


def baseline_figures(args) -> dict:
    """This script's figures with the library of revision ``args.baseline`` (PYTHONPATH of its
    unpacked sources, a fresh interpreter, the same sizes)."""
    import sys

    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    from bench_workspace import baseline_script_figures

    return baseline_script_figures(args.baseline, __file__, ["--params", args.params, "--cycles", str(args.cycles), "--steps", str(args.steps)])


if __name__ == "__main__":
    main()
