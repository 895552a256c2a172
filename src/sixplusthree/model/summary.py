"""What a parameter set's closed-loop model is, in one dict: sizes, closure rank and mobility,
masses, files, and every number of the parameter file with its unit and its source.

:func:`model_summary` is what ``sixplusthree info`` prints; :data:`DESCRIPTION`
(``model.description``) is the study of the report's model section: the summary, the parameter
table with its sources, and the URDF and closure sidecar generated from the parameter set.
The source of a parameter is the comment on its line of the YAML file (``R_b: 0.250  # base
circumradius, Sec. VII``), else the comment of the enclosing key's line, else the entry of the
file's ``sources`` mapping for its top-level section.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from ..description.urdf import build_description, closures_path_for
from ..io import OutputSet
from ..paper import PAPER
from ..study import Study
from .assembly import mobility, residual_norm
from .configuration import reference_configuration
from .loading import Robot

# Units of the parameter keys (the last component of the key path; SI as the files are).
_ANGLE_KEYS = {"alpha", "beta", "beta_limits", "beta_2", "closing_azimuth", "spherical_range", "s2_s7_angle"}
_UNITS = {
    "mass": "kg",
    "crank_mass": "kg",
    "jaw_mass": "kg",
    "rotor_inertia": "kg m^2",
    "torque_continuous": "N m",
    "torque_peak": "N m",
    "velocity_limit": "rad/s",
    "encoder_counts": "counts/turn",
}
_LENGTH_KEYS = {
    "R_b", "R_p", "l_e1", "l2", "l3", "l4", "l5", "l6", "l7", "A", "pivot_height", "jaw_length",
    "min_S_to_axis1", "link_radius", "safety_distance", "platform_min_z", "radius", "thickness",
    "tube_radius", "position",
}


def parameter_unit(key: str) -> str:
    """SI unit of a parameter key path such as ``geometry.R_b`` or ``inertia.link2.mass``."""
    last = key.split(".")[-1].split("[")[0]
    if last in _ANGLE_KEYS:
        return "rad"
    if last in _LENGTH_KEYS:
        return "m"
    return _UNITS.get(last, "")


def _comment(lines: list[str], line: int, col: int) -> str:
    """The ``# ...`` comment on ``lines[line]`` after column ``col`` ('' if none)."""
    if not 0 <= line < len(lines):
        return ""
    rest = lines[line][col:]
    k = rest.find("#")
    return rest[k + 1:].strip() if k >= 0 else ""


def parameter_table(path: str | Path) -> list[dict]:
    """Every leaf of a parameter YAML file as ``{key, value, unit, source}`` rows, in file order.

    ``value`` is the parsed value in the row's SI ``unit`` (lists stay lists). The
    ``sources`` mapping itself and the free-text ``name``/``description`` are not rows.
    """
    text = Path(path).read_text()
    lines = text.splitlines()
    data = yaml.safe_load(text)
    sources = {str(k): str(v) for k, v in (data.get("sources") or {}).items()}
    root = yaml.compose(text)
    rows: list[dict] = []

    def leaf(node, key: str, inherited: str, section: str) -> None:
        own = _comment(lines, node.end_mark.line, node.end_mark.column)
        source = own or inherited or sources.get(section, "")
        value = yaml.safe_load(yaml.serialize(node))
        unit = parameter_unit(key)
        rows.append({"key": key, "value": value, "unit": unit, "source": source})

    def walk(node, key: str, inherited: str, section: str) -> None:
        if isinstance(node, yaml.MappingNode):
            for k_node, v_node in node.value:
                k = str(k_node.value)
                sub = f"{key}.{k}" if key else k
                sec = section or k
                if not key and k in ("name", "description", "sources"):
                    continue
                line_comment = _comment(lines, k_node.end_mark.line, k_node.end_mark.column)
                if isinstance(v_node, (yaml.MappingNode,)) or (
                    isinstance(v_node, yaml.SequenceNode) and any(not isinstance(c, yaml.ScalarNode) for c in v_node.value)
                ):
                    # a nested block: its key line's comment applies to the children without one
                    walk(v_node, sub, line_comment or inherited, sec)
                elif v_node.tag != "tag:yaml.org,2002:null":  # "gripper: null": no row
                    leaf(v_node, sub, inherited, sec)
        elif isinstance(node, yaml.SequenceNode):
            for j, c in enumerate(node.value):
                sub = f"{key}[{j}]"
                if isinstance(c, (yaml.MappingNode, yaml.SequenceNode)):
                    own = _comment(lines, c.end_mark.line, c.end_mark.column)
                    walk(c, sub, own or inherited, section)
                else:
                    leaf(c, sub, inherited, section)
        elif isinstance(node, yaml.ScalarNode) and node.value not in ("", "null", "~"):
            leaf(node, key, inherited, section)

    walk(root, "", "", "")
    return rows


def body_masses(robot: Robot) -> dict[str, float]:
    """Mass (kg) of every moving body of the tree (what hangs on each joint, fixed children
    merged), named by the first URDF link on that joint."""
    import pinocchio as pin

    model = robot.model
    out = {}
    for j in range(1, model.njoints):
        links = [f.name for f in model.frames if f.type == pin.FrameType.BODY and f.parentJoint == j]
        out[links[0] if links else model.names[j]] = float(model.inertias[j].mass)
    return out


