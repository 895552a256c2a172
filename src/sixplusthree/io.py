"""One way to write output files: atomic single files, atomic output sets, and the encoders.

* :func:`write_atomic` writes one file through a temporary file in the same directory and one
  ``os.replace``, with the ordinary file mode (0666 & ~umask, like ``open``), and refuses a
  target that exists and is not a regular file (a device, a directory, a FIFO, or a symbolic
  link to one) or whose directory does not exist.
* :class:`OutputSet` writes a whole set of files (a report folder, a URDF and its sidecar) into
  a temporary directory beside the target and moves them in only when every file is written:
  an error or Ctrl-C leaves the previous outputs as they were and no stray file. A directory
  target is replaced as a unit (files of an older run do not survive); a set of sibling files
  (:meth:`OutputSet.files`) is renamed file by file after every one was written.
* :func:`check_writable_dir` / :func:`check_writable_file` are the preflight a command runs
  *before* computing, so that a bad ``--out`` fails in one line at once, not after the study.
  Constructing an :class:`OutputSet` runs them, so ``OutputSet.directory(args.out)`` before the
  computation is the whole preflight.
* Ownership: every output directory holds a marker :data:`OUTPUT_MARKER` (the kind of output,
  the toolkit's version, the command line). An existing directory is replaced only when it is
  empty or its marker names the same kind; anything else (another command's output, a sweep, a
  ``summary.json`` of another tool, a user's files) is refused in one line that says what the
  folder holds. A symbolic link as the target is written through (the link's target is
  replaced, the link kept). The staging folder ``.NAME.PID.XXXX.tmp`` sits beside the target
  and is removed on every exit (errors, Ctrl-C, and SIGTERM/SIGHUP once
  :func:`install_signal_handlers` turned them into :class:`Terminated`); one left by a killed
  run (its pid dead) is removed by the next run into the same target.
* :func:`claim_directory` marks an accumulating output (a sweep) as its kind at the start;
  :func:`temporary_file` is the one way to hand a library a file to read (the MJCF of the
  cross-check), and :meth:`OutputSet.copy` copies a file into an output set.
* Encoders with byte-reproducible output: :func:`json_bytes` (sorted keys, NaN and infinity
  refused), :func:`csv_bytes`, :func:`png_bytes` (no Software tag), :func:`npz_bytes` (fixed zip
  timestamps).

Every failure is an :class:`~sixplusthree.errors.OutputError` naming the path and the reason
(the command line prints it in one line, exit status 2).
"""

from __future__ import annotations

import errno
import io
import json
import math
import os
import shutil
import stat
import sys
import tempfile
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from .errors import OutputError


