"""Command-line latency benchmark (not a test): wall time of short commands in fresh processes.

Run: .venv/bin/python analysis/bench_cli.py [--repeat 9] [--json PATH]

Each round runs, one after the other in fresh interpreters, the baseline
``python -c "import numpy, pinocchio"`` (the floor of any command that computes with Pinocchio),
``sixplusthree --help``, ``sixplusthree ik --position-mm 0 0 350 --rpy-deg 0 0 0``, ``sixplusthree
fk`` of that pose's motor angles and ``sixplusthree singularity check`` (goals at low load: ``--help``
at most 0.3 s, ``ik`` at most 0.5 s); the figures are the medians over the rounds and their ratio to
the baseline's median (the ratio is what survives a busy machine), and the median CPU time (user +
system) of each command with its ratio: on a busy machine the wall time waits for the cores, the CPU
time is what the command itself costs, close to its wall time on an idle machine. Before the rounds, one warm-up
run of each command (under ``python -X importtime``, which names the heavy packages it imports:
numpy, pinocchio, scipy, numba) compiles the package's bytecode and fills the description cache
(``sixplusthree.model.cache``), as on a user's machine after the first command. The load average
is printed before and after.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

COMMANDS = {
    "baseline: python -c 'import numpy, pinocchio'": [sys.executable, "-c", "import numpy, pinocchio"],
    "sixplusthree --help": [sys.executable, "-m", "sixplusthree.cli", "--help"],
    "sixplusthree ik --position-mm 0 0 350 --rpy-deg 0 0 0": [
        sys.executable, "-m", "sixplusthree.cli", "ik", "--position-mm", "0", "0", "350", "--rpy-deg", "0", "0", "0"],
    "sixplusthree fk --actuated-rad (the motor angles of that pose)": [
        sys.executable, "-m", "sixplusthree.cli", "fk", "--actuated-rad",
        *["-0.141897", "1.014968", "-0.335295"] * 3],
    "sixplusthree singularity check": [sys.executable, "-m", "sixplusthree.cli", "singularity", "check"],
}


HEAVY = ("numpy", "pinocchio", "scipy", "numba")


def _heavy_imports(cmd: list[str], env: dict) -> list[str]:
    """The packages of HEAVY that ``cmd`` imports (``python -X importtime``: one stderr line per module)."""
    r = subprocess.run([cmd[0], "-X", "importtime", *cmd[1:]], env=env, check=True, stdout=subprocess.DEVNULL,
                       stderr=subprocess.PIPE, text=True)
    found = {line.rsplit("|", 1)[-1].strip().split(".")[0] for line in r.stderr.splitlines() if line.startswith("import time:")}
    return [h for h in HEAVY if h in found]


def _run(cmd: list[str], env: dict) -> tuple[float, float]:
    """(wall s, CPU s: user + system of the child) of one run."""
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    subprocess.run(cmd, env=env, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wall = time.perf_counter() - t
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)


def _load() -> str:
    return Path("/proc/loadavg").read_text().split(" ")[0] if Path("/proc/loadavg").exists() else "n/a"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=9, help="rounds (default 9)")
    ap.add_argument("--json", default=None, metavar="PATH", help="also write the figures as JSON")
    args = ap.parse_args()
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}  # a user's default
    # warm-up: bytecode written, description cache filled
    heavy = {name: _heavy_imports(cmd, env) for name, cmd in COMMANDS.items()}
    load_before = _load()
    times: dict[str, list[float]] = {name: [] for name in COMMANDS}
    cpu: dict[str, list[float]] = {name: [] for name in COMMANDS}
    for _ in range(args.repeat):
        for name, cmd in COMMANDS.items():
            w, c = _run(cmd, env)
            times[name].append(w)
            cpu[name].append(c)
    load_after = _load()
    first = next(iter(COMMANDS))
    base, base_cpu = statistics.median(times[first]), statistics.median(cpu[first])
    rows = {name: {"median_s": statistics.median(t), "min_s": min(t), "ratio_to_baseline": statistics.median(t) / base,
                   "cpu_median_s": statistics.median(cpu[name]), "imports": heavy[name],
                   "cpu_ratio_to_baseline": statistics.median(cpu[name]) / base_cpu}
            for name, t in times.items()}
    print(f"python {platform.python_version()}, {os.cpu_count()} cores, {args.repeat} rounds, "
          f"load average {load_before} before, {load_after} after")
    print("   wall median      wall min  ratio     CPU median  ratio  command [heavy packages imported]")
    for name, r in rows.items():
        print(f"{r['median_s']:7.3f} s       {r['min_s']:7.3f} s  x{r['ratio_to_baseline']:5.2f}   "
              f"{r['cpu_median_s']:7.3f} s  x{r['cpu_ratio_to_baseline']:5.2f}  {name} [{', '.join(r['imports']) or 'none'}]")
    if args.json:
        from sixplusthree.io import write_atomic

        write_atomic(args.json, json.dumps({"load_before": load_before, "load_after": load_after,
                                            "repeat": args.repeat, "rows": rows}, indent=2) + "\n", what="--json")


if __name__ == "__main__":
    main()
