"""The whole robot report: a tiny report (smallest resolutions) with every section, figure and
summary key, rendered by headless Chromium; a failing stage shown as failed while the others
render; the stage cache (a second run calls no study); Ctrl-C keeps the previous report.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
import subprocess
import sys

import numpy as np
import pytest

from sixplusthree.report.build import TOP_KEYS, ReportOptions, build_report
from sixplusthree.report.paper import CLAIMS, NOT_COMPUTED, compare, lookup
from sixplusthree.report.plan import default_stages
from sixplusthree.report.stage import SECTIONS, Stage, StageError, build_options
from sixplusthree.view.screenshot import find_chromium, load_rgb

from .conftest import FAKE_ERROR, REPO, _counting


@pytest.fixture(scope="module")
def tiny(tiny_report):
    """The session's tiny report of the prototype (conftest: built twice with the same cache, a failing stage added)."""
    return tiny_report


@pytest.mark.slow
def test_summary_has_every_top_level_key_and_every_stage(tiny):
    s = json.loads((tiny["out"] / "summary.json").read_text())
    for k in TOP_KEYS:
        assert k in s, k
    for st in default_stages():
        rec = s[st.section][st.name]
        assert rec["status"] in ("ok", "failed")
        if rec["status"] == "failed":
            assert rec["error"] and "\n" not in rec["error"]
    # the stages that exist on every branch ran
    for sec, name in (("model", "description"), ("singularity", "locus"), ("singularity", "eq35"),
                      ("singularity", "maps"), ("views", "scene"), ("performance", "timing")):
        assert s[sec][name]["status"] == "ok", s[sec][name].get("error")
    m = s["model"]["description"]["summary"]
    assert (m["nq"], m["nv"], m["constraint_rank"], m["mobility"]) == (25, 24, 15, 9)
    assert s["singularity"]["locus"]["summary"]["free_box_rad"] == pytest.approx(np.radians([30.0, 150.0]), abs=1e-8)
    assert len(s["paper_comparison"]) == len(CLAIMS)


@pytest.mark.slow
def test_every_section_stage_and_figure_is_in_both_documents(tiny):
    out = tiny["out"]
    md = (out / "report.md").read_text()
    page = (out / "index.html").read_text()
    for key, title in SECTIONS:
        assert f"## {title}\n" in md, title
        assert f'<h2 id="{key}">{title}</h2>' in page, title
    assert "## Paper vs ours" in md and 'id="paper_comparison"' in page
    for st in default_stages():
        assert f'<a id="{st.section}-{st.name}"></a>' in md
        assert f'id="{st.section}-{st.name}"' in page
    figures = sorted(p.relative_to(out).as_posix() for p in (out / "figures").rglob("*.png"))
    assert len(figures) >= 6  # locus (2), maps (3), a view screenshot or more
    for f in figures:
        assert f"]({f})" in md, f  # the Markdown references every figure
    # the page embeds every figure as a data URI and references no figure file
    n_refs = len(re.findall(r"!\[[^\]]*\]\(figures/[^)]+\.png\)", md))
    assert n_refs >= len(figures) and page.count('src="data:image/png;base64,') == n_refs
    assert 'src="figures/' not in page
    assert "http://" not in page and "https://" not in page  # no internet
    # data/ holds every CSV/NPZ/JSON the sections produced
    data = {p.relative_to(out).as_posix() for p in (out / "data").rglob("*") if p.is_file()}
    for sec, name in (("singularity", "locus"), ("singularity", "maps")):
        for f in tiny["s1"][sec][name]["files"]:
            if f.endswith((".csv", ".npz", ".json")):
                assert f in data
    assert "data/singularity-locus/locus_points.csv" in data
    assert "data/model-description/prototype.urdf" in data and "data/model-description/prototype.closures.yaml" in data
    # the 3D view: the meshcat scene beside the page, linked
    assert (out / "sections/views-scene/scene.html").is_file()
    assert 'href="sections/views-scene/scene.html"' in page


