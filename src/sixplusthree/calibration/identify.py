"""Identification of the per-leg geometry, the encoder zeros and the measurement setup from
measured poses: Levenberg-Marquardt-type trust-region least squares
(``scipy.optimize.least_squares``) on the per-leg IK residuals of :mod:`.model`, after the
identifiability analysis (SVD rank and pivoted QR of the scaled reduced Jacobian) has fixed the
unidentifiable entries at nominal and named them. Study shape of :mod:`sixplusthree.study`."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ..errors import InputError
from ..geometry import RobotGeometry
from ..parameters import RobotParameters
from ..study import Study
from . import sets
from .evaluate import Errors, _rotvec, evaluate, forward_poses, register
from .measurements import Measurements
from .model import FRAME_FIXED, Identifiability, IdentificationModel, identifiability, reduced_jacobian

if TYPE_CHECKING:
    from ..model.loading import Robot


@dataclass(frozen=True)
class IdentifyOptions:
    """The measurements and optionally the true deviation (for the recovery errors); the nominal
    set is the robot's."""

    measurements: Measurements
    truth: np.ndarray | None = None  # (sets.SIZE,) deviation of the true robot
    name: str = "calibrated"
    max_iterations: int = 60

    def validate(self) -> None:
        """Enough equations for the setup alone (InputError otherwise)."""
        if len(self.measurements) < 4:
            raise InputError(f"--measurements: {len(self.measurements)} poses; at least 4 are needed")


@dataclass
class IdentifyResult:
    """Everything ``calibrate identify`` writes."""

    options: IdentifyOptions
    params: RobotParameters
    deviation: np.ndarray
    setup_vector: np.ndarray
    ident: Identifiability
    free: np.ndarray
    before: Errors
    after: Errors
    residual_rms_rad: float
    seconds: float
    names: list[str] = field(default_factory=list)

    def identified(self) -> dict[str, float]:
        """{name_unit: value} of every identified robot entry (deviations, SI) and setup entry."""
        from .measurements import SETUP_NAMES
        from .model import unit_name

        out = {unit_name(n): float(v) for n, v, f in zip(sets.names(), self.deviation, self.free, strict=True) if f}
        m = 12 if self.options.measurements.has_orientation else 9
        out |= {unit_name(n): float(v) for n, v in zip(SETUP_NAMES[:m], self.setup_vector[:m], strict=True)
                if n not in self.ident.unidentifiable}
        return out

    def parameter_errors(self) -> dict[str, float] | None:
        """Per kind of :data:`sets.KINDS`: max |identified - true| over the identified entries."""
        if self.options.truth is None:
            return None
        err = np.abs(self.deviation - self.options.truth)
        kinds = np.array(sets.kind_of())
        out = {}
        for k, _, unit in sets.KINDS:
            sel = (kinds == k) & self.free
            if np.any(sel):
                out[f"{k}_{unit}"] = float(err[sel].max())
        return out

    def summary(self) -> dict:
        """The keys of docs/calibration.md (SI)."""
        s = {"position_error_rms_before_m": self.before.summary()["position_error_rms_m"],
             "position_error_rms_after_m": self.after.summary()["position_error_rms_m"],
             "position_error_max_after_m": self.after.summary()["position_error_max_m"],
             "identified_parameters": self.identified(),
             "unidentifiable_parameters": list(self.ident.unidentifiable),
             "unidentifiable_combinations": list(self.ident.combinations),
             "frame_fixed_parameters": list(FRAME_FIXED),
             "condition_number": self.ident.condition_number,
             "identification_rank": self.ident.rank,
             "poses_used": len(self.options.measurements),
             "residual_rms_rad": self.residual_rms_rad,
             "identify_time_s": self.seconds}
        if self.after.orientation is not None:
            s["orientation_error_rms_before_rad"] = self.before.summary()["orientation_error_rms_rad"]
            s["orientation_error_rms_after_rad"] = self.after.summary()["orientation_error_rms_rad"]
        pe = self.parameter_errors()
        if pe is not None:
            s["parameter_error_max"] = pe
        return s


