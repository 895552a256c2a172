"""Arguments and checks shared by the subcommands: one validation path for every command.

The checks themselves live in :mod:`sixplusthree.validation` (so that the library studies use
them too) and are re-exported here; this module adds the argparse-level helpers.

A command validates every option *before* it computes anything, with these functions, and
raises :class:`~sixplusthree.errors.InputError` (or :class:`~sixplusthree.errors.BudgetError`)
whose message names the flag, the value and what is allowed; the command line prints it as one
line with exit status 2.

* Numbers: :func:`finite` (NaN and infinity refused), :func:`in_range`, and the pose helpers
  :func:`position_mm` (-> m), :func:`angles_deg` (-> rad, bounded to a sane range),
  :func:`actuated_rad`. Flags like ``--position-mm -1e2 0 350`` parse because the parser of
  :mod:`sixplusthree.cli` reads every float literal as a number, not as an option.
* Sizes: argparse types :func:`bounded_int` / :func:`bounded_float` (``type=bounded_int(1, 1000)``)
  and :func:`check_budget` for products of sizes (frames); :func:`grid_count` for ``MIN MAX STEP``
  grids, :func:`grid_points` for their product, :func:`list_values` for ``nargs="+"`` lists. The budgets are in :data:`BUDGETS` and in docs/command-line.md
  ("Bad input and budgets").
* Redundant angles: :func:`beta_argument` (``--beta-deg`` of ik, fk, view, singularity: within
  the set's ``beta_limits``; with a gripper, beta_2 is held at ``gripper.beta_2``) and
  :func:`beta_keys` (file-name keys of beta values, refusing two values that format the same).
* Outputs: use :mod:`sixplusthree.io` (``OutputSet.directory(args.out)`` / ``OutputSet.files``
  / ``check_writable_file``) before computing.
"""

from __future__ import annotations

import math
import sys
from typing import TYPE_CHECKING

import numpy as np

from ..errors import InputError
from ..io import dumps as _io_dumps
from ..parameters import DEFAULT_SET
from ..validation import (  # noqa: F401  (re-exported: the commands import them from here)
    ACTUATED_LIMIT_RAD,
    ANGLE_LIMIT_DEG,
    BETA2_HOLD_TOLERANCE_RAD,
    BUDGETS,
    POSITION_LIMIT_MM,
    actuated_rad,
    angles_deg,
    beta_keys,
    bounded_float,
    bounded_int,
    check_beta,
    check_budget,
    finite,
    grid_count,
    grid_points,
    in_range,
    int_in_range,
    list_values,
    params_of,
    position_mm,
)

if TYPE_CHECKING:
    from ..model.loading import Robot


def add_params_argument(parser) -> None:
    """Add ``--params NAME|FILE`` (a parameter set's name or a YAML file; default the prototype set) to
    ``parser``."""
    parser.add_argument(
        "--params",
        default=DEFAULT_SET,
        metavar="NAME|FILE",
        help=f"parameter set name (prototype, paper_workspace) or a YAML file (default: {DEFAULT_SET})",
    )


def beta_argument(args, params_or_robot, flag: str = "--beta-deg", hold_beta2: bool = True) -> np.ndarray:
    """The redundant angles (3,) rad of ``args.beta_deg`` (deg), or the set's beta when the flag
    is absent; checked by :func:`check_beta`. The same check for ik, fk, view and singularity."""
    values = getattr(args, flag.lstrip("-").replace("-", "_"))
    p = params_of(params_or_robot)
    if values is None:
        return np.array(p.redundancy.beta, dtype=float)
    return check_beta(p, angles_deg(flag, values), flag, hold_beta2=hold_beta2)


def add_pose_arguments(p, beta_help: str) -> None:
    """``--position-mm``, ``--rpy-deg`` and one of ``--beta-deg`` / ``--gripper-mm``: the pose
    of ik and dynamics pose, read back by :func:`pose_arguments`."""
    p.add_argument("--position-mm", nargs=3, type=float, required=True, metavar=("X", "Y", "Z"),
                   help="position of the platform centre O' in the base frame (mm)")
    p.add_argument("--rpy-deg", nargs=3, type=float, default=[0.0, 0.0, 0.0], metavar=("R", "P", "Y"),
                   help="roll, pitch, yaw (deg), Q = Rz(yaw) Ry(pitch) Rx(roll) (default: 0 0 0)")
    red = p.add_mutually_exclusive_group()
    red.add_argument("--beta-deg", nargs=3, type=float, metavar=("B1", "B2", "B3"), help=beta_help)
    red.add_argument("--gripper-mm", nargs=2, type=float, metavar=("D1", "D3"),
                     help="finger openings delta_1, delta_3 (mm, eq. 40; sets with a gripper only)")


