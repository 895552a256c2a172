"""``sixplusthree view``: the closed-loop robot in meshcat (served, as HTML, or as a PNG).

Without ``--html``/``--png`` the scene is served on meshcat's local server (offline) until Ctrl-C,
which stops the server process. ``--html FILE`` writes one self-contained HTML page (atomically),
``--png FILE`` a headless-Chromium screenshot; both then exit with no server left running.
``--animate`` adds a smooth demo trajectory (tilt, torsion, gripper) computed through the inverse
kinematics; the HTML page carries it. Flags in mm and degrees say so; everything else is SI.
"""

from __future__ import annotations

import argparse
import math
import signal
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..errors import InputError, SixPlusThreeError
from ..geometry import REFERENCE_POSITION
from ..io import OutputSet, check_writable_file, write_atomic
from .common import (
    BUDGETS,
    actuated_rad,
    add_params_argument,
    angles_deg,
    bounded_float,
    bounded_int,
    check_budget,
    in_range,
    position_mm,
    redundancy_argument,
)

if TYPE_CHECKING:
    from ..model.loading import Robot


def register(sub) -> None:
    """Add the ``view`` parser and its flags to the sub-parsers ``sub`` (handler set as a default)."""
    p = sub.add_parser(
        "view",
        help="show the robot in meshcat (served, --html page or --png screenshot)",
        description="Show the closed-loop robot in meshcat: served on localhost until Ctrl-C, as one "
        "self-contained HTML page (--html), or as a headless-Chromium screenshot (--png).",
    )
    add_params_argument(p)
    pose = p.add_argument_group("configuration (default: the reference pose p = (0, 0, 350) mm, Q = I)")
    pose.add_argument("--position-mm", nargs=3, type=float, metavar=("X", "Y", "Z"), help="platform position (mm)")
    pose.add_argument(
        "--rpy-deg", nargs=3, type=float, metavar=("R", "P", "Y"),
        help="platform orientation, Q = Rz(Y) Ry(P) Rx(R) (pin.rpy.rpyToMatrix), deg",
    )
    red = pose.add_mutually_exclusive_group()
    red.add_argument("--beta-deg", nargs=3, type=float, metavar=("B1", "B2", "B3"), help="redundant angles (deg; default from the set)")
    red.add_argument("--gripper-mm", nargs=2, type=float, metavar=("D1", "D3"),
                     help="finger openings delta_1, delta_3 (mm, eq. 40; sets with a gripper only), as ik")
    pose.add_argument(
        "--actuated-rad", nargs=9, type=float, metavar="A",
        help="nine motor angles (rad, paper order); the loops are closed by Newton from the reference configuration",
    )
    out = p.add_argument_group("output")
    out.add_argument("--html", metavar="FILE", help="write the scene as one self-contained HTML file and exit")
    out.add_argument("--png", metavar="FILE", help="write a headless-Chromium screenshot (needs /usr/bin/chromium) and exit")
    px, fps, seg = BUDGETS["view_window_px"], BUDGETS["view_fps"], BUDGETS["view_segment_s"]
    out.add_argument("--window", nargs=2, type=bounded_int(*px), default=[1200, 900], metavar=("W", "H"),
                     help=f"screenshot size in px, each in [{px[0]}, {px[1]}] (default 1200 900)")
    out.add_argument("--animate", action="store_true", help="add a smooth demo trajectory (tilt, torsion, gripper) through the IK")
    out.add_argument("--fps", type=bounded_float(*fps), default=30.0,
                     help=f"animation frames per second in [{fps[0]:g}, {fps[1]:g}] (default 30)")
    out.add_argument("--segment-s", type=bounded_float(*seg), default=1.5,
                     help=f"seconds per trajectory segment in [{seg[0]:g}, {seg[1]:g}] (default 1.5); "
                          f"at most {BUDGETS['view_frames']} frames in all")
    out.add_argument("--camera-deg", nargs=2, type=float, default=[-30.0, 32.0], metavar=("AZ", "EL"), help="camera azimuth and elevation (deg)")
    ov = p.add_argument_group("overlays")
    ov.add_argument("--plucker", action=argparse.BooleanOptionalAction, default=True, help="Plücker lines of Sec. IV, coloured by closeness to singularity")
    ov.add_argument("--violations", action=argparse.BooleanOptionalAction, default=True, help="highlight colliding links and joint-limit violations")
    ov.add_argument("--frames", action=argparse.BooleanOptionalAction, default=True, help="base and platform triads")
    ov.add_argument("--ground", action=argparse.BooleanOptionalAction, default=True, help="10 cm grid on the base plane")
    p.set_defaults(handler=run)


