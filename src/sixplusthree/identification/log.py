"""The identification log: time, the nine encoder angles and the nine measured motor torques.

CSV columns ``t_s``, ``theta11_rad`` .. ``theta33_rad`` (motor j of leg i, the paper's order, as
the motor trajectory files of ``path``), ``tau11_nm`` .. ``tau33_nm``. Read as hostile input:
size cap, every column present, finite numbers, strictly increasing time at one sampling rate
(a gap, a sample more than half a period late, is refused: the zero-phase filter needs a uniform
rate), and enough samples for the filter. Every refusal is one line naming the file.
"""

from __future__ import annotations

import io as _io
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..io import csv_table

MOTORS = tuple(f"{i}{j}" for i in (1, 2, 3) for j in (1, 2, 3))
THETA_COLUMNS = tuple(f"theta{m}_rad" for m in MOTORS)
TAU_COLUMNS = tuple(f"tau{m}_nm" for m in MOTORS)
COLUMNS = ("t_s",) + THETA_COLUMNS + TAU_COLUMNS
MAX_FILE_BYTES = 256 * 1024 * 1024
#: fewest samples a log may have (the filter's padding and a regression with room to spare)
MIN_SAMPLES = 200
#: a step longer than this times the median step is a gap
GAP_FACTOR = 1.5


@dataclass(frozen=True)
class MotorLog:
    """t (N,) s, theta (N, 9) rad, tau (N, 9) N m; motors in the paper's order."""

    t: np.ndarray
    theta: np.ndarray
    tau: np.ndarray
    motors: list

    def __len__(self) -> int:
        return len(self.t)

    @property
    def dt(self) -> float:
        """The median sampling interval, s."""
        return float(np.median(np.diff(self.t)))

    def csv(self) -> bytes:
        """The log as CSV bytes: ``t_s``, the nine motor angles (rad) and the nine motor torques (N m)."""
        cols = {"t_s": self.t}
        for k, c in enumerate(THETA_COLUMNS):
            cols[c] = self.theta[:, k]
        for k, c in enumerate(TAU_COLUMNS):
            cols[c] = self.tau[:, k]
        return csv_table(cols, fmt=".17g")


def check_log(t: np.ndarray, what: str) -> None:
    """Refuse a time column that is too short, not increasing or not uniformly sampled."""
    if len(t) < MIN_SAMPLES:
        raise InputError(f"{what}: {len(t)} samples, need at least {MIN_SAMPLES}")
    dt = np.diff(t)
    if not np.all(dt > 0):
        i = int(np.argmax(~(dt > 0)))
        raise InputError(f"{what}: time does not increase at sample {i + 1} (t_s {t[i]:.6g} then {t[i + 1]:.6g})")
    h = np.median(dt)
    bad = np.flatnonzero(np.abs(dt - h) > (GAP_FACTOR - 1.0) * h)
    if len(bad):
        i = int(bad[0])
        raise InputError(
            f"{what}: gap or irregular sampling at t_s {t[i]:.6g}: step {dt[i]:.6g} s, the log's step is {h:.6g} s "
            f"(allowed within a factor {GAP_FACTOR}; {len(bad)} such steps)"
        )


def _read_table(path: str | Path, what: str, need: tuple[str, ...], need_text: str):
    """(shown name, column index, data (N, columns)) of a CSV of finite numbers with the columns
    ``need`` (others allowed): one InputError naming the flag and the file otherwise."""
    p = Path(path)
    shown = f"{what} {str(path)!r}"
    try:
        size = p.stat().st_size
        if not p.is_file():
            raise InputError(f"{shown} is not a file")
        if size > MAX_FILE_BYTES:
            raise InputError(f"{shown}: {size} bytes exceed the budget of {MAX_FILE_BYTES} bytes")
        text = p.read_bytes().decode("utf-8")
    except OSError as exc:
        raise InputError(f"{shown}: cannot read ({exc.strerror or exc})") from None
    except UnicodeDecodeError:
        raise InputError(f"{shown} is not UTF-8 text") from None
    lines = text.splitlines()
    if not lines:
        raise InputError(f"{shown} is empty; need the columns {need_text}")
    header = [h.strip() for h in lines[0].split(",")]
    missing = [c for c in need if c not in header]
    if missing:
        raise InputError(f"{shown}: missing column(s) {', '.join(missing[:4])}{' ...' if len(missing) > 4 else ''}; need {need_text}")
    try:
        data = np.loadtxt(_io.StringIO("\n".join(lines[1:])), delimiter=",", ndmin=2, dtype=float)
    except ValueError as exc:
        raise InputError(f"{shown}: not a table of numbers ({str(exc).splitlines()[0][:120]})") from None
    if data.shape[0] == 0 or data.shape[1] != len(header):
        raise InputError(f"{shown}: {data.shape[0]} rows of {data.shape[1]} values for {len(header)} columns")
    bad = ~np.isfinite(data)
    if bad.any():
        r, c = np.argwhere(bad)[0]
        raise InputError(f"{shown}: non-finite value {float(data[r, c])} in column {header[c]} at data row {r + 1} ({int(bad.sum())} in all)")
    return shown, {h: k for k, h in enumerate(header)}, data


def read_log(path: str | Path, what: str = "--log") -> MotorLog:
    """Read and check a log CSV (see the module doc)."""
    shown, col, data = _read_table(path, what, COLUMNS, f"{COLUMNS[0]}, {COLUMNS[1]} .. {COLUMNS[-1]}")
    t = data[:, col["t_s"]]
    check_log(t, shown)
    theta = data[:, [col[c] for c in THETA_COLUMNS]]
    tau = data[:, [col[c] for c in TAU_COLUMNS]]
    return MotorLog(t, theta, tau, [f"leg{m[0]}_theta{m[1]}" for m in MOTORS])


def read_trajectory(path: str | Path, what: str = "--trajectory") -> tuple[np.ndarray, np.ndarray]:
    """(t (N,) s, theta (N, 9) rad) of a motor trajectory CSV (``t_s``, ``theta11_rad`` ..), checked
    as :func:`read_log` checks a log (other columns are ignored)."""
    shown, col, data = _read_table(path, what, ("t_s",) + THETA_COLUMNS, "t_s, theta11_rad .. theta33_rad")
    t = data[:, col["t_s"]]
    check_log(t, shown)
    return t, data[:, [col[c] for c in THETA_COLUMNS]]
