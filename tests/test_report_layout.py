"""The report page leads with results: the paper-vs-ours table comes right after the intro, the
stage table (times, cache) closes the page, and the intro names no path of the builder's machine."""

from __future__ import annotations

from pathlib import Path

from sixplusthree.report.render import document, to_markdown

BUILDER = Path.cwd().resolve()  # an absolute folder of the machine that builds the report


def _doc():
    meta = {"params": "prototype", "params_file": str(BUILDER / "parameter_sets" / "prototype.yaml"),
            "mode": "tiny", "version": "0.1.0", "elapsed_s": 12.5, "generated": "2026-12-21T12:00:00+00:00",
            "n_cached": 1, "cache_dir": str(BUILDER / "cache"), "title": "sixplusthree report: prototype"}
    stage = {"section": "model", "name": "description", "title": "Model", "status": "ok", "elapsed_s": 1.0,
             "cached": True, "error": None, "heading": "Model, parameters and URDF", "md": "body"}
    sections = [{"key": "model", "title": "Model", "intro": "", "stages": [stage]}]
    rows = [{"quantity": "total moving mass", "paper": "about 11.2 kg", "where": "Sec. IX", "ours_text": "11.201",
             "unit": "kg", "verdict": "agrees", "reason": "", "ours": 11.201, "kind": "result", "note": "",
             "paper_robot": "prototype"}]
    return document(meta, sections, rows)


def test_results_first_stages_last():
    blocks = _doc()
    assert [b["kind"] for b in blocks][:3] == ["intro", "paper", "section"]
    assert blocks[1]["id"] == "paper_comparison" and blocks[-1]["id"] == "stages"
    md = to_markdown(blocks)
    assert md.index("## Paper vs ours") < md.index("## Model") < md.index("## Stages")
    assert "| [model/description](#model-description) |" in md.split("## Stages")[1]


def test_the_intro_names_no_absolute_path():
    intro = _doc()[0]["md"]
    assert str(BUILDER) not in intro and "`prototype.yaml`" in intro


def test_the_key_figures_follow_the_headline_table_and_the_contents_follow_them():
    blocks = _doc()
    assert "key_figures" not in [b.get("id") for b in blocks]  # no stage drew one
    meta = {"params": "prototype", "params_file": "prototype.yaml", "mode": "tiny", "version": "0.1.0", "elapsed_s": 1.0,
            "generated": "2026-12-21T12:00:00+00:00", "n_cached": 0, "title": "sixplusthree report: prototype"}
    stage = {"section": "workspace", "name": "orientational", "title": "Ori", "status": "ok", "elapsed_s": 1.0,
             "cached": False, "error": None, "heading": "Orientational workspace", "md": "body",
             "mapping": {"fig4_orientational.png": "figures/workspace-orientational/fig4_orientational.png"}}
    blocks = document(meta, [{"key": "workspace", "title": "Workspaces", "intro": "", "stages": [stage]}], [])
    assert [b.get("id") for b in blocks][:3] == [None, "paper_comparison", "key_figures"]
    md = to_markdown(blocks)
    assert "[![Fig. 4: orientational workspace](figures/workspace-orientational/fig4_orientational.png)]" \
           "(#workspace-orientational)" in md
    assert md.index("## Paper vs ours") < md.index("## Key figures") < md.index("## Contents") < md.index("## Workspaces")
