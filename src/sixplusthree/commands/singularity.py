"""``sixplusthree singularity``: closeness to the singularities of Sec. IV at a pose (``check``),
the set-two locus in beta space with its free box (``locus``, Fig. 7, eq. 39), and maps over the
workspace with the non-redundant contrast (``map``).

The studies are library code (:mod:`sixplusthree.singularity.study`); this module parses and
checks the options, preflights ``--out`` before computing, and lets the study write into the
staging directory of :class:`sixplusthree.io.OutputSet` (an error or Ctrl-C leaves nothing).
"""

from __future__ import annotations

import math

import numpy as np

from ..geometry import REFERENCE_POSITION, RobotGeometry
from ..io import dumps
from ..parameters import load_parameters
from .common import BUDGETS, add_params_argument, angles_deg, bounded_int, check_beta, run_study_command
from .common import position_mm as position_m

DEFAULT_POSITION_MM = tuple(float(v) for v in 1000.0 * REFERENCE_POSITION)


def register(sub) -> None:
    """Add the ``singularity check|locus|map`` parser and its flags to the sub-parsers ``sub`` (handler set as a default)."""
    p = sub.add_parser("singularity", help="singularity analysis (Sec. IV): check a pose, beta locus, workspace maps")
    ss = p.add_subparsers(dest="singularity_command", required=True, parser_class=type(p))

    c = ss.add_parser("check", help="closeness measures and the nearest singularity at one pose")
    add_params_argument(c)
    c.add_argument("--position-mm", nargs=3, type=float, metavar=("X", "Y", "Z"), default=list(DEFAULT_POSITION_MM),
                   help="platform position p (mm), default 0 0 350")
    c.add_argument("--rpy-deg", nargs=3, type=float, metavar=("R", "P", "Y"), default=[0.0, 0.0, 0.0],
                   help="roll pitch yaw (deg), Q = Rz(Y) Ry(P) Rx(R) as pin.rpy.rpyToMatrix; default 0 0 0")
    c.add_argument("--beta-deg", nargs=3, type=float, metavar=("B1", "B2", "B3"), default=None,
                   help="redundant angles beta_i (deg); default: the parameter set's")
    c.add_argument("--tolerance", type=float, default=None,
                   help="singular when the smallest measure is below this (default 1e-6)")
    c.add_argument("--json", action="store_true", help="print JSON")
    c.set_defaults(handler=run_check)

    lo = ss.add_parser("locus", help="set-two locus in beta space (Fig. 7) and its largest free box")
    add_params_argument(lo)
    lo.add_argument("--out", required=True, metavar="DIR", help="output directory")
    lo.add_argument("--grid", type=_budget_int("locus_grid"), default=61,
                    help=f"samples per beta axis for the grid/figure (default 61, {_budget_text('locus_grid')})")
    lo.add_argument("--box-samples", type=_budget_int("locus_box_samples"), default=181,
                    help="locus samples per axis for the symmetric-box search "
                    f"(default 181, {_budget_text('locus_box_samples')})")
    lo.add_argument("--box-cells", type=_budget_int("locus_box_cells"), default=60,
                    help="cells per axis for the general largest-box search (default 60, 0 to skip, else at least 6; "
                    f"{_budget_text('locus_box_cells')})")
    lo.add_argument("--poses", type=_budget_int("locus_poses"), default=5,
                    help=f"platform poses for the pose-independence check (default 5, {_budget_text('locus_poses')})")
    _progress_args(lo)
    lo.set_defaults(handler=run_locus)

    m = ss.add_parser("map", help="closeness maps over translational layers and orientations")
    add_params_argument(m)
    m.add_argument("--out", required=True, metavar="DIR", help="output directory")
    m.add_argument("--beta-deg", nargs="+", type=float, default=[90.0, 97.0],
                   help="beta values (deg), each held on all three legs (default 90 97)")
    m.add_argument("--xy-mm", nargs=3, type=float, metavar=("MIN", "MAX", "STEP"), default=[-400.0, 400.0, 50.0],
                   help="x and y grid of the translational layers (mm), default -400 400 50")
    m.add_argument("--heights-mm", nargs="+", type=float, default=[100.0, 200.0, 350.0, 500.0],
                   help="heights h of the layers (mm), default 100 200 350 500")
    m.add_argument("--position-mm", nargs=3, type=float, metavar=("X", "Y", "Z"), default=list(DEFAULT_POSITION_MM),
                   help="platform position for the orientational map (mm), default 0 0 350")
    m.add_argument("--azimuth-step-deg", type=float, default=30.0, help="tilt-axis azimuth step (deg), default 30")
    m.add_argument("--tilt-step-deg", type=float, default=10.0, help="tilt step (deg), default 10")
    m.add_argument("--max-tilt-deg", type=float, default=150.0, help="largest tilt (deg), default 150")
    m.add_argument("--torsion-step-deg", type=float, default=30.0, help="torsion step over [-180, 180] deg, default 30")
    m.add_argument("--no-nonredundant", action="store_true", help="skip the non-redundant counterpart")
    m.add_argument("--tolerance", type=float, default=None, help="singular threshold (default 1e-6)")
    _progress_args(m)
    m.set_defaults(handler=run_map)


