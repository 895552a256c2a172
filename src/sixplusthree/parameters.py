"""Robot parameters: dataclasses loaded from the YAML parameter sets shipped in the package.

All values are SI (m, rad, kg, kg m^2, N m). A parameter set is named (``prototype``,
``paper_workspace``) or is a path to a user's YAML file of the same schema. Every key is
required; unknown keys are rejected, so a typo cannot silently fall back to a default.

This module is the schema: the dataclasses, the physical bounds of :data:`BOUNDS` every value
is type- and range-checked against before use, and the set's ``name``, an identifier
(:data:`NAME_PATTERN`) because it becomes a file name. Reading the file itself (hostile input
until checked: size, encoding, duplicate keys, aliases) is :mod:`sixplusthree.parameter_files`.
"""

from __future__ import annotations

import math
import re
import warnings
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

from .errors import ParameterError, short_repr
from .parameter_files import read_parameter_text, resolve_path, safe_yaml_load

DEFAULT_SET = "prototype"

MAX_COUNTERWEIGHTS = 8  # per leg
NAME_PATTERN = re.compile(r"[A-Za-z][A-Za-z0-9_-]{0,63}")  # becomes urdf/<name>.urdf

# Physical bounds (SI) of the numbers of a parameter set: (low, high, unit). A value outside is
# a ParameterError that names the key and the range; within them every derived number of the
# URDF (inertia tensors, sphere radii, origins) stays finite and meaningful.
BOUNDS = {
    "length": (1e-4, 10.0, "m"),  # geometry lengths, link and tube radii, motor and gripper sizes
    "mass": (1e-6, 1e3, "kg"),
    "rotor_inertia": (1e-9, 10.0, "kg m^2"),
    "torque": (1e-6, 1e4, "N m"),
    "velocity": (1e-3, 1e4, "rad/s"),
    "distance": (0.0, 10.0, "m"),  # non-negative distances (min_S_to_axis1, safety_distance)
    "coordinate": (-10.0, 10.0, "m"),  # platform_min_z, counterweight positions
    "motor_offset": (0.0, 0.5, "m"),  # motor.plane_offset: within the bracket of link i1
    "encoder_counts": (1, 1 << 31, "counts per turn"),
    # per_leg: corrections of a built robot to the symmetric geometry (a careful build leaves about
    # 1 mm and 0.5 deg; the bounds allow 50 mm and 0.2 rad so a wrong unit, mm for m, is caught)
    "deviation": (-0.05, 0.05, "m"),
    "tilt": (-0.2, 0.2, "rad"),
    "encoder_zero": (-math.pi, math.pi, "rad"),
}

@dataclass(frozen=True)
class Geometry:
    """Lengths of Fig. 2 / Sec. VII (m) and the angle alpha of link i1 with the base (rad)."""

    R_b: float
    R_p: float
    l_e1: float
    l2: float
    l3: float
    l4: float
    l5: float
    l6: float
    l7: float
    alpha: float
    alpha_reading: str  # "outward" (conventions.md default) or "inward"


@dataclass(frozen=True)
class Redundancy:
    """How the redundant angles beta_i are resolved (rad)."""

    mode: str  # "fixed" or "gripper"
    beta: tuple[float, float, float]
    beta_limits: tuple[float, float]


@dataclass(frozen=True)
class Gripper:
    """The gripper of Sec. VIII: delta_1 = A (1/2 + cos beta_1), delta_3 = A (1/2 - cos beta_3), eq. (40)."""

    A: float
    legs: tuple[int, int]
    beta_2: float
    closing_azimuth: float
    pivot_height: float
    jaw_length: float
    crank_mass: float
    jaw_mass: float


@dataclass(frozen=True)
class Limits:
    """Joint and interference limits of Sec. VII-A (m, rad)."""

    spherical_range: float
    spherical_angle_convention: str
    min_S_to_axis1: float
    s2_s7_angle: tuple[float, float]
    link_radius: float
    safety_distance: float
    platform_min_z: float
    platform_body: str  # PLATFORM_BODIES: the platform's collision bodies between its revolutes
    platform_plate: PlatformPlate | None  # an optional disc under the platform

    @property
    def platform_model(self) -> str:
        """The platform's collision bodies in one string: "spokes", "spokes + plate r 80 mm, t 6 mm"."""
        pl = self.platform_plate
        return self.platform_body + ("" if pl is None else f" + plate r {pl.radius * 1e3:g} mm, t {pl.thickness * 1e3:g} mm")


