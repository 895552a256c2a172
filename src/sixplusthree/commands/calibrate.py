"""``sixplusthree calibrate simulate|identify|evaluate``: kinematic calibration of a built robot
(per-leg geometry, encoder zeros) from measured poses (docs/calibration.md).

The parser imports nothing heavy: every handler imports Pinocchio, SciPy and matplotlib when run.
"""

from __future__ import annotations

import sys

from .common import add_params_argument, bounded_int, run_study_command


def register(sub) -> None:
    """Add the ``calibrate simulate|identify|evaluate`` parser and its flags to ``sub``."""
    p = sub.add_parser("calibrate", help="kinematic calibration: per-leg geometry and encoder zeros from measured poses",
                       description="Kinematic calibration: simulate measurements of a perturbed robot, identify the "
                                   "per-leg geometry and encoder zeros from a measurement CSV, evaluate any set on one.")
    ps = p.add_subparsers(dest="calibrate_command", required=True, parser_class=type(p))
    s = ps.add_parser("simulate", help="measurements of a perturbed true robot (truth.yaml, measurements.csv)")
    add_params_argument(s)
    s.add_argument("--poses", type=bounded_int(4, 5000), metavar="N", help="number of random feasible poses")  # measurements.MIN_POSES, MAX_POSES
    s.add_argument("--poses-file", metavar="FILE", help="poses.csv of 'calibrate plan' instead of random poses")
    s.add_argument("--perturb-seed", type=int, default=0, metavar="S", help="seed of the true robot (default 0)")
    s.add_argument("--truth", metavar="FILE", help="a true parameter set (YAML) instead of a random perturbation")
    s.add_argument("--pose-seed", type=int, default=1, metavar="S", help="seed of the poses and the noise (default 1)")
    s.add_argument("--noise-mm", type=float, default=0.02, metavar="MM", help="marker noise per axis, mm (default 0.02)")
    s.add_argument("--noise-deg", type=float, default=0.005, metavar="DEG", help="orientation noise per axis, deg (default 0.005)")
    s.add_argument("--positions-only", action="store_true", help="no orientation columns")
    s.add_argument("--no-quantisation", action="store_true", help="exact readings (no encoder counts)")
    s.add_argument("--out", required=True, metavar="DIR", help="output directory (replaced as a whole on success)")
    s.set_defaults(handler=run_simulate)
    i = ps.add_parser("identify", help="identify the per-leg geometry and encoder zeros (calibrated.yaml)")
    add_params_argument(i)
    i.add_argument("--measurements", required=True, metavar="FILE", help="measurement CSV (theta_11..theta_33, x_m, y_m, z_m[, qx..qw])")
    i.add_argument("--truth", metavar="FILE", help="the true set (truth.yaml of simulate): adds parameter_error_max")
    i.add_argument("--out", required=True, metavar="DIR", help="output directory (replaced as a whole on success)")
    i.set_defaults(handler=run_identify)
    e = ps.add_parser("evaluate", help="errors of a parameter set on a measurement CSV")
    add_params_argument(e)
    e.add_argument("--measurements", required=True, metavar="FILE", help="measurement CSV")
    e.add_argument("--out", required=True, metavar="DIR", help="output directory (replaced as a whole on success)")
    e.set_defaults(handler=run_evaluate)
    j = ps.add_parser("jig", help="the nine encoder zeros from the readings at the jig's configuration (Sec. X)")
    add_params_argument(j)
    j.add_argument("--readings", required=True, metavar="FILE", help="CSV theta_11..theta_33 (rad), one row: the readings at the jig")
    j.add_argument("--out", required=True, metavar="DIR", help="output directory (replaced as a whole on success)")
    j.set_defaults(handler=run_jig)
    pl = ps.add_parser("plan", help="feasible poses that maximise the observability index O1, beside random ones")
    add_params_argument(pl)
    pl.add_argument("--poses", type=bounded_int(4, 1000), required=True, metavar="N", help="number of poses")
    pl.add_argument("--candidates", type=bounded_int(4, 20000), metavar="M", help="random feasible candidates (default 10 N)")
    pl.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    pl.add_argument("--positions-only", action="store_true", help="plan for marker positions without orientations")
    pl.add_argument("--out", required=True, metavar="DIR", help="output directory (replaced as a whole on success)")
    pl.set_defaults(handler=run_plan)


def _truth_deviation(path, params):
    from ..calibration import sets
    from ..parameters import load_parameters

    truth = load_parameters(path, warn=False)
    if truth.geometry != params.geometry:
        from ..errors import InputError

        raise InputError(f"--truth {path}: its nominal geometry differs from --params {params.name}'s")
    return truth, sets.to_vector(truth.per_leg)


