"""The rate bounds behind the refined march's collision-pair proofs, against the true
capsule distances sampled finely along translational and orientational rays.

The march skips a pair while its distance provably stays above the safety distance: the pair's
distance changes at most at the rate bound of :func:`sixplusthree.workspace.march.pair_rates`
(whole cylinders) or :func:`~sixplusthree.workspace.march._piece_rates` (pieces of links i3)
over a stretch c of the ray (the opposite sides of a parallelogram five-bar also at most arm x the
five-bar angle's rate: ``_translation_rates``). Here every pair of feasible start poses is followed at 40 points
inside c: d(s) >= d(0) - rate x s must hold for every pair, piece and sample (a rate that
forgets a motion, e.g. the platform's turn in the platform frame, breaks it on these rays).
"""

from __future__ import annotations

import numpy as np
import pytest

from sixplusthree.model.collision import segment_distance_T
from sixplusthree.model.feasibility import FeasibilityChecker
from sixplusthree.orientation import tilt_torsion_matrix
from sixplusthree.workspace import march as M

BETA97 = np.full(3, np.deg2rad(97.0))
SAMPLES = 40


@pytest.fixture(scope="module")
def checker(robot_paper):
    return FeasibilityChecker(robot_paper)


def _rays(kind: str, robot, n: int, seed: int):
    """(pose(s) -> (p, Q) for all rays at parameter s (n,), rates, grid step)."""
    rng = np.random.default_rng(seed)
    g = robot.geometry
    if kind == "translational":
        p0 = np.column_stack([rng.uniform(-0.15, 0.15, (n, 2)), rng.uniform(0.15, 0.5, n)])
        u = rng.normal(size=(n, 3))
        u[: n // 2, 2] = 0.0  # the study's horizontal rays, and some climbing ones
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        rates = M.RayRates(np.ones((n, 3)), np.ones(n), np.abs(u[:, 2]), np.zeros(n), u)  # u_S: direction-aware bounds
        return (lambda s: (p0 + s[:, None] * u, np.broadcast_to(np.eye(3), (n, 3, 3)))), rates, 0.001
    sig, phi, th0 = rng.uniform(-np.pi, np.pi, n), rng.uniform(0, 2 * np.pi, n), rng.uniform(0, 1.0, n)
    ang = g.phi + BETA97
    vS = np.linalg.norm(g.d + g.l4 * np.stack([np.cos(ang), np.sin(ang), np.zeros(3)], -1), axis=-1)
    rates = M.RayRates(np.tile(vS, (n, 1)), np.zeros(n), np.zeros(n), np.ones(n))
    pos = np.array([0.0, 0.0, 0.35])
    return (lambda s: (np.broadcast_to(pos, (n, 3)), tilt_torsion_matrix(phi, th0 + s, sig))), rates, np.deg2rad(1.0)


def _distances(checker, p, Q):
    """Feasibility with every pair evaluated (capsule bounds and axis segments of all)."""
    n = p.shape[0]
    return checker.check_poses(p, Q, np.broadcast_to(BETA97, (n, 3)), pairs=np.ones((n, checker.collisions.cyl.n_pairs), bool),
                               tight=10.0, all_limits=True)


def _capsules(checker, dist):
    """(n, P) capsule distance of every pair from the axis segments."""
    cyl = checker.collisions.cyl
    S, D = dist.start, dist.direction
    a, b = cyl.first, cyl.second
    return (segment_distance_T(S[:, a, :], D[:, a, :], S[:, b, :], D[:, b, :]) - (cyl.radius[a] + cyl.radius[b])[:, None]).T


@pytest.mark.parametrize("kind", ["translational", "orientational"])
@pytest.mark.parametrize("fraction", M.PROOF_LEVELS)
def test_pair_distances_change_no_faster_than_their_rate_bounds(robot_paper, checker, kind, fraction):
    n = 300
    pose, rates, step = _rays(kind, robot_paper, n, seed=3)
    res0 = _distances(checker, *pose(np.zeros(n)))
    ok = np.nonzero(res0.ok)[0]
    assert ok.size > 60, "too few feasible start poses"
    sub = M._subset(res0, res0.ok)  # distances of every row: all_limits
    r_ok = rates.take(ok)
    s1 = M._kinematic_stretch(checker, sub, r_ok)
    c = s1 * fraction
    frames = M.PairFrames.of(checker)
    P = checker.collisions.cyl.n_pairs
    rows, cols = np.repeat(np.arange(ok.size), P), np.tile(np.arange(P), ok.size)
    *w, turn = M._link_rates(checker, sub, r_ok, c, step, psi=True)  # turn: the five-bar angle's rate
    assert np.all(turn <= w[1] + w[2])
    rate = M.pair_rates(frames, M.speed_tables(checker, r_ok, *w), rows, cols, turn).reshape(ok.size, P)
    translating = M._translation_rates(frames, turn, rows, cols).reshape(ok.size, P)
    assert frames.translates.sum() == 6 and np.all(np.isfinite(translating[:, frames.translates]))
    pieces = np.nonzero(frames.cut_link3)[0]
    prow, pcol = np.repeat(np.arange(ok.size), pieces.size), np.tile(pieces, ok.size)
    piece_rate = M._piece_rates(frames, checker, M.speed_tables(checker, r_ok, *w, pieces=True), prow, pcol, turn)

    d0 = sub.distances
    cut = np.where(frames.cut_first[pcol], frames.first[pcol], frames.second[pcol])
    other = np.where(frames.cut_first[pcol], frames.second[pcol], frames.first[pcol])
    margin = checker.limits.safety_distance + M.GJK_BAND

    def piece_distances(dist):
        return M._piece_slack(checker, dist, prow, cut, other) + margin  # (N_PIECES, E)

    cap0, pd0 = _capsules(checker, d0), piece_distances(d0)
    worst, worst_piece, worst_translation, checked = 0.0, 0.0, 0.0, 0  # largest closing distance / its bound
    alive = np.ones(ok.size, dtype=bool)
    for j in range(1, SAMPLES + 1):
        s = c * j / SAMPLES
        full = np.zeros(n)
        full[ok] = s
        res = _distances(checker, *pose(full))
        # the rate bounds need the limits of the kinematic stretch s1 along the path: they hold
        # there by construction (not the spherical range or collisions); beyond s1 (the longest
        # rung) the march uses them only at grid points reached through feasible ones, so a ray
        # is followed while they hold
        kin_fail = np.isin(res.failed[ok], ("ik", "platform_z", "type_I", "s2_s7_angle"))
        if fraction <= 1.0:
            assert not kin_fail.any()
        alive &= ~kin_fail
        dj = res.distances.rows(ok)
        d = _capsules(checker, dj)
        # closing speed over the bound (1e-12 m: rounding of the distance at rest)
        bound = rate * s[:, None]
        assert np.all((cap0 - d <= bound + 1e-12)[alive])
        moving = (bound > 1e-6) & alive[:, None]
        worst = max(worst, float(((cap0 - d)[moving] / bound[moving]).max(initial=0.0)))
        # the parallelogram sides alone: their distance follows the translation bound
        tb = translating[:, frames.translates] * s[:, None]
        closing = (cap0 - d)[:, frames.translates]
        assert np.all((np.abs(closing) <= tb + 1e-12)[alive])
        sel = (tb > 1e-6) & alive[:, None]
        worst_translation = max(worst_translation, float((np.abs(closing)[sel] / tb[sel]).max(initial=0.0)))
        pd = piece_distances(dj)
        bound = piece_rate * s[prow]
        assert np.all((pd0 - pd <= bound + 1e-12)[:, alive[prow]])
        moving = (bound > 1e-6) & alive[prow][None, :]
        worst_piece = max(worst_piece, float(((pd0 - pd)[moving] / bound[moving]).max(initial=0.0)))
        checked += int(alive.sum())
    assert checked == ok.size * SAMPLES if fraction <= 1.0 else checked > 0.3 * ok.size * SAMPLES
    # no pair or piece closed faster than its bound (asserted above); nor are the bounds vacuous
    # (the longest rung's rates are looser by construction: over 4 s1 the leg angles' ranges widen)
    floor = 0.05 if fraction <= 1.0 else 0.01
    assert worst > floor and worst_piece > floor and worst_translation > floor, (worst, worst_piece, worst_translation)


@pytest.mark.skipif(not M.capsules.HAVE_NUMBA, reason="numba not installed: the numpy route is the only one")
@pytest.mark.parametrize("kind", ["translational", "orientational"])
def test_compiled_pair_proofs_equal_the_numpy_ones_and_keep_the_rays(robot_paper, monkeypatch, kind):
    """The compiled per-entry pair proofs (``capsules.pair_clearance_entries``) equal the numpy
    route of :func:`~sixplusthree.workspace.march.pair_clearance` on every entry of a coarse
    study (to 1e-12 relative), so does the compiled kinematic bound of ``safe_distance``, and the
    study marched with the numpy routes gives the same rays (last step, stopping limit, colliding
    pairs) as with the compiled ones."""
    from sixplusthree.workspace.orientational import OrientationalOptions
    from sixplusthree.workspace.orientational import compute as orientational
    from sixplusthree.workspace.translational import TranslationalOptions
    from sixplusthree.workspace.translational import compute as translational

    def study():
        if kind == "translational":
            return translational(robot_paper, TranslationalOptions(step_m=0.02, step_deg=20.0, jobs=1))
        return orientational(robot_paper, OrientationalOptions(step_deg=10.0, jobs=1))

    fast = study()
    original = M.pair_clearance
    seen = {"entries": 0}

    def numpy_checked(*args, **kw):
        ref = original(*args, **kw, compiled=False)
        got = original(*args, **kw, compiled=True)
        np.testing.assert_allclose(got, ref, rtol=1e-12, atol=0)
        seen["entries"] += ref.size
        return ref

    monkeypatch.setattr(M, "pair_clearance", numpy_checked)
    original_safe = M.safe_distance

    def safe_checked(*args, **kw):
        ref = original_safe(*args, **kw, compiled=False)
        np.testing.assert_allclose(original_safe(*args, **kw, compiled=True), ref, rtol=1e-12, atol=0)
        seen["safe"] = seen.get("safe", 0) + ref.size
        return ref

    monkeypatch.setattr(M, "safe_distance", safe_checked)
    ref = study()
    assert seen["entries"] > 10_000 and seen["safe"] > 1_000
    assert np.array_equal(fast.last, ref.last) and list(fast.stopped_by.ravel()) == list(ref.stopped_by.ravel())
    assert fast.pairs == ref.pairs
    assert "collision" in set(ref.stopped_by.ravel())


@pytest.mark.parametrize("kind", ["translational", "orientational"])
def test_static_ball_proofs_hold_along_the_rays(robot_paper, checker, kind):
    """Pairs proven clear by the anchor balls alone (``static_clearance``: fixed balls apart, or
    a fixed ball and the platform's while its centre keeps away along the ray) have capsule
    distances above the safety distance at every sampled grid point of their proof, whatever
    the other limits do there (the balls hold for any joint angles)."""
    n, n_steps = 200, 400
    pose, rates, step = _rays(kind, robot_paper, n, seed=5)
    clear = M.static_clearance(checker, pose(np.zeros(n))[0], rates, n_steps, step)
    proven_always = np.all(clear > n_steps, axis=0)
    assert proven_always.sum() >= 10, "no pair of fixed balls proven apart"
    margin = checker.limits.safety_distance + M.GJK_BAND
    partial = (clear >= 0) & (clear <= n_steps)
    assert kind == "orientational" or partial.sum() > 100, "no proof that ends along a ray"
    checked, closest = 0, np.inf
    for k in range(0, n_steps + 1, 8):
        d = _capsules(checker, _distances(checker, *pose(np.full(n, k * step))).distances)  # (n, P)
        inside = clear >= k
        assert np.all(d[inside] > margin), k
        checked += int(inside.sum())
        closest = min(closest, float(d[inside & ~proven_always[None, :]].min(initial=np.inf)))
    assert checked > 1000 and closest < (0.1 if kind == "translational" else 0.5), (checked, closest)


@pytest.mark.skipif(not M.capsules.HAVE_NUMBA, reason="numba not installed: the numpy route is the only one")
def test_compiled_proof_store_equals_the_numpy_one(checker, monkeypatch):
    """The proof store's compiled update and look-up (``capsules.raise_clear``,
    ``capsules.clear_steps``) give the store and the jumps of the numpy route, on random
    stretches (some beyond the ray, some shorter than the proofs already held)."""
    n_rays, n_steps, step = 50, 300, 0.001

    def run(numba_on: bool):
        monkeypatch.setattr(M.capsules, "HAVE_NUMBA", numba_on)
        proofs = M._PairProofs.start(checker, n_rays, n_steps, step)
        rng_ = np.random.default_rng(11)
        P = proofs.clear.shape[1]
        proofs.clear[::2] = rng_.integers(n_steps // 2, n_steps + 2, proofs.clear[::2].shape)  # rays far from any pair
        jumps = []
        for _ in range(20):
            rays = np.sort(rng_.choice(n_rays, 30, replace=False))
            k = rng_.integers(0, n_steps, rays.size)
            jumps.append(proofs.clear_steps(rays, k))
            e = rng_.integers(0, rays.size, 400)
            rr, ec = rays[e], rng_.integers(0, P, e.size)
            keep = np.unique(rr * P + ec, return_index=True)[1]  # one entry per (ray, pair), as the march
            rr, ec, kk = rr[keep], ec[keep], k[e][keep]
            st = rng_.exponential(0.02, rr.size) * rng_.choice([1.0, 100.0], rr.size)
            if numba_on:
                M.capsules.raise_clear(proofs.clear, rr, ec, kk, st, step, n_steps + 1.0)
            else:
                add = np.floor(np.minimum(st / step, n_steps + 1.0) * (1.0 - 1e-12)).astype(np.int64)
                proofs.clear[rr, ec] = np.maximum(proofs.clear[rr, ec], kk + add)
        return proofs.clear, jumps

    fast, jf = run(True)
    ref, jr = run(False)
    assert np.array_equal(fast, ref) and (ref > n_steps).any() and (ref >= 0).mean() > 0.2
    assert all(np.array_equal(a, b) for a, b in zip(jf, jr)) and any(j.max() > 0 for j in jr)