#: collision bodies of the platform: none (only links i4 and the gripper), spokes (the platform
#: centre to each revolute centre d_i), triangle (a bar between each two d_i)
PLATFORM_BODIES = ("none", "spokes", "triangle")


@dataclass(frozen=True)
class PlatformPlate:
    """A disc under the platform (collision body): radius and thickness (m)."""

    radius: float
    thickness: float


@dataclass(frozen=True)
class Motor:
    """Direct-drive actuator data (Sec. IX); the rotor inertia becomes the joint armature."""

    model: str
    mass: float
    rotor_inertia: float
    torque_continuous: float
    torque_peak: float
    velocity_limit: float
    encoder_counts: int
    radius: float
    thickness: float
    plane_offset: float  # m, gap between the five-bar plane and the near face of motors i2, i3


@dataclass(frozen=True)
class Counterweight:
    """A point-like counterweight on ``link`` at ``position`` (m) along the link axis from its joint."""

    link: str
    position: float
    mass: float


@dataclass(frozen=True)
class Inertia:
    """Link masses (kg); tensors follow from tubes of radius ``tube_radius`` and the link lengths."""

    tube_radius: float
    link1: float
    link2: float
    link3: float
    link4: float
    link5: float
    link6: float
    platform: float
    counterweights: tuple[Counterweight, ...]


@dataclass(frozen=True)
class Dynamics:
    """Identified dynamic parameters (``sixplusthree identify estimate``) that replace the
    URDF's: per body its ten dynamic parameters in Pinocchio's order [m (kg), m c (kg m) x3,
    I at the joint frame origin (kg m^2): xx, xy, yy, xz, yz, zz], the nine rotor inertias
    (kg m^2, the motor joints' armature) and the nine motor frictions (Coulomb N m, viscous
    N m s/rad; recorded, used by the identification commands)."""

    bodies: tuple[tuple[str, tuple[float, ...]], ...]
    rotor_inertia: tuple[float, ...]
    coulomb: tuple[float, ...]
    viscous: tuple[float, ...]


@dataclass(frozen=True)
class PerLeg:
    """Corrections of one built robot to the symmetric geometry of :class:`Geometry`, per leg
    (leg 1, 2, 3): the deviation form, so that a set without them is the nominal robot.

    ``F_offset`` (3, 3) m moves the footprint point F_i (base frame); ``e1_tilt`` (3, 2) rad turns
    the first actuated axis e_i1 (and with it the coaxial axis e_i2 and u_i, which stay
    orthonormal to it) by the rotation vector ``a u_i + b e_i2`` at theta_i1 = 0; ``l_e1`` and
    ``l2``..``l7`` (3,) m are added to the link lengths; ``d_offset`` (3, 2) m moves the platform
    revolute centre d_i in the platform plane (platform frame); ``encoder_zero`` (9,) rad is the
    reading of each encoder when its joint is at the model's zero (motor order of eq. 17):
    joint angle = reading - encoder_zero (:meth:`sixplusthree.geometry.RobotGeometry.joint_angles`).

    Optional (absent: zero, the keys of the first per-leg files): ``e2_tilt`` (3,) rad tilts the
    coaxial five-bar axis e_i2 towards e_i1 (e_i2 = cos g e_i2' + sin g e_i1 with e_i2' the axis
    perpendicular to e_i1; the five-bar plane is the plane normal to e_i2 through F_i and its
    angles are measured from e_i1 projected on that plane); ``S_offset`` (3,) m puts the centre of
    the spherical joint S_i off the five-bar plane, along e_i2; ``d_axis_tilt`` (3, 2) rad turns
    the axis of the platform revolute i4 (and the direction beta_i = 0) in the platform frame by
    the rotation vector ``a rho_i + b t_i`` (rho_i the outward radial direction of d_i, t_i =
    z' x rho_i); ``d_offset_z`` (3,) m moves d_i off the platform plane (along z').
    """

    F_offset: tuple[tuple[float, float, float], ...]
    e1_tilt: tuple[tuple[float, float], ...]
    l_e1: tuple[float, float, float]
    l2: tuple[float, float, float]
    l3: tuple[float, float, float]
    l4: tuple[float, float, float]
    l5: tuple[float, float, float]
    l6: tuple[float, float, float]
    l7: tuple[float, float, float]
    d_offset: tuple[tuple[float, float], ...]
    encoder_zero: tuple[float, ...]
    e2_tilt: tuple[float, float, float] = (0.0, 0.0, 0.0)
    S_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    d_axis_tilt: tuple[tuple[float, float], ...] = ((0.0, 0.0), (0.0, 0.0), (0.0, 0.0))
    d_offset_z: tuple[float, float, float] = (0.0, 0.0, 0.0)


