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
