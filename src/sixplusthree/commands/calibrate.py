"""``sixplusthree calibrate simulate|identify|evaluate``: kinematic calibration of a built robot
(per-leg geometry, encoder zeros) from measured poses (docs/calibration.md).

The parser imports nothing heavy: every handler imports Pinocchio, SciPy and matplotlib when run.
"""

from __future__ import annotations

import sys

from .common import add_params_argument, bounded_int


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

    M.check_simulation_inputs(args.noise_mm, args.noise_deg, args.poses)
    if (args.poses is None) == (args.poses_file is None):
        raise InputError("give --poses N (random feasible poses) or --poses-file FILE (of 'calibrate plan'), one of them")
    planned = poses.read_poses(args.poses_file) if args.poses_file else None
    params = load_parameters(args.params)
    with OutputSet.directory(args.out, kind="calibrate.simulate", command=sys.argv) as o:
        if args.truth:
            _, dev = _truth_deviation(args.truth, params)
        else:
            dev = MO.random_truth(np.random.default_rng(args.perturb_seed))
        truth = RobotGeometry.from_parameters(sets.with_per_leg(params, dev))
        rng = np.random.default_rng(args.pose_seed)
        setup = M.simulated_setup(np.random.default_rng(args.perturb_seed + 1000))
        P = planned if planned is not None else poses.random_feasible(load_robot(params), args.poses, rng)
        counts = 0 if args.no_quantisation else params.motor.encoder_counts
        meas = M.simulate(truth, setup, P.p, P.Q, P.beta, counts, rng, args.noise_mm * 1e-3,
                          np.deg2rad(args.noise_deg), orientation=not args.positions_only)
        o.write("truth.yaml", sets.parameter_text(params, dev, "truth", f"the simulated true robot of {params.name}",
                                                  f"calibrate simulate: random perturbation, seed {args.perturb_seed}"
                                                  if not args.truth else f"calibrate simulate: {args.truth}"))
        o.write("measurements.csv", meas.csv())
        o.write("poses.csv", P.csv())
        summary = {"poses_count": len(meas), "noise_m": args.noise_mm * 1e-3, "noise_rad": float(np.deg2rad(args.noise_deg)),
                   "encoder_counts": int(counts), "positions_only": bool(args.positions_only),
                   "setup": {MO.unit_name(n): float(v) for n, v in zip(M.SETUP_NAMES, setup.vector, strict=True)}}
        o.write("summary.json", json_bytes(summary))
    print(f"wrote {args.out}: {len(meas)} poses")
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
    print(f"{params.name} on {s['poses_count']} poses: position RMS {s['position_error_rms_m'] * 1e3:.4g} mm, "
          f"max {s['position_error_max_m'] * 1e3:.4g} mm{extra}")
    return 0


def run_plan(args) -> int:
    """``sixplusthree calibrate plan``: planned and random feasible poses and their O1; returns 0."""
    import numpy as np

    from ..calibration.poses import plan
    from ..io import OutputSet, json_bytes
    from ..model.loading import load_robot
    from ..parameters import load_parameters

    params = load_parameters(args.params)
    with OutputSet.directory(args.out, kind="calibrate.plan", command=sys.argv) as o:
        res = plan(load_robot(params), args.poses, np.random.default_rng(args.seed), args.candidates,
                   orientation=not args.positions_only)
        o.write("poses.csv", res.planned.csv())
        o.write("random_poses.csv", res.random.csv())
        s = res.summary()
        o.write("summary.json", json_bytes(s))
    print(f"O1 {s['observability_index_planned']:.4g} planned, {s['observability_index_random']:.4g} random "
          f"(condition number {s['condition_number_planned']:.4g} vs {s['condition_number_random']:.4g}); wrote {args.out}")
    return 0


def run_jig(args) -> int:
    """``sixplusthree calibrate jig``: encoder zeros from the jig readings, a calibrated set; returns 0."""
    import dataclasses

    import numpy as np

    from ..calibration import jig, sets
    from ..io import OutputSet, json_bytes
    from ..parameters import load_parameters

    readings = jig.read_readings(args.readings)
    params = load_parameters(args.params)
    zeros = jig.encoder_zeros(params, readings)
    dev = sets.to_vector(params.per_leg)
    dev[np.array(sets.kind_of()) == "encoder_zero"] = zeros
    pl = sets.from_vector(dev)
    with OutputSet.directory(args.out, kind="calibrate.jig", command=sys.argv) as o:
        o.write("calibrated.yaml", sets.parameter_text(
            dataclasses.replace(params), pl, "jig_calibrated", f"{params.name} with the encoder zeros of the jig (Sec. X)",
            "calibrate jig: encoder zeros = readings at the jig - IK joint angles of the jig's configuration"))
        s = {"encoder_zero_rad": [float(z) for z in zeros],
             "jig_joint_angles_rad": [float(v) for v in jig.jig_joint_angles(params)],
             "quantisation_step_rad": 2.0 * np.pi / params.motor.encoder_counts}
        o.write("summary.json", json_bytes(s))
    print("encoder zeros (deg): " + " ".join(f"{np.degrees(z):.4f}" for z in zeros))
    print(f"wrote {args.out}")
    return 0
