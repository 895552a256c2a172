"""Encoder zeros from the calibration jig (Sec. X): the jig fixes all nine DOF in a reference
configuration (the parameter set's ``jig`` section: platform position, roll-pitch-yaw and beta);
the IK of that configuration gives the nine joint angles, and each encoder zero is the reading
there minus its joint angle (:meth:`sixplusthree.geometry.RobotGeometry.joint_angles`)."""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..geometry import RobotGeometry
from ..orientation import wrap_angle
from ..parameters import RobotParameters
from .measurements import THETA_COLUMNS


def jig_joint_angles(params: RobotParameters) -> np.ndarray:
    """The nine joint angles (rad) of the jig's configuration, IK of the set's geometry."""
    import pinocchio as pin

    from ..kinematics.inverse import inverse_kinematics

    if params.jig is None:
        raise InputError(f"--params {params.name}: the set has no 'jig' section (position, rpy, beta of the jig's "
                         "reference configuration)")
    j = params.jig
    geom = RobotGeometry.from_parameters(params)
    return inverse_kinematics(geom, np.array(j.position), pin.rpy.rpyToMatrix(*j.rpy), np.array(j.beta)).actuated


def encoder_zeros(params: RobotParameters, readings: np.ndarray) -> np.ndarray:
    """The nine encoder zeros (rad, wrapped to (-pi, pi]) of the readings at the jig."""
    return wrap_angle(np.asarray(readings, dtype=float) - jig_joint_angles(params))


def read_readings(path: str | Path, flag: str = "--readings") -> np.ndarray:
    """The nine readings (rad) of a CSV with the header theta_11..theta_33 and one row."""
    try:
        text = Path(path).read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise InputError(f"{flag} {path}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{flag} {path}: cannot read it ({type(exc).__name__})") from None
    rows = [r for r in csv.reader(io.StringIO(text)) if r and any(c.strip() for c in r)]
    header = [c.strip() for c in rows[0]] if rows else []
    missing = [c for c in THETA_COLUMNS if c not in header]
    if missing:
        raise InputError(f"{flag} {path}: missing column(s) {', '.join(missing)}; need {', '.join(THETA_COLUMNS)} (rad)")
    if len(rows) != 2:
        raise InputError(f"{flag} {path}: {len(rows) - 1} rows of readings; need exactly one (the jig's configuration)")
    out = []
    for c in THETA_COLUMNS:
        v = rows[1][header.index(c)] if header.index(c) < len(rows[1]) else ""
        try:
            x = float(v)
        except ValueError:
            raise InputError(f"{flag} {path}: column {c}: {v!r} is not a number (rad)") from None
        if not math.isfinite(x) or abs(x) > 4 * math.pi:
            raise InputError(f"{flag} {path}: column {c}: {v!r}; need a finite reading within +-4 pi rad")
        out.append(x)
    return np.array(out)


def readings_csv(readings: np.ndarray) -> bytes:
    """The CSV text of nine readings (one row)."""
    return (",".join(THETA_COLUMNS) + "\n" + ",".join(f"{v:.17g}" for v in readings) + "\n").encode()
