"""`sixplusthree simulate`: outputs, summary keys, bad input (one line, exit 2, nothing written)."""

from __future__ import annotations

import json

import pytest

from sixplusthree.cli import main

from .conftest import run_cli

KEYS = ("tracking_error_rms_m", "tracking_error_max_m", "orientation_error_max_rad", "loop_drift_max_m",
        "mode_switches", "peak_force_n", "perceived_mass_kg", "beta_range_rad", "wall_penetration_max_m",
        "controller_cycle_median_s", "controller_cycle_p99_s")


def test_letgo_writes_the_study_and_the_switch_returns_to_position_control(tmp_path, capsys):
    """The user drags the platform and lets go: guidance is entered, left, and the robot holds."""
    out = tmp_path / "letgo"
    assert main(["simulate", "letgo", "--duration", "1.5", "--out", str(out)]) == 0
    names = {p.name for p in out.iterdir()}
    assert {"summary.json", "report.md", "timeseries.csv", "animation.html", "fig15_displacement.png",
            "fig16_beta.png", "fig17_force.png"} <= names
    s = json.loads((out / "summary.json").read_text())
    for k in KEYS:
        assert k in s
    assert 0 < s["controller_cycle_median_s"] <= s["controller_cycle_p99_s"] < 1.0
    assert s["mode_switches"] == 2 and s["final_mode"] == "position_control"
    assert s["hold_drift_m"] < 1e-3 and s["travel_after_release_m"] < 2e-3
    assert s["loop_drift_max_m"] < 1e-9
    assert "meshcat" in (out / "animation.html").read_text()[:200000].lower()
    assert (out / "report.md").read_text().startswith("## ")
    header = (out / "timeseries.csv").read_text().splitlines()[0].split(",")
    assert header[0] == "t_s" and "beta1_rad" in header and "fx_n" in header
    assert "controller_cycle_s" in header  # SI as every column: a unit suffix on all but the mode flag
    assert all(h == "mode" or h.rsplit("_", 1)[-1] in {"s", "m", "rad", "n", "nm", "mps", "radps"} for h in header), header
    assert "wrote" in capsys.readouterr().out


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (["simulate", "interaction", "--duration", "30"], "exceeds the budget"),
        (["simulate", "wall", "--rate-hz", "50"], "--rate-hz 50"),
        (["simulate", "wall", "--duration", "nan"], "--duration"),
        (["simulate", "trajectory", "--duration", "0.5"], "too short"),
        (["simulate", "pickplace", "--params", "paper_workspace"], "gripper"),
        (["simulate", "letgo", "--coulomb-nm", "-0.1"], "--coulomb-nm: -0.1 N m is out of the allowed range [0, 10] N m"),
        (["simulate", "letgo", "--viscous-nms", "1e308"], "--viscous-nms: 1e+308 N m s/rad is out of the allowed range [0, 10]"),
        (["simulate", "wall", "--release-s", "1"], "only for scenario 'letgo'"),
        (["simulate", "interaction", "--hand-amplitude-mm", "500", "0", "0"], "hand amplitude [500.0, 0.0, 0.0] mm"),
        (["simulate", "interaction", "--hand-frequency-hz", "0", "1.5", "2.3"], "hand frequency [0.0, 1.5, 2.3] Hz"),
        (["simulate", "interaction", "--beta-bandwidth-hz", "nan"], "--beta-bandwidth-hz"),
        (["simulate", "interaction", "--damping-nms", "-1"], "damping must be >= 0"),
    ],
)
def test_bad_input_is_one_line_exit_2_and_nothing_written(tmp_path, capsys, argv, fragment):
    out = tmp_path / "o"
    assert main([*argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and fragment in err, err
    assert not out.exists()


def test_subprocess_smoke(tmp_path):
    r = run_cli("simulate", "letgo", "--duration", "100", "--out", str(tmp_path / "x"))
    assert r.returncode == 2 and "budget" in r.stderr and "Traceback" not in r.stderr
    r = run_cli("simulate", "--help")
    assert r.returncode == 0 and "interaction" in r.stdout


def test_injected_plant_must_match_the_rate(robot_proto):
    from sixplusthree.control.scenarios import ScenarioOptions, run_scenario
    from sixplusthree.errors import ParameterError
    from sixplusthree.simulation.plant import PinocchioPlant

    with pytest.raises(ParameterError, match="differs from the control period"):
        run_scenario(robot_proto, "wall", ScenarioOptions(rate_hz=1000.0), plant=PinocchioPlant(robot_proto, dt=5e-4))
