"""Set one and the design condition (35), by computation."""

from __future__ import annotations

import dataclasses
import math
from types import SimpleNamespace

import numpy as np
import pytest

from sixplusthree.geometry import RobotGeometry
from sixplusthree.parameters import load_parameters
from sixplusthree.singularity.measures import set_one_from_beta
from sixplusthree.singularity.set_one import (
    collinear_betas,
    design_condition,
    half_width,
    line_free_radius,
    line_free_radius_bisection,
    line_meets_all_discs,
)


def geometry(name, **lengths):
    g = load_parameters(name).geometry
    return RobotGeometry.from_parameters(SimpleNamespace(geometry=dataclasses.replace(g, **lengths)))


@pytest.mark.parametrize("name", ["prototype", "paper_workspace"])
def test_design_condition_both_sets(name):
    geom = geometry(name)
    res = design_condition(geom)
    # the computed bound reproduces the paper's closed form 3/4 R_p for the equilateral platform
    assert res["l4_bound_m"] == pytest.approx(0.75 * geom.R_p, rel=1e-12)
    assert res["l4_bound_bisection_m"] == pytest.approx(res["l4_bound_m"], abs=1e-10)
    assert res["satisfied"] is True and res["margin_m"] > 0.04
    # the critical line is parallel to a side (normal along a leg azimuth, mod 60 deg)
    psi = math.degrees(res["critical_line_normal_rad"])
    assert min(abs(psi % 60.0), 60.0 - psi % 60.0) < 1e-6


def test_irregular_triangle_bound_is_half_the_smallest_height():
    d = np.array([[0.0, 0.0], [1.0, 0.0], [0.2, 0.7]])
    u, v = d[1] - d[0], d[2] - d[0]
    area = 0.5 * abs(u[0] * v[1] - u[1] * v[0])
    sides = [np.linalg.norm(d[(i + 1) % 3] - d[i]) for i in range(3)]
    expected = min(2 * area / s for s in sides) / 2
    assert line_free_radius(d).radius == pytest.approx(expected, rel=1e-12)
    assert line_free_radius_bisection(d) == pytest.approx(expected, abs=1e-10)


def test_feasibility_is_monotone_and_brackets_the_bound():
    d = geometry("prototype").d[:, :2]
    b = line_free_radius(d).radius
    assert not line_meets_all_discs(d, b * (1 - 1e-6))
    assert line_meets_all_discs(d, b * (1 + 1e-6))
    radii = np.linspace(0.0, 2 * b, 41)
    flags = [line_meets_all_discs(d, r) for r in radii]
    assert flags == sorted(flags)  # False ... False True ... True


def test_half_width_scan_agrees_with_random_lines():
    """No random line is within the bound of all three centres (brute force in line space)."""
    d = geometry("prototype").d[:, :2]
    b = line_free_radius(d).radius
    rng = np.random.default_rng(5)
    psi = rng.uniform(0, math.pi, 20000)
    nu = np.stack([np.cos(psi), np.sin(psi)], -1)
    c = rng.uniform(-0.15, 0.15, 20000)
    dist = np.abs(nu @ d.T - c[:, None]).max(axis=1)
    assert dist.min() >= b - 1e-12
    assert np.all(half_width(d, psi) >= b - 1e-12)


def test_above_the_bound_collinear_S_exist_below_they_do_not():
    base = geometry("prototype")
    bound = line_free_radius(base.d[:, :2]).radius
    above = geometry("prototype", l4=bound * 1.02)
    beta = collinear_betas(above)
    assert beta is not None
    assert set_one_from_beta(beta, above.R_p, above.l4) < 1e-12
    for choice in [(1, 0, 1), (1, 1, 1)]:
        b2 = collinear_betas(above, choice=choice)
        assert set_one_from_beta(b2, above.R_p, above.l4) < 1e-12
    below = geometry("prototype", l4=bound * 0.98)
    assert collinear_betas(below) is None
    rng = np.random.default_rng(2)
    betas = rng.uniform(-math.pi, math.pi, (200000, 3))
    assert set_one_from_beta(betas, below.R_p, below.l4).min() > 1e-4
    # the paper's l4 = 50 mm is far from the bound
    assert set_one_from_beta(betas, base.R_p, base.l4).min() > 0.05
