"""The 3D view of the report as a :class:`~sixplusthree.study.Study`: :data:`SCENE`
(``view.scene``) draws the closed-loop robot with meshcat at the reference position
p = (0, 0, 350) mm and the set's beta, for each orientation of ``poses_rpy_deg``; it writes the
first scene as one self-contained ``scene.html`` (no server) and, when headless Chromium is on
the machine, a screenshot ``view_<pose>.png`` per orientation, with the limit and collision
violations of each pose in the summary and ``report.md``.
"""

from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..errors import InputError
from ..io import OutputSet
from ..study import Study

if TYPE_CHECKING:
    from ..model.loading import Robot


@dataclass(frozen=True)
class SceneStudyOptions:
    """Orientations to draw (roll, pitch, yaw in deg, Q = Rz(yaw) Ry(pitch) Rx(roll)) and the
    screenshot window (width, height in pixels)."""

    poses_rpy_deg: tuple = ((0.0, 0.0, 0.0),)
    window: tuple[int, int] = (1000, 750)

    def validate(self) -> None:
        """InputError for no pose, a pose that is not three finite angles within +-360 deg, or a
        window outside [100, 4000] pixels."""
        if len(self.poses_rpy_deg) == 0:
            raise InputError("poses_rpy_deg: need at least one orientation")
        for rpy in self.poses_rpy_deg:
            a = np.asarray(rpy, dtype=float)
            if a.shape != (3,) or not np.all(np.isfinite(a)) or np.any(np.abs(a) > 360.0):
                raise InputError(f"poses_rpy_deg: {list(rpy)!r} must be three finite angles within +-360 deg")
        w, h = self.window
        if not (100 <= int(w) <= 4000 and 100 <= int(h) <= 4000):
            raise InputError(f"window: {w} x {h} pixels outside [100, 4000]")


@dataclass
class SceneResult:
    """The scene HTML of the first pose, the PNG screenshots by file name (empty without
    Chromium) and the run's summary."""

    html: str
    shots: dict[str, bytes] = field(repr=False)
    summary_: dict = field(default_factory=dict)
    lines: list[str] = field(default_factory=list)

    def summary(self) -> dict:
        """``scene_html``, ``position_m``, ``beta_rad``, the ``screenshots`` (pose, rpy_rad, file),
        the Chromium used (or None) and the ``violations`` per pose."""
        return self.summary_


def _pose_label(rpy) -> str:
    return "reference" if not any(rpy) else "rpy_" + "_".join(f"{v:g}" for v in rpy)


def compute_scene(robot: Robot, options: SceneStudyOptions, progress: bool = False) -> SceneResult:
    """Draw every pose (the scene and, with Chromium, its screenshot) and check its limits."""
    import pinocchio as pin

    from ..geometry import REFERENCE_POSITION
    from ..model.configuration import configuration_from_pose
    from ..progress import progress_bar
    from .scene import RobotScene, SceneOptions
    from .screenshot import find_chromium, screenshot_html

    beta = np.array(robot.params.redundancy.beta)
    w, h = options.window
    chromium = find_chromium()
    shots, files, violations = [], {}, {}
    scene_html = None
    poses = [tuple(float(v) for v in rpy) for rpy in options.poses_rpy_deg]
    for k, rpy in enumerate(progress_bar(poses, progress, "views", unit="pose")):
        q = configuration_from_pose(robot, REFERENCE_POSITION.copy(), pin.rpy.rpyToMatrix(np.radians(rpy)), beta)
        label = _pose_label(rpy)
        with RobotScene(robot, SceneOptions(aspect=w / h)) as scene:
            st = scene.show(q)
            html = scene.static_html()
        violations[label] = [f"{v.kind}: {v.message}" for v in st.violations]
        if k == 0:
            scene_html = html
        if chromium is not None:
            name = f"view_{label}.png"
            with tempfile.TemporaryDirectory(prefix="sixplusthree-view-") as tmp:
                png = Path(tmp) / name
                screenshot_html(html, png, window=(w, h), chromium=chromium)
                files[name] = png.read_bytes()
            shots.append({"pose": label, "rpy_rad": [math.radians(v) for v in rpy], "file": name})
    s = {
        "scene_html": "scene.html",
        "position_m": REFERENCE_POSITION.tolist(),
        "beta_rad": np.asarray(beta, dtype=float).tolist(),
        "screenshots": shots,
        "chromium": chromium,
        "violations": violations,
    }
    return SceneResult(scene_html, files, s)


def write_scene(result: SceneResult, out: OutputSet) -> None:
    """``scene.html``, the screenshots and ``report.md`` through ``out``."""
    s = result.summary_
    out.write("scene.html", result.html)
    for name, data in result.shots.items():
        out.write(name, data)
    lines = [
        "## 3D view",
        "",
        f"The closed-loop robot at p = (0, 0, 350) mm, beta = ({', '.join(f'{b:.1f}' for b in np.degrees(s['beta_rad']))}) deg, drawn by "
        f"meshcat: [open the interactive scene]({s['scene_html']}) (one self-contained HTML file, no server).",
        "",
    ]
    if not s["screenshots"]:
        lines.append("No screenshot: headless Chromium was not found on this machine.")
    for sh in s["screenshots"]:
        bad = s["violations"][sh["pose"]]
        rpy = ", ".join(f"{math.degrees(v):g}" for v in sh["rpy_rad"])
        lines += [f"![{sh['pose']}, roll-pitch-yaw ({rpy}) deg]({sh['file']})", "",
                  f"{sh['pose']}: " + ("no violation" if not bad else "; ".join(bad)), ""]
    out.write("report.md", "\n".join(lines) + "\n")


SCENE = Study("view.scene", "3D view (meshcat)", SceneStudyOptions, compute_scene, write_scene)
