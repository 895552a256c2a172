"""The workspace studies: the marches (refined against plain), the 120-degree symmetry, the summaries and the command."""

from __future__ import annotations

import json

import numpy as np
import pytest

from sixplusthree.model.feasibility import FeasibilityChecker
from sixplusthree.workspace import march as M
from sixplusthree.workspace.orientational import OrientationalOptions
from sixplusthree.workspace.orientational import compute as orientational
from sixplusthree.workspace.translational import TranslationalOptions
from sixplusthree.workspace.translational import compute as translational

BETA97 = np.full(3, np.deg2rad(97.0))


@pytest.fixture(scope="module")
def checker(robot_paper):
    return FeasibilityChecker(robot_paper)


@pytest.fixture(scope="module")
def kin_checker(robot_paper):
    return FeasibilityChecker(robot_paper, ignore_collisions=True)


def test_refined_march_with_collisions_equals_plain_march(robot_paper, checker):
    """Collision pairs proven clear are skipped (per ray and pair): rays, limits and colliding
    pairs equal the plain march's, orientational at 10 deg, translational at 1 mm steps."""
    opts = dict(step_deg=10.0, jobs=1)
    a = orientational(robot_paper, OrientationalOptions(refine=True, **opts), checker=checker)
    b = orientational(robot_paper, OrientationalOptions(refine=False, **opts), checker=checker)
    np.testing.assert_array_equal(a.last, b.last)
    np.testing.assert_array_equal(a.stopped_by, b.stopped_by)
    assert a.pairs == b.pairs and a.anomalies == 0 and (a.stopped_by == "collision").sum() > 100
    opts = dict(step_m=0.1, dp_step_m=0.001, step_deg=20, jobs=1)
    a = translational(robot_paper, TranslationalOptions(refine=True, **opts), checker=checker)
    b = translational(robot_paper, TranslationalOptions(refine=False, **opts), checker=checker)
    np.testing.assert_array_equal(a.last, b.last)
    np.testing.assert_array_equal(a.stopped_by, b.stopped_by)
    assert a.pairs == b.pairs and a.anomalies == 0 and (a.stopped_by == "collision").sum() > 0


