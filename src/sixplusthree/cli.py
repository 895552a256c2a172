"""The ``sixplusthree`` command line. Each subcommand lives in ``sixplusthree.commands.<name>``
and exposes ``register(subparsers)``; the handler it sets returns an exit status.

Bad input is reported as one line on stderr with exit status 2 and no traceback: argparse
errors, and every :class:`~sixplusthree.errors.SixPlusThreeError` a handler raises (InputError,
BudgetError, ParameterError, OutputError, UnreachablePoseError, ...). Any other exception is a
bug and keeps its traceback (exit status 1), so that it is seen and fixed.
"""

from __future__ import annotations

import argparse
import importlib
import re
import sys
import warnings

from .errors import SixPlusThreeError

#: every subcommand: module ``sixplusthree.commands.<name>``
COMMANDS = ("urdf", "info", "ik", "fk", "singularity", "workspace", "dynamics", "simulate", "export", "view", "explore", "report",
            "sweep", "path", "identify", "calibrate")
#: the one-line help each subcommand's parser registers: ``sixplusthree --help`` prints these
#: without importing the command modules (and so numpy); a test checks the text equals the full parser's
COMMAND_HELP = {
    "urdf": "generate the URDF of the opened tree and the closure sidecar",
    "info": "print a summary of the closed-loop model",
    "ik": "inverse kinematics: motor angles and tree configuration of a platform pose",
    "fk": "forward kinematics: platform pose and beta from the nine motor angles",
    "singularity": "singularity analysis (Sec. IV): check a pose, beta locus, workspace maps",
    "workspace": "translational and orientational workspaces (Sec. VII) with collisions",
    "dynamics": "dynamics: exact and leg models, felt inertia, counterweights, tables",
    "simulate": "simulate the robot under position control or in the collaborative mode with a simulated user",
    "export": "export the robot to other formats (mjcf: MuJoCo XML with the loops closed)",
    "view": "show the robot in meshcat (served, --html page or --png screenshot)",
    "explore": "interactive explorer in the browser: move the platform, beta and the gripper, see every limit live",
    "report": "build the whole robot report (HTML page, Markdown twin, summary.json, figures, data)",
    "sweep": "parameter sweep of the design on Dask (resumable, Parquet results, Pareto figures)",
    "path": "check, simulate or export a motion given as waypoints",
    "identify": "identify the dynamic parameters from encoder and motor-torque logs",
    "calibrate": "kinematic calibration: per-leg geometry and encoder zeros from measured poses",
}


# Every float literal with a leading minus, so that ``--position-mm -1e2 0 350`` reads -1e2 as a
# number (argparse's own matcher knows only -5 and -.5). -inf and -nan parse too; the commands'
# finite() then refuses them with a one-line error that names the flag.
NEGATIVE_NUMBER = re.compile(
    r"^-(?:(?:\d[\d_]*)?\.?\d[\d_]*(?:[eE][+-]?\d+)?|\d[\d_]*\.(?:[eE][+-]?\d+)?|inf(?:inity)?|nan)$",
    re.IGNORECASE,
)


class _Parser(argparse.ArgumentParser):
    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = NEGATIVE_NUMBER

    def parse_known_args(self, args=None, namespace=None):
        return super().parse_known_args(self._glue_dash_values(sys.argv[1:] if args is None else list(args)), namespace)

    def _glue_dash_values(self, args: list[str]) -> list[str]:
        """``--branch -/outer/p`` -> ``--branch=-/outer/p``: argparse reads a value that starts
        with '-' as an option. Every option of this parser that takes exactly one value gets the
        next word as its value when that word starts with '-' and is not an option of this parser
        (negative numbers parse anyway, through NEGATIVE_NUMBER). Each subparser does the same
        with the words it receives."""
        single = {s for a in self._actions if a.option_strings and a.nargs is None and a.const is None
                  and isinstance(a, argparse._StoreAction) for s in a.option_strings}
        out, i = [], 0
        while i < len(args):
            word = args[i]
            if word == "--":
                out.extend(args[i:])
                break
            nxt = args[i + 1] if i + 1 < len(args) else None
            if (word in single and nxt is not None and nxt.startswith("-") and nxt != "--"
                    and nxt.split("=", 1)[0] not in self._option_string_actions):
                out.append(f"{word}={nxt}")
                i += 2
                continue
            out.append(word)
            i += 1
        return out

    def error(self, message: str):  # one line, exit 2 (argparse prints usage otherwise)
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        raise SystemExit(2)


