"""Signals around compiled calls: held back while numba code runs, delivered between calls.

A signal whose Python handler runs while a numba dispatcher is typing its
arguments or boxing its results (Ctrl-C during a long kernel) leaves an exception
set inside the call: ``SystemError: CPUDispatcher(...) returned a result with an
exception set``, or a segfault.  Long compiled loops therefore run in chunks, each
inside :func:`deferred_signals`: SIGINT, SIGTERM and friends are blocked for the
chunk (a few milliseconds) and delivered when it returns, so the
``KeyboardInterrupt`` (or the CLI's handler) fires in plain Python between chunks,
where abandoning the computation corrupts nothing.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager

_NAMES = ("SIGINT", "SIGTERM", "SIGHUP", "SIGALRM", "SIGUSR1", "SIGUSR2", "SIGQUIT")
DEFERRED_SIGNALS = frozenset(getattr(signal, n) for n in _NAMES if hasattr(signal, n))


@contextmanager
def deferred_signals() -> Iterator[None]:
    """Hold back asynchronous signals for the duration of the block (POSIX, main thread).

    On leaving the block the previous signal mask is restored; a signal that
    arrived meanwhile is delivered then, and its Python handler (e.g. the
    ``KeyboardInterrupt`` of SIGINT) runs before the next statement.  Elsewhere
    (Windows, other threads -- whose signals Python handles in the main thread
    anyway) this does nothing.
    """
    if not hasattr(signal, "pthread_sigmask") or threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, DEFERRED_SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)
