"""meshcat scenes of the closed-loop robot: one configuration or an animated trajectory.

:class:`RobotScene` draws the URDF's visual geometry with Pinocchio's ``MeshcatVisualizer`` at a
*closed* configuration (from ``model.assembly``), plus the overlays of :class:`SceneOptions`:
base and platform triads, the six Plücker lines of Section IV coloured by their closeness to a
type II singularity (:mod:`.overlays`), and magenta sleeves around the links that collide or
violate a joint limit. It serves the scene on meshcat's local server (offline), exports it as
one self-contained HTML page (``static_html``), and carries an animation in both.

Scene layout under ``/meshcat``: ``robot/visuals/<geometry>`` (Pinocchio), ``overlays/frames``,
``overlays/plucker/<leg>_<set>/level<k>``, ``overlays/highlight/<collision geometry>``,
``overlays/ground``. The whole ``/meshcat`` tree is shifted by minus the camera target, because
meshcat 0.3.2 has no camera-target command (its orbit controls always look at the world origin).

The per-frame computation (:func:`frame_state`) and the camera fit (:func:`fit_camera`) are pure.
Units: metres, radians.
"""

from __future__ import annotations

import contextlib
import io
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import coal
import numpy as np
import pinocchio as pin

with warnings.catch_warnings():  # meshcat 0.3.2 imports zmq.eventloop.ioloop (DeprecationWarning)
    warnings.simplefilter("ignore", DeprecationWarning)
    import meshcat
    import meshcat.geometry as mg
    from meshcat.animation import Animation
    from pinocchio.visualize import MeshcatVisualizer

from ..model.feasibility import FeasibilityChecker, Violation
from . import overlays as ov

if TYPE_CHECKING:
    from ..model.loading import Robot

ROBOT_NODE = "robot"
OVERLAY_NODE = "overlays"
VFOV_DEG = 75.0  # meshcat's default camera: THREE.PerspectiveCamera(75, ...)
HIGHLIGHT_COLOUR = 0xFF00FF  # magenta sleeves on offending links
HIGHLIGHT_PAD = 0.002  # m added to the collision radius of a sleeve
CLOSENESS_LEVELS = 11  # colour bins of the Plücker lines (visibility-animated)
Y_TO_Z = np.array([[1.0, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]])  # Rx(90 deg): three.js cylinder axis y -> coal's z


@dataclass
class SceneOptions:
    """What to draw. Lengths in m, angles in rad."""

    plucker: bool = True  # the six Plücker lines of Section IV
    violations: bool = True  # highlight colliding links and joint-limit violations
    frames: bool = True  # base and platform triads
    ground: bool = True  # light 10 cm grid on z = 0
    closeness: ov.ClosenessFunction | None = None  # None: overlays.default_closeness()
    line_half_length: float = 0.12  # how far each Plücker line is drawn beyond its joint(s)
    line_radius: float = 0.0025
    camera_azimuth: float = np.deg2rad(-30.0)  # camera direction seen from the target, about z from +x
    camera_elevation: float = np.deg2rad(32.0)
    fill: float = 0.9  # fraction of the view the robot may fill
    aspect: float = 4.0 / 3.0  # width / height of the picture the camera is fitted to


