"""``sixplusthree identify plan|simulate|estimate``: dynamic identification from encoder and
motor-torque logs (the masses, inertias and friction of the user's robot).

The parser imports nothing heavy: every handler imports Pinocchio, SciPy and matplotlib when run.
"""

from __future__ import annotations

import sys

from .common import add_params_argument, bounded_int, finite, run_study_command


def register(sub) -> None:
    """Add the ``identify plan|simulate|estimate`` parser and its flags to the sub-parsers ``sub`` (handler set as a default)."""
    p = sub.add_parser("identify", help="identify the dynamic parameters from encoder and motor-torque logs",
                       description="Dynamic identification: plan an exciting trajectory, simulate its log, estimate "
                                   "the base parameters and friction from a log (CSV t_s, theta11_rad .., tau11_nm ..).")
    ps = p.add_subparsers(dest="identify_command", required=True, parser_class=type(p))
    a = ps.add_parser("plan", help="design a periodic excitation (Fourier series in pose and beta) of small condition number")
    add_params_argument(a)
    a.add_argument("--duration", type=float, default=20.0, metavar="S", help="length, s, in [2, 600] (default 20)")
    a.add_argument("--rate-hz", type=float, default=2000.0, metavar="F", help="control rate of trajectory.csv, Hz (default 2000)")
    a.add_argument("--candidates", type=bounded_int(2, 200), default=8, metavar="N", help="random candidates (default 8)")
    a.add_argument("--samples", type=bounded_int(20, 2000), default=60, metavar="N",
                   help="samples of one period for the condition number and the checks (default 60)")
    a.add_argument("--fundamental-hz", type=float, default=1.0, metavar="F",
                   help="fundamental frequency, Hz, rounded to whole periods of --duration (default 1; 5 harmonics)")
    a.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    a.add_argument("--out", required=True, metavar="DIR", help="output directory (replaced as a whole on success)")
    a.set_defaults(handler=run_plan)
    s = ps.add_parser("simulate", help="the log of a trajectory tracked by the position controller on the plant of a "
                                       "perturbed true model, with encoder quantisation and current noise")
    add_params_argument(s)
    s.add_argument("--trajectory", required=True, metavar="FILE", help="trajectory.csv of 'identify plan'")
    s.add_argument("--truth", metavar="FILE", help="truth.yaml of an earlier simulate (default: a new perturbed truth)")
    s.add_argument("--spread", type=float, default=0.2, metavar="D", help="truth: each body scaled by 1 +- D (default 0.2)")
    s.add_argument("--seed", type=int, default=0, help="random seed of the truth and the noise (default 0)")
    s.add_argument("--noise-free", action="store_true", help="no quantisation, no current noise")
    s.add_argument("--out", required=True, metavar="DIR", help="output directory (replaced as a whole on success)")
    s.set_defaults(handler=run_simulate)
    e = ps.add_parser("estimate", help="estimate the base parameters and friction from a log")
    add_params_argument(e)
    e.add_argument("--log", required=True, metavar="FILE", help="log CSV: t_s, theta11_rad .. theta33_rad, tau11_nm .. tau33_nm")
    e.add_argument("--validation-log", metavar="FILE", help="a second log for the validation residual")
    e.add_argument("--truth", metavar="FILE", help="truth.yaml of 'identify simulate' (adds the recovery errors)")
    e.add_argument("--cutoff-hz", type=float, default=15.0, metavar="F",
                   help="parallel filter of the regressor and the torques, zero-phase, Hz (default 15: three times the "
                        "planned excitation's bandwidth)")
    e.add_argument("--differentiation-cutoff-hz", type=float, default=40.0, metavar="F",
                   help="zero-phase filter of the encoder angles and torques before differentiation, Hz (default 40)")
    e.add_argument("--regression-rate-hz", type=float, default=100.0, metavar="F", help="rows per motor and second (default 100)")
    e.add_argument("--out", required=True, metavar="DIR", help="output directory (replaced as a whole on success)")
    e.set_defaults(handler=run_estimate)


def _robot_and_base(args):
    from ..identification.base import base_from_random_states
    from ..identification.regressor import ClosedLoopRegressor
    from ..model.loading import load_robot
    from ..parameters import load_parameters

    robot = load_robot(load_parameters(args.params))
    R = ClosedLoopRegressor(robot)
    return robot, R, base_from_random_states(R)


