"""The closed-loop simulation loop: at every control period the controller reads the plant's
encoder counts and returns torques, the plant integrates one step (Sec. X-XI). Any plant
(``simulation.plant.Plant``: ours or MuJoCo's) and any controller with ``cycle(counts)``.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from ..errors import AssemblyError


def run_loop(plant, ctrl, n: int, hand=None, reference=None, progress: bool = False, label: str = "") -> dict:
    """n control periods of ``plant.dt`` s: encoders -> controller -> torques (and the hand's
    wrench) -> plant step. ``ctrl`` has ``cycle(counts) -> tau`` (N m), ``theta_d`` and ``mode``;
    ``hand`` (optional) ``wrench(t, p, Q, twist)`` and ``target.at(t)``; ``reference``
    (optional) a sampled reference with ``position`` (N, 3) m, logged as the target. Returns
    the logged arrays (the keyword arguments of ``control.scenarios.ScenarioResult`` but
    ``name``): ``t`` s, ``theta``/``theta_d`` rad, ``tau`` N m, ``position`` m, ``rotation``,
    ``twist``, ``beta`` rad, ``wrench``, ``target`` m, ``mode``, ``loop_drift`` m, ``cycle_us``."""
    dt = plant.dt
    out = {k: np.zeros(s) for k, s in dict(theta=(n, 9), theta_d=(n, 9), tau=(n, 9), position=(n, 3),
                                            rotation=(n, 3, 3), twist=(n, 6), beta=(n, 3), wrench=(n, 6),
                                            target=(n, 3)).items()}
    mode = np.zeros(n, dtype=np.int8)
    drift = np.zeros(n)
    cycle = np.zeros(n)
    steps = range(n)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=n, desc=f"simulate {label}", unit="step", leave=False, disable=not sys.stderr.isatty())
    perf = time.perf_counter_ns
    # the logged arrays bound once (a dict lookup per row and step is a measurable share of a step)
    o_theta, o_theta_d, o_tau, o_pos, o_rot = out["theta"], out["theta_d"], out["tau"], out["position"], out["rotation"]
    o_twist, o_beta, o_wrench, o_target = out["twist"], out["beta"], out["wrench"], out["target"]
    # a hand that keeps the target of its wrench call (control.user.SimulatedHand) spares a second evaluation
    hand_target = None if hand is None or hasattr(hand, "last_target") else hand.target
    for k in steps:
        t = k * dt
        counts = plant.encoders()
        t0 = perf()
        tau = ctrl.cycle(counts)
        cycle[k] = (perf() - t0) * 1e-3
        p, Q = plant.platform_pose()
        tw = plant.platform_twist()
        w = None
        if hand is not None:
            w = hand.wrench(t, p, Q, tw)
            o_target[k] = hand.last_target if hand_target is None else hand_target.at(t)[0]
        elif reference is not None:
            o_target[k] = reference.position[min(k, len(reference) - 1)]
        o_theta[k] = plant.theta()
        o_theta_d[k] = ctrl.theta_d
        o_tau[k] = tau
        o_pos[k] = p
        o_rot[k] = Q
        o_twist[k] = tw
        o_beta[k] = plant.beta()
        if w is not None:
            o_wrench[k] = w
        mode[k] = ctrl.mode
        drift[k] = plant.loop_drift()
        try:
            plant.step(tau, None if w is None else w.copy())
        except AssemblyError as exc:
            raise AssemblyError(f"simulation {label!r} stopped at t = {t:.4f} s: {exc}") from exc
        if bar is not None and k % 200 == 0:
            bar.update(min(200, n - k))
    if bar is not None:
        bar.close()
    return dict(t=np.arange(n) * dt, mode=mode, loop_drift=drift, cycle_us=cycle, **out)
