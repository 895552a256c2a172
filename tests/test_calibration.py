"""Kinematic calibration from measured poses: simulated measurements with a known truth, the
identification (noise-free recovery, rank deficiency named), evaluation, and the measurement
CSV read as hostile input."""

from __future__ import annotations

import json

import numpy as np
import pytest

from sixplusthree.calibration import measurements as M
from sixplusthree.calibration import model as MO
from sixplusthree.calibration import poses, sets
from sixplusthree.calibration.identify import IdentifyOptions, analyse
from sixplusthree.geometry import RobotGeometry
from sixplusthree.parameters import load_parameters


@pytest.fixture(scope="module")
def noise_free(tmp_path_factory):
    """simulate (noise-free, 12 poses) then identify, through the command line."""
    from sixplusthree.cli import main

    root = tmp_path_factory.mktemp("calib")
    assert main(["calibrate", "simulate", "--poses", "12", "--noise-mm", "0", "--noise-deg", "0", "--no-quantisation",
                 "--out", str(root / "sim")]) == 0
    assert main(["calibrate", "identify", "--measurements", str(root / "sim" / "measurements.csv"),
                 "--truth", str(root / "sim" / "truth.yaml"), "--out", str(root / "id")]) == 0
    return root


def test_noise_free_recovery(noise_free):
    s = json.loads((noise_free / "id" / "summary.json").read_text())
    assert s["position_error_rms_before_m"] > 1e-3  # millimetres before
    assert s["position_error_rms_after_m"] < 1e-9 and s["position_error_max_after_m"] < 1e-9
    assert s["orientation_error_rms_after_rad"] < 1e-9
    pe = s["parameter_error_max"]
    # entries without a component in the unidentifiable combinations: to 1e-8 of the lengths (0.1 to 0.3 m)
    for k in ("F_offset_m", "d_offset_m", "l2_m", "l3_m", "l4_m"):
        assert pe[k] < 1e-11 * 1e3, (k, pe[k])
    assert pe["e1_tilt_rad"] < 1e-8
    # l_e1 does not move any joint of the kinematics: named, never guessed
    assert {"leg1.l_e1", "leg2.l_e1", "leg3.l_e1"} <= set(s["unidentifiable_parameters"])
    assert all(n + "_m" not in s["identified_parameters"] for n in s["unidentifiable_parameters"])
    assert "leg2.F_offset.x_m" in s["identified_parameters"] and "encoder_zero.theta_11_rad" in s["identified_parameters"]
    # the combinations are named: l6 + l7 of each leg (a nearly parallelogram five-bar), and the l_e1
    # (the three l6 + l7 directions have nearby singular values and may mix between legs)
    combos = s["unidentifiable_combinations"]
    terms = [[t.split()[-1] for t in c.split(" + ")] for c in combos]
    five_bar = [t for t in terms if all(n.endswith((".l6", ".l7")) for n in t)]
    assert len(five_bar) == 3 and sum(all(n.endswith(".l_e1") for n in t) for t in terms) == 3, combos
    assert {f"leg{i}.{k}" for i in (1, 2, 3) for k in ("l6", "l7")} <= {n for t in five_bar for n in t}, combos
    report = (noise_free / "id" / "report.md").read_text()
    assert all(c in report for c in combos)


