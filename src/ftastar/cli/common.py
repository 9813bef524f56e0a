"""What every ``ftastar`` command shares: one-line parse errors, typed option values, outputs, progress, signals.

The command modules (``cli/plan.py``, ``cli/track.py``, ...) build their parsers
from these helpers so that a bad value is refused the same way everywhere: one
line ``ftastar: error: <option>: <problem>`` and exit 2
(:data:`ftastar.errors.EXIT_INPUT`).
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import shutil
import signal
import sys
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any, NoReturn

from ..errors import EXIT_INPUT, InputError, Interrupted
from ..outputs import check_output_dir, check_output_file, make_output_dir

#: the largest seed accepted (numpy's legacy seeding and most RNGs take 32-bit seeds)
MAX_SEED = 2**32 - 1


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line on stderr (no usage block) and exit 2."""

    def error(self, message: str) -> NoReturn:
        """Print ``ftastar: error: MESSAGE (see 'PROG --help')`` on one line and exit 2."""
        one = " ".join(message.split())
        print(f"ftastar: error: {one} (see '{self.prog} --help')", file=sys.stderr)
        raise SystemExit(EXIT_INPUT)


# ----------------------------------------------------------- typed option values
def seed_value(text: str) -> int:
    """An ``argparse`` type: an integer seed in [0, 2**32-1]."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer in [0, {MAX_SEED}], got {text!r}") from None
    if not 0 <= v <= MAX_SEED:
        raise argparse.ArgumentTypeError(f"must be an integer in [0, {MAX_SEED}], got {text!r}")
    return v


def int_value(minimum: int | None = None, maximum: int | None = None) -> Callable[[str], int]:
    """An ``argparse`` type: an integer in [minimum, maximum] (either bound optional)."""

    def parse(text: str) -> int:
        want = _range_text("an integer", minimum, maximum)
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be {want}, got {text!r}") from None
        if (minimum is not None and v < minimum) or (maximum is not None and v > maximum):
            raise argparse.ArgumentTypeError(f"must be {want}, got {text!r}")
        return v

    return parse


def float_value(minimum: float | None = None, *, positive: bool = False,
                maximum: float | None = None) -> Callable[[str], float]:
    """An ``argparse`` type: a finite float, ``> 0`` when ``positive``, else ``>= minimum``; ``<= maximum``."""

    def parse(text: str) -> float:
        if positive:
            want = "a finite number > 0" + (f" and <= {maximum:g}" if maximum is not None else "")
        else:
            want = _range_text("a finite number", minimum, maximum)
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be {want}, got {text!r}") from None
        if (not math.isfinite(v) or (positive and v <= 0) or (minimum is not None and v < minimum)
                or (maximum is not None and v > maximum)):
            raise argparse.ArgumentTypeError(f"must be {want}, got {text!r}")
        return v

    return parse


def _range_text(what: str, lo: float | None, hi: float | None) -> str:
    if lo is not None and hi is not None:
        return f"{what} in [{lo:g}, {hi:g}]"
    if lo is not None:
        return f"{what} >= {lo:g}"
    if hi is not None:
        return f"{what} <= {hi:g}"
    return what


def parse_params(pairs: list[str] | None, option: str = "--param") -> dict[str, Any]:
    """``--param KEY=VALUE`` pairs as a dict, each value parsed as YAML.

    Parameters
    ----------
    pairs : list of str, optional
        The raw option values.
    option : str
        The option's name, for the messages.

    Returns
    -------
    dict
        ``{key: value}``; values parsed by :func:`ftastar.yaml_io.load_yaml_text`
        (so ``1`` is an int, ``[1, 2]`` a list, ``true`` a bool).

    Raises
    ------
    InputError
        A pair without ``=``, an empty key, a key given twice, or a value that is not valid YAML
        (the message names ``--param KEY``).
    """
    from ..yaml_io import load_yaml_text

    out: dict[str, Any] = {}
    for p in pairs or []:
        if "=" not in p:
            raise InputError(option, f"expected KEY=VALUE, got {p!r}")
        k, v = p.split("=", 1)
        k = k.strip()
        if not k:
            raise InputError(option, f"empty parameter name in {p!r}; expected KEY=VALUE")
        if k in out:
            raise InputError(f"{option} {k}", "given twice; give each parameter once")
        out[k] = load_yaml_text(v, f"{option} {k}")
    return out


# --------------------------------------------------------------- common options
def add_seed(parser: argparse.ArgumentParser, help_text: str = "seed for stochastic planners (default 0)") -> None:
    """Add ``--seed`` (an integer in [0, 2**32-1], default 0)."""
    parser.add_argument("--seed", type=seed_value, default=0, metavar="N", help=help_text + f"; 0..{MAX_SEED}")


def add_max_memory(parser: argparse.ArgumentParser) -> None:
    """``--max-memory SIZE``: the process's memory cap (a search that would pass it stops, exit 3)."""
    parser.add_argument("--max-memory", default=None, metavar="SIZE",
                        help="memory cap for the whole run, e.g. 8G, 500M or 60%% (default: 80%% of the memory "
                             "available); a search that would pass it stops with exit 3 and says how far it got")


