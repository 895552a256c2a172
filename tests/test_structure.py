"""The package's structure: the import graph has no cycle and respects the layers, every module
imports in a fresh interpreter, ``import sixplusthree`` stays cheap, and the layout
table of docs/layout.md matches the tree."""

from __future__ import annotations

import ast
import json
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from .conftest import REPO

SRC = REPO / "src"
PACKAGE = SRC / "sixplusthree"


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(SRC).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


MODULES = {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}
UPPER = ("sixplusthree.view", "sixplusthree.report", "sixplusthree.commands")
ANALYSIS = tuple(f"sixplusthree.{p.name}" for p in sorted(PACKAGE.iterdir()) if (p / "__init__.py").is_file()) + (
    "sixplusthree.parameters", "sixplusthree.geometry", "sixplusthree.orientation", "sixplusthree.validation")


def _resolve(importer: str, is_package: bool, module: str | None, level: int) -> str:
    if level == 0:
        return module or ""
    base = importer.split(".") if is_package else importer.split(".")[:-1]
    base = base[: len(base) - (level - 1)]
    return ".".join(base + ([module] if module else []))


def _type_checking_only(tree: ast.Module) -> set[int]:
    """ids of the nodes inside ``if TYPE_CHECKING:`` blocks (imports for annotations only: they
    never run, so they are no edge of the import graph)."""
    out: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and isinstance(node.test, ast.Name) and node.test.id == "TYPE_CHECKING":
            out |= {id(n) for child in node.body for n in ast.walk(child)}
    return out


