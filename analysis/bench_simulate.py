"""End-to-end benchmark of ``sixplusthree simulate SCENARIO --no-animation`` (not a test).

Run: .venv/bin/python analysis/bench_simulate.py [--scenario interaction] [--repeat 3] [--baseline REV] [--json PATH]
     .venv/bin/python analysis/bench_simulate.py --phases [--scenario interaction]

Each round runs the command in a fresh interpreter with this tree's library and, with
``--baseline REV``, with the library of git revision REV (unpacked as
``bench_workspace.baseline_source`` does), one after the other; it reports the medians of the
wall time and of the CPU time (user + system of the child: what the command costs without the
wait for a core on a busy machine), their ratios, the simulated time (the real-time factor is
simulated / wall) and the load average. It also says whether the two runs wrote the same
``timeseries.csv`` bytes apart from the ``controller_cycle_s`` column (the measured cycle times,
which differ between any two runs).

``--phases`` instead times the phases of one run of this tree's command in a fresh interpreter
after a warm-up run (wall and CPU of each, from inside the process): the imports, the set-up of
the scenario (plant, controller, the first compiled calls that load numba's cache), the closed
loop, the summary, the figures (built, then encoded), ``timeseries.csv`` and the rest of the
command (output set, report, summary.json).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time


def _run(out: str, scenario: str, env: dict) -> tuple[float, float]:
    """(wall s, CPU s of the child) of one command."""
    cmd = [sys.executable, "-m", "sixplusthree.cli", "simulate", scenario, "--no-animation", "--out", out]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, env=env, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


_PHASES_CHILD = r"""
import sys, time
clock = {"wall": time.perf_counter, "cpu": time.process_time}
t0 = {k: c() for k, c in clock.items()}
import sixplusthree.cli
from sixplusthree.control import figures, scenarios, study
from sixplusthree.io import OutputSet
t_imp = {k: c() - t0[k] for k, c in clock.items()}
spent = {}

def timed(mod, name, key):
    f = getattr(mod, name)

    def g(*a, **kw):
        t = {k: c() for k, c in clock.items()}
        r = f(*a, **kw)
        for k, c in clock.items():
            spent.setdefault(key, {"wall": 0.0, "cpu": 0.0})[k] += c() - t[k]
        return r

    setattr(mod, name, g)

timed(scenarios, "run_loop", "closed loop")
timed(scenarios, "summarise", "summary")
timed(study, "run_scenario", "scenario")
timed(figures, "scenario_figures", "figures built")
timed(study, "png_bytes", "figures encoded")
timed(study, "csv_table", "timeseries.csv")
t1 = {k: c() for k, c in clock.items()}
sixplusthree.cli.main(["simulate", sys.argv[1], "--no-animation", "--out", sys.argv[2]])
total = {k: c() - t0[k] for k, c in clock.items()}
run = {k: c() - t1[k] for k, c in clock.items()}
rows = {"imports": t_imp}
sc = spent.pop("scenario")
rows["scenario set-up"] = {k: sc[k] - spent["closed loop"][k] - spent["summary"][k] for k in clock}
rows.update(spent)
rows["rest of the command"] = {k: run[k] - sum(r[k] for n, r in rows.items() if n != "imports") for k in clock}
rows["total"] = total
import json
print(json.dumps(rows))
"""


def _phases(scenario: str) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        _run(os.path.join(tmp, "warm"), scenario, dict(os.environ))
        load0 = os.getloadavg()
        out = subprocess.run([sys.executable, "-c", _PHASES_CHILD, scenario, os.path.join(tmp, "run")], check=True,
                             capture_output=True, text=True).stdout
    rows = json.loads(out.strip().splitlines()[-1])
    print(f"phases of one run of `simulate {scenario} --no-animation` (load average {load0[0]:.2f} -> {os.getloadavg()[0]:.2f})")
    for name, r in rows.items():
        print(f"  {name:22s} wall {r['wall']:6.2f} s  CPU {r['cpu']:6.2f} s")
    print(json.dumps({"phases": rows, "loadavg_start": load0, "loadavg_end": os.getloadavg()}))


def _csv_without_timing(path: str) -> list[str]:
    with open(path) as f:
        rows = [line.rstrip("\n").split(",") for line in f]
    names = [n for n in ("controller_cycle_s", "controller_cycle_us") if n in rows[0]]  # older revisions: _us
    drop = rows[0].index(names[0]) if names else None
    return [",".join(c for k, c in enumerate(r) if k != drop) for r in rows]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenario", default="interaction")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--baseline", default=None, help="git revision to time against (same rounds)")
    ap.add_argument("--json", default=None)
    ap.add_argument("--phases", action="store_true", help="time the phases of one run of this tree instead")
    args = ap.parse_args()
    if args.phases:
        _phases(args.scenario)
        return
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    from bench_workspace import baseline_source

    load0 = os.getloadavg()
    with tempfile.TemporaryDirectory() as tmp:
        envs = {"this": dict(os.environ)}
        if args.baseline:
            base = os.path.join(tmp, "base")
            os.mkdir(base)
            envs["baseline"] = dict(os.environ, PYTHONPATH=baseline_source(args.baseline, base))
        times = {k: [] for k in envs}
        for name, env in envs.items():  # warm-up: bytecode and the numba and description caches
            _run(os.path.join(tmp, f"warm_{name}"), args.scenario, env)
        for r in range(args.repeat):
            for name, env in envs.items():
                times[name].append(_run(os.path.join(tmp, f"{name}_{r}"), args.scenario, env))
        same = None
        if args.baseline:
            same = (_csv_without_timing(os.path.join(tmp, "this_0", "timeseries.csv"))
                    == _csv_without_timing(os.path.join(tmp, "baseline_0", "timeseries.csv")))
        with open(os.path.join(tmp, "this_0", "summary.json")) as f:
            simulated = float(json.load(f)["duration_s"])
    res = {"scenario": args.scenario, "simulated_s": simulated, "loadavg_start": load0, "loadavg_end": os.getloadavg()}
    for name, ts in times.items():
        res[name] = {"wall_s": statistics.median(t[0] for t in ts), "cpu_s": statistics.median(t[1] for t in ts),
                     "runs": [list(t) for t in ts]}
        print(f"{name:9s} wall {res[name]['wall_s']:6.2f} s  CPU {res[name]['cpu_s']:6.2f} s  "
              f"(real-time factor {simulated / res[name]['wall_s']:.2f} wall, {simulated / res[name]['cpu_s']:.2f} CPU)")
    if args.baseline:
        b, n = res["baseline"], res["this"]
        res["baseline_revision"] = args.baseline
        res["csv_identical_but_cycle_times"] = same
        print(f"baseline {args.baseline} / this: wall {b['wall_s'] / n['wall_s']:.2f}, CPU {b['cpu_s'] / n['cpu_s']:.2f}; "
              f"timeseries.csv identical apart from the cycle times: {same}")
    print(f"simulated {simulated:g} s; load average {load0[0]:.2f} -> {res['loadavg_end'][0]:.2f}")
    print(json.dumps(res))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(res, f)


if __name__ == "__main__":
    main()