def max_memory(args: argparse.Namespace) -> int | str:
    """The ``--max-memory`` value in bytes (``"auto"`` when not given)."""
    from ..world.grid import parse_memory

    value = getattr(args, "max_memory", None)
    return "auto" if value is None else parse_memory(value, "--max-memory")


def add_quiet(parser: argparse.ArgumentParser) -> None:
    """Add ``--quiet``: no summary, progress or 'wrote' lines; errors are still printed."""
    parser.add_argument("--quiet", "-q", action="store_true",
                        help="print no summary, progress or 'wrote ...' lines (errors are still printed)")


def chatty(args: argparse.Namespace) -> bool:
    """True when human-readable lines may be printed (neither ``--quiet`` nor ``--json``)."""
    return not (getattr(args, "quiet", False) or getattr(args, "json", False))


def show_progress(args: argparse.Namespace, stream: Any = None) -> bool:
    """True when a progress bar should be drawn: not ``--quiet`` and ``stderr`` is a terminal.

    A bar redrawn with carriage returns is noise in a log file, so it is shown only on a terminal.
    """
    s = sys.stderr if stream is None else stream
    if getattr(args, "quiet", False):
        return False
    try:
        return bool(s.isatty())
    except (AttributeError, ValueError):
        return False


# --------------------------------------------------------------- output checks
def _probe_write(start: Path, option: str) -> None:
    """Create and delete a file in the nearest existing directory of ``start`` (permissions alone lie to root)."""
    probe = start
    while not probe.exists():
        probe = probe.parent
    try:
        fd, tmp = tempfile.mkstemp(prefix=".ftastar-probe.", suffix=".part", dir=probe)
        os.close(fd)
        os.unlink(tmp)
    except OSError as err:
        raise InputError(option, f"cannot create files under {str(probe)!r} ({err.strerror or err}); "
                                 "give a writable location") from None


def check_file_option(path: str | os.PathLike | None, option: str,
                      suffixes: tuple[str, ...] | None = None) -> Path | None:
    """Check a file destination before any work: writable, a regular file, an allowed suffix.

    Parameters
    ----------
    path : path-like or None
        The option's value (None: the option was not given; returns None).
    option : str
        The option's name (``"--html"``), for the message.
    suffixes : tuple of str, optional
        Allowed lower-case suffixes (``(".png", ".pdf")``).
    """
    if path is None:
        return None
    p = check_output_file(path, option)
    if suffixes is not None and p.suffix.lower() not in suffixes:
        allowed = ", ".join(s.lstrip(".") for s in suffixes)
        raise InputError(option, f"{str(p)!r} has an unsupported extension {p.suffix or '(none)'!r}; allowed: {allowed}")
    _probe_write(p.parent if str(p.parent) else Path("."), option)
    return p


def check_dir_option(path: str | os.PathLike | None, option: str, files: tuple[str, ...] = ()) -> Path | None:
    """Check a directory destination before any work (writable, not a file); None passes through.

    ``files`` are the names the command will write inside it: each must be creatable or
    replaceable as a regular file (not, say, a directory of that name).
    """
    if path is None:
        return None
    p = check_output_dir(path, option)
    for name in files:
        check_output_file(p / name, option)
    _probe_write(p, option)
    return p


def output_dir(path: str | os.PathLike, option: str) -> Path:
    """Create the output directory (checked) and return it."""
    return make_output_dir(path, option)