def run_plan(args) -> int:
    """``sixplusthree identify plan``: check the flags, design the excitation trajectory of small
    condition number and write ``trajectory.csv`` and its summary; returns 0."""
    import numpy as np

    from ..errors import InputError
    from ..identification.excitation import motor_angles
    from ..identification.log import THETA_COLUMNS
    from ..identification.plan import PlanOptions, plan_excitation
    from ..io import OutputSet, csv_table, json_bytes

    finite("--duration", [args.duration])
    finite("--rate-hz", [args.rate_hz])
    if not 100.0 <= args.rate_hz <= 10000.0:
        raise InputError(f"--rate-hz {args.rate_hz:g}: allowed [100, 10000] Hz")
    finite("--fundamental-hz", [args.fundamental_hz])
    opts = PlanOptions(duration_s=args.duration, candidates=args.candidates, samples=args.samples, seed=args.seed,
                       fundamental_target_hz=args.fundamental_hz)
    opts.validate()
    with OutputSet.directory(args.out, kind="identify.plan", command=sys.argv) as o:
        robot, R, base = _robot_and_base(args)
        plan = plan_excitation(robot, base, opts, R)
        t = np.arange(int(round(args.duration * args.rate_hz))) / args.rate_hz
        # the plan, and the random feasible candidate (the baseline; a second log for validation)
        for name, cand in (("trajectory.csv", plan.best), ("random_trajectory.csv", plan.random)):
            theta, _, ok = motor_angles(robot, cand.trajectory.evaluate(t)[0])
            if not ok.all():
                raise InputError(f"the {name[:-4].replace('_', ' ')} leaves the IK at t = {t[int(np.argmin(ok))]:.4f} s; use another --seed")
            cols = {"t_s": t} | {c: theta[:, k] for k, c in enumerate(THETA_COLUMNS)}
            o.write(name, csv_table(cols, fmt=".17g"))
        summary = {
            "condition_number": plan.best.condition_number,
            "random_condition_number": plan.random.condition_number,
            "candidates": len(plan.candidates),
            "feasible_candidates": sum(c.feasible for c in plan.candidates),
            "base_parameters": base.rank,
            "fundamental_hz": opts.fundamental_hz,
            "harmonics": opts.harmonics,
            "duration_s": float(args.duration),
            "rate_hz": float(args.rate_hz),
        }
        o.write("summary.json", json_bytes(summary))
    print(f"condition number  {summary['condition_number']:.4g} (random feasible: {summary['random_condition_number']:.4g}), "
          f"{summary['feasible_candidates']}/{summary['candidates']} candidates feasible")
    print(f"wrote {args.out}")
    return 0


def run_simulate(args) -> int:
    """``sixplusthree identify simulate``: the motor-torque log of a trajectory on a robot with
    perturbed (known) parameters, written with the true parameters beside it; returns 0."""
    import yaml

    from ..errors import InputError
    from ..identification import measurement as meas
    from ..identification.controlled import controlled_log
    from ..identification.log import read_trajectory
    from ..identification.parameter_set import dynamics_document
    from ..identification.regressor import COULOMB_SMOOTHING
    from ..io import OutputSet, json_bytes

    finite("--spread", [args.spread])
    if not 0.0 <= args.spread < 1.0:
        raise InputError(f"--spread {args.spread:g}: allowed [0, 1)")
    t, theta = read_trajectory(args.trajectory)
    with OutputSet.directory(args.out, kind="identify.simulate", command=sys.argv) as o:
        robot, R, _ = _robot_and_base(args)
        names = R.layout.names()
        if args.truth:
            from ..identification.study import truth_vector

            pi = truth_vector(_read_truth(args.truth), names, f"--truth {str(args.truth)!r}")
        else:
            pi = meas.perturbed_parameters(robot, args.spread, args.seed)
        truth_robot = meas.robot_with_parameters(robot, pi)
        log, extras = controlled_log(robot, truth_robot, pi, t, theta, noise=not args.noise_free, seed=args.seed + 1)
        noise = 0.0 if args.noise_free else meas.CURRENT_NOISE_A * meas.TORQUE_CONSTANT
        o.write("log.csv", log.csv())
        truth = {"parameters": {n: float(v) for n, v in zip(names, pi, strict=True)},
                 "coulomb_smoothing_rad_s": COULOMB_SMOOTHING,
                 "noise": {"torque_std_nm": noise, "current_std_a": 0.0 if args.noise_free else meas.CURRENT_NOISE_A,
                           "torque_constant_nm_a": meas.TORQUE_CONSTANT,
                           "encoder_counts": 0 if args.noise_free else int(robot.params.motor.encoder_counts)}}
        o.write("truth.yaml", yaml.safe_dump(truth, sort_keys=False).encode())
        # the truth as a loadable parameter set too (compare any study on it with the identified set)
        tdoc = dynamics_document(args.params, R.layout, pi, "truth", "The simulated true dynamics of identify simulate.")
        tdoc["sources"].update({f"dynamics.{n}": "simulated truth (identify simulate)" for n in names})
        o.write("truth_set.yaml", yaml.safe_dump(tdoc, sort_keys=False, width=100000).encode())
        o.write("summary.json", json_bytes({"samples": len(log), "duration_s": float(t[-1] - t[0]), "noise_rms_nm": noise,
                                            "tracking_error_max_rad": extras["tracking_error_max_rad"],
                                            "saturated_samples": extras["saturated_samples"]}))
    print(f"wrote {args.out}: {len(log)} samples through the position controller and the plant "
          f"(tracking error max {extras['tracking_error_max_rad']:.3g} rad)")
    return 0


