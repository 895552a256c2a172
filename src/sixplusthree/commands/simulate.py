"""``sixplusthree simulate SCENARIO``: closed-loop simulation of the robot and its controllers
(Sec. X-XI) into an output directory (figures, CSV, meshcat animation, summary.json, report.md)."""

from __future__ import annotations

import math

from ..errors import InputError
from ..paper import PAPER
from ..validation import in_range
from .common import add_params_argument, finite, run_study_command

# The scenarios' names, default durations, rate range and step budget as control.scenarios defines
# them (a test checks that they agree), here so that the parser is built without Pinocchio.
SCENARIOS = ("trajectory", "pickplace", "rotation", "interaction", "wall", "letgo")
LESSONS = ("teach",)  # teach and replay: a study of its own (sixplusthree.path.teach)
DEFAULT_DURATION_S = {"trajectory": 4.0, "pickplace": 9.0, "rotation": 8.0, "interaction": 9.0, "wall": 3.0,
                      "letgo": 3.0}
RATE_RANGE_HZ = (500.0, 10000.0)
MAX_STEPS = 40_000

# Friction of the plant's motors: beyond 10 N m (the stall torque of the EC 90 flat is 9.41 N m)
# every motor would be held, and the simulation cannot assemble; 10 N m s/rad is as much at 1 rad/s.
FRICTION_LIMIT = 10.0


def register(sub) -> None:
    """Add the ``simulate`` parser and its flags to the sub-parsers ``sub`` (handler set as a default)."""
    p = sub.add_parser(
        "simulate",
        help="simulate the robot under position control or in the collaborative mode with a simulated user",
        description=(
            "Closed-loop simulation at the controller rate: the exact actuated dynamics (RK4), encoders of "
            "16384 counts/turn, per-leg computed torque (eq. 43) or the collaborative mode (eq. 44, Algorithm 1, "
            "double-threshold switch, virtual walls) with a spring-damper hand. Scenarios: "
            + ", ".join(f"{s} ({DEFAULT_DURATION_S[s]:g} s)" for s in SCENARIOS)
            + "; teach: the hand guides the robot through poses (--waypoints, or a default lesson with rotations), "
            "the switch records each pause as a waypoint (waypoints.yaml), the robot replays them in position control."
            + f" Budget: duration x rate <= {MAX_STEPS} steps."
        ),
    )
    p.add_argument("scenario", choices=SCENARIOS + LESSONS)
    add_params_argument(p)
    p.add_argument("--duration", type=float, default=None, metavar="S",
                   help="simulated time in s (default: the scenario's)")
    p.add_argument("--rate-hz", type=float, default=2000.0, metavar="F",
                   help=f"controller and simulator rate, Hz, in [{RATE_RANGE_HZ[0]:g}, {RATE_RANGE_HZ[1]:g}] (default 2000)")
    p.add_argument("--mounting", choices=("upright", "inverted"), default="upright",
                   help="gravity direction: upright base, or hung from a gantry (Fig. 14)")
    p.add_argument("--coulomb-nm", type=float, default=0.0, metavar="TAU",
                   help=f"Coulomb friction of every motor in the plant, N m, in [0, {FRICTION_LIMIT:g}] (default 0: frictionless)")
    p.add_argument("--viscous-nms", type=float, default=0.0, metavar="B",
                   help=f"viscous friction of every motor in the plant, N m s/rad, in [0, {FRICTION_LIMIT:g}] (default 0)")
    p.add_argument("--release-s", type=float, default=None, metavar="T",
                   help="letgo: let go at T s (default: 0.1 s after the hand's target stopped)")
    p.add_argument("--hand-amplitude-mm", type=float, nargs=3, default=None, metavar=("X", "Y", "Z"),
                   help="interaction: stroke amplitude per axis, mm, 0 skips the axis (default: the paper's 150 150 100)")
    p.add_argument("--hand-frequency-hz", type=float, nargs=3, default=None, metavar=("X", "Y", "Z"),
                   help="interaction: stroke frequency per axis, Hz (default: the paper's 1.5 1.5 2.3)")
    p.add_argument("--bandwidth-hz", type=float, default=None, metavar="F",
                   help="PD bandwidth of the legs (position control, eq. 43; default 10 Hz)")
    p.add_argument("--beta-bandwidth-hz", type=float, default=None, metavar="F",
                   help="PD bandwidth in user guidance (eq. 44: its error is the self-motion that drives beta; default: --bandwidth-hz)")
    p.add_argument("--damping-nms", type=float, default=None, metavar="B",
                   help="damping of the collaborative mode per motor, N m s/rad (default 0.05)")
    p.add_argument("--waypoints", default=None, metavar="FILE",
                   help="teach: the intended poses, a waypoint file (YAML/CSV as path check reads; position_mm and rpy_deg "
                        "taught, the first the start; default: a lesson of five poses with 10-20 deg rotations)")
    p.add_argument("--move-s", type=float, default=None, metavar="T",
                   help="teach: the hand's move from pose to pose, s, in [0.2, 10] (default 0.8)")
    p.add_argument("--pause-s", type=float, default=None, metavar="T",
                   help="teach: the hand's pause at each pose, s, in [0.25, 10] (default 0.7)")
    p.add_argument("--hold-s", type=float, default=None, metavar="T",
                   help="teach: the replay holds the last pose this long, s, in [0, 10] (default 0.3)")
    p.add_argument("--no-animation", action="store_true", help="skip the meshcat animation HTML (teach: of the taught run)")
    p.add_argument("--out", required=True, metavar="DIR", help="output directory (replaced as a whole on success)")
    p.set_defaults(handler=run)