# ------------------------------------------------------------------------------------- pure parts
def line_rotation(u: np.ndarray, previous: np.ndarray | None = None) -> np.ndarray:
    """A rotation whose y axis is the unit vector u (three.js cylinders lie along y).

    With ``previous`` (3x3), the smallest rotation that takes previous's y axis to u is applied to
    it, so a sequence of frames turns continuously (no flips in the animation).
    """
    u = np.asarray(u, dtype=float)
    u = u / np.linalg.norm(u)
    if previous is None:
        helper = np.array([0.0, 0.0, 1.0]) if abs(u[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
        x = np.cross(u, helper)
        x /= np.linalg.norm(x)
        z = np.cross(x, u)
        return np.column_stack([x, u, z])
    y0 = previous[:, 1]
    axis = np.cross(y0, u)
    s, c = np.linalg.norm(axis), float(np.dot(y0, u))
    if s < 1e-12:
        if c > 0:
            return previous.copy()
        return line_rotation(u)  # half turn: any axis will do
    return pin.exp3(axis / s * np.arctan2(s, c)) @ previous


def line_segment(line: ov.PluckerLine, geometry, half_length: float) -> tuple[np.ndarray, float]:
    """(centre in m, length in m) of the drawn piece of a Plücker line.

    Set one is drawn symmetric about S_i; set two from beyond S_i to beyond D_i (the line holds
    both points), so each set-two segment shows link i4.
    """
    if line.set == 1:
        return line.point, 2.0 * half_length
    centre = line.point + 0.5 * geometry.l4 * line.direction
    return centre, geometry.l4 + 2.0 * half_length


def geometry_box_corners(gobj: pin.GeometryObject, placement: pin.SE3) -> np.ndarray:
    """The 8 corners (8, 3) in m of a geometry's local bounding box, placed in the base frame."""
    g = gobj.geometry
    g.computeLocalAABB()
    lo, hi = np.array(g.aabb_local.min_), np.array(g.aabb_local.max_)
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    return corners @ placement.rotation.T + placement.translation


def fit_camera(
    points: np.ndarray,
    azimuth: float,
    elevation: float,
    aspect: float = 4.0 / 3.0,
    vfov: float = np.deg2rad(VFOV_DEG),
    fill: float = 0.92,
) -> tuple[np.ndarray, np.ndarray]:
    """(target, offset) of a perspective camera that sees all ``points`` (N, 3), in m.

    The camera looks along -w, w = (cos el cos az, cos el sin az, sin el), z up, from
    target + offset with offset = d w. With the lateral axes (right, up) and the depth axis
    f = -w, a point at lateral (x, y) and depth t about a reference c0 is in view iff
    |x - a| <= tan_h (t + d) and |y - b| <= tan_v (t + d), where (a, b) is the lateral shift of
    the camera and tan_h, tan_v are ``fill`` times the tangents of the half view angles
    (vertical ``vfov``, horizontal from ``aspect``). For each axis the smallest d is
    max_i(x_i / tan_h - t_i) + max_i(-x_i / tan_h - t_i), halved, at a = tan_h (A - B) / 2 (closed
    form); the camera takes the larger of the two, and along the other axis the shift that
    centres the picture (bisection). So the points fill the view as tightly as allowed, centred.
    """
    P = np.asarray(points, dtype=float).reshape(-1, 3)
    c0 = 0.5 * (P.min(axis=0) + P.max(axis=0))
    w = np.array([np.cos(elevation) * np.cos(azimuth), np.cos(elevation) * np.sin(azimuth), np.sin(elevation)])
    f = -w
    right = np.cross(f, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, f)
    tan_v = fill * np.tan(vfov / 2.0)
    tan_h = fill * aspect * np.tan(vfov / 2.0)
    V = P - c0
    x, y, t = V @ right, V @ up, V @ f

    def tightest(z: np.ndarray, tz: float) -> tuple[float, float]:
        A, B = float(np.max(z / tz - t)), float(np.max(-z / tz - t))
        return tz * (A - B) / 2.0, (A + B) / 2.0

    def centred(z: np.ndarray, tz: float, d: float) -> float:
        lo, hi = float(z.min()), float(z.max())
        for _ in range(60):  # max + min of the normalised coordinates decreases with the shift
            s = 0.5 * (lo + hi)
            ndc = (z - s) / (tz * (t + d))
            if ndc.max() + ndc.min() > 0:
                lo = s
            else:
                hi = s
        return 0.5 * (lo + hi)

    a, d_h = tightest(x, tan_h)
    b, d_v = tightest(y, tan_v)
    d = max(d_h, d_v, 0.05)
    if d_h < d:
        a = centred(x, tan_h, d)
    if d_v < d:
        b = centred(y, tan_v, d)
    return c0 + a * right + b * up, d * w


@dataclass
class FrameState:
    """Everything drawn for one configuration (transforms are 4x4, base frame, m)."""

    q: np.ndarray
    visuals: dict[str, np.ndarray]  # visual geometry name -> placement
    platform: np.ndarray  # platform frame placement
    lines: list[ov.PluckerLine]
    line_transforms: dict[str, np.ndarray]  # line name -> cylinder transform (three.js y along line)
    line_levels: dict[str, int]  # line name -> colour bin
    violations: list[Violation]
    highlighted: dict[str, np.ndarray] = field(default_factory=dict)  # collision geometry name -> placement
    points: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))  # extent of the drawing


