"""The ``ftastar`` command line: the parser built from one module per command, and dispatch.

Exit codes (:mod:`ftastar.errors`): 0 success (path found), 1 other failures (e.g. a
benchmark mismatch, a colliding path in ``compare``), 2 bad input, 3 no path exists,
4 the vehicle failed to follow the path (``track``), 130 Ctrl-C, 143 SIGTERM.
"""

from __future__ import annotations

import argparse
import contextlib
import signal
import sys
from collections.abc import Iterator
from types import ModuleType

from .. import __version__
from ..errors import EXIT_INPUT, EXIT_INTERRUPTED, EXIT_OK, InputError, Interrupted
from . import compare, generate, mission, plan, results, scenarios, sweep, track, voxelbench
from .common import Parser, ignore_further_signals, install_signal_handlers

#: the commands, in the order ``ftastar --help`` lists them; each has ``add_parser(sub)`` and ``run(args)``
COMMANDS: tuple[ModuleType, ...] = (scenarios, plan, voxelbench, track, generate, sweep, results, compare, mission)


def build_parser() -> argparse.ArgumentParser:
    """The ``ftastar`` parser with every command of :data:`COMMANDS`."""
    p = Parser(prog="ftastar", description="Safe, smooth 3D path planning for AUVs (FT-A* and baselines).")
    p.add_argument("--version", action="version", version=f"ftastar {__version__}",
                   help="print the version and exit")
    sub = p.add_subparsers(dest="command", required=True, parser_class=Parser, metavar="COMMAND",
                           help="one of: " + ", ".join(m.NAME for m in COMMANDS))
    for module in COMMANDS:
        module.add_parser(sub)
    return p


def iter_parsers(parser: argparse.ArgumentParser) -> Iterator[argparse.ArgumentParser]:
    """``parser`` and every sub-command parser below it."""
    yield parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for child in dict.fromkeys(action.choices.values()):
                yield from iter_parsers(child)


def undocumented_arguments(parser: argparse.ArgumentParser) -> list[str]:
    """``"PROG ARG"`` for every argument or option of ``parser`` (and its commands) without help text."""
    missing = []
    for p in iter_parsers(parser):
        for action in p._actions:
            if isinstance(action, argparse._HelpAction):
                continue
            if not action.help or action.help == argparse.SUPPRESS:
                missing.append(f"{p.prog} {'/'.join(action.option_strings) or action.dest}")
    return missing


def dispatch(args: argparse.Namespace) -> int:
    """Run a parsed command and map what ends it to an exit code.

    A user mistake (:class:`~ftastar.errors.InputError`) prints one line and returns 2;
    Ctrl-C or SIGTERM (:class:`~ftastar.errors.Interrupted`) prints ``ftastar: interrupted``
    and returns 128 + the signal number (130 for a plain KeyboardInterrupt).
    """
    try:
        return int(args.func(args))
    except InputError as err:
        print(f"ftastar: error: {err}", file=sys.stderr)
        return EXIT_INPUT
    except KeyboardInterrupt as err:
        ignore_further_signals()
        print("ftastar: interrupted", file=sys.stderr, flush=True)
        return 128 + err.signum if isinstance(err, Interrupted) else EXIT_INTERRUPTED
    except BrokenPipeError:
        # the reader went away (`ftastar ... | head`): stop quietly, as POSIX tools do
        import os

        with contextlib.suppress(OSError):
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_OK


def main(argv: list[str] | None = None) -> int:
    """Parse ``argv`` (default ``sys.argv[1:]``), run the command, return its exit code.

    SIGTERM and SIGINT are turned into :class:`~ftastar.errors.Interrupted` while the command
    runs (so ``kill`` cleans up like Ctrl-C); the previous handlers are restored afterwards.
    """
    saved = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        install_signal_handlers()
        try:
            args = build_parser().parse_args(argv)
        except KeyboardInterrupt as err:
            print("ftastar: interrupted", file=sys.stderr, flush=True)
            return 128 + err.signum if isinstance(err, Interrupted) else EXIT_INTERRUPTED
        return dispatch(args)
    finally:
        import threading

        if threading.current_thread() is threading.main_thread():
            for s, h in saved.items():
                if h is not None:
                    signal.signal(s, h)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
