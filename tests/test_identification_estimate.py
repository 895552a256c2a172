"""Estimation from logs with a known truth: torques of the exact actuated dynamics (not the
regressor) plus friction along a Fourier trajectory with analytic derivatives; the filter and
the differentiation against sines; the log reader against hostile files."""

from __future__ import annotations

import numpy as np
import pytest

from sixplusthree.errors import InputError
from sixplusthree.identification.base import base_from_random_states
from sixplusthree.identification.estimate import EstimateOptions, central_difference, estimate, low_pass
from sixplusthree.identification.excitation import random_fourier
from sixplusthree.identification.log import COLUMNS, MIN_SAMPLES, MotorLog, read_log
from sixplusthree.identification.regressor import ClosedLoopRegressor, parameter_vector
from sixplusthree.identification.synthetic import synthetic_log
from sixplusthree.model.configuration import reference_configuration

COULOMB = np.linspace(0.2, 0.4, 9)  # N m
VISCOUS = np.linspace(0.02, 0.06, 9)  # N m s/rad


@pytest.fixture(scope="module")
def noise_free(robot_proto):
    """4 s (two periods) of a 0.5 Hz, 5-harmonic series of +-0.15 rad about the reference, at
    500 Hz, on the prototype (mimic-joint jaws)."""
    r = robot_proto
    R = ClosedLoopRegressor(r)
    B = base_from_random_states(R, 40)
    th0 = reference_configuration(r)[r.actuated_q]
    traj = random_fourier(th0, 0.5, 5, 0.15, seed=3)
    t = np.arange(0.0, 4.0, 1.0 / 500.0)
    log, _ = synthetic_log(r, t, *traj.evaluate(t), coulomb=COULOMB, viscous=VISCOUS)
    truth = B.from_full(parameter_vector(R.model, r, COULOMB, VISCOUS))
    return r, R, B, log, truth


def test_noise_free_recovery(noise_free):
    """Every base parameter to 1e-6 relative (relative to max(|beta_i|, 1e-3 max |beta|): many
    base parameters are exactly zero by symmetry); torque residual below 1e-9 N m."""
    r, R, B, log, truth = noise_free
    est = estimate(r, log, B, EstimateOptions(differentiation_cutoff_hz=100.0, zero_order_hold=False), R)
    scale = np.maximum(np.abs(truth), 1e-3 * np.abs(truth).max())
    assert np.max(np.abs(est.beta - truth) / scale) < 1e-6
    assert est.residual_rms_nm.max() < 1e-9
    assert est.samples == 300 and np.isfinite(est.condition_number)
    assert len(est.names) == B.rank == len(est.std)


def test_filter_and_difference_against_sines():
    """Eighth-order differences of sin(w t): 1e-12 at 1.5 Hz and 500 Hz; the zero-phase filter
    passes 1.5 Hz with no delay (gain error below 1e-9 at 100 Hz cut-off away from the ends) and
    removes 200 Hz by a factor above 100."""
    h = 1.0 / 500.0
    t = np.arange(0.0, 4.0, h)
    w = 2 * np.pi * 1.5
    x = np.sin(w * t)
    d = central_difference(x, h)
    assert np.abs(d[4:-4] - w * np.cos(w * t[4:-4])).max() < 1e-12 * w
    inner = slice(250, -250)
    assert np.abs(low_pass(x, 500.0, 100.0, 4)[inner] - x[inner]).max() < 1e-9
    hf = np.sin(2 * np.pi * 200.0 * t)
    assert np.abs(low_pass(hf, 500.0, 100.0, 4)[inner]).max() < 1e-2
    with pytest.raises(InputError, match="cutoff-hz"):
        low_pass(x, 500.0, 250.0, 4)


def _log(n=MIN_SAMPLES + 10, dt=1e-3):
    t = np.arange(n) * dt
    theta = np.tile(np.linspace(0, 1, 9), (n, 1)) + 1e-3 * t[:, None]
    return MotorLog(t, theta, np.ones((n, 9)), [])


def test_log_round_trip(tmp_path):
    log = _log()
    p = tmp_path / "log.csv"
    p.write_bytes(log.csv())
    back = read_log(p)
    assert np.array_equal(back.t, log.t) and np.array_equal(back.theta, log.theta) and np.array_equal(back.tau, log.tau)
    assert p.read_text().splitlines()[0].split(",") == list(COLUMNS)


@pytest.mark.parametrize(
    "edit, match",
    [
        ("gap", "gap or irregular sampling at t_s 0.1"),
        ("nan", "non-finite value nan in column tau22_nm at data row 6"),
        ("short", f"need at least {MIN_SAMPLES}"),
        ("column", "missing column"),
        ("backwards", "time does not increase"),
        ("text", "not a table of numbers"),
    ],
)
def test_bad_logs_are_one_line_errors(tmp_path, edit, match):
    log = _log()
    t, theta, tau = log.t.copy(), log.theta.copy(), log.tau.copy()
    if edit == "gap":
        keep = np.r_[0:101, 103 : len(t)]
        t, theta, tau = t[keep], theta[keep], tau[keep]
    elif edit == "nan":
        tau[5, 4] = np.nan
    elif edit == "short":
        t, theta, tau = t[:50], theta[:50], tau[:50]
    elif edit == "backwards":
        t[7] = t[5]
    p = tmp_path / "bad.csv"
    if edit == "nan":
        lines = MotorLog(t, theta, np.where(np.isnan(tau), 0.0, tau), []).csv().decode().splitlines()
        cells = lines[6].split(",")
        cells[1 + 9 + 4] = "nan"
        lines[6] = ",".join(cells)
        p.write_text("\n".join(lines) + "\n")
    else:
        p.write_bytes(MotorLog(t, theta, tau, []).csv())
    if edit == "column":
        p.write_text(p.read_text().replace("tau33_nm", "tau34_nm", 1))
    if edit == "text":
        p.write_text(p.read_text().replace("\n0.001,", "\nabc,", 1))
    with pytest.raises(InputError, match=match) as exc:
        read_log(p)
    assert "\n" not in str(exc.value) and "bad.csv" in str(exc.value)
