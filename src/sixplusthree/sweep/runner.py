"""Run a sweep on Dask distributed: plan the designs, skip the finished ones, stream results.

* :func:`plan` turns the base mapping and the assignments into :class:`DesignTask` s (derived
  mapping, key); duplicates (the same derived design twice) are planned once.
* :func:`evaluate_design` is what a Dask worker runs for one design: validation by the parameter
  file's rules, then every metric; it never raises for a design's own fault (invalid parameters
  or a metric that fails are recorded with the reason).
* :func:`run` submits the unfinished designs to a Dask client (an embedded ``LocalCluster`` of
  processes, ``workers`` x 1 thread, by default; an existing scheduler with ``scheduler=``;
  or a client passed in), writes each record as it arrives (:mod:`.store`), shows a progress
  bar with designs per minute, and on Ctrl-C cancels what is pending and keeps what finished.
"""

from __future__ import annotations

import logging
import os
import socket
import sys
import time
from dataclasses import dataclass, field

from tqdm import tqdm

from ..errors import ParameterError, SweepError
from . import store
from .design import DESIGN_TMP_PREFIX, DesignContext, derive, design_key, package_version, validate
from .metrics import Metric, Resolution, evaluate

MAX_WORKERS = 64


@dataclass(frozen=True)
class DesignTask:
    """One design to evaluate: its key, the swept values (``assignment``), the whole parameter mapping,
    the metrics, the resolution and the package version (all part of the key)."""
    key: str
    assignment: dict
    mapping: dict
    metrics: tuple[Metric, ...]
    resolution: Resolution
    version: str


def plan(base: dict, assignments: list[dict], metrics: list[Metric], resolution: Resolution) -> list[DesignTask]:
    """The tasks of the designs ``assignments`` over the base mapping, one per distinct key (duplicate
    designs once)."""
    version = package_version()
    names = [m.name for m in metrics]
    units = {m.name: m.unit for m in metrics}
    tasks, seen = [], set()
    for a in assignments:
        mapping = derive(base, a)
        key = design_key(mapping, names, resolution, version, units)
        if key in seen:
            continue
        seen.add(key)
        tasks.append(DesignTask(key, dict(a), mapping, tuple(metrics), resolution, version))
    return tasks


def evaluate_design(task: DesignTask) -> dict:
    """One design's record (see :mod:`.store` for the fields). Runs on a Dask worker."""
    from ..memory import keep_freed_memory

    keep_freed_memory()  # once per worker process (sixplusthree.memory)
    t0 = time.perf_counter()
    rec = {
        "key": task.key,
        "assignment": task.assignment,
        "status": "ok",
        "reason": "",
        "metrics": {m.name: None for m in task.metrics},
        "metric_errors": {},
        "worker": f"{socket.gethostname()}:{os.getpid()}",
        "version": package_version(),
    }
    try:
        params = validate(task.mapping)
    except ParameterError as exc:
        rec["status"], rec["reason"] = "invalid", str(exc)
    else:
        ctx = DesignContext(task.mapping, params)
        try:
            for m in task.metrics:
                try:
                    rec["metrics"][m.name] = evaluate(m, ctx, task.resolution)
                except Exception as exc:  # a design's own failure: recorded, the sweep goes on
                    rec["metric_errors"][m.name] = f"{type(exc).__name__}: {exc}"
        finally:
            ctx.close()
        if rec["metric_errors"]:
            rec["status"] = "failed"
            rec["reason"] = "; ".join(f"{k}: {v}" for k, v in rec["metric_errors"].items())
    rec["elapsed_s"] = time.perf_counter() - t0
    rec["finished_unix"] = time.time()
    return rec


@dataclass
class RunStats:
    """How a sweep ran: designs total, reused from the store and computed, the interrupt that stopped it
    (if any), wall time and startup time (s), workers and scheduler."""
    total: int = 0
    reused: int = 0
    computed: int = 0
    interrupted: BaseException | None = None  # the KeyboardInterrupt (or Terminated) that stopped the run
    wall_s: float = 0.0
    workers: int = 0
    scheduler: str = ""
    startup_s: float = 0.0  # cluster start or connection, version check, submission
    records: dict = field(default_factory=dict)
    set_aside: list = field(default_factory=list)  # unreadable result files renamed (relative to out)

    @property
    def designs_per_minute(self) -> float | None:
        """Computed designs per minute of wall time (None when nothing was computed)."""
        return 60.0 * self.computed / self.wall_s if self.computed and self.wall_s > 0 else None