PER_LEG_LENGTHS = ("l_e1", "l2", "l3", "l4", "l5", "l6", "l7")
#: per_leg keys that may be absent (zero): the five-bar axis tilt, the spherical-joint offset, the
#: platform revolute's axis tilt and its offset off the platform plane
PER_LEG_OPTIONAL = ("e2_tilt", "S_offset", "d_axis_tilt", "d_offset_z")


@dataclass(frozen=True)
class Jig:
    """The reference configuration the calibration jig of Sec. X imposes on all nine DOF:
    platform position (m), roll-pitch-yaw (rad, conventions.md) and the redundant angles (rad)."""

    position: tuple[float, float, float]
    rpy: tuple[float, float, float]
    beta: tuple[float, float, float]


@dataclass(frozen=True)
class RobotParameters:
    """One validated parameter set (SI units): geometry (Fig. 2), redundancy, gripper (None
    without one), limits (Sec. VII-A), motor, inertia, the source of every number (``sources``)
    and the file it came from."""

    name: str
    description: str
    geometry: Geometry
    redundancy: Redundancy
    gripper: Gripper | None
    limits: Limits
    motor: Motor
    inertia: Inertia
    sources: dict[str, str]
    source_path: str  # where the set was read from
    per_leg: PerLeg | None = None  # corrections of a built robot (absent: the symmetric robot)
    jig: Jig | None = None  # the calibration jig's reference configuration (Sec. X)
    dynamics: Dynamics | None = None  # optional identified dynamic parameters (replace the URDF's)

    @property
    def has_gripper(self) -> bool:
        """True when the set describes the gripper (Sec. IX)."""
        return self.gripper is not None

    def design_warnings(self) -> list[str]:
        """Design conditions that are not errors but that a designer must hear of."""
        g = self.geometry
        out = []
        if not g.l4 < 0.75 * g.R_p:
            out.append(
                f"l4 = {g.l4} m violates the set-one design condition l4 < 3/4 R_p = {0.75 * g.R_p} m "
                "(eq. 35): a straight line may meet all three cylinders of radius l4, so set-one "
                "type II singularities (three coplanar lines along n) are possible"
            )
        return out


_TOP_KEYS = ("name", "description", "geometry", "redundancy", "gripper", "limits", "motor", "inertia", "sources")
_OPTIONAL_TOP_KEYS = ("per_leg", "jig", "dynamics")
_LINK_MASS_KEYS = ("link1", "link2", "link3", "link4", "link5", "link6", "platform")


def _check_keys(section: str, data: Any, expected: tuple[str, ...], optional: tuple[str, ...] = ()) -> dict:
    if not isinstance(data, dict):
        raise ParameterError(f"parameter section '{section}' must be a mapping, got {type(data).__name__}")
    missing = [k for k in expected if k not in data and k not in optional]
    unknown = [k for k in data if k not in expected]
    if missing:
        raise ParameterError(f"missing key(s) in '{section}': {', '.join(missing)}")
    if unknown:
        raise ParameterError(
            f"unknown key(s) in '{section}': {', '.join(map(str, unknown))} (allowed: {', '.join(expected)})"
        )
    return data


