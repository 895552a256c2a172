"""Expand the xacro model into the URDF of the opened tree and its loop-closure sidecar.

The sidecar follows the "Extended URDF" YAML of Gepetto's example-parallel-robots
(``closed_loop`` frame pairs, ``type``, ``name_mot``) with our own fields (``planar``,
``redundant``, ``gripper``, ``motors``, ``root``). It is the single source of the loop
constraints: :mod:`sixplusthree.model.loading` builds every constraint from it.

:func:`write_description` writes the pair as one :class:`~sixplusthree.io.OutputSet` (both
files or neither), and :func:`check_urdf_numbers` refuses a URDF with a non-finite number.
"""

from __future__ import annotations

import hashlib
import math
import os
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import yaml

from ..errors import ParameterError
from ..io import OutputSet, check_writable_file
from ..parameters import RobotParameters, load_parameters

LEGS = (1, 2, 3)
ROOT_JOINT = "platform_floating"
PLATFORM_FRAME = "platform"


def actuated_joint_names() -> list[str]:
    """The nine motors, in the paper's order: leg 1 joints 1-3, leg 2, leg 3 (eq. 17)."""
    return [f"leg{i}_theta{j}" for i in LEGS for j in (1, 2, 3)]


def redundant_joint_names() -> list[str]:
    """Names of the three redundant joints beta_i (``leg{i}_beta``)."""
    return [f"leg{i}_beta" for i in LEGS]


@dataclass(frozen=True)
class Description:
    """URDF text and closure-sidecar text generated from one parameter set."""

    params: RobotParameters
    urdf: str
    closures: str

    @property
    def closure_data(self) -> dict:
        """The closure sidecar parsed (dict)."""
        return yaml.safe_load(self.closures)


def _xacro_main() -> Path:
    """The xacro entry file: packaged as ``sixplusthree.model_sources`` in a wheel, ``xacro/`` in a checkout."""
    checkout = Path(__file__).resolve().parents[3] / "xacro" / "sixplusthree.urdf.xacro"
    if checkout.is_file():
        return checkout
    return Path(str(resources.files("sixplusthree.model_sources") / "sixplusthree.urdf.xacro"))


# xacro expansion costs ~0.85 s; the same parameter file and xacro sources give the same text
_XACRO_CACHE: dict[tuple, str] = {}


def _xacro_key(params: RobotParameters, main: Path) -> tuple:
    """The inputs of one expansion: the parameter file's bytes, its name, the set's per-leg
    corrections (an in-memory set, e.g. ``calibration.sets.with_per_leg``, keeps its file) and
    every xacro source."""
    sources = tuple(
        (p.name, hashlib.sha256(p.read_bytes()).hexdigest()) for p in sorted(main.parent.glob("*.xacro"))
    )
    param_bytes = Path(params.source_path).read_bytes()
    return (params.name, os.path.abspath(params.source_path), hashlib.sha256(param_bytes).hexdigest(),
            repr(params.per_leg), sources)


def _expand_xacro(params: RobotParameters) -> str:
    """URDF text of the parameter set, expanded once per process for the same inputs."""
    main = _xacro_main()
    if not Path(params.source_path).is_file():  # a set parsed from memory: xacro reports the error
        return _run_xacro(params, main)
    key = _xacro_key(params, main)
    text = _XACRO_CACHE.get(key)
    if text is None:
        text = _XACRO_CACHE[key] = _run_xacro(params, main)
    return text


