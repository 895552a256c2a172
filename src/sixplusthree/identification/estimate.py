"""Estimation of the base parameters and the friction from a log (paper Sec. X-B: on this
direct-drive robot the motor currents measure the joint torques).

1. Torque alignment: a drive applies the torque of sample k from t_k to t_k+1 (zero-order
   hold, as ``identify simulate`` writes it), so the torque acting at t_k is the mean of
   samples k-1 and k (``zero_order_hold``; off for a log whose torque is sampled at t_k).
2. Differentiation filter F1: a zero-phase Butterworth low-pass of ``filter_order`` (4) at
   ``differentiation_cutoff_hz`` (40 Hz) run forwards and backwards (``scipy.signal.butter`` +
   ``filtfilt``) on the encoder angles and on the torques; theta', theta'' of the filtered
   angles by eighth-order central differences (error about (w h)^8 / 630 of a harmonic w at
   step h). F1 passes the motion's content (the excitation's 5 Hz and the torque's harmonics)
   unchanged; it only makes the differences of quantised angles finite.
3. The regressor W (base columns and friction) is built at ``regressor_rate_hz`` (400 Hz) from
   the F1 signals (the Coulomb columns tanh(theta' / eps) at the log's rate, then through F1 as
   the torques, since that sign is the one sharp nonlinearity), each sample assembled from its encoder angles (Newton on the passive joints,
   warm-started from the previous sample), ``trim_s`` dropped at both ends (F1's start-up).
4. Parallel filter F2: every column of W and the F1 torques at the same samples go through the
   same zero-phase low-pass at ``cutoff_hz`` (15 Hz), then ``trim_s`` is dropped again (F2's
   start-up) and both are decimated to ``regression_rate_hz`` (100 Hz). Because F2 is linear
   and tau = W beta is linear in beta, the filtered torques equal the filtered regressor times
   beta, so F2 removes the current noise and the twice-differentiated quantisation (which grows
   as about f^2.5: filtering the angles alone at 15 Hz biased the estimate, filtering them at
   40 Hz left too much noise) without biasing the fit.
5. Least squares on the base parameters and the friction, W beta = tau; weighted (the
   default): ordinary least squares first, then every motor's rows divided by that motor's
   residual standard deviation sigma_k and solved again. Standard deviations from
   (W^T Omega W)^-1 chi^2, Omega = diag(1 / sigma_k^2) (the decimated rows are close to
   independent: F2's correlation time is about 1 / (2 cutoff), 33 ms, against 10 ms between
   rows), times :func:`correlation_factor` of the residuals, which accounts for that.

Physical consistency is handled where the estimate becomes a parameter set
(:mod:`.consistent`), not here. ``condition_number`` is that of W with unit-norm columns.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import scipy.signal

from ..errors import InputError
from .base import BaseParameters
from .log import MotorLog
from .regressor import COULOMB_SMOOTHING, ClosedLoopRegressor
from .synthetic import assemble_along

if TYPE_CHECKING:
    from ..model.loading import Robot


@dataclass(frozen=True)
class EstimateOptions:
    """Options of :func:`estimate` (see the module doc)."""

    cutoff_hz: float = 15.0  # F2, the parallel filter of W and tau, Hz
    differentiation_cutoff_hz: float = 40.0  # F1, the filter of the angles and torques, Hz
    filter_order: int = 4
    regressor_rate_hz: float = 400.0  # where W is built before F2
    regression_rate_hz: float = 100.0  # rows per second after F2
    trim_s: float = 0.25
    weighted: bool = True
    zero_order_hold: bool = True
    coulomb_smoothing: float = COULOMB_SMOOTHING  # rad/s
    mounting: str = "upright"

    def validate(self) -> None:
        """Raise :class:`~sixplusthree.errors.InputError` naming the flag when the filter cutoff (Hz), its
        order, the regression rate (Hz) or the trim (s) is out of range."""
        if not (np.isfinite(self.cutoff_hz) and self.cutoff_hz > 0):
            raise InputError(f"--cutoff-hz {self.cutoff_hz}: must be a finite value > 0 Hz")
        if not (isinstance(self.filter_order, int) and 1 <= self.filter_order <= 8):
            raise InputError(f"--filter-order {self.filter_order}: must be an integer from 1 to 8")
        if not (np.isfinite(self.regression_rate_hz) and self.regression_rate_hz > 0):
            raise InputError(f"--regression-rate-hz {self.regression_rate_hz}: must be a finite value > 0 Hz")
        if not (np.isfinite(self.differentiation_cutoff_hz) and self.differentiation_cutoff_hz >= self.cutoff_hz):
            raise InputError(f"--differentiation-cutoff-hz {self.differentiation_cutoff_hz}: must be a finite value "
                             f">= --cutoff-hz ({self.cutoff_hz:g} Hz)")
        if not (np.isfinite(self.regressor_rate_hz) and self.regressor_rate_hz > 2 * self.cutoff_hz
                and self.regressor_rate_hz >= self.regression_rate_hz):
            raise InputError(f"--regressor-rate-hz {self.regressor_rate_hz}: must be above twice --cutoff-hz "
                             f"({2 * self.cutoff_hz:g} Hz) and at least --regression-rate-hz")
        if not (np.isfinite(self.trim_s) and self.trim_s >= 0):
            raise InputError(f"--trim-s {self.trim_s}: must be a finite value >= 0 s")
        if not (np.isfinite(self.coulomb_smoothing) and self.coulomb_smoothing > 0):
            raise InputError(f"--coulomb-smoothing {self.coulomb_smoothing}: must be a finite value > 0 rad/s")


#: the eighth-order central first-derivative stencil, offsets 1 .. 4 (antisymmetric)
_STENCIL = np.array([4.0 / 5.0, -1.0 / 5.0, 4.0 / 105.0, -1.0 / 280.0])


def central_difference(x: np.ndarray, h: float) -> np.ndarray:
    """dx/dt (N, ...) by eighth-order central differences along axis 0 (error about
    (w h)^8 / 630 of a harmonic w: 1e-15 at 2.5 Hz and 500 Hz); second order at the four first
    and last samples, which the estimator trims."""
    d = np.gradient(x, h, axis=0)
    n = len(x)
    if n > 8:
        acc = np.zeros_like(x[4 : n - 4])
        for k, c in enumerate(_STENCIL, start=1):
            acc += c * (x[4 + k : n - 4 + k] - x[4 - k : n - 4 - k])
        d[4 : n - 4] = acc / h
    return d


def low_pass(x: np.ndarray, fs_hz: float, cutoff_hz: float, order: int, flag: str = "--cutoff-hz") -> np.ndarray:
    """Zero-phase Butterworth low-pass along axis 0 (filtfilt, odd padding); ``flag`` names the
    cut-off in the error when it is not below half the sampling rate ``fs_hz``."""
    if not cutoff_hz < 0.5 * fs_hz:
        raise InputError(f"{flag} {cutoff_hz:g}: must be below half the sampling rate ({0.5 * fs_hz:g} Hz)")
    b, a = scipy.signal.butter(order, cutoff_hz, fs=fs_hz)
    return scipy.signal.filtfilt(b, a, x, axis=0)


def aligned_torques(log: MotorLog, options: EstimateOptions) -> np.ndarray:
    """The torques (N, 9) N m acting at the log's sample times (step 1 of the module doc)."""
    tau = np.asarray(log.tau, dtype=float)
    if not options.zero_order_hold:
        return tau
    out = tau.copy()
    out[1:] = 0.5 * (tau[1:] + tau[:-1])
    return out