def frame_state(
    robot: Robot,
    q: np.ndarray,
    options: SceneOptions,
    previous: FrameState | None = None,
    checker: FeasibilityChecker | None = None,
) -> FrameState:
    """Compute the drawing of configuration q (pure: no viewer involved). The violations come
    from ``checker`` (:meth:`FeasibilityChecker.violations`; None: one is built for ``robot``)."""
    model = robot.model
    data = robot.create_data()
    vdata = pin.GeometryData(robot.visual_model)
    cdata = pin.GeometryData(robot.collision_model)
    pin.framesForwardKinematics(model, data, q)
    pin.updateGeometryPlacements(model, data, robot.visual_model, vdata)
    pin.updateGeometryPlacements(model, data, robot.collision_model, cdata)
    visuals = {g.name: vdata.oMg[k].homogeneous.copy() for k, g in enumerate(robot.visual_model.geometryObjects)}
    pts = [geometry_box_corners(g, vdata.oMg[k]) for k, g in enumerate(robot.visual_model.geometryObjects)]
    M = data.oMf[robot.platform_frame]
    p, Q, beta = M.translation.copy(), M.rotation.copy(), np.asarray(q)[robot.redundant_q].copy()

    lines: list[ov.PluckerLine] = []
    line_T: dict[str, np.ndarray] = {}
    levels: dict[str, int] = {}
    if options.plucker:
        lines = ov.plucker_lines(robot.geometry, p, Q, beta, options.closeness)
        for ln in lines:
            centre, length = line_segment(ln, robot.geometry, options.line_half_length)
            prev = previous.line_transforms.get(ln.name) if previous else None
            R = line_rotation(ln.direction, None if prev is None else prev[:3, :3])
            T = np.eye(4)
            T[:3, :3] = R
            T[:3, 3] = centre
            line_T[ln.name] = T
            levels[ln.name] = ov.closeness_level(ln.closeness, CLOSENESS_LEVELS)
            pts.append(np.array([centre - 0.5 * length * ln.direction, centre + 0.5 * length * ln.direction]))

    violations: list[Violation] = []
    highlighted: dict[str, np.ndarray] = {}
    if options.violations:
        violations = (FeasibilityChecker(robot, compiled=False) if checker is None else checker).violations(q)
        cm = robot.collision_model
        geoms: set[int] = set()
        for v in violations:
            if v.kind == "collision":
                geoms.update(v.geometries)
            else:
                geoms.update(k for k, g in enumerate(cm.geometryObjects) if model.frames[g.parentFrame].name in v.frames)
        highlighted = {cm.geometryObjects[k].name: cdata.oMg[k].homogeneous.copy() for k in sorted(geoms)}
    return FrameState(
        q=np.array(q, dtype=float),
        visuals=visuals,
        platform=M.homogeneous.copy(),
        lines=lines,
        line_transforms=line_T,
        line_levels=levels,
        violations=violations,
        highlighted=highlighted,
        points=np.vstack(pts),
    )


def _hex(rgb: Sequence[float]) -> int:
    r, g, b = (int(round(255 * float(np.clip(c, 0, 1)))) for c in rgb[:3])
    return (r << 16) | (g << 8) | b