def per_leg_frames(params: RobotParameters) -> dict:
    """The per-leg frames and lengths the xacro model takes for a set with ``per_leg``
    corrections (:class:`~sixplusthree.geometry.RobotGeometry`): per leg the mount origin F_i,
    the first joint's origin and rpy in the mount frame (x along e_i1, the theta2/theta3 frames
    then have z = e_i2), the theta2/theta3 joint rpy (e_i2 tilted towards e_i1), the offset of S_i
    along e_i2, motor i1's placement, the link lengths, the platform point d_i and the frame of
    its revolute (tilted axis)."""
    import numpy as np
    import pinocchio as pin

    from ..geometry import RobotGeometry

    geom = RobotGeometry.from_parameters(params)
    half = params.motor.thickness / 2.0
    legs = []
    for i in range(3):
        c, s = math.cos(geom.phi[i]), math.sin(geom.phi[i])
        Rm = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        e1 = geom.e1[i]
        y1 = -geom.sigma * geom.e2_0[i]  # the theta2 joint's z = Rx(sigma pi / 2) of link i1's frame
        R1 = Rm.T @ np.column_stack([e1, y1, np.cross(e1, y1)])
        le1 = float(geom.legs.l_e1[i])
        Ry = pin.utils.rotate("y", math.pi / 2.0)
        leg = {"mount_xyz": _xyz(geom.F[i]),
               "theta1_xyz": _xyz(Rm.T @ (-le1 * e1)),
               "theta1_rpy": _xyz(pin.rpy.matrixToRpy(R1)),
               "motor1_xyz": _xyz(Rm.T @ (-(le1 + half) * e1)),
               "motor1_rpy": _xyz(pin.rpy.matrixToRpy(R1 @ Ry)),
               "d_xyz": _xyz(geom.d[i]),
               # the beta joint's frame: x its beta = 0 direction, z its (tilted) axis
               "d_rpy": _xyz(pin.rpy.matrixToRpy(geom.R4[i] @ Rm)),
               # the theta2/theta3 joints: Rx(sigma pi / 2), then e_i2 tilted towards e_i1 by g
               "fivebar_rpy": _xyz(pin.rpy.matrixToRpy(pin.utils.rotate("x", geom.sigma * math.pi / 2.0)
                                                      @ pin.utils.rotate("y", float(geom.e2_tilt[i])))),
               "S_offset": float(geom.S_offset[i])}
        leg |= {k: float(getattr(geom.legs, k)[i]) for k in ("l_e1", "l2", "l3", "l4", "l5", "l6", "l7")}
        legs.append(leg)
    return {"legs": legs}


def _xyz(v) -> str:
    """An URDF vector attribute "x y z" (shortest round-tripping float texts)."""
    return " ".join(repr(float(x)) for x in v)


def _run_xacro(params: RobotParameters, main: Path) -> str:
    import tempfile

    import xacro  # imported here: xacro prints to stderr on import of some ROS helpers

    mappings = {"params": os.path.abspath(params.source_path)}
    with tempfile.TemporaryDirectory(prefix="sixplusthree-xacro-") as tmp:
        if params.per_leg is not None:  # xacro reads the derived frames from a YAML file of its own
            legs = Path(tmp) / "legs.yaml"
            legs.write_text(yaml.safe_dump(per_leg_frames(params)))
            mappings["legs"] = str(legs)
        doc = xacro.process_file(str(main), mappings=mappings)
    text = doc.toprettyxml(indent="  ")
    # xacro's banner names the absolute source path; replace it so the output is reproducible.
    text = re.sub(r"<!-- =+ -->\n(<!-- \|.*\| -->\n)+<!-- =+ -->\n", "", text)
    banner = (
        f"<!-- Generated by `sixplusthree urdf` with the parameter set {params.name} from xacro/sixplusthree.urdf.xacro.\n"
        "     Opened tree: loops are cut at S_i and at one five-bar revolute per leg; the cuts are in\n"
        f"     {params.name}.closures.yaml beside this file. Do not edit by hand. -->\n"
    )
    return text.replace('<?xml version="1.0" ?>\n', '<?xml version="1.0" ?>\n' + banner, 1)


