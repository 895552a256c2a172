"""The stage cache: a finished stage's files and summary, keyed by everything it depends on.

The key of a stage is the SHA-256 of: the stage id, its options (without ``jobs``, which does
not change results), the bytes of the parameter file, the package version, and the source of
the modules the stage depends on (the stage's own ``depends`` plus the model core:
parameters, geometry, description and xacro sources, model, kinematics, orientation, io,
errors, the study protocol and the report's plan). Hashing the sources costs a few milliseconds, so
editing the code a stage runs invalidates its entry, and nothing else does.

Entries live in ``<cache>/<parameter set>/<section>-<name>/<key>/`` (files as the study wrote them plus
``record.json``), written into a temporary folder and renamed into place, so an interrupted run
never leaves a half entry. The default cache folder is ``.sixplusthree-cache`` beside the
report folder (``reports/.sixplusthree-cache`` for ``make report``). Per stage, the two most
recently used entries are kept.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
from importlib import resources
from pathlib import Path

from .. import io

CORE = (
    "sixplusthree.parameters", "sixplusthree.geometry", "sixplusthree.description", "sixplusthree.model",
    "sixplusthree.kinematics", "sixplusthree.orientation", "sixplusthree.io", "sixplusthree.errors",
    "sixplusthree.model_sources", "sixplusthree.report.plan", "sixplusthree.report.stage", "sixplusthree.study",
)
KEEP_PER_STAGE = 2


def package_version() -> str:
    """The installed sixplusthree version (``unknown`` from a bare source tree)."""
    try:
        from .. import __version__  # type: ignore[attr-defined]

        return str(__version__)
    except ImportError:
        pass
    try:
        from importlib.metadata import version

        return version("sixplusthree")
    except Exception:  # not installed: source tree
        return "unknown"


def _module_files(name: str) -> list[Path]:
    """Source files of a module or package of sixplusthree ([] if it does not exist)."""
    parts = name.split(".")
    try:
        if len(parts) > 1:
            pkg = resources.files(".".join(parts[:-1]))
            single = pkg / f"{parts[-1]}.py"
            if single.is_file():
                return [Path(str(single))]
        root = resources.files(name)
    except (ModuleNotFoundError, TypeError):
        return []
    root = Path(str(root))
    if not root.is_dir():
        return []
    return sorted(p for p in root.rglob("*") if p.is_file() and p.suffix in (".py", ".xacro", ".yaml"))


def source_hash(modules) -> str:
    """SHA-256 of the sources of ``modules`` (names and contents, in a fixed order)."""
    h = hashlib.sha256()
    files = sorted({f for m in modules for f in _module_files(m)})
    for f in files:
        h.update(f.name.encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()


def stage_key(stage_id: str, options: dict, params_bytes: bytes, depends) -> str:
    """The cache key (32 hex digits) of a stage: its id, options without ``jobs``, the parameter file's bytes, the
    version and the sources it depends on."""
    opts = {k: v for k, v in options.items() if k != "jobs"}
    payload = {
        "stage": stage_id,
        "options": io.clean(opts),
        "params_sha256": hashlib.sha256(params_bytes).hexdigest(),
        "version": package_version(),
        "sources": source_hash(tuple(CORE) + tuple(depends)),
    }
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()[:32]


class StageCache:
    """Directory of cached stage results (or a no-op when ``root`` is None)."""

    def __init__(self, root: Path | None, scope: str = "default"):
        self.root = Path(root) if root is not None else None
        self.scope = scope  # the parameter set's name: entries of the two sets do not evict each other
        self.last_error: str | None = None  # why the last put() stored nothing (e.g. a full disk)

    def _dir(self, stage_id: str, key: str) -> Path:
        assert self.root is not None
        return self.root / self.scope / stage_id.replace("/", "-") / key

    def get(self, stage_id: str, key: str) -> tuple[dict, Path] | None:
        """(record, directory of the files) of a stored result, or None."""
        if self.root is None:
            return None
        d = self._dir(stage_id, key)
        rec = d / "record.json"
        if not rec.is_file():
            return None
        try:
            record = json.loads(rec.read_text())
        except (OSError, ValueError):
            return None
        try:
            os.utime(d)  # most recently used
        except OSError:
            pass
        return record, d / "files"

    def put(self, stage_id: str, key: str, record: dict, files: Path) -> Path | None:
        """Store a finished stage (its files are copied); returns the entry's files folder.
        A cache that cannot be written is skipped (the report does not depend on it); the reason
        is kept in ``last_error`` for the caller to tell the user."""
        self.last_error = None
        if self.root is None:
            return None
        final = self._dir(stage_id, key)
        tmp = None
        try:
            final.parent.mkdir(parents=True, exist_ok=True)
            tmp = Path(tempfile.mkdtemp(prefix=".tmp-", dir=final.parent))
            shutil.copytree(files, tmp / "files")
            (tmp / "record.json").write_bytes(io.json_bytes(record))
            if final.exists():
                shutil.rmtree(final, ignore_errors=True)
            os.replace(tmp, final)
        except OSError as exc:
            if tmp is not None:
                shutil.rmtree(tmp, ignore_errors=True)
            self.last_error = f"{exc.strerror or type(exc).__name__} ({self.root})"
            return None
        except BaseException:  # Ctrl-C while storing: no half entry
            if tmp is not None:
                shutil.rmtree(tmp, ignore_errors=True)
            raise
        self._prune(final.parent)
        return final / "files"

    def _prune(self, stage_dir: Path) -> None:
        entries = [p for p in stage_dir.iterdir() if p.is_dir() and not p.name.startswith(".tmp-")]
        entries.sort(key=lambda p: p.stat().st_mtime, reverse=True)
        for old in entries[KEEP_PER_STAGE:]:
            shutil.rmtree(old, ignore_errors=True)
