"""Held-out accuracy of the kinematic calibration: 20, 40 and 80 planned and random poses,
positions-only and full (position and orientation) measurements, and the time to identify.

One simulated built robot (the prototype with a random per-leg perturbation of a careful build:
+-1 mm, +-0.5 deg, +-2 deg encoder zeros, perturbation seed 0), a tracker setup, measurement noise
0.02 mm per axis and 0.005 deg per axis, encoders quantised at 16384 counts per turn. Each
calibrated set is evaluated on 80 held-out poses of the same truth (another seed), noise-free and
not quantised, so the error is the calibrated model's own (the true set scores 0 there).

Run: nice -n 10 .venv/bin/python analysis/calibration_study.py [--sizes 20 40 80]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from sixplusthree.calibration import measurements as M
from sixplusthree.calibration import model as MO
from sixplusthree.calibration import poses, sets
from sixplusthree.calibration.evaluate import evaluate
from sixplusthree.calibration.identify import IdentifyOptions, compute
from sixplusthree.geometry import RobotGeometry
from sixplusthree.model.loading import load_robot


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[20, 40, 80])
    ap.add_argument("--held-out", type=int, default=80)
    args = ap.parse_args()
    robot = load_robot("prototype")
    params = robot.params
    lims = params.redundancy.beta_limits
    dev = MO.random_truth(np.random.default_rng(0))
    truth = RobotGeometry.from_parameters(sets.with_per_leg(params, dev))
    setup = M.simulated_setup(np.random.default_rng(1000))
    held_P = poses.random_feasible(robot, args.held_out, np.random.default_rng(99))
    held = M.simulate(truth, setup, held_P.p, held_P.Q, held_P.beta, 0, np.random.default_rng(0), 0.0, 0.0)
    nominal = evaluate(RobotGeometry.from_parameters(params), held, beta_limits=lims).summary()
    print(f"load average at start: {os.getloadavg()[0]:.2f}")
    print(f"nominal set on the held-out poses: position RMS {nominal['position_error_rms_m'] * 1e3:.3f} mm, "
          f"orientation RMS {np.degrees(nominal['orientation_error_rms_rad']):.3f} deg\n")
    print("| poses | selection | measured | O1 | condition number | held-out position RMS (mm) | max (mm) "
          "| orientation RMS (deg) | identify (s) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for n in args.sizes:
        for orient in (False, True):
            pl = poses.plan(robot, n, np.random.default_rng(n), orientation=orient)
            for kind, P, o1, cond in (("planned", pl.planned, pl.o1_planned, pl.cond_planned),
                                      ("random", pl.random, pl.o1_random, pl.cond_random)):
                meas = M.simulate(truth, setup, P.p, P.Q, P.beta, params.motor.encoder_counts,
                                  np.random.default_rng(n + 7), 2e-5, np.deg2rad(0.005), orientation=orient)
                t0 = time.perf_counter()
                res = compute(robot, IdentifyOptions(meas))
                dt = time.perf_counter() - t0
                ev = evaluate(RobotGeometry.from_parameters(sets.with_per_leg(params, res.deviation)), held,
                              beta_limits=lims).summary()
                print(f"| {n} | {kind} | {'pose' if orient else 'position'} | {o1:.3f} | {cond:.0f} | "
                      f"{ev['position_error_rms_m'] * 1e3:.4f} | {ev['position_error_max_m'] * 1e3:.4f} | "
                      f"{np.degrees(ev['orientation_error_rms_rad']):.4f} | {dt:.1f} |", flush=True)
    print(f"\nload average at end: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
