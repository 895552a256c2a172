"""User-defined paths: waypoint files, time laws, beta along the path, the sample-by-sample check,
the exported motor trajectory and its replay (coarse rates: the checks are rate independent)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from sixplusthree.path.check import check_plan
from sixplusthree.path.export import COLUMNS, export_bytes, read_export
from sixplusthree.path.plan import PlanOptions, motor_limits, plan_path
from sixplusthree.path.timing import TimingOptions
from sixplusthree.path.waypoints import read_waypoints, waypoints_yaml


def _yaml(tmp_path, text: str, name: str = "w.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return p


TORSION = """waypoints:
  - {position_mm: [0, 0, 350], rpy_deg: [0, 0, 0]%s}
  - {position_mm: [0, 0, 350], rpy_deg: [0, 0, 70], time_s: 1.0%s}
"""


@pytest.fixture(scope="module")
def checker(robot_proto):
    from sixplusthree.model.feasibility import FeasibilityChecker

    return FeasibilityChecker(robot_proto)


# ------------------------------------------------------------------------------ the check
def test_spherical_limit_fails_at_the_right_sample(robot_proto, checker, tmp_path):
    """A torsion to 70 deg with beta held at 90 deg passes the 150 deg spherical-joint limit
    (the prototype's torsion limit is about 59 deg there): the check names spherical_range at the
    first sample past it; the scalar limits report of the configuration agrees on both sides."""
    from sixplusthree.model.feasibility import FeasibilityChecker

    wps = read_waypoints(_yaml(tmp_path, TORSION % ("", "")), robot_proto.params)
    plan = plan_path(robot_proto, wps, PlanOptions(rate_hz=500), checker=checker)
    res = check_plan(robot_proto, plan, checker)
    f = res.failure
    assert f is not None and f["limit"] == "spherical_range"
    k = f["sample"]
    lim = robot_proto.params.limits.spherical_range
    assert f["value"] > lim and f["t_s"] == pytest.approx(k / 500.0)
    scalar = FeasibilityChecker(robot_proto)
    before, at = (scalar.limits_report(plan.q[i])["spherical_range"] for i in (k - 1, k))
    assert before["ok"] and before["value"] <= lim
    assert not at["ok"] and at["value"] == pytest.approx(f["value"], abs=1e-12)
    # nothing failed earlier
    assert res.limits.ok[:k].all()


def test_free_beta_buys_the_torsion(robot_proto, checker, tmp_path):
    """The same torsion with beta free passes: the chosen beta keeps every limit, moves at most
    at the stated rate, and the summary says how much margin it buys over beta held at 90 deg."""
    wps = read_waypoints(_yaml(tmp_path, TORSION % (", beta: free", ", beta: free")), robot_proto.params)
    plan = plan_path(robot_proto, wps, PlanOptions(rate_hz=500), checker=checker)
    res = check_plan(robot_proto, plan, checker)
    assert res.failure is None
    info = plan.beta_info
    assert info["held_min_normalised_margin"] < 0.0 < info["chosen_min_normalised_margin"]
    assert info["margin_bought"] == pytest.approx(info["chosen_min_normalised_margin"] - info["held_min_normalised_margin"])
    rate = np.abs(np.gradient(plan.reference.beta, plan.reference.dt, axis=0)).max()
    assert rate <= info["rate_limit_rad_s"] * (1 + 1e-3)
    lo, hi = robot_proto.params.redundancy.beta_limits
    assert plan.reference.beta.min() >= lo and plan.reference.beta.max() <= hi


def test_type_II_crossing_fails_and_free_beta_passes(robot_paper, tmp_path):
    """Platform type II (set two, eqs. 33-34) depends on beta alone, so with beta held constant a
    path's closeness to it does not change; a path whose prescribed beta sweeps from 90 deg to
    (0, 0, 0) (the three lines of set two concurrent at the centre) fails at 'closeness' with
    set two nearest, and the same poses with beta free pass."""
    from sixplusthree.model.feasibility import FeasibilityChecker

    ck = FeasibilityChecker(robot_paper)
    text = "waypoints:\n" + "".join(
        f"  - {{position_mm: [0, 0, 350], {b}, time_s: {t}}}\n"
        for t, b in ((0.0, "beta_deg: [90, 90, 90]"), (1.0, "beta_deg: [0, 0, 0]"), (2.0, "beta_deg: [90, 90, 90]")))
    plan = plan_path(robot_paper, read_waypoints(_yaml(tmp_path, text), robot_paper.params), PlanOptions(rate_hz=200), checker=ck)
    res = check_plan(robot_paper, plan, ck)
    assert res.failure["limit"] == "closeness"
    k = res.failure["sample"]
    assert res.limits.nearest_singularity[k] == "platform.set_two"
    assert 0.5 < res.failure["t_s"] < 1.0
    free = text.replace("beta_deg: [90, 90, 90]", "beta: free").replace("beta_deg: [0, 0, 0]", "beta: free")
    plan = plan_path(robot_paper, read_waypoints(_yaml(tmp_path, free, "f.yaml"), robot_paper.params),
                     PlanOptions(rate_hz=200), checker=ck)
    res = check_plan(robot_paper, plan, ck)
    assert res.failure is None and res.margins["closeness"].min() > 0.3


def test_slow_path_torques_are_the_static_gravity_torques(robot_proto, checker, tmp_path):
    """Along a 30 mm, 5 deg path in 20 s the computed torque equals the static gravity torques
    (G^T g of the actuation map, dynamics.counterweights.static_torques) within 2e-4 N m (the
    inertial part: |M_a theta''| <= 1e-4 N m here; the gravity torques are 0.01-0.1 N m)."""
    from sixplusthree.dynamics.counterweights import static_torques

    text = """waypoints:
  - {position_mm: [0, 0, 350]}
  - {position_mm: [30, 0, 340], rpy_deg: [0, 5, 0], time_s: 20}
"""
    wps = read_waypoints(_yaml(tmp_path, text), robot_proto.params)
    plan = plan_path(robot_proto, wps, PlanOptions(rate_hz=100, node_s=0.1), checker=checker)
    idx = np.arange(0, len(plan), 50)
    g = static_torques(robot_proto, plan.q[idx])[0]
    assert np.abs(g).max() > 0.01
    assert np.abs(plan.tau[idx] - g).max() < 2e-4


def test_interpolated_torques_match_the_exact_model(robot_proto, checker, tmp_path):
    """Torques from nodes every 1/30 of the shortest segment (20 ms on a brisk 0.6 s segment,
    50 ms on a 2 s one), interpolated, against the exact model at every third sample: within
    0.2 % of the peak torque (measured 0.036 % on the 0.6 s segment)."""
    from sixplusthree.dynamics.exact import ActuatedDynamics
    from sixplusthree.path.plan import torque_node_s

    dyn = ActuatedDynamics(robot_proto)
    for T, node in ((0.6, 0.02), (2.0, 0.05)):
        text = f"""waypoints:
  - {{position_mm: [0, 0, 350]}}
  - {{position_mm: [60, 30, 320], rpy_deg: [0, 10, 0], time_s: {T}}}
"""
        opts = PlanOptions(rate_hz=500)
        plan = plan_path(robot_proto, read_waypoints(_yaml(tmp_path, text)), opts, checker=checker)
        assert torque_node_s(plan.waypoint_t, opts) == pytest.approx(node)
        ref = plan.reference
        exact = np.array([(lambda t: t.M @ ref.theta_ddot[k] + t.c + t.g)(dyn.evaluate(plan.q[k], ref.theta_dot[k]))
                          for k in range(0, len(plan), 3)])
        err = np.abs(plan.tau[::3] - exact).max()
        assert err < 0.002 * np.abs(exact).max()


def test_fastest_time_law_meets_the_continuous_torque(robot_proto, checker, tmp_path):
    """The shortest uniform time scale: at the bisection's k the largest torque or speed is on its
    limit (within the 1e-3 tolerance, as k^-2), the torque of the re-planned path is A/k^2 + g."""
    text = """waypoints:
  - {position_mm: [0, 0, 350]}
  - {position_mm: [80, 0, 330], rpy_deg: [0, 0, 20]}
  - {position_mm: [0, 0, 350]}
"""
    wps = read_waypoints(_yaml(tmp_path, text))
    nominal = plan_path(robot_proto, wps, PlanOptions(rate_hz=500), checker=checker)
    fast = plan_path(robot_proto, wps, PlanOptions(rate_hz=500, fastest=True), checker=checker)
    k = fast.time_scale
    assert 0 < k < 1 and fast.duration_s == pytest.approx(k * nominal.duration_s, abs=2e-3)
    ml = motor_limits(robot_proto)
    use_t = np.abs(fast.tau).max() / ml["torque_continuous"][0]
    use_v = np.abs(fast.reference.theta_dot).max() / ml["velocity_limit"][0]
    assert max(use_t, use_v) <= 1.0 + 2e-3
    assert max(use_t, use_v) >= 1.0 - 5e-3


def test_smooth_law_keeps_moving_through_waypoints(robot_proto, checker, tmp_path):
    """The smooth law passes the middle waypoint at speed (continuous, not zero); the quintic stops."""
    text = """waypoints:
  - {position_mm: [0, 0, 350]}
  - {position_mm: [50, 0, 350], time_s: 1}
  - {position_mm: [100, 0, 350], time_s: 2}
"""
    wps = read_waypoints(_yaml(tmp_path, text))
    for law, moving in (("smooth", True), ("quintic", False)):
        plan = plan_path(robot_proto, wps, PlanOptions(rate_hz=200, timing=TimingOptions(law=law)), checker=checker)
        v = np.gradient(plan.reference.position[:, 0], plan.reference.dt)
        k = 200
        assert np.allclose(plan.reference.position[k], [0.05, 0.0, 0.35], atol=1e-12)
        assert (v[k] > 0.03) == moving
        assert np.abs(np.diff(v)).max() < 0.01  # no jump of velocity between samples


# ------------------------------------------------------------------------------ export and replay
def test_exported_csv_replayed_reproduces_the_path(robot_proto, checker, tmp_path):
    """The CSV (documented columns) played by the feed-forward position controller on the
    simulator follows the planned platform path within 0.3 mm and 3 mrad."""
    from sixplusthree.path.simulate import replay_export

    text = """waypoints:
  - {position_mm: [0, 0, 350]}
  - {position_mm: [40, -20, 330], rpy_deg: [5, 0, 10], time_s: 0.8}
"""
    plan = plan_path(robot_proto, read_waypoints(_yaml(tmp_path, text)), PlanOptions(rate_hz=500, hold_s=0.1), checker=checker)
    f = tmp_path / "m.csv"
    f.write_bytes(export_bytes(plan))
    assert f.read_text().splitlines()[0].split(",") == list(COLUMNS)
    ex = read_export(f)
    assert np.allclose(ex["theta"], plan.reference.theta, atol=1e-9) and np.allclose(ex["tau"], plan.tau, atol=1e-9)
    res = replay_export(robot_proto, plan, ex)
    s = res.summary
    assert s["tracking_error_max_m"] < 3e-4
    assert s["orientation_error_max_rad"] < 3e-3


# ------------------------------------------------------------------------------ waypoint files
def test_yaml_csv_round_trip(robot_proto, tmp_path):
    text = """waypoints:
  - {position_mm: [0, 0, 350], rpy_deg: [0, 0, 0], gripper_mm: [10, 12], label: home}
  - {position_mm: [60, 0, 330], rpy_deg: [0, 10, 0], gripper_mm: [20, 20], time_s: 1.5}
"""
    a = read_waypoints(_yaml(tmp_path, text), robot_proto.params)
    b = read_waypoints(_yaml(tmp_path, waypoints_yaml(a), "b.yaml"), robot_proto.params)
    csv = tmp_path / "c.csv"
    csv.write_text("x_mm,y_mm,z_mm,roll_deg,pitch_deg,yaw_deg,delta1_mm,delta3_mm,time_s,label\n"
                   "0,0,350,0,0,0,10,12,,home\n60,0,330,0,10,0,20,20,1.5,w1\n")
    c = read_waypoints(csv, robot_proto.params)
    for x, y, z in zip(a, b, c):
        assert np.allclose(x.position, y.position) and np.allclose(x.position, z.position)
        assert np.allclose(x.rpy, y.rpy) and np.allclose(x.openings, z.openings) and x.time_s == z.time_s
        assert x.kind == y.kind == z.kind == "gripper"


BAD = [
    ("waypoints:\n  - {rpy_deg: [0, 0, 0]}\n  - {position_mm: [0, 0, 300]}\n", "waypoint 0: position_mm: missing"),
    ("waypoints:\n  - {position_mm: [0, 0]}\n  - {position_mm: [0, 0, 300]}\n", "waypoint 0: position_mm: expected a list of 3"),
    ("waypoints:\n  - {position_mm: [0, 0, 300]}\n  - {position_mm: [0, 0, 300], rpy_deg: [0, .nan, 0]}\n",
     "waypoint 1: rpy_deg"),
    ("waypoints:\n  - {position_mm: [0, 0, 300]}\n  - {position_mm: [0, 0, 300], speed: 3}\n", "waypoint 1: speed: unknown field"),
    ("waypoints:\n  - {position_mm: [0, 0, 300]}\n  - {position_mm: [0, 0, 300], beta_deg: [90, 150, 90]}\n",
     "waypoint 1: beta_deg: beta_2 = 150 deg is out of the range"),
    ("waypoints:\n  - {position_mm: [0, 0, 300], gripper_mm: [5, 5]}\n  - {position_mm: [0, 0, 300], gripper_mm: [30, 5]}\n",
     "waypoint 1: gripper_mm: delta_1 = 30 mm is out of the range"),
    ("waypoints:\n  - {position_mm: [0, 0, 300]}\n  - {position_mm: [0, 0, 300], beta: fixed}\n", "waypoint 1: beta: the only allowed value is 'free'"),
    ("waypoints:\n  - {position_mm: [0, 0, 300], beta: free}\n  - {position_mm: [0, 0, 300]}\n", "waypoint 1: beta: 'beta: free' must be given"),
    ("waypoints:\n  - {position_mm: [0, 0, 300]}\n  - {position_mm: [0, 0, 300], time_s: 2}\n  - {position_mm: [0, 0, 300], time_s: 1}\n",
     "waypoint 2: time_s: 1 s is not after waypoint 1"),
    ("waypoints:\n  - {position_mm: [0, 0, 300]}\n", "a path needs at least two waypoints"),
    ("waypoints:\n  - {position_mm: [0, 0, 300], gripper_mm: [5, 5]}\n  - {position_mm: [0, 0, 300], beta_deg: [90, 90, 90]}\n",
     "waypoint 1: beta_deg: gripper openings and beta angles cannot be mixed"),
    ("waypoints: [\n", "not valid YAML"),
]


@pytest.mark.parametrize("text,message", BAD)
def test_bad_waypoint_files_are_one_line_errors(cli, work, text, message):
    (work / "w.yaml").write_text(text)
    code, out, err = cli("path", "check", "--waypoints", "w.yaml", "--out", "o")
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and "Traceback" not in err and message in err, err
    assert not (work / "o").exists()


def test_bad_csv_names_row_and_field(cli, work):
    (work / "w.csv").write_text("x_mm,y_mm,z_mm,time_s\n0,0,300,\n0,zero,300,1\n")
    code, _, err = cli("path", "export", "--waypoints", "w.csv", "--out", "m.csv")
    assert code == 2 and "waypoint 1: position_mm: expected numbers" in err and err.count("\n") == 1
    assert not (work / "m.csv").exists()


def test_path_check_command(cli, work):
    """The command writes summary.json with the stated keys, the figures and report.md."""
    (work / "w.yaml").write_text(TORSION % ("", ""))
    code, out, err = cli("path", "check", "--waypoints", "w.yaml", "--rate-hz", "200", "--out", "o")
    assert code == 0, err
    s = json.loads((work / "o" / "summary.json").read_text())
    for key in ("feasible", "duration_s", "first_failure", "min_margins", "peak_torque_nm", "beta_range_rad"):
        assert key in s
    assert s["feasible"] is False and s["first_failure"]["limit"] == "spherical_range"
    assert set(s["first_failure"]) >= {"t_s", "limit", "value"}
    assert len(s["peak_torque_nm"]) == 9 and s["beta_range_rad"] == [math.pi / 2, math.pi / 2]
    for f in ("margins.png", "torques.png", "report.md", "samples.npz"):
        assert (work / "o" / f).is_file()
    assert "first failure" in out


def test_parser_imports_nothing_heavy():
    import subprocess
    import sys

    code = ("import sys, argparse; import sixplusthree.commands.path as m; p = argparse.ArgumentParser(); "
            "m.register(p.add_subparsers()); print([x for x in ('pinocchio', 'scipy', 'matplotlib') if x in sys.modules])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


# ------------------------------------------------------------------------------ teach and replay
def test_teach_and_replay_recovers_the_taught_poses(robot_proto, checker, tmp_path):
    """Two poses rotated 22 and 18 deg taught by the simulated hand (a wrench) in the
    collaborative mode: the switch detects both pauses, the recorded poses are within 0.6 mm (the
    switch's position threshold, 0.002 rad, at the 0.3 m links) and 1 deg of the intended ones,
    the recorded file reads back and passes the path check, and the replay in position control
    reaches every recorded pose within 0.6 mm and 1 deg, each motor within the switch's threshold
    of the recorded angles."""
    from sixplusthree.orientation import relative_rotation_angle, rpy_matrix
    from sixplusthree.path.teach import TeachOptions, replay, teach

    d = math.radians
    angle_bound = d(1.0)
    poses = (((0.0, 0.0, 0.35), (0.0, 0.0, 0.0)), ((0.05, 0.03, 0.34), (0.0, d(10), d(20))),
             ((-0.03, -0.02, 0.33), (d(-10), 0.0, d(-15))))
    opts = TeachOptions(poses=poses, move_s=0.6, pause_s=0.5, rate_hz=500, hold_s=0.2)
    r = teach(robot_proto, opts)
    assert all(relative_rotation_angle(np.eye(3), rpy_matrix(*rpy)) > d(15) for _, rpy in poses[1:])
    f = tmp_path / "taught.yaml"
    f.write_text(waypoints_yaml(r.recorded))
    back = read_waypoints(f, robot_proto.params)
    assert len(back) == 3 and np.allclose([w.position for w in back], [w.position for w in r.recorded], atol=1e-9)
    assert np.allclose([w.rpy for w in back], [w.rpy for w in r.recorded], atol=1e-7)
    plan = plan_path(robot_proto, back, PlanOptions(rate_hz=100), checker=checker)
    assert check_plan(robot_proto, plan, checker).failure is None
    s = replay(robot_proto, r).summary()
    threshold_m = 0.002 * 0.3
    assert s["n_recorded_poses"] == 2 and s["position_threshold_rad"] == 0.002
    assert s["recorded_position_error_max_m"] < threshold_m
    assert s["recorded_orientation_error_max_rad"] < angle_bound
    assert s["replay_joint_error_max_rad"] < s["position_threshold_rad"]
    assert s["replay_position_error_max_m"] < threshold_m and s["replay_orientation_error_max_rad"] < angle_bound


def test_lesson_target_velocities_are_the_derivatives():
    """The hand's target between two poses: its velocity and angular velocity (base axes) equal
    the central differences of its position and orientation (log3(Q(t+h) Q(t-h)^T) / 2h), it
    rests at the poses during the pauses and ends at the last pose."""
    import pinocchio as pin

    from sixplusthree.orientation import rpy_matrix
    from sixplusthree.path.teach import LessonTarget

    P = np.array([[0.0, 0.0, 0.35], [0.06, 0.04, 0.31], [-0.02, 0.0, 0.33]])
    R = np.array([np.eye(3), rpy_matrix(0.1, 0.2, 0.4), rpy_matrix(-0.2, 0.0, -0.3)])
    g = LessonTarget(P, R, move_s=0.8, pause_s=0.5)
    h = 1e-6
    for t in (0.1, 0.4, 0.75, 1.5, 1.9):
        (x, v), (Q, w) = g.at(t), g.orientation_at(t)
        assert np.allclose(v, (g.at(t + h)[0] - g.at(t - h)[0]) / (2 * h), atol=1e-7)
        w_fd = pin.log3(g.orientation_at(t + h)[0] @ g.orientation_at(t - h)[0].T) / (2 * h)
        assert np.allclose(w, w_fd, atol=1e-7) and np.linalg.norm(w) > 0.01
    for t, k in ((1.0, 1), (2.2, 2), (9.0, 2)):
        (x, v), (Q, w) = g.at(t), g.orientation_at(t)
        assert np.allclose(x, P[k]) and np.allclose(Q, R[k]) and not v.any() and not w.any()


def test_simulate_teach_command(cli, work):
    """``simulate teach --waypoints``: the summary's keys are SI, the recorded waypoint file loads
    in ``path check`` (feasible), the figures are written."""
    from .test_json_keys import offending_keys

    (work / "w.yaml").write_text("waypoints:\n  - {position_mm: [0, 0, 350]}\n"
                                 "  - {position_mm: [40, 0, 340], rpy_deg: [0, 0, 25], time_s: 3}\n")
    code, out, err = cli("simulate", "teach", "--waypoints", "w.yaml", "--rate-hz", "500", "--move-s", "0.5",
                         "--pause-s", "0.4", "--hold-s", "0.1", "--coulomb-nm", "0.01", "--no-animation", "--out", "o")
    assert code == 0, err
    s = json.loads((work / "o" / "summary.json").read_text())
    assert offending_keys(s) == [] and s["friction"] == {"coulomb_nm": 0.01, "viscous_nms": 0.0}
    assert s["n_recorded_poses"] == 1 and s["recorded_orientation_error_max_rad"] < math.radians(1)
    assert {"teach.png", "replay_tracking_error.png"} <= set(s["figures"])
    assert all((work / "o" / n).is_file() for n in s["figures"])
    rows = (work / "o" / "teach_timeseries.csv").read_text().splitlines()
    assert len(rows) == 1 + round(0.9 * 500) and "mode" in rows[0].split(",")
    assert (work / "o" / "replay_timeseries.csv").is_file()
    code, out, err = cli("path", "check", "--waypoints", "o/waypoints.yaml", "--rate-hz", "100", "--out", "c")
    assert code == 0, err
    assert json.loads((work / "c" / "summary.json").read_text())["feasible"] is True


def test_closeness_from_the_engine_equals_the_measures(robot_proto, checker):
    """The path's closeness (from the engine's leg state and beta) equals the Sec. IV measures of
    singularity.measures at poses with moving beta, tilt and torsion."""
    from sixplusthree.kinematics.inverse import solve_batch
    from sixplusthree.model.configuration import tree_configurations
    from sixplusthree.orientation import rpy_matrix
    from sixplusthree.path.evaluate import closeness_measures
    from sixplusthree.singularity.measures import evaluate_solution

    rng = np.random.default_rng(3)
    n = 300
    p = np.array([0.0, 0.0, 0.35]) + rng.uniform(-0.08, 0.08, (n, 3))
    Q = rpy_matrix(*rng.uniform(-0.4, 0.4, (3, n)))
    lo, hi = robot_proto.params.redundancy.beta_limits
    b = rng.uniform(lo, hi, (n, 3))
    ik = solve_batch(robot_proto.geometry, p, Q, b)
    assert ik.ok.all()
    res = checker.check_configurations(tree_configurations(robot_proto, ik), collisions=False)
    fast = closeness_measures(checker, ik, res.legs)
    ref = evaluate_solution(robot_proto.geometry, p, Q, b, ik).stacked()
    assert np.abs(fast - ref).max() < 1e-9


def test_path_simulate_command(cli, work):
    """``path simulate`` tracks a short path with eq. (43): tracking errors as the trajectory scenario."""
    (work / "w.yaml").write_text("waypoints:\n  - {position_mm: [0, 0, 350]}\n"
                                 "  - {position_mm: [30, 0, 340], rpy_deg: [0, 5, 0], time_s: 0.5}\n")
    code, out, err = cli("path", "simulate", "--waypoints", "w.yaml", "--rate-hz", "500", "--hold-s", "0.1", "--out", "o")
    assert code == 0, err
    s = json.loads((work / "o" / "summary.json").read_text())
    assert s["tracking_error_max_m"] < 2e-4 and s["steps"] == 301
    assert (work / "o" / "tracking_error.png").is_file()


def test_teach_reports_a_move_the_switch_does_not_see(cli, work):
    """A 20 mm move along x in 0.8 s: the hand deflects the robot in position control (about 8 mm
    under 16 N) without any motor reaching the switch's 0.1 rad/s, so guidance never starts: the
    summary says no pose was recorded (errors null, no replay) and the command says so; the
    animation of the taught run is written."""
    (work / "w.yaml").write_text("waypoints:\n  - {position_mm: [0, 0, 350]}\n  - {position_mm: [20, 0, 350]}\n")
    code, out, err = cli("simulate", "teach", "--waypoints", "w.yaml", "--rate-hz", "500", "--pause-s", "0.4", "--out", "o")
    assert code == 0, err
    s = json.loads((work / "o" / "summary.json").read_text())
    assert s["n_recorded_poses"] == 0 and s["all_poses_recorded"] is False and s["n_mode_switches"] == 0
    assert s["recorded_position_error_max_m"] is None and s["replay_position_error_max_m"] is None
    assert "NOT every pose: 0 pauses for 1 poses" in out and s["figures"] == ["teach.png"]
    assert s["animation"] == "animation.html" and "meshcat" in (work / "o" / "animation.html").read_text()[:200000].lower()


TEACH_FILES = {"one.yaml": "waypoints:\n  - {position_mm: [0, 0, 350]}\n",
               "near.yaml": "waypoints:\n  - {position_mm: [0, 0, 350]}\n  - {position_mm: [0.5, 0, 350], rpy_deg: [0, 0, 0.5]}\n",
               "far.yaml": "waypoints:\n  - {position_mm: [0, 0, 350]}\n  - {position_mm: [0, 0, 700]}\n",
               "bad.yaml": "waypoints:\n  - {position_mm: [0, 0, 350]}\n  - {rpy_deg: [0, 0, 30]}\n"}


@pytest.mark.parametrize("command,args,message", [
    ("path", ("--pause-s", "0.1"), "--pause-s 0.1: outside"),
    ("path", ("--rate-hz", "100"), "--rate-hz 100"),
    ("simulate", ("--pause-s", "0.2"), "--pause-s 0.2: too short for the switch"),
    ("simulate", ("--move-s", "nan"), "--move-s"),
    ("simulate", ("--duration", "3"), "--duration: not used by scenario 'teach'"),
    ("simulate", ("--coulomb-nm", "-1"), "--coulomb-nm: -1 N m is out of the allowed range [0, 10] N m"),
    ("simulate", ("--rate-hz", "10000"), "exceeds the budget of 40000 steps"),
    ("simulate", ("--waypoints", "missing.yaml"), "missing.yaml"),
    ("simulate", ("--waypoints", "bad.yaml"), "waypoint 1: position_mm: missing"),
    ("simulate", ("--waypoints", "one.yaml"), "a path needs at least two waypoints"),
    ("simulate", ("--waypoints", "near.yaml"), "waypoint 1: 0.5 mm and 0.5 deg from waypoint 0; successive poses must differ"),
    ("path", ("--waypoints", "far.yaml"), "waypoint 1: unreachable with beta at 90 deg"),
])
def test_teach_bad_options(cli, work, command, args, message):
    for name, text in TEACH_FILES.items():
        (work / name).write_text(text)
    code, out, err = cli(*(("simulate", "teach") if command == "simulate" else ("path", "teach")), *args, "--out", "o")
    assert code == 2 and message in err and err.count("\n") == 1, err
    assert not (work / "o").exists()


def test_teach_flags_only_for_teach(cli, work):
    code, out, err = cli("simulate", "trajectory", "--move-s", "1", "--out", "o")
    assert code == 2 and "--move-s: only for scenario 'teach'" in err and err.count("\n") == 1


def test_unreachable_sample_fails_at_ik(robot_proto, checker, tmp_path):
    """A path straight up to z = 700 mm: the legs straighten, so the s2-s7 angle limit (170 deg)
    fails first, just before the first sample without IK; from there on 'ik' fails and no other
    limit is evaluated at such samples."""
    text = "waypoints:\n  - {position_mm: [0, 0, 350]}\n  - {position_mm: [0, 0, 700], time_s: 1}\n"
    plan = plan_path(robot_proto, read_waypoints(_yaml(tmp_path, text)), PlanOptions(rate_hz=200), checker=checker)
    res = check_plan(robot_proto, plan, checker)
    first_bad = int(np.argmin(plan.ik.ok))
    assert first_bad > 0 and not plan.ik.ok[first_bad] and plan.ik.ok[:first_bad].all()
    f = res.failure
    assert f["limit"] == "s2_s7_angle" and f["sample"] < first_bad
    assert f["value"] > robot_proto.params.limits.s2_s7_angle[1]
    assert res.margins["ik"][first_bad] < 0 and np.all(res.margins["ik"][:first_bad] > 0)
    assert np.all(np.isinf(res.margins["collision"][~plan.ik.ok]))


def test_the_module_docstring_example_is_a_valid_waypoint_file(tmp_path, robot_proto):
    """The YAML example of the waypoint module's docstring reads on the prototype (with its
    gripper): three waypoints, the second at 1.5 s, the third labelled."""
    import textwrap

    import sixplusthree.path.waypoints as mod

    doc = mod.__doc__
    block = doc.split("YAML (``.yaml`` / ``.yml``)::", 1)[1].split("\n\n")[1]
    f = tmp_path / "example.yaml"
    f.write_text(textwrap.dedent(block) + "\n")
    wps = read_waypoints(f, robot_proto.params)
    assert len(wps) == 3
    assert wps[1].time_s == pytest.approx(1.5) and wps[2].label == "place"