def _number(section: str, key: str, value: Any, positive: bool = False, nonnegative: bool = False,
            bound: str | None = None) -> float:
    """A finite float; ``bound`` names a row of :data:`BOUNDS` (inclusive range)."""
    where = f"{section}.{key}"
    if isinstance(value, str):
        hint = ""
        try:
            float(value)
            hint = " (YAML reads an exponent without a dot and a sign as text: write e.g. 1.0e+3, 1.0e-3)"
        except ValueError:
            pass
        raise ParameterError(f"{where} must be a finite number, got the text {short_repr(value)}{hint}")
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(f"{where} must be a finite number, got {type(value).__name__} {short_repr(value)}")
    try:
        v = float(value)
    except OverflowError:
        raise ParameterError(f"{where} = {short_repr(value)} is too large for a float") from None
    if not math.isfinite(v):
        raise ParameterError(f"{where} must be a finite number, got {value!r}")
    if positive and not v > 0:
        raise ParameterError(f"{where} must be positive, got {value!r}")
    if nonnegative and v < 0:
        raise ParameterError(f"{where} must be non-negative, got {value!r}")
    if bound is not None:
        lo, hi, unit = BOUNDS[bound]
        if not lo <= v <= hi:
            raise ParameterError(f"{where} = {v:.6g} {unit} is out of the allowed range [{lo:g}, {hi:g}] {unit}")
    return v


def _angle(section: str, key: str, value: Any, lo: float, hi: float) -> float:
    v = _number(section, key, value)
    if not lo <= v <= hi:
        raise ParameterError(
            f"{section}.{key} = {v!r} rad is out of range [{lo:.6g}, {hi:.6g}] rad "
            f"([{math.degrees(lo):.6g}, {math.degrees(hi):.6g}] deg)"
        )
    return v


def _field_names(cls) -> tuple[str, ...]:
    return tuple(f.name for f in fields(cls))


def _geometry(d: Any) -> Geometry:
    d = _check_keys("geometry", d, _field_names(Geometry))
    vals = {k: _number("geometry", k, d[k], positive=True, bound="length")
            for k in _field_names(Geometry) if k not in ("alpha", "alpha_reading")}
    alpha = _angle("geometry", "alpha", d["alpha"], math.pi / 2, math.pi)
    reading = d["alpha_reading"]
    if not isinstance(reading, str) or reading not in ("outward", "inward"):
        raise ParameterError(f"geometry.alpha_reading = {reading!r}; allowed: 'outward', 'inward'")
    g = Geometry(**vals, alpha=alpha, alpha_reading=reading)
    # The five-bar (F, elbow E, G, H) must assemble: link i5 must span the distance between
    # G (on the extension i7 of link i3) and H (tip of link i6) for some pair of input angles,
    # i.e. the quadrilateral inequality |l_a - l_b| <= |G - H| <= l_a + l_b over the reachable set.
    # |F - G| ranges over [|l2 - l7|, l2 + l7]; H lies on a circle of radius l6 around F.
    reach_lo = max(0.0, abs(g.l2 - g.l7) - g.l6, g.l6 - (g.l2 + g.l7))
    reach_hi = g.l2 + g.l7 + g.l6
    if not reach_lo <= g.l5 <= reach_hi:
        raise ParameterError(
            f"the five-bar cannot close: l5 = {g.l5} m must lie in [{reach_lo:.6g}, {reach_hi:.6g}] m "
            f"(from l2 = {g.l2}, l6 = {g.l6}, l7 = {g.l7})"
        )
    if g.R_p >= g.R_b + g.l2 + g.l3 + g.l4 + g.l_e1:
        raise ParameterError(f"geometry.R_p = {g.R_p} m is too large for the legs to reach the platform")
    return g


def _pair(section: str, key: str, v: Any) -> tuple[float, float]:
    if not isinstance(v, (list, tuple)) or len(v) != 2:
        raise ParameterError(f"{section}.{key} must be a list [low, high], got {short_repr(v)}")
    lo, hi = (_number(section, key, x) for x in v)
    if not lo < hi:
        raise ParameterError(f"{section}.{key} must have low < high, got {v!r}")
    return lo, hi