def configuration_from_args(robot: Robot, args) -> tuple[np.ndarray, str]:
    """(closed tree configuration, one-line description) from the pose or actuated flags."""
    import pinocchio as pin

    from ..model.configuration import assemble_from_actuated, configuration_from_pose

    check_pose_arguments(args, robot.params)
    if args.actuated_rad is not None:
        theta = actuated_rad("--actuated-rad", args.actuated_rad)
        q, res = assemble_from_actuated(robot, theta)
        return q, f"assembled from the actuated angles (closure residual {res:.1e} m)"
    p = REFERENCE_POSITION.copy() if args.position_mm is None else position_mm("--position-mm", args.position_mm)
    rpy = np.zeros(3) if args.rpy_deg is None else angles_deg("--rpy-deg", args.rpy_deg)
    beta = redundancy_argument(args, robot.params)
    q = configuration_from_pose(robot, p, pin.rpy.rpyToMatrix(rpy), beta)
    return q, "from the pose through the inverse kinematics"


def check_pose_arguments(args, params) -> None:
    """Every pose flag, checked before the model is built (the same checks as ik and fk)."""
    if args.actuated_rad is not None:
        if args.position_mm is not None or args.rpy_deg is not None or args.beta_deg is not None or args.gripper_mm is not None:
            raise InputError("--actuated-rad cannot be combined with --position-mm, --rpy-deg, --beta-deg or --gripper-mm")
        actuated_rad("--actuated-rad", args.actuated_rad)
        return
    if args.position_mm is not None:
        position_mm("--position-mm", args.position_mm)
    if args.rpy_deg is not None:
        angles_deg("--rpy-deg", args.rpy_deg)
    redundancy_argument(args, params)


def check_view_arguments(args) -> tuple[float, float]:
    """Camera angles (rad) and the output paths, before any work."""
    az = angles_deg("--camera-deg (azimuth)", [args.camera_deg[0]])[0]
    el = math.radians(in_range("--camera-deg (elevation)", [args.camera_deg[1]], -90.0, 90.0, "deg")[0])
    if args.html is not None:
        check_writable_file(args.html, "--html")
    if args.png is not None:
        check_writable_file(args.png, "--png")
    if args.html is not None and args.png is not None and Path(args.html).resolve() == Path(args.png).resolve():
        raise InputError("--html and --png name the same file")
    return float(az), float(el)


def _fmt(v, scale=1.0, nd=1) -> str:
    """'(a, b, c)' with nd decimals and no negative zeros."""
    return "(" + ", ".join(f"{round(scale * float(x), nd) + 0.0:.{nd}f}" for x in v) + ")"


def _waypoint_label(wp) -> str:
    import pinocchio as pin

    if "tilt" in wp.label or "torsion" in wp.label:
        return f"{wp.label} rpy {_fmt(np.degrees(pin.rpy.matrixToRpy(wp.rotation)), nd=0)} deg"
    if "gripper" in wp.label:
        return f"{wp.label} (beta_1, beta_3) = {_fmt(np.degrees(wp.beta[[0, 2]]), nd=0)} deg"
    return wp.label


def describe(robot: Robot, state, how: str) -> list[str]:
    """Text summary of one drawn frame (FrameState)."""
    import pinocchio as pin

    from ..view.animation import jaw_openings
    from ..view.overlays import closeness_label, default_closeness, pose_of_configuration

    p, Q, beta = pose_of_configuration(robot, state.q)
    lines = [
        f"configuration     {how}",
        f"pose              p = {_fmt(p, 1e3)} mm, rpy = {_fmt(np.degrees(pin.rpy.matrixToRpy(Q)))} deg, "
        f"beta = {_fmt(np.degrees(beta))} deg",
    ]
    jaws = jaw_openings(robot, beta)
    if jaws is not None:
        lines.append(f"gripper           delta_1 = {jaws[0] * 1e3:.1f} mm, delta_3 = {jaws[1] * 1e3:.1f} mm (eq. 40)")
    if state.lines:
        fn = default_closeness()
        c = [ln.closeness for ln in state.lines]
        lines.append(
            f"plucker lines     closeness 0 (singular) .. 1 (far): set one {_fmt(c[:3], nd=2)}, "
            f"set two {_fmt(c[3:], nd=2)} [{closeness_label(fn)}]"
        )
    from ..model.feasibility import FeasibilityChecker

    lim = FeasibilityChecker(robot, compiled=False).limits_report(state.q)  # the engine of ik, fk and workspace
    lines.append(f"limits            within_limits {'yes' if lim['within_limits'] else 'NO: ' + ', '.join(lim['failed'])}")
    if not state.violations:
        lines.append("violations        none")
    for v in state.violations:
        lines.append(f"violation         {v.kind}: {v.message}")
    return lines


