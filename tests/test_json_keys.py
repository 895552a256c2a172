"""One convention for every number in JSON: every key of a number (or of an array of numbers)
names its SI unit by a suffix, or is one of the known unitless names; mm and deg appear only on
flags and in text. Checked over the --json output of every command that has one and over every
summary.json of a tiny report (built once per session, ``tiny_report`` of conftest). Also: values
that start with '-' parse as values (``--branch -/outer/p``), and view takes ``--gripper-mm``."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from sixplusthree.cli import build_parser, main

# SI unit suffixes: metres, radians, kilograms, newton metres, seconds and their products; _si for
# a block of mixed SI units whose components the docs list (a 6 x 6 inertia, accelerations along
# and about axes)
SI_SUFFIX = re.compile(
    r"_(m|m2|m3|rad|rad3|kg|kg_m2|nm|nms|n|s|hz|m_s|m_s2|rad_s|rad_s2|per_s2|si)(_max|_min|_ours|_beta_free)?$"
)
# unitless numbers: ratios, counts, indices, measures in [0, 1], ranks, shares, fit qualities
UNITLESS_SUFFIX = re.compile(r"(_rel|_rel_error_max|_rel_error|_share_max|_fraction|_rank|_rows|_count|_counts|_r2|"
                             r"_ratio|_over_R_p|_measure|_per_axis|_deviation|_deviation_between_poses|"
                             r"_deviation_from_formula)$|^n_|^n[a-z]+$")
UNITLESS_NAMES = {
    "q", "q_reference",  # Pinocchio configurations (SI: rad, and m for the free-flyer's position)
    "rotation",  # rotation matrix
    "selected", "leg", "mobility", "collision_pairs", "constraint_rank", "constraint_rows",
    "tolerance", "minimum", "measure", "counterpart_threshold",  # singularity measures in [0, 1]
    "contact_pairs", "solver_iterations_max", "configurations", "equality_rank", "equality_rows", "point_anchors",
    # counts of a study: steps, poses evaluated, march anomalies, failures, switches, layers, motors, encoder
    # counts per turn, repetitions of a benchmark, the grid's shape, the load average of the machine
    "steps", "evaluations", "march_anomalies", "ik_failures", "mode_switches", "assembly_newton_polishes",
    "convex_layers", "nonconvex_layers", "moving_motors", "encoder_counts", "repeat", "grid_shape", "load_average",
    "jobs", "max_measure_at_touching_points",
}
# blocks whose keys are names, not quantities: their values are unitless (measures, counts of the limit that
# stopped a ray, strokes per axis) or in the unit of a sibling "unit" key (the limits block of ik, fk and view)
NAMED_BLOCKS = {"measures", "stopped_by", "zero_torsion_stopped_by", "nearest_counts", "perceived_mass_paper_way_strokes"}
UNIT_BLOCK_KEYS = {"value", "margin", "min", "max", "limit"}
# a row that names its unit (a parameter's row, a row of the paper's table): its values are in that unit
ROW_UNITS = {"m", "rad", "kg", "s", "nm", "N m", "kg m^2", "rad/s", "counts/turn", "", "deg", "mm", "m/s^2",
             "rad/s^2", "us", "N", "Hz", "m^3", "R_p", "points"}
ROW_VALUE_KEYS = {"value", "ours", "paper_value"}
# the report's record of a stage echoes the stage's options: the study's option names, as its flags (mm, deg)
FLAG_ECHO = {"options"}


def _is_number(v) -> bool:
    if isinstance(v, bool) or v is None:
        return False
    if isinstance(v, (int, float)):
        return True
    if isinstance(v, list) and v:
        return all(_is_number(x) or x is None for x in v) and any(_is_number(x) for x in v)
    return False


def offending_keys(obj, path: str = "", unit_block: bool = False) -> list[str]:
    """Keys of numbers that break the convention, as paths."""
    bad = []
    if isinstance(obj, list):
        for v in obj:
            bad += offending_keys(v, path + "[]", unit_block)
        return bad
    if not isinstance(obj, dict):
        return bad
    unit_block = unit_block or obj.get("unit") in ("m", "rad", "kg", "s", "nm")
    row = isinstance(obj.get("unit"), str) and obj["unit"] in ROW_UNITS
    for k, v in obj.items():
        p = f"{path}/{k}"
        if row and k in ROW_VALUE_KEYS:
            continue
        if isinstance(v, dict):
            if SI_SUFFIX.search(k) or UNITLESS_SUFFIX.search(k) or k in NAMED_BLOCKS or k in FLAG_ECHO:
                continue  # the block's keys are directions, legs or measure names in the parent's unit
            bad += offending_keys(v, p, unit_block and k in UNIT_BLOCK_KEYS)
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            bad += offending_keys(v, p)
        elif _is_number(v):
            ok = (SI_SUFFIX.search(k) or UNITLESS_SUFFIX.search(k) or k in UNITLESS_NAMES
                  or (unit_block and k in UNIT_BLOCK_KEYS))
            if not ok:
                bad.append(p)
    return bad


def test_the_checker_catches_a_bad_key():
    assert offending_keys({"position_mm": [1.0, 2.0], "ok": True, "a": {"beta_deg": 3.0}}) == ["/position_mm", "/a/beta_deg"]
    assert offending_keys({"x_m": 1.0, "perceived_mass_kg": {"x": 1.0}, "lim": {"unit": "rad", "value": 1.0}}) == []


@pytest.mark.slow
def test_every_summary_json_of_a_tiny_report_is_si(tiny_report):
    """Every summary.json of a tiny report (the report's and each stage's) keeps the convention."""
    files = sorted(tiny_report["out"].rglob("summary.json"))
    assert len(files) > 20  # the report's and one per stage that ran
    bad = {f.relative_to(tiny_report["out"]).as_posix(): offending_keys(json.loads(f.read_text())) for f in files}
    assert {k: v for k, v in bad.items() if v} == {}


def _json_of(capsys, *args) -> dict:
    capsys.readouterr()
    assert main(list(args)) == 0
    return json.loads(capsys.readouterr().out)


def _ik_theta(capsys) -> list[str]:
    out = _json_of(capsys, "ik", "--position-mm", "0", "0", "350", "--json")
    return [repr(float(v)) for v in out["actuated_rad"]]


COMMANDS = {
    "ik": ["ik", "--position-mm", "10", "-20", "340", "--rpy-deg", "5", "0", "10", "--json"],
    "ik --all-branches": ["ik", "--position-mm", "0", "0", "350", "--all-branches", "--json"],
    "info": ["info", "--json"],
    "info paper_workspace": ["info", "--params", "paper_workspace", "--json"],
    "dynamics pose": ["dynamics", "pose", "--position-mm", "0", "0", "330", "--json"],
    "singularity check": ["singularity", "check", "--json"],
}


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_json_keys_are_si(capsys, name):
    assert offending_keys(_json_of(capsys, *COMMANDS[name])) == []


def test_fk_json_keys_are_si(capsys):
    out = _json_of(capsys, "fk", "--actuated-rad", *_ik_theta(capsys), "--all", "--json")
    assert offending_keys(out) == []


def test_export_json_keys_are_si(capsys, tmp_path):
    out = _json_of(capsys, "export", "mjcf", "--out", str(tmp_path / "robot.xml"), "--json")
    assert offending_keys(out) == []


def test_every_json_command_is_covered():
    """Every subcommand with a --json flag is in the lists above (a new one must be added)."""
    seen = set()

    def walk(parser, name):
        for a in parser._actions:
            if "--json" in a.option_strings:
                seen.add(name)
            if a.choices and isinstance(a.choices, dict):
                for sub, p in a.choices.items():
                    walk(p, f"{name} {sub}".strip())

    walk(build_parser(), "")
    assert seen == {"ik", "fk", "info", "dynamics pose", "singularity check", "export mjcf"}


def test_singularity_check_echoes_the_pose_in_si(capsys):
    out = _json_of(capsys, "singularity", "check", "--position-mm", "0", "10", "340", "--rpy-deg", "0", "5", "0",
                   "--beta-deg", "80", "90", "100", "--json")
    assert out["position_m"] == pytest.approx([0.0, 0.01, 0.34])
    assert out["rpy_rad"] == pytest.approx(np.deg2rad([0, 5, 0]))
    assert out["beta_rad"] == pytest.approx(np.deg2rad([80, 90, 100]))


@pytest.mark.parametrize("branch", ["-/outer/p", "-/inner/x"])
def test_dash_values_parse_without_equals(capsys, branch):
    spaced = _json_of(capsys, "ik", "--position-mm", "0", "0", "350", "--branch", branch, "--json")
    glued = _json_of(capsys, "ik", "--position-mm", "0", "0", "350", f"--branch={branch}", "--json")
    assert spaced["branch"] == glued["branch"] == [branch] * 3
    assert spaced["actuated_rad"] == glued["actuated_rad"]


def test_negative_numbers_and_missing_value(capsys):
    out = _json_of(capsys, "ik", "--position-mm", "-1e1", "-20", "340", "--rpy-deg", "-5", "0", "-10", "--json")
    assert out["position_m"] == pytest.approx([-0.01, -0.02, 0.34])
    capsys.readouterr()
    with pytest.raises(SystemExit) as exc:  # an option after --branch is still an option: the value is missing
        main(["ik", "--position-mm", "0", "0", "350", "--branch", "--json"])
    assert exc.value.code == 2
    assert "--branch: expected one argument" in capsys.readouterr().err


def test_view_takes_gripper_openings_as_ik(capsys, tmp_path):
    ik = _json_of(capsys, "ik", "--position-mm", "0", "0", "350", "--gripper-mm", "10", "20", "--json")
    capsys.readouterr()
    html = tmp_path / "v.html"
    assert main(["view", "--gripper-mm", "10", "20", "--html", str(html), "--no-plucker"]) == 0
    text = capsys.readouterr().out
    b = np.rad2deg(ik["beta_rad"])
    assert f"beta = ({b[0]:.1f}, {b[1]:.1f}, {b[2]:.1f}) deg" in text
    assert "delta_1 = 10.0 mm, delta_3 = 20.0 mm" in text and html.is_file()
