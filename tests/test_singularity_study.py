"""The singularity studies called as library code (the study contract of the project)."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

from sixplusthree.errors import InputError, OutputError
from sixplusthree.io import OUTPUT_MARKER
from sixplusthree.singularity.study import EQ35, LOCUS, MAPS, Eq35Options, LocusOptions, MapOptions
from sixplusthree.study import run_study

SMALL_LOCUS = LocusOptions(grid=11, box_samples=31, box_cells=0, poses=2)
SMALL_MAP = MapOptions(beta_deg=(90.0,), xy_mm=(-300.0, 300.0, 300.0), heights_mm=(300.0,), azimuth_step_deg=180.0,
                       tilt_step_deg=60.0, max_tilt_deg=60.0, torsion_step_deg=180.0)


def _check_contract(out, summary):
    """summary.json equals the returned dict, report.md is a section that links existing figures."""
    assert json.loads((out / "summary.json").read_text()) == json.loads(json.dumps(summary))
    report = (out / "report.md").read_text()
    assert report.startswith("## ")
    figures = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", report)
    assert figures and all((out / f).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for f in figures)
    assert "nan" not in (out / "summary.json").read_text().lower()


def _names(out) -> list[str]:
    """The study's files (the output marker aside)."""
    return sorted(p.name for p in out.iterdir() if p.name != OUTPUT_MARKER)


@pytest.fixture(scope="module")
def locus_run(tmp_path_factory, robot_proto):
    out = tmp_path_factory.mktemp("locus") / "out"
    return out, run_study(LOCUS, robot_proto, SMALL_LOCUS, out)


@pytest.fixture(scope="module")
def map_run(tmp_path_factory, robot_paper):
    out = tmp_path_factory.mktemp("map") / "out"
    return out, run_study(MAPS, robot_paper, SMALL_MAP, out)


def test_locus_study_files_summary_and_report(locus_run):
    out, s = locus_run
    _check_contract(out, s)
    assert sorted(s["files"]) == _names(out) and (out / OUTPUT_MARKER).is_file()
    assert s["params"] == "prototype" and s["grid_n"] == 11 and "largest_grid_box_rad" not in s
    report = (out / "report.md").read_text()
    assert "(30, 150) deg" in report and f"{math.degrees(s['free_box_rad'][0]):.6f}" in report


@pytest.mark.slow
def test_locus_study_is_byte_reproducible(locus_run, tmp_path, robot_proto):
    a, _ = locus_run
    run_study(LOCUS, robot_proto, SMALL_LOCUS, tmp_path)
    for p in a.iterdir():
        assert p.read_bytes() == (tmp_path / p.name).read_bytes(), p.name


def test_map_study_files_summary_and_report(map_run):
    out, s = map_run
    _check_contract(out, s)
    assert s["files"] == _names(out) and s["params"] == "paper_workspace"
    assert set(s["maps"]) == {"translation_beta90", "orientation_beta90"} and "nonredundant" in s


@pytest.mark.slow
def test_map_study_is_byte_reproducible(map_run, tmp_path, robot_paper):
    a, sa = map_run
    assert run_study(MAPS, robot_paper, SMALL_MAP, tmp_path) == sa
    for p in a.iterdir():
        assert p.read_bytes() == (tmp_path / p.name).read_bytes(), p.name


@pytest.mark.parametrize(
    "options, needle",
    [
        (LocusOptions(grid=4), "--grid"),
        (LocusOptions(box_samples=10**6), "--box-samples"),
        (LocusOptions(box_cells=5), "--box-cells"),
        (LocusOptions(poses=2.5), "integer"),
        (MapOptions(xy_mm=(1.0, 0.0, 1.0)), "--xy-mm"),
        (MapOptions(beta_deg=(np.nan,)), "--beta-deg"),
        (MapOptions(torsion_step_deg=0.01, tilt_step_deg=0.1, azimuth_step_deg=0.1), "budget"),
        (MapOptions(tolerance=-1.0), "--tolerance"),
    ],
)
def test_bad_options_raise_before_writing(tmp_path, options, needle, robot_proto):
    study = LOCUS if isinstance(options, LocusOptions) else MAPS
    with pytest.raises(InputError, match=re.escape(needle)):
        run_study(study, robot_proto, options, tmp_path / "out")
    assert list(tmp_path.iterdir()) == []


def test_a_beta_outside_the_sets_limits_is_refused_before_writing(tmp_path, robot_proto):
    lo = robot_proto.params.redundancy.beta_limits[0]
    bad = MapOptions(beta_deg=(float(np.degrees(lo)) - 5.0,), xy_mm=(-300.0, 300.0, 300.0), heights_mm=(300.0,))
    with pytest.raises(InputError, match="--beta-deg|beta"):
        run_study(MAPS, robot_proto, bad, tmp_path / "out")
    assert list(tmp_path.iterdir()) == []


def test_out_that_is_a_file_is_refused(tmp_path, robot_proto):
    (tmp_path / "x").write_text("x")
    with pytest.raises(OutputError, match="x"):
        run_study(LOCUS, robot_proto, SMALL_LOCUS, tmp_path / "x")
    assert (tmp_path / "x").read_text() == "x"


def test_eq35_study_bound_is_three_quarters_of_R_p(tmp_path, robot_paper):
    """Eq. (35): the set-one bound on l4 is 3/4 R_p for the paper's platform (to 1e-4 R_p)."""
    s = run_study(EQ35, robot_paper, Eq35Options(line_directions=360), tmp_path / "eq35")
    assert abs(s["l4_bound_over_R_p"] - 0.75) < 1e-4 and s["satisfied"] is True
    assert "3/4 R_p" in (tmp_path / "eq35" / "report.md").read_text()
    with pytest.raises(InputError, match="line_directions"):
        Eq35Options(line_directions=3).validate()