def remove_design_folders() -> list[str]:
    """Remove the temporary folders (``sixplusthree-design-PID-*``) of design processes that are
    gone; returns their names."""
    import shutil
    import tempfile
    from pathlib import Path

    from ..io import _pid_alive

    gone = []
    for p in Path(tempfile.gettempdir()).glob(f"{DESIGN_TMP_PREFIX}*"):
        pid = p.name[len(DESIGN_TMP_PREFIX):].split("-")[0]
        try:
            mtime = p.lstat().st_mtime
        except OSError:
            continue
        if pid.isdigit() and p.is_dir() and not p.is_symlink() and not _pid_alive(int(pid), mtime):
            shutil.rmtree(p, ignore_errors=True)
            gone.append(p.name)
    return gone


def local_client(workers: int):
    """An embedded LocalCluster of ``workers`` processes (1 thread each) on 127.0.0.1, its logs
    silenced, and a client of it. The worker processes are started with SIGINT ignored, so that
    Ctrl-C reaches this process only: it cancels the pending designs and closes the cluster
    (otherwise every worker prints its own KeyboardInterrupt traceback)."""
    import signal
    import threading

    from dask.distributed import Client, LocalCluster

    main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if main_thread else None
    try:
        cluster = LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",  # the embedded cluster listens on the loopback interface only
            dashboard_address="127.0.0.1:0",  # any free port (the HTTP server starts in any case)
            silence_logs=logging.ERROR,
            memory_limit=0,  # no nanny memory policing: a workspace study's peak would restart a worker
        )
    finally:
        if main_thread:
            signal.signal(signal.SIGINT, previous)
    return Client(cluster), cluster


SCHEDULER_SCHEMES = ("tcp://", "tls://", "inproc://")  # the Dask comm protocols a scheduler listens on
HANDSHAKE_TIMEOUT_S = 15.0  # connection and Dask handshake together


def check_scheduler(scheduler: str) -> str:
    """A scheduler address ``tcp://HOST:PORT`` (or ``tls://``, ``inproc://``), before any work;
    a dashboard URL (``http://HOST:8787``) gets a hint."""
    if scheduler.startswith(("http://", "https://")):
        raise SweepError(f"--scheduler {scheduler!r} is a web address (the dashboard's, port 8787 by default); give the "
                         "scheduler's address, such as tcp://HOST:8786")
    if not scheduler.startswith(SCHEDULER_SCHEMES) or len(scheduler.split("://", 1)[1]) == 0:
        raise SweepError(f"--scheduler {scheduler!r}: give an address {', '.join(s + '...' for s in SCHEDULER_SCHEMES)}, "
                         "such as tcp://HOST:8786")
    return scheduler


def connect(scheduler: str, timeout_s: float = HANDSHAKE_TIMEOUT_S):
    """A client of an existing scheduler (``tcp://HOST:PORT``); SweepError when unreachable or
    when nothing answers the Dask handshake within ``timeout_s`` (a port that accepts and stays
    silent: a wrong service, a holding firewall)."""
    import threading

    from dask.distributed import Client

    check_scheduler(scheduler)
    box: dict = {}

    def attempt():
        try:
            box["client"] = Client(scheduler, timeout=f"{timeout_s}s")
        except BaseException as exc:  # noqa: BLE001 - handed to the caller's thread
            box["error"] = exc

    t = threading.Thread(target=attempt, name="sixplusthree-connect", daemon=True)
    t.start()
    t.join(timeout_s + 2.0)  # Dask's own timeout first (a closed port, a bad host: its message), then ours
    if t.is_alive():
        raise SweepError(f"--scheduler {scheduler!r}: no answer of a Dask scheduler within {timeout_s:g} s (the port "
                         "accepts connections but does not speak Dask: check the address and port)")
    exc = box.get("error")
    if isinstance(exc, (OSError, TimeoutError)):
        raise SweepError(f"--scheduler {scheduler!r}: cannot reach the Dask scheduler ({type(exc).__name__}: {exc})") from None
    if exc is not None:
        raise exc
    return box["client"]