def _read_truth(path) -> dict:
    """{name: value} (SI) of the ``parameters`` of a truth.yaml of ``identify simulate``."""
    import yaml

    from ..errors import InputError

    try:
        with open(path, "rb") as f:
            d = yaml.safe_load(f.read(8 * 1024 * 1024).decode("utf-8"))
        par = d["parameters"]
        return {str(n): float(v) for n, v in par.items()}
    except OSError as exc:
        raise InputError(f"--truth {str(path)!r}: cannot read ({exc.strerror or exc})") from None
    except (KeyError, TypeError, ValueError, AttributeError, UnicodeDecodeError, yaml.YAMLError) as exc:
        raise InputError(f"--truth {str(path)!r}: not a truth.yaml of this parameter set ({type(exc).__name__}: {str(exc)[:80]})") from None


def run_estimate(args) -> int:
    """``sixplusthree identify estimate``: read the logs and the truth, then the estimate study
    (:data:`sixplusthree.identification.study.ESTIMATE`: base parameters and friction by weighted
    least squares, the physically consistent identified set, the validation residual and, with
    ``--truth``, the recovery errors and figures); returns 0."""
    from ..identification.estimate import EstimateOptions
    from ..identification.log import read_log
    from ..identification.study import ESTIMATE, EstimateStudyOptions

    finite("--cutoff-hz", [args.cutoff_hz])
    finite("--regression-rate-hz", [args.regression_rate_hz])
    finite("--differentiation-cutoff-hz", [args.differentiation_cutoff_hz])
    eo = EstimateOptions(cutoff_hz=args.cutoff_hz, differentiation_cutoff_hz=args.differentiation_cutoff_hz,
                         regression_rate_hz=args.regression_rate_hz)
    eo.validate()
    log = read_log(args.log)
    vlog = read_log(args.validation_log, "--validation-log") if args.validation_log else None
    truth = _read_truth(args.truth) if args.truth else None
    opts = EstimateStudyOptions(log=log, params=str(args.params), validation_log=vlog, truth=truth, truth_name=str(args.truth), estimate=eo,
                                log_name=str(args.log))
    s = run_study_command(args, ESTIMATE, opts)
    print(f"base parameters   {s['base_parameters']} ({s['identifiable_base_parameters']} identifiable), "
          f"condition number {s['condition_number']:.4g}")
    print(f"torque residual   RMS {s['torque_residual_rms_nm']['overall']:.4g} N m")
    if "validation_torque_residual_rms_nm" in s:
        print(f"validation        RMS {s['validation_torque_residual_rms_nm']['overall']:.4g} N m")
    if s.get("base_parameter_error_rel_max") is not None:
        print(f"recovery          max relative error {s['base_parameter_error_rel_max']:.3g} (identifiable), "
              f"max {s['base_parameter_error_std_max']:.3g} standard deviations (all)")
    print(f"wrote {args.out}")
    return 0
