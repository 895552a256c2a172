"""Parameter sets with per-leg corrections: the deviation vector, random "built robot"
perturbations, and the YAML text of a loadable set (truth.yaml, calibrated.yaml).

The deviation vector (:data:`KINDS`, SI) is the ``per_leg`` section of the
parameter set flattened in a fixed order (66 numbers): F_offset (9, m), e1_tilt (6, rad), l_e1, l2..l7 (21, m),
d_offset (6, m), encoder_zero (9, rad), then the out-of-plane deviations e2_tilt (3, rad),
S_offset (3, m), d_axis_tilt (6, rad), d_offset_z (3, m). :func:`names` gives each entry a name
such as ``leg2.F_offset.z``, ``encoder_zero.theta_31`` or ``leg1.d_axis_tilt.about_rho``.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import yaml

from ..parameter_files import read_parameter_text, safe_yaml_load
from ..parameters import PER_LEG_LENGTHS, PerLeg, RobotParameters, check_name, parse_parameters

# (kind, size, unit): the blocks of the deviation vector, in order
KINDS = (("F_offset", 9, "m"), ("e1_tilt", 6, "rad")) + tuple((k, 3, "m") for k in PER_LEG_LENGTHS) + (
    ("d_offset", 6, "m"), ("encoder_zero", 9, "rad"),
    ("e2_tilt", 3, "rad"), ("S_offset", 3, "m"), ("d_axis_tilt", 6, "rad"), ("d_offset_z", 3, "m"))
_MATRIX_KINDS = ("F_offset", "e1_tilt", "d_offset", "d_axis_tilt")  # (3, n) per leg
SIZE = sum(n for _, n, _ in KINDS)


def names() -> list[str]:
    """The name of each entry of the deviation vector."""
    out = []
    for kind, _n, _ in KINDS:
        if kind == "F_offset":
            out += [f"leg{i + 1}.F_offset.{c}" for i in range(3) for c in "xyz"]
        elif kind == "e1_tilt":
            out += [f"leg{i + 1}.e1_tilt.{c}" for i in range(3) for c in ("about_u", "about_e2")]
        elif kind == "d_offset":
            out += [f"leg{i + 1}.d_offset.{c}" for i in range(3) for c in "xy"]
        elif kind == "d_axis_tilt":
            out += [f"leg{i + 1}.d_axis_tilt.{c}" for i in range(3) for c in ("about_rho", "about_t")]
        elif kind == "encoder_zero":
            out += [f"encoder_zero.theta_{i + 1}{j + 1}" for i in range(3) for j in range(3)]
        else:
            out += [f"leg{i + 1}.{kind}" for i in range(3)]
    return out


def kind_of() -> list[str]:
    """The kind (block of :data:`KINDS`) of each entry of the deviation vector."""
    return [k for k, n, _ in KINDS for _ in range(n)]


def units() -> list[str]:
    """The unit of each entry of the deviation vector ("m" or "rad")."""
    return [u for _, n, u in KINDS for _ in range(n)]


def to_vector(per_leg: PerLeg | None) -> np.ndarray:
    """The deviation vector (:data:`SIZE`,) of a ``per_leg`` section (zeros for None)."""
    if per_leg is None:
        return np.zeros(SIZE)
    return np.concatenate([np.ravel(np.asarray(getattr(per_leg, k), dtype=float)) for k, _, _ in KINDS])


def from_vector(x: np.ndarray) -> PerLeg:
    """The ``per_leg`` section of a deviation vector."""
    x = np.asarray(x, dtype=float)
    out, o = {}, 0
    for kind, n, _ in KINDS:
        block = x[o:o + n]
        o += n
        if kind in _MATRIX_KINDS:
            out[kind] = tuple(tuple(float(v) for v in row) for row in block.reshape(3, -1))
        else:
            out[kind] = tuple(float(v) for v in block)
    return PerLeg(**out)


def with_per_leg(params: RobotParameters, per_leg: PerLeg | np.ndarray) -> RobotParameters:
    """``params`` with its ``per_leg`` section replaced (no file; for the kinematics only)."""
    pl = per_leg if isinstance(per_leg, PerLeg) else from_vector(per_leg)
    return dataclasses.replace(params, per_leg=pl)


def random_deviation(rng: np.random.Generator, position_m: float = 1e-3, angle_rad: float = np.deg2rad(0.5),
                     encoder_rad: float = np.deg2rad(2.0)) -> np.ndarray:
    """A "built robot": uniform errors of +-position_m on positions and lengths, +-angle_rad on
    axes and +-encoder_rad on the encoder zeros (defaults: what a careful build leaves)."""
    scale = np.array([{"m": position_m, "rad": angle_rad}[u] for u in units()])
    scale[np.array(kind_of()) == "encoder_zero"] = encoder_rad
    return rng.uniform(-1.0, 1.0, SIZE) * scale


def _per_leg_mapping(pl: PerLeg) -> dict:
    return {f.name: [list(r) if isinstance(r, tuple) else r for r in getattr(pl, f.name)]
            for f in dataclasses.fields(PerLeg)}


def parameter_text(params: RobotParameters, per_leg: PerLeg | np.ndarray, name: str, description: str,
                   source: str) -> str:
    """The YAML text of ``params`` (its own file, every other key and comment-free) with the
    ``per_leg`` section ``per_leg``, the set's ``name`` and ``description`` and
    ``sources.per_leg = source``. The text is parsed back before it is returned, so what is
    written is a loadable set."""
    check_name(name)
    pl = per_leg if isinstance(per_leg, PerLeg) else from_vector(per_leg)
    data = safe_yaml_load(read_parameter_text(params.source_path), params.source_path)
    data = dict(data)
    data["name"] = name
    data["description"] = description
    data["per_leg"] = _per_leg_mapping(pl)
    data["sources"] = dict(data["sources"]) | {"per_leg": source}
    if params.jig is not None and "jig" not in data:
        data["jig"] = {k: list(v) for k, v in dataclasses.asdict(params.jig).items()}
    text = f"# Parameter set {name}: {description}\n" + yaml.safe_dump(data, sort_keys=False, width=100)
    parse_parameters(yaml.safe_load(text), source_path=f"<{name}>")  # refuse to write what cannot be read
    return text


