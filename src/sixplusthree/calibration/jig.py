"""Encoder zeros from the calibration jig (Sec. X): the jig fixes all nine DOF in a reference
configuration (the parameter set's ``jig`` section: platform position, roll-pitch-yaw and beta);
the IK of that configuration gives the nine joint angles, and each encoder zero is the reading
there minus its joint angle (:meth:`sixplusthree.geometry.RobotGeometry.joint_angles`).

``calibrate jig`` is the study :data:`JIG` (:mod:`sixplusthree.study`): options the nine
readings, compute the zeros, write ``calibrated.yaml`` (the set with these zeros, its other
per-leg entries kept); ``summary.json`` last by :func:`~sixplusthree.study.run_study`."""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..errors import InputError
from ..geometry import RobotGeometry
from ..orientation import wrap_angle
from ..parameters import RobotParameters
from ..study import Study
from .measurements import THETA_COLUMNS

if TYPE_CHECKING:
    from ..model.loading import Robot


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


@dataclass(frozen=True)
class JigOptions:
    """``readings``: the nine encoder readings at the jig (rad, motor order of eq. 17, as
    :func:`read_readings` gives them); ``name`` of the calibrated set."""

    readings: np.ndarray
    name: str = "jig_calibrated"

    def validate(self) -> None:
        """Nine finite readings within +-4 pi rad (InputError naming --readings otherwise)."""
        r = np.asarray(self.readings, dtype=float)
        if r.shape != (9,) or not np.all(np.isfinite(r)) or np.any(np.abs(r) > 4 * math.pi):
            raise InputError(f"--readings: {np.shape(r)} values; need nine finite readings within +-4 pi rad "
                             f"({', '.join(THETA_COLUMNS)})")


@dataclass
class JigResult:
    """The set, the jig's joint angles (9,) rad and the encoder zeros (9,) rad found."""

    options: JigOptions
    params: RobotParameters
    joint_angles: np.ndarray
    zeros: np.ndarray

    def summary(self) -> dict:
        """encoder_zero_rad (9), jig_joint_angles_rad (9), quantisation_step_rad (one count)."""
        return {"encoder_zero_rad": [float(z) for z in self.zeros],
                "jig_joint_angles_rad": [float(v) for v in self.joint_angles],
                "quantisation_step_rad": 2.0 * np.pi / self.params.motor.encoder_counts}


def compute(robot: Robot, options: JigOptions, progress: bool = False) -> JigResult:
    """The encoder zeros of the readings at the jig of ``robot``'s set (:func:`encoder_zeros`)."""
    params = robot.params
    angles = jig_joint_angles(params)
    return JigResult(options, params, angles, wrap_angle(np.asarray(options.readings, dtype=float) - angles))


def write(result: JigResult, out) -> None:
    """calibrated.yaml: the set with the jig's encoder zeros (its other per-leg entries kept)."""
    from . import sets

    params = result.params
    dev = sets.to_vector(params.per_leg)
    dev[np.array(sets.kind_of()) == "encoder_zero"] = result.zeros
    out.write("calibrated.yaml", sets.parameter_text(
        params, dev, result.options.name, f"{params.name} with the encoder zeros of the jig (Sec. X)",
        "calibrate jig: encoder zeros = readings at the jig - IK joint angles of the jig's configuration"))


JIG = Study("calibrate.jig", "Encoder zeros from the calibration jig (Sec. X)", JigOptions, compute, write)