def import_graph(module_level_only: bool = False) -> dict[str, set[str]]:
    """importer -> the sixplusthree modules it imports (``from . import x`` counts x when x is a
    module). With ``module_level_only``, imports inside functions (lazy ones) are left out.
    Imports under ``if TYPE_CHECKING:`` (annotations only) are not edges."""
    graph: dict[str, set[str]] = {}
    for name, path in MODULES.items():
        tree = ast.parse(path.read_text(), str(path))
        nodes = tree.body if module_level_only else list(ast.walk(tree))
        if module_level_only:  # include imports nested in module-level if/try blocks
            nodes = [n for top in tree.body if not isinstance(top, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef))
                     for n in ast.walk(top)]
        typing_only = _type_checking_only(tree)
        nodes = [n for n in nodes if id(n) not in typing_only]
        edges = set()
        for node in nodes:
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = _resolve(name, path.name == "__init__.py", node.module, node.level)
                targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in MODULES else base for a in node.names]
            else:
                continue
            for t in targets:
                while t and t not in MODULES:  # "sixplusthree.x.y.attr" -> the module that holds it
                    t = t.rpartition(".")[0]
                if t.startswith("sixplusthree") and t != name:
                    edges.add(t)
        graph[name] = edges
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of the graph as a list of nodes, or None."""
    colour = dict.fromkeys(graph, 0)  # 0 new, 1 on the stack, 2 done
    stack: list[str] = []

    def visit(n: str) -> list[str] | None:
        colour[n] = 1
        stack.append(n)
        for m in sorted(graph.get(n, ())):
            if colour.get(m, 2) == 1:
                return stack[stack.index(m):] + [m]
            if colour.get(m) == 0 and (c := visit(m)):
                return c
        stack.pop()
        colour[n] = 2
        return None

    for n in sorted(graph):
        if colour[n] == 0 and (c := visit(n)):
            return c
    return None


def test_find_cycle_finds_a_cycle():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set(), "c": {"a", "b"}}) is None


def test_the_import_graph_has_no_cycle():
    graph = import_graph()
    assert len(graph) == len(MODULES) > 40
    assert "sixplusthree.model.configuration" in graph["sixplusthree.commands.ik"]  # the parser sees edges
    assert find_cycle(graph) is None, f"import cycle: {' -> '.join(find_cycle(graph))}"


@pytest.mark.parametrize(
    "layer, forbidden",
    [
        ("sixplusthree.kinematics", ("sixplusthree.model", "sixplusthree.view", "sixplusthree.commands",
                                     "sixplusthree.singularity", "sixplusthree.description")),
        ("sixplusthree.singularity", ("sixplusthree.model", "sixplusthree.view", "sixplusthree.commands")),
        ("sixplusthree.model", ("sixplusthree.view", "sixplusthree.commands")),
        ("sixplusthree.geometry", ("sixplusthree.kinematics", "sixplusthree.model", "sixplusthree.view")),
        ("sixplusthree.io", ("sixplusthree.model", "sixplusthree.view", "sixplusthree.commands")),
        ("sixplusthree.control", UPPER),
        ("sixplusthree.simulation", UPPER),
        ("sixplusthree.dynamics", UPPER),
        ("sixplusthree.workspace", UPPER),
        ("sixplusthree.export", UPPER),
        ("sixplusthree.sweep", ("sixplusthree.report", "sixplusthree.commands")),
        ("sixplusthree.view", ("sixplusthree.report", "sixplusthree.commands")),
        ("sixplusthree.report", ("sixplusthree.commands",)),
        # the protocol and the shared tables sit low: nothing above io and errors
        *[(m, ANALYSIS) for m in ("sixplusthree.study", "sixplusthree.progress", "sixplusthree.figures",
                                  "sixplusthree.paper", "sixplusthree.timing")],
    ],
)
def test_layers_import_only_downwards(layer, forbidden):
    """Lazy imports inside functions count too: the numpy kinematics never reaches Pinocchio code."""
    graph = import_graph()
    bad = sorted(f"{a} -> {b}" for a, deps in graph.items() if a == layer or a.startswith(layer + ".")
                 for b in deps if any(b == f or b.startswith(f + ".") for f in forbidden))
    assert not bad, bad


# Modules that import by a computed name, and the module-level table of literal names it draws from
# (PEP 562 lazy attributes, the lazy subcommands): every name in the table must exist.
COMPUTED_IMPORTS = {"sixplusthree": "_API", "sixplusthree.view": "_EXPORTS", "sixplusthree.cli": "COMMANDS"}


def _import_calls(tree: ast.Module) -> list[ast.Call]:
    calls = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            f = node.func
            fname = f.attr if isinstance(f, ast.Attribute) else f.id if isinstance(f, ast.Name) else ""
            if fname in ("import_module", "__import__"):
                calls.append(node)
    return calls


def test_no_module_is_imported_by_a_computed_name():
    """Every import is a statement the import graph sees, or a call with a literal name; the
    lazy tables of COMPUTED_IMPORTS are the only exception, and each of their names resolves."""
    bad = []
    for name, path in MODULES.items():
        for call in _import_calls(ast.parse(path.read_text(), str(path))):
            literal = call.args and isinstance(call.args[0], ast.Constant) and isinstance(call.args[0].value, str)
            if not literal and name not in COMPUTED_IMPORTS:
                bad.append(f"{name}:{call.lineno}")
    assert not bad, f"imports by a computed name (the import graph cannot see them): {bad}"
    for name, table in COMPUTED_IMPORTS.items():
        tree = ast.parse(MODULES[name].read_text())
        values = [n.value for n in tree.body if isinstance(n, (ast.Assign, ast.AnnAssign))
                  and any(isinstance(t, ast.Name) and t.id == table for t in (n.targets if isinstance(n, ast.Assign) else [n.target]))]
        assert len(values) == 1, f"{name}.{table}: a module-level literal table"
        names = ast.literal_eval(values[0])
        targets = set(names.values()) if isinstance(names, dict) else {f"sixplusthree.commands.{n}" for n in names}
        for t in targets:
            t = t if t.startswith("sixplusthree") else f"{name}.{t}"
            assert t in MODULES, f"{name}.{table} names {t}, which is not a module"
    assert not any("import_study" in p.read_text() for p in MODULES.values())


def _all_studies() -> dict[str, list]:
    """Every module of the package imported; its module-level Study objects by module."""
    import importlib

    from sixplusthree.study import Study

    found = {}
    for name in sorted(MODULES):
        mod = importlib.import_module(name)
        studies = [v for v in vars(mod).values() if isinstance(v, Study)]
        if studies:
            found[name] = studies
    return found


def test_every_study_follows_the_protocol():
    """Each Study: an options dataclass with validate() that its defaults pass, compute(robot,
    options, progress) and write(result, out), a result type with summary(), one name per study."""
    import dataclasses
    import inspect

    found = _all_studies()
    by_name: dict[str, object] = {}
    for studies in found.values():
        for st in studies:
            assert isinstance(st.name, str) and re.fullmatch(r"[a-z_]+\.[a-z0-9_]+", st.name), st.name
            assert by_name.setdefault(st.name, st) is st, f"two studies named {st.name}"
            assert dataclasses.is_dataclass(st.options) and callable(getattr(st.options, "validate", None)), st.name
            fields = dataclasses.fields(st.options)
            inputs = [f.name for f in fields if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING]
            if not inputs:
                st.options().validate()  # the defaults are valid options
            else:  # a study of a user's input file (e.g. waypoints): only that input lacks a default
                assert inputs == [fields[0].name], (st.name, inputs)
            params = list(inspect.signature(st.compute).parameters.values())
            assert [p.name for p in params[:3]] == ["robot", "options", "progress"], (st.name, params)
            assert all(p.default is not inspect.Parameter.empty for p in params[3:]), st.name
            assert len(inspect.signature(st.write).parameters) == 2, st.name
            ret = inspect.signature(st.compute).return_annotation
            if isinstance(ret, str):  # postponed annotation: the name in the compute's module
                ret = eval(ret, vars(inspect.getmodule(st.compute)))  # noqa: S307
            assert ret is not None and callable(getattr(ret, "summary", None)), (st.name, ret)
    # every package that has studies exposes them as Study objects
    for expected in ("workspace.translational", "workspace.orientational", "workspace.counterpart", "singularity.locus",
                     "singularity.maps", "singularity.eq35", "dynamics.table", "model.description", "view.scene",
                     "performance.hot_paths", "calibrate.simulate", "calibrate.identify", "calibrate.evaluate",
                     "calibrate.plan", "calibrate.jig"):
        assert expected in by_name, expected


def test_the_report_plan_builds_valid_options_for_every_mode():
    """The report's table of studies: every stage's options build its study's options dataclass
    and validate, in every mode (a renamed field fails here, not after minutes of a report)."""
    from sixplusthree.report.plan import default_stages
    from sixplusthree.report.stage import MODES, build_options

    stages = default_stages()
    assert len({st.key for st in stages}) == len(stages)
    for st in stages:
        assert not hasattr(st, "branch")
        if st.study is None:
            assert st.run is not None, st.key
            continue
        for mode in MODES:
            opts = st.options_for(mode)
            build_options(st.study.options, {**opts, "jobs": 2} if st.jobs else opts).validate()


def test_analysis_scripts_use_the_library_not_the_commands():
    for script in sorted((REPO / "analysis").glob("*.py")):
        text = script.read_text()
        assert "sixplusthree.commands" not in text and "from sixplusthree import commands" not in text, script.name


def _fresh(code: str) -> dict:
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO, timeout=300)
    assert res.returncode == 0, res.stderr
    return json.loads(res.stdout.strip().splitlines()[-1])


def _topological(graph: dict[str, set[str]]) -> list[str]:
    order, seen = [], set()

    def visit(n):
        if n in seen:
            return
        seen.add(n)
        for m in sorted(graph.get(n, ())):
            visit(m)
        order.append(n)

    for n in sorted(graph):
        visit(n)
    return order


@pytest.mark.slow
@pytest.mark.parametrize("direction", ["dependencies first", "dependents first"])
def test_every_module_imports_in_a_fresh_interpreter(direction):
    """Dependents first imports each module before the modules it needs: a cycle that the import
    order hides elsewhere fails here."""
    order = _topological(import_graph(module_level_only=True))
    if direction == "dependents first":
        order = order[::-1]
    code = ("import importlib, json\n"
            f"names = {order!r}\n"
            "for n in names:\n    importlib.import_module(n)\n"
            "print(json.dumps(len(names)))")
    assert _fresh(code) == len(MODULES)


def test_import_sixplusthree_is_cheap_and_view_does_not_load_meshcat():
    heavy = ["numpy", "pinocchio", "matplotlib", "meshcat", "xacro", "coal"]
    code = ("import json, sys\n"
            "import sixplusthree\n"
            f"a = [m for m in {heavy!r} if m in sys.modules]\n"
            "import sixplusthree.view\n"
            f"b = [m for m in {heavy!r} if m in sys.modules]\n"
            "import sixplusthree.singularity.study, sixplusthree.singularity.maps\n"
            f"c = [m for m in {heavy!r} if m in sys.modules]\n"
            "sixplusthree.view.RobotScene\n"
            "print(json.dumps({'a': a, 'b': b, 'c': c, 'v': sixplusthree.__version__, "
            "'meshcat': 'meshcat' in sys.modules}))")
    r = _fresh(code)
    assert r["a"] == [] and r["b"] == [], r
    assert "meshcat" not in r["c"] and "matplotlib" not in r["c"] and "pinocchio" not in r["c"], r
    assert r["meshcat"] is True  # the lazy attribute does load the scene
    assert r["v"] == tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["version"]


def test_the_top_level_api_resolves():
    import sixplusthree as s3
    from sixplusthree.model.configuration import solve_pose

    assert s3.solve_pose is solve_pose and set(s3.__all__) <= set(dir(s3))
    for name in s3.__all__:
        assert getattr(s3, name) is not None
    with pytest.raises(AttributeError):
        s3.no_such_name  # noqa: B018


def test_xacro_is_expanded_once_per_parameter_content(tmp_path, monkeypatch):
    from sixplusthree.description import urdf
    from sixplusthree.parameter_files import resolve_path
    from sixplusthree.parameters import load_parameters

    calls = []
    run = urdf._run_xacro
    monkeypatch.setattr(urdf, "_XACRO_CACHE", {})
    monkeypatch.setattr(urdf, "_run_xacro", lambda p, m: calls.append(p.name) or run(p, m))
    a = urdf.build_description("prototype").urdf
    assert urdf.build_description(load_parameters("prototype", warn=False)).urdf == a and calls == ["prototype"]
    changed = tmp_path / "prototype.yaml"
    changed.write_text(resolve_path("prototype").read_text().replace("l4: 0.05", "l4: 0.051", 1))
    b = urdf.build_description(changed).urdf
    assert len(calls) == 2 and b != a


def test_layout_table_matches_the_tree():
    rows = [r for r in (REPO / "docs" / "layout.md").read_text().splitlines() if r.startswith("| `")]
    listed = {}
    for row in rows:
        path, what = row.split("|")[1:3]
        path = path.strip().strip("`")
        assert (REPO / path).exists(), f"docs/layout.md lists {path}, which does not exist"
        listed[path] = what
    for module in sorted(PACKAGE.rglob("*.py")):
        rel = module.relative_to(REPO).as_posix()
        if module.name == "__init__.py" or rel in listed:
            continue
        folder = module.parent.relative_to(REPO).as_posix() + "/"
        assert folder in listed, f"{rel}: no docs/layout.md row for it or its folder"
        assert re.search(rf"`{re.escape(module.name)}`", listed[folder]), f"docs/layout.md row {folder} does not name {module.name}"
    for script in sorted((REPO / "analysis").glob("*.py")):
        assert f"`{script.name}`" in listed["analysis/"], f"docs/layout.md row analysis/ does not name {script.name}"
