"""Shared fixtures: the two robots are loaded once per test session."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def robot_proto():
    from sixplusthree.model.loading import load_robot

    return load_robot("prototype")


@pytest.fixture(scope="session")
def robot_paper():
    from sixplusthree.model.loading import load_robot

    return load_robot("paper_workspace")


@pytest.fixture(scope="session", params=["prototype", "paper_workspace"])
def robot(request, robot_proto, robot_paper):
    return robot_proto if request.param == "prototype" else robot_paper


@pytest.fixture
def cli(capsys):
    """Run ``sixplusthree ARGS`` in this process (``cli.main``): returns (exit status, stdout,
    stderr). Fast: no interpreter start, and the session's caches (xacro expansion) are warm."""
    from sixplusthree.cli import main

    def run(*args: str) -> tuple[int, str, str]:
        capsys.readouterr()
        try:
            code = main([str(a) for a in args])
        except SystemExit as exc:  # argparse errors
            code = exc.code
        out = capsys.readouterr()
        return code, out.out, out.err

    return run


def run_cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    """Run the command line in a subprocess, as a user would (one smoke test per command)."""
    return subprocess.run(
        [sys.executable, "-m", "sixplusthree.cli", *args],
        capture_output=True,
        text=True,
        cwd=cwd or REPO,
        timeout=600,
    )


@pytest.fixture
def work(tmp_path, monkeypatch):
    """A fresh working directory (``tmp_path/work``) as the current directory; the hostile-input
    tests (``tests/hostile.py``) compare its tree before and after a refused command."""
    d = tmp_path / "work"
    d.mkdir()
    monkeypatch.chdir(d)
    return d


# ------------------------------------------------------------------------------ the tiny report
FAKE_ERROR = "the fake stage fails on purpose"


def _fail(ctx, out, opts):
    (out / "partial.csv").write_text("a\n1\n")  # a failed stage's files never reach the report
    raise RuntimeError(FAKE_ERROR)


def _counting(stages, calls):
    """The stages with their study's compute (or their run function) counting its calls."""
    import dataclasses

    out = []
    for st in stages:
        if st.study is not None:
            def compute(robot, options, progress, _compute=st.study.compute, _key=st.key):
                calls[_key] = calls.get(_key, 0) + 1
                return _compute(robot, options, progress)
            out.append(dataclasses.replace(st, study=dataclasses.replace(st.study, compute=compute)))
        else:
            def run(ctx, d, opts, _run=st.run, _key=st.key):
                calls[_key] = calls.get(_key, 0) + 1
                return _run(ctx, d, opts)
            out.append(dataclasses.replace(st, run=run))
    return out


@pytest.fixture(scope="session")
def tiny_report(tmp_path_factory):
    """The tiny report of the prototype (every stage plus one that fails on purpose), built once per session and a
    second time with the same cache: its folder, both summaries, the study calls per run, the first run's files and
    the log lines. The report tests and the JSON-key test read it."""
    from sixplusthree.report.build import ReportOptions, build_report
    from sixplusthree.report.plan import default_stages
    from sixplusthree.report.stage import Stage

    failing = Stage("fake_failure", "control", "A stage that fails", options={"tiny": {}}, run=_fail)
    base = tmp_path_factory.mktemp("report")
    out, cache = base / "prototype", base / "cache"
    calls1, calls2 = {}, {}
    lines = []
    opts = ReportOptions(params="prototype", mode="tiny", cache_dir=cache, progress=False, log=lines.append)
    s1 = build_report(out, opts, stages=_counting(default_stages() + [failing], calls1))
    first = {p.relative_to(out).as_posix(): p.read_bytes() for p in out.rglob("*") if p.is_file()}
    s2 = build_report(out, opts, stages=_counting(default_stages() + [failing], calls2))
    return {"out": out, "cache": cache, "s1": s1, "s2": s2, "calls1": calls1, "calls2": calls2, "first": first,
            "lines": lines}