def run(args) -> int:
    """``sixplusthree view``: check the flags, solve the configuration and show it in meshcat (served,
    ``--html`` page or ``--png`` screenshot); returns the exit status."""
    from ..model.loading import load_robot
    from ..parameters import load_parameters
    from ..view.scene import RobotScene, SceneOptions
    from ..view.screenshot import require_chromium, screenshot_html

    az, el = check_view_arguments(args)  # fail before the work
    if args.png is not None:
        require_chromium()  # with the install hint
    w, h = args.window
    params = load_parameters(args.params)
    check_pose_arguments(args, params)
    robot = load_robot(params)
    q, how = configuration_from_args(robot, args)
    options = SceneOptions(
        plucker=args.plucker,
        violations=args.violations,
        frames=args.frames,
        ground=args.ground,
        camera_azimuth=az,
        camera_elevation=el,
        aspect=w / h,
    )
    qs = [q]
    summary_anim = None
    if args.animate:
        from tqdm import tqdm

        from ..view.animation import Pose, configurations, demo_waypoints, trajectory
        from ..view.overlays import pose_of_configuration

        p0, Q0, b0 = pose_of_configuration(robot, q)
        wps = demo_waypoints(robot, Pose(p0, Q0, b0, "start"))
        limit = BUDGETS["view_frames"]
        # every segment has at least fps x segment-s frames: refuse before interpolating
        hint = "lower --fps or --segment-s"
        check_budget("--fps x --segment-s x segments: animation frames", args.fps * args.segment_s * (len(wps) - 1), limit, hint)
        poses = trajectory(wps, fps=args.fps, segment_s=args.segment_s)
        check_budget("--fps x --segment-s: animation frames (long segments are stretched)", len(poses), limit, hint)
        qs = list(configurations(robot, poses, progress=True, fps=args.fps))
        labels = " -> ".join(_waypoint_label(wp) for wp in wps)
        summary_anim = f"animation         {len(qs)} frames at {args.fps:g} fps ({len(qs) / args.fps:.1f} s): {labels}"
        progress = lambda it: tqdm(it, desc="drawing frames", unit="frame", leave=False)  # noqa: E731
    else:
        progress = None

    with RobotScene(robot, options) as scene:
        states = scene.show_trajectory(qs, fps=args.fps, progress=progress)
        for line in describe(robot, states[0], how):
            print(line)
        if summary_anim:
            print(summary_anim)
            n_bad = sum(1 for s in states if s.violations)
            if n_bad:
                print(f"warning           {n_bad} of {len(states)} frames have violations (highlighted)")
        if args.png is not None:
            with OutputSet.files([args.png], what="--png") as o:  # the first frame
                screenshot_html(scene.static_html(), o.path(Path(args.png).name), window=(w, h))
            print(f"wrote {args.png}")
        if args.animate:
            scene.play()
        if args.html is not None:
            write_atomic(args.html, scene.static_html(), what="--html")
            print(f"wrote {args.html}")
        if args.html is not None or args.png is not None:
            return 0
        return _serve(scene)


def _serve(scene) -> int:
    """Keep the server up until Ctrl-C (or SIGTERM); the caller's ``with`` stops it."""
    print(f"meshcat viewer    {scene.url}  (Ctrl-C to stop)", flush=True)

    def _term(signum, frame):
        raise KeyboardInterrupt

    old = signal.signal(signal.SIGTERM, _term)
    try:
        while scene.server_process.poll() is None:
            time.sleep(0.25)
        raise SixPlusThreeError(f"the meshcat server exited (status {scene.server_process.returncode})")
    except KeyboardInterrupt:
        sys.stderr.write("sixplusthree: stopping the meshcat server\n")
        return 0
    finally:
        signal.signal(signal.SIGTERM, old)
