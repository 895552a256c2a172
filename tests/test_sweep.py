"""Design sweeps: design spaces, derived parameter sets and keys, the Pareto front, and sweeps on
Dask (an embedded 2-worker LocalCluster, and a `dask scheduler` + `dask worker` started here)
that give the same metrics as the single library functions, record invalid designs, resume."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from sixplusthree.cli import main
from sixplusthree.errors import SweepError
from sixplusthree.model.loading import load_robot
from sixplusthree.parameters import load_parameters
from sixplusthree.sweep import runner, space, store
from sixplusthree.sweep.design import derive, design_key, load_base
from sixplusthree.sweep.metrics import Metric, Resolution
from sixplusthree.sweep.study import run_sweep
from sixplusthree.sweep.summary import pareto_mask

from .conftest import run_cli

RES = Resolution(step_mm=40.0, step_deg=30.0, grid_step_mm=40.0, torque_step_mm=150.0)
MAIN_METRICS = ["singularity_margin", "reachable_fraction", "moving_mass"]


# ----------------------------------------------------------------------------- design spaces
def test_inclusive_range_keeps_stop_and_guards_float_steps():
    assert space.parse_vary("geometry.R_p=0.10:0.15:0.025").values == (0.1, 0.125, 0.15)
    v = space.inclusive_range(0.0, 1.0, 0.1)
    assert len(v) == 11 and v[-1] == 1.0 and abs(v[3] - 0.3) < 1e-15
    assert space.inclusive_range(0.0, 1.0, 0.3) == (0.0, 0.3, 0.6, 0.8999999999999999)
    assert space.inclusive_range(2.0, 2.0, 0.5) == (2.0,)
    assert space.parse_vary("geometry.alpha_reading=outward,inward").values == ("outward", "inward")


@pytest.mark.parametrize("spec", ["geometry.R_p", "geometry.R_p=1:0:0.1", "geometry.R_p=0:1:0", "geometry.R_p=0:1",
                                  "=0:1:0.1", "geometry..R_p=1,2", "geometry.R_p=0:nan:0.1", "geometry.R_p=0:1e9:1e-9"])
def test_bad_vary_specs_are_user_errors(spec):
    with pytest.raises(SweepError):
        space.parse_vary(spec)


def test_latin_hypercube_has_one_point_per_stratum():
    r = [space.Range("geometry.R_p", 0.1, 0.2), space.Range("geometry.l4", 0.03, 0.06)]
    designs = space.latin_hypercube(r, 10, seed=3)
    for rng in r:
        u = np.array([(d[rng.key] - rng.low) / (rng.high - rng.low) for d in designs])
        assert sorted(np.floor(u * 10).astype(int)) == list(range(10))
    assert designs == space.latin_hypercube(r, 10, seed=3)


def test_grid_file(tmp_path):
    f = tmp_path / "g.yaml"
    f.write_text("geometry.R_p: {start: 0.1, stop: 0.15, step: 0.025}\nredundancy.beta: [1.2, 1.5]\n")
    designs = space.full_factorial(space.load_grid(f))
    assert len(designs) == 6 and designs[-1] == {"geometry.R_p": 0.15, "redundancy.beta": 1.5}
    f.write_text("geometry.R_p: {start: 0.1}\n")
    with pytest.raises(SweepError, match="start, stop, step"):
        space.load_grid(f)


def test_derive_sets_dotted_keys_and_key_tracks_everything():
    base, _ = load_base("prototype")
    d = derive(base, {"geometry.R_p": 0.1, "redundancy.beta": 1.2, "inertia.counterweights.1.mass": 0.3})
    assert d["geometry"]["R_p"] == 0.1 and d["redundancy"]["beta"] == [1.2, 1.2, 1.2]
    assert d["inertia"]["counterweights"][1]["mass"] == 0.3 and base["geometry"]["R_p"] == 0.125
    k = design_key(d, ["a", "b"], RES)
    assert k == design_key(derive(base, {"inertia.counterweights.1.mass": 0.3, "redundancy.beta": 1.2, "geometry.R_p": 0.1}), ["b", "a"], RES)
    assert k != design_key(d, ["a"], RES)
    assert k != design_key(d, ["a", "b"], Resolution(step_mm=41.0))
    assert design_key(d, ["a"], Resolution(step_mm=20, step_deg=10)) == design_key(d, ["a"], Resolution(step_mm=20.0, step_deg=10.0))
    assert k != design_key(d, ["a", "b"], RES, version="0.0.0")
    assert k != design_key(derive(d, {"geometry.R_p": 0.1 + 1e-15}), ["a", "b"], RES)


def test_key_tracks_the_metric_units():
    """A stored value in an old unit is never reused: the planned design's key holds each metric's unit."""
    import dataclasses

    from sixplusthree.sweep.metrics import METRICS
    from sixplusthree.sweep.runner import plan

    base = load_base("prototype")[0]
    m = METRICS["min_tilt"]
    (now,) = plan(base, [{}], [m], RES)
    (old,) = plan(base, [{}], [dataclasses.replace(m, unit="deg")], RES)
    assert now.key != old.key


def test_pareto_mask():
    v = np.array([[1.0, 5.0], [2.0, 4.0], [1.5, 6.0], [2.0, 4.0], [0.5, 1.0]])
    # maximise column 0, minimise column 1
    assert pareto_mask(v, ["max", "min"]).tolist() == [False, True, False, True, True]


# ------------------------------------------------------------------------------- Dask sweeps
@pytest.fixture(scope="module")
def cluster_client():
    client, cluster = runner.local_client(2)
    yield client
    client.close()
    cluster.close()


def _direct_metrics(params):
    """The same numbers from the single library functions, without the sweep machinery."""
    from sixplusthree.geometry import RobotGeometry
    from sixplusthree.kinematics.inverse import solve_batch
    from sixplusthree.singularity.set_one import design_condition
    from sixplusthree.sweep.metrics import ik_grid

    geom = RobotGeometry.from_parameters(params)
    ok = solve_batch(geom, ik_grid(RES.grid_step_mm * 1e-3), np.eye(3), np.array(params.redundancy.beta)).ok
    return {"singularity_margin": design_condition(geom)["margin_m"], "reachable_fraction": float(ok.mean())}


def _params_of(base, assignment, tmp_path):
    import yaml

    f = tmp_path / "design.yaml"
    f.write_text(yaml.safe_dump(derive(base, assignment)))
    return load_parameters(f, warn=False)


def test_local_cluster_sweep_matches_single_functions_records_invalid_and_resumes(cluster_client, tmp_path):
    base, _ = load_base("prototype")
    designs = [{"geometry.R_p": 0.11, "geometry.l4": 0.05}, {"geometry.R_p": 0.14, "geometry.l4": 0.04},
               {"geometry.R_p": -0.1, "geometry.l4": 0.05}, {"geometry.R_p": 0.125, "geometry.l4": 0.06}]
    out = tmp_path / "sw"
    s = run_sweep("prototype", designs, MAIN_METRICS, RES, out, client=cluster_client)
    assert (s["designs_tried"], s["designs_ok"], s["designs_invalid"], s["computed_this_run"]) == (4, 3, 1, 4)
    bad = s["designs"][2]
    assert bad["status"] == "invalid" and "geometry.R_p must be positive" in bad["reason"]
    assert all(v is None for v in bad["metrics"].values())
    for d, a in zip(s["designs"], designs):
        assert d["parameters"] == a
        if d["status"] != "ok":
            continue
        params = _params_of(base, a, tmp_path)
        want = _direct_metrics(params)
        assert d["metrics"]["singularity_margin"] == pytest.approx(want["singularity_margin"], abs=1e-15)
        assert d["metrics"]["reachable_fraction"] == want["reachable_fraction"]
        assert d["metrics"]["moving_mass"] == pytest.approx(load_robot(params).moving_mass(), abs=1e-12)
        assert d["metrics"]["singularity_margin"] == pytest.approx(0.75 * a["geometry.R_p"] - a["geometry.l4"], abs=1e-9)
    on_disk = {p.name for p in (out / "results").iterdir()}
    assert on_disk == {f"{d['key']}.parquet" for d in s["designs"]}
    rec = store.read_record(out, s["designs"][0]["key"])
    assert rec["metrics"] == s["designs"][0]["metrics"] and rec["status"] == "ok"
    saved = json.loads((out / "summary.json").read_text())
    assert saved["designs_ok"] == 3 and {"report.md", "pareto.png", "metrics_vs_parameters.png"} <= set(os.listdir(out))
    assert (out / "report.md").read_text().startswith("## Design sweep")

    # a repeated sweep computes nothing and leaves the result files untouched
    mtimes = {p.name: p.stat().st_mtime_ns for p in (out / "results").iterdir()}
    s2 = run_sweep("prototype", designs, MAIN_METRICS, RES, out, client=cluster_client)
    assert (s2["computed_this_run"], s2["reused_from_results"]) == (0, 4)
    assert {p.name: p.stat().st_mtime_ns for p in (out / "results").iterdir()} == mtimes
    assert [d["metrics"] for d in s2["designs"]] == [d["metrics"] for d in s["designs"]]

    # an interrupted sweep (two designs missing, one more asked) computes exactly those three
    for d in s["designs"][1:3]:
        (out / "results" / f"{d['key']}.parquet").unlink()
    s3 = run_sweep("prototype", designs + [{"geometry.R_p": 0.13, "geometry.l4": 0.05}], MAIN_METRICS, RES, out,
                   client=cluster_client)
    assert (s3["computed_this_run"], s3["reused_from_results"], s3["designs_tried"]) == (3, 2, 5)
    assert s3["designs"][1]["metrics"] == s["designs"][1]["metrics"]


WS_METRICS = ["workspace_volume", "min_tilt", "torsion_span", "peak_static_torque", "perceived_mass"]


def test_workspace_and_dynamics_metrics_equal_the_single_commands(cluster_client, tmp_path):
    """Through the 2-worker cluster, the workspace metrics equal the summary.json of the
    `workspace` commands run on the same derived parameter file, the static torque equals
    ActuatedDynamics over the feasible grid points and the perceived mass the reflected inertia
    at the reference pose, computed here directly."""
    import yaml

    from sixplusthree.dynamics.exact import ActuatedDynamics
    from sixplusthree.dynamics.reflected import perceived_mass_kg, reflected_inertia
    from sixplusthree.kinematics.inverse import solve_batch
    from sixplusthree.model.configuration import reference_configuration, tree_configurations
    from sixplusthree.model.feasibility import FeasibilityChecker
    from sixplusthree.sweep.metrics import ik_grid

    base, _ = load_base("prototype")
    designs = [{"geometry.R_p": 0.11}, {"geometry.R_p": 0.14}]
    s = run_sweep("prototype", designs, WS_METRICS, RES, tmp_path / "sw", client=cluster_client)
    assert s["designs_ok"] == 2, [d["reason"] for d in s["designs"]]
    for k, (d, a) in enumerate(zip(s["designs"], designs)):
        f = tmp_path / f"design{k}.yaml"
        f.write_text(yaml.safe_dump(derive(base, a)))
        common = ["--params", str(f), "--step-deg", str(RES.step_deg), "--jobs", "1", "--no-progress"]
        assert main(["workspace", "translational", *common, "--step-mm", str(RES.step_mm), "--out", str(tmp_path / f"t{k}")]) == 0
        assert main(["workspace", "orientational", *common, "--out", str(tmp_path / f"o{k}")]) == 0
        t = json.loads((tmp_path / f"t{k}" / "summary.json").read_text())
        o = json.loads((tmp_path / f"o{k}" / "summary.json").read_text())
        assert d["metrics"]["workspace_volume"] == t["volume_m3"] and t["volume_m3"] > 0
        assert d["metrics"]["min_tilt"] == o["zero_torsion_min_tilt_rad"]
        assert d["metrics"]["torsion_span"] == o["torsion_span_rad"]
        robot = load_robot(load_parameters(f, warn=False))
        p = ik_grid(RES.torque_step_mm * 1e-3)
        beta = np.array(robot.params.redundancy.beta)
        ok = FeasibilityChecker(robot).check_poses(p, np.eye(3), beta).ok
        dyn = ActuatedDynamics(robot)
        qs = tree_configurations(robot, solve_batch(robot.geometry, p[ok], np.eye(3), beta))
        # ActuatedDynamics' g against the metric's G^T g (Pinocchio's generalized gravity through the actuation map)
        expected = max(np.abs(dyn.evaluate(q, np.zeros(9)).g).max() for q in qs)
        assert d["metrics"]["peak_static_torque"] == pytest.approx(expected, rel=1e-9)
        m = perceived_mass_kg(reflected_inertia(robot, robot.create_data(), reference_configuration(robot)))
        assert d["metrics"]["perceived_mass"] == max(m.values()) and 0.1 < max(m.values()) < 5.0
    assert s["designs"][0]["metrics"]["workspace_volume"] != s["designs"][1]["metrics"]["workspace_volume"]


def test_failing_metric_is_recorded_and_the_sweep_goes_on(cluster_client, tmp_path):
    # a metric of this test (shipped to the workers by value) that fails for small platforms
    picky = Metric("picky", "1", "max", "fails below R_p = 0.12 m",
                   lambda ctx, res: 1.0 / float(ctx.params.geometry.R_p > 0.12))
    designs = [{"geometry.R_p": 0.10}, {"geometry.R_p": 0.13}, {"geometry.R_p": 0.15}]
    s = run_sweep("prototype", designs, [picky, "singularity_margin"], RES, tmp_path / "sw", client=cluster_client)
    assert [d["status"] for d in s["designs"]] == ["failed", "ok", "ok"]
    d0 = s["designs"][0]
    assert d0["metrics"]["picky"] is None and "ZeroDivisionError" in d0["reason"]
    assert d0["metrics"]["singularity_margin"] == pytest.approx(0.075 - 0.05, abs=1e-9)  # the other metric is kept
    assert (s["designs_valid"], s["designs_failed"], s["best"]["picky"]["value"]) == (3, 1, 1.0)


def test_user_errors_before_computing(tmp_path, capsys):
    out = tmp_path / "o"
    cases = [
        (["--vary", "geometry.R_q=0.1:0.2:0.05"], "has no 'geometry.R_q'"),
        (["--vary", "geometry.alpha_reading=0.1:0.2:0.05"], "is a word"),
        (["--vary", "geometry.R_p=0.1:0.2:0.05", "--metrics", "volume"], "unknown metric 'volume'"),
        (["--vary", "geometry.R_p=0.1:0.2:0.05", "--step-mm", "0.1"], "below the sweep's limit"),
        (["--sample", "5", "--vary", "geometry.R_p=0.1:0.2:0.05"], "LOW:HIGH"),
        (["--vary", "geometry.R_p=0:1000:0.001"], "budget"),
        (["--vary", "geometry.R_p=0:1:1e-320"], "more than 1e308 values exceed the budget"),
        (["--vary", "geometry.R_p=-1e308:1e308:1"], "more than 1e308 values exceed the budget"),
        (["--vary", "geometry.l4=0.04,0.05", "--metrics", "reachable_fraction", "--grid-step-mm", "2"],
         "--grid-step-mm 2 mm: the grid of reachable_fraction would have 162540450 poses per design, more than the "
         "budget of 4000000"),
        (["--vary", "geometry.l4=0.04,0.05", "--metrics", "peak_static_torque", "--torque-step-mm", "5"],
         "--torque-step-mm 5 mm: the grid of peak_static_torque"),
        (["--sample", "3", "--seed", "-1", "--vary", "geometry.R_p=0.1:0.15"], "--seed -1: the seed must be an integer in [0, 9223372036854775807]"),
        (["--grid", str(tmp_path)], "is not a file"),
        (["--vary", "geometry.l4=0.04,0.05", "--scheduler", "http://127.0.0.1:8787"], "is a web address"),
    ]
    for extra, msg in cases:
        argv = ["sweep", "--params", "prototype", "--out", str(out)] + extra
        if "--metrics" not in extra:
            argv += ["--metrics", "singularity_margin"]
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert msg in err and err.count("\n") == 1, err
    assert not out.exists()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_scheduler_option_reaches_a_dask_scheduler_started_here(tmp_path):
    port = _free_port()
    addr = f"tcp://127.0.0.1:{port}"
    dask = str(Path(sys.executable).with_name("dask"))
    env = dict(os.environ, DASK_LOGGING__DISTRIBUTED="error")
    sched = subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    worker = None
    try:
        worker = subprocess.Popen([dask, "worker", addr, "--nworkers", "1", "--nthreads", "1", "--no-dashboard",
                                   "--name", "test-worker"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
        from dask.distributed import Client

        deadline = time.monotonic() + 60
        while True:  # wait for the worker to join
            try:
                with Client(addr, timeout="5s") as c:
                    if c.scheduler_info(n_workers=-1)["workers"]:
                        break
            except OSError:
                pass
            if time.monotonic() > deadline:
                pytest.fail("the dask worker did not join the scheduler within 60 s")
            time.sleep(0.5)
        out = tmp_path / "remote"
        r = run_cli("sweep", "--params", "paper_workspace", "--vary", "geometry.R_p=0.10:0.15:0.025",
                    "--metrics", "singularity_margin", "--out", str(out), "--scheduler", addr)
        assert r.returncode == 0, r.stderr
        s = json.loads((out / "summary.json").read_text())
        assert s["scheduler"] == addr and s["workers"] == 1 and s["designs_ok"] == 3
        assert [d["parameters"]["geometry.R_p"] for d in s["designs"]] == [0.1, 0.125, 0.15]
        for d in s["designs"]:
            assert d["metrics"]["singularity_margin"] == pytest.approx(0.75 * d["parameters"]["geometry.R_p"] - 0.05, abs=1e-9)
        assert "3 designs: 3 ok" in r.stdout
        # an unreachable scheduler is a user error (one line through the CLI's handler)
        with pytest.raises(SweepError, match="cannot reach the Dask scheduler"):
            runner.connect(f"tcp://127.0.0.1:{_free_port()}", timeout_s=1.0)
    finally:
        for p in (worker, sched):
            if p is not None:
                p.terminate()
        for p in (worker, sched):
            if p is not None:
                try:
                    p.wait(timeout=20)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait()


def test_ctrl_c_stops_cleanly_and_keeps_the_finished_designs(tmp_path):
    """SIGINT to the command's process group (what Ctrl-C in a terminal does) while the embedded
    cluster computes: exit 130, one line, finished designs kept, summary of what finished."""
    import signal

    out = tmp_path / "ci"
    p = subprocess.Popen([sys.executable, "-m", "sixplusthree.cli", "sweep", "--params", "paper_workspace",
                          "--vary", "geometry.R_p=0.10:0.15:0.0025", "--metrics", "workspace_volume",
                          "--step-mm", "40", "--step-deg", "30", "--out", str(out)],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
                         # a shell's background job (e.g. `bash .ci/run &`) inherits SIGINT ignored, and
                         # Python then keeps it ignored: give the child the disposition a terminal gives
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.monotonic() + 120
        while not (out / "results").is_dir() or not any(f.suffix == ".parquet" for f in (out / "results").iterdir()):
            assert p.poll() is None, p.communicate()
            assert time.monotonic() < deadline, "no design finished within 120 s"
            time.sleep(0.1)
        os.killpg(p.pid, signal.SIGINT)
        stdout, stderr = p.communicate(timeout=120)
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()
    assert p.returncode == 130 and stderr == "sixplusthree: interrupted\n", stderr
    files = sorted((out / "results").iterdir())
    assert files and all(f.suffix == ".parquet" for f in files)  # no temporary file left behind
    s = json.loads((out / "summary.json").read_text())
    assert s["interrupted"] and s["designs_planned"] == 21
    assert s["designs_tried"] == len(files) < 21 and s["designs_pending"] == 21 - len(files)
    for f in files:
        rec = store.read_record(out, f.stem)
        assert rec["status"] == "ok" and rec["metrics"]["workspace_volume"] > 0


def test_command_builds_the_design_space_of_each_source(tmp_path):
    from sixplusthree.cli import build_parser
    from sixplusthree.commands.sweep import assignments_from

    def designs(*extra):
        args = build_parser().parse_args(["sweep", "--metrics", "singularity_margin", "--out", str(tmp_path / "o"), *extra])
        return assignments_from(args)

    d = designs("--vary", "geometry.R_p=0.10:0.15:0.025", "--vary", "geometry.alpha_reading=outward,inward")
    assert [x["geometry.R_p"] for x in d] == [0.1, 0.1, 0.125, 0.125, 0.15, 0.15] and d[1]["geometry.alpha_reading"] == "inward"
    g = tmp_path / "g.yaml"
    g.write_text("geometry.l4: [0.04, 0.05]\n")
    assert designs("--grid", str(g)) == [{"geometry.l4": 0.04}, {"geometry.l4": 0.05}]
    s = designs("--sample", "7", "--seed", "2", "--vary", "geometry.R_p=0.1:0.2", "--vary", "geometry.l4=0.03:0.06")
    assert len(s) == 7 and all(0.1 <= x["geometry.R_p"] <= 0.2 and 0.03 <= x["geometry.l4"] <= 0.06 for x in s)
    with pytest.raises(SweepError, match="exclude"):
        designs("--grid", str(g), "--vary", "geometry.R_p=0.1,0.2")