def model_summary(robot: Robot, urdf_dir: str | Path = "urdf") -> dict:
    """Sizes, closures, mobility, masses, files and the parameter table of a loaded robot.

    The URDF and sidecar paths are those of the committed description (``urdf/<set>.urdf``,
    relative to the repository); ``urdf_exists`` says whether they are there from the current
    directory. Masses in kg, lengths in m.
    """
    params = robot.params
    q = reference_configuration(robot)
    rank, mob = mobility(robot, q)
    urdf = Path(urdf_dir) / f"{params.name}.urdf"
    masses = body_masses(robot)
    n_motors_moving = 6  # motors i2 and i3 ride on link i1 (Sec. IX); motor i1 is on the base
    return {
        "params": params.name,
        "params_file": params.source_path,
        "description": params.description,
        "nq": robot.nq,
        "nv": robot.nv,
        "n_actuated": len(robot.actuated_names),
        "actuated_joints": list(robot.actuated_names),
        "redundant_joints": list(robot.redundant_names),
        "constraint_rows": robot.n_constraint_rows,
        "constraint_rank": rank,
        "mobility": mob,
        "reference_residual_m": residual_norm(robot, q),
        "moving_mass_kg": robot.moving_mass(),
        "counterweight_mass_kg": robot.counterweight_mass(),
        "motor_mass_kg": params.motor.mass,
        "moving_motors": n_motors_moving,
        "body_masses_kg": masses,
        "collision_pairs": len(robot.collision_model.collisionPairs),
        "design_warnings": params.design_warnings(),
        "l4_over_R_p": params.geometry.l4 / params.geometry.R_p,
        "alpha_rad": float(params.geometry.alpha),
        "beta_rad": [float(b) for b in params.redundancy.beta],
        "gripper": params.has_gripper,
        "gripper_A_m": params.gripper.A if params.gripper is not None else None,
        "encoder_counts": params.motor.encoder_counts,
        "urdf": str(urdf),
        "closures": str(closures_path_for(urdf)),
        "urdf_exists": urdf.is_file() and closures_path_for(urdf).is_file(),
        "q_reference": np.asarray(q),
        "parameters": parameter_table(params.source_path),
    }


# ------------------------------------------------------------------------------------- study
@dataclass(frozen=True)
class DescriptionOptions:
    """The description study has no resolution: it describes the loaded parameter set."""

    def validate(self) -> None:
        """Nothing to check."""


@dataclass
class DescriptionResult:
    """The model summary of one set (:func:`model_summary`, SI) and its generated URDF and
    closure sidecar (text)."""

    values: dict
    urdf: str
    closures: str

    def summary(self) -> dict:
        """:func:`model_summary` with ``report_files`` (the URDF and the sidecar written)."""
        return self.values


def compute_description(robot: Robot, options: DescriptionOptions, progress: bool = False) -> DescriptionResult:
    """The model summary of ``robot`` and the robot description generated from its parameters."""
    s = model_summary(robot)
    desc = build_description(robot.params)
    name = robot.params.name
    s["report_files"] = {"urdf": f"{name}.urdf", "closures": f"{name}.closures.yaml"}
    return DescriptionResult(s, desc.urdf, desc.closures)


def write_description(result: DescriptionResult, out: OutputSet) -> None:
    """``<set>.urdf``, ``<set>.closures.yaml`` and ``report.md`` (the model table, the design
    warnings, the body masses in kg and the parameters with their sources)."""
    s = result.values
    name = s["params"]
    out.write(s["report_files"]["urdf"], result.urdf)
    out.write(s["report_files"]["closures"], result.closures)
    lines = [
        f"Parameter set `{s['params']}` ({s['description']}), read from `{Path(s['params_file']).name}`.",
        "",
        "| quantity | value |",
        "|---|---|",
        f"| configuration | nq = {s['nq']}, nv = {s['nv']}, {s['n_actuated']} actuated joints, redundant: {', '.join(s['redundant_joints'])} |",
        f"| loop closures | {s['constraint_rows']} rows, rank {s['constraint_rank']}, mobility {s['mobility']} "
        f"(residual at the reference pose {s['reference_residual_m']:.1e} m) |",
        f"| moving mass | {s['moving_mass_kg']:.3f} kg (paper: about {PAPER['moving_mass_kg']:g} kg) |",
        f"| counterweights | {s['counterweight_mass_kg']:.3f} kg (paper: {PAPER['counterweight_mass_kg']:g} kg) |",
        f"| motors | {s['moving_motors']} of 9 moving, {s['motor_mass_kg']:.3f} kg each |",
        f"| collision pairs | {s['collision_pairs']} |",
        f"| l4 / R_p | {s['l4_over_R_p']:.3f} (eq. 35 asks < {PAPER['l4_bound_over_R_p']:g}) |",
        f"| committed description | `{s['urdf']}`, `{s['closures']}` |",
        f"| in this report | [{name}.urdf]({name}.urdf), [{name}.closures.yaml]({name}.closures.yaml) |",
        "",
    ]
    lines += [f"**Design warning:** {w}" for w in s["design_warnings"]]
    lines += ["", "Body masses (kg): " + ", ".join(f"{k} {v:.3f}" for k, v in s["body_masses_kg"].items() if v > 0), ""]
    lines += ["### Parameters and their sources", "", "| parameter | value | unit | source |", "|---|---|---|---|"]
    for r in s["parameters"]:
        v = r["value"]
        txt = _fmt_value(v)
        if r["unit"] == "rad" and isinstance(v, (int, float, list)) and not isinstance(v, bool):
            txt += f" ({_fmt_value(np.degrees(np.asarray(v, dtype=float)).round(9).tolist())} deg)"
        src = r["source"].replace("|", "/")
        lines.append(f"| `{r['key']}` | {txt} | {r['unit']} | {src} |")
    out.write("report.md", "\n".join(["## Model", ""] + lines) + "\n")


def _fmt_value(v) -> str:
    if isinstance(v, list):
        return "[" + ", ".join(_fmt_value(x) for x in v) + "]"
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


DESCRIPTION = Study("model.description", "Model, parameters and URDF", DescriptionOptions, compute_description,
                    write_description)