@contextlib.contextmanager
def staging_dir(out_dir: Path, option: str) -> Iterator[Path]:
    """A temporary directory inside ``out_dir`` whose files are moved into ``out_dir`` on success.

    For library functions that write several files into a directory themselves: each file
    appears complete or not at all; on failure or interruption the staging directory is removed.
    """
    try:
        tmp = Path(tempfile.mkdtemp(prefix=".stage.", suffix=".part", dir=out_dir))
    except OSError as err:
        raise InputError(option, f"cannot write under {str(out_dir)!r}: {err.strerror or err}") from None
    try:
        yield tmp
        for f in sorted(tmp.iterdir()):
            os.replace(f, out_dir / f.name)
    except OSError as err:
        raise InputError(option, f"cannot write into {str(out_dir)!r}: {err.strerror or err}") from None
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


# --------------------------------------------------------------------- signals
def _raise_interrupted(signum: int, frame: Any) -> None:
    raise Interrupted(signum)


def install_signal_handlers() -> None:
    """SIGTERM (and SIGINT) raise :class:`ftastar.errors.Interrupted` in the main thread.

    So ``kill PID`` runs the same cleanup as Ctrl-C (temporary files removed, clusters closed)
    and the command exits 128 + the signal number with one line.  Does nothing outside the
    main thread.
    """
    import threading

    if threading.current_thread() is not threading.main_thread():
        return
    signal.signal(signal.SIGTERM, _raise_interrupted)
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        signal.signal(signal.SIGINT, _raise_interrupted)


def ignore_further_signals() -> None:
    """While reporting an interruption, a second Ctrl-C or SIGTERM must not print a traceback."""
    import threading

    if threading.current_thread() is threading.main_thread():
        for s in (signal.SIGINT, signal.SIGTERM):
            signal.signal(s, signal.SIG_IGN)


def add_export(parser: argparse.ArgumentParser, what: str) -> None:
    """``--export FILE`` (repeatable): write ``what`` in the format of the file's extension (docs/exports.md)."""
    from ..export import EXPORT_FORMATS

    parser.add_argument("--export", action="append", metavar="FILE",
                        help=f"export {what} to FILE, the format by extension: {', '.join(EXPORT_FORMATS)} "
                             "(repeatable; lat/lon formats need a scenario 'datum:' or a geographic terrain; "
                             "docs/exports.md)")
    add_export_tolerance(parser)


def add_export_tolerance(parser: argparse.ArgumentParser) -> None:
    """``--export-tolerance M``: export only the samples needed to stay within M metres of the full track."""
    parser.add_argument("--export-tolerance", type=float, default=None, metavar="M",
                        help="with --export: write only the samples that keep the exported polyline within M metres "
                             "of the full one (3-D Douglas-Peucker; waypoints and speed changes kept), e.g. for "
                             "autopilots that cap mission items (default: every sample)")


def export_tolerance(args: argparse.Namespace) -> float | None:
    """The checked ``--export-tolerance`` (None: every sample); an InputError naming it when bad."""
    from ..export import check_export_tolerance

    return check_export_tolerance(getattr(args, "export_tolerance", None), getattr(args, "export", None))


def check_exports(paths: list[str] | None) -> list[Path]:
    """Check ``--export`` destinations before any work (extension, directory, writable); [] when none."""
    from ..export import check_export_paths

    out = check_export_paths(paths, "--export")
    for p in out:
        _probe_write(p.parent if str(p.parent) else Path("."), "--export")
    return out


def check_exports_frame(paths: list[Path], setup: Any) -> None:
    """After the world is built, before planning: refuse lat/lon ``--export`` formats without a geographic frame."""
    if paths:
        from ..export import check_export_frame
        from ..world.frames import frame_of

        check_export_frame(paths, frame_of(setup), "--export")


def add_help_params(parser: argparse.ArgumentParser) -> None:
    """``--help-params``: print the chosen planner's declared parameters and exit."""
    parser.add_argument("--help-params", action="store_true",
                        help="print the parameters of the planner (--planner, else the scenario's) and exit")


def print_help_params(args: argparse.Namespace) -> int:
    """Print the declared parameters of ``--planner`` (or of the scenario's planner section)."""
    from ..planners.registry import describe_params

    names = args.planner if isinstance(args.planner, list) else [args.planner] if args.planner else []
    if not names:
        from ..world.scenario import load_scenario

        names = [load_scenario(args.scenario).planner.name]
    print("\n\n".join(describe_params(n) for n in names))
    return 0
