"""Waypoint files: the poses a user wants the platform to pass through (YAML or CSV).

YAML (``.yaml`` / ``.yml``)::

    waypoints:
      - {position_mm: [0, 0, 300], rpy_deg: [0, 0, 0], gripper_mm: [12.5, 12.5]}
      - {position_mm: [60, 0, 320], rpy_deg: [0, 10, 0], gripper_mm: [20, 20], time_s: 1.5}
      - {position_mm: [0, 40, 300], rpy_deg: [0, 0, 30], gripper_mm: [5, 5], label: place}

CSV (``.csv``), one waypoint per row, header names = the same fields with one column per
component: ``x_mm, y_mm, z_mm, roll_deg, pitch_deg, yaw_deg`` (required), then optionally
``beta1_deg, beta2_deg, beta3_deg`` or ``delta1_mm, delta3_mm`` or ``beta`` (the word ``free``),
``time_s``, ``label``. An empty cell is an absent field.

Fields of a waypoint (SI inside, the file in the paper's units):

``position_mm``  [x, y, z] of the platform centre O' in the base frame, mm (required);
``rpy_deg``      roll, pitch, yaw, Q = Rz(yaw) Ry(pitch) Rx(roll), deg (default 0 0 0);
the redundancy, at most one of: ``beta_deg`` [b1, b2, b3] (deg, within the set's
``redundancy.beta_limits``), ``gripper_mm`` [delta_1, delta_3] (finger openings of eq. 40,
sets with a gripper), ``beta: free`` (the path chooses beta, :mod:`.redundancy`; on every
waypoint or none); none: the set's ``redundancy.beta``. Beta angles and gripper openings are not
mixed in one path;
``time_s``       the time (s from the start) at which the waypoint is reached, increasing;
the first waypoint is at 0. Absent: the time law chooses (:mod:`.timing`);
``label``        a name for reports.

Every error is one :class:`~sixplusthree.errors.InputError` line naming the file, the waypoint
(0-based index, as the file lists them) and the field, with the allowed range.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..orientation import rpy_matrix
from ..validation import ANGLE_LIMIT_DEG, POSITION_LIMIT_MM

FIELDS = ("position_mm", "rpy_deg", "beta_deg", "gripper_mm", "beta", "time_s", "label")
CSV_COLUMNS = {
    "position_mm": ("x_mm", "y_mm", "z_mm"),
    "rpy_deg": ("roll_deg", "pitch_deg", "yaw_deg"),
    "beta_deg": ("beta1_deg", "beta2_deg", "beta3_deg"),
    "gripper_mm": ("delta1_mm", "delta3_mm"),
}
MAX_WAYPOINTS = 10_000
MAX_FILE_BYTES = 8 * 1024 * 1024
MAX_TIME_S = 3600.0


@dataclass(frozen=True)
class PathWaypoint:
    """One waypoint: position (3,) m, rpy (3,) rad and its rotation, the redundancy ``kind``
    ("beta": ``beta`` (3,) rad; "gripper": ``openings`` (2,) m; "free"; "default": the set's
    beta), ``time_s`` (None: chosen by the time law) and a ``label``."""

    position: np.ndarray
    rpy: np.ndarray
    kind: str = "default"
    beta: np.ndarray | None = None
    openings: np.ndarray | None = None
    time_s: float | None = None
    label: str = ""

    @property
    def rotation(self) -> np.ndarray:
        """The orientation Q (3, 3) of ``rpy`` (rad), Q = Rz(Y) Ry(P) Rx(R)."""
        return rpy_matrix(*self.rpy)


def _where(source: str, i: int, field: str) -> str:
    return f"{source}: waypoint {i}: {field}"


def _numbers(source: str, i: int, field: str, value, n: int, lo: float, hi: float, unit: str) -> np.ndarray:
    where = _where(source, i, field)
    if isinstance(value, (str, bytes, bool)) or not isinstance(value, (list, tuple)) or len(value) != n:
        raise InputError(f"{where}: expected a list of {n} numbers ({unit}), got {value!r}")
    out = []
    for v in value:
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise InputError(f"{where}: expected a list of {n} numbers ({unit}), got {value!r}")
        v = float(v)
        if not math.isfinite(v) or v < lo or v > hi:
            raise InputError(f"{where}: {v:.10g} {unit} is out of the allowed range [{lo:g}, {hi:g}] {unit}")
        out.append(v)
    return np.array(out)


def parse_waypoint(source: str, i: int, entry, params=None) -> PathWaypoint:
    """One waypoint from a mapping of the fields (see the module doc), checked; ``params`` (a
    parameter set) checks beta and the openings against the set's limits."""
    if not isinstance(entry, dict):
        raise InputError(f"{source}: waypoint {i}: expected a mapping of {', '.join(FIELDS)}, got {entry!r}")
    unknown = sorted(set(map(str, entry)) - set(FIELDS))
    if unknown:
        raise InputError(f"{_where(source, i, unknown[0])}: unknown field; allowed: {', '.join(FIELDS)}")
    if "position_mm" not in entry:
        raise InputError(f"{_where(source, i, 'position_mm')}: missing (required: [x, y, z] in mm)")
    pos = _numbers(source, i, "position_mm", entry["position_mm"], 3, -POSITION_LIMIT_MM, POSITION_LIMIT_MM, "mm") / 1e3
    rpy = np.deg2rad(_numbers(source, i, "rpy_deg", entry.get("rpy_deg", [0.0, 0.0, 0.0]), 3,
                              -ANGLE_LIMIT_DEG, ANGLE_LIMIT_DEG, "deg"))
    given = [k for k in ("beta_deg", "gripper_mm", "beta") if entry.get(k) is not None]
    if len(given) > 1:
        raise InputError(f"{_where(source, i, given[1])}: give at most one of beta_deg, gripper_mm, beta: free "
                         f"(also given: {given[0]})")
    kind, beta, openings = "default", None, None
    if "beta" in given:
        if entry["beta"] != "free":
            raise InputError(f"{_where(source, i, 'beta')}: the only allowed value is 'free' "
                             f"(fixed angles go in beta_deg), got {entry['beta']!r}")
        kind = "free"
    elif "beta_deg" in given:
        kind = "beta"
        beta = np.deg2rad(_numbers(source, i, "beta_deg", entry["beta_deg"], 3, -360.0, 360.0, "deg"))
        if params is not None:
            lo, hi = params.redundancy.beta_limits
            for k in range(3):
                if beta[k] < lo - 1e-12 or beta[k] > hi + 1e-12:
                    raise InputError(f"{_where(source, i, 'beta_deg')}: beta_{k + 1} = {math.degrees(beta[k]):.6g} deg is "
                                     f"out of the range of parameter set {params.name!r}: "
                                     f"[{math.degrees(lo):.6g}, {math.degrees(hi):.6g}] deg")
    elif "gripper_mm" in given:
        kind = "gripper"
        openings = _numbers(source, i, "gripper_mm", entry["gripper_mm"], 2, -1e3, 1e3, "mm") / 1e3
        if params is not None:
            from ..kinematics.redundancy import opening_range

            if params.gripper is None:
                raise InputError(f"{_where(source, i, 'gripper_mm')}: parameter set {params.name!r} has no gripper; "
                                 "give beta_deg or beta: free")
            lo, hi = opening_range(params)
            for k, name in ((0, "delta_1"), (1, "delta_3")):
                if openings[k] < lo - 1e-12 or openings[k] > hi + 1e-12:
                    raise InputError(f"{_where(source, i, 'gripper_mm')}: {name} = {openings[k] * 1e3:.6g} mm is out of "
                                     f"the range [{lo * 1e3:.6g}, {hi * 1e3:.6g}] mm (eq. 40, beta limits)")
    t = entry.get("time_s")
    if t is not None:
        if isinstance(t, bool) or not isinstance(t, (int, float)) or not math.isfinite(float(t)) or not 0.0 <= t <= MAX_TIME_S:
            raise InputError(f"{_where(source, i, 'time_s')}: expected a number of seconds in [0, {MAX_TIME_S:g}], got {t!r}")
        t = float(t)
    label = entry.get("label")
    label = f"w{i}" if label is None else str(label)
    return PathWaypoint(pos, rpy, kind, beta, openings, t, label)


