"""A calibration test case with a known truth (``sixplusthree calibrate simulate``), in the
study shape (:mod:`sixplusthree.study`): a perturbed "true" robot (:func:`.model.random_truth`,
or a given deviation), a plausible tracker setup (:func:`.measurements.simulated_setup`), random
feasible poses (or given ones) and their measurements (:func:`.measurements.simulate`: encoder
readings quantised at the set's counts per turn, the marker point and the orientation with
Gaussian noise). ``write``: ``truth.yaml`` (a loadable parameter set), ``measurements.csv``,
``poses.csv``; ``summary.json`` last by :func:`~sixplusthree.study.run_study`. SI inside; the
noise options in the flags' units (mm, deg)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..study import Study
from . import measurements as M
from . import sets
from .poses import Poses

if TYPE_CHECKING:
    from ..model.loading import Robot
    from ..parameters import RobotParameters


@dataclass(frozen=True)
class SimulateOptions:
    """``poses``: a number of random feasible poses or the :class:`~.poses.Poses` to measure;
    ``truth``: the true robot's deviation vector (sets.SIZE,) SI, or None for a random one of
    ``perturb_seed`` (the setup's seed is ``perturb_seed + 1000``); ``pose_seed`` seeds the poses
    and the noise; noise in mm and deg per axis; ``quantise`` the readings at the set's counts per
    turn; ``orientation``: measure the platform orientation too; ``truth_source`` names the truth
    in truth.yaml's sources."""

    poses: int | Poses = 20
    truth: np.ndarray | None = None
    perturb_seed: int = 0
    pose_seed: int = 1
    noise_mm: float = 0.02
    noise_deg: float = 0.005
    quantise: bool = True
    orientation: bool = True
    truth_source: str = ""

    def validate(self) -> None:
        """Noise 0-10 mm and 0-5 deg, 4 to 5000 poses (:func:`.measurements.check_simulation_inputs`)."""
        M.check_simulation_inputs(self.noise_mm, self.noise_deg, None if isinstance(self.poses, Poses) else self.poses)


@dataclass
class SimulateResult:
    """The true robot (its parameters and deviation), the setup, the poses and the measurements."""

    options: SimulateOptions
    nominal: RobotParameters
    truth: RobotParameters
    deviation: np.ndarray
    setup: M.Setup
    poses: Poses
    measurements: M.Measurements
    encoder_counts: int

    def summary(self) -> dict:
        """poses_count, noise_m, noise_rad, encoder_counts (0: not quantised), positions_only and
        the setup's entries (m, rad)."""
        from .model import unit_name

        o = self.options
        return {"poses_count": len(self.measurements), "noise_m": o.noise_mm * 1e-3, "noise_rad": float(np.deg2rad(o.noise_deg)),
                "encoder_counts": int(self.encoder_counts), "positions_only": not o.orientation,
                "setup": {unit_name(n): float(v) for n, v in zip(M.SETUP_NAMES, self.setup.vector, strict=True)}}


def compute(robot: Robot, options: SimulateOptions, progress: bool = False) -> SimulateResult:
    """The measurements of the module doc (InputError when a pose is out of the true robot's reach)."""
    from ..geometry import RobotGeometry
    from . import poses as P
    from .model import random_truth

    params = robot.params
    dev = random_truth(np.random.default_rng(options.perturb_seed)) if options.truth is None else np.asarray(options.truth, float)
    truth = sets.with_per_leg(params, dev)
    rng = np.random.default_rng(options.pose_seed)
    setup = M.simulated_setup(np.random.default_rng(options.perturb_seed + 1000))
    chosen = options.poses if isinstance(options.poses, Poses) else P.random_feasible(robot, int(options.poses), rng)
    counts = params.motor.encoder_counts if options.quantise else 0
    meas = M.simulate(RobotGeometry.from_parameters(truth), setup, chosen.p, chosen.Q, chosen.beta, counts, rng,
                      options.noise_mm * 1e-3, np.deg2rad(options.noise_deg), orientation=options.orientation)
    return SimulateResult(options, params, truth, dev, setup, chosen, meas, counts)


def write(res: SimulateResult, out) -> None:
    """truth.yaml (loadable), measurements.csv, poses.csv."""
    o, params = res.options, res.nominal
    source = o.truth_source or f"calibrate simulate: random perturbation, seed {o.perturb_seed}"
    out.write("truth.yaml", sets.parameter_text(params, res.deviation, "truth", f"the simulated true robot of {params.name}", source))
    out.write("measurements.csv", res.measurements.csv())
    out.write("poses.csv", res.poses.csv())


SIMULATE = Study("calibrate.simulate", "Simulated pose measurements of a perturbed robot", SimulateOptions, compute, write)