def _closures(params: RobotParameters) -> str:
    pairs, types, planar = [], [], []
    for i in LEGS:
        pairs.append([f"leg{i}_S_on_link3", f"leg{i}_S_on_link4"])
        types.append("3d")
        planar.append(False)
        pairs.append([f"leg{i}_G_on_link3", f"leg{i}_G_on_link5"])
        types.append("3d")
        planar.append(True)
    m = params.motor
    data = {
        "closed_loop": pairs,
        "type": types,
        "name_mot": actuated_joint_names(),
        # --- sixplusthree extensions -------------------------------------------------
        "planar": planar,
        "planar_note": (
            "planar: the cut is a revolute joint of a planar loop; the first frame's z axis is the "
            "joint axis, so the z row of the 3D point constraint (in that frame) is identically zero "
            "and is dropped"
        ),
        "root": {"joint": ROOT_JOINT, "type": "floating", "frame": PLATFORM_FRAME},
        "redundant": redundant_joint_names(),
        "motors": {
            name: {
                "armature": m.rotor_inertia,
                "encoder_counts": m.encoder_counts,
                "torque_continuous": m.torque_continuous,
                "torque_peak": m.torque_peak,
            }
            for name in actuated_joint_names()
        },
        "gripper": None,
        "params": params.name,
    }
    if params.gripper is not None:
        data["gripper"] = {
            "A": params.gripper.A,
            "relation": "delta_1 = A (1/2 + cos beta_1), delta_3 = A (1/2 - cos beta_3)  (eq. 40)",
            "beta_2": params.gripper.beta_2,
            "coupling": {
                f"leg{i}_jaw_crank_joint": {"mimic": f"leg{i}_beta", "multiplier": 1.0, "offset": 0.0}
                for i in params.gripper.legs
            }
            | {
                f"leg{i}_jaw_joint": {"mimic": f"leg{i}_beta", "multiplier": -1.0, "offset": 0.0}
                for i in params.gripper.legs
            },
        }
    header = (
        f"# Loop closures of the opened tree in {params.name}.urdf (Extended URDF sidecar).\n"
        "# closed_loop/type/name_mot follow Gepetto's example-parallel-robots; the rest is ours.\n"
    )
    return header + yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=100)


def build_description(params: RobotParameters | str | Path = "prototype") -> Description:
    """Generate the URDF and the closure sidecar text for a parameter set (no file written)."""
    p = load_parameters(params, warn=False) if not isinstance(params, RobotParameters) else params
    urdf = _expand_xacro(p)
    check_urdf_numbers(urdf, p.source_path)
    return Description(params=p, urdf=urdf, closures=_closures(p))


# attributes of a URDF that hold numbers (space-separated lists for xyz, rpy, axis, size)
_NUMERIC_ATTRIBUTES = {"xyz", "rpy", "value", "ixx", "ixy", "ixz", "iyy", "iyz", "izz", "lower", "upper",
                       "effort", "velocity", "radius", "length", "size", "multiplier", "offset"}


def check_urdf_numbers(urdf: str, source: str = "the parameter set") -> None:
    """Every numeric attribute of the URDF is a finite number (Pinocchio silently drops an
    ``ixx="inf"``). Names the element and its link or joint; raises ParameterError."""
    # comments dropped first: the banner's "--params" is not well-formed XML for ElementTree
    root = ET.fromstring(re.sub(r"<!--.*?-->", "", urdf, flags=re.S))
    for owner in root:
        for el in owner.iter():
            for attr, text in el.attrib.items():
                if attr not in _NUMERIC_ATTRIBUTES or el.tag == "color":
                    continue
                for token in text.split():
                    try:
                        v = float(token)
                    except ValueError:
                        raise ParameterError(
                            f"{source}: the URDF would hold {attr}={text!r} in <{el.tag}> of {owner.tag} "
                            f"{owner.get('name')!r}, not a number"
                        ) from None
                    if not math.isfinite(v):
                        raise ParameterError(
                            f"{source}: the URDF would hold {attr}={text!r} in <{el.tag}> of {owner.tag} "
                            f"{owner.get('name')!r}; check the parameters that size it (lengths, masses, radii)"
                        )


def closures_path_for(urdf_path: str | Path) -> Path:
    """The closure sidecar beside a URDF: ``<stem>.closures.yaml``."""
    p = Path(urdf_path)
    stem = p.name[: -len(".urdf")] if p.name.endswith(".urdf") else p.name
    return p.with_name(stem + ".closures.yaml")


def description_outputs(out: str | Path) -> OutputSet:
    """The output set of ``sixplusthree urdf``: ``out`` and its closure sidecar, preflighted
    (missing parent folders of ``out`` are created when it is written)."""
    out = check_writable_file(out, "--out", make_parents=True)  # first: "" has no sidecar name
    return OutputSet.files([out, closures_path_for(out)], what="--out", make_parents=True)


def write_description(params: RobotParameters | str | Path, out: str | Path) -> tuple[Path, Path]:
    """Write ``out`` (URDF) and the closure sidecar beside it, as one unit: both or neither.
    The destination is checked before the model is generated."""
    out = Path(out)
    closures = closures_path_for(out)
    outputs = description_outputs(out)  # preflight
    desc = build_description(params)
    with outputs as o:
        o.write(out.name, desc.urdf)
        o.write(closures.name, desc.closures)
    return out, closures