def _redundancy(d: Any) -> Redundancy:
    d = _check_keys("redundancy", d, _field_names(Redundancy))
    if not isinstance(d["mode"], str) or d["mode"] not in ("fixed", "gripper"):
        raise ParameterError(f"redundancy.mode = {short_repr(d['mode'])}; allowed: 'fixed', 'gripper'")
    beta = d["beta"]
    if not isinstance(beta, (list, tuple)) or len(beta) != 3:
        raise ParameterError(f"redundancy.beta must be a list of 3 angles (rad), got {short_repr(beta)}")
    lo, hi = _pair("redundancy", "beta_limits", d["beta_limits"])
    if lo < -math.pi or hi > math.pi:
        raise ParameterError(f"redundancy.beta_limits = {d['beta_limits']!r} must lie within [-pi, pi] rad")
    b = tuple(_angle("redundancy", f"beta[{i}]", x, lo, hi) for i, x in enumerate(beta))
    return Redundancy(mode=d["mode"], beta=b, beta_limits=(lo, hi))


def _gripper(d: Any) -> Gripper | None:
    if d is None:
        return None
    d = _check_keys("gripper", d, _field_names(Gripper))
    legs = d["legs"]
    if not isinstance(legs, list) or [type(x) for x in legs] != [int, int] or legs != [1, 3]:
        raise ParameterError(f"gripper.legs = {short_repr(legs)}; the gripper of eq. (40) is driven by legs [1, 3]")
    return Gripper(
        A=_number("gripper", "A", d["A"], positive=True, bound="length"),
        legs=(1, 3),
        beta_2=_angle("gripper", "beta_2", d["beta_2"], 0.0, math.pi),
        closing_azimuth=_angle("gripper", "closing_azimuth", d["closing_azimuth"], -math.pi, math.pi),
        pivot_height=_number("gripper", "pivot_height", d["pivot_height"], positive=True, bound="length"),
        jaw_length=_number("gripper", "jaw_length", d["jaw_length"], positive=True, bound="length"),
        crank_mass=_number("gripper", "crank_mass", d["crank_mass"], positive=True, bound="mass"),
        jaw_mass=_number("gripper", "jaw_mass", d["jaw_mass"], positive=True, bound="mass"),
    )


def _limits(d: Any) -> Limits:
    d = _check_keys("limits", d, _field_names(Limits))
    body = d["platform_body"]
    if not isinstance(body, str) or body not in PLATFORM_BODIES:
        raise ParameterError(f"limits.platform_body = {short_repr(body)}; allowed: {', '.join(PLATFORM_BODIES)}")
    plate = d["platform_plate"]
    if plate is not None:
        plate = _check_keys("limits.platform_plate", plate, ("radius", "thickness"))
        plate = PlatformPlate(
            radius=_number("limits.platform_plate", "radius", plate["radius"], positive=True, bound="length"),
            thickness=_number("limits.platform_plate", "thickness", plate["thickness"], positive=True, bound="length"))
    conv = d["spherical_angle_convention"]
    if not isinstance(conv, str) or conv != "link3_link4":
        raise ParameterError(f"limits.spherical_angle_convention = {conv!r}; allowed: 'link3_link4'")
    s27 = _pair("limits", "s2_s7_angle", d["s2_s7_angle"])
    if s27[0] < 0 or s27[1] > math.pi:
        raise ParameterError(f"limits.s2_s7_angle = {d['s2_s7_angle']!r} must lie within [0, pi] rad")
    return Limits(
        spherical_range=_angle("limits", "spherical_range", d["spherical_range"], 0.0, math.pi),
        spherical_angle_convention=conv,
        min_S_to_axis1=_number("limits", "min_S_to_axis1", d["min_S_to_axis1"], nonnegative=True, bound="distance"),
        s2_s7_angle=s27,
        link_radius=_number("limits", "link_radius", d["link_radius"], positive=True, bound="length"),
        safety_distance=_number("limits", "safety_distance", d["safety_distance"], nonnegative=True, bound="distance"),
        platform_min_z=_number("limits", "platform_min_z", d["platform_min_z"], bound="coordinate"),
        platform_body=body,
        platform_plate=plate,
    )


