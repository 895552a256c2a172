"""``sixplusthree workspace translational|orientational``: the workspace studies of Section VII.

Thin layer: parse the options and run the studies of :mod:`sixplusthree.workspace.study` through
:func:`~.common.run_study_command` (one-line errors and the --out preflight before any computation).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ..errors import ParameterError
from ..validation import in_range, position_mm
from .common import add_params_argument, check_beta, finite, run_study_command


def _deg(v: float | None) -> str:
    """An angle of a summary (rad, or None where the section is infeasible) in whole degrees."""
    return "n/a" if v is None else f"{math.degrees(v):.0f}"

if TYPE_CHECKING:
    from ..model.loading import Robot


def _common(p) -> None:
    add_params_argument(p)
    g = p.add_mutually_exclusive_group()
    g.add_argument("--beta-deg", nargs=3, type=float, metavar=("B1", "B2", "B3"), default=None,
                   help="fixed redundant angles beta_i (deg); default: the parameter set's")
    g.add_argument("--optimise-beta", action="store_true", help="choose beta per pose inside the singularity-free box (redundancy used)")
    p.add_argument("--step-deg", type=float, default=1.0, help="angle step (deg), default 1")
    p.add_argument("--ignore-collisions", action="store_true", help="kinematic limits only")
    p.add_argument("--collision-model", choices=("paper", "full"), default="paper",
                   help="paper: link cylinders (Sec. VII-A); full: adds motors, counterweights, rods, base stand")
    p.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    p.add_argument("--plain", action="store_true", help="plain march (every step) instead of the exact refined march")
    p.add_argument("--progress", action=argparse_bool(), default=None, help=argparse_help())
    p.add_argument("--out", required=True, metavar="DIR", help="output directory (written atomically)")


def argparse_bool():
    """``argparse.BooleanOptionalAction`` (imported when called, so the parser builds lazily)."""
    import argparse

    return argparse.BooleanOptionalAction


def argparse_help() -> str:
    """The help text of the ``--progress/--no-progress`` flag."""
    return "progress bar (default: when stderr is a terminal)"


def register(sub) -> None:
    """Add the ``workspace translational|orientational`` parser and its flags to the sub-parsers ``sub`` (handler set as a default)."""
    p = sub.add_parser("workspace", help="translational and orientational workspaces (Sec. VII) with collisions")
    ss = p.add_subparsers(dest="workspace_command", required=True, parser_class=type(p))
    t = ss.add_parser("translational", help="layers of the translational workspace (Fig. 3), volume, convexity")
    _common(t)
    t.add_argument("--step-mm", type=float, default=1.0, help="h and d_p step (mm), default 1")
    t.add_argument("--dp-step-mm", type=float, default=None, help="d_p step alone (mm); default --step-mm")
    t.set_defaults(handler=run_translational)
    o = ss.add_parser("orientational", help="orientational workspace (Figs. 4-5), torsion span, largest tilts")
    _common(o)
    o.add_argument("--position-mm", nargs=3, type=float, metavar=("X", "Y", "Z"), default=[0.0, 0.0, 350.0],
                   help="platform position (mm), default 0 0 350")
    o.add_argument("--counterpart", action="store_true", help="the non-redundant counterpart (type II singularities stop the rays)")
    o.set_defaults(handler=run_orientational)


def _beta_option(args):
    """``adjust`` of :func:`~.common.run_study_command`: ``--beta-deg`` checked against the set's
    limits (as ik, view and singularity: beta_2 held with a gripper), in rad."""
    def adjust(robot: Robot, opts):
        if args.beta_deg is None:
            return opts
        from dataclasses import replace

        beta = tuple(float(x) for x in check_beta(robot, np.deg2rad(finite("--beta-deg", args.beta_deg))))
        return replace(opts, beta=beta)

    return adjust


def run_translational(args) -> int:
    """``sixplusthree workspace translational``: the translational workspace study (Sec. VII, Fig. 3)
    with steps given in mm and deg; returns 0."""
    from ..workspace.study import TRANSLATIONAL
    from ..workspace.translational import TranslationalOptions

    # the study's ranges (TranslationalOptions.validate, in m), checked here in the flags' units
    step = float(in_range("--step-mm", [args.step_mm], 0.1, 100.0, "mm")[0]) * 1e-3
    dp = None if args.dp_step_mm is None else float(in_range("--dp-step-mm", [args.dp_step_mm], 0.1, 100.0, "mm")[0]) * 1e-3
    opts = TranslationalOptions(step_m=step, dp_step_m=dp, step_deg=float(in_range("--step-deg", [args.step_deg], 0.1, 90.0, "deg")[0]),
                                optimise_beta=args.optimise_beta, ignore_collisions=args.ignore_collisions,
                                collision_model=args.collision_model, jobs=args.jobs, refine=not args.plain)
    run_study_command(args, TRANSLATIONAL, opts, adjust=_beta_option(args), message=lambda s: (
        f"translational workspace: h_max {s['h_max_m']} m, volume {s['volume_m3']:.6f} m^3, {len(s['layers'])} layers "
        f"-> {args.out}"))
    return 0


def run_orientational(args) -> int:
    """``sixplusthree workspace orientational``: the orientational workspace study (Sec. VII,
    Figs. 4-5) at ``--position-mm``, or its non-redundant counterpart; returns 0."""
    from ..workspace.orientational import OrientationalOptions
    from ..workspace.study import COUNTERPART, ORIENTATIONAL

    pos = tuple(float(x) for x in position_mm("--position-mm", args.position_mm))  # +-10000 mm, in m
    opts = OrientationalOptions(position_m=pos, step_deg=float(in_range("--step-deg", [args.step_deg], 0.1, 45.0, "deg")[0]),
                                optimise_beta=args.optimise_beta, counterpart=args.counterpart,
                                ignore_collisions=args.ignore_collisions, collision_model=args.collision_model, jobs=args.jobs,
                                refine=not args.plain)
    if args.counterpart and args.beta_deg is not None:
        raise ParameterError("the counterpart has no beta: --counterpart excludes --beta-deg")
    run_study_command(args, COUNTERPART if args.counterpart else ORIENTATIONAL, opts, adjust=_beta_option(args),
                      message=lambda s: (f"orientational workspace: torsion span {math.degrees(s['torsion_span_rad']):.0f} deg, "
                                         f"zero-torsion tilt {_deg(s['zero_torsion_min_tilt_rad'])}.."
                                         f"{_deg(s['zero_torsion_max_tilt_rad'])} deg -> {args.out}"))
    return 0
