"""Load the opened-tree URDF and its closure sidecar into Pinocchio.

One call, :func:`load_robot`, gives the kinematic/dynamic model, the loop-closure constraint
models (``PointAnchorConstraintModel``, and the legacy ``RigidConstraintModel`` that
``constraintDynamics`` needs), the collision and visual geometry models, and the index maps of
the actuated, redundant and passive joints. Model and data stay separate, as in Pinocchio:
:class:`Robot` holds models only; call :meth:`Robot.create_data` for workspaces.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin
import yaml

from ..description.urdf import _xacro_main, build_description, closures_path_for
from ..errors import ParameterError
from ..geometry import RobotGeometry
from ..parameters import RobotParameters, load_parameters
from . import cache as model_cache


@dataclass(frozen=True)
class Closure:
    """One cut of the opened tree: the points of two frames must coincide (3D)."""

    frame1: str
    frame2: str
    frame1_id: int
    frame2_id: int
    joint1: int
    joint2: int
    placement1: pin.SE3
    placement2: pin.SE3
    planar: bool  # planar-loop revolute cut: row 2 (z of frame 1) is identically zero


@dataclass
class Robot:
    """Models of the robot (no Data): see :func:`load_robot`; each thread or process makes its own Data.

    Example:

    >>> robot = s3.load_robot("prototype")
    >>> data = robot.create_data()
    >>> robot.params.name, round(robot.moving_mass(), 2)
    ('prototype', 11.2)
    """

    params: RobotParameters
    geometry: RobotGeometry
    model: pin.Model
    collision_model: pin.GeometryModel
    visual_model: pin.GeometryModel
    closures: list[Closure]
    # PointAnchorConstraintModel, one per closure. Pinocchio 4.1's anchor Jacobian is wrong when
    # the model has mimic joints (the prototype's gripper); model.assembly computes the closure
    # from frame placements and frame Jacobians instead, which is exact with or without mimic.
    constraint_models: list
    rigid_constraint_models: list  # legacy RigidConstraintModel CONTACT_3D (LOCAL), same order
    row_mask: np.ndarray  # bool over the 3 * len(closures) stacked rows: rows that are not identically zero
    actuated_names: list[str]
    redundant_names: list[str]
    actuated_q: np.ndarray  # idx_q of the nine motors, paper order
    actuated_v: np.ndarray
    redundant_q: np.ndarray  # idx_q of beta_1..3
    redundant_v: np.ndarray
    passive_v: np.ndarray  # every velocity index that is not actuated
    platform_frame: int
    root_joint: int
    closure_data: dict = field(repr=False)
    urdf_text: str = field(repr=False)

    @property
    def nq(self) -> int:
        """Size of the tree configuration q."""
        return self.model.nq

    @property
    def nv(self) -> int:
        """Size of the tree velocity v."""
        return self.model.nv

    @property
    def n_constraint_rows(self) -> int:
        """Closure rows kept (3 per cut, minus the zero rows of planar cuts)."""
        return int(self.row_mask.sum())

    def create_data(self) -> pin.Data:
        """A new ``pin.Data`` of the model (preallocate one per thread, pass it in)."""
        return self.model.createData()

    def create_constraint_datas(self) -> list:
        """New Data of every closure constraint model, in the order of ``constraint_models``."""
        return [cm.createData() for cm in self.constraint_models]

    def joint_q_index(self, name: str) -> int:
        """Index in q of the joint ``name`` (KeyError for an unknown name)."""
        if not self.model.existJointName(name):
            raise KeyError(f"no joint named {name!r}")
        return self.model.joints[self.model.getJointId(name)].idx_q

    def joint_v_index(self, name: str) -> int:
        """Index in v of the joint ``name`` (KeyError for an unknown name)."""
        if not self.model.existJointName(name):
            raise KeyError(f"no joint named {name!r}")
        return self.model.joints[self.model.getJointId(name)].idx_v

    def moving_mass(self) -> float:
        """Total mass of the moving bodies (kg): every body but the base (universe)."""
        return float(sum(I.mass for I in self.model.inertias[1:]))

    def counterweight_mass(self) -> float:
        """Total mass (kg) of the counterweights of the three legs."""
        return float(sum(c.mass for c in self.params.inertia.counterweights)) * 3.0


def _frame(model: pin.Model, name: str) -> pin.Frame:
    if not model.existFrame(name):
        raise ParameterError(f"closure sidecar names frame {name!r}, which the URDF does not have")
    return model.frames[model.getFrameId(name)]


def adjacent_joint_pairs(model: pin.Model, closures: list[Closure], gripper: list[int]) -> set[frozenset[int]]:
    """Joint (body) pairs that are directly connected: by a joint, by a loop cut, coaxial
    siblings, or two bodies of the gripper (its jaws close onto each other by design, delta = 0)."""
    adj = {frozenset((a, b)) for a in gripper for b in gripper if a != b}
    for j in range(1, model.njoints):
        adj.add(frozenset((j, model.parents[j])))
    for c in closures:
        adj.add(frozenset((c.joint1, c.joint2)))
    # Bodies hung on joints at the same point of the same parent (links i2 and i6 on the coaxial
    # motors at F_i) touch at that point by construction.
    for a in range(1, model.njoints):
        for b in range(a + 1, model.njoints):
            if model.parents[a] == model.parents[b] and np.allclose(
                model.jointPlacements[a].translation, model.jointPlacements[b].translation, atol=1e-12
            ):
                adj.add(frozenset((a, b)))
    return adj


def add_collision_pairs(collision_model: pin.GeometryModel, adjacent: set[frozenset[int]]) -> None:
    """Register in ``collision_model`` every pair of geometries whose parent joints (bodies) are
    different and not in ``adjacent`` (:func:`adjacent_joint_pairs`): the loader's pair rule."""
    gos = collision_model.geometryObjects
    for a in range(len(gos)):
        for b in range(a + 1, len(gos)):
            ja, jb = gos[a].parentJoint, gos[b].parentJoint
            if ja == jb or frozenset((ja, jb)) in adjacent:
                continue
            collision_model.addCollisionPair(pin.CollisionPair(a, b))


