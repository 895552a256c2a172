"""The platform's collision bodies and the orientational workspace (paper Sections VII-B, IX).

1. The orientational study of ``paper_workspace`` at the reference position with each platform
   model of ``limits.platform_body`` (none, spokes, triangle) and spokes with a plate under the
   platform: torsion span at zero tilt and the zero-torsion tilts (paper: about 220 deg, more
   than 135 deg best direction, much larger than 90 deg worst direction).
2. The prototype's rotations about the base axes x, y, z at the reference position (Sec. IX:
   "+-90 deg about each of the Cartesian axes"), without collisions, with the URDF's cylinders
   and with the full collision model.

Run (about 30 s per study at 1 deg on one core):

    nice -n 10 .venv/bin/python analysis/platform_models.py [--step-deg 1] [--only none spokes ...]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

from sixplusthree.model.loading import load_robot
from sixplusthree.parameters import load_parameters, resolve_path
from sixplusthree.workspace import orientational as ori
from sixplusthree.workspace.axis_rotations import AxisRotationOptions, largest_axis_rotations

PLATE = {"radius": 0.08, "thickness": 0.006}  # an example plate: 80 mm radius, 6 mm thick
MODELS = {"none": ("none", None), "spokes": ("spokes", None), "triangle": ("triangle", None),
          "spokes_plate": ("spokes", PLATE)}


def variant(directory: Path, base: str, body: str, plate: dict | None):
    """The parameter set ``base`` with the platform model replaced, written as a YAML file (the
    URDF is expanded from the file)."""
    data = yaml.safe_load(resolve_path(base).read_text())
    data["limits"]["platform_body"] = body
    data["limits"]["platform_plate"] = plate
    data["name"] = f"{base}_{body}" + ("_plate" if plate else "")
    path = directory / f"{data['name']}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return load_parameters(path, warn=False)


def workspace_rows(step_deg: float, only: list[str] | None) -> None:
    print(f"paper_workspace, reference position, step {step_deg:g} deg")
    print("| platform model | collision pairs | torsion span | interval | zero-torsion tilt best / worst | wall time |")
    print("|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as d:
        for name, (body, plate) in MODELS.items():
            if only and name not in only:
                continue
            robot = load_robot(variant(Path(d), "paper_workspace", body, plate))
            t = time.perf_counter()
            s = ori.compute(robot, ori.OrientationalOptions(step_deg=step_deg, jobs=1)).summary()
            iv = np.degrees(s["torsion_interval_rad"])
            print(f"| {name} | {len(robot.collision_model.collisionPairs)} | {np.degrees(s['torsion_span_rad']):.0f} deg | "
                  f"[{iv[0]:.0f}, {iv[1]:.0f}] | {np.degrees(s['zero_torsion_max_tilt_rad']):.0f} / {np.degrees(s['zero_torsion_min_tilt_rad']):.0f} deg | "
                  f"{time.perf_counter() - t:.0f} s |", flush=True)


def rotation_rows(step_deg: float) -> None:
    robot = load_robot("prototype")
    print(f"\nprototype ({robot.params.limits.platform_body}), rotations about the base axes at the reference position, "
          f"beta {[round(b * 57.29578, 1) for b in robot.params.redundancy.beta]} deg, step {step_deg:g} deg")
    print("| collisions | about x | about y | about z | smallest of +-reach |")
    print("|---|---|---|---|---|")
    for label, kw in (("ignored", {"ignore_collisions": True}), ("URDF cylinders", {}),
                      ("full model", {"collision_model": "full"})):
        s = largest_axis_rotations(robot, AxisRotationOptions(step_deg=step_deg, **kw))
        cells = [f"{np.degrees(s[a]['min_rad']):.0f} .. {np.degrees(s[a]['max_rad']):.0f} ({s[a]['stopped_by'][0]}, {s[a]['stopped_by'][1]})"
                 for a in "xyz"]
        print(f"| {label} | " + " | ".join(cells) + f" | {np.degrees(s['smallest_symmetric_reach_rad']):.0f} deg |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--step-deg", type=float, default=1.0)
    ap.add_argument("--only", nargs="*", choices=sorted(MODELS), help="platform models of the workspace rows")
    ap.add_argument("--no-workspace", action="store_true", help="only the rotations about the axes")
    a = ap.parse_args()
    if not a.no_workspace:
        workspace_rows(a.step_deg, a.only)
    rotation_rows(a.step_deg)


if __name__ == "__main__":
    main()