def _sleeve(gobj: pin.GeometryObject):
    """A meshcat geometry slightly larger than a collision shape, in the shape's own frame, and
    the local transform that aligns it (three.js cylinders are along y, coal's along z)."""
    g = gobj.geometry
    if isinstance(g, coal.Cylinder):
        return mg.Cylinder(2.0 * g.halfLength + 2 * HIGHLIGHT_PAD, g.radius + HIGHLIGHT_PAD), Y_TO_Z
    if isinstance(g, coal.Capsule):
        return mg.Cylinder(2.0 * g.halfLength + 2 * g.radius, g.radius + HIGHLIGHT_PAD), Y_TO_Z
    if isinstance(g, coal.Sphere):
        return mg.Sphere(g.radius + HIGHLIGHT_PAD), np.eye(4)
    if isinstance(g, coal.Box):
        return mg.Box(2.0 * np.asarray(g.halfSide) + 2 * HIGHLIGHT_PAD), np.eye(4)
    g.computeLocalAABB()
    lo, hi = np.array(g.aabb_local.min_), np.array(g.aabb_local.max_)
    T = np.eye(4)
    T[:3, 3] = 0.5 * (lo + hi)
    return mg.Box(hi - lo + 2 * HIGHLIGHT_PAD), T


# ------------------------------------------------------------------------------------- the viewer
class RobotScene:
    """A meshcat viewer (its own local server process) showing one robot. Use as a context manager,
    or call :meth:`close`: it terminates the meshcat server process.
    """

    def __init__(self, robot: Robot, options: SceneOptions | None = None):
        self.robot = robot
        self.options = options or SceneOptions()
        #: what draws the violations of every frame (built once per scene)
        self.checker = FeasibilityChecker(robot, compiled=False) if self.options.violations else None
        self.states: list[FrameState] = []
        self.fps: float | None = None
        self._closed = False
        with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints its URL; the CLI prints its own
            self.vis = meshcat.Visualizer()
        try:
            self.viz = MeshcatVisualizer(robot.model, None, robot.visual_model)
            self.viz.initViewer(viewer=self.vis)
            self.viz.loadViewerModel(rootNodeName=ROBOT_NODE)
            self._style()
        except BaseException:
            self.close()
            raise

    # ------------------------------------------------------------------ life cycle
    @property
    def url(self) -> str:
        """The local address of the viewer page (meshcat serves its own files: works offline)."""
        return self.vis.url()

    def close(self) -> None:
        """Terminate the meshcat server process (idempotent)."""
        if self._closed:
            return
        self._closed = True
        proc = getattr(getattr(self, "vis", None), "window", None)
        proc = getattr(proc, "server_proc", None)
        if proc is not None and proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(timeout=5)
            except Exception:
                proc.kill()
                proc.wait(timeout=5)
        sock = getattr(getattr(self, "vis", None), "window", None)
        sock = getattr(sock, "zmq_socket", None)
        if sock is not None:
            sock.close(linger=0)

    def __enter__(self) -> RobotScene:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def server_process(self):
        """The meshcat server's process (None before it starts)."""
        return self.vis.window.server_proc

    # ------------------------------------------------------------------ drawing
    def _style(self) -> None:
        self.vis["/Background"].set_property("top_color", [1.0, 1.0, 1.0])
        self.vis["/Background"].set_property("bottom_color", [0.86, 0.87, 0.90])
        self.vis["/Grid"].set_property("visible", False)  # 20 m grid at 0.5 m: too coarse here
        self.vis["/Axes"].set_property("visible", False)  # replaced by thicker triads
        o = self.vis[OVERLAY_NODE]
        if self.options.ground:
            o["ground"].set_object(_ground_grid())
        if self.options.frames:
            _triad(o["frames/base"], 0.12, 0.003)
            _triad(o["frames/platform"], 0.08, 0.0025)

    def show(self, q: np.ndarray) -> FrameState:
        """Draw one closed configuration q; the camera is fitted to it. Returns its FrameState."""
        return self.show_trajectory([q])[0]

    def show_trajectory(self, qs: Sequence[np.ndarray], fps: float = 30.0, progress=None) -> list[FrameState]:
        """Draw configurations ``qs`` (closed loops) as an animation at ``fps`` frames per second.

        The static scene (what ``static_html`` shows before :meth:`play`) is the first frame; the
        camera is fitted to all frames. ``progress`` wraps the frame iterator (e.g. tqdm).
        """
        if len(qs) == 0:
            raise ValueError("no configuration to show")
        states: list[FrameState] = []
        it = progress(qs) if progress is not None else qs
        for q in it:
            states.append(frame_state(self.robot, q, self.options, states[-1] if states else None, self.checker))
        self.states = states
        self.fps = float(fps)
        self._create_nodes(states)
        self._set_static(states[0])
        self._set_camera(np.vstack([s.points for s in states]))
        return states

    def _create_nodes(self, states: list[FrameState]) -> None:
        o = self.vis[OVERLAY_NODE]
        o["plucker"].delete()
        o["highlight"].delete()
        used: dict[str, set[int]] = {}
        for s in states:
            for name, lev in s.line_levels.items():
                used.setdefault(name, set()).add(lev)
        for name, levs in used.items():
            for lev in sorted(levs):
                c = (lev + 0.5) / CLOSENESS_LEVELS
                mat = mg.MeshLambertMaterial(color=_hex(ov.closeness_colour(c)))
                length = self._line_length(name)
                o[f"plucker/{name}/level{lev}"].set_object(mg.Cylinder(length, self.options.line_radius), mat)
        self._levels_used = used
        names = sorted({g for s in states for g in s.highlighted})
        cm = self.robot.collision_model
        for gname in names:
            gobj = cm.geometryObjects[cm.getGeometryId(gname)]
            shape, T_local = _sleeve(gobj)
            node = o[f"highlight/{gname}"]
            node["shape"].set_object(shape, mg.MeshLambertMaterial(color=HIGHLIGHT_COLOUR))
            node["shape"].set_transform(T_local)
        self._highlight_names = names

    def _line_length(self, name: str) -> float:
        set_no = int(name.rsplit("set", 1)[1])
        h = self.options.line_half_length
        return 2.0 * h if set_no == 1 else self.robot.geometry.l4 + 2.0 * h

    def _set_static(self, s: FrameState) -> None:
        self.viz.display(s.q)
        o = self.vis[OVERLAY_NODE]
        if self.options.frames:
            o["frames/platform"].set_transform(s.platform)
        for name, T in s.line_transforms.items():
            o[f"plucker/{name}"].set_transform(T)
            for lev in self._levels_used.get(name, ()):
                o[f"plucker/{name}/level{lev}"].set_property("visible", lev == s.line_levels[name])
        for gname in self._highlight_names:
            T = s.highlighted.get(gname)
            node = o[f"highlight/{gname}"]
            node.set_property("visible", T is not None)
            if T is not None:
                node.set_transform(T)

    def _set_camera(self, points: np.ndarray) -> None:
        opt = self.options
        target, offset = fit_camera(points, opt.camera_azimuth, opt.camera_elevation, opt.aspect, fill=opt.fill)
        shift = np.eye(4)
        shift[:3, 3] = -target
        self.vis.set_transform(shift)  # the /meshcat tree: the camera orbits the world origin
        x, y, z = offset
        # /Cameras/default/rotated is turned by +90 deg about x: (x, y, z) world = (x, z, -y) there.
        self.vis["/Cameras/default/rotated/<object>"].set_property("position", [float(x), float(z), float(-y)])
        self.camera_target, self.camera_offset = target, offset

    def play(self, repetitions: int = 1000) -> Animation:
        """Send the animation of the frames drawn by :meth:`show_trajectory` (it then plays on load)."""
        if len(self.states) < 2:
            raise ValueError("an animation needs at least two frames (call show_trajectory first)")
        anim = Animation(default_framerate=self.fps)
        root = self.vis
        for i, s in enumerate(self.states):
            with anim.at_frame(root, i) as f:
                for name, T in s.visuals.items():
                    f[f"{ROBOT_NODE}/visuals/{name}"].set_transform(T)
                if self.options.frames:
                    f[f"{OVERLAY_NODE}/frames/platform"].set_transform(s.platform)
                for name, T in s.line_transforms.items():
                    f[f"{OVERLAY_NODE}/plucker/{name}"].set_transform(T)
                    for lev in self._levels_used.get(name, ()):
                        if len(self._levels_used[name]) > 1:
                            f[f"{OVERLAY_NODE}/plucker/{name}/level{lev}"].set_property(
                                "visible", "boolean", lev == s.line_levels[name]
                            )
                for gname in self._highlight_names:
                    T = s.highlighted.get(gname)
                    node = f[f"{OVERLAY_NODE}/highlight/{gname}"]
                    node.set_property("visible", "boolean", T is not None)
                    if T is not None:
                        node.set_transform(T)
                    else:  # keep the last pose: hidden anyway
                        prev = next((p.highlighted[gname] for p in reversed(self.states[:i]) if gname in p.highlighted), None)
                        nxt = next((p.highlighted[gname] for p in self.states[i:] if gname in p.highlighted), None)
                        node.set_transform(prev if prev is not None else nxt)
        self.vis.set_animation(anim, play=True, repetitions=repetitions)
        return anim

    def static_html(self) -> str:
        """The scene (and its animation, if sent) as one self-contained HTML document, with the legend of its colours
        (:func:`legend_html`) in the lower left corner."""
        page = self.vis.static_html()
        legend = legend_html(self.options)
        return page.replace("</body>", legend + "</body>", 1) if "</body>" in page else page + legend