def run(args) -> int:
    """``sixplusthree simulate``: check the flags in their units, run the scenario (position control or
    the collaborative mode) and write its outputs; returns the exit status."""
    from ..control.scenarios import ScenarioOptions, check_options
    from ..parameters import load_parameters

    if args.scenario in LESSONS:
        return run_teach(args)
    for flag in ("waypoints", "move_s", "pause_s", "hold_s"):
        if getattr(args, flag) is not None:
            raise InputError(f"--{flag.replace('_', '-')}: only for scenario 'teach'")
    if args.duration is not None:
        finite("--duration", [args.duration])
    finite("--rate-hz", [args.rate_hz])
    if args.release_s is not None:
        finite("--release-s", [args.release_s])
    options = ScenarioOptions(duration_s=args.duration, rate_hz=args.rate_hz, mounting=args.mounting,
                              friction=_friction(args), release_s=args.release_s, animation=not args.no_animation,
                              hand=_hand_options(args), controller=_controller_options(args))
    check_options(args.scenario, options)  # one-line error before any work
    params = load_parameters(args.params)
    if args.scenario == "pickplace" and not params.has_gripper:
        raise InputError(f"scenario 'pickplace' needs a parameter set with a gripper; {params.name!r} has none")
    from ..control.study import ScenarioStudyOptions
    from ..view.replay import SCENARIO

    s = run_study_command(args, SCENARIO, ScenarioStudyOptions(args.scenario, options))  # preflight before loading
    _print(args, s)
    return 0


TEACH_UNUSED = (("duration", "--duration", "its length is the poses x (--move-s + --pause-s)"),
                ("release_s", "--release-s", "the hand holds on"),
                ("hand_amplitude_mm", "--hand-amplitude-mm", "the hand goes to the poses"),
                ("hand_frequency_hz", "--hand-frequency-hz", "the hand goes to the poses"))


def run_teach(args) -> int:
    """``sixplusthree simulate teach`` (and ``path teach``): the teach-and-replay study
    (:data:`sixplusthree.path.teach.TEACH`) with the flags checked in their units; returns the exit status."""
    from dataclasses import replace

    from ..path.teach import TeachOptions
    from ..view.replay import TEACH

    for dest, flag, why in TEACH_UNUSED:
        if getattr(args, dest, None):
            raise InputError(f"{flag}: not used by scenario 'teach' ({why})")
    o = TeachOptions(waypoints=getattr(args, "waypoints", None), mounting=getattr(args, "mounting", "upright"),
                     rate_hz=args.rate_hz, animation=not args.no_animation)
    for dest in ("move_s", "pause_s", "hold_s"):
        v = getattr(args, dest, None)
        if v is not None:
            finite(f"--{dest.replace('_', '-')}", [v])
            o = replace(o, **{dest: v})
    if hasattr(args, "bandwidth_hz"):
        o = replace(o, controller=_controller_options(args), friction=_friction(args))
    finite("--rate-hz", [args.rate_hz])
    s = run_study_command(args, TEACH, o)
    print_teach(args, s)
    return 0


def print_teach(args, s: dict) -> None:
    """The teach-and-replay summary ``s`` in a few lines (mm, deg)."""
    import math

    print(f"taught            {s['n_taught_poses']} poses ({s['params']}, {s['rate_hz']:g} Hz), the switch saw "
          f"{s['n_recorded_poses']} pauses at " + ", ".join(f"{t:.3f}" for t in s["record_t_s"]) + " s")
    if s["recorded_position_error_max_m"] is not None:
        print(f"recorded          within {s['recorded_position_error_max_m'] * 1e3:.3f} mm and "
              f"{math.degrees(s['recorded_orientation_error_max_rad']):.3f} deg of the intended poses")
    else:
        print(f"recorded          NOT every pose: {s['n_recorded_poses']} pauses for {s['n_taught_poses']} poses "
              "(a move the switch did not see: make it larger or faster, --move-s)")
    if s["replay_position_error_max_m"] is not None:
        print(f"replay            within {s['replay_position_error_max_m'] * 1e3:.3f} mm and "
              f"{math.degrees(s['replay_orientation_error_max_rad']):.3f} deg at the poses, motors within "
              f"{s['replay_joint_error_max_rad']:.2e} rad (threshold {s['position_threshold_rad']:g} rad); "
              f"tracking max {s['replay_tracking_error_max_m'] * 1e3:.3f} mm")
    else:
        print("replay            none (no pose recorded)")
    print(f"wrote {args.out} (waypoints.yaml: the recorded poses)")


