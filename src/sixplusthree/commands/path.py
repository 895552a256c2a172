"""``sixplusthree path check|simulate|export``: a motion the user defines in a waypoint file,
checked sample by sample, tracked on the simulator, or written as a motor trajectory.

The parser imports nothing heavy: every handler imports the planner (Pinocchio, SciPy) when run.
"""

from __future__ import annotations

import math
import sys

from .common import add_params_argument, finite

TIME_LAWS = ("quintic", "smooth")  # sixplusthree.path.timing.TIME_LAWS (not imported: no SciPy at parse time)


def _common(p) -> None:
    add_params_argument(p)
    p.add_argument("--waypoints", required=True, metavar="FILE",
                   help="waypoint file, YAML (.yaml/.yml) or CSV (.csv): position_mm, rpy_deg, beta_deg | gripper_mm | "
                        "beta: free, time_s (see docs/command-line.md)")
    p.add_argument("--rate-hz", type=float, default=2000.0, metavar="F",
                   help="control rate, Hz, in [100, 10000] (default 2000)")
    p.add_argument("--time-law", choices=TIME_LAWS, default="quintic",
                   help="quintic: rest to rest per segment; smooth: one C2 curve through all waypoints (default quintic)")
    p.add_argument("--fastest", action="store_true",
                   help="scale the timing uniformly to the shortest duration within the motors' continuous torque and speed")
    p.add_argument("--speed-mm-s", type=float, default=100.0, metavar="V",
                   help="nominal platform speed for waypoints without time_s, mm/s (default 100)")
    p.add_argument("--beta-rate-deg-s", type=float, default=math.degrees(0.5), metavar="W",
                   help="largest rate of a free beta_i, deg/s (default 28.6 = 0.5 rad/s)")
    p.add_argument("--mounting", choices=("upright", "inverted"), default="upright",
                   help="gravity direction: upright base, or hung from a gantry (Fig. 14)")


def register(sub) -> None:
    """Add the ``path check|simulate|export|teach`` parser and its flags to the sub-parsers ``sub`` (handler set as a default)."""
    p = sub.add_parser("path", help="check, simulate or export a motion given as waypoints",
                       description="A motion the user defines: a waypoint file planned at the control rate (time law, "
                                   "IK branch tracked, beta given or chosen), then checked sample by sample, tracked on "
                                   "the simulator, or written as a motor trajectory for a real-time controller.")
    ps = p.add_subparsers(dest="path_command", required=True, parser_class=type(p))
    c = ps.add_parser("check", help="every sample through the limits, collisions, closeness and exact torques")
    _common(c)
    c.add_argument("--closeness", type=float, default=0.05, metavar="C",
                   help="singularity limit: the smallest closeness measure (in [0, 1]) must stay >= C (default 0.05)")
    c.add_argument("--no-collisions", action="store_true", help="check the kinematic limits only")
    c.add_argument("--out", required=True, metavar="DIR", help="output directory (replaced as a whole on success)")
    c.set_defaults(handler=run_check)
    s = ps.add_parser("simulate", help="track the path with the computed-torque controller (eq. 43) on the simulator")
    _common(s)
    s.add_argument("--hold-s", type=float, default=0.2, metavar="T", help="hold the last pose this long, s (default 0.2)")
    s.add_argument("--out", required=True, metavar="DIR", help="output directory (replaced as a whole on success)")
    s.set_defaults(handler=run_simulate)
    e = ps.add_parser("export", help="write the motor trajectory (t, 9 angles, 9 velocities, 9 feed-forward torques) as CSV",
                      description="CSV, one header row, one row per control period, SI: t_s; theta11_rad .. theta33_rad "
                                  "(motor j of leg i, paper order, unwrapped, IK branch tracked); dtheta11_rad_s ..; "
                                  "tau11_nm .. (feed-forward: the exact model's M_a theta'' + c_a + g_a for the "
                                  "mounting). Play row k at t_s[k] with tau = tau_ff + M_i (Kp e + Kv e') per leg.")
    _common(e)
    e.add_argument("--out", required=True, metavar="FILE.csv", help="the CSV file to write")
    e.set_defaults(handler=run_export)
    t = ps.add_parser("teach", help="teach poses by hand in the collaborative mode (simulated user), record them, replay them",
                      description="The study of 'sixplusthree simulate teach' (the same outputs), at 1000 Hz by default.")
    add_params_argument(t)
    t.add_argument("--waypoints", default=None, metavar="FILE",
                   help="the intended poses (position_mm and rpy_deg taught, the first the start; default: a lesson of "
                        "five poses with 10-20 deg rotations)")
    t.add_argument("--rate-hz", type=float, default=1000.0, metavar="F",
                   help="controller and simulator rate, Hz, in [500, 10000] (default 1000)")
    t.add_argument("--move-s", type=float, default=0.8, metavar="T", help="the hand's move between poses, s (default 0.8)")
    t.add_argument("--pause-s", type=float, default=0.7, metavar="T", help="the hand's pause at each pose, s (default 0.7)")
    t.add_argument("--hold-s", type=float, default=0.3, metavar="T", help="the replay holds the last pose this long, s (default 0.3)")
    t.add_argument("--mounting", choices=("upright", "inverted"), default="upright",
                   help="gravity direction: upright base, or hung from a gantry (Fig. 14)")
    t.add_argument("--no-animation", action="store_true", help="skip the meshcat animation HTML of the taught run")
    t.add_argument("--out", required=True, metavar="DIR", help="output directory (replaced as a whole on success)")
    t.set_defaults(handler=run_teach)


