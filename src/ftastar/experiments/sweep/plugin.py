"""The dask worker plugin of sweeps: worker processes ignore SIGINT (imports distributed; loaded lazily)."""

from __future__ import annotations

import signal
import threading
from typing import Any

from distributed.diagnostics.plugin import WorkerPlugin


class IgnoreSigint(WorkerPlugin):
    """A worker process ignores SIGINT: its parent (the nanny, the client) stops it, not the terminal's Ctrl-C.

    Registered by the sweep client on its local cluster; dask applies it to
    restarted workers too.
    """

    name = "ftastar-ignore-sigint"

    def setup(self, worker: Any) -> None:
        """Set SIGINT to ``SIG_IGN`` (the worker's event loop runs in its process's main thread)."""
        if threading.current_thread() is threading.main_thread():
            signal.signal(signal.SIGINT, signal.SIG_IGN)