def file_mode() -> int:
    """The mode a plain ``open(path, 'w')`` would give a new file: 0666 & ~umask."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def _describe_oserror(exc: OSError | ValueError) -> str:
    if isinstance(exc, ValueError):  # os.stat of a path with a NUL byte
        return str(exc)
    if exc.errno == errno.ENAMETOOLONG:
        return "file name too long"
    return exc.strerror or str(exc)


def _stat(path: Path, what: str, shown: Path):
    """os.stat (following links) or None when absent; any other failure is an OutputError."""
    try:
        return os.stat(path)
    except (FileNotFoundError, NotADirectoryError):
        return None
    except (OSError, ValueError) as exc:
        raise OutputError(f"{what} {str(shown)!r}: {_describe_oserror(exc)}") from None


def _nearest_existing(directory: Path, what: str, target: Path) -> Path:
    """The nearest ancestor of ``directory`` that exists (for ``make_parents``)."""
    d = directory
    while _stat(d, what, target) is None:
        if d.parent == d:
            break
        d = d.parent
    return d


def check_writable_file(path: str | Path, what: str = "--out", make_parents: bool = False) -> Path:
    """Preflight of a single output file: the directory exists and is a writable directory, and
    the target is absent or a regular file. With ``make_parents`` the directory may be missing:
    its nearest existing ancestor must then be a writable directory (the missing folders are
    created when the file is written). Returns the path; raises OutputError otherwise."""
    path = Path(path)
    if str(path) in ("", "."):
        raise OutputError(f"{what}: an empty path is not a file name")
    st = _stat(path, what, path)  # follows symbolic links: a link to /dev/null is a device
    if st is not None and stat.S_ISDIR(st.st_mode):
        raise OutputError(f"{what} {str(path)!r} is a directory; give the path of the file to write")
    if st is not None and not stat.S_ISREG(st.st_mode):
        raise OutputError(f"{what} {str(path)!r} exists and is not a regular file (device, FIFO or socket); refusing to replace it")
    if len(path.name.encode()) > 255 - 40:  # room for the temporary-file prefix and suffix
        raise OutputError(f"{what} {str(path)!r}: file name too long (at most 215 bytes)")
    parent = path.parent if str(path.parent) else Path(".")
    if make_parents:
        existing = _nearest_existing(parent, what, path)
        st_dir = _stat(existing, what, path)
        if st_dir is not None and not stat.S_ISDIR(st_dir.st_mode):
            raise OutputError(f"{what} {str(path)!r}: {str(existing)!r} is not a directory")
        parent = existing
    _check_dir(parent, what, path)
    return path


def _check_dir(directory: Path, what: str, target: Path) -> None:
    st = _stat(directory, what, target)
    if st is None:
        raise OutputError(f"{what} {str(target)!r}: directory {str(directory)!r} does not exist")
    if not stat.S_ISDIR(st.st_mode):
        raise OutputError(f"{what} {str(target)!r}: {str(directory)!r} is not a directory")
    if not os.access(directory, os.W_OK | os.X_OK):
        raise OutputError(f"{what} {str(target)!r}: directory {str(directory)!r} is not writable")
    # /proc, /sys and read-only mounts may pass os.access; a real probe settles it
    try:
        fd, probe = tempfile.mkstemp(prefix=".sixplusthree-probe-", dir=directory)
    except OSError as exc:
        raise OutputError(f"{what} {str(target)!r}: cannot write in {str(directory)!r}: {_describe_oserror(exc)}") from None
    os.close(fd)
    os.unlink(probe)


OUTPUT_MARKER = ".sixplusthree-output.json"  # written into every output directory: kind, version, command
_WRITE_ERRNOS = {errno.ENOSPC, errno.EFBIG, errno.EDQUOT, errno.EROFS}  # a full disk, a size limit, a read-only folder


def read_marker(path: str | Path) -> dict | None:
    """The :data:`OUTPUT_MARKER` of an output directory (``kind``, ``version``, ``command``), or
    None when the folder has none (or an unreadable one)."""
    try:
        data = json.loads((Path(path) / OUTPUT_MARKER).read_text())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) and "kind" in data else None


def _kind_name(kind: str | None) -> str:
    return f"{kind!r}" if kind is not None else "a library call"


def _holds(path: Path, entries: list[str], marker: dict | None) -> str:
    """What a non-empty folder holds, for the refusal message."""
    if marker is not None:
        return f"the output of {_kind_name(marker.get('kind'))} (sixplusthree {marker.get('version', '?')})"
    shown = ", ".join(sorted(entries)[:3]) + (", ..." if len(entries) > 3 else "")
    if "summary.json" in entries:
        return f"a summary.json the toolkit did not mark as its output, and {len(entries)} entries ({shown})"
    return f"{len(entries)} entries the toolkit did not write ({shown})"


def check_writable_dir(path: str | Path, what: str = "--out", kind: str | None = None, adopt=None) -> Path:
    """Preflight of an output directory: absent (its parent then exists and is writable) or an
    existing directory that is empty or whose :data:`OUTPUT_MARKER` names the same ``kind``; its
    parent must be writable too, since the set is swapped in as a unit. The working directory,
    its ancestors, the root and a mount point are refused. ``adopt(entries) -> bool`` may accept
    a folder without a marker (a sweep of an older version)."""
    path = Path(path)
    if str(path) in ("", "."):
        raise OutputError(f"{what}: an empty path or '.' is not an output directory; name a new directory")
    if len(path.name.encode()) > 255 - 40:
        raise OutputError(f"{what} {str(path)!r}: directory name too long (at most 215 bytes)")
    st = _stat(path, what, path)
    if st is not None and not stat.S_ISDIR(st.st_mode):
        raise OutputError(f"{what} {str(path)!r} exists and is not a directory")
    try:
        resolved = path.resolve()
        cwd = Path.cwd().resolve()
    except (OSError, RuntimeError, ValueError) as exc:
        raise OutputError(f"{what} {str(path)!r}: {exc}") from None
    if resolved == Path(resolved.anchor):
        raise OutputError(f"{what} {str(path)!r}: refusing to replace the root directory")
    if resolved == cwd or resolved in cwd.parents:
        raise OutputError(f"{what} {str(path)!r} is the working directory or one of its parents; name a new directory")
    if st is not None:
        try:
            entries = os.listdir(path)
        except OSError as exc:
            raise OutputError(f"{what} {str(path)!r}: {_describe_oserror(exc)}") from None
        parent_st = _stat(resolved.parent, what, path)
        if parent_st is not None and parent_st.st_dev != st.st_dev:
            raise OutputError(f"{what} {str(path)!r} is a mount point (another filesystem than its parent); it cannot be "
                              "replaced atomically: name a folder inside it")
        if entries:
            marker = read_marker(path)
            same = marker is not None and marker.get("kind") == kind
            if not same and not (marker is None and adopt is not None and adopt(entries)):
                raise OutputError(f"{what} {str(path)!r} holds {_holds(path, entries, marker)}; refusing to replace it "
                                  f"with the output of {_kind_name(kind)} (name a new or empty directory)")
    _check_dir(resolved.parent, what, path)
    return path


def claim_directory(path: str | Path, kind: str, command: list[str] | None = None, what: str = "--out", adopt=None) -> Path:
    """Make ``path`` an output directory of ``kind`` that accumulates (a sweep): the ownership
    preflight of :func:`check_writable_dir`, then the folder created and its marker written
    (atomically) before anything else goes in. Returns the path."""
    path = check_writable_dir(path, what, kind=kind, adopt=adopt)
    try:
        path.mkdir(exist_ok=True)
    except OSError as exc:
        raise OutputError(f"{what} {str(path)!r}: cannot create the directory: {_describe_oserror(exc)}") from None
    write_atomic(path / OUTPUT_MARKER, marker_bytes(kind, command), what=what)
    return path


def marker_bytes(kind: str | None, command: list[str] | None) -> bytes:
    """The content of an :data:`OUTPUT_MARKER`."""
    from . import __version__

    return json_bytes({"kind": kind, "version": __version__, "command": list(command or [])})


def write_atomic(path: str | Path, data: str | bytes, what: str = "--out") -> Path:
    """Write ``data`` to ``path`` atomically with the ordinary file mode; see the module doc."""
    path = check_writable_file(path, what)
    raw = data.encode() if isinstance(data, str) else bytes(data)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name[:200]}.", suffix=".tmp", dir=path.parent if str(path.parent) else ".")
    except OSError as exc:
        raise OutputError(f"{what} {str(path)!r}: {_describe_oserror(exc)}") from None
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(raw)
        os.chmod(tmp, file_mode())
        os.replace(tmp, path)
    except OSError as exc:
        _unlink_quietly(tmp)
        raise OutputError(f"{what} {str(path)!r}: {_describe_oserror(exc)}") from None
    except BaseException:
        _unlink_quietly(tmp)
        raise
    return path


def _unlink_quietly(p) -> None:
    try:
        os.unlink(p)
    except OSError:
        pass


class OutputSet:
    """Write several files, then move them into place as one unit.

    Directory form (a report folder)::

        with OutputSet.directory(out) as staging:      # preflight happens here
            (staging / "summary.json").write_bytes(json_bytes(summary))
            staging.write("figures/a.png", png_bytes(fig))   # same, creating subfolders
        # on success ``out`` holds exactly these files (the old ``out``, if any, is gone)

    Sibling-files form (a URDF and its sidecar)::

        with OutputSet.files([urdf_path, sidecar_path]) as staging:
            staging.write(urdf_path.name, urdf_text)
            staging.write(sidecar_path.name, sidecar_text)

    Nothing is moved when the block raises (including KeyboardInterrupt); the staging directory
    is removed. ``manifest()`` lists the relative paths written, for a summary.json to record.
    """

    def __init__(self, target: Path, files: list[Path] | None, what: str, make_parents: bool = False,
                 kind: str | None = None, command: list[str] | None = None):
        self.target = target
        self.kind = kind
        self.command = command
        self.files_ = files
        self.what = what
        self.make_parents = make_parents
        self.staging: Path | None = None
        self._written: list[str] = []
        self._created_dirs: list[Path] = []

    # -- constructors
    @classmethod
    def directory(cls, path: str | Path, what: str = "--out", kind: str | None = None,
                  command: list[str] | None = None) -> OutputSet:
        """A whole output directory. ``kind`` names the kind of output (a study's name, e.g.
        ``"workspace.translational"``); it is recorded in the folder's :data:`OUTPUT_MARKER` with
        the toolkit's version and ``command`` (the command line, when a command writes it), and
        an existing folder is replaced only when its marker names the same kind (None: a
        library call without a kind)."""
        return cls(check_writable_dir(path, what, kind=kind), None, what, kind=kind, command=command)

    @classmethod
    def files(cls, paths: Iterable[str | Path], what: str = "--out", make_parents: bool = False) -> OutputSet:
        """Sibling files (one directory). ``make_parents``: a missing directory is created on
        entering the block (and removed again if the block fails)."""
        paths = [check_writable_file(p, what, make_parents=make_parents) for p in paths]
        parents = {os.path.abspath(p.parent if str(p.parent) else ".") for p in paths}
        if len(parents) != 1:
            raise OutputError(f"{what}: the files of one output set must share a directory")
        if len({p.name for p in paths}) != len(paths):
            raise OutputError(f"{what}: the same file is named twice in one output set: {[str(p) for p in paths]}")
        return cls(Path(next(iter(parents))), paths, what, make_parents=make_parents)

    # -- use
    def __enter__(self) -> OutputSet:
        if self.files_ is not None and self.make_parents:
            self._make_parents()
        if self.files_ is None:
            real = self.real_target()
            base, prefix = real.parent, f".{real.name[:200]}.{os.getpid()}."
            remove_stale_staging(real)
        else:
            base, prefix = self.target, f".sixplusthree-out.{os.getpid()}."
        try:
            self.staging = Path(tempfile.mkdtemp(prefix=prefix, suffix=".tmp", dir=base))
        except OSError as exc:
            raise OutputError(f"{self.what} {str(self.target)!r}: {_describe_oserror(exc)}") from None
        os.chmod(self.staging, _dir_mode())
        return self

    def real_target(self) -> Path:
        """The directory that is replaced: the target, or the target of a symbolic link (the
        link is kept and written through)."""
        return Path(os.path.realpath(self.target))

    def copy(self, relative: str | Path, source: str | Path) -> Path:
        """Copy the file ``source`` into the set as ``relative`` (a full disk names the target)."""
        p = self.path(relative)
        try:
            shutil.copyfile(source, p)
            os.chmod(p, file_mode())
        except OSError as exc:
            raise OutputError(f"{self.what} {str(self.target)!r}: writing {relative}: {_describe_oserror(exc)}") from None
        return p

    def path(self, relative: str | Path) -> Path:
        """Path inside the staging directory for ``relative`` (parent folders created)."""
        assert self.staging is not None, "use OutputSet in a with block"
        rel = Path(relative)
        if rel.is_absolute() or ".." in rel.parts:
            raise OutputError(f"output name {str(relative)!r} must be a relative path inside the output set")
        p = self.staging / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        key = rel.as_posix()
        if key not in self._written:
            self._written.append(key)
        return p

    def write(self, relative: str | Path, data: str | bytes) -> Path:
        """Write ``data`` (text as UTF-8, or bytes) to the file ``relative`` of the set's staging place
        (published when the set closes); returns its path. A failing write is an
        :class:`~sixplusthree.errors.OutputError` naming the target and the file."""
        p = self.path(relative)
        raw = data.encode() if isinstance(data, str) else bytes(data)
        try:
            p.write_bytes(raw)
            os.chmod(p, file_mode())
        except OSError as exc:
            raise OutputError(f"{self.what} {str(self.target)!r}: writing {relative}: {_describe_oserror(exc)}") from None
        return p

    def _make_parents(self) -> None:
        missing = []
        d = self.target
        while not d.exists():
            missing.append(d)
            d = d.parent
        for d in reversed(missing):
            try:
                d.mkdir()
            except OSError as exc:
                self._remove_created_dirs()
                raise OutputError(f"{self.what} {str(d)!r}: cannot create the directory: {_describe_oserror(exc)}") from None
            self._created_dirs.append(d)

    def _remove_created_dirs(self) -> None:
        for d in reversed(self._created_dirs):
            try:
                d.rmdir()
            except OSError:
                pass
        self._created_dirs = []

    def manifest(self) -> list[str]:
        """Relative paths written so far, in order."""
        return list(self._written)

    def __truediv__(self, relative) -> Path:
        return self.path(relative)

    def __exit__(self, exc_type, exc, tb) -> bool:
        ok = False
        try:
            if exc_type is None:
                self._commit()
                ok = True
        finally:
            if self.staging is not None and self.staging.exists():
                shutil.rmtree(self.staging, ignore_errors=True)
            if not ok:
                self._remove_created_dirs()
        staging = str(self.staging) if self.staging is not None else None
        if isinstance(exc, OutputError) and staging and staging in str(exc):
            # a study wrote through write_atomic into the staging folder: name --out, not the staging path
            msg, token = str(exc), f"'{staging}/"
            if token in msg:  # '<staging>/fig.png' -> '<target>': writing fig.png
                i = msg.index(token)
                j = msg.find("'", i + len(token))
                if j > 0:
                    msg = f"{msg[:i]}{str(self.target)!r}: writing {msg[i + len(token):j]}{msg[j + 1:]}"
            raise OutputError(msg.replace(staging, str(self.target))) from None
        if isinstance(exc, OSError) and exc.errno in _WRITE_ERRNOS:
            # a study wrote a file into the staging folder itself: the user sees --out, not the staging path
            name = Path(exc.filename).name if isinstance(exc.filename, str) else ""
            where = f": writing {name}" if name else ""
            raise OutputError(f"{self.what} {str(self.target)!r}{where}: {_describe_oserror(exc)}") from None
        return False

    def _commit(self) -> None:
        assert self.staging is not None
        if self.files_ is None:
            self.write(OUTPUT_MARKER, marker_bytes(self.kind, self.command))
        for p in self.staging.rglob("*"):
            if p.is_file():
                os.chmod(p, file_mode())
        try:
            if self.files_ is None:
                check_writable_dir(self.target, self.what, kind=self.kind)  # again, right before the swap
                target = self.real_target()  # a symbolic link is written through
                old = None
                if target.exists():
                    old = Path(tempfile.mkdtemp(prefix=f".{target.name[:200]}.{os.getpid()}.old.", dir=target.parent))
                    os.rmdir(old)
                    os.replace(target, old)
                try:
                    os.replace(self.staging, target)
                except BaseException:
                    if old is not None:
                        os.replace(old, target)
                    raise
                if old is not None:
                    shutil.rmtree(old, ignore_errors=True)
            else:
                missing = [p.name for p in self.files_ if not (self.staging / p.name).is_file()]
                if missing:
                    raise RuntimeError(f"internal error: output set missing {missing}")
                extra = sorted(set(self._written) - {p.name for p in self.files_})
                if extra:
                    raise RuntimeError(f"internal error: output set wrote files it did not declare: {extra}")
                self._replace_files()
        except OSError as exc:
            raise OutputError(f"{self.what} {str(self.target)!r}: {_describe_oserror(exc)}") from None

    def _replace_files(self) -> None:
        """Rename the staged files over the targets; if one rename fails, the targets already
        replaced get their previous content back (kept as hard links until the end)."""
        assert self.staging is not None and self.files_ is not None
        backups: dict[Path, Path | None] = {}
        for p in self.files_:
            # the preflight ran before the computation: check again, right before replacing
            check_writable_file(p, self.what)
            if p.exists():
                b = self.staging / f".{p.name}.previous"
                os.link(p, b)
                backups[p] = b
            else:
                backups[p] = None
        done: list[Path] = []
        try:
            for p in self.files_:
                os.replace(self.staging / p.name, p)
                done.append(p)
        except BaseException:
            for p in done:
                if backups[p] is not None:
                    os.replace(backups[p], p)
                else:
                    _unlink_quietly(p)
            raise


def _pid_alive(pid: int, since: float) -> bool:
    """Whether process ``pid`` runs and started before ``since`` (a later process reusing the
    pid does not own a staging folder written before it started)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    start = _process_start(pid)
    return start is None or start <= since + 1.0  # btime is in whole seconds