def test_refined_march_equals_plain_march_with_narrow_type_I_slits(robot_paper, checker, kin_checker):
    """>= 500 rays: S_1 passes leg 1's first axis at 19.0..19.999 mm (type I slits 1.3..12.5 mm
    wide, narrower than the refined march's jumps), plus translational rays of coarse layers:
    the refined march returns the plain march's last step on every ray."""
    g = robot_paper.geometry
    F, e1 = g.F[0], g.e1[0]
    n_perp = np.cross(e1, np.cross(np.array([0.0, 0.0, 1.0]), e1))
    n_perp /= np.linalg.norm(n_perp)
    u = np.cross(e1, n_perp)
    w1 = g.d[0] + g.l4 * np.array([np.cos(g.phi[0] + BETA97[0]), np.sin(g.phi[0] + BETA97[0]), 0.0])
    rng = np.random.default_rng(7)
    n_slit = 400
    lam = rng.uniform(0.15, 0.35, n_slit)
    delta = np.concatenate([np.linspace(0.019, 0.019999, n_slit // 2), rng.uniform(0.0195, 0.02, n_slit - n_slit // 2)])
    sgn = np.where(rng.random(n_slit) < 0.5, 1.0, -1.0)
    s0 = rng.uniform(0.02, 0.08, n_slit)
    Xc = F + lam[:, None] * e1 + delta[:, None] * n_perp
    step = 0.001
    n_steps = 150

    def pose(rays, k):
        S = Xc[rays] + ((k * step - s0[rays]) * sgn[rays])[:, None] * u
        return S - w1, np.broadcast_to(np.eye(3), (rays.size, 3, 3))

    rates = M.RayRates(np.ones((n_slit, 3)), np.ones(n_slit), np.full(n_slit, abs(u[2])), np.zeros(n_slit))
    plain = M.march(kin_checker, pose, BETA97, n_slit, n_steps, step, rates, refine=False)
    fine = M.march(kin_checker, pose, BETA97, n_slit, n_steps, step, rates, refine=True)
    np.testing.assert_array_equal(plain.last, fine.last)
    np.testing.assert_array_equal(plain.stopped_by, fine.stopped_by)
    assert fine.anomalies == 0
    slits = (plain.stopped_by == "type_I") & (plain.last >= 0)
    assert slits.sum() >= 100, "too few rays stopped inside by a type I slit"
    # ordinary rays of coarse layers, kinematic limits and collisions
    opts = dict(step_m=0.1, dp_step_m=0.002, step_deg=30, jobs=1)
    a = translational(robot_paper, TranslationalOptions(refine=True, **opts), checker=checker)
    b = translational(robot_paper, TranslationalOptions(refine=False, **opts), checker=checker)
    np.testing.assert_array_equal(a.last, b.last)
    assert a.anomalies == 0 and n_slit + 2 * a.last.size >= 500  # slit rays + the two grids
    a = translational(robot_paper, TranslationalOptions(refine=True, ignore_collisions=True, **opts), checker=kin_checker)
    b = translational(robot_paper, TranslationalOptions(refine=False, ignore_collisions=True, **opts), checker=kin_checker)
    np.testing.assert_array_equal(a.last, b.last)
    assert a.evaluations < b.evaluations / 3


def test_refined_orientational_march_equals_plain(robot_paper, kin_checker):
    opts = dict(step_deg=12.0, jobs=1, ignore_collisions=True)
    a = orientational(robot_paper, OrientationalOptions(refine=True, **opts), checker=kin_checker)
    b = orientational(robot_paper, OrientationalOptions(refine=False, **opts), checker=kin_checker)
    np.testing.assert_array_equal(a.last, b.last)
    assert a.anomalies == 0


def test_workspaces_keep_the_120_degree_symmetry_and_collisions_shrink_them(robot_paper, checker, kin_checker):
    opts = dict(step_m=0.04, dp_step_m=0.004, step_deg=10, jobs=1)
    col = translational(robot_paper, TranslationalOptions(**opts), checker=checker)
    free = translational(robot_paper, TranslationalOptions(ignore_collisions=True, **opts), checker=kin_checker)
    for r in (col, free):
        np.testing.assert_array_equal(r.last, np.roll(r.last, 12, axis=1))  # 120 deg = 12 steps of 10 deg
    assert free.h_max_m >= col.h_max_m
    n = min(len(col.h), len(free.h))
    assert np.all(col.last[:n] <= free.last[:n]) and np.any(col.last[:n] < free.last[:n])
    oo = dict(step_deg=10, jobs=1)
    oc = orientational(robot_paper, OrientationalOptions(**oo), checker=checker)
    of = orientational(robot_paper, OrientationalOptions(ignore_collisions=True, **oo), checker=kin_checker)
    for r in (oc, of):
        # Rz(120) Q Rz(-120) has azimuth phi + 120 deg and the same tilt and torsion
        assert np.mean(r.last == np.roll(r.last, 12, axis=1)) > 0.99
    assert np.all(oc.last <= of.last) and np.any(oc.last < of.last)
    s = oc.summary()
    assert s["torsion_span_rad"] <= of.summary()["torsion_span_rad"]


def test_summary_keys_and_cli(tmp_path, robot_paper):
    from sixplusthree.cli import main

    out = tmp_path / "t"
    assert main(["workspace", "translational", "--params", "paper_workspace", "--step-mm", "100", "--dp-step-mm", "20",
                 "--step-deg", "60", "--jobs", "1", "--out", str(out)]) == 0
    s = json.loads((out / "summary.json").read_text())
    for k in ("h_max_m", "volume_m3", "layers", "resolution", "collision_model", "ignore_collisions"):
        assert k in s
    assert set(s["layers"][0]) >= {"h_m", "area_m2", "convex", "stopped_by"}
    assert (out / "report.md").read_text().startswith("## ") and (out / "fig3_layers.png").exists() and (out / "rays.csv").exists()
    out = tmp_path / "o"
    assert main(["workspace", "orientational", "--params", "paper_workspace", "--step-deg", "30", "--jobs", "1",
                 "--ignore-collisions", "--out", str(out)]) == 0
    s = json.loads((out / "summary.json").read_text())
    for k in ("torsion_span_rad", "torsion_interval_rad", "zero_torsion_max_tilt_rad", "zero_torsion_min_tilt_rad",
              "tilt_by_azimuth", "stopped_by", "resolution", "collision_model", "ignore_collisions"):
        assert k in s
    bad = tmp_path / "bad"
    assert main(["workspace", "translational", "--step-mm", "0", "--out", str(bad)]) == 2
    assert main(["workspace", "orientational", "--step-deg", "0.01", "--out", str(bad)]) == 2
    assert not bad.exists()


def test_ik_and_fk_print_the_limits_block(capsys):
    from sixplusthree.cli import main

    assert main(["ik", "--params", "prototype", "--position-mm", "0", "0", "350", "--rpy-deg", "0", "0", "90"]) == 0
    out = capsys.readouterr().out
    assert "within limits   NO" in out and "OUTSIDE the limits" in out and "spherical_range" in out
    assert main(["ik", "--params", "prototype", "--position-mm", "0", "0", "350", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["within_limits"] is True and d["limits"]["collision"]["ok"]


def test_workspace_command_smoke(tmp_path):
    from .conftest import run_cli

    r = run_cli("workspace", "orientational", "--params", "paper_workspace", "--step-deg", "45", "--jobs", "1",
                "--ignore-collisions", "--out", str(tmp_path / "o"))
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "o" / "summary.json").exists()
    r = run_cli("workspace", "translational", "--dp-step-mm", "nan", "--out", str(tmp_path / "x"))
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and not (tmp_path / "x").exists()


def test_counterpart_orientational_workspace_stops_at_its_type_II_singularities(robot_paper):
    """The non-redundant reading (singularity.nonredundant) is singular at Q = I, so its
    zero-torsion section is empty and type II singularities stop most rays; the redundant robot
    at the same resolution reaches a large tilt at zero torsion."""
    from sixplusthree.singularity.nonredundant import platform_revolute_centres  # noqa: F401 (the reading used)
    from sixplusthree.workspace.orientational import OrientationalOptions, compute

    cp = compute(robot_paper, OrientationalOptions(step_deg=15, counterpart=True, jobs=1)).summary()
    red = compute(robot_paper, OrientationalOptions(step_deg=15, jobs=1)).summary()
    assert cp["zero_torsion_max_tilt_rad"] is None and cp["torsion_span_rad"] == 0.0
    assert cp["stopped_by"].get("type_II", 0) > sum(cp["stopped_by"].values()) / 2
    assert 0.0 < cp["max_tilt_any_rad"] < red["zero_torsion_max_tilt_rad"]
    assert "type_II" not in red["stopped_by"]


def test_workspace_beta_is_checked_like_every_command(tmp_path, capsys):
    """--beta-deg outside the set's limits is refused in one line before any work (one validation path)."""
    from sixplusthree.cli import main

    out = tmp_path / "o"
    assert main(["workspace", "orientational", "--beta-deg", "10", "10", "10", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "beta_1 = 10 deg is out of the range" in err[0] and not out.exists()


def test_refined_march_equals_plain_with_the_full_collision_model(robot_proto):
    """The prototype's full collision model (motors on links i1, counterweights and rods on
    links i2 and i6, base stand): their speed bounds and pieces keep the refined march exact."""
    ch = FeasibilityChecker(robot_proto, collision_model="full")
    for compute, options, kw in ((translational, TranslationalOptions, dict(step_m=0.1, dp_step_m=0.002, step_deg=20)),
                                 (orientational, OrientationalOptions, dict(step_deg=10.0))):
        a = compute(robot_proto, options(refine=True, jobs=1, collision_model="full", **kw), checker=ch)
        b = compute(robot_proto, options(refine=False, jobs=1, collision_model="full", **kw), checker=ch)
        np.testing.assert_array_equal(a.last, b.last)
        np.testing.assert_array_equal(a.stopped_by, b.stopped_by)
        assert a.pairs == b.pairs and a.anomalies == 0 and a.evaluations < b.evaluations
        assert (b.stopped_by == "collision").sum() > 20


def test_every_limit_has_one_colour_in_every_figure():
    """The limits that stop a ray keep one colour across the translational and orientational figures."""
    from sixplusthree.figures import LIMIT_COLOURS, limit_colour
    from sixplusthree.model.feasibility import LIMITS

    assert set(LIMITS) | {"type_II"} <= set(LIMITS_COLOURED := LIMIT_COLOURS)
    named = [limit_colour(n) for n in (*LIMITS, "type_II")]
    assert len(set(named)) == len(named)  # distinct
    assert limit_colour("not a limit") == "black" and LIMITS_COLOURED["max"] == LIMITS_COLOURED["range"]