@pytest.mark.slow
def test_a_failing_stage_is_shown_failed_and_the_others_render(tiny):
    out, s = tiny["out"], tiny["s1"]
    rec = s["control"]["fake_failure"]
    assert rec["status"] == "failed" and rec["error"] == f"RuntimeError: {FAKE_ERROR}"
    assert not any("partial.csv" in f for f in rec["files"])
    assert (out / "sections/control-fake_failure/traceback.txt").is_file()
    page = (out / "index.html").read_text()
    m = re.search(r'<section class="stage (\w+)" id="control-fake_failure">(.*?)</section>', page, re.S)
    assert m and m.group(1) == "failed" and FAKE_ERROR in m.group(2)
    assert re.search(r'<section class="stage ok" id="singularity-locus">.*?<img', page, re.S)
    assert any("control/fake_failure: FAILED" in line for line in tiny["lines"])
    # the paper table says "not computed" for numbers of stages that did not run, with the reason
    rows = {r["id"]: r for r in s["paper_comparison"]}
    # a claim about the other parameter set is listed, not graded (the tiny report is the prototype's)
    assert rows["free_box"]["paper_robot"] == "paper_workspace" != rows["free_box"]["this_report_robot"]
    assert rows["free_box"]["verdict"].startswith("not graded") and rows["free_box"]["ours_text"].startswith("(30.000")
    mass = s["model"]["description"]["summary"]["moving_mass_kg"]
    assert rows["moving_mass"]["ours_text"] == f"{mass:.3f}" and rows["moving_mass"]["verdict"] == "agrees"
    if s["workspace"]["orientational"]["status"] == "failed":
        assert rows["torsion_span"]["ours_text"] == NOT_COMPUTED
        assert "failed" in rows["torsion_span"]["reason"]
    # tiny mode grades nothing it did not run: its 1.5 s interaction drives no z stroke
    assert rows["force_z"]["verdict"] == "" and rows["perceived_z_sim"]["verdict"] == ""
    graded = [r for r in rows.values() if r["verdict"] in ("agrees", "differs")]
    assert graded and all(r["paper_robot"] == r["this_report_robot"] and r["kind"] == "result" for r in graded)


@pytest.mark.slow
def test_second_run_takes_every_stage_from_the_cache(tiny):
    s1, s2 = tiny["s1"], tiny["s2"]
    ok = [f"{st.section}/{st.name}" for st in default_stages() if s1[st.section][st.name]["status"] == "ok"]
    assert ok and all(tiny["calls1"][k] == 1 for k in ok)
    assert not any(k in tiny["calls2"] for k in ok)  # no study function called
    assert s2["report"]["n_cached"] >= len(ok) + 1  # the ok stages and the (cached) fake failure
    assert "control/fake_failure" not in tiny["calls2"]  # a failure of the computation is cached too
    assert s2["control"]["fake_failure"]["status"] == "failed" and s2["control"]["fake_failure"]["cached"] is True
    assert s2["control"]["fake_failure"]["error"] == f"RuntimeError: {FAKE_ERROR}"
    for k in ok:
        sec, name = k.split("/")
        assert s2[sec][name]["summary"] == s1[sec][name]["summary"]
        assert s2[sec][name]["cached"] is True
    # the same files, byte for byte, except the documents that state the run time
    second = {p.relative_to(tiny["out"]).as_posix(): p.read_bytes() for p in tiny["out"].rglob("*") if p.is_file()}
    assert set(second) == set(tiny["first"])
    for f in second:
        if f.startswith(("figures/", "data/")) and "fake" not in f:
            assert second[f] == tiny["first"][f], f