def _process_start(pid: int) -> float | None:
    """Start time (Unix seconds) of process ``pid`` from /proc (None where unknown)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
        with open("/proc/stat") as f:
            btime = next(int(line.split()[1]) for line in f if line.startswith("btime "))
        return btime + int(fields[19]) / os.sysconf("SC_CLK_TCK")  # field 22 of stat: start time in clock ticks
    except (OSError, ValueError, IndexError, StopIteration):
        return None


def remove_stale_staging(target: Path) -> list[str]:
    """Remove the staging folders (``.NAME.PID.XXXX.tmp``) and set-aside old outputs
    (``.NAME.PID.old.XXXX``) that a killed run left beside ``target``: those whose process is
    gone. A set-aside old output is moved back when the target is missing (the run was killed
    between its two renames). Returns the names removed or restored."""
    prefix = f".{target.name[:200]}."
    try:
        entries = [e for e in os.listdir(target.parent) if e.startswith(prefix)]
    except OSError:
        return []
    done = []
    for e in entries:
        rest = e[len(prefix):].split(".")  # PID.XXXXXXXX.tmp or PID.old.XXXXXXXX (mkdtemp: 8 characters)
        staging = len(rest) == 3 and rest[2] == "tmp" and len(rest[1]) == 8
        aside = len(rest) == 3 and rest[1] == "old" and len(rest[2]) == 8
        if not rest[0].isdigit() or not (staging or aside):
            continue  # another target's (out.5 beside out) or not the toolkit's
        p = target.parent / e
        try:
            st = os.lstat(p)
        except OSError:
            continue
        if not stat.S_ISDIR(st.st_mode) or _pid_alive(int(rest[0]), st.st_mtime):
            continue
        if aside and not os.path.lexists(target):
            try:
                os.replace(p, target)
                done.append(e)
            except OSError:
                pass
            continue
        shutil.rmtree(p, ignore_errors=True)
        done.append(e)
    return done


class Terminated(KeyboardInterrupt):
    """SIGTERM or SIGHUP received (``timeout``, ``kill``, a closed terminal, a cancelled CI job):
    raised in the main thread like Ctrl-C's KeyboardInterrupt, so that every ``finally`` runs
    and the staging folders go. ``signum`` is the signal; the exit status is 128 + signum."""

    def __init__(self, signum: int):
        super().__init__(f"signal {signum}")
        self.signum = signum


def install_signal_handlers() -> None:
    """The command line's signal handling: SIGTERM and SIGHUP raise :class:`Terminated`; SIGXFSZ
    is ignored, so that a file-size limit (``ulimit -f``) makes a write fail with EFBIG (one
    line naming --out) instead of killing the process."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        return

    def handler(signum, frame):
        raise Terminated(signum)

    for sig in (signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, handler)
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)