#: central-difference step of the identification Jacobian, in typical errors (1 um, 1e-5 rad):
#: near the optimum for double precision (the truncation error ~ h^2, the rounding error of the
#: residuals ~ 1e-16 / h). The model's default, 1e-7 (0.1 nm), left rounding errors of 1e-6 of
#: the Jacobian, which tilted the weak l6 + l7 directions into the identifiable ones: noise-free,
#: the identifiable part of the error was 3e-5 typical errors instead of 1e-7.
JACOBIAN_STEP = 1e-3


def _solve(model: IdentificationModel, x0: np.ndarray, max_iterations: int) -> np.ndarray:
    from scipy.optimize import least_squares

    # MINPACK's Levenberg-Marquardt (QR of the Jacobian): the trust-region reflective solver's
    # dense SVD per step cost seconds here
    sol = least_squares(model.residuals, x0, jac=lambda x: model.jacobian(x, JACOBIAN_STEP), x_scale=model.x_scale(),
                        method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=max_iterations)
    return sol.x


@dataclass
class Analysis:
    """The nominal robot registered to the measurements and the identifiability there."""

    before: Errors
    model: IdentificationModel  # every entry but the frame-defining ones free
    x: np.ndarray  # its unknowns: nominal robot, registered setup, nuisance angles
    ident: Identifiability


def analyse(params: RobotParameters, options: IdentifyOptions) -> Analysis:
    """Register the nominal robot (the "before" errors; the setup and the nuisance angles by
    least squares with the robot held nominal) and analyse identifiability there."""
    meas = options.measurements
    nominal = RobotGeometry.from_parameters(params)
    lims = params.redundancy.beta_limits
    before = evaluate(nominal, meas, beta_limits=lims)
    p0, Q0, beta0 = forward_poses(nominal, meas.readings, lims)
    setup0 = register(p0, Q0, meas)
    names = sets.names()
    free = np.array([n not in FRAME_FIXED for n in names])
    base = np.zeros(sets.SIZE)
    rv0 = None if meas.has_orientation else _rotvec(Q0)
    model0 = IdentificationModel(params, meas, np.zeros_like(free), base)
    _, setup0, beta0, rv0 = model0.split(_solve(model0, model0.pack(base, setup0, beta0, rv0), 50))
    model = IdentificationModel(params, meas, free, base)
    x = model.pack(base, setup0, beta0, rv0)
    ident = identifiability(model.parameter_names(), reduced_jacobian(model, model.jacobian(x, JACOBIAN_STEP)))
    return Analysis(before=before, model=model, x=x, ident=ident)


def compute(robot: Robot, options: IdentifyOptions, progress: bool = False) -> IdentifyResult:
    """:func:`analyse`, then identify the identifiable entries (the unidentifiable ones held at
    nominal) and evaluate the calibrated set on the same poses (the "after" errors)."""
    t0 = time.perf_counter()
    params, meas = robot.params, options.measurements
    a = analyse(params, options)
    model, ident = a.model, a.ident
    robot_names = [n for n, f in zip(sets.names(), model.free, strict=True) if f]
    keep = np.array([n not in ident.unidentifiable for n in robot_names])
    dev, setup, beta, rv = model.split(a.x)
    free2 = model.free.copy()
    free2[np.flatnonzero(model.free)[~keep]] = False
    model2 = IdentificationModel(params, meas, free2, model.base_deviation)
    x2 = _solve(model2, model2.pack(dev, setup, beta, rv), options.max_iterations)
    # restart the nuisance angles from the forward kinematics of the model found: a beta (or,
    # positions only, an orientation) can end on the far side of its circle, a neighbouring
    # minimum the restart leaves (positions only, 40 planned poses: 3.5e-4 -> 6.4e-5 rad)
    dev, setup, _, _ = model2.split(x2)
    try:
        _, Qf, bf = forward_poses(model2.geometry(dev), meas.readings, params.redundancy.beta_limits)
        x3 = _solve(model2, model2.pack(dev, setup, bf, None if meas.has_orientation else _rotvec(Qf)),
                    options.max_iterations)
        if np.sum(model2.residuals(x3) ** 2) < np.sum(model2.residuals(x2) ** 2):
            x2 = x3
    except InputError:  # the model found has no FK for a pose: keep the first solve
        pass
    dev, setup, _, _ = model2.split(x2)
    res = model2.residuals(x2)
    after = evaluate(model2.geometry(dev), meas, setup, beta_limits=params.redundancy.beta_limits)
    return IdentifyResult(options=options, params=params, deviation=dev, setup_vector=after.setup.vector, ident=ident, free=free2,
                          before=a.before, after=after, residual_rms_rad=float(np.sqrt(np.mean(res ** 2))),
                          seconds=time.perf_counter() - t0, names=sets.names())