def test_cache_key_changes_with_the_parameter_file_and_options(tmp_path):
    text = (REPO / "src/sixplusthree/parameter_sets/prototype.yaml").read_text()
    f = tmp_path / "proto.yaml"
    f.write_text(text)
    calls = {}
    stages = [st for st in default_stages() if st.name in ("description", "eq35")]
    opts = ReportOptions(params=str(f), mode="tiny", cache_dir=tmp_path / "cache", progress=False, log=lambda s: None)
    build_report(tmp_path / "r", opts, stages=_counting(stages, calls))
    build_report(tmp_path / "r", opts, stages=_counting(stages, calls))
    assert calls["model/description"] == 1 and calls["singularity/eq35"] == 1
    f.write_text(text.replace("R_b: 0.250 ", "R_b: 0.251 "))
    build_report(tmp_path / "r", opts, stages=_counting(stages, calls))
    assert calls["model/description"] == 2 and calls["singularity/eq35"] == 2
    changed = [stages[0], dataclasses.replace(stages[1], options={"tiny": {"line_directions": 361}})]
    build_report(tmp_path / "r", opts, stages=_counting(changed, calls))
    assert calls["model/description"] == 2 and calls["singularity/eq35"] == 3
    s = json.loads((tmp_path / "r/summary.json").read_text())
    assert s["model"]["description"]["summary"]["parameters"][0] == {
        "key": "geometry.R_b", "value": 0.251, "unit": "m", "source": "base circumradius, Sec. VII"}


def test_interrupt_keeps_the_previous_report(tmp_path):
    desc = [st for st in default_stages() if st.name == "description"]
    opts = ReportOptions(params="prototype", mode="tiny", cache_dir=tmp_path / "cache", progress=False, log=lambda s: None)
    build_report(tmp_path / "r", opts, stages=desc)
    before = {p.relative_to(tmp_path).as_posix(): p.read_bytes() for p in tmp_path.rglob("*") if p.is_file() and "cache" not in p.parts}

    def interrupted(ctx, out, o):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        build_report(tmp_path / "r", opts, stages=desc + [Stage("ctrl_c", "views", "Ctrl-C", run=interrupted)])
    after = {p.relative_to(tmp_path).as_posix(): p.read_bytes() for p in tmp_path.rglob("*") if p.is_file() and "cache" not in p.parts}
    assert after == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cache", "r"]


@pytest.mark.slow
@pytest.mark.browser
@pytest.mark.skipif(find_chromium() is None, reason="headless Chromium not found (apt-get install chromium)")
def test_chromium_renders_the_page_with_its_images(tiny, tmp_path):
    """Load index.html in headless Chromium: every <img> decoded (naturalWidth > 0), and a
    screenshot of the top of the page that is not blank."""
    chromium = find_chromium()
    page = (tiny["out"] / "index.html").read_text()
    probe = ("<script>window.addEventListener('load', function () { var im = Array.from(document.images);"
             "document.body.setAttribute('data-images', im.length);"
             "document.body.setAttribute('data-loaded', im.filter(function (i) { return i.complete && i.naturalWidth > 0; }).length);"
             "});</script></body>")
    probe_file = tmp_path / "probe.html"
    probe_file.write_text(page.replace("</body>", probe, 1))
    base = [chromium, "--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader", "--no-first-run",
            "--disable-background-networking", "--hide-scrollbars", f"--user-data-dir={tmp_path / 'profile'}"]
    dom = subprocess.run(base + ["--virtual-time-budget=10000", "--dump-dom", probe_file.as_uri()],
                         capture_output=True, text=True, timeout=180).stdout
    n_img = int(re.search(r'data-images="(\d+)"', dom).group(1))
    n_loaded = int(re.search(r'data-loaded="(\d+)"', dom).group(1))
    assert n_img >= 6 and n_loaded == n_img
    shot = tmp_path / "page.png"
    subprocess.run(base + ["--window-size=1200,1600", f"--screenshot={shot}", (tiny["out"] / "index.html").as_uri()],
                   capture_output=True, text=True, timeout=180)
    img = load_rgb(shot).astype(int)
    assert img.shape == (1600, 1200, 3)
    dark = (img.max(axis=-1) < 100).mean()  # text
    assert 0.005 < dark < 0.5
    red = ((img[..., 0] > 150) & (img[..., 1] < 80) & (img[..., 2] < 80)).sum()
    assert red > 200  # the "failed" badges of the table of contents and the stage table


