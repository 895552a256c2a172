"""Full-resolution workspace studies (paper Section VII) for the README: every variant
(with and without collisions, alpha = 180 deg, redundancy used, counterpart,
the prototype's full collision model), each written by the library's study writers.

    .venv/bin/python analysis/workspace_full.py --out out/ws_full [--only NAME ...] [--jobs 2]

Each study goes to OUT/NAME (report.md, summary.json, figures, rays.csv); OUT/timings.json
records the wall time and the machine load (os.getloadavg) of each.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import time
from pathlib import Path

import numpy as np

from sixplusthree.io import json_bytes, write_atomic
from sixplusthree.model.loading import load_robot
from sixplusthree.parameters import load_parameters
from sixplusthree.study import run_study
from sixplusthree.workspace.orientational import OrientationalOptions
from sixplusthree.workspace.study import COUNTERPART, ORIENTATIONAL, TRANSLATIONAL
from sixplusthree.workspace.translational import TranslationalOptions


def alpha180():
    p = load_parameters("paper_workspace", warn=False)
    return dataclasses.replace(p, name="paper_workspace_alpha180", geometry=dataclasses.replace(p.geometry, alpha=float(np.pi)))


def variant(name: str, **limits):
    p = load_parameters("paper_workspace", warn=False)
    return dataclasses.replace(p, name=f"paper_workspace_{name}", limits=dataclasses.replace(p.limits, **limits))


VARIANTS = {
    "alpha180": alpha180,
    "sph180": lambda: variant("sph180", spherical_range=float(np.pi)),  # no spherical-joint limit
    "sph165": lambda: variant("sph165", spherical_range=float(np.radians(165.0))),
    "margin0": lambda: variant("margin0", safety_distance=0.0),  # links may touch
}


def studies(jobs: int):
    T, O = TranslationalOptions, OrientationalOptions
    return {
        # resolutions chosen to finish on a loaded 2-core machine (see README); the command runs
        # any of them at the paper's 1 mm / 1 deg
        "ori_paper": ("paper_workspace", "o", O(step_deg=2.0, jobs=jobs)),
        "ori_nocoll": ("paper_workspace", "o", O(step_deg=2.0, ignore_collisions=True, jobs=jobs)),
        "ori_counterpart": ("paper_workspace", "o", O(step_deg=2.0, counterpart=True, jobs=jobs)),
        "tra_paper": ("paper_workspace", "t", T(step_m=0.005, step_deg=2.0, jobs=jobs)),
        "tra_nocoll": ("paper_workspace", "t", T(step_m=0.002, step_deg=1.0, ignore_collisions=True, jobs=jobs)),
        "tra_alpha180": ("alpha180", "t", T(step_m=0.005, step_deg=2.0, jobs=jobs)),
        "tra_alpha180_nocoll": ("alpha180", "t", T(step_m=0.002, step_deg=1.0, ignore_collisions=True, jobs=jobs)),
        "ori_optbeta": ("paper_workspace", "o", O(step_deg=5.0, optimise_beta=True, jobs=jobs)),
        "tra_optbeta": ("paper_workspace", "t", T(step_m=0.01, step_deg=5.0, optimise_beta=True, jobs=jobs)),
        "ori_optbeta_nocoll": ("paper_workspace", "o", O(step_deg=5.0, optimise_beta=True, ignore_collisions=True, jobs=jobs)),
        "tra_optbeta_nocoll": ("paper_workspace", "t", T(step_m=0.01, step_deg=5.0, optimise_beta=True, ignore_collisions=True, jobs=jobs)),
        "ori_fixed5": ("paper_workspace", "o", O(step_deg=5.0, jobs=jobs)),
        "tra_fixed10": ("paper_workspace", "t", T(step_m=0.01, step_deg=5.0, jobs=jobs)),
        "ori_fixed5_nocoll": ("paper_workspace", "o", O(step_deg=5.0, ignore_collisions=True, jobs=jobs)),
        "tra_fixed10_nocoll": ("paper_workspace", "t", T(step_m=0.01, step_deg=5.0, ignore_collisions=True, jobs=jobs)),
        # the paper's resolution (1 deg; 1 mm and 1 deg), for the wall-time goals
        "ori_1deg": ("paper_workspace", "o", O(step_deg=1.0, jobs=jobs)),
        "ori_nocoll_1deg": ("paper_workspace", "o", O(step_deg=1.0, ignore_collisions=True, jobs=jobs)),
        "tra_1mm": ("paper_workspace", "t", T(step_m=0.001, step_deg=1.0, jobs=jobs)),
        "tra_nocoll_1mm": ("paper_workspace", "t", T(step_m=0.001, step_deg=1.0, ignore_collisions=True, jobs=jobs)),
        "ori_sph180": ("sph180", "o", O(step_deg=5.0, jobs=jobs)),
        "ori_sph165": ("sph165", "o", O(step_deg=5.0, jobs=jobs)),
        "ori_margin0": ("margin0", "o", O(step_deg=5.0, jobs=jobs)),
        "tra_sph180": ("sph180", "t", T(step_m=0.01, step_deg=5.0, jobs=jobs)),
        "tra_margin0": ("margin0", "t", T(step_m=0.01, step_deg=5.0, jobs=jobs)),
        "ori_proto_paper": ("prototype", "o", O(step_deg=5.0, jobs=jobs)),
        "ori_proto_full": ("prototype", "o", O(step_deg=5.0, collision_model="full", jobs=jobs)),
        "tra_proto_paper": ("prototype", "t", T(step_m=0.01, step_deg=5.0, jobs=jobs)),
        "tra_proto_full": ("prototype", "t", T(step_m=0.01, step_deg=5.0, collision_model="full", jobs=jobs)),
    }


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", required=True)
    ap.add_argument("--only", nargs="*", default=None)
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()
    root = Path(args.out)
    root.mkdir(parents=True, exist_ok=True)
    log_path = root / "timings.json"
    log = json.loads(log_path.read_text()) if log_path.exists() else {}
    robots = {}
    for name, (pset, kind, opts) in studies(args.jobs).items():
        if args.only and name not in args.only:
            continue
        if pset not in robots:
            robots[pset] = load_robot(VARIANTS[pset]() if pset in VARIANTS else pset)
        load0 = os.getloadavg()
        t0 = time.perf_counter()
        study = TRANSLATIONAL if kind == "t" else COUNTERPART if opts.counterpart else ORIENTATIONAL
        s = run_study(study, robots[pset], opts, root / name, progress=True)
        dt = time.perf_counter() - t0
        log[name] = {"wall_s": dt, "load_before": load0, "load_after": os.getloadavg(), "evaluations": s["evaluations"]}
        write_atomic(log_path, json_bytes(log))
        keys = ("h_max_m", "volume_m3", "torsion_span_rad", "zero_torsion_max_tilt_rad", "zero_torsion_min_tilt_rad")
        print(name, f"{dt:.1f} s", {k: s[k] for k in keys if k in s}, flush=True)


if __name__ == "__main__":
    main()