def _plan_options(args, hold_s: float = 0.0):
    from ..path.plan import PlanOptions
    from ..path.redundancy import BetaOptions
    from ..path.timing import TimingOptions

    finite("--rate-hz", [args.rate_hz])
    finite("--speed-mm-s", [args.speed_mm_s])
    finite("--beta-rate-deg-s", [args.beta_rate_deg_s])
    from ..errors import InputError

    if args.speed_mm_s <= 0:
        raise InputError(f"--speed-mm-s {args.speed_mm_s:g}: must be > 0 mm/s")
    if args.beta_rate_deg_s <= 0:
        raise InputError(f"--beta-rate-deg-s {args.beta_rate_deg_s:g}: must be > 0 deg/s")
    opts = PlanOptions(rate_hz=args.rate_hz, timing=TimingOptions(law=args.time_law, speed_m_s=args.speed_mm_s / 1e3),
                       fastest=args.fastest, beta=BetaOptions(rate_rad_s=math.radians(args.beta_rate_deg_s)),
                       mounting=args.mounting, hold_s=hold_s)
    opts.validate()
    return opts


def _load(args, opts):
    from ..model.loading import load_robot
    from ..parameters import load_parameters
    from ..path.waypoints import read_waypoints

    read_waypoints(args.waypoints)  # file errors before the robot is loaded
    params = load_parameters(args.params)
    wps = read_waypoints(args.waypoints, params)
    return load_robot(params), wps


def run_check(args) -> int:
    """``sixplusthree path check``: validate the flags, check the planned path sample by sample and
    write ``--out``; returns the exit status."""
    from ..path.check import PATH_CHECK, PathCheckOptions
    from ..study import prepare, run_study

    finite("--closeness", [args.closeness])
    opts = PathCheckOptions(args.waypoints, _plan_options(args), args.closeness, not args.no_collisions)
    out = prepare(PATH_CHECK, opts, args.out, command=sys.argv)
    robot, _ = _load(args, opts.plan)
    s = run_study(PATH_CHECK, robot, opts, out)
    f = s["first_failure"]
    print(f"path              {s['waypoints']} waypoints, {s['time_law']}, {s['duration_s']:.3f} s, "
          f"{s['samples']} samples at {s['rate_hz']:g} Hz")
    print(f"beta              {s['beta_mode']}, [{math.degrees(s['beta_range_rad'][0]):.2f}, "
          f"{math.degrees(s['beta_range_rad'][1]):.2f}] deg")
    print("peak torque       " + ", ".join(f"{v:.3f}" for v in s["peak_torque_nm"].values()) + " N m")
    print(f"feasible          {'yes' if s['feasible'] else 'NO'}")
    if f is not None:
        print(f"first failure     t = {f['t_s']:.4f} s: {f['limit']} = {f['value']:.6g} {f['unit']}")
    print(f"wrote {args.out}")
    return 0


def run_simulate(args) -> int:
    """``sixplusthree path simulate``: plan the path and track it on the simulator, writing the time
    series, figures and report; returns the exit status."""
    from ..control.figures import report_markdown, scenario_figures
    from ..control.study import timeseries_columns
    from ..io import OutputSet, csv_table, json_bytes, png_bytes
    from ..path.plan import plan_path
    from ..path.simulate import simulate_plan

    finite("--hold-s", [args.hold_s])
    from ..errors import InputError

    if not 0.0 <= args.hold_s <= 10.0:
        raise InputError(f"--hold-s {args.hold_s:g}: allowed [0, 10] s")
    opts = _plan_options(args, hold_s=args.hold_s)
    with OutputSet.directory(args.out, kind="path.simulate", command=sys.argv) as o:
        robot, wps = _load(args, opts)
        plan = plan_path(robot, wps, opts)
        if len(plan) > 40_000:
            raise InputError(f"the path has {len(plan)} control periods; 'path simulate' is limited to 40000 "
                             "(use a lower --rate-hz or a shorter path)")
        res = simulate_plan(robot, plan, mounting=args.mounting, progress=sys.stderr.isatty())
        figs = scenario_figures(res)
        for name, fig in figs.items():
            o.write(name, png_bytes(fig))
        o.write("timeseries.csv", csv_table(timeseries_columns(res)))
        res.summary["figures"] = sorted(figs)
        o.write("report.md", report_markdown(res, sorted(figs)))
        o.write("summary.json", json_bytes(res.summary))
    s = res.summary
    print(f"tracking error    RMS {s['tracking_error_rms_m'] * 1e3:.3f} mm, max {s['tracking_error_max_m'] * 1e3:.3f} mm, "
          f"orientation max {s['orientation_error_max_rad']:.3e} rad")
    print(f"wrote {args.out}")
    return 0


def run_export(args) -> int:
    """``sixplusthree path export``: plan the path and write it as a motor trajectory for a real-time
    controller; returns the exit status."""
    from ..io import OutputSet
    from ..path.export import export_bytes
    from ..path.plan import plan_path

    opts = _plan_options(args)
    from pathlib import Path

    target = Path(args.out)
    with OutputSet.files([target]) as o:
        robot, wps = _load(args, opts)
        plan = plan_path(robot, wps, opts)
        o.write(target.name, export_bytes(plan))
    print(f"wrote {args.out}: {len(plan)} rows at {opts.rate_hz:g} Hz, {plan.duration_s:.3f} s")
    return 0


def run_teach(args) -> int:
    """``sixplusthree path teach``: the study of ``simulate teach`` (teach by hand in the
    collaborative mode, record each pause as a waypoint, replay in position control); returns the
    exit status."""
    from .simulate import run_teach as teach

    return teach(args)
