"""Ray marches of the workspace studies (Section VII): the last feasible step before the first failure.

A *ray* is a one-parameter family of poses (p(s), Q(s)) at fixed beta, sampled on the grid
s = k * step, k = 0 .. n_steps. Its result is the largest k such that every grid point 0..k is
feasible (``-1`` when k = 0 already fails), and the limit that failed at k + 1.

The plain march evaluates every grid point. The refined march (``refine=True``) returns exactly
the same k while evaluating far fewer points: at a feasible point it computes a distance s_safe
along the ray over which no limit can fail, from each limit's margin and a bound of its rate
along the ray, and jumps over the grid points inside. The bounds (per unit of s, with v_S the
speed bound of S_i, v_p of the platform centre, Omega of the platform's angular velocity):

* |S_i - axis_i| (type I) and rho_i = |S_i - F_i| (the s2-s7 angle, see
  :mod:`sixplusthree.model.feasibility`) are 1-Lipschitz in S_i: rate <= v_S; z rate <= v_p;
* over a stretch of length s, a_i >= a_i - v_S s and rho_i stays in [rho - v_S s, rho + v_S s],
  which bounds sin(psi_i) from below; then the plane of the five-bar turns at <= w1 = v_S / a_i,
  link i2 in the plane at <= w2 = v_S / (l2 sin psi), link i3 at <= w3 = v_S / (l3 sin psi)
  (planar 2R inverse), and with a parallelogram five-bar links i6, i5 turn as links i3, i2.
  The plane's turn (about e_i1, an axis in the plane) and a link's turn in the plane (about
  the plane's normal) are orthogonal, and they share S_i's velocity (its azimuthal part turns
  the plane, its in-plane part the links), so link i3 turns at most at max(w1, w3), link i2
  at max(w1, w2);
* the spherical-joint angle changes at <= (rate of link i3's direction) + Omega;
* every point of a cylinder axis moves at <= v_anchor + omega_body x (its distance to the body's
  anchor) (:class:`sixplusthree.workspace.speed_bounds.AnchorBounds`: links i2, i6 turn about F_i,
  link i3 moves with S_i, link i5 hangs at H_i on link i6, the platform side moves with p and
  Omega), and a pair's distance changes at most at the two points' relative speed, bounded in
  the frame that suits the pair (:func:`speed_tables`: the world, the platform, or the leg's
  plane); the pair's slack uses its lower bound (capsules), or Coal's distance minus the GJK
  band. Links i3 are also cut into pieces, each with its own slack and reach.

Beyond the stretch s1 over which the kinematic margins prove the limits, the rate bounds still
hold at the grid points the march has found feasible, up to half a step between them
(:func:`_link_rates`), which is where a pair's proof is used: a pair's verdict only matters at
a grid point reached through feasible ones.

Where a margin is small the refined march steps one grid point at a time. With collisions it
also proves collision pairs one by one (:class:`_PairProofs`): a pair evaluated at a feasible
grid point stays clear over its slack / its rate bound, tried on a ladder of stretches
(``PROOF_LEVELS`` x s1: short stretches have tight rates, long ones reach farther for pairs far
from the margin); on translational rays the ranges of rho_i and a_i over a stretch come from
S_i's known velocity (:func:`_link_rates`); until that proof runs out the pair is not evaluated
again on that ray. Pairs whose anchor balls (:class:`~.speed_bounds.AnchorBalls`) keep apart
are proven before the march starts (:func:`static_clearance`). A step evaluates the kinematic limits first, then only the
pairs whose proofs end before the jump the kinematic margins allow, so the verdicts are those
of evaluating every pair. Both marches are vectorised over the rays; tested equal to the
plain march, and the bounds against sampled distances (``tests/test_march_bounds.py``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import partial

import numpy as np

from ..model import capsules
from ..model.collision import GJK_BAND, segment_distance_T
from ..model.feasibility import FeasibilityChecker, FeasibilityResult
from .speed_bounds import BODY_KINDS, N_PIECES, checker_anchors, checker_balls

COOLDOWN = 4
#: pair proofs: a ladder of stretches c_j = PROOF_LEVELS[j] x s1 (s1 the kinematic stretch):
#: over each c_j the tight rates with the cut pieces, then for the pairs proven over all of
#: c_j the whole cylinders over c_(j+1) (``pair_clearance``); the best proof of the ladder
#: counts. Chosen on slabs of the paper-resolution translational workspace (fewest evaluations
#: x cost: (0.25, 1) 44,064 poses on five layers, (0.25, 0.5, 1) 37,566, one more rung 37,092)
PROOF_LEVELS = (0.25, 0.5, 1.0, 4.0)
#: the jump a step's renewals aim at, as a fraction of s1: a longer one saves poses but renews
#: more pairs per pose (five paper-resolution layers: 0.25 47,043 poses and 1.59 M pair
#: evaluations, 0.5 36,327 and 1.89 M, 1.0 32,619 and 2.11 M; seven torsions x 360 azimuths:
#: 44,902 / 1.30 M, 43,494 / 1.78 M, 43,494 / 2.09 M)
JUMP_FRACTION = 0.5
#: rays marched together by one worker: their (rays x pairs) arrays stay small enough for the
#: CPU caches (2000 rays: 8 % faster than 4000 at paper resolution, 360-ray layers and torsions)
RAYS_PER_CHUNK = 2000
#: bisection steps towards the longest stretch the kinematic bounds prove (``safe_distance``)
SAFE_BISECTIONS = 8
PoseFunction = Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]


@dataclass(frozen=True)
class RayRates:
    """Speed bounds per unit of the ray parameter, per ray: v_S (R, 3) m, v_p (R,) m,
    v_z (R,) m, omega (R,) rad; ``u_S`` (R, 3) m: where every S_i moves with one constant
    velocity along the ray (a translation at fixed Q and beta), that velocity (the bounds then
    use its direction relative to each leg: :func:`_link_rates`), else None."""

    v_S: np.ndarray
    v_p: np.ndarray
    v_z: np.ndarray
    omega: np.ndarray
    u_S: np.ndarray | None = None

    def take(self, idx: np.ndarray) -> RayRates:
        """The rows ``idx`` of these rates."""
        return RayRates(self.v_S[idx], self.v_p[idx], self.v_z[idx], self.omega[idx], None if self.u_S is None else self.u_S[idx])


@dataclass
class MarchResult:
    """The result of one batch of ray marches: per ray the last feasible step index (-1: the first pose fails), the
    limit and colliding pairs that stopped it, and the counts of evaluations and anomalies (steps where the
    proof and the check disagree)."""
    last: np.ndarray  # (R,) int, last feasible grid index (-1: the start fails)
    stopped_by: np.ndarray  # (R,) str, limit that failed at last + 1 ("max": reached n_steps)
    pairs: list  # per ray: colliding link pairs at last + 1 (collision stops)
    evaluations: int  # poses evaluated
    anomalies: int  # proven-feasible points that failed (0 unless a bound is wrong)


def _kinematic_stretch(checker: FeasibilityChecker, res: FeasibilityResult, rates: RayRates) -> np.ndarray:
    """(M,) stretch s1 over which type I, the s2-s7 angle (as rho) and platform z cannot fail:
    each is 1-Lipschitz in S_i (or p) with the rates of :class:`RayRates`. Over it the leg
    angle bounds of :func:`_link_rates` hold."""
    legs = res.legs
    lim = checker.limits
    vS = np.maximum(rates.v_S, 1e-12)
    rho_lo, rho_hi = checker.rho_limits
    a = legs.axis_distance
    rho = legs.rho
    s1 = np.minimum.reduce([(a - lim.min_S_to_axis1) / vS, (rho - rho_lo) / vS, (rho_hi - rho) / vS]).min(axis=1)
    zm = res.margins["platform_z"]
    s1 = np.minimum(s1, np.where(rates.v_z > 0, zm / np.maximum(rates.v_z, 1e-300), np.inf))
    return np.maximum(s1, 0.0)


def _link_rates(checker: FeasibilityChecker, res: FeasibilityResult, rates: RayRates, s: np.ndarray, step: float = 0.0,
                psi: bool = False):
    """Angular rate bounds (each (M, 3); (L, M, 3) for stretches s (L, M)) valid over a stretch
    s (M,), (w1, w2, w3, o2, o3): the
    five-bar plane's turn about e_i1 (w1), link i2's and link i3's turns in the plane (w2, w3),
    and the whole angular speeds of links i2 and i3 (o2, o3; links i5 and i6 turn as i2 and i3).

    Generic (module docstring): a_i and rho_i stay within a_i - v_S s and rho_i +- v_S s,
    clipped to their limits, which bounds sin(psi_i) from below; w1 = v_S / a_lb, w2 = v_S /
    (l2 sin psi), w3 = v_S / (l3 sin psi); the plane's turn and the in-plane turn are
    orthogonal and share S_i's speed, so o = max(w1, w_link).

    With ``rates.u_S`` (S_i's constant velocity u): the plane turns at |u . n| / a (n its
    normal) and link i3 at |u . d2| / (l3 sin psi) in it (d2 link i2's direction; link i2 at
    |u . d3| / (l2 sin psi)), and over the stretch n and d2 turn at most at w1 and o2, so
    |u . n| <= |u . n(0)| + |u| w1 s and so on; then o <= sqrt(plane^2 + in-plane^2) too.

    Up to the kinematic stretch s1 the limits hold everywhere; beyond it they hold at the
    grid points the march has found feasible, so there the clip is widened by v_S x step / 2
    (every point of the path is within half a step of such a grid point). ``step`` = 0: the
    stretch must not exceed s1.

    ``psi`` (the pair proofs): with ``rates.u_S``, first the ranges of rho_i and a_i over the
    stretch from their rates along u (rho' = u . w, w the unit vector F_i -> S_i; a' = u . r,
    r the unit vector from the axis e_i1 to S_i; each turns at most at v_S over its length's
    lower bound, so |rho(s) - rho(0)| <= |u . w(0)| s + |u| v_S s^2 / (2 rho_lb), the same for
    a), narrower than +- v_S s where u runs across them; and (M, 3) a bound of the rate of each
    five-bar angle psi_i (appended): from
    rho^2 = l2^2 + l3^2 - 2 l2 l3 cos(psi), |psi'| = rho |rho'| / (l2 l3 sin psi), with rho at
    most its upper clip, |rho'| <= v_S, and never more than w2 + w3; with ``rates.u_S``, rho' =
    u . w (w the unit vector F_i -> S_i, which turns at most at v_S / rho), so |rho'| <=
    |u . w(0)| + |u| v_S s / rho_lb."""
    legs = res.legs
    lim = checker.limits
    vS = np.maximum(rates.v_S, 1e-12)
    rho_lo, rho_hi = checker.rho_limits
    half = vS * (0.5 * step)
    l2, l3 = checker.leg_lengths("l2", "l3")  # per leg (3,): the calibrated lengths where given
    l2l3 = 2 * l2 * l3
    s = s[..., None]
    a_lb = np.maximum(np.maximum(legs.axis_distance - vS * s, lim.min_S_to_axis1 - half), 1e-300)
    r1 = np.clip(legs.rho - vS * s, rho_lo - half, rho_hi + half)
    r2 = np.clip(legs.rho + vS * s, rho_lo - half, rho_hi + half)
    directional = psi and rates.u_S is not None and legs.link2 is not None
    if directional:
        # rho' = u . w and a' = u . r (w: unit F_i -> S_i, r: unit from the axis e_i1 to S_i, in
        # the plane), each unit vector turning at most at v_S / (its length's lower bound), so
        # |rho(s) - rho(0)| <= |u . w(0)| s + |u| v_S s^2 / (2 rho_lb), the same for a
        u = rates.u_S[:, None, :]
        un = np.sqrt((rates.u_S * rates.u_S).sum(-1))[:, None]
        wvec = l2[:, None] * legs.link2 + l3[:, None] * legs.link3  # S_i - F_i
        e1 = np.asarray(checker.geometry.e1, dtype=float)
        rvec = wvec - (wvec * e1).sum(-1)[..., None] * e1
        wdir = wvec / np.maximum(legs.rho, 1e-300)[..., None]
        rdir = rvec / np.maximum(legs.axis_distance, 1e-300)[..., None]
        drho = np.minimum(vS * s, np.abs((u * wdir).sum(-1)) * s + un * vS * s * s / (2.0 * np.maximum(r1, 1e-300)))
        da = np.minimum(vS * s, np.abs((u * rdir).sum(-1)) * s + un * vS * s * s / (2.0 * a_lb))
        a_lb = np.maximum(np.maximum(legs.axis_distance - da, lim.min_S_to_axis1 - half), 1e-300)
        r1 = np.clip(legs.rho - drho, rho_lo - half, rho_hi + half)
        r2 = np.clip(legs.rho + drho, rho_lo - half, rho_hi + half)
    c1 = np.clip((l2**2 + l3**2 - r1**2) / l2l3, -1, 1)
    c2 = np.clip((l2**2 + l3**2 - r2**2) / l2l3, -1, 1)
    sin_lb = np.minimum(np.sqrt(1 - c1**2), np.sqrt(1 - c2**2))
    with np.errstate(divide="ignore"):  # a stretched or folded leg: no bound (inf)
        w1, w2, w3 = vS / a_lb, vS / (l2 * sin_lb), vS / (l3 * sin_lb)
    o2, o3 = np.maximum(w1, w2), np.maximum(w1, w3)
    if rates.u_S is not None and legs.normal is not None:
        u = rates.u_S[:, None, :]
        grow = vS * s
        with np.errstate(divide="ignore", over="ignore"):  # a_lb at its 1e-300 floor: no bound (inf)
            p1 = np.minimum(w1, (np.abs((u * legs.normal).sum(-1)) + grow * w1) / a_lb)
            p3 = np.minimum(w3, (np.abs((u * legs.link2).sum(-1)) + grow * o2) / (l3 * sin_lb))
            p2 = np.minimum(w2, (np.abs((u * legs.link3).sum(-1)) + grow * o3) / (l2 * sin_lb))
        o2, o3 = np.minimum(o2, np.hypot(p1, p2)), np.minimum(o3, np.hypot(p1, p3))
        w1, w2, w3 = p1, p2, p3
    if not psi:
        return w1, w2, w3, o2, o3
    rho_rate = vS
    if directional:
        rho_rate = np.minimum(vS, np.abs((u * wdir).sum(-1)) + un * vS * s / np.maximum(r1, 1e-300))
    dpsi = np.minimum(w2 + w3, r2 * rho_rate / np.maximum(l2 * l3 * sin_lb, 1e-300))  # 0 / 0 would be NaN
    return w1, w2, w3, o2, o3, dpsi


FRAMES = ("world", "platform", "leg")
_FIXED = len(BODY_KINDS)  # table index of the bodies fixed to the base (kind -1)


@dataclass(frozen=True)
class PairFrames:
    """Static data of the collision pairs for their rate bounds: the two cylinders, whether
    the ``platform`` frame applies (both bodies are links i3 or the platform side) and the
    ``leg`` frame (both on the same leg) (:func:`speed_tables`), and which cylinder is cut into
    pieces (``cut_first``: the one with the larger reach; the platform side never)."""

    first: np.ndarray
    second: np.ndarray
    platform: np.ndarray
    same_leg: np.ndarray
    cut_first: np.ndarray
    primary: np.ndarray  # index into FRAMES: leg for the same leg, else world
    cut_link3: np.ndarray  # the cut cylinder is a link i3 (the only pieces worth their cost)
    #: pairs of opposite sides of a leg's parallelogram five-bar (links i2 and i5, links i6 and
    #: i3): one side translates relative to the other, every point at ``arm`` (m, |H_i - F_i|
    #: or l2) times the rate of the five-bar angle psi (:func:`pair_rates`); ``leg``: the pair's leg
    translates: np.ndarray
    arm: np.ndarray
    leg: np.ndarray

    @classmethod
    def of(cls, checker: FeasibilityChecker) -> PairFrames:
        """The frames of the pairs ``idx``."""
        an = checker_anchors(checker)
        cyl = checker.collisions.cyl
        a, b = cyl.first, cyl.second
        plat = BODY_KINDS.index("platform")
        rigid = np.isin(an.kind, (BODY_KINDS.index("link3"), plat))
        cut_first = ((an.reach[a] >= an.reach[b]) & (an.kind[a] != plat)) | (an.kind[b] == plat)
        same = (an.leg[a] == an.leg[b]) & (an.leg[a] >= 0)
        l3 = an.kind == BODY_KINDS.index("link3")
        leg = np.where(same, an.leg[a], 0)
        pair_kinds = [frozenset((an.kind[x], an.kind[y])) for x, y in zip(a, b)]
        k25 = frozenset((BODY_KINDS.index("link2"), BODY_KINDS.index("link5")))
        k63 = frozenset((BODY_KINDS.index("link6"), BODY_KINDS.index("link3")))
        par = np.asarray(checker.geometry.legs.parallelogram if checker.geometry.legs is not None else np.ones(3, bool))
        (l2,) = checker.leg_lengths("l2")
        is25 = np.array([k == k25 for k in pair_kinds], dtype=bool) & same
        is63 = np.array([k == k63 for k in pair_kinds], dtype=bool) & same
        translates = (is25 | is63) & par[leg]
        arm = np.where(is25, an.h_radius[leg], np.where(is63, l2[leg], 0.0))
        return cls(a, b, rigid[a] & rigid[b], same, cut_first, np.where(same, FRAMES.index("leg"), FRAMES.index("world")), np.where(cut_first, l3[a], l3[b]),
                   translates, np.where(translates, arm, 0.0), leg.astype(np.int64))


def speed_tables(checker: FeasibilityChecker, rates: RayRates, w1, w2, w3, o2, o3, pieces: bool = False):
    """Speed bounds of the axis points of every cylinder per frame, (3, M, G) in ``FRAMES``
    order, or with ``pieces`` its two parts A, B (each (3, M, G)): a point at distance r from
    its body's anchor (:class:`AnchorBounds`) moves at most at A + B r, with per body kind and
    leg:

    ``world``;
    ``platform``: relative to the platform (links i3 and the platform side only; inf for the
        others): along a ray beta is held, so S_i is fixed to the platform and the platform side
        is at rest, and link i3 turns at most at its world rate + Omega about S_i;
    ``leg``: relative to the leg's plane, which turns about e_i1 (the legs' links only): the
        turn w1 moves all of a leg rigidly and S_i moves in the plane at most at v_S (the plane
        follows S_i's azimuth), so the w1 terms drop.

    The distance of two points changes at most at their relative speed, the sum of their speeds
    in any one frame (:func:`pair_rates`; ``leg`` for two bodies of the same leg only)."""
    an = checker_anchors(checker)
    vS = np.maximum(rates.v_S, 1e-12)
    h = an.h_radius
    M = vS.shape[0]
    z = np.zeros((M, 3))
    inf = np.full((M, 3), np.inf)
    om = rates.omega[:, None] * np.ones(3)
    vp = rates.v_p[:, None] * np.ones(3)
    # kinds: link1, link2, link6, link3, link5, platform, fixed to the base; frames as FRAMES
    # o2, o3: the links' whole angular speeds (_link_rates), the in-plane parts w2, w3 alone
    # relative to the leg's plane
    A = np.stack([np.stack([z, z, z, vS, h * o3, vp, z], axis=1),
                  np.stack([inf, inf, inf, z, inf, z, inf], axis=1),
                  np.stack([z, z, z, vS, h * w3, inf, inf], axis=1)])
    B = np.stack([np.stack([w1, o2, o3, o3, o2, om, z], axis=1),
                  np.stack([z, z, z, o3 + om, z, z, z], axis=1),
                  np.stack([z, w2, w3, w3, w2, z, z], axis=1)])
    k = np.where(an.kind < 0, _FIXED, an.kind)
    i = np.where(an.leg < 0, 0, an.leg)
    Ag, Bg = A[:, :, k, i], B[:, :, k, i]  # (3, M, G)
    if pieces:
        return Ag, Bg
    return Ag + Bg * an.reach


def _best_frame(frames: PairFrames, rows: np.ndarray, cols: np.ndarray, M: int, G: int, rate_in) -> np.ndarray:
    """A pair's rate in the frame that bounds it best: ``rate_in(offset, entries)``, the rate
    of the ``entries`` in the frame whose tables start at flat ``offset`` (per entry), is taken
    in ``leg`` for two bodies of the same leg (never worse than ``world`` there), in the smaller
    of ``world`` and ``platform`` for links i3 and the platform side, else in ``world``. Entries
    run along the last axis of the rates."""
    rate = rate_in((frames.primary[cols] * M + rows) * G, slice(None))
    e = np.nonzero(frames.platform[cols])[0]
    if e.size:
        rate[..., e] = np.minimum(rate[..., e], rate_in((M + rows[e]) * G, e))
    return rate


def pair_rates(frames: PairFrames, speeds: np.ndarray, rows: np.ndarray, cols: np.ndarray, turn: np.ndarray | None = None) -> np.ndarray:
    """Bound of the rate of the distance of pair ``cols`` at rows ``rows`` (flat entries): the
    sum of the two cylinders' speeds (:func:`speed_tables`) in the frame that bounds it best
    (:func:`_best_frame`); with ``turn`` (M, 3) rad, a bound of the rate of each leg's five-bar
    angle psi (w2 + w3 of :func:`_link_rates`: the in-plane turns of links i2 and i3), also at
    most arm x turn for the opposite sides of a parallelogram (:func:`_translation_rates`)."""
    ga, gb = frames.first[cols], frames.second[cols]
    _, M, G = speeds.shape
    rate = _best_frame(frames, rows, cols, M, G, lambda f, e: np.take(speeds, f + ga[e]) + np.take(speeds, f + gb[e]))
    return rate if turn is None else np.minimum(rate, _translation_rates(frames, turn, rows, cols))


def _translation_rates(frames: PairFrames, turn: np.ndarray, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """(E,) rate bound of the pairs of opposite sides of a parallelogram five-bar (inf for the
    others): the side i5 (i3) keeps its orientation relative to the side i2 (i6), and its anchor
    H_i (E_i) turns about F_i at the rate of psi in that side's frame, so every point of it moves
    at arm x |psi'| relative to the other side, with |psi'| <= ``turn`` (M, 3) of the leg."""
    t = frames.translates[cols]
    with np.errstate(invalid="ignore"):  # arm 0 x turn inf where t is False
        return np.where(t, frames.arm[cols] * turn[rows, frames.leg[cols]], np.inf)


def _piece_rates(frames: PairFrames, checker: FeasibilityChecker, parts, rows: np.ndarray, cols: np.ndarray,
                 turn: np.ndarray | None = None) -> np.ndarray:
    """(N_PIECES, E) rate bounds of each piece of the cut cylinder of pair ``cols`` against
    the whole other one (:func:`pair_rates` with the pieces' reaches; ``parts`` = A, B of
    :func:`speed_tables`; ``turn`` as there)."""
    A, B = parts
    _, M, G = A.shape
    an = checker_anchors(checker)
    cut = frames.cut_first[cols]
    gc = np.where(cut, frames.first[cols], frames.second[cols])
    go = np.where(cut, frames.second[cols], frames.first[cols])
    reach = an.piece_reach[gc].T  # (N_PIECES, E)

    def rate_in(f, e):
        i, j = f + gc[e], f + go[e]
        return np.take(A, i) + np.take(B, i) * reach[:, e] + (np.take(A, j) + np.take(B, j) * an.reach[go[e]])

    rate = _best_frame(frames, rows, cols, M, G, rate_in)
    return rate if turn is None else np.minimum(rate, _translation_rates(frames, turn, rows, cols))


def pair_slack(checker: FeasibilityChecker, lower: np.ndarray, exact: np.ndarray) -> np.ndarray:
    """How far a pair's true distance may shrink (m) before Coal could call it closer than the
    safety distance: a lower bound of the true distance (the capsule bound ``lower``, or Coal's
    distance minus the GJK band where ``exact``) minus the safety distance and one more GJK
    band (Coal's error). Pairs not evaluated have lower = inf."""
    true_lb = np.where(exact, lower - GJK_BAND, lower)
    return true_lb - checker.limits.safety_distance - GJK_BAND


def _piece_slack(checker: FeasibilityChecker, dist, pos: np.ndarray, cut: np.ndarray, other: np.ndarray) -> np.ndarray:
    """(N_PIECES, E) slack (m) of each piece of cylinder ``cut`` against the whole cylinder
    ``other`` at distance rows ``pos``: the capsule distance of the piece (the axis cut at
    ``AnchorBounds.piece_cuts``) minus the radii, the safety distance and the GJK band."""
    cyl = checker.collisions.cyl
    S, D = dist.start, dist.direction
    sa, da = S[:, cut, pos], D[:, cut, pos]
    sb, db = S[:, other, pos], D[:, other, pos]
    radii = cyl.radius[cut] + cyl.radius[other]
    t = checker_anchors(checker).piece_cuts[cut]  # (E, N_PIECES + 1)
    out = np.empty((N_PIECES,) + pos.shape)
    for j in range(N_PIECES):
        out[j] = segment_distance_T(sa + t[:, j] * da, (t[:, j + 1] - t[:, j]) * da, sb, db) - radii
    return out - checker.limits.safety_distance - GJK_BAND


def pair_clearance(checker: FeasibilityChecker, frames: PairFrames, res: FeasibilityResult, rates: RayRates, rows: np.ndarray,
                   cols: np.ndarray, dist, pos: np.ndarray, step: float, need_rows: np.ndarray | None = None,
                   compiled: bool | None = None) -> np.ndarray:
    """Stretch (units of s) over which pair ``cols`` of feasible pose ``rows`` (flat entries;
    ``dist.rows(pos)`` are their distances) provably stays clear of the safety distance.

    For a stretch c the speed bounds of :func:`speed_tables` hold (:func:`_link_rates`), so the
    pair is clear over min(c, slack / rate(c)). On each rung of the ladder c_j = PROOF_LEVELS[j]
    x s1 (s1 the kinematic stretch; short stretches have tight rates): where the whole pair
    proves less than ``need_rows`` (units of s, per row; default c_j), the cylinder with the larger reach is
    cut into pieces, each with its own slack and its own (smaller) reach: the pair is clear while
    every piece is; entries proven over all of c_j (pairs far from the margin) then try the
    longer stretch c_(j+1) with the whole cylinders (looser rates but a larger slack), so they
    need not be evaluated again soon. Every rung is a proof; the longest counts.

    ``compiled`` (default: where numba is installed) runs the per-entry part in
    :func:`sixplusthree.model.capsules.pair_clearance_entries`; False: this numpy route, the
    reference (tested equal)."""
    s1 = _kinematic_stretch(checker, res, rates)
    need = None if need_rows is None else need_rows[rows]
    if capsules.HAVE_NUMBA if compiled is None else compiled:
        return _ladder_compiled(checker, frames, res, rates, rows, cols, dist, pos, need, s1, step)
    ws = [_link_rates(checker, res, rates, s1 * f, step, psi=True) for f in PROOF_LEVELS]
    parts = [speed_tables(checker, rates, *w[:5], pieces=True) for w in ws]
    best = None
    for j in range(len(PROOF_LEVELS) - 1):
        got = _rung_numpy(checker, frames, rows, cols, dist, pos, need, s1 * PROOF_LEVELS[j], s1 * PROOF_LEVELS[j + 1], ws[j], ws[j + 1],
                          parts[j], parts[j + 1])
        best = got if best is None else np.maximum(best, got)
    return best


def _rung_numpy(checker, frames: PairFrames, rows, cols, dist, pos, need, c_row, cx_row, w, wx, parts, parts_x) -> np.ndarray:
    """One rung of :func:`pair_clearance` in numpy: stretch c (pieces where short), then cx."""
    reach = checker_anchors(checker).reach
    lower, exact = dist.lower[pos, cols], dist.exact[pos, cols]
    slack = np.maximum(pair_slack(checker, lower, exact), 0.0)
    turn = w[5]
    c = c_row[rows]
    best = np.minimum(c, slack / np.maximum(pair_rates(frames, parts[0] + parts[1] * reach, rows, cols, turn), 1e-300))
    want = c if need is None else np.minimum(need, c)
    e = np.nonzero((best < want) & np.isfinite(lower) & frames.cut_link3[cols])[0] if dist.start is not None else np.zeros(0, int)
    if e.size:
        ga, gb = frames.first[cols[e]], frames.second[cols[e]]
        cut = frames.cut_first[cols[e]]
        ps = np.maximum(_piece_slack(checker, dist, pos[e], np.where(cut, ga, gb), np.where(cut, gb, ga)), 0.0)  # (N_PIECES, E)
        pr = _piece_rates(frames, checker, parts, rows[e], cols[e], turn)
        best[e] = np.maximum(best[e], np.minimum(c[e], (ps / np.maximum(pr, 1e-300)).min(axis=0)))
    e = np.nonzero(best >= c * (1.0 - 1e-9))[0]
    if e.size:
        tab = parts_x[0] + parts_x[1] * reach
        best[e] = np.maximum(best[e], np.minimum(cx_row[rows[e]], slack[e] / np.maximum(pair_rates(frames, tab, rows[e], cols[e], wx[5]), 1e-300)))
    return best


def _ladder_compiled(checker, frames: PairFrames, res, rates, rows, cols, dist, pos, need, s1, step) -> np.ndarray:
    """:func:`pair_clearance` compiled: the link rates of every rung in one numpy pass (stretches
    (L, M)), the speed tables of :func:`speed_tables` in :func:`.capsules.speed_parts`, every
    entry and rung in :func:`.capsules.pair_clearance_entries` (the same values as the numpy
    route, tested)."""
    an = checker_anchors(checker)
    C = np.stack([s1 * f for f in PROOF_LEVELS])
    w = _compiled_link_rates(checker, res, rates, C, step)
    L, M, _ = w[0].shape
    G = an.kind.size
    A, B = np.empty((L, 3, M, G)), np.empty((L, 3, M, G))
    capsules.speed_parts(an.kind, an.leg, an.h_radius, np.ascontiguousarray(np.maximum(rates.v_S, 1e-12)), np.ascontiguousarray(rates.v_p, dtype=float),
                         np.ascontiguousarray(rates.omega, dtype=float), *w[:5], A, B)
    turn = w[5]
    seg = dist.start is not None
    empty = np.zeros((3, 1, 1))
    out = np.empty(rows.size)
    capsules.pair_clearance_entries(
        rows, cols, pos, dist.lower, dist.exact, C, need if need is not None else np.zeros(0), need is not None, A, B,
        frames.first, frames.second, frames.primary, frames.platform, frames.cut_first, frames.cut_link3, frames.translates, frames.arm,
        frames.leg, turn, an.reach, an.piece_reach, an.piece_cuts, checker.collisions.cyl.radius,
        dist.start if seg else empty, dist.direction if seg else empty, seg, float(checker.limits.safety_distance), float(GJK_BAND), out)
    return out


def _compiled_link_rates(checker: FeasibilityChecker, res: FeasibilityResult, rates: RayRates, C: np.ndarray, step: float) -> list:
    """:func:`_link_rates` with ``psi`` for stretches C (L, M) through
    :func:`.capsules.ladder_link_rates` (the same values, tested through :func:`pair_clearance`):
    [w1, w2, w3, o2, o3, dpsi], each (L, M, 3)."""
    legs = res.legs
    lim = checker.limits
    rho_lo, rho_hi = checker.rho_limits
    l2, l3 = (np.ascontiguousarray(x, dtype=float) for x in checker.leg_lengths("l2", "l3"))
    has_u = rates.u_S is not None and legs.normal is not None
    directional = rates.u_S is not None and legs.link2 is not None
    L, M = C.shape
    dummy = np.zeros((M, 3, 3))
    c = np.ascontiguousarray
    out = [np.empty((L, M, 3)) for _ in range(6)]
    capsules.ladder_link_rates(
        c(C, dtype=float), float(step), c(np.maximum(rates.v_S, 1e-12)), c(legs.axis_distance, dtype=float), c(legs.rho, dtype=float),
        c(legs.normal, dtype=float) if has_u else dummy, c(legs.link2, dtype=float) if legs.link2 is not None else dummy,
        c(legs.link3, dtype=float) if legs.link3 is not None else dummy,
        c(rates.u_S, dtype=float) if rates.u_S is not None else np.zeros((M, 3)), has_u, directional,
        c(np.broadcast_to(np.asarray(checker.geometry.e1, dtype=float), (3, 3))),
        l2, l3, *(c(np.broadcast_to(np.asarray(x, dtype=float), (3,))) for x in (lim.min_S_to_axis1, rho_lo, rho_hi)), *out)
    return out


def safe_distance(checker: FeasibilityChecker, res: FeasibilityResult, rates: RayRates, step: float = 0.0,
                  fraction: float = 1.0, compiled: bool | None = None) -> np.ndarray:
    """(M,) distance along the ray (units of s) over which no kinematic limit can fail, from
    feasible poses' margins and the rate bounds (module docstring); 0 where nothing can be
    proven; never more than ``fraction`` x the kinematic stretch s1 (the caller has no use for
    more), found to within ``step`` (the grid step). Collision pairs are proven one by one
    (:class:`_PairProofs`). ``compiled`` (default: where numba is installed): each evaluation
    of the bound in :func:`sixplusthree.model.capsules.kinematic_bound` (the same formulas as
    :func:`_link_rates`; False: numpy, the reference, tested equal)."""
    legs = res.legs
    lim = checker.limits
    s1 = _kinematic_stretch(checker, res, rates) * min(fraction, 1.0)
    if not checker.parallelogram:
        return np.zeros_like(s1)

    def bound(s):
        o3 = _link_rates(checker, res, rates, s)[4]
        return ((lim.spherical_range - legs.spherical) / (o3 + rates.omega[:, None])).min(axis=1)

    # B(s) = min(s1, bound(s)) is the stretch proven safe when the rate bounds hold over s; it
    # decreases with s, so every s <= B(s) is valid and the largest is its fixed point s*; with
    # t >= s*, B(t) <= s* is valid and B(B(t)) >= s*: bisect between the two
    B = lambda x: np.minimum(s1, bound(x))  # noqa: E731
    if capsules.HAVE_NUMBA if compiled is None else compiled:
        B = _compiled_bound(checker, res, rates, s1)
    lo = B(B(np.zeros_like(s1)))
    hi = np.maximum(B(lo), lo)
    for _ in range(SAFE_BISECTIONS):
        if not np.any(hi - lo > step):
            break
        mid = 0.5 * (lo + hi)
        good = B(mid) >= mid
        lo, hi = np.where(good, mid, lo), np.where(good, hi, mid)
    return np.maximum(lo, 0.0)


def _compiled_bound(checker: FeasibilityChecker, res: FeasibilityResult, rates: RayRates, s1: np.ndarray):
    """B(s) of :func:`safe_distance` through :func:`.capsules.kinematic_bound`."""
    legs = res.legs
    lim = checker.limits
    rho_lo, rho_hi = checker.rho_limits
    l2, l3 = (np.ascontiguousarray(x, dtype=float) for x in checker.leg_lengths("l2", "l3"))
    has_u = rates.u_S is not None and legs.normal is not None
    M = s1.shape[0]
    dummy = np.zeros((M, 3, 3))
    c = np.ascontiguousarray
    args = (c(s1, dtype=float), c(np.maximum(rates.v_S, 1e-12)), c(legs.axis_distance), c(legs.rho), c(legs.spherical),
            c(legs.normal) if has_u else dummy, c(legs.link2) if has_u else dummy, c(legs.link3) if has_u else dummy,
            c(rates.u_S, dtype=float) if has_u else np.zeros((M, 3)), has_u, c(rates.omega, dtype=float), l2, l3,
            *(c(np.broadcast_to(np.asarray(x, dtype=float), (3,))) for x in (lim.min_S_to_axis1, rho_lo, rho_hi, lim.spherical_range)))

    def B(x):
        out = np.empty(M)
        capsules.kinematic_bound(c(x, dtype=float), *args, out)
        return out

    return B


def static_clearance(checker: FeasibilityChecker, p0: np.ndarray, rates: RayRates, n_steps: int, step: float) -> np.ndarray:
    """(R, P) int: per ray (platform centre p0 (R, 3) m at grid index 0) and pair, the last grid
    index up to which the pair is clear by the balls of :class:`~.speed_bounds.AnchorBalls`
    alone (-1: none): two balls fixed in the world farther apart than the safety distance (and
    two GJK bands) prove it for every pose; a fixed ball and a platform-side one while the
    platform centre keeps that far from it, which it does along the ray up to where the line
    p0 + s u enters the widened ball (``rates.u_S`` = u, the platform's velocity on a
    translation), or over (|p0 - c| - D) / v_p."""
    balls = checker_balls(checker)
    cyl = checker.collisions.cyl
    a, b = cyl.first, cyl.second
    R = p0.shape[0]
    out = np.full((R, cyl.n_pairs), -1, dtype=np.int64)
    margin = checker.limits.safety_distance + 2.0 * GJK_BAND
    ff = balls.fixed[a] & balls.fixed[b]
    gap = np.linalg.norm(balls.centre[a] - balls.centre[b], axis=-1) - balls.radius[a] - balls.radius[b]
    out[:, ff & (gap > margin)] = n_steps + 1
    fp = np.nonzero((balls.fixed[a] & balls.platform[b]) | (balls.platform[a] & balls.fixed[b]))[0]
    if fp.size:
        c = np.where(balls.fixed[a[fp]][:, None], balls.centre[a[fp]], balls.centre[b[fp]])  # (E, 3)
        D = balls.radius[a[fp]] + balls.radius[b[fp]] + margin  # (E,)
        w = p0[:, None, :] - c[None]  # (R, E, 3)
        c2 = (w * w).sum(-1) - D**2
        if rates.u_S is not None:
            u = rates.u_S[:, None, :]
            a2 = np.broadcast_to((u * u).sum(-1), c2.shape)
            b2 = 2.0 * (w * u).sum(-1)
            disc = b2 * b2 - 4.0 * a2 * c2
            with np.errstate(invalid="ignore", divide="ignore"):
                enter = (-b2 - np.sqrt(np.maximum(disc, 0.0))) / (2.0 * a2)  # the line enters the ball
            L = np.where((disc < 0.0) | (b2 >= 0.0) | (a2 <= 0.0), np.inf, enter)
        else:
            vp = rates.v_p[:, None]
            with np.errstate(divide="ignore", invalid="ignore"):
                L = np.where(vp > 0, (np.sqrt(np.maximum(c2 + D**2, 0.0)) - D) / vp, np.inf)
        L = np.where(c2 > 0.0, L * (1.0 - 1e-9), 0.0)
        out[:, fp] = np.where(L > 0, _steps(np.minimum(L, (n_steps + 1) * step), step, n_steps + 1), -1)
    return out


def evaluate(checker: FeasibilityChecker, p: np.ndarray, Q: np.ndarray, beta: np.ndarray) -> FeasibilityResult:
    """Feasibility of poses with collisions evaluated at every kinematically feasible pose."""
    return checker.check_poses(p, Q, beta)


def _steps(s: np.ndarray, step: float, n_steps: int) -> np.ndarray:
    """Whole grid steps inside a proven stretch s (0 where s is not finite and positive)."""
    s = np.where(np.isfinite(s) & (s > 0), s, 0.0)
    return np.clip(np.floor(s / step * (1.0 - 1e-12)), 0, n_steps).astype(np.int64)


def march(
    checker: FeasibilityChecker,
    pose: PoseFunction,
    beta: np.ndarray,
    n_rays: int,
    n_steps: int,
    step: float,
    rates: RayRates | None = None,
    refine: bool = True,
    evaluate_fn: Callable | None = None,
    progress=None,
) -> MarchResult:
    """March ``n_rays`` rays: ``pose(ray_ids (M,), k (M,)) -> (p (M, 3), Q (M, 3, 3))``; beta
    (R, 3) rad per ray; grid index k in 0..n_steps with parameter s = k * step. ``rates`` (the
    bounds of :class:`RayRates`) are needed for ``refine``; ``evaluate_fn(p, Q, beta)`` replaces
    the checker's evaluation (e.g. with an extra limit; then refine must be False).

    With collisions a step is evaluated in two stages (one ``check_poses`` call): the kinematic
    limits give the jump J their margins allow, then only the pairs whose proofs run out
    before k + J are evaluated, and each gets a new proof (:class:`_PairProofs`)."""
    beta = np.broadcast_to(np.asarray(beta, float), (n_rays, 3))
    ev = evaluate_fn or (lambda p, Q, b: evaluate(checker, p, Q, b))
    last = np.full(n_rays, -1, dtype=int)
    stopped = np.full(n_rays, "max", dtype=object)
    pairs: list = [[] for _ in range(n_rays)]
    rays = np.arange(n_rays)
    k = np.zeros(n_rays, dtype=int)
    proven = np.zeros(n_rays, dtype=bool)
    # without pair proofs: after a bound proved nothing, a ray steps COOLDOWN plain steps before
    # the next try (the bounds cost about as much as an evaluation; skipping them never changes
    # the result)
    cooldown = np.zeros(n_rays, dtype=int)
    proofs = _PairProofs.start(checker, n_rays, n_steps, step) if (
        refine and rates is not None and evaluate_fn is None and checker.parallelogram and not checker.ignore_collisions) else None
    if proofs is not None:
        proofs.clear[:] = static_clearance(checker, pose(rays, k)[0], rates, n_steps, step)
    evals = 0
    anomalies = 0
    active = rays
    while active.size:
        p, Q = pose(active, k[active])
        ka = k[active]
        stage: dict = {}
        if proofs is None:
            res = ev(p, Q, beta[active])
        else:
            todo = partial(proofs.renewals, rays=active, k=ka, rates=rates.take(active), stage=stage)
            res = checker.check_poses(p, Q, beta[active], pairs=todo, tight=proofs.tight)
        evals += active.size
        ok = res.ok
        bad = ~ok
        anomalies += int(np.sum(bad & proven[active]))
        fail_rays = active[bad]
        stopped[fail_rays] = res.failed[bad]
        for j in np.nonzero(bad)[0]:
            pairs[active[j]] = res.pairs[j]
        good_rays = active[ok]
        last[good_rays] = k[good_rays]
        jump = np.zeros(good_rays.size, dtype=np.int64)
        if refine and rates is not None and good_rays.size:
            if proofs is not None:
                proofs.update(res, ok, stage["todo"][ok], good_rays, k[good_rays], rates, stage["J"][ok])
                jump = np.minimum(stage["J"][ok], proofs.clear_steps(good_rays, k[good_rays]))
            else:
                try_now = cooldown[good_rays] <= 0
                if np.any(try_now):
                    sub = _subset(res, _rows(ok, try_now))
                    jt = _steps(safe_distance(checker, sub, rates.take(good_rays[try_now]), step), step, n_steps)
                    jump[try_now] = jt
                    cooldown[good_rays[try_now]] = np.where(jt >= 1, 0, COOLDOWN)
                cooldown[good_rays[~try_now]] -= 1
        nxt = k[good_rays] + np.maximum(jump, 1)
        proven[good_rays] = jump >= 1
        done = k[good_rays] >= n_steps
        stopped[good_rays[done]] = "max"
        nxt = np.minimum(nxt, n_steps)
        k[good_rays] = nxt
        active = good_rays[~done]
        if progress is not None:
            progress(active.size)
    return MarchResult(last, stopped.astype(str), pairs, evals, anomalies)


@dataclass
class _PairProofs:
    """Per ray and collision pair, the last grid index ``clear`` (R, P) up to which the pair is
    proven clear of the safety distance (:func:`pair_clearance` from its slack at the grid
    point where it was last evaluated). A step evaluates only the pairs whose proof runs out
    before the jump the kinematic limits allow, so a pair far from the margin costs nothing for
    many steps, the proofs of a ray are renewed together (the ray can jump), and the verdicts
    are those of evaluating all. ``tight`` (m): pairs within it of the safety distance get
    capsule bounds (longer proofs) even when their bounding spheres clear them."""

    checker: FeasibilityChecker
    frames: PairFrames
    clear: np.ndarray
    n_steps: int
    step: float
    #: 0.3 m: on mid layers of the paper-resolution translational march 10 % fewer pair proofs and
    #: 4 % fewer poses than 0.1 m (0.5 m: 2 % fewer proofs still, but a capsule bound costs more
    #: than a sphere one); on torsions of the orientational march 8 % fewer proofs
    tight: float = 0.3

    @classmethod
    def start(cls, checker, n_rays: int, n_steps: int, step: float) -> _PairProofs:
        return cls(checker, PairFrames.of(checker), np.full((n_rays, checker.collisions.cyl.n_pairs), -1, dtype=np.int64), n_steps, step)

    def renewals(self, kin: FeasibilityResult, rays: np.ndarray, k: np.ndarray, rates: RayRates, stage: dict) -> np.ndarray:
        """The pairs to evaluate at grid index k of ``rays`` given the result of the kinematic
        limits there (the mask for ``check_poses(pairs=...)``): those whose proofs end before
        the jump J the kinematic margins allow (:func:`safe_distance`), J capped at
        JUMP_FRACTION x s1. Stores J and the mask in ``stage``."""
        J = np.zeros(rays.size, dtype=np.int64)
        if np.any(kin.ok):
            sub, r_ok = _subset(kin, kin.ok), rates.take(np.nonzero(kin.ok)[0])
            J[kin.ok] = _steps(safe_distance(self.checker, sub, r_ok, self.step, JUMP_FRACTION), self.step, self.n_steps)
        stage["J"] = J
        stage["todo"] = self.todo(rays, k, J)
        return stage["todo"]

    def todo(self, rays: np.ndarray, k: np.ndarray, ahead: np.ndarray) -> np.ndarray:
        """(M, P) bool: the pairs to evaluate at grid index k of each ray, to prove it clear
        ``ahead`` steps on (those whose proof ends before k + ahead)."""
        return self.clear[rays] < (k + ahead)[:, None]

    def update(self, res: FeasibilityResult, ok: np.ndarray, evaluated: np.ndarray, good_rays, k_good, rates: RayRates,
               ahead: np.ndarray) -> None:
        """New proofs for the pairs evaluated at the feasible rows ``ok`` of ``res``, trying to
        reach ``ahead`` steps on (a proof never shortens: the old one stays valid)."""
        d = res.distances  # computed for the kinematically feasible rows, which include every ok row
        if d is not None and d.entries is not None:
            # the evaluated entries of the ok rows, from those of the distances (same order as
            # np.nonzero(evaluated): by row, then pair)
            en, ep = d.entries
            keep = ok[res.distance_rows[en]]
            pos, ec = en[keep], ep[keep]
            er = (np.cumsum(ok) - 1)[res.distance_rows[pos]]
        else:
            er, ec = np.nonzero(evaluated)
            pos = np.searchsorted(res.distance_rows, np.nonzero(ok)[0])[er] if er.size else er
        if not er.size:
            return
        st = pair_clearance(self.checker, self.frames, _subset(res, ok, distances=False), rates.take(good_rays), er, ec, d, pos, self.step,
                            need_rows=(ahead + 1) * self.step)
        rr = good_rays[er]
        if capsules.HAVE_NUMBA:
            capsules.raise_clear(self.clear, rr.astype(np.int64), ec.astype(np.int64), k_good[er].astype(np.int64), st, float(self.step),
                                 self.n_steps + 1.0)
            return
        add = np.floor(np.minimum(st / self.step, self.n_steps + 1.0) * (1.0 - 1e-12)).astype(np.int64)
        self.clear[rr, ec] = np.maximum(self.clear[rr, ec], k_good[er] + add)

    def clear_steps(self, rays: np.ndarray, k: np.ndarray) -> np.ndarray:
        """(M,) grid steps ahead over which every pair is proven clear."""
        if capsules.HAVE_NUMBA and self.clear.shape[1]:
            out = np.empty(rays.size, dtype=np.int64)
            capsules.clear_steps(self.clear, rays.astype(np.int64), k.astype(np.int64), out)
            return out
        return np.maximum(self.clear[rays].min(axis=1) - k, 0)


def _rows(ok: np.ndarray, pick: np.ndarray) -> np.ndarray:
    """Mask over all rows: the ok rows of which ``pick`` (a mask over the ok rows) is True."""
    m = np.zeros(ok.size, dtype=bool)
    m[np.nonzero(ok)[0][pick]] = True
    return m


def _subset(res: FeasibilityResult, mask: np.ndarray, distances: bool = True) -> FeasibilityResult:
    """The rows ``mask`` of a result (only the parts the safe distance reads; the pair
    distances only with ``distances``)."""
    from dataclasses import fields, replace

    legs = res.legs
    L = replace(legs, **{f.name: getattr(legs, f.name)[mask] for f in fields(legs) if getattr(legs, f.name) is not None})
    d = res.distances if distances else None
    if d is not None:
        # distances were computed only for kinematically feasible rows, which include every ok row
        d = d.rows(np.searchsorted(res.distance_rows, np.nonzero(mask)[0]))
    return replace(res, ok=res.ok[mask], margins={k: v[mask] for k, v in res.margins.items()}, legs=L, distances=d, pairs=[])