def test_build_options_refuses_unknown_fields():
    from sixplusthree.singularity.study import LocusOptions

    assert build_options(LocusOptions, {"grid": 5, "box_cells": 0}).grid == 5
    with pytest.raises(StageError, match="no field"):
        build_options(LocusOptions, {"n_grid": 5})


def test_paper_lookup_and_verdicts():
    summary = {"model": {"description": {"status": "ok", "summary": {"moving_mass_kg": 12.5, "counterweight_mass_kg": 2.8}}},
               "workspace": {"orientational": {"status": "failed", "error": "boom", "summary": {}}}}
    assert lookup(summary, "model.description.moving_mass_kg") == (12.5, None)
    v, why = lookup(summary, "workspace.orientational.torsion_span_rad")
    assert v is None and "failed: boom" in why
    v, why = lookup(summary, "dynamics.table.x")
    assert v is None and "not run" in why
    rows = {r["id"]: r for r in compare(summary, "prototype")}
    assert rows["moving_mass"]["verdict"] == "differs"  # 12.5 kg is not about 11.2 kg
    assert rows["counterweights"]["verdict"] == "agrees"
    assert rows["torsion_span"]["ours_text"] == NOT_COMPUTED
    assert rows["gough_stewart"]["reason"] == "no study computes this"


def test_about_a_figure_is_graded_within_fifteen_percent_with_its_reason():
    """102 rad/s^2 is 30 % below the paper's "about 145": it differs, and the cell says by how much."""
    from sixplusthree.report.paper import verdict_text

    acc = {k: 500.0 for k in ("+rx", "-rx", "+ry", "-ry", "+rz", "-rz", "+z", "-z")} | {"+x": 9.7, "-x": 11.0, "+y": 10.5, "-y": 12.0}
    summary = {"dynamics": {"table": {"status": "ok", "summary": {"reference_max_acceleration_continuous_torque_si": acc}}}}
    acc.update({"-ry": 102.0, "+z": 28.0})
    rows = {r["id"]: r for r in compare(summary, "prototype")}
    assert verdict_text(rows["acc_ang"]) == "differs (30% below 145; within 15% agrees)"
    assert verdict_text(rows["acc_xy"]) == "agrees (3% below 10; within 15% agrees)"
    assert verdict_text(rows["acc_z"]) == "agrees (12% above 25; within 15% agrees)"
    assert verdict_text(rows["moving_motors"]) == "-"