def test_noise_free_error_lies_in_the_unidentifiable_combinations(noise_free):
    """Every identifiable combination is recovered: the error of the estimate (robot, setup and
    the nuisance angles), scaled by the typical errors, has no component on the identifiable
    subspace (the leading right singular vectors of the scaled reduced identification Jacobian,
    at the midpoint between truth and estimate, where r(estimate) - r(truth) = J e to third
    order) beyond 1e-8 of the true deviation's size. What is left (l6 + l7 per leg, l_e1: about
    a millimetre here) is what the measurements cannot tell."""
    import csv

    from sixplusthree.calibration.evaluate import forward_poses

    params = load_parameters("prototype")
    sim = json.loads((noise_free / "sim" / "summary.json").read_text())
    ids = json.loads((noise_free / "id" / "summary.json").read_text())
    meas = M.read_measurements(noise_free / "sim" / "measurements.csv")
    truth = sets.to_vector(load_parameters(noise_free / "sim" / "truth.yaml").per_leg)
    est = sets.to_vector(load_parameters(noise_free / "id" / "calibrated.yaml").per_leg)
    setup_true = M.Setup(np.array([sim["setup"][MO.unit_name(n)] for n in M.SETUP_NAMES]))
    setup_est = M.Setup(np.array([ids["identified_parameters"][MO.unit_name(n)] for n in M.SETUP_NAMES]))
    with open(noise_free / "sim" / "poses.csv") as f:
        beta_true = np.array([[float(r[f"beta{i}_rad"]) for i in (1, 2, 3)] for r in csv.DictReader(f)])
    model = MO.IdentificationModel(params, meas, np.array([n not in MO.FRAME_FIXED for n in sets.names()]),
                                   np.zeros(sets.SIZE))
    _, _, beta_est = forward_poses(model.geometry(est), meas.readings, params.redundancy.beta_limits)
    x_true, x_est = model.pack(truth, setup_true, beta_true), model.pack(est, setup_est, beta_est)
    assert np.abs(model.residuals(x_true)).max() < 1e-13 and np.abs(model.residuals(x_est)).max() < 1e-9
    m = model.n_robot + model.n_setup
    scale = model.x_scale()[:m]
    e = (x_est - x_true)[:m] / scale
    Jr = MO.reduced_jacobian(model, model.jacobian(0.5 * (x_true + x_est), step=1e-4))
    _, sv, Vt = np.linalg.svd(Jr)
    rank = ids["identification_rank"]
    assert sv[rank - 1] > 1e-4 * sv[0] > sv[rank]
    size = np.linalg.norm(truth[model.free] / scale[:model.n_robot])
    assert np.linalg.norm(Vt[:rank] @ e) < 1e-8 * size, np.linalg.norm(Vt[:rank] @ e) / size
    assert np.linalg.norm(Vt[rank:] @ e) > 1e3 * np.linalg.norm(Vt[:rank] @ e)  # the error is real, and unidentifiable


def test_calibrated_set_is_loadable_and_evaluates(noise_free, cli):
    cal = noise_free / "id" / "calibrated.yaml"
    params = load_parameters(cal)
    assert params.per_leg is not None and params.name == "calibrated"
    code, out, _ = cli("ik", "--params", str(cal), "--position-mm", "0", "0", "350", "--json")
    assert code == 0
    code, out, err = cli("calibrate", "evaluate", "--params", str(cal), "--measurements",
                         str(noise_free / "sim" / "measurements.csv"), "--out", str(noise_free / "ev"))
    assert code == 0, err
    s = json.loads((noise_free / "ev" / "summary.json").read_text())
    assert s["position_error_rms_m"] < 1e-9
    code, _, _ = cli("calibrate", "evaluate", "--measurements", str(noise_free / "sim" / "measurements.csv"),
                     "--out", str(noise_free / "ev0"))
    assert json.loads((noise_free / "ev0" / "summary.json").read_text())["position_error_rms_m"] > 1e-3


@pytest.mark.parametrize("edit, words", [
    (lambda rows: [r[:9] + r[10:] for r in rows], "missing column(s) x_m"),
    (lambda rows: [rows[0]] + [r[:3] + ["nan"] + r[4:] for r in rows[1:]], "row 2, column theta_21: 'nan'"),
    (lambda rows: rows[:4], "3 pose(s); at least 4 are needed"),
])
def test_bad_csv_is_one_line_exit_2(noise_free, cli, tmp_path, edit, words):
    rows = [r.split(",") for r in (noise_free / "sim" / "measurements.csv").read_text().splitlines()]
    bad = tmp_path / "bad.csv"
    bad.write_text("\n".join(",".join(r) for r in edit(rows)) + "\n")
    code, out, err = cli("calibrate", "identify", "--measurements", str(bad), "--out", str(tmp_path / "o"))
    assert code == 2 and words in err and len(err.strip().splitlines()) == 1, err