def _check_versions(client, version: str) -> int:
    """Every worker runs the same sixplusthree version (the keys depend on it); returns the count."""
    found = client.run(package_version)
    if not found:
        raise SweepError(f"the Dask scheduler {client.scheduler.address} has no worker")
    other = {w: v for w, v in found.items() if v != version}
    if other:
        w, v = next(iter(other.items()))
        raise SweepError(f"Dask worker {w} runs sixplusthree {v}, this client {version}; install the same version on every worker")
    return len(found)


def run(tasks: list[DesignTask], out, *, client=None, scheduler: str | None = None, workers: int = 2,
        progress: bool | None = None, on_record=None, retry_failed: bool = False) -> RunStats:
    """Evaluate the unfinished ``tasks`` on Dask and write their records into ``out``/results.

    Returns the run's statistics with ``records`` of every task (read back from the files of
    the designs finished earlier). KeyboardInterrupt: pending designs are cancelled, the
    finished ones stay written, ``interrupted`` is set and the interrupt is re-raised by the
    caller's choice (``stats.interrupted``). A result file that cannot be read back is set aside
    (``stats.set_aside``) and its design computed again; ``retry_failed`` computes again the
    designs stored as ``failed`` (a metric raised), not the ``invalid`` ones.
    """
    from dask.distributed import as_completed

    if not 1 <= workers <= MAX_WORKERS:
        raise SweepError(f"--workers {workers}: must lie in [1, {MAX_WORKERS}]")
    names = [m.name for m in tasks[0].metrics] if tasks else []
    stats = RunStats(total=len(tasks))
    done = store.finished_keys(out)
    for t in tasks:
        if t.key not in done:
            continue
        try:
            rec = store.read_record(out, t.key)
        except store.UnreadableRecord:
            stats.set_aside.append(store.set_aside(out, t.key))
            done.discard(t.key)
            continue
        if retry_failed and rec["status"] == "failed":
            done.discard(t.key)
            continue
        stats.records[t.key] = rec
    todo = [t for t in tasks if t.key not in done]
    stats.reused = len(tasks) - len(todo)
    if not todo:
        return stats
    if progress is None:
        progress = sys.stderr.isatty()

    own_cluster = None
    own_client = client is None
    t0 = time.perf_counter()
    if client is None:
        if scheduler:
            client = connect(scheduler)
        else:
            client, own_cluster = local_client(workers)
    futures = []
    bar = None
    try:
        stats.workers = _check_versions(client, tasks[0].version)
        stats.scheduler = client.scheduler.address
        futures = [client.submit(evaluate_design, t, pure=False) for t in todo]
        task_of = dict(zip(futures, todo))
        stats.startup_s = time.perf_counter() - t0
        t_run = time.perf_counter()
        bar = tqdm(total=len(todo), disable=not progress, unit="design", desc="sweep", file=sys.stderr)
        for fut in as_completed(futures):
            try:
                rec = fut.result()
            except Exception as exc:  # the worker died (e.g. out of memory) or lost the task:
                # reported in this run, not stored, so that a resumed sweep tries the design again
                rec = evaluate_failure(task_of[fut], f"worker error: {type(exc).__name__}: {exc}")
            else:
                store.write_record(out, rec, names)
            stats.records[rec["key"]] = rec
            stats.computed += 1
            if on_record is not None:
                on_record(rec)
            elapsed = time.perf_counter() - t_run
            bar.set_postfix_str(f"{60.0 * stats.computed / elapsed:.1f} designs/min", refresh=False)
            bar.update(1)
    except KeyboardInterrupt as exc:  # Ctrl-C, or SIGTERM/SIGHUP (sixplusthree.io.Terminated)
        stats.interrupted = exc
        for f in futures:
            f.cancel()
    finally:
        stats.wall_s = time.perf_counter() - t0
        if bar is not None:
            bar.close()
        if own_client:
            client.close()
        if own_cluster is not None:
            own_cluster.close()
            remove_design_folders()  # of the embedded workers, also when one was killed mid-design
    return stats


def evaluate_failure(task: DesignTask, reason: str) -> dict:
    """The record of a design whose evaluation failed as a whole (``reason``): every metric None."""
    return {
        "key": task.key,
        "assignment": task.assignment,
        "status": "failed",
        "reason": reason,
        "metrics": {m.name: None for m in task.metrics},
        "metric_errors": {"*": reason},
        "elapsed_s": 0.0,
        "worker": "",
        "version": task.version,
        "finished_unix": time.time(),
    }