@pytest.mark.cli
def test_bad_options_fail_in_one_line_before_any_work(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    r = subprocess.run([sys.executable, "-m", "sixplusthree.cli", "report", "--tiny", "--out", str(f)],
                       capture_output=True, text=True, cwd=REPO, timeout=120)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "not a directory" in r.stderr
    from sixplusthree.cli import main

    assert main(["report", "--jobs", "0", "--out", str(tmp_path / "r")]) == 2
    assert main(["report", "--params", "nope", "--out", str(tmp_path / "r")]) == 2
    assert not (tmp_path / "r").exists() and not (tmp_path / ".sixplusthree-cache").exists()


def test_model_summary_has_info_fields_and_every_parameter_with_a_source(robot):
    from sixplusthree.commands.info import summary as info_summary
    from sixplusthree.model.summary import model_summary

    s = model_summary(robot)
    info = info_summary(robot.params.name)  # `info` prints the model summary's sizes, closures, masses and files
    assert {"nq", "nv", "constraint_rank", "mobility", "moving_mass_kg", "urdf"} <= set(info)
    for k, v in info.items():
        if isinstance(v, np.ndarray):
            assert np.allclose(s[k], v)
        else:
            assert s[k] == v, k
    rows = {r["key"]: r for r in s["parameters"]}
    assert rows["geometry.R_p"] == {"key": "geometry.R_p", "value": 0.125, "unit": "m", "source": "platform circumradius, Sec. VII"}
    assert rows["motor.encoder_counts"]["source"] == "counts per turn with quadrature, Sec. IX"
    assert rows["limits.s2_s7_angle"]["unit"] == "rad"
    assert np.degrees(rows["limits.s2_s7_angle"]["value"]) == pytest.approx([10.0, 170.0])
    numeric = [r for r in s["parameters"] if not isinstance(r["value"], str)]
    assert len(numeric) > 35 and all(r["source"] for r in numeric), [r["key"] for r in numeric if not r["source"]]
    assert sum(s["body_masses_kg"].values()) == pytest.approx(s["moving_mass_kg"], abs=1e-12)


def test_verdicts_only_on_what_the_run_computed_for_its_own_set():
    """A tiny-mode summary: the interaction ran its x stroke only; the workspace stages ran.
    z claims read "not run in this mode" (no verdict), claims of the other set are listed with
    our value but not graded, model and context rows are never graded."""
    from sixplusthree.report.paper import NOT_RUN

    inter = {"stroke_run": {"x": True, "y": False, "z": False}, "stroke_peak_force_n": {"x": 3.1, "y": None, "z": None},
             "peak_force_axis_n": {"x": 3.1, "y": 0.2, "z": 0.78},
             "perceived_mass_paper_way_kg": {"x": 0.37, "y": None, "z": None}, "perceived_mass_kg": {"x": 0.36, "y": 0.2, "z": 0.1},
             "displacement_amplitude_m": {"x": 0.15, "y": 0.0, "z": 0.0}, "peak_acceleration_m_s2": {"x": 13.0, "y": 0.1, "z": 0.1},
             "reflected_mass_kg": {"x": 0.59, "y": 0.59, "z": 0.3}, "reflected_mass_beta_free_kg": {"x": 0.39, "y": 0.4, "z": 0.28}}
    summary = {"control": {"interaction": {"status": "ok", "summary": inter}},
               "workspace": {"orientational": {"status": "ok", "summary": {"torsion_span_rad": math.radians(221.0)}},
                             "counterpart": {"status": "ok", "summary": {"max_tilt_any_rad": math.radians(41.0)}},
                             "axis_rotations": {"status": "ok", "summary": {"with_collisions": {"smallest_symmetric_reach_rad": math.radians(57.0)},
                                                                          "no_collisions": {"smallest_symmetric_reach_rad": math.radians(57.0)}}}}}
    rows = {r["id"]: r for r in compare(summary, "prototype")}
    for cid in ("force_z", "perceived_z_sim", "amplitude_z", "acc_user_z", "force_xy", "perceived_xy_sim"):
        assert rows[cid]["ours_text"] == NOT_RUN and rows[cid]["verdict"] == "", cid
    assert rows["force_z"]["reason"] == "this mode drives no z stroke"
    assert rows["torsion_span"]["ours_text"] == "221.0" and rows["torsion_span"]["verdict"].startswith("not graded")
    assert rows["counterpart_tilt"]["ours_text"] == "41.0" and rows["counterpart_tilt"]["verdict"] == ""
    assert rows["reflected_held"]["verdict"] == rows["reflected_free"]["verdict"] == ""
    assert rows["rotations_90"]["verdict"] == "differs" and rows["rotations_90"]["ours_text"] == "57"
    graded = [r for r in rows.values() if r["verdict"] in ("agrees", "differs")]
    assert all(r["paper_robot"] == "prototype" and r["kind"] == "result" for r in graded)
    # the same run with every stroke: the z claims are graded
    inter.update(stroke_run={"x": True, "y": True, "z": True}, stroke_peak_force_n={"x": 5.0, "y": 4.9, "z": 7.7},
                 perceived_mass_paper_way_kg={"x": 0.37, "y": 0.38, "z": 0.34})
    rows = {r["id"]: r for r in compare(summary, "prototype")}
    assert rows["force_z"]["verdict"] == "agrees" and rows["perceived_z_sim"]["verdict"] == "agrees"
    assert rows["perceived_xy_sim"]["verdict"] == "agrees" and rows["force_xy"]["verdict"] == "agrees"