def filter_and_differentiate(log: MotorLog, options: EstimateOptions):
    """(theta, theta', theta'', tau) (N, 9) each: the F1-filtered angles and their derivatives,
    the aligned F1-filtered torques, at every sample of the log (steps 1-2)."""
    h = log.dt
    fs = 1.0 / h
    th = low_pass(log.theta, fs, options.differentiation_cutoff_hz, options.filter_order, "--differentiation-cutoff-hz")
    tau = low_pass(aligned_torques(log, options), fs, options.differentiation_cutoff_hz, options.filter_order,
                   "--differentiation-cutoff-hz")
    td = central_difference(th, h)
    tdd = central_difference(td, h)
    return th, td, tdd, tau


def _trimmed(t: np.ndarray, trim_s: float, step: int) -> np.ndarray:
    keep = (t >= t[0] + trim_s) & (t <= t[-1] - trim_s)
    return np.flatnonzero(keep)[::step]


def regression_samples(log: MotorLog, options: EstimateOptions) -> np.ndarray:
    """Indices into the log of the samples where W is built (trimmed, at the regressor rate)."""
    step = max(1, int(round(1.0 / (log.dt * options.regressor_rate_hz))))
    idx = _trimmed(log.t, options.trim_s, step)
    if len(idx) * log.dt * step < 2 * options.trim_s + 20.0 / options.regression_rate_hz:
        raise InputError(f"the log is {log.t[-1] - log.t[0]:.3g} s long; after trimming {options.trim_s:g} s at each end twice "
                         f"(--trim-s) it keeps too few samples; need a longer log")
    return idx