def check_sequence(source: str, waypoints: list[PathWaypoint]) -> None:
    """Rules across waypoints: at least two; times increasing (first at 0); ``beta: free`` on
    every waypoint or none; beta and gripper openings not mixed."""
    if len(waypoints) < 2:
        raise InputError(f"{source}: a path needs at least two waypoints, got {len(waypoints)}")
    if len(waypoints) > MAX_WAYPOINTS:
        raise InputError(f"{source}: {len(waypoints)} waypoints exceed the budget of {MAX_WAYPOINTS}")
    free = [w.kind == "free" for w in waypoints]
    if any(free) and not all(free):
        i = free.index(not free[0])
        raise InputError(f"{_where(source, i, 'beta')}: 'beta: free' must be given on every waypoint or on none "
                         f"(waypoint 0 is {'free' if free[0] else 'not free'})")
    kinds = {w.kind for w in waypoints} - {"free"}
    if "gripper" in kinds and len(kinds) > 1:
        i = next(k for k, w in enumerate(waypoints) if w.kind != waypoints[0].kind)
        raise InputError(f"{_where(source, i, 'gripper_mm' if waypoints[i].kind == 'gripper' else 'beta_deg')}: "
                         "gripper openings and beta angles cannot be mixed in one path")
    times = [w.time_s for w in waypoints]
    if times[0] is not None and times[0] != 0.0:
        raise InputError(f"{_where(source, 0, 'time_s')}: the first waypoint is at 0 s, got {times[0]:g}")
    last, last_i = 0.0, 0
    for i, t in enumerate(times[1:], start=1):
        if t is None:
            continue
        if t <= last:
            raise InputError(f"{_where(source, i, 'time_s')}: {t:g} s is not after waypoint {last_i} ({last:g} s); "
                             "times must increase")
        last, last_i = t, i