def _description(p: RobotParameters) -> tuple[str, dict]:
    """(URDF text, parsed closure sidecar) of a parameter set: from the cache of
    :mod:`sixplusthree.model.cache` when the same inputs were expanded before, else by xacro."""
    key = model_cache.model_key(p, _xacro_main())
    entry = model_cache.read(key)
    if entry is None:
        desc = build_description(p)
        entry = {"urdf_text": desc.urdf, "closure_data": yaml.safe_load(desc.closures)}
        model_cache.write(key, entry)
    return entry["urdf_text"], entry["closure_data"]


def _apply_dynamics(model: pin.Model, dyn, act_v: np.ndarray) -> None:
    """Replace the URDF's inertias by identified ones (``parameters.Dynamics``): a body is named
    by its first URDF link (the joint's child) or, failing that, its joint."""
    joint_of = {}
    for f in model.frames:
        if f.type == pin.FrameType.BODY and f.parentJoint > 0:
            joint_of.setdefault(f.name, f.parentJoint)
    for j in range(1, model.njoints):
        joint_of.setdefault(model.names[j], j)
    for name, pi in dyn.bodies:
        if name not in joint_of:
            raise ParameterError(f"dynamics.bodies.{name}: no such body in the model")
        model.inertias[joint_of[name]] = pin.Inertia.FromDynamicParameters(np.asarray(pi, dtype=float))
    arm = np.array(model.armature)
    arm[act_v] = dyn.rotor_inertia
    model.armature = arm


