"""Test-only planners for tests/test_sweep.py, loaded by sweep specs through ``imports:``.

Not collected by pytest (no ``test_`` prefix).  Each misbehaves in one way a
real planner might: spins forever inside compiled numba code (signals cannot
interrupt it, only killing the process stops it), raises, or kills its process.
"""

import os
import signal

from numba import njit

from ftastar.planners import PlanResult, register


@njit(cache=False)
def _spin(n):
    s = 0.0
    for i in range(n):
        s += (i % 7) * 1e-9
    return s


@register("test-spin")
class SpinPlanner:
    """Busy-loops in nopython code for about ``iterations`` steps (default: hours)."""

    def __init__(self, iterations: int = 10**13):
        self.iterations = int(iterations)

    def plan(self, problem):
        _spin(self.iterations)
        return PlanResult(self.name, "no_path", message="spun")


@register("test-crash")
class CrashPlanner:
    def __init__(self, text: str = "deliberate planner crash"):
        self.text = text

    def plan(self, problem):
        raise RuntimeError(self.text)


@register("test-segv")
class SegfaultPlanner:
    """Kills its own process with SIGSEGV, like a crash in native code."""

    def __init__(self):
        pass

    def plan(self, problem):
        os.kill(os.getpid(), signal.SIGSEGV)
