"""``sixplusthree identify plan|simulate|estimate``: dynamic identification from encoder and
motor-torque logs (the masses, inertias and friction of the user's robot).

The parser imports nothing heavy: every handler imports Pinocchio, SciPy and matplotlib when run.
"""

from __future__ import annotations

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


def run_plan(args) -> int:
    """``sixplusthree identify plan``: check the flags, then the plan study
    (:data:`sixplusthree.identification.study.PLAN`: the excitation of small condition number,
    ``trajectory.csv`` and ``random_trajectory.csv``); returns 0."""
    from ..identification.plan import PlanOptions
    from ..identification.study import PLAN, PlanStudyOptions

    finite("--duration", [args.duration])
    finite("--rate-hz", [args.rate_hz])
    finite("--fundamental-hz", [args.fundamental_hz])
    opts = PlanStudyOptions(plan=PlanOptions(duration_s=args.duration, candidates=args.candidates, samples=args.samples,
                                             seed=args.seed, fundamental_target_hz=args.fundamental_hz),
                            rate_hz=args.rate_hz)
    s = run_study_command(args, PLAN, opts)
    print(f"condition number  {s['condition_number']:.4g} (random feasible: {s['random_condition_number']:.4g}), "
          f"{s['feasible_candidates']}/{s['candidates']} candidates feasible")
    print(f"wrote {args.out}")
    return 0


def run_simulate(args) -> int:
    """``sixplusthree identify simulate``: the simulate study
    (:data:`sixplusthree.identification.study.SIMULATE`: the motor-torque log of a trajectory on
    a robot with perturbed, known parameters, the true parameters beside it); returns 0."""
    from ..identification.log import read_trajectory
    from ..identification.study import SIMULATE, SimulateStudyOptions

    finite("--spread", [args.spread])
    SimulateStudyOptions(trajectory=None, spread=args.spread).validate()  # before reading the trajectory
    t, theta = read_trajectory(args.trajectory)
    truth = _read_truth(args.truth) if args.truth else None
    opts = SimulateStudyOptions(trajectory=(t, theta), params=str(args.params), truth=truth, truth_name=str(args.truth),
                                spread=args.spread, seed=args.seed, noise_free=args.noise_free)
    s = run_study_command(args, SIMULATE, opts)
    print(f"wrote {args.out}: {s['samples']} samples through the position controller and the plant "
          f"(tracking error max {s['tracking_error_max_rad']:.3g} rad)")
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
