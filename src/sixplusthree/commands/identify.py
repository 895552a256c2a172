"""``sixplusthree identify plan|simulate|estimate``: dynamic identification from encoder and
motor-torque logs (the masses, inertias and friction of the user's robot).

The parser imports nothing heavy: every handler imports Pinocchio, SciPy and matplotlib when run.
"""

from __future__ import annotations

import sys

from .common import add_params_argument, bounded_int, finite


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
            pi = _read_truth(args.truth, names)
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


def _read_truth(path, names):
    import numpy as np
    import yaml

    from ..errors import InputError

    try:
        with open(path, "rb") as f:
            d = yaml.safe_load(f.read(8 * 1024 * 1024).decode("utf-8"))
        par = d["parameters"]
        return np.array([float(par[n]) for n in names])
    except OSError as exc:
        raise InputError(f"--truth {str(path)!r}: cannot read ({exc.strerror or exc})") from None
    except (KeyError, TypeError, ValueError, AttributeError, UnicodeDecodeError, yaml.YAMLError) as exc:
        raise InputError(f"--truth {str(path)!r}: not a truth.yaml of this parameter set ({type(exc).__name__}: {str(exc)[:80]})") from None


def _figures(est, data, pred, base):
    import numpy as np
    from matplotlib.figure import Figure

    figs = {}
    fig = Figure(figsize=(12, 8))
    for k in range(9):
        ax = fig.add_subplot(3, 3, k + 1)
        ax.plot(data.t, data.tau[:, k], lw=1.0, label="measured (filtered)")
        ax.plot(data.t, pred[:, k], lw=0.8, ls="--", label="predicted")
        ax.set_title(f"motor {k // 3 + 1}{k % 3 + 1}")
        ax.set_xlabel("t (s)")
        ax.set_ylabel("N m")
    fig.axes[0].legend(fontsize=7)
    fig.tight_layout()
    figs["torques.png"] = fig
    fig = Figure(figsize=(12, 5))
    ax = fig.add_subplot(1, 1, 1)
    from ..identification.parameter_set import IDENTIFIABLE_REL_STD

    rel = np.abs(est.std) / np.maximum(np.abs(est.beta), 1e-300)
    ax.bar(np.arange(len(est.beta)), est.beta, yerr=3 * est.std, color=np.where(rel <= IDENTIFIABLE_REL_STD, "C0", "C3"))
    ax.set_xlabel("base parameter (row of base_parameters.csv)")
    ax.set_ylabel(f"value (SI), error bars 3 sigma; blue: identifiable (sigma <= {IDENTIFIABLE_REL_STD:.1%})")
    fig.tight_layout()
    figs["parameters.png"] = fig
    return figs


