"""``sixplusthree calibrate simulate|identify|evaluate``: kinematic calibration of a built robot
(per-leg geometry, encoder zeros) from measured poses (docs/calibration.md).

The parser imports nothing heavy: every handler imports Pinocchio, SciPy and matplotlib when run.
"""

from __future__ import annotations

import sys

from .common import add_params_argument, bounded_int, finite


def register(sub) -> None:
    """Add the ``calibrate simulate|identify|evaluate`` parser and its flags to ``sub``."""
    p = sub.add_parser("calibrate", help="kinematic calibration: per-leg geometry and encoder zeros from measured poses",
                       description="Kinematic calibration: simulate measurements of a perturbed robot, identify the "
                                   "per-leg geometry and encoder zeros from a measurement CSV, evaluate any set on one.")
    ps = p.add_subparsers(dest="calibrate_command", required=True, parser_class=type(p))
    s = ps.add_parser("simulate", help="measurements of a perturbed true robot (truth.yaml, measurements.csv)")
    add_params_argument(s)
    s.add_argument("--poses", type=bounded_int(4, 5000), required=True, metavar="N", help="number of poses")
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


def _truth_deviation(path, params):
    from ..calibration import sets
    from ..parameters import load_parameters

    truth = load_parameters(path, warn=False)
    if truth.geometry != params.geometry:
        from ..errors import InputError

        raise InputError(f"--truth {path}: its nominal geometry differs from --params {params.name}'s")
    return truth, sets.to_vector(truth.per_leg)


def run_simulate(args) -> int:
    """``sixplusthree calibrate simulate``: a perturbed true robot and its measurements; returns 0."""
    import numpy as np

    from ..calibration import measurements as M
    from ..calibration import model as MO
    from ..calibration import poses, sets
    from ..errors import InputError
    from ..geometry import RobotGeometry
    from ..io import OutputSet, json_bytes
    from ..model.loading import load_robot
    from ..parameters import load_parameters

    finite("--noise-mm", [args.noise_mm])
    finite("--noise-deg", [args.noise_deg])
    if not 0.0 <= args.noise_mm <= 10.0:
        raise InputError(f"--noise-mm {args.noise_mm:g}: allowed [0, 10] mm")
    if not 0.0 <= args.noise_deg <= 5.0:
        raise InputError(f"--noise-deg {args.noise_deg:g}: allowed [0, 5] deg")
    params = load_parameters(args.params)
    with OutputSet.directory(args.out, kind="calibrate.simulate", command=sys.argv) as o:
        if args.truth:
            _, dev = _truth_deviation(args.truth, params)
        else:
            dev = sets.random_deviation(np.random.default_rng(args.perturb_seed))
            names = sets.names()
            dev[[names.index(n) for n in MO.FRAME_FIXED]] = 0.0  # the frames are defined by these
        truth = RobotGeometry.from_parameters(sets.with_per_leg(params, dev))
        rng = np.random.default_rng(args.pose_seed)
        setup = M.simulated_setup(np.random.default_rng(args.perturb_seed + 1000))
        P = poses.random_feasible(load_robot(params), args.poses, rng)
        counts = 0 if args.no_quantisation else params.motor.encoder_counts
        meas = M.simulate(truth, setup, P.p, P.Q, P.beta, counts, rng, args.noise_mm * 1e-3,
                          np.deg2rad(args.noise_deg), orientation=not args.positions_only)
        o.write("truth.yaml", sets.parameter_text(params, dev, "truth", f"the simulated true robot of {params.name}",
                                                  f"calibrate simulate: random perturbation, seed {args.perturb_seed}"
                                                  if not args.truth else f"calibrate simulate: {args.truth}"))
        o.write("measurements.csv", meas.csv())
        o.write("poses.csv", P.csv())
        summary = {"poses": len(meas), "noise_m": args.noise_mm * 1e-3, "noise_rad": float(np.deg2rad(args.noise_deg)),
                   "encoder_counts": int(counts), "positions_only": bool(args.positions_only),
                   "setup": {n: float(v) for n, v in zip(M.SETUP_NAMES, setup.vector, strict=True)}}
        o.write("summary.json", json_bytes(summary))
    print(f"wrote {args.out}: {len(meas)} poses")
    return 0


def run_identify(args) -> int:
    """``sixplusthree calibrate identify``: identification from a measurement CSV; returns 0."""
    from ..calibration.identify import IDENTIFY, IdentifyOptions
    from ..calibration.measurements import read_measurements
    from ..parameters import load_parameters
    from ..study import run_study

    meas = read_measurements(args.measurements)
    params = load_parameters(args.params)
    truth = _truth_deviation(args.truth, params)[1] if args.truth else None
    s = run_study(IDENTIFY, None, IdentifyOptions(params, meas, truth=truth), args.out, command=sys.argv)
    print(f"position error RMS {s['position_error_rms_before_m'] * 1e3:.4g} mm before, "
          f"{s['position_error_rms_after_m'] * 1e3:.4g} mm after ({s['poses_used']} poses, rank {s['rank']}, "
          f"condition number {s['condition_number']:.4g}); unidentifiable: {', '.join(s['unidentifiable_parameters']) or 'none'}")
    print(f"wrote {args.out}")
    return 0


def run_evaluate(args) -> int:
    """``sixplusthree calibrate evaluate``: errors of a parameter set on measurements; returns 0."""
    from ..calibration.evaluate import evaluate
    from ..calibration.measurements import read_measurements
    from ..geometry import RobotGeometry
    from ..io import OutputSet, json_bytes
    from ..parameters import load_parameters

    meas = read_measurements(args.measurements)
    params = load_parameters(args.params)
    with OutputSet.directory(args.out, kind="calibrate.evaluate", command=sys.argv) as o:
        err = evaluate(RobotGeometry.from_parameters(params), meas, beta_limits=params.redundancy.beta_limits)
        s = err.summary()
        o.write("summary.json", json_bytes(s))
    extra = f", orientation RMS {s['orientation_error_rms_rad'] * 180 / 3.141592653589793:.4g} deg" if "orientation_error_rms_rad" in s else ""
    print(f"{params.name} on {s['poses']} poses: position RMS {s['position_error_rms_m'] * 1e3:.4g} mm, "
          f"max {s['position_error_max_m'] * 1e3:.4g} mm{extra}")
    return 0
