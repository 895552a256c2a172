"""The command line answers fast: the parser is built without the heavy libraries, and the robot
description comes from the on-disk cache when its inputs have not changed (sixplusthree.model.cache).
Speed itself is measured by analysis/bench_cli.py, not asserted here."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

HEAVY = ("pinocchio", "scipy", "matplotlib", "meshcat", "coal", "mujoco", "dask")


def test_parser_imports_no_heavy_library():
    code = (
        "import sys, json\n"
        "import sixplusthree.cli as cli\n"
        "parser = cli.build_parser()\n"
        "parser.format_help()\n"
        f"print(json.dumps(sorted(m for m in {list(HEAVY)!r} if m in sys.modules)))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert json.loads(out.stdout) == []


def test_every_command_registers():
    from sixplusthree.cli import COMMANDS, build_parser

    sub = next(a for a in build_parser()._actions if a.dest == "command")
    assert sorted(sub.choices) == sorted(COMMANDS)


def test_parser_constants_agree_with_the_library():
    from sixplusthree.commands import dynamics, simulate
    from sixplusthree.control import scenarios
    from sixplusthree.dynamics.gravity import MOUNTINGS

    assert dynamics.MOUNTINGS == MOUNTINGS
    assert simulate.SCENARIOS == scenarios.SCENARIOS
    assert simulate.LESSONS == scenarios.LESSONS
    assert simulate.DEFAULT_DURATION_S == scenarios.DEFAULT_DURATION_S
    assert simulate.RATE_RANGE_HZ == scenarios.RATE_RANGE_HZ
    assert simulate.MAX_STEPS == scenarios.MAX_STEPS


def test_version_flag(capsys):
    from sixplusthree import __version__
    from sixplusthree.cli import main

    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"sixplusthree {__version__}"


def test_python_m_runs_the_command_line():
    from sixplusthree import __version__

    out = subprocess.run([sys.executable, "-m", "sixplusthree", "--version"], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == f"sixplusthree {__version__}"


@pytest.fixture
def cache_dir(tmp_path, monkeypatch):
    d = tmp_path / "cache"
    monkeypatch.setenv("SIXPLUSTHREE_CACHE_DIR", str(d))
    return d


def _same_robot(a, b) -> None:
    assert a.model == b.model
    assert a.collision_model == b.collision_model and a.visual_model == b.visual_model
    assert len(a.collision_model.collisionPairs) == len(b.collision_model.collisionPairs) > 0
    assert a.urdf_text == b.urdf_text and a.closure_data == b.closure_data
    assert np.array_equal(a.actuated_q, b.actuated_q) and np.array_equal(a.model.armature, b.model.armature)


def test_cache_written_then_read_without_xacro(cache_dir, monkeypatch):
    from sixplusthree.model import loading

    first = loading.load_robot("prototype")
    (entry,) = cache_dir.glob("description-*.json")

    def no_xacro(*a, **k):
        raise AssertionError("the description was rebuilt although the cache holds it")

    monkeypatch.setattr(loading, "build_description", no_xacro)
    second = loading.load_robot("prototype")
    _same_robot(first, second)
    # the cached model computes: closure residual at the reference configuration as without cache
    from sixplusthree.model.assembly import residual_norm
    from sixplusthree.model.configuration import reference_configuration

    q = reference_configuration(second)
    assert residual_norm(second, q) == pytest.approx(residual_norm(first, q), abs=1e-15)


@pytest.mark.parametrize("damage", [b"", b"{not json", b'{"key": "other", "urdf_text": "x", "closure_data": {}}',
                                    b'{"urdf_text": 3}'])
def test_corrupt_cache_entry_is_rebuilt(cache_dir, damage):
    from sixplusthree.model.loading import load_robot

    good = load_robot("prototype")
    (entry,) = cache_dir.glob("description-*.json")
    entry.write_bytes(damage)
    again = load_robot("prototype")
    _same_robot(good, again)
    assert json.loads(entry.read_text())["value"]["urdf_text"] == good.urdf_text  # rewritten whole


def test_changed_parameters_get_their_own_entry(cache_dir):
    from dataclasses import replace

    from sixplusthree.model.loading import load_robot
    from sixplusthree.parameters import load_parameters

    p = load_parameters("prototype")
    load_robot(p)
    load_robot(replace(p, geometry=replace(p.geometry, R_p=p.geometry.R_p * 0.9)))
    assert len(list(cache_dir.glob("description-*.json"))) == 2


def test_parameter_yaml_from_the_cache(cache_dir):
    from sixplusthree.parameters import load_parameters, resolve_path, safe_yaml_load

    text = resolve_path("prototype").read_text()
    fresh = safe_yaml_load(text)
    (entry,) = cache_dir.glob("yaml-*.json")
    assert safe_yaml_load(text) == fresh  # read back from the entry
    entry.write_text('{"key": "x", "value": {}}')  # an entry of another key: ignored and rewritten
    assert safe_yaml_load(text) == fresh and json.loads(entry.read_text())["value"] == fresh
    assert load_parameters("prototype") == load_parameters(resolve_path("prototype"))


def test_only_plain_values_are_cached():
    from sixplusthree.diskcache import plain

    assert plain({"a": [1, 2.5, None, True, "x"], "b": {}})
    assert not plain({1: "int key"}) and not plain({"a": (1, 2)})


def test_cache_off(cache_dir, monkeypatch):
    from sixplusthree.model.loading import load_robot

    monkeypatch.setenv("SIXPLUSTHREE_CACHE_DIR", "off")
    load_robot("prototype")
    assert not cache_dir.exists()


def test_a_command_builds_only_its_own_parser():
    code = (
        "import sys, json, contextlib, io\n"
        "import sixplusthree.cli as cli\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    try:\n"
        "        cli.main(['ik', '--help'])\n"
        "    except SystemExit:\n"
        "        pass\n"
        "print(json.dumps(sorted(m for m in sys.modules if m.startswith('sixplusthree.commands.'))))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert json.loads(out.stdout) == ["sixplusthree.commands.common", "sixplusthree.commands.ik"]


def test_top_level_help_imports_no_command_module_and_no_numpy():
    """``sixplusthree --help`` (and a missing subcommand) is answered by the summary parser,
    whose text is the full parser's: no command module, no numpy."""
    from sixplusthree.cli import build_parser, summary_parser

    assert summary_parser().format_help() == build_parser().format_help()
    code = (
        "import sys, json, contextlib, io\n"
        "import sixplusthree.cli as cli\n"
        "for argv in (['--help'], []):\n"
        "    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):\n"
        "        try:\n"
        "            cli.main(argv)\n"
        "        except SystemExit:\n"
        "            pass\n"
        "print(json.dumps(sorted(m for m in sys.modules if m.split('.')[0] == 'numpy' or m.startswith('sixplusthree.commands'))))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert json.loads(out.stdout) == []


def test_one_configuration_commands_import_no_numba():
    """``ik`` and ``fk`` (and what ``view`` computes for its configuration: the frame's
    violations and the limits block) check their one configuration on the numpy route: numba
    and the compiled kernels are never imported (loading them costs about a second)."""
    code = (
        "import sys, json, contextlib, io\n"
        "import sixplusthree.cli as cli\n"
        "def compiled():\n"
        "    return sorted(m for m in sys.modules if m.split('.')[0] in ('numba', 'llvmlite') or m == 'sixplusthree.model.capsules')\n"
        "seen = {}\n"
        "out = io.StringIO()\n"
        "with contextlib.redirect_stdout(out):\n"
        "    assert cli.main(['ik', '--position-mm', '0', '0', '350', '--rpy-deg', '0', '0', '0', '--json']) == 0\n"
        "seen['ik'] = compiled()\n"
        "theta = [repr(x) for x in json.loads(out.getvalue())['actuated_rad']]\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    assert cli.main(['fk', '--actuated-rad', *theta]) == 0\n"
        "seen['fk'] = compiled()\n"
        "from sixplusthree.commands.view import describe\n"
        "from sixplusthree.model.configuration import reference_configuration\n"
        "from sixplusthree.model.loading import load_robot\n"
        "from sixplusthree.view.scene import SceneOptions, frame_state\n"
        "robot = load_robot('prototype')\n"
        "q = reference_configuration(robot)\n"
        "q[robot.joint_q_index('leg1_theta1')] += 0.1  # a collision and a joint limit to report\n"
        "q[robot.redundant_q[0]] = robot.params.redundancy.beta_limits[1] + 0.2\n"
        "state = frame_state(robot, q, SceneOptions())\n"
        "lines = describe(robot, state, 'test')\n"
        "assert {v.kind for v in state.violations} == {'collision', 'beta_range'}, state.violations\n"
        "assert 'limits            within_limits NO: beta_range, collision' in lines, lines\n"
        "seen['view'] = compiled()\n"
        "print(json.dumps(seen))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout.splitlines()[-1]) == {"ik": [], "fk": [], "view": []}