def _motor(d: Any) -> Motor:
    d = _check_keys("motor", d, _field_names(Motor))
    counts = d["encoder_counts"]
    lo, hi, _ = BOUNDS["encoder_counts"]
    if isinstance(counts, bool) or not isinstance(counts, int) or not lo <= counts <= hi:
        raise ParameterError(f"motor.encoder_counts must be a positive integer (at most {hi}), got {short_repr(counts)}")
    if not isinstance(d["model"], str):
        raise ParameterError(f"motor.model must be a string, got {short_repr(d['model'])}")
    kinds = {"mass": "mass", "rotor_inertia": "rotor_inertia", "torque_continuous": "torque", "torque_peak": "torque",
             "velocity_limit": "velocity", "radius": "length", "thickness": "length"}
    nums = {k: _number("motor", k, d[k], positive=True, bound=kinds[k]) for k in kinds}
    nums["plane_offset"] = _number("motor", "plane_offset", d["plane_offset"], nonnegative=True, bound="motor_offset")
    if nums["torque_continuous"] > nums["torque_peak"]:
        raise ParameterError("motor.torque_continuous must not exceed motor.torque_peak")
    return Motor(model=d["model"], encoder_counts=counts, **nums)


def _inertia(d: Any) -> Inertia:
    keys = ("tube_radius",) + _LINK_MASS_KEYS + ("counterweights",)
    d = _check_keys("inertia", d, keys)
    masses = {}
    for k in _LINK_MASS_KEYS:
        sub = _check_keys(f"inertia.{k}", d[k], ("mass",))
        masses[k] = _number(f"inertia.{k}", "mass", sub["mass"], positive=True, bound="mass")
    cws = []
    if not isinstance(d["counterweights"], list):
        raise ParameterError(f"inertia.counterweights must be a list, got {type(d['counterweights']).__name__}")
    if len(d["counterweights"]) > MAX_COUNTERWEIGHTS:
        raise ParameterError(f"inertia.counterweights has {len(d['counterweights'])} entries; at most {MAX_COUNTERWEIGHTS} per leg")
    for j, c in enumerate(d["counterweights"]):
        c = _check_keys(f"inertia.counterweights[{j}]", c, ("link", "position", "mass"))
        if not isinstance(c["link"], str) or c["link"] not in ("link2", "link3", "link5", "link6"):
            raise ParameterError(
                f"inertia.counterweights[{j}].link = {short_repr(c['link'])}; allowed: link2, link3, link5, link6"
            )
        cws.append(
            Counterweight(
                link=c["link"],
                position=_number(f"inertia.counterweights[{j}]", "position", c["position"], bound="coordinate"),
                mass=_number(f"inertia.counterweights[{j}]", "mass", c["mass"], positive=True, bound="mass"),
            )
        )
    return Inertia(
        tube_radius=_number("inertia", "tube_radius", d["tube_radius"], positive=True, bound="length"),
        counterweights=tuple(cws),
        **masses,
    )


def _vector(section: str, key: str, value: Any, n: int, nonnegative: bool = True) -> tuple[float, ...]:
    if not isinstance(value, list) or len(value) != n:
        raise ParameterError(f"{section}.{key} must be a list of {n} numbers, got {short_repr(value)}")
    return tuple(_number(section, f"{key}[{k}]", v, nonnegative=nonnegative) for k, v in enumerate(value))


