"""sixplusthree: model, analyse and simulate the backdrivable kinematically redundant (6+3)-DOF
hybrid parallel robot 3-[R(RR-RRR)SR].

The curated entry points are importable from here; each is loaded on first use (PEP 562), so
``import sixplusthree`` stays cheap (no Pinocchio, no matplotlib, no meshcat)::

    import sixplusthree as s3
    robot = s3.load_robot("prototype")                  # Pinocchio model, closures, geometry
    theta = s3.inverse_kinematics(robot, [0, 0, 0.35])  # nine motor angles (rad) of a pose (m)
    pose = s3.forward_kinematics(robot, theta)          # Pose(position m, rotation, beta rad)
    s3.check_pose(robot, *pose)["nearest"]              # closeness to the singularities
    s3.check_feasibility(robot, *pose).ok               # limits of Sec. VII-A and collisions
    s3.perceived_mass(robot, *pose)                     # kg felt along x, y, z

The one-pose functions (:mod:`sixplusthree.api`) check their input as the command line does.
The analyses: ``FeasibilityChecker`` (many poses), ``ActuatedDynamics`` and
``reflected_inertia`` (model/data style), ``translational_workspace`` /
``orientational_workspace``, ``PinocchioPlant`` with ``PositionController`` /
``CollaborativeController``, ``calibrate_kinematics`` / ``kinematic_errors`` /
``simulated_calibration`` (kinematic calibration), ``identify_dynamics`` (dynamic
identification), and ``run_study`` for any study of the subpackages
(``workspace``, ``singularity``, ``dynamics``, ``control``, ``export``, ``sweep``, ``view``,
``report``). Errors: one module, :mod:`sixplusthree.errors`.
"""

from __future__ import annotations

import importlib

_PYPROJECT_VERSION = "0.1.0"  # fallback when the package metadata is missing (a bare checkout on sys.path)


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("sixplusthree")
    except PackageNotFoundError:
        return _PYPROJECT_VERSION



# name -> module that defines it
_API = {
    # parameters, geometry, the Pinocchio model
    "load_parameters": "sixplusthree.parameters",
    "RobotParameters": "sixplusthree.parameters",
    "RobotGeometry": "sixplusthree.geometry",
    "REFERENCE_POSITION": "sixplusthree.geometry",
    "load_robot": "sixplusthree.model.loading",
    "Robot": "sixplusthree.model.loading",
    # one pose: IK and FK that mirror each other, checks with the command line's validation
    "Pose": "sixplusthree.api",
    "pose": "sixplusthree.api",
    "rotation_rpy": "sixplusthree.api",
    "inverse_kinematics": "sixplusthree.api",
    "forward_kinematics": "sixplusthree.api",
    "check_pose": "sixplusthree.api",
    "check_feasibility": "sixplusthree.api",
    "Feasibility": "sixplusthree.api",
    "perceived_mass": "sixplusthree.api",
    # tree configurations (Pinocchio q) and the closures
    "configuration_from_pose": "sixplusthree.model.configuration",
    "configuration_from_actuated": "sixplusthree.model.configuration",
    "assemble_from_actuated": "sixplusthree.model.configuration",
    "reference_configuration": "sixplusthree.model.configuration",
    "solve_pose": "sixplusthree.model.configuration",
    "closure_residual": "sixplusthree.model.assembly",
    "actuation_map": "sixplusthree.model.actuation",
    "twist_map": "sixplusthree.model.actuation",
    # analyses: feasibility, dynamics, workspaces, simulation, control, studies
    "FeasibilityChecker": "sixplusthree.model.feasibility",
    "FeasibilityResult": "sixplusthree.model.feasibility",
    "ActuatedDynamics": "sixplusthree.dynamics.exact",
    "reflected_inertia": "sixplusthree.dynamics.reflected",
    "perceived_mass_kg": "sixplusthree.dynamics.reflected",
    "translational_workspace": "sixplusthree.api",
    "orientational_workspace": "sixplusthree.api",
    "TranslationalOptions": "sixplusthree.workspace.translational",
    "OrientationalOptions": "sixplusthree.workspace.orientational",
    "PinocchioPlant": "sixplusthree.simulation.plant",
    "Friction": "sixplusthree.simulation.plant",
    "PositionController": "sixplusthree.control.controllers",
    "CollaborativeController": "sixplusthree.control.controllers",
    "ControllerOptions": "sixplusthree.control.controllers",
    "run_study": "sixplusthree.study",
    # kinematic calibration (per-leg geometry and encoder zeros from measured poses)
    "simulated_calibration": "sixplusthree.api",
    "calibrate_kinematics": "sixplusthree.api",
    "kinematic_errors": "sixplusthree.api",
    # dynamic identification (masses, inertias, friction from motor logs)
    "identify_dynamics": "sixplusthree.api",
    "EstimateOptions": "sixplusthree.identification.estimate",
    # errors (one module)
    "SixPlusThreeError": "sixplusthree.errors",
    "InputError": "sixplusthree.errors",
    "BudgetError": "sixplusthree.errors",
    "ParameterError": "sixplusthree.errors",
    "UnreachablePoseError": "sixplusthree.errors",
    "AssemblyError": "sixplusthree.errors",
    "ForwardKinematicsError": "sixplusthree.errors",
    "OutputError": "sixplusthree.errors",
}

__all__ = ["__version__", *sorted(_API)]


def __getattr__(name: str):
    if name == "__version__":  # read from the package metadata on first use (importlib.metadata costs ~50 ms)
        globals()["__version__"] = value = _version()
        return value
    module = _API.get(name)
    if module is None:
        raise AttributeError(f"module 'sixplusthree' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_API) | {"__version__"})
