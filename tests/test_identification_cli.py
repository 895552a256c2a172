"""``sixplusthree identify``: the parser stays light, bad logs are one-line errors with exit
status 2, and plan -> simulate -> estimate runs end to end with the summary keys."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
import yaml

from sixplusthree.identification.log import MIN_SAMPLES, MotorLog

pytestmark = pytest.mark.cli


def test_parser_imports_nothing_heavy():
    code = ("import sys, argparse; import sixplusthree.commands.identify as m; p = argparse.ArgumentParser(); "
            "m.register(p.add_subparsers()); print([x for x in ('pinocchio', 'scipy', 'matplotlib') if x in sys.modules])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def _write_log(path, n=MIN_SAMPLES + 50, edit=None):
    t = np.arange(n) * 1e-3
    theta = np.tile(np.linspace(-1, 1, 9), (n, 1))
    tau = np.zeros((n, 9))
    if edit == "gap":
        t[100:] += 0.01
    if edit == "short":
        t, theta, tau = t[:10], theta[:10], tau[:10]
    text = MotorLog(t, theta, tau, []).csv().decode()
    if edit == "nan":
        lines = text.splitlines()
        cells = lines[3].split(",")
        cells[12] = "nan"
        lines[3] = ",".join(cells)
        text = "\n".join(lines) + "\n"
    path.write_text(text)


@pytest.mark.parametrize("edit, words", [("gap", "gap or irregular sampling"), ("nan", "non-finite value"),
                                         ("short", "need at least")])
def test_bad_log_exit_2(cli, tmp_path, edit, words):
    p = tmp_path / f"{edit}.csv"
    _write_log(p, edit=edit)
    code, out, err = cli("identify", "estimate", "--log", p, "--out", tmp_path / "o")
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and words in lines[0] and f"{edit}.csv" in lines[0] and "Traceback" not in err
    assert not (tmp_path / "o").exists()


@pytest.mark.slow
def test_plan_simulate_estimate(cli, tmp_path):
    """A short plan (4 s at 200 Hz, 3 candidates): the plan's condition number is below the
    random candidate's; a noise-free log of it through the controller and the plant is estimated
    with every summary key, and the identified set loads in ``dynamics pose``."""
    code, out, err = cli("identify", "plan", "--duration", 4, "--rate-hz", 200, "--candidates", 3, "--samples", 30,
                         "--out", tmp_path / "plan")
    assert code == 0, err
    s = json.loads((tmp_path / "plan" / "summary.json").read_text())
    assert np.isfinite(s["condition_number"]) and s["condition_number"] < s["random_condition_number"]
    traj = np.loadtxt(tmp_path / "plan" / "trajectory.csv", delimiter=",", skiprows=1)
    assert traj.shape == (800, 10)
    code, out, err = cli("identify", "simulate", "--trajectory", tmp_path / "plan" / "trajectory.csv", "--noise-free",
                         "--out", tmp_path / "sim")
    assert code == 0, err
    truth = yaml.safe_load((tmp_path / "sim" / "truth.yaml").read_text())
    assert truth["noise"]["torque_std_nm"] == 0.0
    code, out, err = cli("identify", "estimate", "--log", tmp_path / "sim" / "log.csv", "--truth", tmp_path / "sim" / "truth.yaml",
                         "--validation-log", tmp_path / "sim" / "log.csv", "--out", tmp_path / "est")
    assert code == 0, err
    e = json.loads((tmp_path / "est" / "summary.json").read_text())
    for key in ("base_parameters", "torque_residual_rms_nm", "noise_rms_nm", "condition_number",
                "validation_torque_residual_rms_nm", "base_parameter_error_rel_max", "gravity_torque_error_max_nm"):
        assert key in e
    for key in ("torque_residual_rms_nm", "validation_torque_residual_rms_nm"):
        assert set(e[key]) == {"per_motor", "overall"} and len(e[key]["per_motor"]) == 9
    assert len(e["torque_residual_rms_nm"]["per_motor"]) == 9
    assert e["torque_residual_rms_nm"]["overall"] < 0.01  # N m, filter and differences on a noise-free log
    ident = yaml.safe_load((tmp_path / "est" / "identified.yaml").read_text())
    assert ident["name"] == "prototype_identified" and len(ident["dynamics"]["bodies"]) == 23
    for f in ("torques.png", "parameters.png", "report.md", "base_parameters.csv"):
        assert (tmp_path / "est" / f).is_file()
    # the identified set drives the other commands
    code, out, err = cli("dynamics", "pose", "--params", tmp_path / "est" / "identified.yaml", "--position-mm", 0, 0, 350)
    assert code == 0, err
    assert "prototype_identified" in out
