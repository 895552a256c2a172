"""The dynamics tables of both parameter sets and both mountings (the ``dynamics table`` study
at a chosen resolution), and the figures of the README's "Dynamics" section.

Run: .venv/bin/python analysis/dynamics_tables.py [--out out/dynamics] [--step-mm 20] [--orient-step-deg 5]
     [--leg-step-deg 5] [--docs]   (--docs copies the prototype's upright figures to docs/img/)

Each case runs in its own process (two at a time: both cores).
"""

from __future__ import annotations

import argparse
import json
import shutil
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

CASES = [("prototype", "upright"), ("prototype", "inverted"), ("paper_workspace", "upright")]


def run(case, out: str, step_mm: float, ostep: float, lstep: float) -> dict:
    from sixplusthree.dynamics.study import TABLE, TableOptions
    from sixplusthree.model.loading import load_robot
    from sixplusthree.study import run_study

    name, mounting = case
    opts = TableOptions(step_m=step_mm * 1e-3, orient_step_deg=ostep, leg_step_deg=lstep, mounting=mounting)
    opts.validate()
    target = Path(out) / f"{name}_{mounting}"
    target.parent.mkdir(parents=True, exist_ok=True)
    return run_study(TABLE, load_robot(name), opts, target)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out/dynamics")
    ap.add_argument("--step-mm", type=float, default=20.0)
    ap.add_argument("--orient-step-deg", type=float, default=5.0)
    ap.add_argument("--leg-step-deg", type=float, default=5.0)
    ap.add_argument("--docs", action="store_true")
    args = ap.parse_args()
    with ProcessPoolExecutor(2) as ex:
        futs = {c: ex.submit(run, c, args.out, args.step_mm, args.orient_step_deg, args.leg_step_deg) for c in CASES}
        res = {f"{c[0]}_{c[1]}": f.result() for c, f in futs.items()}
    keys = ("reference_perceived_mass_kg", "perceived_mass_kg", "peak_static_torque_nm", "rms_static_torque_nm",
            "worst_leg_model_mass_rel_error", "reference_max_acceleration_continuous_torque_si",
            "reference_max_acceleration_peak_torque_si", "n_poses_translational", "n_poses_orientational")
    print(json.dumps({k: {kk: v[kk] for kk in keys} for k, v in res.items()}, indent=1))
    if args.docs:
        src = Path(args.out) / "prototype_upright"
        for f in sorted(src.glob("fig*.png")):
            shutil.copy(f, Path("docs/img") / f"dynamics_{f.name}")


if __name__ == "__main__":
    main()