def _csv_entries(source: str, text: str) -> list[dict]:
    rows = list(csv.reader(io.StringIO(text)))
    rows = [r for r in rows if any(c.strip() for c in r) and not r[0].lstrip().startswith("#")]
    if not rows:
        raise InputError(f"{source}: empty CSV (expected a header row: x_mm, y_mm, z_mm, ...)")
    header = [h.strip() for h in rows[0]]
    known = {c for cols in CSV_COLUMNS.values() for c in cols} | {"beta", "time_s", "label"}
    for h in header:
        if h not in known:
            raise InputError(f"{source}: unknown CSV column {h!r}; allowed: {', '.join(sorted(known))}")
    for c in CSV_COLUMNS["position_mm"]:
        if c not in header:
            raise InputError(f"{source}: CSV column {c!r} is missing (required: x_mm, y_mm, z_mm)")
    entries = []
    for i, row in enumerate(rows[1:]):
        if len(row) != len(header):
            raise InputError(f"{source}: waypoint {i}: {len(row)} cells, the header has {len(header)}")
        cell = {h: v.strip() for h, v in zip(header, row)}
        e: dict = {}
        for field, cols in CSV_COLUMNS.items():
            vals = [cell.get(c, "") for c in cols]
            if all(v == "" for v in vals):
                continue
            try:
                e[field] = [float(v) for v in vals]
            except ValueError:
                raise InputError(f"{_where(source, i, field)}: expected numbers in columns {', '.join(cols)}, "
                                 f"got {vals!r}") from None
        if cell.get("beta"):
            e["beta"] = cell["beta"]
        if cell.get("time_s"):
            try:
                e["time_s"] = float(cell["time_s"])
            except ValueError:
                raise InputError(f"{_where(source, i, 'time_s')}: expected a number of seconds, got {cell['time_s']!r}") from None
        if cell.get("label"):
            e["label"] = cell["label"]
        entries.append(e)
    return entries


def read_waypoints(path, params=None) -> list[PathWaypoint]:
    """The waypoints of a YAML or CSV file (see the module doc), checked; ``params`` (optional)
    checks beta and gripper openings against the set's limits."""
    p = Path(path)
    source = str(path)
    try:
        size = p.stat().st_size
        if p.is_file() and size > MAX_FILE_BYTES:
            raise InputError(f"--waypoints {source!r}: {size} bytes exceed the budget of {MAX_FILE_BYTES} bytes")
        text = p.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"--waypoints {source!r}: cannot read: {getattr(exc, 'strerror', None) or exc}") from None
    if p.suffix.lower() in (".yaml", ".yml"):
        import yaml

        try:
            doc = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            mark = getattr(exc, "problem_mark", None)
            at = f" at line {mark.line + 1}" if mark is not None else ""
            raise InputError(f"{source}: not valid YAML{at}: {getattr(exc, 'problem', None) or exc}") from None
        if not isinstance(doc, dict) or "waypoints" not in doc:
            raise InputError(f"{source}: expected a mapping with a 'waypoints:' list")
        entries = doc["waypoints"]
        if not isinstance(entries, list):
            raise InputError(f"{source}: 'waypoints' must be a list, got {type(entries).__name__}")
        extra = sorted(set(map(str, doc)) - {"waypoints"})
        if extra:
            raise InputError(f"{source}: unknown top-level key {extra[0]!r}; allowed: waypoints")
    elif p.suffix.lower() == ".csv":
        entries = _csv_entries(source, text)
    else:
        raise InputError(f"--waypoints {source!r}: unknown file type {p.suffix!r}; allowed: .yaml, .yml, .csv")
    wps = [parse_waypoint(source, i, e, params) for i, e in enumerate(entries[: MAX_WAYPOINTS + 1])]
    check_sequence(source, wps)
    return wps


def waypoints_yaml(waypoints: list[PathWaypoint]) -> str:
    """The YAML text of waypoints (the form :func:`read_waypoints` reads), numbers to 1e-6 mm/deg."""
    lines = ["waypoints:"]

    def num(v):
        s = f"{float(v):.6f}"
        return "0.0" if s in ("0.000000", "-0.000000") else s

    for w in waypoints:
        parts = [f"position_mm: [{', '.join(num(x * 1e3) for x in w.position)}]",
                 f"rpy_deg: [{', '.join(num(math.degrees(x)) for x in w.rpy)}]"]
        if w.kind == "beta":
            parts.append(f"beta_deg: [{', '.join(num(math.degrees(x)) for x in w.beta)}]")
        elif w.kind == "gripper":
            parts.append(f"gripper_mm: [{', '.join(num(x * 1e3) for x in w.openings)}]")
        elif w.kind == "free":
            parts.append("beta: free")
        if w.time_s is not None:
            parts.append(f"time_s: {w.time_s:.6f}")
        if w.label:
            parts.append(f"label: {w.label!r}".replace("'", '"'))
        lines.append("  - {" + ", ".join(parts) + "}")
    return "\n".join(lines) + "\n"
