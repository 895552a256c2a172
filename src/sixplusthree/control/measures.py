"""Measures of a closed-loop scenario run (Sec. X-XI): tracking errors, the perceived inertia of
Sec. XI (read the paper's way, and a fit of the hand force against the platform acceleration), the wall penetration, the
hold after letting go, and the summary of a run (:func:`summarise`). Units SI.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..orientation import relative_rotation_angle
from ..paper import CONTROL as PAPER  # the paper's numbers for the interaction scenario (Sec. XI, Figs. 15-17)
from .switch import USER_GUIDANCE

if TYPE_CHECKING:
    from ..model.loading import Robot



def perceived_mass(res, hand) -> dict:
    """Perceived inertia of Sec. XI per axis (``res`` a ``scenarios.ScenarioResult``) over the
    plateau of each oscillation of the hand (ramps excluded), the hand force along the axis
    against the platform acceleration (derivative of the twist):

    * ``paper_way``: read as the paper reads Figs. 15 and 17, max |F| / max |a| per half-stroke,
      median over the strokes (:func:`~sixplusthree.control.reading.paper_way_mass`); None for an
      axis whose oscillation did not run a whole stroke in this run;
    * ``fit``: F = m a + F0 by least squares (F0 takes the uncompensated gravity, as in the
      paper's z offset); ``peak_ratio``: peak-to-peak force over peak-to-peak acceleration;
    * ``split``: F = m a + c v + F0, the inertia, damping and offset (gravity the compensation
      leaves) parts of the hand force, with their peaks (N);
    * ``stroke_peak_force_n``: max |F| along the axis over the plateau of its own oscillation
      (the samples read; the ramps, where the hand starts the motion and the switch enters user
      guidance, give larger transients: ``peak_force_axis_n`` is over the whole run)."""
    from .reading import paper_way_mass, split_force

    out, ratio, fit_r, paper, split, peak, strokes = {}, {}, {}, {}, {}, {}, {}
    dt = float(res.t[1] - res.t[0])
    acc = np.gradient(res.twist[:, :3], dt, axis=0)
    for ax in "xyz":
        paper[ax] = split[ax] = peak[ax] = None
        strokes[ax] = 0
    for o in hand.target.oscillations:
        ax = "xyz"[o.axis]
        m = (res.t >= o.start + o.ramp) & (res.t <= o.start + o.duration - o.ramp)
        if m.sum() < 10:
            continue
        a, f = acc[m, o.axis], res.wrench[m, o.axis]
        A = np.column_stack([a, np.ones_like(a)])
        (mass, f0), *_ = np.linalg.lstsq(A, f, rcond=None)
        pred = A @ np.array([mass, f0])
        fit_r[ax] = float(1.0 - np.sum((f - pred) ** 2) / max(np.sum((f - f.mean()) ** 2), 1e-300))
        out[ax] = float(mass)
        ratio[ax] = float((f.max() - f.min()) / max(a.max() - a.min(), 1e-12))
        rd = paper_way_mass(res.position[m, o.axis], a, f)
        if rd is not None:
            paper[ax] = rd.mass_kg
            strokes[ax] = rd.strokes
            split[ax] = split_force(a, res.twist[m, o.axis], f).summary()
            peak[ax] = float(np.max(np.abs(f)))
    return {"fit": out, "peak_ratio": ratio, "fit_r2": fit_r, "paper_way": paper, "strokes": strokes, "split": split,
            "stroke_peak_force_n": peak}


def summarise(robot: Robot, res, ctrl, hand) -> dict:
    """The summary of a scenario run ``res`` (a ``scenarios.ScenarioResult``; SI, unit-suffixed
    keys): duration, rate, controller cycle
    time (s: median and 99th percentile), loop drift, beta range, hand force, torque peak and saturation; per kind of run the
    tracking errors (position control), the perceived and reflected masses against the paper's
    (interaction, Sec. XI), the wall penetration (wall), the hold after release (letgo)."""
    s: dict = {"scenario": res.name, "params": robot.params.name, "duration_s": float(res.t[-1] + res.t[1] - res.t[0]),
               "rate_hz": float(1.0 / (res.t[1] - res.t[0])), "steps": int(len(res.t))}
    s["controller_cycle_median_s"] = 1e-6 * float(np.median(res.cycle_us))
    s["controller_cycle_p99_s"] = 1e-6 * float(np.percentile(res.cycle_us, 99))
    s["loop_drift_max_m"] = float(np.max(res.loop_drift))
    s["beta_range_rad"] = [float(res.beta.min()), float(res.beta.max())]
    f = np.linalg.norm(res.wrench[:, :3], axis=1)
    s["peak_force_n"] = float(f.max())
    s["peak_force_axis_n"] = {ax: float(np.max(np.abs(res.wrench[:, k]))) for k, ax in enumerate("xyz")}
    s["torque_peak_nm"] = float(np.max(np.abs(res.tau)))
    s["saturated_fraction"] = float(np.mean(np.any(np.abs(res.tau) > _torque_limits(robot), axis=1)))
    s["mode_switches"] = int(getattr(getattr(ctrl, "switch", None), "switches", 0))
    s["tracking_error_rms_m"] = s["tracking_error_max_m"] = s["orientation_error_max_rad"] = None
    s["perceived_mass_kg"] = None
    s["wall_penetration_max_m"] = None
    if res.reference is not None:
        ref = res.reference
        e = np.linalg.norm(res.position - ref.position[: len(res.t)], axis=1)
        s["tracking_error_rms_m"] = float(np.sqrt(np.mean(e**2)))
        s["tracking_error_max_m"] = float(e.max())
        s["orientation_error_max_rad"] = float(relative_rotation_angle(ref.rotation[: len(res.t)], res.rotation).max())
        s["joint_error_max_rad"] = float(np.max(np.abs(res.theta - ref.theta[: len(res.t)])))
        s["final_position_error_m"] = float(e[-1])
        s["gains"] = {"bandwidth_hz": ctrl.options.gains.bandwidth_hz, "damping_ratio": ctrl.options.gains.damping_ratio,
                      "kp_per_s2": ctrl.options.gains.kp, "kv_per_s": ctrl.options.gains.kv}
    else:
        s["guidance_fraction"] = float(np.mean(res.mode == USER_GUIDANCE))
        s["ik_failures"] = int(ctrl.ik_failures)
        s["final_mode"] = "user_guidance" if res.mode[-1] == USER_GUIDANCE else "position_control"
    if res.name == "interaction":
        pm = perceived_mass(res, hand)
        s["perceived_mass_kg"] = pm["fit"]
        s["perceived_mass_peak_ratio_kg"] = pm["peak_ratio"]
        s["perceived_mass_fit_r2"] = pm["fit_r2"]
        s["perceived_mass_paper_way_kg"] = pm["paper_way"]
        s["perceived_mass_paper_way_strokes"] = pm["strokes"]
        s["stroke_run"] = {ax: pm["paper_way"][ax] is not None for ax in "xyz"}
        s["stroke_peak_force_n"] = pm["stroke_peak_force_n"]
        s["hand_force_split"] = pm["split"]
        ho = hand.o
        s["hand"] = {"amplitude_m": list(ho.amplitude_m), "frequency_hz": list(ho.frequency_hz),
                     "stiffness_n_m": ho.stiffness, "damping_n_s_m": ho.damping}
        co = ctrl.options
        gg = co.guidance_gains or co.gains
        s["collaborative_controller"] = {"legs_bandwidth_hz": co.gains.bandwidth_hz, "beta_bandwidth_hz": gg.bandwidth_hz,
                                         "damping_ratio": gg.damping_ratio, "damping_nms_per_rad": co.damping}
        # what eq. (44) renders: its PD error (FK then IK) is a self-motion, so the user feels the
        # beta-free inertia whatever the gains
        s["rendered_inertia"] = "beta_free"
        s["displacement_amplitude_m"] = {ax: float(0.5 * (np.ptp(res.position[:, k]))) for k, ax in enumerate("xyz")}
        acc = np.gradient(res.twist[:, :3], res.t[1] - res.t[0], axis=0)
        s["peak_acceleration_m_s2"] = {ax: float(np.max(np.abs(acc[:, k]))) for k, ax in enumerate("xyz")}
        s["reflected_mass_kg"] = reflected_mass(robot, res.q0, beta_held=True)
        s["reflected_mass_beta_free_kg"] = reflected_mass(robot, res.q0, beta_held=False)
        s["paper"] = PAPER
    if res.walls is not None:
        pen = np.array([res.walls.penetration(p) for p in res.position])
        s["wall_penetration_max_m"] = float(pen.max())
        s["wall_x_m"] = float(res.walls.x[1])  # the wall scenario's wall: x <= +50 mm
        k = int(np.argmax(pen))
        s["wall_force_at_max_n"] = float(res.wrench[k, 0])
        s["wall_stiffness_n_m"] = float(res.wrench[k, 0] / pen[k]) if pen[k] > 1e-6 else None
    if res.name == "letgo":
        release = hand.release_s
        kr = int(np.searchsorted(res.t, release))
        back = np.nonzero(res.mode[kr:] != USER_GUIDANCE)[0]
        s["release_s"] = float(release)
        s["travel_after_release_m"] = float(np.linalg.norm(res.position[-1] - res.position[kr]))
        if back.size:
            kb = kr + int(back[0])
            s["position_control_resumed_s"] = float(res.t[kb])
            s["hold_drift_m"] = float(np.max(np.linalg.norm(res.position[kb:] - res.position[kb], axis=1)))
        else:
            s["position_control_resumed_s"] = None
            s["hold_drift_m"] = None
        s["final_speed_m_s"] = float(np.linalg.norm(res.twist[-1, :3]))
    return s


def _torque_limits(robot: Robot) -> np.ndarray:
    from ..simulation.plant import motor_table

    return motor_table(robot, "torque_peak")


def reflected_mass(robot: Robot, q: np.ndarray, beta_held: bool = True) -> dict:
    """Felt mass (kg) at the platform (``dynamics.reflected``) at q, beta held or free."""
    from ..dynamics.reflected import perceived_mass_kg, reflected_inertia

    L = reflected_inertia(robot, robot.create_data(), q, beta_held=beta_held)
    return {k: float(v) for k, v in perceived_mass_kg(L).items()}
