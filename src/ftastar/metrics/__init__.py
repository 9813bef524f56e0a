"""Path quality metrics (one module, used by every command)."""

from .path_metrics import path_metrics

__all__ = ["path_metrics"]
