"""Formatting shared by every report: JSON-safe values and short human-readable numbers.

One place for the conversions the CLI summaries, JSON outputs, tables and the HTML
report all need, so they agree on how a missing or non-finite number looks.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np


def jsonable(obj: Any) -> Any:
    """Recursively convert numpy scalars/arrays and non-finite floats (to ``None``) for JSON.

    Parameters
    ----------
    obj : any
        Nested dicts, lists, tuples, numpy arrays and scalars.

    Returns
    -------
    any
        The same structure made of ``dict``, ``list``, ``str``, ``int``, ``float``,
        ``bool`` and ``None`` only; ``json.dumps(..., allow_nan=False)`` accepts it.
    """
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, (np.floating, float)):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, np.integer):
        return int(obj)
    return obj


def json_float(x: Any) -> float | None:
    """``float(x)``, or ``None`` when it is not finite (JSON has no NaN)."""
    x = float(x)
    return x if math.isfinite(x) else None


def fmt_value(v: Any, unit: str = "", nd: int = 2) -> str:
    """A number for a summary line: ``nd`` decimals plus ``unit``; ``-`` for None/NaN."""
    if v is None:
        return "-"
    if isinstance(v, (float, np.floating)):
        if not math.isfinite(v):
            return "-"
        return f"{float(v):.{nd}f}{unit}"
    return f"{v}{unit}"


def fmt_point(v: Any) -> str:
    """A point or vector as ``(x, y, z)`` with ``%g`` components."""
    return "(" + ", ".join(f"{x:g}" for x in np.asarray(v, dtype=float).reshape(-1)) + ")"


def clip_message(text: str, limit: int = 300) -> str:
    """Cut a user-facing message to ``limit`` characters (a 200k-element input must not print 600 KB)."""
    text = " ".join(str(text).split())
    return text if len(text) <= limit else text[: limit - 15] + " ... (truncated)"


def fmt_table(v: Any, nd: int = 2, unit: str = "") -> str:
    """A table cell: thousands separators, ``nd`` decimals plus ``unit``; ``–`` for None/NaN, ``∞``, yes/no.

    Parameters
    ----------
    v : None, bool, int, float or numpy scalar
    nd : int
        Decimals of a float.
    unit : str
        Appended to a finite float.
    """
    if v is None:
        return "–"
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    if isinstance(v, (int, np.integer)):
        return f"{int(v):,}"
    v = float(v)
    if math.isinf(v):
        return "∞"
    if math.isnan(v):
        return "–"
    return f"{v:,.{nd}f}{unit}"