def test_one_orientation_names_what_it_cannot_identify():
    """All poses at one orientation: the marker offset cannot be told from the measurement frame."""
    params = load_parameters("prototype")
    rng = np.random.default_rng(5)
    dev = sets.random_deviation(rng)
    dev[[sets.names().index(n) for n in MO.FRAME_FIXED]] = 0.0
    truth = RobotGeometry.from_parameters(sets.with_per_leg(params, dev))
    n = 12
    p = np.array([0.0, 0.0, 0.35]) + rng.uniform(-0.08, 0.08, (n, 3))
    Q = np.broadcast_to(np.eye(3), (n, 3, 3)).copy()
    beta = rng.uniform(np.deg2rad(65), np.deg2rad(115), (n, 3))
    meas = M.simulate(truth, M.simulated_setup(rng), p, Q, beta, 0, rng, 0.0, 0.0, orientation=False)
    ident = analyse(params, IdentifyOptions(meas)).ident
    bad = set(ident.unidentifiable)
    assert len(bad & {"marker.x", "marker.y", "marker.z", "frame.t.x", "frame.t.y", "frame.t.z"}) >= 3, bad
    assert set(ident.identifiable).isdisjoint(bad) and ident.rank == len(ident.identifiable)


def test_random_feasible_poses_are_feasible(robot_proto):
    from sixplusthree.model.feasibility import FeasibilityChecker

    P = poses.random_feasible(robot_proto, 10, np.random.default_rng(0))
    assert len(P) == 10 and FeasibilityChecker(robot_proto).check_poses(P.p, P.Q, P.beta).ok.all()


def test_jig_recovers_the_encoder_zeros_to_the_quantisation_step(cli, tmp_path):
    from sixplusthree.calibration import jig
    from sixplusthree.simulation.encoder import angle_from_counts, counts_from_angle

    params = load_parameters("prototype")
    rng = np.random.default_rng(2)
    zeros = rng.uniform(-np.deg2rad(2), np.deg2rad(2), 9)
    readings = angle_from_counts(counts_from_angle(jig.jig_joint_angles(params) + zeros))
    (tmp_path / "jig.csv").write_bytes(jig.readings_csv(readings))
    code, out, err = cli("calibrate", "jig", "--readings", str(tmp_path / "jig.csv"), "--out", str(tmp_path / "j"))
    assert code == 0, err
    cal = load_parameters(tmp_path / "j" / "calibrated.yaml")
    step = 2 * np.pi / params.motor.encoder_counts
    assert np.max(np.abs(np.array(cal.per_leg.encoder_zero) - zeros)) <= step / 2 + 1e-12
    # the calibrated set reads the jig's readings as the jig's joint angles
    g = RobotGeometry.from_parameters(cal)
    assert np.allclose(g.joint_angles(readings), jig.jig_joint_angles(params), atol=step / 2 + 1e-12, rtol=0)
    (tmp_path / "bad.csv").write_text("theta_11,theta_12\n0,0\n")
    code, _, err = cli("calibrate", "jig", "--readings", str(tmp_path / "bad.csv"), "--out", str(tmp_path / "j2"))
    assert code == 2 and "missing column(s) theta_13" in err and len(err.strip().splitlines()) == 1


def test_noisy_planned_poses_calibrate_to_tens_of_micrometres(cli, tmp_path):
    """0.02 mm / 0.005 deg noise and 16384-count encoders, 40 planned poses: the held-out error of
    the calibrated model (noise-free held-out poses of the same truth, another pose seed) is at
    most 0.05 mm and 0.012 deg RMS; planned poses have the larger O1 and the smaller error."""
    out = {}
    code, _, err = cli("calibrate", "plan", "--poses", "40", "--out", str(tmp_path / "plan"))
    assert code == 0, err
    plan = json.loads((tmp_path / "plan" / "summary.json").read_text())
    assert plan["observability_index_planned"] > plan["observability_index_random"]
    assert cli("calibrate", "simulate", "--poses", "40", "--pose-seed", "9", "--noise-mm", "0", "--noise-deg", "0",
               "--no-quantisation", "--out", str(tmp_path / "held"))[0] == 0
    for kind, f in (("planned", "poses.csv"), ("random", "random_poses.csv")):
        assert cli("calibrate", "simulate", "--poses-file", str(tmp_path / "plan" / f), "--out", str(tmp_path / kind))[0] == 0
        code, _, err = cli("calibrate", "identify", "--measurements", str(tmp_path / kind / "measurements.csv"),
                           "--out", str(tmp_path / f"id_{kind}"))
        assert code == 0, err
        assert cli("calibrate", "evaluate", "--params", str(tmp_path / f"id_{kind}" / "calibrated.yaml"), "--measurements",
                   str(tmp_path / "held" / "measurements.csv"), "--out", str(tmp_path / f"ev_{kind}"))[0] == 0
        out[kind] = json.loads((tmp_path / f"ev_{kind}" / "summary.json").read_text())
    before = json.loads((tmp_path / "id_planned" / "summary.json").read_text())["position_error_rms_before_m"]
    assert before > 1e-3  # millimetres before
    assert out["planned"]["position_error_rms_m"] <= 0.05e-3
    # 0.01 deg before the out-of-plane deviations (tilted e_i2 and platform revolute axes, S_i off
    # the five-bar plane) were drawn and identified; with them 0.0078 .. 0.0107 deg over perturb
    # seeds 0 .. 3 (0.0061 .. 0.0083 without): the revolute tilts about rho_i are weakly observable
    assert out["planned"]["orientation_error_rms_rad"] <= np.deg2rad(0.012)
    assert out["planned"]["position_error_rms_m"] < out["random"]["position_error_rms_m"]