def _friction(args):
    """The plant's motor friction of ``--coulomb-nm`` and ``--viscous-nms`` (checked), None when both are 0."""
    in_range("--coulomb-nm", [args.coulomb_nm], 0.0, FRICTION_LIMIT, "N m")
    in_range("--viscous-nms", [args.viscous_nms], 0.0, FRICTION_LIMIT, "N m s/rad")
    if not (args.coulomb_nm or args.viscous_nms):
        return None
    from ..simulation.plant import Friction

    return Friction(viscous=args.viscous_nms, coulomb=args.coulomb_nm)  # ParameterError if < 0


def _hand_options(args):
    from dataclasses import replace

    from ..control.user import HandOptions

    o = HandOptions()
    if args.hand_amplitude_mm is not None:
        finite("--hand-amplitude-mm", args.hand_amplitude_mm)
        o = replace(o, amplitude_m=tuple(v * 1e-3 for v in args.hand_amplitude_mm))
    if args.hand_frequency_hz is not None:
        finite("--hand-frequency-hz", args.hand_frequency_hz)
        o = replace(o, frequency_hz=tuple(args.hand_frequency_hz))
    return o


def _controller_options(args):
    from dataclasses import replace

    from ..control.controllers import ControllerOptions, Gains

    o = ControllerOptions()
    for flag, v in (("--bandwidth-hz", args.bandwidth_hz), ("--beta-bandwidth-hz", args.beta_bandwidth_hz),
                    ("--damping-nms", args.damping_nms)):
        if v is not None:
            finite(flag, [v])
    if args.bandwidth_hz is not None:
        o = replace(o, gains=Gains(bandwidth_hz=args.bandwidth_hz))
    if args.beta_bandwidth_hz is not None:
        o = replace(o, guidance_gains=Gains(bandwidth_hz=args.beta_bandwidth_hz))
    if args.damping_nms is not None:
        o = replace(o, damping=args.damping_nms)
    return o


def _print(args, s: dict) -> None:
    def mm(v):
        return "n/a" if v is None else f"{v * 1e3:.3f} mm"

    print(f"scenario          {s['scenario']} ({s['params']}), {s['steps']} steps at {s['rate_hz']:g} Hz")
    if s["tracking_error_rms_m"] is not None:
        print(f"tracking error    RMS {mm(s['tracking_error_rms_m'])}, max {mm(s['tracking_error_max_m'])}, "
              f"orientation max {s['orientation_error_max_rad']:.3e} rad")
    lo, hi = (math.degrees(v) for v in s["beta_range_rad"])
    print(f"beta range        [{lo:.2f}, {hi:.2f}] deg")
    print(f"loop drift max    {s['loop_drift_max_m']:.2e} m")
    if s["perceived_mass_kg"]:
        pm = s["perceived_mass_kg"]
        pw = s.get("perceived_mass_paper_way_kg") or {}
        print("felt mass, paper's way  " + ", ".join(f"{k} {'not run' if v is None else f'{v:.3f} kg'}" for k, v in pw.items())
              + f" (paper: {PAPER['perceived_mass_xy_kg']:g} x-y, {PAPER['perceived_mass_z_kg']:g} z; force over the stroke's"
              " acceleration 0.375 x-y, 0.335 z)")
        print("felt mass, fit          " + ", ".join(f"{k} {v:.3f} kg" for k, v in pm.items()))
        rb = s.get("reflected_mass_beta_free_kg") or {}
        print("reflected, beta free    " + ", ".join(f"{k} {v:.3f} kg" for k, v in rb.items())
              + " (what eq. 44 renders, at the start pose)")
    if s["wall_penetration_max_m"] is not None:
        print(f"wall penetration  {mm(s['wall_penetration_max_m'])}")
    if s.get("release_s") is not None:
        back = s["position_control_resumed_s"]
        print(f"let go            at {s['release_s']:.3f} s; position control again at "
              f"{'never' if back is None else f'{back:.4f} s'}; hold drift {mm(s['hold_drift_m'])}, "
              f"final mode {s['final_mode']}")
    print(f"peak user force   {s['peak_force_n']:.2f} N, mode switches {s['mode_switches']}")
    print(f"controller cycle  median {1e6 * s['controller_cycle_median_s']:.1f} us, p99 {1e6 * s['controller_cycle_p99_s']:.1f} us")
    print(f"wrote {args.out}")
