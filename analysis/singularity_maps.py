"""Closeness to the singularities over the workspace at full resolution, both parameter sets:
translational layers (Q = I, 10 mm grid, h = 50 ... 600 mm), the orientational workspace at
p = (0, 0, 350) mm (tilt-and-torsion, 5 deg azimuth and tilt, 10 deg torsion), beta = 90 and
97 deg, the default IK branch; and the non-redundant counterpart 3-[R(RR-RRR)S] (our reading,
singularity/nonredundant.py) on the same orientations.

Run: .venv/bin/python analysis/singularity_maps.py [--out DIR] [--xy-step-mm 10] [--tilt-step-deg 5]
     [--azimuth-step-deg 5] [--torsion-step-deg 10] [--params prototype paper_workspace]
Writes, per parameter set, the files of ``sixplusthree singularity map`` (with report.md) under DIR/<set>/ and
prints the summary numbers.
"""

from __future__ import annotations

import argparse
import math
import tempfile
import time
from pathlib import Path

from sixplusthree.model.loading import load_robot
from sixplusthree.singularity.study import MAPS, MapOptions
from sixplusthree.study import run_study


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(Path(tempfile.gettempdir()) / "sixplusthree-analysis" / "singularity_maps"))
    ap.add_argument("--params", nargs="+", default=["prototype", "paper_workspace"])
    ap.add_argument("--xy-step-mm", type=float, default=10.0)
    ap.add_argument("--heights-mm", nargs="+", type=float, default=[50.0 * k for k in range(1, 13)])
    ap.add_argument("--tilt-step-deg", type=float, default=5.0)
    ap.add_argument("--azimuth-step-deg", type=float, default=5.0)
    ap.add_argument("--torsion-step-deg", type=float, default=10.0)
    ap.add_argument("--max-tilt-deg", type=float, default=150.0)
    args = ap.parse_args()
    options = MapOptions(beta_deg=(90.0, 97.0), xy_mm=(-400.0, 400.0, args.xy_step_mm), heights_mm=tuple(args.heights_mm),
                         position_mm=(0.0, 0.0, 350.0), azimuth_step_deg=args.azimuth_step_deg,
                         tilt_step_deg=args.tilt_step_deg, max_tilt_deg=args.max_tilt_deg,
                         torsion_step_deg=args.torsion_step_deg, nonredundant=True)
    options.validate()
    Path(args.out).mkdir(parents=True, exist_ok=True)
    for name in args.params:
        t0 = time.perf_counter()
        s = run_study(MAPS, load_robot(name), options, Path(args.out) / name, progress=True)
        print(f"== {name} (computed and written in {time.perf_counter() - t0:.1f} s)")
        for key, m in s["maps"].items():
            mn = m["minimum"]
            near = ", ".join(f"{k} {v}" for k, v in m["nearest_counts"].items() if v)
            print(f"  {key:22s} reachable {m['n_reachable']}/{m['n_points']}; min measure {mn['measure']:.4f} "
                  f"({mn['type']} at {mn['at']}); set one {m['measures']['platform.set_one']['min']:.4f}, "
                  f"set two {m['measures']['platform.set_two']['min']:.4f}, det J {m['measures']['platform.det_J']['min']:.4f} "
                  f"(constant: {m['platform_measures_constant']}); singular points {m['n_singular']}; nearest: {near}")
        nr = s["nonredundant"]
        ft = nr["first_singular_tilt_at_reference_torsion"]
        print(f"  non-redundant: det J_nr at Q = I {nr.get('measure_at_identity'):.2e} (singular: {nr.get('singular_at_identity')}); "
              f"opposite sign to the reference (torsion {math.degrees(nr['reference']['torsion_rad']):.0f} deg) {nr['opposite_sign_fraction']:.3f}; "
              f"next to a sign change {nr['singular_fraction_sign_change']:.3f}; |measure| < 0.01: "
              f"{nr['below_threshold_fraction']['0.01']:.3f}; first singular tilt at the reference torsion "
              f"{math.degrees(ft['min_rad']):.1f} ... {math.degrees(ft['max_rad']):.1f} deg; redundant det J (beta 90) min {nr['redundant_beta90_det_J_min']:.4f}")
    print(f"written to {args.out}")


if __name__ == "__main__":
    main()
