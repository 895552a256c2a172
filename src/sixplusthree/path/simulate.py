"""A planned path on the simulator (``path simulate``) and the replay of an exported trajectory.

Both run the one computed-torque controller of eq. (43),
:class:`~sixplusthree.control.controllers.PositionController` (the ``trajectory`` scenario's), on
the exact plant (:class:`~sixplusthree.simulation.plant.PinocchioPlant`, RK4 at the control rate,
encoders), and report the same tracking errors as that scenario (RMS and largest position error
of the platform, largest orientation and joint errors, :func:`~sixplusthree.control.measures.summarise`):

* :func:`simulate_plan` tracks the plan's motor references with the leg model's feed-forward
  M_i theta_d'' + tau_gi;
* :func:`replay_export` plays an exported motor trajectory as a real-time controller would: the
  file's angles and velocities as the reference, its torques as the feed-forward,
  tau = tau_ff + M_i (Kp e + Kv e') per leg (M_i the paper's leg model, eq. 42, gains of eq. 43).
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from ..control.controllers import ControllerOptions, PositionController

if TYPE_CHECKING:
    from ..model.loading import Robot

DEFAULT_CONTROLLER = ControllerOptions()


def _run(robot: Robot, plan, ctrl, mounting: str, progress: bool, label: str, friction=None):
    from ..control.measures import summarise
    from ..control.scenarios import ScenarioResult
    from ..simulation.loop import run_loop
    from ..simulation.plant import PinocchioPlant

    dt = plan.reference.dt
    plant = PinocchioPlant(robot, dt=dt, friction=friction, mounting=mounting)
    plant.reset(plan.q[0])
    ctrl.reset(plant.encoders())
    arrays = run_loop(plant, ctrl, len(plan), reference=plan.reference, progress=progress, label=label)
    res = ScenarioResult(name=label, reference=plan.reference, q0=plan.q[0], **arrays)
    res.summary = summarise(robot, res, ctrl, None)
    return res


def simulate_plan(robot: Robot, plan, options: ControllerOptions = DEFAULT_CONTROLLER, mounting: str = "upright",
                  progress: bool = False, friction=None):
    """Track ``plan`` with eq. (43) on the simulator; a ScenarioResult with ``summary``."""
    ctrl = PositionController(robot, plan.reference, replace(options, mounting=mounting))
    return _run(robot, plan, ctrl, mounting, progress, "path", friction)


def replay_export(robot: Robot, plan, exported: dict, options: ControllerOptions = DEFAULT_CONTROLLER,
                  mounting: str = "upright", progress: bool = False):
    """Play an exported file (:func:`.export.read_export`: rows of t, theta, theta', tau_ff at the
    plan's rate) on the simulator from the plan's first configuration with eq. (43) around the
    file's feed-forward torques; returns a ScenarioResult (summary: tracking errors against ``plan``)."""
    theta, dot, tau = (np.asarray(exported[k], dtype=float) for k in ("theta", "theta_dot", "tau"))
    ref = replace(plan.reference, theta=theta, theta_dot=dot, theta_ddot=np.zeros_like(theta))
    ctrl = PositionController(robot, ref, replace(options, mounting=mounting), feedforward=tau)
    return _run(robot, plan, ctrl, mounting, progress, "replay")
