"""Build the whole robot report: run the stages (or take them from the cache), lay the results
out, write ``index.html``, ``report.md``, ``summary.json``, ``figures/``, ``data/`` and
``sections/`` into one folder, swapped in as a unit (Ctrl-C leaves the previous report).
"""

from __future__ import annotations

import datetime as _dt
import os
import shutil
import sys
import tempfile
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path

from .. import io
from ..errors import OutputError, SixPlusThreeError
from ..parameter_files import resolve_path
from ..parameters import load_parameters
from .cache import StageCache, package_version, stage_key
from .paper import compare
from .plan import default_stages
from .render import document, placement, stage_markdown, to_html, to_markdown
from .stage import MODES, SECTIONS, Stage, StageContext, StageError

TRANSIENT = ("ScreenshotError", "ChromiumNotFoundError")  # failures of the machine, not of the computation
TOP_KEYS = ("model", "singularity", "workspace", "dynamics", "control", "views", "paper_comparison", "performance")
SECTION_INTROS = {
    "model": "The closed-loop model of the parameter set, its parameters with their sources, and the robot description "
             "files (URDF of the opened tree with its closure sidecar; MJCF with equality constraints).",
    "singularity": "Sec. IV and VIII: the set-two locus in beta space with its singularity-free box (Fig. 7, eq. 39), the "
                   "set-one design bound (eq. 35), and the closeness to every singularity over the workspace.",
    "workspace": "Sec. VII: the translational (Fig. 3) and orientational (Figs. 4-5) workspaces with the limits of Sec. VII-A "
                 "and link collisions, without collisions, with the redundancy used, and the non-redundant counterpart.",
    "dynamics": "Sec. IX-XII: the paper's leg model against the exact 9 x 9 model, the mass the user feels, counterweights "
                "and the acceleration capability.",
    "control": "Sec. X-XI: the simulated robot under position control and in the collaborative mode (simulated user, "
               "virtual wall, let go).",
    "views": "The robot drawn by meshcat with its loops closed.",
    "performance": "How fast the library's hot paths run, measured in this report run (the timing stage below; medians), "
                   "and the controller cycle measured by the control simulations when they ran.",
}


@dataclass
class ReportOptions:
    """Options of a report run. ``cache_dir=None`` uses ``<out>/../.sixplusthree-cache``;
    ``use_cache=False`` runs every stage. ``progress=None``: tqdm bars when stderr is a
    terminal. ``log``: where the stage progress lines go (default stderr)."""

    params: str = "prototype"
    mode: str = "quick"
    jobs: int = 2
    cache_dir: Path | None = None
    use_cache: bool = True
    progress: bool | None = None
    log: object = field(default=None, repr=False)


def default_cache_dir(out: Path) -> Path:
    """``.sixplusthree-cache`` beside the report folder ``out``."""
    return Path(out).resolve().parent / ".sixplusthree-cache"


def _one_line(exc: BaseException) -> str:
    msg = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
    if isinstance(exc, SixPlusThreeError):
        return msg or type(exc).__name__
    return f"{type(exc).__name__}: {msg}" if msg else type(exc).__name__


def _files(d: Path) -> list[str]:
    return sorted(p.relative_to(d).as_posix() for p in d.rglob("*") if p.is_file())