def run_simulate(args) -> int:
    """``sixplusthree calibrate simulate``: the simulate study
    (:data:`sixplusthree.calibration.simulate.SIMULATE`: a perturbed true robot and its
    measurements); returns 0."""
    from ..calibration import poses
    from ..calibration.simulate import SIMULATE, SimulateOptions
    from ..errors import InputError
    from ..parameters import load_parameters

    if (args.poses is None) == (args.poses_file is None):
        raise InputError("give --poses N (random feasible poses) or --poses-file FILE (of 'calibrate plan'), one of them")
    SimulateOptions(poses=args.poses or 4, noise_mm=args.noise_mm, noise_deg=args.noise_deg).validate()
    planned = poses.read_poses(args.poses_file) if args.poses_file else None
    truth = _truth_deviation(args.truth, load_parameters(args.params))[1] if args.truth else None
    opts = SimulateOptions(poses=planned if planned is not None else args.poses, truth=truth, perturb_seed=args.perturb_seed,
                           pose_seed=args.pose_seed, noise_mm=args.noise_mm, noise_deg=args.noise_deg,
                           quantise=not args.no_quantisation, orientation=not args.positions_only,
                           truth_source=f"calibrate simulate: {args.truth}" if args.truth else "")
    s = run_study_command(args, SIMULATE, opts)
    print(f"wrote {args.out}: {s['poses_count']} poses")
    return 0


def run_identify(args) -> int:
    """``sixplusthree calibrate identify``: identification from a measurement CSV; returns 0."""
    from ..calibration.identify import IDENTIFY, IdentifyOptions
    from ..calibration.measurements import read_measurements
    from ..model.loading import load_robot
    from ..parameters import load_parameters
    from ..study import run_study

    meas = read_measurements(args.measurements)
    params = load_parameters(args.params)
    truth = _truth_deviation(args.truth, params)[1] if args.truth else None
    s = run_study(IDENTIFY, load_robot(params), IdentifyOptions(meas, truth=truth), args.out, command=sys.argv)
    print(f"position error RMS {s['position_error_rms_before_m'] * 1e3:.4g} mm before, "
          f"{s['position_error_rms_after_m'] * 1e3:.4g} mm after ({s['poses_used']} poses, rank {s['identification_rank']}, "
          f"condition number {s['condition_number']:.4g}); unidentifiable: {', '.join(s['unidentifiable_parameters']) or 'none'}")
    print(f"wrote {args.out}")
    return 0


def run_evaluate(args) -> int:
    """``sixplusthree calibrate evaluate``: the evaluate study
    (:data:`sixplusthree.calibration.evaluate.EVALUATE`: errors of a parameter set on
    measurements); returns 0."""
    import math

    from ..calibration.evaluate import EVALUATE, EvaluateOptions
    from ..calibration.measurements import read_measurements

    s = run_study_command(args, EVALUATE, EvaluateOptions(read_measurements(args.measurements)))
    extra = f", orientation RMS {math.degrees(s['orientation_error_rms_rad']):.4g} deg" if "orientation_error_rms_rad" in s else ""
    print(f"{args.params} on {s['poses_count']} poses: position RMS {s['position_error_rms_m'] * 1e3:.4g} mm, "
          f"max {s['position_error_max_m'] * 1e3:.4g} mm{extra}")
    return 0


def run_plan(args) -> int:
    """``sixplusthree calibrate plan``: the plan study (:data:`sixplusthree.calibration.poses.PLAN`:
    planned and random feasible poses and their O1); returns 0."""
    from ..calibration.poses import PLAN, PlanOptions

    opts = PlanOptions(poses=args.poses, candidates=args.candidates, seed=args.seed, orientation=not args.positions_only)
    s = run_study_command(args, PLAN, opts)
    print(f"O1 {s['observability_index_planned']:.4g} planned, {s['observability_index_random']:.4g} random "
          f"(condition number {s['condition_number_planned']:.4g} vs {s['condition_number_random']:.4g}); wrote {args.out}")
    return 0


def run_jig(args) -> int:
    """``sixplusthree calibrate jig``: the jig study (:data:`sixplusthree.calibration.jig.JIG`:
    encoder zeros from the jig readings, a calibrated set); returns 0."""
    import math

    from ..calibration.jig import JIG, JigOptions, read_readings

    s = run_study_command(args, JIG, JigOptions(read_readings(args.readings)))
    print("encoder zeros (deg): " + " ".join(f"{math.degrees(z):.4f}" for z in s["encoder_zero_rad"]))
    print(f"wrote {args.out}")
    return 0
