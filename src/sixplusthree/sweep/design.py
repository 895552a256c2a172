"""One design: a parameter mapping derived from the base file, its key, its robot.

A design is the base parameter file (a YAML mapping) with the swept keys replaced
(:func:`derive`); it is validated by exactly the rules of a parameter file
(:func:`sixplusthree.parameters.parse_parameters` on the derived mapping), so an invalid design
fails with the same message a user's file would. The design's key (:func:`design_key`) is the
SHA-256 of the canonical JSON of the derived mapping, the metric names, the resolution and the
package version: the same design asked again is found in the results and not recomputed, and a
change of any of these makes a new key.
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
import os
import tempfile
from dataclasses import asdict, dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import yaml

from ..errors import SweepError
from ..parameter_files import read_parameter_text, resolve_path, safe_yaml_load
from ..parameters import RobotParameters, parse_parameters


def package_version() -> str:
    """The installed version of ``sixplusthree`` (``0+unknown`` for a source tree without an install):
    part of every design's key, so a new version recomputes."""
    # imported here: importlib.metadata costs ~30 ms, and the command line's parser imports this module
    from importlib import metadata

    try:
        return metadata.version("sixplusthree")
    except metadata.PackageNotFoundError:  # a source tree on sys.path without an install
        return "0+unknown"


def load_base(name_or_path: str | Path) -> tuple[dict, str]:
    """The base parameter file as a plain mapping (validated once) and its path."""
    path = resolve_path(name_or_path)
    data = safe_yaml_load(read_parameter_text(path), str(path))  # the parameter loader's checks and limits
    parse_parameters(copy.deepcopy(data), source_path=str(path))  # a bad base is a user error
    return data, str(path)


def _is_number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _walk(mapping: Any, key: str) -> tuple[Any, Any]:
    """(container, index) of the dotted path ``key`` in ``mapping``; SweepError if absent."""
    parts = key.split(".")
    node = mapping
    for depth, part in enumerate(parts):
        where = ".".join(parts[: depth + 1])
        last = depth == len(parts) - 1
        if isinstance(node, dict):
            if part not in node:
                raise SweepError(f"key {key!r}: the parameter file has no {where!r}")
            idx = part
        elif isinstance(node, list):
            try:
                idx = int(part)
            except ValueError:
                raise SweepError(f"key {key!r}: {'.'.join(parts[:depth])!r} is a list; index it with a number") from None
            if not 0 <= idx < len(node):
                raise SweepError(f"key {key!r}: index {idx} is out of range (the list has {len(node)} items)")
        else:
            raise SweepError(f"key {key!r}: {'.'.join(parts[:depth])!r} is a value, not a section")
        if last:
            return node, idx
        node = node[idx]
    raise AssertionError("unreachable")


def check_key(base: dict, key: str, values) -> None:
    """The key names a number (or a list of numbers, or a word) of the base, and the values fit."""
    container, idx = _walk(base, key)
    target = container[idx]
    numeric = _is_number(target) or (isinstance(target, list) and target and all(_is_number(x) for x in target))
    for v in values:
        if numeric and not _is_number(v):
            raise SweepError(f"key {key!r} is a number in the parameter file (SI units); got {v!r}")
        if isinstance(target, str) and not isinstance(v, str):
            raise SweepError(f"key {key!r} is a word in the parameter file; got {v!r}")
        if not numeric and not isinstance(target, str):
            raise SweepError(f"key {key!r} is not a number of the parameter file (it holds {target!r})")


def derive(base: dict, assignment: dict[str, Any]) -> dict:
    """A deep copy of ``base`` with every dotted key of ``assignment`` set (a list of numbers
    named as a whole gets the value in every element, e.g. ``redundancy.beta``)."""
    out = copy.deepcopy(base)
    for key, value in assignment.items():
        container, idx = _walk(out, key)
        if isinstance(container[idx], list):
            container[idx] = [value] * len(container[idx])
        else:
            container[idx] = value
    return out


def _canonical(obj: Any) -> Any:
    """JSON-stable copy: floats by repr (exact), keys sorted by json.dumps."""
    if isinstance(obj, dict):
        return {str(k): _canonical(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_canonical(v) for v in obj]
    if isinstance(obj, float):
        if not math.isfinite(obj):
            raise SweepError(f"non-finite value {obj!r} in a design")
        return obj
    return obj


def design_key(mapping: dict, metrics: list[str] | tuple[str, ...], resolution, version: str | None = None,
               units: dict[str, str] | None = None) -> str:
    """SHA-256 (hex) of the derived mapping, the sorted metric names, their ``units`` ({name: unit},
    so a metric whose unit changes is computed again, never mixed with old values), the resolution
    and the version."""
    res = {k: float(v) if isinstance(v, int) and not isinstance(v, bool) else v for k, v in asdict(resolution).items()}
    doc = {
        "parameters": _canonical(mapping),
        "metrics": sorted(metrics),
        "units": dict(sorted((units or {}).items())),
        "resolution": _canonical(res),  # 20 and 20.0 mm are one resolution
        "version": version or package_version(),
    }
    text = json.dumps(doc, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


def validate(mapping: dict) -> RobotParameters:
    """The derived mapping through the parameter file's rules (ParameterError if invalid)."""
    return parse_parameters(copy.deepcopy(mapping), source_path="<design>")


DESIGN_TMP_PREFIX = "sixplusthree-design-"  # + PID-: the runner removes the folders of processes that are gone


@dataclass
class DesignContext:
    """What a metric function receives: the validated parameters and, built on first use, the
    robot (the xacro model reads its parameters from a file, so the mapping is written to a
    temporary YAML file for the build only). ``cache`` lets metrics share work (e.g. one
    orientational workspace for two metrics)."""

    mapping: dict
    params: RobotParameters
    cache: dict = field(default_factory=dict)

    @cached_property
    def robot(self):
        """The design's robot, loaded from its parameter mapping written to a temporary ``design.yaml``
        (kept until :meth:`close`: the workspace's process pool rebuilds the robot from it); built once."""
        from ..model.loading import load_robot

        # kept until close(): the robot's params.source_path names this file (the workspace's
        # process pool rebuilds the robot from it)
        self._tmpdir = tempfile.TemporaryDirectory(prefix=f"{DESIGN_TMP_PREFIX}{os.getpid()}-")
        path = Path(self._tmpdir.name) / "design.yaml"
        path.write_text(yaml.safe_dump(self.mapping, sort_keys=False))
        return load_robot(parse_parameters(copy.deepcopy(self.mapping), source_path=str(path)))

    def close(self) -> None:
        """Remove the design's temporary parameter file, if one was made."""
        tmp = self.__dict__.pop("_tmpdir", None)
        if tmp is not None:
            tmp.cleanup()

    @cached_property
    def geometry(self):
        """The design's :class:`~sixplusthree.geometry.RobotGeometry` (no model loaded); built once."""
        from ..geometry import RobotGeometry

        return RobotGeometry.from_parameters(self.params)