def test_the_api_checks_as_the_command_line(cli, robot_proto, tmp_path):
    """simulated_calibration refuses what `calibrate simulate` refuses, with the same line."""
    import sixplusthree as s3
    from sixplusthree.errors import InputError

    for kwargs, flags, words in (({"noise_mm": 20.0}, ["--noise-mm", "20"], "--noise-mm 20: allowed [0, 10] mm"),
                                 ({"noise_deg": -1.0}, ["--noise-deg", "-1"], "--noise-deg -1: allowed [0, 5] deg")):
        with pytest.raises(InputError) as e:
            s3.simulated_calibration(robot_proto, n_poses=4, **kwargs)
        assert str(e.value) == words
        code, _, err = cli("calibrate", "simulate", "--poses", "4", *flags, "--out", str(tmp_path / "x"))
        assert code == 2 and words in err and not (tmp_path / "x").exists()
    with pytest.raises(InputError, match="--poses 2: allowed a whole number of poses from 4 to 5000"):
        s3.simulated_calibration(robot_proto, n_poses=2)


@pytest.fixture(scope="module")
def built_robot():
    """The robot of a random built truth (calibration.model.random_truth, seed 3): per-leg
    lengths, axes, positions and encoder zeros."""
    from sixplusthree.model.loading import load_robot

    params = load_parameters("prototype")
    return load_robot(sets.with_per_leg(params, MO.random_truth(np.random.default_rng(3))))


def test_leg_model_uses_each_legs_own_lengths(built_robot, robot_proto):
    """On a per-leg set the paper's leg model closes each five-bar with its leg's lengths: the
    passive angles equal the exact model's (closed-form IK) to 1e-12, and in the limit where the
    leg model is exact (the end-effector as three point masses at the S_i) M, c and tau_g equal
    the exact 9 x 9 model's blocks to 1e-10; the compiled torque kernel equals the Python route."""
    from sixplusthree.control.controllers import ControllerOptions, LegTorqueLaw
    from sixplusthree.dynamics.exact import ActuatedDynamics
    from sixplusthree.dynamics.leg import LEG_JOINTS, LegModel

    from .dynamics_helpers import lumped_end_effector, random_configurations

    r = built_robot
    assert np.ptp(r.geometry.legs.l7) > 1e-4 and np.ptp(r.geometry.legs.l5) > 1e-4  # the legs differ
    lumped = lumped_end_effector(r)
    legs, exact, nominal = LegModel(lumped), ActuatedDynamics(lumped), LegModel(robot_proto)
    rng = np.random.default_rng(4)
    worst_nominal = 0.0
    for q in random_configurations(r, 2, seed=5):
        td = rng.normal(size=9)
        t = exact.evaluate(q, td)
        for i in range(3):
            s = slice(3 * i, 3 * i + 3)
            th = q[r.actuated_q[s]]
            ref = [q[r.joint_q_index(f"leg{i + 1}_{n}")] for n in LEG_JOINTS]
            assert np.allclose(legs.configuration(th, i), ref, atol=1e-12, rtol=0)
            worst_nominal = max(worst_nominal, float(np.max(np.abs(nominal.configuration(th, i) - ref))))
            lt = legs.evaluate(i, th, td[s])
            assert np.allclose(t.M[s, s], lt.M, atol=1e-10, rtol=0)
            assert np.allclose(t.c[s], lt.c, atol=1e-10, rtol=0)
            assert np.allclose(t.g[s], lt.tau_g, atol=1e-10, rtol=0)
        assert np.allclose(t.M[:3, 3:], 0.0, atol=1e-10) and np.allclose(t.M[3:6, 6:], 0.0, atol=1e-10)
    assert worst_nominal > 1e-4  # the nominal lengths would close these five-bars elsewhere (rad)
    law_c, law_p = LegTorqueLaw(r, ControllerOptions()), LegTorqueLaw(r, ControllerOptions(), compiled=False)
    q = random_configurations(r, 1, seed=6)[0]
    th, (w, e, de, acc) = q[r.actuated_q], rng.normal(size=(4, 9))
    assert np.allclose(law_c.torques(th, w, e, de, acc), law_p.torques(th, w, e, de, acc), atol=1e-10, rtol=1e-12)