@dataclass
class RegressionData:
    """The stacked base regressor of a log and its filtered torques."""

    W: np.ndarray  # (9 n, r) base regressor, sample by sample
    tau: np.ndarray  # (n, 9) filtered measured torques
    t: np.ndarray  # (n,) s
    qs: np.ndarray = field(repr=False)  # (n, nq)


def regression_data(robot: Robot, log: MotorLog, base: BaseParameters, options: EstimateOptions,
                    regressor: ClosedLoopRegressor | None = None, q0: np.ndarray | None = None) -> RegressionData:
    """Align, filter (F1), differentiate, build W, filter W and tau alike (F2), trim and decimate
    (steps 1-4 of the module doc)."""
    R = regressor or ClosedLoopRegressor(robot, options.mounting, options.coulomb_smoothing)
    th, td, tdd, tau = filter_and_differentiate(log, options)
    idx = regression_samples(log, options)
    qs = assemble_along(robot, th[idx], q0)
    n1, r = len(idx), base.rank
    W1 = base.reduce(R.stack(qs, td[idx], tdd[idx])).reshape(n1, 9, r)
    # the Coulomb sign is the one nonlinear function of the speed that turns sharply: built at
    # the log's rate and passed through F1 as the torques were, not sampled from F1's speeds
    fs = 1.0 / log.dt
    sign = low_pass(np.tanh(td / R.eps), fs, options.differentiation_cutoff_hz, options.filter_order)[idx]
    L = R.layout
    for k, j in enumerate(range(L.coulomb.start, L.coulomb.stop)):
        pos = int(np.searchsorted(base.independent, j))
        if pos >= len(base.independent) or base.independent[pos] != j:
            raise ValueError(f"internal error: friction column {L.names()[j]} is not a base parameter")
        W1[:, k, pos] = sign[:, k]
    fs1 = 1.0 / (log.dt * (idx[1] - idx[0]))
    W2 = low_pass(W1, fs1, options.cutoff_hz, options.filter_order)
    tau2 = low_pass(tau[idx], fs1, options.cutoff_hz, options.filter_order)
    t1 = log.t[idx]
    keep = _trimmed(t1, options.trim_s, max(1, int(round(fs1 / options.regression_rate_hz))))
    if len(keep) < 20:
        raise InputError(f"the log keeps {len(keep)} samples after trimming {options.trim_s:g} s at each end twice; need a longer log")
    return RegressionData(W2[keep].reshape(-1, r), tau2[keep], t1[keep], qs[keep])


@dataclass
class Estimate:
    """The estimated base parameters (and friction) with their standard deviations."""

    names: list[str]
    beta: np.ndarray  # (r,)
    std: np.ndarray  # (r,)
    sigma_nm: np.ndarray  # (9,) residual standard deviation per motor, N m
    residual_rms_nm: np.ndarray  # (9,) of the final fit
    condition_number: float
    samples: int
    seconds: float
    cov: np.ndarray | None = field(default=None, repr=False)  # (r, r) covariance of beta

    @property
    def residual_rms_overall_nm(self) -> float:
        """RMS torque residual over every motor, N m."""
        return float(np.sqrt(np.mean(self.residual_rms_nm**2)))