def run_estimate(args) -> int:
    """``sixplusthree identify estimate``: read a log, estimate the base parameters and friction by
    weighted least squares, make a physically consistent parameter set of them and write it with
    the torque residuals (N m), the recovery errors (with ``--truth``) and figures; returns 0."""
    import time

    import numpy as np
    import yaml

    from ..dynamics.grids import translational_grid
    from ..identification.consistent import consistent_parameters
    from ..identification.estimate import EstimateOptions, gravity_torques, regression_data, solve
    from ..identification.log import read_log
    from ..identification.parameter_set import IDENTIFIABLE_REL_STD, identified_document
    from ..identification.regressor import parameter_vector
    from ..io import OutputSet, csv_table, json_bytes, png_bytes

    finite("--cutoff-hz", [args.cutoff_hz])
    finite("--regression-rate-hz", [args.regression_rate_hz])
    finite("--differentiation-cutoff-hz", [args.differentiation_cutoff_hz])
    opts = EstimateOptions(cutoff_hz=args.cutoff_hz, differentiation_cutoff_hz=args.differentiation_cutoff_hz,
                           regression_rate_hz=args.regression_rate_hz)
    opts.validate()
    log = read_log(args.log)
    vlog = read_log(args.validation_log, "--validation-log") if args.validation_log else None
    with OutputSet.directory(args.out, kind="identify.estimate", command=sys.argv) as o:
        robot, R, base = _robot_and_base(args)
        t0 = time.perf_counter()
        data = regression_data(robot, log, base, opts, R)
        est = solve(data, base.names(), opts.weighted)
        seconds = time.perf_counter() - t0
        pred = (data.W @ est.beta).reshape(-1, 9)
        prior_pi = parameter_vector(R.model, robot, 0.0, 0.0)
        prior = base.from_full(prior_pi)
        cset = consistent_parameters(R.layout, base, est.beta, est.cov, prior_pi)
        rel_std = est.std / np.maximum(np.abs(est.beta), 1e-300)
        ident = rel_std <= IDENTIFIABLE_REL_STD
        summary = {
            "base_parameters": base.rank,
            "identifiable_base_parameters": int(ident.sum()),
            "samples": est.samples,
            "condition_number": est.condition_number,
            "torque_residual_rms_nm": {"per_motor": est.residual_rms_nm.tolist(), "overall": est.residual_rms_overall_nm},
            "estimation_time_s": seconds,
            "cutoff_hz": opts.cutoff_hz,
            "differentiation_cutoff_hz": opts.differentiation_cutoff_hz,
            "physical_consistency": "log-Cholesky parametrisation of every body's pseudo-inertia",
            "consistent_misfit_rms": cset.misfit_rms,
        }
        vdata = None
        if vlog is not None:
            vdata = regression_data(robot, vlog, base, opts, R)
            # the identified (consistent) set's prediction: the model a user loads
            v = np.sqrt(np.mean((vdata.tau - (vdata.W @ base.from_full(cset.pi)).reshape(-1, 9)) ** 2, axis=0))
            summary["validation_torque_residual_rms_nm"] = {"per_motor": v.tolist(), "overall": float(np.sqrt(np.mean(v**2)))}
        rows = None
        if args.truth:
            pi = _read_truth(args.truth, R.layout.names())
            bt = base.from_full(pi)
            # the noise level as the estimator sees it: the truth's residual on the filtered log
            summary["noise_rms_nm"] = float(np.sqrt(np.mean((data.tau.reshape(-1) - data.W @ bt) ** 2)))
            if vdata is not None:
                summary["validation_noise_rms_nm"] = float(np.sqrt(np.mean((vdata.tau.reshape(-1) - vdata.W @ bt) ** 2)))
            err = np.abs(est.beta - bt)
            rel = err / np.maximum(np.abs(bt), 1e-300)
            summary["base_parameter_error_rel_max"] = float(rel[ident].max()) if ident.any() else None
            summary["base_parameter_error_std_max"] = float(np.max(err / np.maximum(est.std, 1e-300)))
            summary["base_parameter_error_std_median"] = float(np.median(err / np.maximum(est.std, 1e-300)))
            grid = translational_grid(robot, 0.1)
            qs = grid.q[grid.ok]
            full_beta = base.from_full(cset.pi)
            dg = gravity_torques(R, base, full_beta, qs) - gravity_torques(R, base, bt, qs)
            summary["gravity_grid_poses"] = len(qs)
            summary["gravity_torque_error_max_nm"] = float(np.abs(dg).max())
            summary["gravity_torque_error_rms_nm"] = float(np.sqrt(np.mean(dg**2)))
            rows = {"name": est.names, "truth": bt, "estimate": est.beta, "std": est.std, "error_rel": rel,
                    "error_std": err / np.maximum(est.std, 1e-300), "identifiable": ident.astype(int)}
        doc = identified_document(args.params, R.layout, base, est, cset.pi, prior_pi, str(args.log))
        o.write("identified.yaml", yaml.safe_dump(doc, sort_keys=False, width=100000).encode())
        base_rows = {"name": est.names, "estimate": est.beta, "std": est.std, "prior": prior}
        o.write("base_parameters.csv", csv_table(rows or base_rows, fmt=".10g"))
        for name, fig in _figures(est, data, pred, base).items():
            o.write(name, png_bytes(fig))
        lines = ["# Dynamic identification", "",
                 f"- log: {len(log)} samples, {est.samples} rows per motor used (differentiation filter "
                 f"{opts.differentiation_cutoff_hz:g} Hz, parallel filter {opts.cutoff_hz:g} Hz, rows at "
                 f"{opts.regression_rate_hz:g} Hz)",
                 f"- base parameters: {base.rank}, identifiable (relative standard deviation <= "
                 f"{IDENTIFIABLE_REL_STD:.1%}): {int(ident.sum())}; condition number (unit-norm columns) {est.condition_number:.4g}",
                 f"- torque residual RMS {est.residual_rms_overall_nm:.4g} N m",
                 "- physical consistency: log-Cholesky parametrisation of every body's pseudo-inertia; the consistent set "
                 f"differs from the estimate by {cset.misfit_rms:.3g} (RMS of the whitened difference of the base parameters)"]
        for k in ("validation_torque_residual_rms_nm",):
            if k in summary:
                lines.append(f"- validation torque residual RMS {summary[k]['overall']:.4g} N m")
        for k, label in (("noise_rms_nm", "noise level (truth's residual) N m"), ("base_parameter_error_rel_max",
                         "largest relative error of an identifiable base parameter"),
                         ("base_parameter_error_std_max", "largest error of any base parameter, standard deviations"),
                         ("gravity_torque_error_max_nm", "largest gravity-torque error over the grid, N m")):
            if summary.get(k) is not None:
                lines.append(f"- {label}: {summary[k]:.4g}")
        lines += ["", "![torques](torques.png)", "", "![parameters](parameters.png)", ""]
        o.write("report.md", "\n".join(lines).encode())
        o.write("summary.json", json_bytes(summary))
    print(f"base parameters   {base.rank} ({int(ident.sum())} identifiable), condition number {est.condition_number:.4g}")
    print(f"torque residual   RMS {est.residual_rms_overall_nm:.4g} N m")
    if "validation_torque_residual_rms_nm" in summary:
        print(f"validation        RMS {summary['validation_torque_residual_rms_nm']['overall']:.4g} N m")
    if summary.get("base_parameter_error_rel_max") is not None:
        print(f"recovery          max relative error {summary['base_parameter_error_rel_max']:.3g} (identifiable), "
              f"max {summary['base_parameter_error_std_max']:.3g} standard deviations (all)")
    print(f"wrote {args.out}")
    return 0