def _budget_int(budget: str):
    return bounded_int(*BUDGETS[budget])


def _budget_text(budget: str) -> str:
    lo, hi = BUDGETS[budget]
    return f"{lo} to {hi}"


def _progress_args(p) -> None:
    g = p.add_mutually_exclusive_group()
    g.add_argument("--progress", dest="progress", action="store_true", default=None, help="show progress bars")
    g.add_argument("--no-progress", dest="progress", action="store_false", help="no progress bars")


# --------------------------------------------------------------------------- check
def check_result(params_arg, position_mm, rpy_deg, beta_deg=None, tolerance=None) -> dict:
    """The JSON of ``singularity check`` (SI: the pose echoed in m and rad). Every option is
    checked (commands.common) before anything is computed."""
    import pinocchio as pin

    from ..singularity.measures import DEFAULT_TOLERANCE, check_pose
    from ..singularity.study import check_tolerance

    params = load_parameters(params_arg)
    pos = position_m("--position-mm", position_mm)
    rpy = angles_deg("--rpy-deg", rpy_deg)
    # the pose of the set: within its beta_limits and, with a gripper, beta_2 held (as ik and view)
    beta = (np.array(params.redundancy.beta) if beta_deg is None
            else check_beta(params, angles_deg("--beta-deg", beta_deg)))
    tol = check_tolerance(DEFAULT_TOLERANCE if tolerance is None else tolerance)
    geom = RobotGeometry.from_parameters(params)
    Q = np.asarray(pin.rpy.rpyToMatrix(float(rpy[0]), float(rpy[1]), float(rpy[2])))
    res = check_pose(geom, pos, Q, beta, tolerance=tol)
    res.update({
        "params": params.name,
        "position_m": pos.tolist(),
        "rpy_rad": np.asarray(rpy).tolist(),
        "beta_rad": np.asarray(beta).tolist(),
    })
    return res


def run_check(args) -> int:
    """``sixplusthree singularity check``: print the closeness measures and the nearest singularity of
    one pose (Sec. IV), or JSON; returns 0."""
    res = check_result(args.params, args.position_mm, args.rpy_deg, args.beta_deg, args.tolerance)
    if args.json:
        print(dumps(res))
        return 0
    state = "SINGULAR" if res["singular"] else "not singular"
    print(f"{state} (tolerance {res['tolerance']:g}); nearest: {res['nearest']} = {res['minimum']:.6g}")
    print(f"  {res['nearest_description']}")
    for k, v in res["measures"].items():
        print(f"  {k:24s} {v:.6f}")
    return 0


# --------------------------------------------------------------------------- locus
def run_locus(args) -> int:
    """``sixplusthree singularity locus``: run the beta locus study and print the largest symmetric
    free box (deg); returns 0."""
    from ..singularity.study import LOCUS, LocusOptions

    # the study's check first (argparse has checked the ranges: the rule for --box-cells 1..5)
    options = LocusOptions(args.grid, args.box_samples, args.box_cells, args.poses)
    s = run_study_command(args, LOCUS, options)
    lo, hi = (math.degrees(v) for v in s["free_box_rad"])
    print(f"largest symmetric free box: ({lo:.6f}, {hi:.6f}) deg per axis (open); touching: {len(s['touching'])} groups; "
          f"written to {args.out}")
    return 0


# --------------------------------------------------------------------------- map
def map_options(args):
    """The :class:`~sixplusthree.singularity.study.MapOptions` of the flags (mm and deg as given)."""
    from ..singularity.measures import DEFAULT_TOLERANCE
    from ..singularity.study import MapOptions

    return MapOptions(
        beta_deg=tuple(args.beta_deg), xy_mm=tuple(args.xy_mm), heights_mm=tuple(args.heights_mm),
        position_mm=tuple(args.position_mm), azimuth_step_deg=args.azimuth_step_deg,
        tilt_step_deg=args.tilt_step_deg, max_tilt_deg=args.max_tilt_deg, torsion_step_deg=args.torsion_step_deg,
        nonredundant=not args.no_nonredundant, tolerance=DEFAULT_TOLERANCE if args.tolerance is None else args.tolerance,
    )


def run_map(args) -> int:
    """``sixplusthree singularity map``: validate the map options against the parameter set, run the
    workspace maps study and print each map's reachable points and minimum measure; returns 0."""
    from ..singularity.study import MAPS

    params = load_parameters(args.params)
    options = map_options(args)
    options.validate(params)  # grids, budgets, betas within the set's limits, distinct file names
    s = run_study_command(args, MAPS, options)
    for name, m in s["maps"].items():
        mn = m["minimum"]
        txt = "no reachable point" if mn is None else f"min measure {mn['measure']:.4f} ({mn['type']})"
        print(f"{name:28s} {m['n_reachable']}/{m['n_points']} reachable, {txt}, {m['n_singular']} singular")
    if "nonredundant" in s:
        nrs = s["nonredundant"]
        print(f"non-redundant counterpart: {nrs.get('singular_fraction_sign_change', 0):.3f} of the orientations next to "
              f"a det J sign change, {nrs.get('opposite_sign_fraction', 0):.3f} with the opposite sign")
    print(f"written to {args.out}")
    return 0
