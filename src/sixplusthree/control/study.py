"""The closed-loop scenario study of the ``simulate`` command (:mod:`sixplusthree.study` protocol).

:data:`SCENARIO` runs one scenario of :mod:`.scenarios` (named by ``ScenarioStudyOptions.scenario``)
and writes its figures (Figs. 15-17 and the torques, :mod:`.figures`), ``timeseries.csv`` (one
row per control period, SI units in the column names) and ``report.md``; ``summary.json`` is the
run's summary (:func:`.measures.summarise`) with the figure names. The meshcat animation of the
run is added by :data:`sixplusthree.view.replay.SCENARIO`, the study the command and the report
run (control does not import the viewer).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ..io import csv_table, png_bytes
from ..study import Study
from .scenarios import ScenarioOptions, ScenarioResult, check_options, run_scenario

if TYPE_CHECKING:
    from ..io import OutputSet
    from ..model.loading import Robot


@dataclass(frozen=True)
class ScenarioStudyOptions:
    """One scenario (``scenario``, a name of ``scenarios.SCENARIOS``) and its run options."""

    scenario: str = "trajectory"
    run: ScenarioOptions = ScenarioOptions()

    def validate(self) -> None:
        """The checks of :func:`.scenarios.check_options` (name, rate, duration, release time,
        step budget); a ParameterError names the flag, the value and what is allowed."""
        check_options(self.scenario, self.run)


@dataclass
class ScenarioRun:
    """A scenario run with its figures encoded (``{file name: PNG bytes}``)."""

    robot: Robot
    options: ScenarioStudyOptions
    result: ScenarioResult
    figures: dict[str, bytes] = field(default_factory=dict)

    def summary(self) -> dict:
        """The run's summary (:func:`.measures.summarise`) and the sorted figure names."""
        return {**self.result.summary, "figures": sorted(self.figures)}


def compute(robot: Robot, options: ScenarioStudyOptions, progress: bool = False) -> ScenarioRun:
    """Run the scenario (:func:`.scenarios.run_scenario`) and draw its figures."""
    from . import figures

    res = run_scenario(robot, options.scenario, options.run, progress=progress)
    figs = {name: png_bytes(fig) for name, fig in figures.scenario_figures(res).items()}
    return ScenarioRun(robot, options, res, figs)


def write(run: ScenarioRun, out: OutputSet) -> None:
    """The figures, ``timeseries.csv`` and ``report.md`` of a run, through the output set."""
    from . import figures

    for name, data in run.figures.items():
        out.write(name, data)
    out.write("timeseries.csv", csv_table(timeseries_columns(run.result)))
    out.write("report.md", figures.report_markdown(run.result, sorted(run.figures)))


def timeseries_columns(res: ScenarioResult) -> dict[str, np.ndarray]:
    """The columns of ``timeseries.csv``: time (s), platform position (m) and roll-pitch-yaw
    (rad), beta (rad), the hand's target (m) and wrench (N, N m), per motor the angle, its
    reference (rad) and the commanded torque (N m), the mode, the loop drift (m) and the
    controller cycle time (us)."""
    rpy = np.array([pin.rpy.matrixToRpy(Q) for Q in res.rotation])
    cols = {"t_s": res.t}
    for k, ax in enumerate("xyz"):
        cols[f"p_{ax}_m"] = res.position[:, k]
    for k, ax in enumerate(("roll", "pitch", "yaw")):
        cols[f"{ax}_rad"] = rpy[:, k]
    for k in range(3):
        cols[f"beta{k + 1}_rad"] = res.beta[:, k]
    for k, ax in enumerate("xyz"):
        cols[f"target_{ax}_m"] = res.target[:, k]
    for k, ax in enumerate(("fx_n", "fy_n", "fz_n", "mx_nm", "my_nm", "mz_nm")):
        cols[ax] = res.wrench[:, k]
    for j in range(9):
        leg, m = divmod(j, 3)
        cols[f"theta{leg + 1}{m + 1}_rad"] = res.theta[:, j]
        cols[f"theta{leg + 1}{m + 1}_ref_rad"] = res.theta_d[:, j]
        cols[f"tau{leg + 1}{m + 1}_nm"] = res.tau[:, j]
    cols["mode"] = res.mode.astype(float)
    cols["loop_drift_m"] = res.loop_drift
    cols["controller_cycle_s"] = 1e-6 * res.cycle_us  # measured wall time of the cycle
    return cols


#: the scenario study without its animation (see :data:`sixplusthree.view.replay.SCENARIO`)
SCENARIO = Study("control.scenario_without_animation", "Closed-loop scenario (Sec. X-XI)", ScenarioStudyOptions, compute,
                 write)
