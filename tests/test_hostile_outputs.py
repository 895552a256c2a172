"""Output paths that cannot be written are refused before any computation
in one line, and a multi-file output is written as a unit (sixplusthree.io.OutputSet)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from sixplusthree import io as sio
from sixplusthree.cli import main
from sixplusthree.errors import OutputError

from .conftest import REPO
from .hostile import accepted, refused

BAD_FILE_TARGETS = [
    ("/proc/x.out", ["cannot write in '/proc'"]),
    ("/sys/x.out", ["cannot write in '/sys'"]),
    ("existing_dir", ["'existing_dir' is a directory"]),
    ("n" * 300 + ".out", ["file name too long"]),
    ("afile/x.out", ["'afile' is not a directory"]),
    ("", ["an empty path is not a file name"]),
]


def _setup(work):
    (work / "existing_dir").mkdir()
    (work / "afile").write_text("x")


@pytest.mark.parametrize("target, needles", BAD_FILE_TARGETS, ids=[t[0][:12] or "empty" for t in BAD_FILE_TARGETS])
@pytest.mark.parametrize("flag", ["urdf --out", "view --html", "view --png"])
def test_unwritable_output_file(capsys, work, monkeypatch, flag, target, needles):
    _setup(work)
    cmd, opt = flag.split()
    if opt == "--png":  # the refusal comes before Chromium is needed
        monkeypatch.setattr("sixplusthree.view.screenshot.require_chromium", lambda: "/bin/false")
    refused(capsys, [cmd, opt, target], opt, *needles)


def test_view_missing_parent_is_refused_before_the_work(capsys, work, monkeypatch):
    monkeypatch.setattr("sixplusthree.model.loading.load_robot", lambda *a: pytest.fail("computed before the preflight"))
    refused(capsys, ["view", "--html", "missing/dir/v.html"], "--html", "directory 'missing/dir' does not exist")


def test_output_dir_preflight(work):
    (work / "afile").write_text("x")
    (work / "user_dir").mkdir()
    (work / "user_dir" / "notes.txt").write_text("mine")
    for target, needle in [
        ("", "not an output directory"), (".", "not an output directory"), ("..", "working directory or one of its parents"),
        ("/", "root directory"), ("afile", "exists and is not a directory"), ("/proc/out", "cannot write in '/proc'"),
        ("missing/out", "does not exist"), ("n" * 300, "too long"),
        ("user_dir", "holds 1 entries the toolkit did not write (notes.txt)"),
    ]:
        with pytest.raises(OutputError, match=None) as exc:
            sio.OutputSet.directory(target)
        assert needle in str(exc.value), (target, str(exc.value))
    assert (work / "user_dir" / "notes.txt").read_text() == "mine"


def test_output_dir_replaces_a_previous_run_as_a_unit(work):
    with sio.OutputSet.directory("out") as o:
        o.write("a.csv", "1\n")
        o.write("summary.json", "{}\n")
    with sio.OutputSet.directory("out") as o:  # a rerun: the old run's files do not survive
        o.write("b.csv", "2\n")
        o.write("summary.json", "{}\n")
        assert o.manifest() == ["b.csv", "summary.json"]
    assert sorted(p.name for p in (work / "out").iterdir()) == [sio.OUTPUT_MARKER, "b.csv", "summary.json"]
    with pytest.raises(RuntimeError):
        with sio.OutputSet.directory("out") as o:
            o.write("c.csv", "3\n")
            raise RuntimeError("the study failed")
    assert sorted(p.name for p in work.iterdir()) == ["out"]  # no staging directory left
    assert sorted(p.name for p in (work / "out").iterdir()) == [sio.OUTPUT_MARKER, "b.csv", "summary.json"]


def test_urdf_pair_is_one_unit_when_the_sidecar_cannot_be_written(capsys, work):
    """The old URDF stays when the sidecar target is refused (a sidecar path that is a directory)."""
    (work / "robot.urdf").write_text("old urdf")
    (work / "robot.closures.yaml").mkdir()
    refused(capsys, ["urdf", "--out", "robot.urdf"], "'robot.closures.yaml' is a directory")
    assert (work / "robot.urdf").read_text() == "old urdf"


def test_urdf_pair_rolls_back_when_the_second_rename_fails(capsys, work, monkeypatch):
    (work / "robot.urdf").write_text("old urdf")
    (work / "robot.closures.yaml").write_text("old closures")
    real = os.replace
    calls = []

    def flaky(src, dst):
        calls.append(dst)
        if str(dst).endswith("robot.closures.yaml") and len(calls) == 2:
            raise OSError(28, "No space left on device")
        return real(src, dst)

    monkeypatch.setattr(os, "replace", flaky)
    code = main(["urdf", "--out", "robot.urdf"])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1 and "No space left on device" in err
    assert (work / "robot.urdf").read_text() == "old urdf"
    assert (work / "robot.closures.yaml").read_text() == "old closures"
    assert sorted(p.name for p in work.iterdir()) == ["robot.closures.yaml", "robot.urdf"]


def test_urdf_writes_exactly_its_pair(capsys, work):
    accepted(capsys, ["urdf", "--out", "sub/dir/robot.urdf"])  # missing parents are created
    assert sorted(p.name for p in (work / "sub" / "dir").iterdir()) == ["robot.closures.yaml", "robot.urdf"]
    assert (work / "sub/dir/robot.urdf").read_text() == (REPO / "urdf" / "prototype.urdf").read_text()
    accepted(capsys, ["urdf", "--out", "sub/dir/robot.urdf"])  # a rerun leaves no temporary file
    assert sorted(p.name for p in (work / "sub" / "dir").iterdir()) == ["robot.closures.yaml", "robot.urdf"]
    assert oct((work / "sub/dir/robot.urdf").stat().st_mode & 0o777) == oct(sio.file_mode())


def test_urdf_refused_target_creates_no_parent(capsys, work):
    """A missing folder under a file: refused, and nothing is created."""
    (work / "f").write_text("x")
    refused(capsys, ["urdf", "--out", "f/new/robot.urdf"], "'f' is not a directory")
    assert not Path("f/new").exists()


def test_default_urdf_path(capsys, work):
    accepted(capsys, ["urdf"])  # urdf/ is created as the parent of the default path
    assert sorted(p.name for p in (work / "urdf").iterdir()) == ["prototype.closures.yaml", "prototype.urdf"]


def test_os_errors_while_writing_are_one_line(capsys, work, monkeypatch):
    """An OSError of the write itself (disk full) becomes an OutputError naming the target."""
    real = Path.write_bytes

    def full(self, data):
        if self.name.endswith(".html"):
            raise OSError(28, "No space left on device")
        return real(self, data)

    with pytest.raises(OutputError, match="No space left on device"):
        with sio.OutputSet.files([work / "a.html"]) as o:
            monkeypatch.setattr(Path, "write_bytes", full)
            o.write("a.html", "x")
    assert list(work.iterdir()) == []


def test_stage_cache_that_cannot_be_written_says_why(tmp_path):
    """A stage cache on a path that cannot hold folders stores nothing and keeps the reason
    (the report prints it) instead of skipping silently."""
    from sixplusthree.report.cache import StageCache

    blocker = tmp_path / "cache"
    blocker.write_text("a file where the cache folder should be")
    files = tmp_path / "files"
    files.mkdir()
    (files / "summary.json").write_text("{}")
    cache = StageCache(blocker, scope="prototype")
    assert cache.put("stage/x", "k", {"status": "ok"}, files) is None
    assert cache.last_error is not None and str(blocker) in cache.last_error
    good = StageCache(tmp_path / "ok", scope="prototype")
    assert good.put("stage/x", "k", {"status": "ok"}, files) is not None
    assert good.last_error is None