def legend_html(options: SceneOptions) -> str:
    """The colour key of a scene as an HTML block: the Plücker lines' closeness scale (red 0 singular, yellow,
    green 1 far), the magenta sleeves of offending links, the frame triads and the ground grid; only what the
    scene draws."""
    def swatch(colour: str) -> str:
        return f'<span style="display:inline-block;width:1.6em;height:0.55em;background:{colour};margin-right:0.4em"></span>'

    def rgb(c: float) -> str:
        return "rgb(" + ",".join(str(int(round(255 * v))) for v in ov.closeness_colour(c)) + ")"

    rows = []
    if options.plucker:
        ramp = ", ".join(rgb(c) for c in (0.0, 0.25, 0.5, 0.75, 1.0))
        rows.append('<div><b>Plücker lines</b> (Sec. IV): closeness to the singularity</div>'
                    f'<div><span style="display:inline-block;width:9em;height:0.6em;background:linear-gradient(to right, {ramp})">'
                    '</span></div><div style="display:flex;justify-content:space-between;width:9em">'
                    '<span>0 singular</span><span>1 far</span></div>')
    if options.violations:
        magenta = f"#{HIGHLIGHT_COLOUR:06X}"
        rows.append(f"<div>{swatch(magenta)}link colliding or outside a limit</div>")
    if options.frames:
        rows.append(f"<div>{swatch('#E02020')}x {swatch('#20B040')}y {swatch('#2050E0')}z: base and platform frames</div>")
    if options.ground:
        rows.append(f"<div>{swatch('#B8BCC4')}ground grid, 10 cm</div>")
    if not rows:
        return ""
    return ('<div id="sixplusthree-legend" style="position:fixed;left:12px;bottom:12px;z-index:10;padding:6px 9px;'
            'background:rgba(255,255,255,0.88);border:1px solid #c8ccd2;border-radius:4px;'
            'font:12px/1.45 system-ui,sans-serif;color:#1d232a">' + "".join(rows) + "</div>")


def _triad(node, length: float, radius: float) -> None:
    """Three cylinders along x (red), y (green), z (blue) from the node's origin."""
    for k, (axis, colour) in enumerate(zip("xyz", (0xE02020, 0x20B040, 0x2050E0))):
        T = np.eye(4)
        d = np.eye(3)[k]
        T[:3, :3] = line_rotation(d)
        T[:3, 3] = 0.5 * length * d
        node[axis].set_object(mg.Cylinder(length, radius), mg.MeshLambertMaterial(color=colour))
        node[axis].set_transform(T)


def _ground_grid(half_size: float = 0.6, step: float = 0.1):
    """Light grey line grid on z = 0 (m)."""
    ticks = np.arange(-half_size, half_size + 1e-9, step)
    segs = []
    for t in ticks:
        segs += [[t, -half_size, 0.0], [t, half_size, 0.0], [-half_size, t, 0.0], [half_size, t, 0.0]]
    P = np.array(segs, dtype=np.float32).T
    return mg.LineSegments(mg.PointsGeometry(P), mg.LineBasicMaterial(color=0xB8BCC4))