def test_simulated_encoders_read_the_encoder_zeros(built_robot):
    """A built robot's encoders count from their own zeros: the simulator reports the counts of
    the readings (joint angle + encoder zero) and the controllers turn them back into joint
    angles (RobotGeometry.joint_angles). With zeros of whole counts the quantisation is the same
    as without zeros, so the same motion (collaborative hold off the reference, then position
    control along a move) is the same to 1e-9 rad, while the counts differ by the zeros."""
    from sixplusthree.control.controllers import CollaborativeController, PositionController
    from sixplusthree.control.trajectory import Waypoint, sample
    from sixplusthree.model.configuration import configuration_from_pose
    from sixplusthree.model.loading import load_robot
    from sixplusthree.orientation import rpy_matrix
    from sixplusthree.simulation.loop import run_loop
    from sixplusthree.simulation.plant import PinocchioPlant

    params = built_robot.params
    step = 2 * np.pi / params.motor.encoder_counts
    dev = sets.to_vector(params.per_leg)
    ez = np.array(sets.kind_of()) == "encoder_zero"
    whole = np.round(dev[ez] / step)
    assert np.count_nonzero(whole) == 9
    dev[ez] = whole * step
    zeroed = dev.copy()
    zeroed[ez] = 0.0
    robots = [load_robot(sets.with_per_leg(params, d)) for d in (dev, zeroed)]
    dt, p0, Q0 = 5e-4, np.array([0.05, -0.03, 0.32]), rpy_matrix(0.15, -0.1, 0.2)
    b = np.full(3, np.pi / 2)
    out = []
    for r in robots:
        pl = PinocchioPlant(r, dt=dt)
        pl.reset(configuration_from_pose(r, p0, Q0, b))
        counts0 = pl.encoders()
        ctrl = CollaborativeController(r, dt, p0, Q0)
        ctrl.reset(counts0)
        hold = run_loop(pl, ctrl, 300)
        ref = sample(r, [Waypoint(p0, Q0, beta=b), Waypoint(p0 + [0.02, 0.0, 0.01], Q0, beta=b, duration=0.1)], dt)
        ctrl = PositionController(r, ref)
        ctrl.reset(pl.encoders())
        move = run_loop(pl, ctrl, len(ref) - 1, reference=ref)
        out.append((counts0, hold, move))
    (c_a, hold_a, move_a), (c_b, hold_b, move_b) = out
    assert np.array_equal(c_a - c_b, whole.astype(np.int64))  # the encoders report readings
    assert np.abs(hold_a["theta"] - hold_b["theta"]).max() < 1e-9
    assert np.abs(move_a["theta"] - move_b["theta"]).max() < 1e-9
    assert np.ptp(move_a["position"][:, 0]) > 0.015  # it moved
    assert np.abs(hold_a["theta"][-1] - hold_a["theta"][0]).max() < 1e-3  # and held (a zero taken as an angle: degrees)


def test_two_in_memory_per_leg_sets_of_one_file_build_their_own_models(built_robot):
    """Sets made in memory from one parameter file (calibration.sets.with_per_leg) each get their
    own Pinocchio model in one process: each closes its loops at its own IK to 1e-12 m."""
    from sixplusthree.model.assembly import residual_norm
    from sixplusthree.model.configuration import configuration_from_pose
    from sixplusthree.model.loading import load_robot

    other = load_robot(sets.with_per_leg(built_robot.params, MO.random_truth(np.random.default_rng(4))))
    for r in (built_robot, other):
        q = configuration_from_pose(r, np.array([0.02, -0.01, 0.34]), np.eye(3), np.full(3, np.pi / 2))
        assert residual_norm(r, q) < 1e-12
