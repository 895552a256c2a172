"""Fig. 7 and eq. (39) at full resolution: the set-two singularity locus in (beta_1, beta_2,
beta_3) space, the largest symmetric singularity-free box (90 - a, 90 + a)^3 deg with where it
touches the locus, the largest free box of grid cells (also on the torus, wrapping at pi), the
check that the locus does not depend on the platform pose, and the design condition (35)
(set one) for both parameter sets.

Run: .venv/bin/python analysis/fig7_beta_locus.py [--out DIR] [--grid 121] [--box-samples 721]
     [--box-cells 90] [--torus-cells 60]
Writes DIR/locus.png, locus_slices.png, locus_points.csv, locus_grid.npz, summary.json (as
``sixplusthree singularity locus``, with report.md) plus DIR/set_one.json, and prints the numbers.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from sixplusthree.geometry import RobotGeometry
from sixplusthree.io import OutputSet, json_bytes
from sixplusthree.model.loading import load_robot
from sixplusthree.parameters import load_parameters
from sixplusthree.singularity.locus import largest_free_box_grid
from sixplusthree.singularity.set_one import design_condition
from sixplusthree.singularity.study import LOCUS, LocusOptions


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(Path(tempfile.gettempdir()) / "sixplusthree-analysis" / "fig7_beta_locus"))
    ap.add_argument("--grid", type=int, default=121, help="samples per axis of the grid and the figure")
    ap.add_argument("--box-samples", type=int, default=721, help="locus samples per axis for the symmetric box")
    ap.add_argument("--box-cells", type=int, default=90, help="cells per axis, general box in [0, pi]^3")
    ap.add_argument("--torus-cells", type=int, default=60, help="cells per axis, general box on the torus (0: skip)")
    ap.add_argument("--poses", type=int, default=10)
    args = ap.parse_args()
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    options = LocusOptions(args.grid, args.box_samples, args.box_cells, args.poses)

    with OutputSet.directory(out, kind=LOCUS.name) as o:
        t0 = time.perf_counter()
        result = LOCUS.compute(load_robot("prototype"), options, True)
        s = result.summary()
        LOCUS.write(result, o)
        t1 = time.perf_counter()
        lo, hi = np.degrees(s["free_box_rad"])
        print(f"largest symmetric free box: ({lo:.9f}, {hi:.9f}) deg, half-width {np.degrees(s['free_box_half_width_rad']):.9f} deg "
              f"(grid {np.degrees(s['free_box_half_width_grid_rad']):.6f}), {args.box_samples} samples per axis, {t1 - t0:.1f} s")
        ic = s["inside_check"]
        print(f"  inside check ({ic['grid_per_axis']}^3 grid, box {ic['box_deg']} deg): min measure "
              f"{ic['min_measure']:.3e}, sign constant: {ic['sign_constant']}")
        for t in s["touching"]:
            print(f"  touches: {t['description']} ({t['n_samples']} samples)")
        print(f"largest free box of {s['largest_grid_box_cell_deg']:g}-deg cells in [0, pi]^3: "
              f"{s['largest_grid_box_deg']} deg, {len(s['largest_grid_box_ties_deg'])} tie(s)")
        extra = {}
        if args.torus_cells:
            tg = largest_free_box_grid(args.torus_cells, periodic=True,
                                       progress=lambda it: tqdm(it, desc="largest box on the torus", leave=False))
            print(f"largest free box of {tg.cell_deg:g}-deg cells on the torus: {tg.bounds_deg.tolist()} deg, "
                  f"{len(tg.ties)} tie(s): {[t.tolist() for t in tg.ties]}")
            extra["torus_box"] = {"cell_deg": tg.cell_deg, "bounds_deg": tg.bounds_deg.tolist(),
                                  "ties_deg": [t.tolist() for t in tg.ties], "volume_deg3": tg.volume_deg3}
        print(f"pose independence: {json.dumps(s['pose_independence'])}")
        set_one = {}
        for name in ("prototype", "paper_workspace"):
            dc = design_condition(RobotGeometry.from_parameters(load_parameters(name)))
            set_one[name] = dc
            print(f"eq. (35), {name}: l4* = {1000 * dc['l4_bound_m']:.9f} mm (bisection "
                  f"{1000 * dc['l4_bound_bisection_m']:.9f} mm) vs 3/4 R_p = {1000 * dc['paper_bound_m']:.3f} mm; "
                  f"l4 = {1000 * dc['l4_m']:.1f} mm, satisfied: {dc['satisfied']}")
        o.write("set_one.json", json_bytes({"design_condition_eq35": set_one, **extra}))
        o.write("summary.json", json_bytes(s))  # last: its presence marks a complete run
    print(f"written to {out}")


if __name__ == "__main__":
    main()