def worker_signals() -> None:
    """In a worker process of a pool (the initializer): Ctrl-C goes to the parent only (it
    cancels the pool), SIGTERM and SIGHUP end the worker quietly."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    for sig in (signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, signal.SIG_DFL)


def temporary_file(suffix: str, data: str | bytes, what: str = "temporary file"):
    """A context manager yielding the path of a temporary file holding ``data`` (removed on
    exit), for a library that reads a file (Pinocchio's MJCF parser): a full temporary folder is
    an OutputError naming the folder, not a traceback."""
    import contextlib

    @contextlib.contextmanager
    def cm():
        raw = data.encode() if isinstance(data, str) else bytes(data)
        folder = tempfile.gettempdir()
        try:
            fd, tmp = tempfile.mkstemp(prefix="sixplusthree-", suffix=suffix)
        except OSError as exc:
            raise OutputError(f"{what} in {folder!r}: {_describe_oserror(exc)} (set TMPDIR to another folder)") from None
        try:
            try:
                with os.fdopen(fd, "wb") as f:
                    f.write(raw)
            except OSError as exc:
                raise OutputError(f"{what} in {folder!r}: {_describe_oserror(exc)} (set TMPDIR to another folder)") from None
            yield Path(tmp)
        finally:
            _unlink_quietly(tmp)

    return cm()


def _dir_mode() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return 0o777 & ~mask


# ------------------------------------------------------------------------------- encoders
def clean(obj):
    """JSON-safe copy: numpy scalars/arrays to Python; a NaN or infinity is an internal error
    (a derived number that is not finite must be reported by the code that made it)."""
    if isinstance(obj, dict):
        return {str(k): clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [clean(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return clean(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        if not math.isfinite(v):
            raise ValueError(f"internal error: non-finite value {v} in the output")
        return v
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, Path):
        return str(obj)
    return obj


def dumps(obj, sort_keys: bool = False) -> str:
    """Indented JSON text of ``obj`` through :func:`clean`."""
    return json.dumps(clean(obj), indent=2, sort_keys=sort_keys)


def json_bytes(obj) -> bytes:
    """Sorted, indented JSON (NaN refused) with a final newline."""
    return (json.dumps(clean(obj), indent=2, sort_keys=True) + "\n").encode()


def csv_bytes(header: list[str], rows) -> bytes:
    """CSV of string cells (format numbers before, e.g. with ``repr`` or ``f"{x:.9g}"``)."""
    lines = [",".join(header)] + [",".join(str(c) for c in r) for r in rows]
    return ("\n".join(lines) + "\n").encode()


def csv_table(columns: dict[str, np.ndarray], fmt: str = ".10g") -> bytes:
    """CSV of equal-length numeric/str columns; floats must be finite."""
    names = list(columns)
    cols = [np.asarray(columns[n]) for n in names]
    n = {len(c) for c in cols}
    if len(n) > 1:
        raise ValueError(f"internal error: CSV columns of different lengths {sorted(n)}")
    cells = []
    for c, name in zip(cols, names):
        if c.dtype.kind == "f":
            if not np.all(np.isfinite(c)):
                raise ValueError(f"internal error: non-finite value in CSV column {name!r}")
            cells.append("%" + fmt)  # printf-style: the same text as format(float(x), fmt)
        else:
            cells.append("%s")
    if not cols:
        return csv_bytes(names, [])
    # one %-format per row on Python scalars (tolist): the text of format(float(x), fmt) for
    # floats and str(x) for the other cells, about 3x faster than a call per cell
    row = ",".join(cells)
    values = [c.astype(np.float64).tolist() if c.dtype.kind == "f" else [str(x) for x in c] for c in cols]
    lines = [",".join(names)]
    lines += [row % r for r in zip(*values)]
    return ("\n".join(lines) + "\n").encode()


def png_bytes(fig) -> bytes:
    """PNG of a matplotlib Figure without the Software tag (so bytes depend on the content only);
    the figure is closed afterwards."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", metadata={"Software": None})
    pyplot = sys.modules.get("matplotlib.pyplot")
    if pyplot is not None:
        pyplot.close(fig)  # the encoder consumes the figure: pyplot would keep every one open
    return buf.getvalue()


def npz_bytes(arrays: dict[str, np.ndarray]) -> bytes:
    """A compressed .npz archive (np.load-compatible) with fixed zip timestamps, entries sorted."""
    buf = io.BytesIO()
    import zipfile  # only the .npz writer needs it (10 ms of every command's start)

    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for name in sorted(arrays):
            arr_buf = io.BytesIO()
            np.lib.format.write_array(arr_buf, np.ascontiguousarray(arrays[name]), allow_pickle=False)
            info = zipfile.ZipInfo(f"{name}.npy", date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            zf.writestr(info, arr_buf.getvalue())
    return buf.getvalue()