class _Version(argparse.Action):
    """``--version``: the package metadata is read only when asked for."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS, help="show the version and exit"):
        super().__init__(option_strings=option_strings, dest=dest, default=default, nargs=0, help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        from . import __version__

        sys.stdout.write(f"sixplusthree {__version__}\n")
        parser.exit()


def _top_parser() -> tuple[argparse.ArgumentParser, argparse._SubParsersAction]:
    parser = _Parser(prog="sixplusthree", description="Model, analyse and simulate the backdrivable kinematically "
                     "redundant (6+3)-DOF hybrid parallel robot 3-[R(RR-RRR)SR]. SI units inside; flags in mm or "
                     "deg say so in their names.")
    parser.add_argument("--version", action=_Version)
    return parser, parser.add_subparsers(dest="command", required=True, parser_class=_Parser)


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The parser of every subcommand (or of ``only``, the one being run: the others' modules
    are then not imported). It imports only the command modules' parser code: no Pinocchio,
    scipy, matplotlib or meshcat (each handler imports what it needs when it runs)."""
    parser, sub = _top_parser()
    for name in COMMANDS if only is None else (only,):
        importlib.import_module(f"sixplusthree.commands.{name}").register(sub)
    return parser


def summary_parser() -> argparse.ArgumentParser:
    """The top-level parser with every subcommand's name and one-line help (:data:`COMMAND_HELP`)
    but none of their flags: what ``sixplusthree --help``, ``--version`` and a missing or unknown
    subcommand need, built without importing a command module (no numpy). Its help text is
    that of :func:`build_parser` (tested)."""
    parser, sub = _top_parser()
    for name in COMMANDS:
        sub.add_parser(name, help=COMMAND_HELP[name])
    return parser


def _command_of(argv: list[str]) -> str | None:
    """The subcommand named by ``argv`` (its first word that is not an option), if it is one."""
    word = next((a for a in argv if not a.startswith("-")), None)
    return word if word in COMMANDS else None


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``sixplusthree``: parse ``argv`` (default ``sys.argv[1:]``), run the command's handler
    and return its exit status (2 with a one-line message on bad input)."""
    argv = sys.argv[1:] if argv is None else list(argv)
    only = _command_of(argv)
    # without a subcommand the parser only prints help or an error and exits: no command module
    parser = build_parser(only=only) if only is not None else summary_parser()
    args = parser.parse_args(argv)
    from .io import Terminated, install_signal_handlers  # after parsing: --help needs neither (io imports numpy)
    from .memory import keep_freed_memory

    install_signal_handlers()  # SIGTERM/SIGHUP clean up as Ctrl-C does; a file-size limit is an error line
    keep_freed_memory()  # the batch studies reuse their freed arrays (sixplusthree.memory)
    with warnings.catch_warnings():
        warnings.simplefilter("default")
        warnings.formatwarning = lambda m, c, *a, **k: f"sixplusthree: warning: {m}\n"
        try:
            return int(args.handler(args) or 0)
        except SixPlusThreeError as exc:
            sys.stderr.write(f"sixplusthree: error: {_one_line(str(exc))}\n")
            return 2
        except Terminated as exc:
            sys.stderr.write(f"sixplusthree: terminated (signal {exc.signum})\n")
            return 128 + exc.signum
        except KeyboardInterrupt:
            sys.stderr.write("sixplusthree: interrupted\n")
            return 130
        except BrokenPipeError:  # output piped into `head` and the like
            sys.stderr.close()
            return 0


def _one_line(text: str) -> str:
    return " ".join(text.split()) or "(no message)"


if __name__ == "__main__":
    raise SystemExit(main())