def run_stage(stage: Stage, ctx: StageContext, cache: StageCache, params_bytes: bytes, work: Path) -> tuple[dict, Path | None]:
    """Run one stage (or read it from the cache). Returns its record and the folder of its files
    (None when it failed). Exceptions become a failed record; KeyboardInterrupt propagates."""
    opts = stage.options_for(ctx.mode)
    key = stage_key(stage.key, opts, params_bytes, stage.depends)
    base = {"name": stage.name, "section": stage.section, "title": stage.title, "options": opts, "cache_key": key}
    if stage.cacheable:
        hit = cache.get(stage.key, key)
        if hit is not None:
            record, files = hit
            return {**record, **base, "cached": True}, (files if record.get("status") == "ok" else None)
    out = Path(tempfile.mkdtemp(prefix=f"{stage.section}-{stage.name}-", dir=work))
    t0 = time.perf_counter()
    try:
        summary = io.clean(stage.execute(ctx, out, opts) or {})
        record = {**base, "status": "ok", "error": None, "summary": summary}
    except KeyboardInterrupt:
        raise
    except Exception as exc:  # noqa: BLE001 - a failing stage is shown as failed, the others run
        record = {**base, "status": "failed", "error": _one_line(exc), "summary": {}}
        if not isinstance(exc, StageError):
            record["traceback"] = traceback.format_exc(limit=12)
        # a failure of the computation itself is as reproducible as a result: cache it (so a
        # second run is fast); a stage that does not fit its study (StageError, cheap) or a
        # failure of the machine (files, time-outs, memory) is retried on the next run
        record["failure_cached"] = (not isinstance(exc, (StageError, OSError, TimeoutError, MemoryError))
                                    and type(exc).__name__ not in TRANSIENT)
    record["elapsed_s"] = time.perf_counter() - t0
    record["cached"] = False
    if record["status"] != "ok":
        shutil.rmtree(out, ignore_errors=True)
        if stage.cacheable and record.get("failure_cached"):
            empty = Path(tempfile.mkdtemp(prefix="failed-", dir=work))
            cache.put(stage.key, key, record, empty)
            shutil.rmtree(empty, ignore_errors=True)
        return record, None
    record["stage_files"] = _files(out)
    if stage.cacheable:
        stored = cache.put(stage.key, key, record, out)
        if stored is not None:
            shutil.rmtree(out, ignore_errors=True)
            out = stored
    return record, out


def check_cache_outside(cache_root: Path, out: Path) -> None:
    """The cache folder must not lie inside the report folder (the report replaces its folder
    as a unit, and a folder holding a cache is not a report's): an OutputError at preflight."""
    cache, target = Path(os.path.realpath(cache_root)), Path(os.path.realpath(out))
    if cache == target or target in cache.parents:
        raise OutputError(f"--cache-dir {str(cache_root)!r} lies inside --out {str(out)!r}; the report folder is replaced "
                             "as a unit: put the cache beside it (default: a .sixplusthree-cache folder next to --out)")