def solve(data: RegressionData, names: list[str], weighted: bool = True) -> Estimate:
    """Least squares on the stacked base regressor (step 4 of the module doc)."""
    t0 = time.perf_counter()
    W, y = data.W, data.tau.reshape(-1)
    n = len(data.t)
    scale = np.linalg.norm(W, axis=0)
    s = np.where(scale > 0, scale, 1.0)
    cond = float(np.linalg.cond(W / s))
    x = np.linalg.lstsq(W / s, y, rcond=None)[0] / s
    r = (y - W @ x).reshape(n, 9)
    dof = max(1, n - int(np.ceil(W.shape[1] / 9)))
    sigma = np.sqrt(np.sum(r**2, axis=0) / dof)
    floor = 1e-12 * max(1.0, float(np.abs(y).max()))
    sigma = np.maximum(sigma, floor)
    w = np.tile(1.0 / sigma, n) if weighted else np.full(9 * n, 1.0 / np.sqrt(np.mean(sigma**2)))
    Ww = W * w[:, None]
    x = np.linalg.lstsq(Ww / s, y * w, rcond=None)[0] / s
    r = (y - W @ x).reshape(n, 9)
    rows_dof = max(1, 9 * n - W.shape[1])
    chi2 = float(np.sum((r.reshape(-1) * w) ** 2) / rows_dof)  # about 1 when sigma is right
    Ws = Ww / s
    cov = np.linalg.pinv(Ws.T @ Ws) / np.outer(s, s) * chi2 * correlation_factor(r)
    std = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    return Estimate(names, x, std, sigma, np.sqrt(np.mean(r**2, axis=0)), cond, n, time.perf_counter() - t0, cov)


def correlation_factor(r: np.ndarray, max_lag: int = 20) -> float:
    """1 + 2 sum_k rho_k (>= 1): the variance inflation of a mean of correlated residuals
    r (n, 9), rho_k their autocorrelation at lag k averaged over the motors, summed until it
    first drops below zero (at most ``max_lag`` rows). The filtered rows are not independent
    (step 5 of the module doc); this factor turns the least-squares covariance into an honest one."""
    r = r - r.mean(axis=0)
    var = np.sum(r * r, axis=0)
    if not np.all(var > 0):
        return 1.0
    total = 0.0
    for k in range(1, min(max_lag, len(r) - 1) + 1):
        rho = float(np.mean(np.sum(r[k:] * r[:-k], axis=0) / var))
        if rho <= 0:
            break
        total += rho
    return 1.0 + 2.0 * total


def estimate(robot: Robot, log: MotorLog, base: BaseParameters, options: EstimateOptions | None = None,
             regressor: ClosedLoopRegressor | None = None) -> Estimate:
    """The base parameters and friction of the robot from a log (the module doc's steps);
    ``seconds`` counts the whole estimation (filtering, assembly, regressor, solve)."""
    options = options or EstimateOptions()
    options.validate()
    t0 = time.perf_counter()
    data = regression_data(robot, log, base, options, regressor)
    est = solve(data, base.names(), options.weighted)
    est.seconds = time.perf_counter() - t0
    return est


def torque_residual_rms(robot: Robot, log: MotorLog, base: BaseParameters, beta: np.ndarray,
                        options: EstimateOptions | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(rms per motor (9,), predicted torques (n, 9)) of base parameters beta on another log
    (the validation residual), filtered and sampled as the estimator does."""
    options = options or EstimateOptions()
    data = regression_data(robot, log, base, options)
    pred = (data.W @ beta).reshape(-1, 9)
    return np.sqrt(np.mean((data.tau - pred) ** 2, axis=0)), pred


def gravity_torques(regressor: ClosedLoopRegressor, base: BaseParameters, beta: np.ndarray, qs: np.ndarray) -> np.ndarray:
    """g_a (N, 9) N m of base parameters beta at configurations qs (the regressor at rest: the
    friction and inertial columns vanish, the gravity ones remain)."""
    z = np.zeros(9)
    return np.array([base.reduce(regressor.rows(q, z, z)) @ beta for q in qs])
