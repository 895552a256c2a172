"""The code speaks of the robot and the toolkit only: no process history, no paths outside the
repository, and a docstring on every public definition.

A reader of the repository cannot follow a reference to a ticket number, a development branch,
a review's numbered finding, a file outside the repository or a path of the machine it was
written on: those belong in the commit messages. The patterns below are precise enough to pass on
the legitimate uses of the same words (an IK branch, a temporary path a test makes itself).
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PACKAGE = REPO / "src" / "sixplusthree"

#: the development branches of the project's history (names a reader cannot look up)
_BRANCHES = (
    "dynamics|control|workspace|structure|mjcf|export|singularity|views?|report|sweep|simulation|"
    "studies|moves|outputs|firsthour|fidelity|speed|explorer|main|feature"
)
#: (what, pattern, also in tests/): a match is a leftover of the process history
PATTERNS = (
    ("an issue number", re.compile(r"\bissues?\s*#?\s*\d+", re.I), True),
    ("a reference to 'the issue'", re.compile(r"\b(?:the|this|that)\s+(?:\w+\s+)?issue(?:'s)?\b(?!\s+(?:of|with|is)\b)", re.I), True),
    ("a review's numbered finding", re.compile(r"\broot\s+causes?\s+\d+", re.I), True),
    ("a development branch", re.compile(rf"\b(?:the|a|another|other)\s+`?(?:{_BRANCHES})`?\s+branch(?:'s|es)?\b", re.I), True),
    ("a development branch", re.compile(r"\bcomes with the `\w+` branch", re.I), True),
    ("a file outside the repository", re.compile(r"(?<![\w.-])(?:\.\./)*shared/(?:notes|conventions|paper)\b"), True),
    ("a file outside the repository", re.compile(r"\bINTERFACES\.md\b"), True),
    ("an absolute path of a machine", re.compile(r"(?<![\w.~-])/(?:work|home|root|Users)/\w"), True),
    # tests make and watch temporary paths of their own (hostile names that try to escape)
    ("a /tmp path", re.compile(r"(?<![\w.~-])/tmp/"), False),
)


#: besides tests/, the files that make hostile paths of their own on purpose (absolute names that
#: try to escape the output folder, watched by the survey)
HOSTILE_INPUTS = ("analysis/hostile_survey.py",)


def _text_files() -> list[Path]:
    files = [REPO / "README.md"]
    for folder, pattern in (("src", "*.py"), ("tests", "*.py"), ("analysis", "*.py"), ("docs", "*.md")):
        files += sorted((REPO / folder).rglob(pattern))
    return [f for f in files if f.is_file() and f != Path(__file__).resolve()]


def _leftovers() -> list[str]:
    found = []
    for f in _text_files():
        rel = f.relative_to(REPO).as_posix()
        in_tests = rel.startswith("tests/") or rel in HOSTILE_INPUTS
        text = f.read_text(encoding="utf-8")
        for what, rx, in_tests_too in PATTERNS:
            if in_tests and not in_tests_too:
                continue
            for m in rx.finditer(text):  # whole text: a phrase may run over a line break
                n = text.count("\n", 0, m.start()) + 1
                found.append(f"{rel}:{n}: {what}: {m.group(0)!r}")
    return found


def test_no_history_in_code_tests_or_readme():
    leftovers = _leftovers()
    assert not leftovers, f"{len(leftovers)} references a reader cannot follow:\n" + "\n".join(leftovers)


@pytest.mark.parametrize(
    "line, flagged",
    [
        ("the dynamics branch (issue 11)", True),
        ("Root cause 7: names", True),
        ("see shared/notes/dynamics-facts.md", True),
        ("default tolerance, /work/shared/notes", True),
        ("as the issue's example shows", True),
        ("it comes with the `control` branch", True),
        ("the IK branch that reproduces these motor angles", False),
        ("the working branch of every leg", False),
        ("the other branch of the elbow", False),
        ("an output under tmp_path / 'out'", False),
        ("issues of precision near singularities", False),
        ("every variant the\nissue compares", True),
    ],
)
def test_the_patterns_tell_history_from_legitimate_text(line, flagged):
    hit = any(rx.search(line) for _, rx, _ in PATTERNS)
    assert hit == flagged, line


# ------------------------------------------------------------------------------ docstrings
#: the packages and modules whose public definitions must all have a docstring and whose
#: ``robot`` parameters a type hint (kinematics and description sit below the model layer: they
#: take a robot or its geometry, duck-typed, so only the docstring rule applies there)
DOCUMENTED = ("__init__.py", "__main__.py", "api.py", "calibration", "cli.py", "commands", "control", "description", "diskcache.py",
              "dynamics", "errors.py", "explore", "export", "figures.py", "geometry.py", "hot_paths.py",
              "identification", "io.py", "jit.py", "kinematics", "memory.py", "model", "orientation.py",
              "paper.py", "parameter_files.py", "parameters.py", "path", "progress.py", "report",
              "simulation", "singularity", "study.py", "sweep", "timing.py", "validation.py", "view",
              "workspace")
BELOW_MODEL = ("kinematics", "description", "geometry.py", "orientation.py", "errors.py", "parameters.py",
               "parameter_files.py")


def _documented_modules() -> list[Path]:
    out = []
    for name in DOCUMENTED:
        p = PACKAGE / name
        out += sorted(p.rglob("*.py")) if p.is_dir() else [p]
    return out


def _missing(module: Path) -> tuple[list[str], list[str]]:
    rel = module.relative_to(PACKAGE).as_posix()
    tree = ast.parse(module.read_text(encoding="utf-8"))
    no_doc, no_hint = [], []
    if module.name != "__init__.py" and ast.get_docstring(tree) is None:
        no_doc.append(f"{rel}:1 (module)")
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)) and not node.name.startswith("_"):
            if ast.get_docstring(node) is None:
                no_doc.append(f"{rel}:{node.lineno} {node.name}")
            if isinstance(node, ast.ClassDef):  # and its public methods and properties
                for m in node.body:
                    if isinstance(m, (ast.FunctionDef, ast.AsyncFunctionDef)) and not m.name.startswith("_") \
                            and ast.get_docstring(m) is None:
                        no_doc.append(f"{rel}:{m.lineno} {node.name}.{m.name}")
    if not rel.startswith(BELOW_MODEL):
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                for a in node.args.posonlyargs + node.args.args + node.args.kwonlyargs:
                    if a.arg == "robot" and a.annotation is None:
                        no_hint.append(f"{rel}:{node.lineno} {node.name}")
    return no_doc, no_hint


def test_the_docstring_rule_covers_every_module_and_package():
    present = {p.name for p in PACKAGE.iterdir()
               if (p.suffix == ".py" and p.is_file()) or (p.is_dir() and (p / "__init__.py").is_file())}
    assert present <= set(DOCUMENTED), f"not under the docstring rule: {sorted(present - set(DOCUMENTED))}"


def test_every_public_definition_has_a_docstring_and_robot_a_type_hint():
    no_doc, no_hint = [], []
    for module in _documented_modules():
        d, h = _missing(module)
        no_doc += d
        no_hint += h
    assert not no_doc, "public definitions without a docstring:\n" + "\n".join(no_doc)
    assert not no_hint, "robot parameters without a type hint (robot: Robot):\n" + "\n".join(no_hint)


def test_the_docstring_check_can_fail(tmp_path, monkeypatch):
    bare = tmp_path / "bare.py"
    bare.write_text('"""A module."""\n\ndef public(robot):\n    return robot\n\n\ndef _private(robot):\n    return robot\n\n\n'
                    'class Thing:\n    """A thing."""\n\n    def size(self):\n        return 1\n\n    def _hidden(self):\n        return 2\n')
    monkeypatch.setattr(f"{__name__}.PACKAGE", tmp_path)
    assert _missing(bare) == (["bare.py:3 public", "bare.py:14 Thing.size"], ["bare.py:3 public", "bare.py:7 _private"])
