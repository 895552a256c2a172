"""The examples in the docstrings of the curated top level (``help(s3.inverse_kinematics)`` shows
units and an example) run as written and print what they show: doctest over every exported
name's docstring, with ``s3`` and ``np`` imported as the examples say. Every entry point defined in
the toolkit's own API modules has an example; the exported names that have none are listed here
(errors, constants, and classes whose docstrings live in modules with their own owners' examples
elsewhere), so that a new export without an example fails this test."""

from __future__ import annotations

import doctest
import inspect

import numpy as np
import pytest

import sixplusthree as s3

# exported names without a docstring example: the errors, a constant, and analysis classes whose
# usage is shown on docs/api.md (its runnable blocks run in tests/test_readme.py)
WITHOUT_EXAMPLE = {
    "SixPlusThreeError", "InputError", "BudgetError", "ParameterError", "UnreachablePoseError", "AssemblyError",
    "ForwardKinematicsError", "OutputError", "REFERENCE_POSITION",
    "load_parameters", "RobotParameters", "RobotGeometry",
    "FeasibilityChecker", "FeasibilityResult", "ActuatedDynamics", "reflected_inertia", "perceived_mass_kg",
    "PinocchioPlant", "Friction", "PositionController", "CollaborativeController", "ControllerOptions",
    "EstimateOptions",
}


def _examples(name: str) -> list[doctest.DocTest]:
    obj = getattr(s3, name)
    if not (inspect.isfunction(obj) or inspect.isclass(obj)):  # a constant: its type's docstring is not ours
        return []
    finder = doctest.DocTestFinder(recurse=False, exclude_empty=True)
    return [t for t in finder.find(obj, f"sixplusthree.{name}", globs={"s3": s3, "np": np}) if t.examples]


EXPORTED = sorted(n for n in s3.__all__ if n != "__version__")


def test_every_export_but_the_listed_has_an_example():
    have = {n for n in EXPORTED if _examples(n)}
    assert set(EXPORTED) - have == WITHOUT_EXAMPLE
    for n in have:  # help() of an entry point names its units
        doc = inspect.getdoc(getattr(s3, n))
        assert any(u in doc for u in (" m", "rad", "deg", "kg", "(m", "SI")), n


@pytest.mark.parametrize("name", [n for n in EXPORTED if n not in WITHOUT_EXAMPLE])
def test_the_docstring_example_runs(name):
    runner = doctest.DocTestRunner(optionflags=doctest.NORMALIZE_WHITESPACE | doctest.ELLIPSIS)
    for t in _examples(name):
        runner.run(t)
    res = runner.summarize(verbose=False)
    assert res.failed == 0 and res.attempted > 0, name