def _dynamics(d: Any) -> Dynamics | None:
    """The optional ``dynamics`` section; every body physically consistent (mass > 0 and its
    4 x 4 pseudo-inertia [[tr(I)/2 E - I, m c], [m c^T, m]] positive semidefinite, to 1e-12 of
    its largest eigenvalue)."""
    if d is None:
        return None
    import numpy as np

    d = _check_keys("dynamics", d, ("bodies", "rotor_inertia", "coulomb", "viscous"))
    if not isinstance(d["bodies"], dict):
        raise ParameterError(f"dynamics.bodies must be a mapping body -> 10 numbers, got {type(d['bodies']).__name__}")
    bodies = []
    for name, v in d["bodies"].items():
        pi = _vector("dynamics.bodies", str(name), v, 10, nonnegative=False)
        m, h = pi[0], np.array(pi[1:4])
        I = np.array([[pi[4], pi[5], pi[7]], [pi[5], pi[6], pi[8]], [pi[7], pi[8], pi[9]]])
        J = np.zeros((4, 4))
        J[:3, :3] = 0.5 * np.trace(I) * np.eye(3) - I
        J[:3, 3] = J[3, :3] = h
        J[3, 3] = m
        w = np.linalg.eigvalsh(J)
        if not (m > 0 and w.min() >= -1e-12 * w.max()):  # semidefinite: a lamina (the platform) is a body
            raise ParameterError(f"dynamics.bodies.{name}: not physically consistent (mass {m:g} kg, smallest eigenvalue of the "
                                 f"pseudo-inertia {w.min():.3g}); need mass > 0 and a positive semidefinite pseudo-inertia")
        bodies.append((str(name), pi))
    rotor = _vector("dynamics", "rotor_inertia", d["rotor_inertia"], 9)
    if min(rotor) <= 0:
        raise ParameterError("dynamics.rotor_inertia: every rotor inertia must be > 0 kg m^2")
    return Dynamics(tuple(bodies), rotor, _vector("dynamics", "coulomb", d["coulomb"], 9),
                    _vector("dynamics", "viscous", d["viscous"], 9))


def parse_parameters(data: Any, source_path: str = "<memory>") -> RobotParameters:
    """Validate a parsed YAML document and build the parameter dataclasses (the optional sections
    ``per_leg``, ``jig`` and ``dynamics``, :class:`Dynamics`, may be absent)."""
    if isinstance(data, dict):  # the optional sections: absent, or given with a source
        optional = {k: data[k] for k in _OPTIONAL_TOP_KEYS if k in data}
        data = {k: v for k, v in data.items() if k not in _OPTIONAL_TOP_KEYS}
    else:
        optional = {}
    d = _check_keys("<top level>", data, _TOP_KEYS)
    check_name(d["name"])
    if not isinstance(d["description"], str):
        raise ParameterError(f"description must be a string, got {type(d['description']).__name__}")
    sources = d["sources"]
    if not isinstance(sources, dict) or not sources:
        raise ParameterError("sources must be a non-empty mapping that says where the numbers come from")
    for k, v in sources.items():
        if not isinstance(k, str) or not isinstance(v, (str, int, float)) or isinstance(v, bool):
            raise ParameterError(f"sources.{k}: each source must be a text, got {type(v).__name__}")
    redundancy = _redundancy(d["redundancy"])
    gripper = _gripper(d["gripper"])
    if (redundancy.mode == "gripper") != (gripper is not None):
        raise ParameterError("redundancy.mode is 'gripper' exactly when a gripper section is given")
    for k in optional:
        if k not in sources:
            raise ParameterError(f"sources.{k} is missing: say where the numbers of section '{k}' come from "
                                 "(a measurement, a calibration run, or 'estimate' with the reasoning)")
    geometry = _geometry(d["geometry"])
    per_leg = _per_leg(optional["per_leg"], geometry) if "per_leg" in optional else None
    jig = _jig(optional["jig"]) if "jig" in optional else None
    return RobotParameters(
        name=d["name"],
        description=d["description"],
        per_leg=per_leg,
        jig=jig,
        geometry=geometry,
        redundancy=redundancy,
        gripper=gripper,
        limits=_limits(d["limits"]),
        motor=_motor(d["motor"]),
        inertia=_inertia(d["inertia"]),
        sources={str(k): str(v) for k, v in sources.items()},
        source_path=source_path,
        dynamics=_dynamics(optional.get("dynamics")),
    )


def _vectors(section: str, key: str, value: Any, rows: int, cols: int, bound: str) -> tuple:
    """A list of ``rows`` numbers (cols == 0) or of ``rows`` lists of ``cols`` numbers, each in BOUNDS[bound]."""
    shape = f"{rows} numbers" if cols == 0 else f"{rows} lists of {cols} numbers (one per leg)"
    if not isinstance(value, (list, tuple)) or len(value) != rows:
        raise ParameterError(f"{section}.{key} must be a list of {shape}, got {short_repr(value)}")
    if cols == 0:
        return tuple(_number(section, f"{key}[{i}]", v, bound=bound) for i, v in enumerate(value))
    out = []
    for i, row in enumerate(value):
        if not isinstance(row, (list, tuple)) or len(row) != cols:
            raise ParameterError(f"{section}.{key}[{i}] must be a list of {cols} numbers, got {short_repr(row)}")
        out.append(tuple(_number(section, f"{key}[{i}][{j}]", v, bound=bound) for j, v in enumerate(row)))
    return tuple(out)