def calibrated_text(result: IdentifyResult) -> str:
    """calibrated.yaml: the nominal set with the identified per_leg section."""
    o = result.options
    return sets.parameter_text(
        result.params, result.deviation, o.name,
        f"{result.params.name} calibrated from {len(o.measurements)} measured poses",
        f"calibrate identify: {len(o.measurements)} poses, position RMS after {result.after.summary()['position_error_rms_m']:.3g} m; "
        f"unidentifiable entries held at nominal: {', '.join(result.ident.unidentifiable) or 'none'}; "
        f"frame-defining entries held at zero: {', '.join(FRAME_FIXED)}")


def write(result: IdentifyResult, out) -> None:
    """calibrated.yaml, report.md, residuals.png, singular_values.png (summary.json by run_study)."""
    from ..figures import pyplot
    from ..io import png_bytes

    out.write("calibrated.yaml", calibrated_text(result))
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 3.5))
    k = np.arange(1, len(result.before.position) + 1)
    ax.semilogy(k, result.before.position * 1e3, "o-", label="nominal (before)")
    ax.semilogy(k, np.maximum(result.after.position * 1e3, 1e-9), "s-", label="calibrated (after)")
    ax.set_xlabel("pose")
    ax.set_ylabel("position error (mm)")
    ax.legend()
    fig.tight_layout()
    out.write("residuals.png", png_bytes(fig))
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(7, 3.5))
    s = result.ident.singular_values
    ax.semilogy(np.arange(1, s.size + 1), s / s[0], "o")
    ax.axvline(result.ident.rank + 0.5, color="k", ls="--", label=f"rank {result.ident.rank}")
    ax.set_xlabel("index")
    ax.set_ylabel("scaled singular value / largest")
    ax.legend()
    fig.tight_layout()
    out.write("singular_values.png", png_bytes(fig))
    plt.close(fig)
    s = result.summary()
    lines = [f"# Kinematic calibration of {result.params.name}", "",
             f"{s['poses_used']} poses ({'positions and orientations' if result.after.orientation is not None else 'positions only'}), "
             f"rank {s['identification_rank']}, condition number {s['condition_number']:.4g}, {s['identify_time_s']:.2f} s.", "",
             "| | before (nominal) | after (calibrated) |", "|---|---|---|",
             f"| position error RMS (mm) | {s['position_error_rms_before_m'] * 1e3:.4g} | {s['position_error_rms_after_m'] * 1e3:.4g} |",
             f"| position error max (mm) | {result.before.summary()['position_error_max_m'] * 1e3:.4g} | "
             f"{s['position_error_max_after_m'] * 1e3:.4g} |"]
    if "orientation_error_rms_after_rad" in s:
        lines.append(f"| orientation error RMS (deg) | {np.degrees(s['orientation_error_rms_before_rad']):.4g} | "
                     f"{np.degrees(s['orientation_error_rms_after_rad']):.4g} |")
    lines += ["", "Unidentifiable (held at nominal): " + (", ".join(s["unidentifiable_parameters"]) or "none") + ".", ""]
    if s["unidentifiable_combinations"]:
        lines += ["The combinations the measurements cannot tell (the null directions of the scaled reduced "
                  "Jacobian, largest components; the estimate's error lies along them):", ""]
        lines += [f"- {c}" for c in s["unidentifiable_combinations"]] + [""]
    lines += ["Frame-defining entries held at zero: " + ", ".join(FRAME_FIXED) + ".", "",
              "![residuals](residuals.png)", "", "![singular values](singular_values.png)", ""]
    out.write("report.md", "\n".join(lines))


IDENTIFY = Study(name="calibrate.identify", title="kinematic calibration from measured poses",
                 options=IdentifyOptions, compute=compute, write=write)