def build_report(out: str | Path, options: ReportOptions | None = None, stages: list[Stage] | None = None,
                 command: list[str] | None = None) -> dict:
    """Build the report into the folder ``out`` (replaced as a unit). Returns summary.json's dict.
    Bad options, an unusable ``out`` and a cache folder inside ``out`` fail before any stage
    runs. ``command``: the command line, recorded in the folder's output marker."""
    o = options or ReportOptions()
    if o.mode not in MODES:
        raise SixPlusThreeError(f"report mode {o.mode!r}: allowed {', '.join(MODES)}")
    if not isinstance(o.jobs, int) or not 1 <= o.jobs <= 64:
        raise SixPlusThreeError(f"--jobs must be an integer in [1, 64], got {o.jobs!r}")
    params = load_parameters(o.params, warn=False)
    params_bytes = resolve_path(o.params).read_bytes()
    output = io.OutputSet.directory(out, kind="report", command=command)
    log = o.log or (lambda line: print(line, file=sys.stderr, flush=True))
    progress = sys.stderr.isatty() if o.progress is None else bool(o.progress)
    cache_root = None if not o.use_cache else Path(o.cache_dir) if o.cache_dir is not None else default_cache_dir(Path(out))
    if cache_root is not None:
        check_cache_outside(cache_root, Path(out))
    cache = StageCache(cache_root, scope=params.name)
    stages = default_stages() if stages is None else list(stages)
    ctx = StageContext(params_arg=str(o.params), mode=o.mode, jobs=o.jobs, progress=progress)
    t_start = time.perf_counter()
    records: list[dict] = []
    with output:
        root = output.staging
        work = Path(tempfile.mkdtemp(prefix=".work-", dir=root))
        for i, st in enumerate(stages, start=1):
            log(f"sixplusthree report: [{i:2d}/{len(stages)}] {st.key}: {st.title} ...")
            rec, files = run_stage(st, ctx, cache, params_bytes, work)
            if rec["status"] == "ok":
                how = "from the cache" if rec["cached"] else f"done in {rec['elapsed_s']:.1f} s"
            else:
                how = f"FAILED in {rec['elapsed_s']:.1f} s: {rec['error']}"
            log(f"sixplusthree report: [{i:2d}/{len(stages)}] {st.key}: {how}")
            if cache.last_error is not None:
                log(f"sixplusthree report: [{i:2d}/{len(stages)}] {st.key}: not cached: {cache.last_error}; "
                    "the report is complete, the next run recomputes this stage")
                cache.last_error = None
            rec["files"], rec["mapping"], rec["study_md"] = [], {}, None
            if files is not None:
                for rel in _files(files):
                    dest = placement(st.section, st.name, rel)
                    output.copy(dest, files / rel)
                    rec["files"].append(dest)
                    rec["mapping"][rel] = dest
                md = files / "report.md"
                rec["study_md"] = md.read_text() if md.is_file() else None
            if rec.get("traceback"):
                dest = placement(st.section, st.name, "traceback.txt")
                output.write(dest, rec["traceback"])
                rec["files"].append(dest)
            records.append(rec)
        shutil.rmtree(work, ignore_errors=True)
        summary = _assemble(records, params, o, time.perf_counter() - t_start, cache_root)
        sections = []
        for key, title in SECTIONS:
            recs = [r for r in records if r["section"] == key]
            if not recs:
                continue
            stage_views = []
            for r in recs:
                heading, md = stage_markdown(r, r["study_md"], r["mapping"])
                stage_views.append({**r, "heading": heading, "md": md})
            intro = SECTION_INTROS.get(key, "")
            if key == "performance":
                intro += "\n\n" + _controller_cycles_md(summary)
            sections.append({"key": key, "title": title, "intro": intro, "stages": stage_views})
        blocks = document(summary["report"] | {"title": f"sixplusthree report: {params.name}"}, sections,
                          summary["paper_comparison"])
        output.write("report.md", to_markdown(blocks))
        output.write("summary.json", io.json_bytes(summary))
        output.write("index.html", to_html(blocks, root))
    return summary


def _controller_cycles_md(summary: dict) -> str:
    rows = []
    for name, rec in summary.get("control", {}).items():
        c = rec.get("summary") or {}
        if rec.get("status") == "ok" and c.get("controller_cycle_median_s") is not None:
            rows.append(f"| {name} | {1e6 * c['controller_cycle_median_s']:.0f} | {1e6 * c['controller_cycle_p99_s']:.0f} |")
    if not rows:
        return "Controller cycle: not computed (no control simulation ran)."
    return "\n".join(["Controller cycle of the control simulations (us; the paper's period is 500 us):", "",
                      "| scenario | median | p99 |", "|---|---|---|", *rows])


def _assemble(records: list[dict], params, o: ReportOptions, elapsed: float, cache_root) -> dict:
    summary: dict = {k: {} for k in TOP_KEYS if k != "paper_comparison"}
    for r in records:
        entry = {k: r[k] for k in ("title", "status", "error", "cached", "elapsed_s", "options", "summary", "files", "cache_key")
                 if k in r}
        summary.setdefault(r["section"], {})[r["name"]] = entry
    summary["paper_comparison"] = compare(summary, params.name)
    summary["report"] = {
        "params": params.name,
        "params_file": params.source_path,
        "mode": o.mode,
        "jobs": o.jobs,
        "version": package_version(),
        "generated": _dt.datetime.now().astimezone().isoformat(timespec="seconds"),
        "elapsed_s": elapsed,
        "cache_dir": str(cache_root) if cache_root is not None else "(no cache)",
        "n_cached": sum(1 for r in records if r.get("cached")),
        "stages": [{"stage": f"{r['section']}/{r['name']}", "status": r["status"], "cached": r.get("cached", False),
                    "elapsed_s": r["elapsed_s"], "error": r["error"]} for r in records],
    }
    return summary