def _per_leg(d: Any, g: Geometry) -> PerLeg:
    d = _check_keys("per_leg", d, _field_names(PerLeg), optional=PER_LEG_OPTIONAL)  # optional: absent is zero
    vals = {
        "F_offset": _vectors("per_leg", "F_offset", d["F_offset"], 3, 3, "deviation"),
        "e1_tilt": _vectors("per_leg", "e1_tilt", d["e1_tilt"], 3, 2, "tilt"),
        "d_offset": _vectors("per_leg", "d_offset", d["d_offset"], 3, 2, "deviation"),
        "encoder_zero": _vectors("per_leg", "encoder_zero", d["encoder_zero"], 9, 0, "encoder_zero"),
    }
    for k, cols, bound in (("e2_tilt", 0, "tilt"), ("S_offset", 0, "deviation"), ("d_axis_tilt", 2, "tilt"),
                           ("d_offset_z", 0, "deviation")):
        if k in d:
            vals[k] = _vectors("per_leg", k, d[k], 3, cols, bound)
    for k in PER_LEG_LENGTHS:
        vals[k] = _vectors("per_leg", k, d[k], 3, 0, "deviation")
        for i, dv in enumerate(vals[k]):
            total = getattr(g, k) + dv
            if not total > 0:
                raise ParameterError(f"per_leg.{k}[{i}] = {dv:.6g} m makes the length of leg {i + 1} "
                                     f"{total:.6g} m; it must stay positive")
    return PerLeg(**vals)


def _jig(d: Any) -> Jig:
    d = _check_keys("jig", d, _field_names(Jig))
    pos = _vectors("jig", "position", d["position"], 3, 0, "coordinate")
    rpy = tuple(_angle("jig", f"rpy[{i}]", v, -math.pi, math.pi) for i, v in enumerate(
        d["rpy"] if isinstance(d["rpy"], (list, tuple)) and len(d["rpy"]) == 3 else _bad3("jig", "rpy", d["rpy"])))
    beta = tuple(_angle("jig", f"beta[{i}]", v, -math.pi, math.pi) for i, v in enumerate(
        d["beta"] if isinstance(d["beta"], (list, tuple)) and len(d["beta"]) == 3 else _bad3("jig", "beta", d["beta"])))
    return Jig(position=pos, rpy=rpy, beta=beta)


def _bad3(section: str, key: str, v: Any):
    raise ParameterError(f"{section}.{key} must be a list of 3 angles (rad), got {short_repr(v)}")


def check_name(name: Any) -> str:
    """A set's ``name`` is an identifier (:data:`NAME_PATTERN`), never a path: it becomes the
    default file name ``urdf/<name>.urdf``."""
    if not isinstance(name, str) or NAME_PATTERN.fullmatch(name) is None:
        raise ParameterError(
            f"name = {short_repr(name)} is not an identifier: a letter, then up to 63 letters, digits, '_' or '-' "
            "(it becomes a file name, so no '/', '.', space or '..')"
        )
    return name


def load_parameters(name_or_path: str | Path = DEFAULT_SET, warn: bool = True) -> RobotParameters:
    """Load and validate a named parameter set or a YAML file. Design warnings go to ``warnings``."""
    if isinstance(name_or_path, RobotParameters):
        return name_or_path
    path = resolve_path(name_or_path)
    data = safe_yaml_load(read_parameter_text(path), str(path))
    try:
        params = parse_parameters(data, source_path=str(path))
    except ParameterError as exc:  # name the file too: the key alone may be ambiguous
        raise ParameterError(f"parameter file {short_repr(str(path), 120)}: {exc}") from None
    if warn:
        for w in params.design_warnings():
            warnings.warn(w, DesignWarning, stacklevel=2)
    return params


class DesignWarning(UserWarning):
    """A design condition of the paper (e.g. eq. 35) is not met."""