def load_robot(params: RobotParameters | str | Path = "prototype", urdf: str | Path | None = None) -> Robot:
    """Build the Pinocchio models of a parameter set (or of a URDF file and its sidecar).

    With ``urdf`` given, the URDF and the ``<name>.closures.yaml`` beside it are read from disk;
    otherwise they are generated from the parameter set (or read from the description cache,
    :mod:`sixplusthree.model.cache`, when the same inputs were expanded before).

    Example (the prototype: 25 coordinates of the tree, nine motors, three redundant joints):

    >>> robot = s3.load_robot("prototype")
    >>> robot.nq, robot.nv, len(robot.actuated_names), robot.redundant_names
    (25, 24, 9, ['leg1_beta', 'leg2_beta', 'leg3_beta'])
    """
    p = load_parameters(params, warn=False) if not isinstance(params, RobotParameters) else params
    if urdf is None:
        urdf_text, data = _description(p)
    else:
        urdf_text = Path(urdf).read_text()
        data = yaml.safe_load(closures_path_for(urdf).read_text())
    model = pin.buildModelFromXML(urdf_text, mimic=True)
    collision_model = pin.buildGeomFromUrdfString(model, urdf_text, pin.GeometryType.COLLISION)
    visual_model = pin.buildGeomFromUrdfString(model, urdf_text, pin.GeometryType.VISUAL)
    if not model.check(model.createData()):
        raise RuntimeError("Pinocchio model check failed (joints not in depth-first order?)")

    closures: list[Closure] = []
    for (f1, f2), ctype, planar in zip(data["closed_loop"], data["type"], data["planar"]):
        if ctype != "3d":
            raise ParameterError(f"closure {f1}-{f2}: type {ctype!r} is not supported (only '3d')")
        fr1, fr2 = _frame(model, f1), _frame(model, f2)
        closures.append(
            Closure(
                f1, f2, model.getFrameId(f1), model.getFrameId(f2),
                fr1.parentJoint, fr2.parentJoint, fr1.placement, fr2.placement, bool(planar),
            )
        )
    anchors = [pin.PointAnchorConstraintModel(model, c.joint1, c.placement1, c.joint2, c.placement2) for c in closures]
    rigid = [
        pin.RigidConstraintModel(
            pin.ContactType.CONTACT_3D, model, c.joint1, c.placement1, c.joint2, c.placement2, pin.ReferenceFrame.LOCAL
        )
        for c in closures
    ]
    mask = np.ones(3 * len(closures), dtype=bool)
    for k, c in enumerate(closures):
        if c.planar:
            mask[3 * k + 2] = False

    gripper_joints = [model.getJointId(n) for n in ((data.get("gripper") or {}).get("coupling") or {})]
    add_collision_pairs(collision_model, adjacent_joint_pairs(model, closures, gripper_joints))

    act = list(data["name_mot"])
    red = list(data["redundant"])
    for name, m in data["motors"].items():
        jid = model.getJointId(name)
        model.armature[model.joints[jid].idx_v] = float(m["armature"])
    act_v = np.array([model.joints[model.getJointId(n)].idx_v for n in act])
    if p.dynamics is not None:
        _apply_dynamics(model, p.dynamics, act_v)
    return Robot(
        params=p,
        geometry=RobotGeometry.from_parameters(p),
        model=model,
        collision_model=collision_model,
        visual_model=visual_model,
        closures=closures,
        constraint_models=anchors,
        rigid_constraint_models=rigid,
        row_mask=mask,
        actuated_names=act,
        redundant_names=red,
        actuated_q=np.array([model.joints[model.getJointId(n)].idx_q for n in act]),
        actuated_v=act_v,
        redundant_q=np.array([model.joints[model.getJointId(n)].idx_q for n in red]),
        redundant_v=np.array([model.joints[model.getJointId(n)].idx_v for n in red]),
        # not np.setdiff1d: it imports numpy.ma (30 ms of every command's start)
        passive_v=np.array(sorted(set(range(model.nv)) - {int(v) for v in act_v}), dtype=np.int64),
        platform_frame=model.getFrameId(data["root"]["frame"]),
        root_joint=model.getJointId(data["root"]["joint"]),
        closure_data=data,
        urdf_text=urdf_text,
    )
