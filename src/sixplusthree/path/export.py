"""The motor trajectory of a planned path for a real-time controller (``path export``).

Format: CSV, comma-separated, one header row, then one row per control period (the plan's rate,
default 2 kHz = 0.5 ms), numbers in ``%.10g``, SI units:

``t_s``                        time from the start of the path, s (0, dt, 2 dt, ...);
``theta11_rad`` ... ``theta33_rad``   the nine motor angles theta_ij (leg i, motor j; paper
                               order, eq. 17), rad, continuous (unwrapped, IK branch tracked);
``dtheta11_rad_s`` ...         the nine motor velocities, rad/s;
``tau11_nm`` ...               the nine feed-forward torques, N m: the computed torque of the
                               exact model, M_a theta'' + c_a + g_a (eq. 41), for the gravity
                               of the chosen mounting.

A controller plays row k at t_s[k]: tau = tau_ff + M_i (Kp e + Kv e') per leg (the PD of
eq. 43 around the feed-forward), e = theta - theta_measured (:func:`.simulate.replay_export` plays it
with the position controller and the file's torques as its feed-forward).
:func:`read_export` reads the file back (checking the header).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import InputError

MOTORS = tuple(f"{i}{j}" for i in (1, 2, 3) for j in (1, 2, 3))
COLUMNS = ("t_s",) + tuple(f"theta{m}_rad" for m in MOTORS) + tuple(f"dtheta{m}_rad_s" for m in MOTORS) + \
    tuple(f"tau{m}_nm" for m in MOTORS)


def export_columns(plan) -> dict:
    """{column: (N,) array} of a :class:`.plan.Plan` in the documented order."""
    ref = plan.reference
    cols = {"t_s": ref.t}
    for j, m in enumerate(MOTORS):
        cols[f"theta{m}_rad"] = ref.theta[:, j]
    for j, m in enumerate(MOTORS):
        cols[f"dtheta{m}_rad_s"] = ref.theta_dot[:, j]
    tau = plan.tau
    for j, m in enumerate(MOTORS):
        cols[f"tau{m}_nm"] = tau[:, j]
    return cols


def export_bytes(plan) -> bytes:
    """The plan as the exported motor trajectory CSV (the columns of :func:`export_columns`)."""
    from ..io import csv_table

    return csv_table(export_columns(plan))


def read_export(path) -> dict[str, np.ndarray]:
    """``t`` (N,), ``theta``, ``theta_dot``, ``tau`` (N, 9) of an exported file."""
    p = Path(path)
    try:
        with p.open() as f:
            header = f.readline().strip().split(",")
        data = np.loadtxt(p, delimiter=",", skiprows=1, ndmin=2)
    except (OSError, ValueError) as exc:
        raise InputError(f"{path}: cannot read the motor trajectory: {exc}") from None
    if tuple(header) != COLUMNS:
        raise InputError(f"{path}: not a motor trajectory of 'path export' (header {header[:3]}...)")
    return {"t": data[:, 0], "theta": data[:, 1:10], "theta_dot": data[:, 10:19], "tau": data[:, 19:28]}
