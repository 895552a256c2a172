"""One shape for every study of the toolkit.

A study is four things (in the manner of a task or a limit in a task-based IK library):

* an **options** dataclass with ``validate()`` that raises :class:`~sixplusthree.errors.InputError`
  (or a subclass) naming the option, its value in the user's units and what is allowed;
* ``compute(robot, options, progress) -> result``: pure computation, no file written;
* a **result** with ``summary() -> dict``: the JSON-able numbers of the run (SI, unit-suffixed keys);
* ``write(result, out)``: the result's files (figures, CSV, report.md) written through the one
  output set ``out`` (:class:`~sixplusthree.io.OutputSet`: ``out.write(relative, bytes)``).

:func:`run_study` ties them together: validate, compute, write, then ``summary.json`` last,
all inside one output set, so a crash, Ctrl-C or a full disk leaves the previous output as it
was. The command line (one helper in ``commands.common``) and the report both go through it;
a library user can too::

    import sixplusthree as s3
    from sixplusthree.workspace.study import TRANSLATIONAL

    robot = s3.load_robot("prototype")
    opts = TRANSLATIONAL.options(step_m=0.02, step_deg=10.0)
    summary = s3.run_study(TRANSLATIONAL, robot, opts, "out/translational")

Each package defines its studies as module-level :class:`Study` objects (``workspace.study``:
``TRANSLATIONAL``, ``ORIENTATIONAL``, ...); the report is a table of these objects and their
options per mode, imported by ordinary import statements.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

from .io import OutputSet, clean, json_bytes

if TYPE_CHECKING:
    from .model.loading import Robot


class StudyOptions(Protocol):
    """What every study's options dataclass provides."""

    def validate(self) -> None:
        """Raise an InputError naming the option, the bad value and the allowed range."""


class StudyResult(Protocol):
    """What every study's result provides."""

    def summary(self) -> dict:
        """The run's numbers as a JSON-able dict (SI units, unit-suffixed keys)."""


@dataclass(frozen=True)
class Study:
    """One study: its ``name`` (also the kind of output folder it owns, e.g.
    ``"workspace.translational"``), a human ``title``, its ``options`` dataclass, its ``compute``
    and its ``write``. ``needs_robot=False`` marks a study that computes from its options alone
    (``robot`` is then ignored and may be None)."""

    name: str
    title: str
    options: type
    compute: Callable[[Any, Any, bool], Any]
    write: Callable[[Any, OutputSet], None]
    needs_robot: bool = True

    def run(self, robot: Robot | None, options, out, progress: bool = False) -> dict:
        """:func:`run_study` of this study."""
        return run_study(self, robot, options, out, progress=progress)


def prepare(study: Study, options, out: str | Path | OutputSet, command: list[str] | None = None) -> OutputSet:
    """Validate ``options`` and preflight ``out`` (before any robot is loaded or anything is
    computed): returns the output set :func:`run_study` then writes through."""
    options.validate()
    if isinstance(out, OutputSet):
        return out
    return OutputSet.directory(out, kind=study.name, command=command)


def run_study(study: Study, robot: Robot | None, options, out: str | Path | OutputSet, progress: bool = False,
              command: list[str] | None = None) -> dict:
    """Validate, compute, write the result's files and then ``summary.json`` through one output
    set, and return the summary (cleaned: numpy to Python, non-finite refused).

    Example (the orientational workspace at 45 deg steps into a temporary folder; the summary is SI):

    >>> import tempfile
    >>> from sixplusthree.workspace.study import ORIENTATIONAL
    >>> robot = s3.load_robot("prototype")
    >>> with tempfile.TemporaryDirectory() as d:
    ...     s = s3.run_study(ORIENTATIONAL, robot, s3.OrientationalOptions(step_deg=45.0, jobs=1), d + "/o")
    >>> round(float(np.degrees(s["torsion_span_rad"])))
    225
    """
    outset = prepare(study, options, out, command)
    with outset:
        result = study.compute(robot, options, progress)
        summary = clean(result.summary())
        study.write(result, outset)
        outset.write("summary.json", json_bytes(summary))
    return summary
