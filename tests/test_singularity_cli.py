"""``sixplusthree singularity check | locus | map`` as a user runs them."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from sixplusthree.io import OUTPUT_MARKER, marker_bytes
from tests.conftest import run_cli

pytestmark = pytest.mark.cli


def check_json(cli, *args):
    code, out, err = cli("singularity", "check", "--json", *args)
    assert code == 0, err
    return json.loads(out)


def test_check_json_keys_generic_pose(cli):
    out = check_json(cli, "--params", "paper_workspace", "--position-mm", "0", "0", "350", "--rpy-deg", "10", "-5", "30")
    for key in ("singular", "nearest", "measures", "tolerance"):
        assert key in out
    assert out["singular"] is False
    assert out["nearest"] in out["measures"]
    assert out["measures"][out["nearest"]] == min(v for k, v in out["measures"].items() if k != "platform.det_J")
    assert out["beta_rad"] == pytest.approx(np.deg2rad([97.0, 97.0, 97.0]))  # the parameter set's beta
    assert out["position_m"] == pytest.approx([0.0, 0.0, 0.35]) and out["rpy_rad"] == pytest.approx(np.deg2rad([10, -5, 30]))
    assert len(out["measures"]) == 15 and all(0.0 <= v <= 1.0 + 1e-12 for v in out["measures"].values())


def test_check_flags_set_two_and_uses_pinocchio_rpy(cli):
    # beta = 0 is outside the prototype's [60, 120] deg stops: the paper's set has no stop
    out = check_json(cli, "--params", "paper_workspace", "--beta-deg", "0", "0", "0", "--rpy-deg", "20", "10", "-40")
    assert out["singular"] is True and out["nearest"] == "platform.set_two"
    # the same pose through the library, Q from pin.rpy.rpyToMatrix
    import pinocchio as pin

    from sixplusthree.geometry import REFERENCE_POSITION, RobotGeometry
    from sixplusthree.parameters import load_parameters
    from sixplusthree.singularity.measures import check_pose

    geom = RobotGeometry.from_parameters(load_parameters("paper_workspace"))
    Q = pin.rpy.rpyToMatrix(*np.radians([20.0, 10.0, -40.0]))
    ref = check_pose(geom, REFERENCE_POSITION, Q, np.zeros(3))
    assert out["measures"] == pytest.approx(ref["measures"], abs=1e-12)


def test_check_tolerance_option(cli):
    loose = check_json(cli, "--tolerance", "0.99")
    assert loose["singular"] is True and loose["tolerance"] == 0.99


@pytest.mark.parametrize(
    "args, needle",
    [
        (["--position-mm", "0", "0", "3000"], "leg 1:"),
        (["--beta-deg", "nan", "0", "0"], "--beta-deg"),
        (["--position-mm", "0", "0"], "error"),
        (["--params", "no_such_set"], "no_such_set"),
        (["--tolerance", "-1"], "--tolerance"),
    ],
)
def test_check_bad_input_exit_2_one_line(cli, args, needle):
    code, _, err = cli("singularity", "check", *args)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0]
    assert "Traceback" not in err


@pytest.mark.slow
def test_locus_writes_files_and_summary(cli, tmp_path):
    out = tmp_path / "locus"
    code, _, err = cli("singularity", "locus", "--out", str(out), "--grid", "13", "--box-samples", "41",
                       "--box-cells", "12", "--poses", "2", "--no-progress")
    assert code == 0, err
    for name in ("locus.png", "locus_slices.png", "locus_points.csv", "locus_grid.npz", "report.md", "summary.json"):
        assert (out / name).stat().st_size > 0
    s = json.loads((out / "summary.json").read_text())
    lo, hi = np.degrees(s["free_box_rad"])
    assert 0 < lo < 90 < hi < 180 and lo + hi == pytest.approx(180.0)
    assert s["touching"] and s["closed_box_singular_edges"]
    assert s["pose_independence"]["max_deviation_from_formula"] < 1e-12
    data = np.load(out / "locus_grid.npz")
    assert data["set_two_measure_signed"].shape == (13, 13, 13)
    assert np.allclose(np.degrees(data["free_box_rad"]), [lo, hi])
    assert (out / "locus.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(out.glob(".*.tmp")) and not list(tmp_path.glob(".*"))
    assert sorted(s["files"]) == sorted(p.name for p in out.iterdir() if p.name != OUTPUT_MARKER)
    assert json.loads((out / OUTPUT_MARKER).read_text())["kind"] == "singularity.locus"


@pytest.mark.slow
def test_map_writes_files_reproducibly(cli, tmp_path):
    args = ["singularity", "map", "--params", "paper_workspace", "--beta-deg", "90", "--xy-mm", "-600", "600", "300",
            "--heights-mm", "200", "--azimuth-step-deg", "120", "--tilt-step-deg", "45", "--max-tilt-deg", "90",
            "--torsion-step-deg", "180", "--no-progress"]
    a, b = tmp_path / "a", tmp_path / "b"
    for d in (a, b):
        code, _, err = cli(*args, "--out", str(d))
        assert code == 0, err
    names = sorted(p.name for p in a.iterdir())
    assert names == sorted(p.name for p in b.iterdir())
    for n in (n for n in names if n != OUTPUT_MARKER):  # the marker records the command line (its --out)
        assert (a / n).read_bytes() == (b / n).read_bytes(), n
    s = json.loads((a / "summary.json").read_text())
    assert set(s["maps"]) == {"translation_beta90", "orientation_beta90"}
    t = s["maps"]["translation_beta90"]
    assert 0 < t["n_reachable"] < t["n_points"]  # +-600 mm reaches outside the workspace
    assert "nonredundant" in s and "opposite_sign_fraction" in s["nonredundant"]
    csv = (a / "translation_beta90.csv").read_text()
    assert "nan" not in csv.lower()
    assert s["files"] == [n for n in names if n != OUTPUT_MARKER]


@pytest.mark.parametrize(
    "args, needle",
    [
        (["map", "--xy-mm", "100", "-100", "10"], "--xy-mm"),
        (["map", "--xy-mm", "-400", "400", "0.1", "--heights-mm", "100", "200", "300", "400"], "budget of 2000000"),
        (["map", "--tolerance", "nan"], "--tolerance"),
        (["locus", "--grid", "3"], "--grid: 3 is out of the allowed range [5, 241]"),
        (["locus", "--box-cells", "3"], "--box-cells"),
        (["locus", "--grid", "10000"], "--grid"),
    ],
)
def test_bad_study_options_fail_before_any_output(cli, tmp_path, args, needle):
    code, _, err = cli("singularity", *args, "--out", str(tmp_path / "x"))
    assert code == 2 and needle in err and err.count("\n") == 1, err
    assert not (tmp_path / "x").exists() and list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("sub", ["locus", "map"])
def test_bad_out_is_refused_before_computing(cli, tmp_path, monkeypatch, sub):
    import sixplusthree.singularity.study as study

    def boom(*a, **k):
        raise AssertionError("the study ran before the output was checked")

    name = {"locus": "LOCUS", "map": "MAPS"}[sub]
    monkeypatch.setattr(study, name, dataclasses.replace(getattr(study, name), compute=boom))
    (tmp_path / "file").write_text("x")
    for bad in (tmp_path / "missing" / "out", tmp_path / "file"):
        code, _, err = cli("singularity", sub, "--out", str(bad))
        assert code == 2 and str(bad) in err and err.count("\n") == 1, err


def test_interrupted_study_leaves_the_old_output(cli, tmp_path, monkeypatch):
    import sixplusthree.singularity.study as study

    out = tmp_path / "locus"
    out.mkdir()  # a previous run (io replaces only a new, empty or directory marked as the same kind of output)
    (out / "summary.json").write_text('{"old": true}')
    (out / "old.txt").write_text("old")
    (out / OUTPUT_MARKER).write_bytes(marker_bytes("singularity.locus", []))

    def interrupted(result, out_set):
        out_set.write("summary.json", "{}")
        raise KeyboardInterrupt

    monkeypatch.setattr(study, "LOCUS", dataclasses.replace(study.LOCUS, write=interrupted))
    code, _, err = cli("singularity", "locus", "--out", str(out))
    assert code == 130 and "interrupted" in err
    assert sorted(p.name for p in out.iterdir()) == [OUTPUT_MARKER, "old.txt", "summary.json"]
    assert (out / "summary.json").read_text() == '{"old": true}' and [p.name for p in tmp_path.iterdir()] == ["locus"]


@pytest.mark.slow
def test_subprocess_smoke(tmp_path):
    """One real process per subcommand group: the console entry point, exit codes and streams."""
    r = run_cli("singularity", "check", "--json")
    assert r.returncode == 0 and json.loads(r.stdout)["singular"] is False, r.stderr
    r = run_cli("singularity", "map", "--out", str(tmp_path / "x"), "--xy-mm", "100", "-100", "10")
    assert r.returncode == 2 and "--xy-mm" in r.stderr and "Traceback" not in r.stderr