def redundancy_argument(args, params) -> np.ndarray:
    """beta (3,) rad of ``--beta-deg`` or ``--gripper-mm`` (whichever was given), else the set's
    beta: the redundancy of ik, dynamics pose and view, checked by
    :func:`sixplusthree.kinematics.redundancy.resolve_beta`."""
    from ..kinematics.redundancy import resolve_beta

    if args.beta_deg is not None:
        return resolve_beta(params, "fixed", beta=beta_argument(args, params))
    if getattr(args, "gripper_mm", None) is not None:
        if params.gripper is None:
            raise InputError(f"--gripper-mm: the parameter set {params.name!r} has no gripper; use --beta-deg")
        openings = in_range("--gripper-mm", args.gripper_mm, -1e3, 1e3, "mm") * 1e-3  # range: resolve_beta
        return resolve_beta(params, "gripper", openings=openings)
    return resolve_beta(params)


def pose_arguments(args, params):
    """(p (3,) m, rpy (3,) rad, Q, beta (3,) rad) of ``--position-mm``, ``--rpy-deg`` and one of
    ``--beta-deg`` / ``--gripper-mm`` (or the set's beta): the one pose parsing of ik and dynamics."""
    import pinocchio as pin

    pos = position_mm("--position-mm", args.position_mm)
    rpy = angles_deg("--rpy-deg", args.rpy_deg)
    Q = pin.rpy.rpyToMatrix(*rpy)
    return pos, rpy, Q, redundancy_argument(args, params)


# ------------------------------------------------------------------------------ studies
def progress_enabled(args) -> bool:
    """``--progress`` / ``--no-progress``, or a bar when stderr is a terminal (flag absent)."""
    flag = getattr(args, "progress", None)
    return sys.stderr.isatty() if flag is None else bool(flag)


def run_study_command(args, study, options, adjust=None, message=None, robot: Robot | None = None) -> dict:
    """The one way a command runs a :class:`~sixplusthree.study.Study`: validate ``options`` and
    preflight ``args.out`` before anything is loaded, load the robot of ``args.params`` (unless
    ``robot`` is given), let ``adjust(robot, options) -> options`` apply the options that need
    the robot (e.g. ``--beta-deg`` checked against the set's limits), run the study through the
    output set with the progress bar of ``--progress``, print ``message(summary)`` when given
    and return the summary."""
    from ..study import prepare, run_study

    out = prepare(study, options, args.out, command=sys.argv)
    if robot is None:
        from ..model.loading import load_robot

        robot = load_robot(args.params)
    if adjust is not None:
        options = adjust(robot, options)
        options.validate()
    summary = run_study(study, robot, options, out, progress=progress_enabled(args))
    if message is not None:
        print(message(summary))
    return summary


# ------------------------------------------------------------------------------ output
def dumps(obj) -> str:
    """Indented JSON (key order kept) through :func:`sixplusthree.io.clean` (NaN refused)."""
    return _io_dumps(obj)


def limits_block(robot: Robot, q) -> dict:
    """The ``limits`` block of ``ik``, ``fk``, ``view`` (the workspace engine,
    :meth:`sixplusthree.model.feasibility.FeasibilityChecker.limits_report`) on its numpy route
    (``compiled=False``): one configuration once per process, where loading the compiled
    kernels would cost more than the whole command."""
    from ..model.feasibility import FeasibilityChecker

    return FeasibilityChecker(robot, compiled=False).limits_report(q)


def print_limits(block: dict, warning: str) -> None:
    """Print a limits block, one line per limit, and a warning line when outside the limits."""
    for name in ("platform_z", "type_I", "s2_s7_angle", "spherical_range", "beta_range", "collision"):
        e = block.get(name)
        if e is None:
            continue
        deg = e["unit"] == "rad"
        v = math.degrees(e["value"]) if deg else e["value"] * 1e3
        m = math.degrees(e["margin"]) if deg else e["margin"] * 1e3
        unit = "deg" if deg else "mm"
        leg = f" (leg {e['leg']})" if "leg" in e else ""
        pair = f" ({' - '.join(e['nearest_pair'])})" if "nearest_pair" in e else ""
        print(f"limit {name:<16} {v:9.2f} {unit}, margin {m:8.2f} {unit}{leg}{pair}{'' if e['ok'] else '  VIOLATED'}")
    print(f"within limits   {'yes' if block['within_limits'] else 'NO'}")
    if not block["within_limits"]:
        print(f"warning         {warning}: {', '.join(block['failed'])}")
