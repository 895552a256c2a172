"""The dynamic-identification study (``sixplusthree identify estimate``) in the toolkit's one
study shape (:mod:`sixplusthree.study`): the options hold the logs already read (a
:class:`~.log.MotorLog` each) and the estimator's cut-offs; ``compute`` estimates the base
parameters and friction (:mod:`.estimate`), makes the physically consistent full set
(:mod:`.consistent`) and, given a second log and a truth, the validation residual and the
recovery errors (gravity torques over the translational grid included); ``write`` writes
``identified.yaml`` (a loadable parameter set), ``base_parameters.csv``, ``torques.png``,
``parameters.png`` and ``report.md``; :func:`~sixplusthree.study.run_study` writes
``summary.json`` last. Torques in N m, everything SI."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ..study import Study
from .estimate import EstimateOptions
from .log import MotorLog

if TYPE_CHECKING:
    from ..model.loading import Robot

#: grid step (m) of the translational grid the gravity torques of the recovered model are
#: compared with the truth's on
GRAVITY_GRID_STEP_M = 0.1


@dataclass(frozen=True)
class EstimateStudyOptions:
    """The log, optionally a validation log and the true parameters (``identify simulate``'s
    truth.yaml: {name: value}, SI, named as the regressor's layout), the estimator's options, the prior's
    parameter set (a name or file: the identified set is that file plus a ``dynamics`` section)
    and the log's name for the set's description."""

    log: MotorLog
    params: str = "prototype"
    validation_log: MotorLog | None = None
    truth: dict[str, float] | None = None  # {regressor parameter name: value} of truth.yaml
    truth_name: str = "--truth"
    estimate: EstimateOptions = field(default_factory=EstimateOptions)
    log_name: str = "a log"

    def validate(self) -> None:
        """The estimator's cut-offs and rates (InputError naming the flag)."""
        self.estimate.validate()


@dataclass
class EstimateStudyResult:
    """Everything the estimate study writes; ``summary()`` holds the numbers (N m, s, SI)."""

    options: EstimateStudyOptions
    base: Any  # BaseParameters
    layout: Any  # ParameterLayout
    est: Any  # Estimate
    data: Any  # RegressionData of the log
    prior: np.ndarray  # base parameters of the prior set
    prior_pi: np.ndarray  # full parameter vector of the prior set
    consistent: Any  # the physically consistent full set (.pi, .misfit_rms)
    identifiable: np.ndarray  # (r,) bool, relative standard deviation within IDENTIFIABLE_REL_STD
    seconds: float
    extra: dict = field(default_factory=dict)  # validation and recovery numbers
    truth_rows: dict | None = None  # per base parameter: truth, estimate, errors (with a truth)

    def summary(self) -> dict:
        """base_parameters (count), identifiable_base_parameters, samples, condition_number,
        torque_residual_rms_nm (per motor and overall), estimation_time_s, the cut-offs, the
        physical-consistency method and misfit; with a validation log
        validation_torque_residual_rms_nm; with a truth noise_rms_nm, base_parameter_error_rel_max,
        ..._std_max / _std_median and the gravity-torque errors over the grid."""
        est, o = self.est, self.options.estimate
        s = {
            "base_parameters": self.base.rank,
            "identifiable_base_parameters": int(self.identifiable.sum()),
            "samples": est.samples,
            "condition_number": est.condition_number,
            "torque_residual_rms_nm": {"per_motor": est.residual_rms_nm.tolist(), "overall": est.residual_rms_overall_nm},
            "estimation_time_s": self.seconds,
            "cutoff_hz": o.cutoff_hz,
            "differentiation_cutoff_hz": o.differentiation_cutoff_hz,
            "physical_consistency": "log-Cholesky parametrisation of every body's pseudo-inertia",
            "consistent_misfit_rms": self.consistent.misfit_rms,
        }
        return s | self.extra


def truth_vector(truth: dict[str, float], names: list[str], source: str = "--truth") -> np.ndarray:
    """The full parameter vector (the regressor's layout ``names``) of a truth mapping; an
    InputError naming ``source`` when a parameter is missing (a truth of another set)."""
    from ..errors import InputError

    missing = [n for n in names if n not in truth]
    if missing:
        raise InputError(f"{source}: not a truth.yaml of this parameter set ({len(missing)} parameters missing, e.g. {missing[0]!r})")
    return np.array([truth[n] for n in names])


def compute(robot: Robot, options: EstimateStudyOptions, progress: bool = False) -> EstimateStudyResult:
    """Estimate, make consistent, validate and (with a truth) compare; see the module doc."""
    import time

    from ..dynamics.grids import translational_grid
    from .base import base_from_random_states
    from .consistent import consistent_parameters
    from .estimate import gravity_torques, regression_data, solve
    from .parameter_set import IDENTIFIABLE_REL_STD
    from .regressor import ClosedLoopRegressor, parameter_vector

    R = ClosedLoopRegressor(robot)
    base = base_from_random_states(R)
    opts = options.estimate
    t0 = time.perf_counter()
    data = regression_data(robot, options.log, base, opts, R)
    est = solve(data, base.names(), opts.weighted)
    seconds = time.perf_counter() - t0
    prior_pi = parameter_vector(R.model, robot, 0.0, 0.0)
    cset = consistent_parameters(R.layout, base, est.beta, est.cov, prior_pi)
    ident = est.std / np.maximum(np.abs(est.beta), 1e-300) <= IDENTIFIABLE_REL_STD
    extra: dict = {}
    vdata = None
    if options.validation_log is not None:
        vdata = regression_data(robot, options.validation_log, base, opts, R)
        # the identified (consistent) set's prediction: the model a user loads
        v = np.sqrt(np.mean((vdata.tau - (vdata.W @ base.from_full(cset.pi)).reshape(-1, 9)) ** 2, axis=0))
        extra["validation_torque_residual_rms_nm"] = {"per_motor": v.tolist(), "overall": float(np.sqrt(np.mean(v**2)))}
    rows = None
    if options.truth is not None:
        bt = base.from_full(truth_vector(options.truth, R.layout.names(), f"--truth {options.truth_name!r}"))
        # the noise level as the estimator sees it: the truth's residual on the filtered log
        extra["noise_rms_nm"] = float(np.sqrt(np.mean((data.tau.reshape(-1) - data.W @ bt) ** 2)))
        if vdata is not None:
            extra["validation_noise_rms_nm"] = float(np.sqrt(np.mean((vdata.tau.reshape(-1) - vdata.W @ bt) ** 2)))
        err = np.abs(est.beta - bt)
        rel = err / np.maximum(np.abs(bt), 1e-300)
        in_std = err / np.maximum(est.std, 1e-300)
        extra["base_parameter_error_rel_max"] = float(rel[ident].max()) if ident.any() else None
        extra["base_parameter_error_std_max"] = float(np.max(in_std))
        extra["base_parameter_error_std_median"] = float(np.median(in_std))
        grid = translational_grid(robot, GRAVITY_GRID_STEP_M)
        qs = grid.q[grid.ok]
        dg = gravity_torques(R, base, base.from_full(cset.pi), qs) - gravity_torques(R, base, bt, qs)
        extra["gravity_grid_poses"] = len(qs)
        extra["gravity_torque_error_max_nm"] = float(np.abs(dg).max())
        extra["gravity_torque_error_rms_nm"] = float(np.sqrt(np.mean(dg**2)))
        rows = {"name": est.names, "truth": bt, "estimate": est.beta, "std": est.std, "error_rel": rel,
                "error_std": in_std, "identifiable": ident.astype(int)}
    return EstimateStudyResult(options=options, base=base, layout=R.layout, est=est, data=data, prior=base.from_full(prior_pi),
                               prior_pi=prior_pi, consistent=cset, identifiable=ident, seconds=seconds, extra=extra,
                               truth_rows=rows)


def _figures(res: EstimateStudyResult) -> dict:
    from matplotlib.figure import Figure

    from .parameter_set import IDENTIFIABLE_REL_STD

    est, data = res.est, res.data
    pred = (data.W @ est.beta).reshape(-1, 9)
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
    rel = np.abs(est.std) / np.maximum(np.abs(est.beta), 1e-300)
    ax.bar(np.arange(len(est.beta)), est.beta, yerr=3 * est.std, color=np.where(rel <= IDENTIFIABLE_REL_STD, "C0", "C3"))
    ax.set_xlabel("base parameter (row of base_parameters.csv)")
    ax.set_ylabel(f"value (SI), error bars 3 sigma; blue: identifiable (sigma <= {IDENTIFIABLE_REL_STD:.1%})")
    fig.tight_layout()
    figs["parameters.png"] = fig
    return figs


def write(res: EstimateStudyResult, out) -> None:
    """identified.yaml, base_parameters.csv, torques.png, parameters.png, report.md."""
    import yaml

    from ..io import csv_table, png_bytes
    from .parameter_set import IDENTIFIABLE_REL_STD, identified_document

    o, est, s = res.options, res.est, res.summary()
    doc = identified_document(o.params, res.layout, res.base, est, res.consistent.pi, res.prior_pi, o.log_name)
    out.write("identified.yaml", yaml.safe_dump(doc, sort_keys=False, width=100000).encode())
    base_rows = {"name": est.names, "estimate": est.beta, "std": est.std, "prior": res.prior}
    out.write("base_parameters.csv", csv_table(res.truth_rows or base_rows, fmt=".10g"))
    for name, fig in _figures(res).items():
        out.write(name, png_bytes(fig))
    eo = o.estimate
    lines = ["# Dynamic identification", "",
             f"- log: {len(o.log)} samples, {est.samples} rows per motor used (differentiation filter "
             f"{eo.differentiation_cutoff_hz:g} Hz, parallel filter {eo.cutoff_hz:g} Hz, rows at "
             f"{eo.regression_rate_hz:g} Hz)",
             f"- base parameters: {res.base.rank}, identifiable (relative standard deviation <= "
             f"{IDENTIFIABLE_REL_STD:.1%}): {int(res.identifiable.sum())}; condition number (unit-norm columns) {est.condition_number:.4g}",
             f"- torque residual RMS {est.residual_rms_overall_nm:.4g} N m",
             "- physical consistency: log-Cholesky parametrisation of every body's pseudo-inertia; the consistent set "
             f"differs from the estimate by {res.consistent.misfit_rms:.3g} (RMS of the whitened difference of the base parameters)"]
    if "validation_torque_residual_rms_nm" in s:
        lines.append(f"- validation torque residual RMS {s['validation_torque_residual_rms_nm']['overall']:.4g} N m")
    for k, label in (("noise_rms_nm", "noise level (truth's residual) N m"), ("base_parameter_error_rel_max",
                     "largest relative error of an identifiable base parameter"),
                     ("base_parameter_error_std_max", "largest error of any base parameter, standard deviations"),
                     ("gravity_torque_error_max_nm", "largest gravity-torque error over the grid, N m")):
        if s.get(k) is not None:
            lines.append(f"- {label}: {s[k]:.4g}")
    lines += ["", "![torques](torques.png)", "", "![parameters](parameters.png)", ""]
    out.write("report.md", "\n".join(lines).encode())


ESTIMATE = Study("identify.estimate", "Dynamic identification from a motor log (Sec. X-B)", EstimateStudyOptions, compute, write)


# ------------------------------------------------------------------------- the excitation plan
@dataclass(frozen=True)
class PlanStudyOptions:
    """The excitation design's options (:class:`~.plan.PlanOptions`) and the rate (Hz) at which
    ``trajectory.csv`` (and ``random_trajectory.csv``, the random feasible candidate: a baseline
    and a second log for validation) sample the motor angles."""

    plan: Any = None  # PlanOptions (None: the defaults)
    rate_hz: float = 2000.0

    def validate(self) -> None:
        """The plan's options and the rate in [100, 10000] Hz (InputError naming the flag)."""
        from ..errors import InputError

        if not (np.isfinite(self.rate_hz) and 100.0 <= self.rate_hz <= 10000.0):
            raise InputError(f"--rate-hz {self.rate_hz:g}: allowed [100, 10000] Hz")
        self.plan_options().validate()

    def plan_options(self):
        """The :class:`~.plan.PlanOptions` (the defaults when none were given)."""
        from .plan import PlanOptions

        return self.plan if self.plan is not None else PlanOptions()


@dataclass
class PlanStudyResult:
    """The plan, its base parameters and the sampled motor angles of the two trajectories."""

    options: PlanStudyOptions
    plan: Any  # Plan
    base_rank: int
    t: np.ndarray  # (N,) s
    trajectories: dict  # file name -> (N, 9) motor angles, rad

    def summary(self) -> dict:
        """condition_number (planned), random_condition_number, candidates, feasible_candidates,
        base_parameters, fundamental_hz, harmonics, duration_s, rate_hz."""
        po = self.options.plan_options()
        return {"condition_number": self.plan.best.condition_number,
                "random_condition_number": self.plan.random.condition_number,
                "candidates": len(self.plan.candidates),
                "feasible_candidates": sum(c.feasible for c in self.plan.candidates),
                "base_parameters": self.base_rank,
                "fundamental_hz": po.fundamental_hz,
                "harmonics": po.harmonics,
                "duration_s": float(po.duration_s),
                "rate_hz": float(self.options.rate_hz)}


def compute_plan(robot: Robot, options: PlanStudyOptions, progress: bool = False) -> PlanStudyResult:
    """Design the excitation (:func:`~.plan.plan_excitation`) and sample the planned and the
    random trajectory at the rate; InputError when one leaves the IK."""
    from ..errors import InputError
    from .base import base_from_random_states
    from .excitation import motor_angles
    from .plan import plan_excitation
    from .regressor import ClosedLoopRegressor

    po = options.plan_options()
    R = ClosedLoopRegressor(robot)
    base = base_from_random_states(R)
    plan = plan_excitation(robot, base, po, R)
    t = np.arange(int(round(po.duration_s * options.rate_hz))) / options.rate_hz
    trajectories = {}
    for name, cand in (("trajectory.csv", plan.best), ("random_trajectory.csv", plan.random)):
        theta, _, ok = motor_angles(robot, cand.trajectory.evaluate(t)[0])
        if not ok.all():
            raise InputError(f"the {name[:-4].replace('_', ' ')} leaves the IK at t = {t[int(np.argmin(ok))]:.4f} s; use another --seed")
        trajectories[name] = theta
    return PlanStudyResult(options, plan, base.rank, t, trajectories)


def write_plan(res: PlanStudyResult, out) -> None:
    """trajectory.csv and random_trajectory.csv: t_s and the nine motor angles (rad)."""
    from ..io import csv_table
    from .log import THETA_COLUMNS

    for name, theta in res.trajectories.items():
        out.write(name, csv_table({"t_s": res.t} | {c: theta[:, k] for k, c in enumerate(THETA_COLUMNS)}, fmt=".17g"))


PLAN = Study("identify.plan", "Excitation trajectory for the dynamic identification", PlanStudyOptions, compute_plan, write_plan)


# ------------------------------------------------------------------------- the simulated log
@dataclass(frozen=True)
class SimulateStudyOptions:
    """A motor trajectory ``(t, theta)``: times (N,) s and angles (N, 9) rad, e.g. of ``trajectory.csv``; the
    truth (a {name: value} mapping of an earlier truth.yaml, or None: each body of the prior
    scaled by 1 +- ``spread``), the seed, whether the log is noise-free, and the prior's parameter
    set (name or file) for ``truth_set.yaml``."""

    trajectory: tuple[np.ndarray, np.ndarray]
    params: str = "prototype"
    truth: dict[str, float] | None = None
    truth_name: str = "--truth"
    spread: float = 0.2
    seed: int = 0
    noise_free: bool = False

    def validate(self) -> None:
        """spread in [0, 1) (InputError naming --spread)."""
        from ..errors import InputError

        if not (np.isfinite(self.spread) and 0.0 <= self.spread < 1.0):
            raise InputError(f"--spread {self.spread:g}: allowed [0, 1)")


@dataclass
class SimulateStudyResult:
    """The measured log, the truth's parameters (regressor layout), the noise and the run's extras."""

    options: SimulateStudyOptions
    log: MotorLog
    names: list[str]
    pi: np.ndarray
    layout: Any
    encoder_counts: int
    extras: dict

    @property
    def noise_nm(self) -> float:
        """Standard deviation of the torque noise, N m (current noise times the torque constant)."""
        from . import measurement as meas

        return 0.0 if self.options.noise_free else meas.CURRENT_NOISE_A * meas.TORQUE_CONSTANT

    def summary(self) -> dict:
        """samples, duration_s, noise_rms_nm, tracking_error_max_rad, saturated_samples."""
        t = self.options.trajectory[0]
        return {"samples": len(self.log), "duration_s": float(t[-1] - t[0]), "noise_rms_nm": self.noise_nm,
                "tracking_error_max_rad": self.extras["tracking_error_max_rad"],
                "saturated_samples": self.extras["saturated_samples"]}


def compute_simulate(robot: Robot, options: SimulateStudyOptions, progress: bool = False) -> SimulateStudyResult:
    """The log of the trajectory tracked by the prior's position controller on the plant of the
    truth (:func:`~.controlled.controlled_log`)."""
    from . import measurement as meas
    from .controlled import controlled_log
    from .regressor import ClosedLoopRegressor

    R = ClosedLoopRegressor(robot)
    names = R.layout.names()
    if options.truth is not None:
        pi = truth_vector(options.truth, names, f"--truth {options.truth_name!r}")
    else:
        pi = meas.perturbed_parameters(robot, options.spread, options.seed)
    truth_robot = meas.robot_with_parameters(robot, pi)
    t, theta = options.trajectory
    log, extras = controlled_log(robot, truth_robot, pi, t, theta, noise=not options.noise_free,
                                 seed=options.seed + 1)
    counts = 0 if options.noise_free else int(robot.params.motor.encoder_counts)
    return SimulateStudyResult(options, log, names, pi, R.layout, counts, extras)


def write_simulate(res: SimulateStudyResult, out) -> None:
    """log.csv, truth.yaml (the parameters and the noise model) and truth_set.yaml (the truth as
    a loadable parameter set)."""
    import yaml

    from . import measurement as meas
    from .parameter_set import dynamics_document
    from .regressor import COULOMB_SMOOTHING

    o = res.options
    out.write("log.csv", res.log.csv())
    truth = {"parameters": {n: float(v) for n, v in zip(res.names, res.pi, strict=True)},
             "coulomb_smoothing_rad_s": COULOMB_SMOOTHING,
             "noise": {"torque_std_nm": res.noise_nm, "current_std_a": 0.0 if o.noise_free else meas.CURRENT_NOISE_A,
                       "torque_constant_nm_a": meas.TORQUE_CONSTANT, "encoder_counts": res.encoder_counts}}
    out.write("truth.yaml", yaml.safe_dump(truth, sort_keys=False).encode())
    tdoc = dynamics_document(o.params, res.layout, res.pi, "truth", "The simulated true dynamics of identify simulate.")
    tdoc["sources"].update({f"dynamics.{n}": "simulated truth (identify simulate)" for n in res.names})
    out.write("truth_set.yaml", yaml.safe_dump(tdoc, sort_keys=False, width=100000).encode())


SIMULATE = Study("identify.simulate", "Simulated motor log for the dynamic identification", SimulateStudyOptions,
                 compute_simulate, write_simulate)
