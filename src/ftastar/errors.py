"""Exceptions that carry a user-facing message.

A user mistake is raised as :class:`InputError` with the offending field, what
was wrong and what is allowed; the CLI prints it on one line and exits 2.
"""

from __future__ import annotations


class FtastarError(Exception):
    """Base class of all ftastar errors."""


class InputError(FtastarError, ValueError):
    """Bad user input (scenario, CLI argument, data file).

    Parameters
    ----------
    field : str
        Dotted path of the offending field, e.g. ``"world.obstacles[2].radius"``,
        or a file name with a line number, e.g. ``"map.3dmap:17"``.
    problem : str
        What was wrong and what is allowed.
    """

    def __init__(self, field: str, problem: str):
        self.field = field
        self.problem = problem
        super().__init__(f"{field}: {problem}" if field else problem)


class PlanningError(FtastarError):
    """An internal failure of a planner that is not a user mistake."""


class Interrupted(KeyboardInterrupt):
    """The run was stopped by a signal (SIGINT or SIGTERM); the CLI exits 128 + signal number.

    A KeyboardInterrupt subclass, so code that cleans up on Ctrl-C cleans up on SIGTERM too.
    """

    def __init__(self, signum: int = 2):
        self.signum = int(signum)
        super().__init__(f"interrupted by signal {self.signum}")


#: The one table of exit codes of the ``ftastar`` command.
EXIT_OK = 0  # success: path found, goal reached, benchmark matched
EXIT_FAIL = 1  # another failure, e.g. a benchmark mismatch
EXIT_INPUT = 2  # bad input: one line naming the field
EXIT_NO_PATH = 3  # no path exists (or no feasible path), or a search budget stopped it
EXIT_TRACK = 4  # the vehicle failed to follow the path (timeout, collision)
EXIT_INTERRUPTED = 130  # Ctrl-C (SIGINT); SIGTERM exits 143 (128 + 15)
