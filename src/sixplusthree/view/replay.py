"""The meshcat replay of a simulated run, and the scenario study with it.

:func:`animation_html` rebuilds the closed-loop configurations of a logged run from its motor
angles and returns a self-contained meshcat HTML animation. :data:`SCENARIO` is the study of the
``simulate`` command and of the report: :data:`sixplusthree.control.study.SCENARIO` plus, when
``ScenarioOptions.animation``, ``animation.html`` (and the summary key ``animation``).
:data:`TEACH` is the same for the teach-and-replay study (:data:`sixplusthree.path.teach.TEACH`):
the animation of the taught run.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from ..control import study as control_study
from ..control.study import ScenarioRun, ScenarioStudyOptions
from ..path import teach
from ..simulation.plant import ClosedAssembly
from ..study import Study

if TYPE_CHECKING:
    from ..control.scenarios import ScenarioResult
    from ..io import OutputSet
    from ..model.loading import Robot


def animation_html(robot: Robot, res: ScenarioResult, fps: float = 30.0) -> str:
    """Self-contained meshcat HTML of the motion (``view.scene.RobotScene``), frames at ``fps``
    (per second) rebuilt from the logged motor angles (closed loops, whatever the plant)."""
    from .scene import RobotScene, SceneOptions

    dt = float(res.t[1] - res.t[0])
    every = max(1, int(round(1.0 / (fps * dt))))
    asm = ClosedAssembly(robot, res.q0)
    qs = []
    for k, th in enumerate(res.theta):  # every period: the warm start of the FK must stay close
        q = asm.update(th, check=k % every == 0)
        if k % every == 0:
            qs.append(q.copy())
    with RobotScene(robot, SceneOptions(violations=False)) as scene:
        scene.show_trajectory(qs, fps=1.0 / (every * dt))
        scene.play()
        return scene.static_html()


@dataclass
class AnimatedRun:
    """A scenario run and, when asked for, its animation (HTML text)."""

    run: ScenarioRun
    html: str | None = None

    def summary(self) -> dict:
        """The run's summary, with ``animation`` naming the HTML file when there is one."""
        s = self.run.summary()
        if self.html is not None:
            s["animation"] = "animation.html"
        return s


def compute(robot: Robot, options: ScenarioStudyOptions, progress: bool = False) -> AnimatedRun:
    """The control study's compute, then the animation when ``options.run.animation``."""
    run = control_study.compute(robot, options, progress)
    html = animation_html(robot, run.result, options.run.animation_fps) if options.run.animation else None
    return AnimatedRun(run, html)


def write(result: AnimatedRun, out: OutputSet) -> None:
    """The control study's files and ``animation.html``."""
    control_study.write(result.run, out)
    if result.html is not None:
        out.write("animation.html", result.html)


#: the scenario study of the ``simulate`` command and of the report
SCENARIO = Study("control.scenario", "Closed-loop scenario (Sec. X-XI)", ScenarioStudyOptions, compute, write)


@dataclass
class AnimatedLesson:
    """A teach-and-replay run (:class:`~sixplusthree.path.teach.TeachResult`) and, when asked for,
    the animation of its taught run (HTML text)."""

    lesson: teach.TeachResult
    html: str | None = None

    def summary(self) -> dict:
        """The lesson's summary, with ``animation`` naming the HTML file when there is one."""
        s = self.lesson.summary()
        if self.html is not None:
            s["animation"] = "animation.html"
        return s


def compute_teach(robot: Robot, options: teach.TeachOptions, progress: bool = False) -> AnimatedLesson:
    """The teach-and-replay study's compute, then the animation of the taught run when
    ``options.animation``."""
    r = teach.compute(robot, options, progress)
    html = animation_html(robot, teach.taught_run(r), options.animation_fps) if options.animation else None
    return AnimatedLesson(r, html)


def write_teach(result: AnimatedLesson, out: OutputSet) -> None:
    """The teach-and-replay study's files and ``animation.html``."""
    teach.write(result.lesson, out)
    if result.html is not None:
        out.write("animation.html", result.html)


#: the teach-and-replay study of ``simulate teach`` and ``path teach``
TEACH = Study("path.teach", "Teach and replay (Sec. X-B, X-C, Video-2)", teach.TeachOptions, compute_teach, write_teach)
