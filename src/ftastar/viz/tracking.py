"""Plots of closed-loop tracking: planned vs flown, heading over time (paper Fig. 5), cross-track error.

Each flight is plotted up to where the simulation ended: arrival, a missed goal
plane or a divergence end the run at once, so no orbit swamps the heading plot.
A collision is marked (a cross in 3-D, a vertical line in the time series) at
its first contact; the flight continues past it in the simulation.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from ..outputs import atomic_path
from .scene import PLANNER_COLOURS, plot_scene


def _save(fig, path: Path, option: str) -> None:
    with atomic_path(path, option) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)


def _time_series(runs: dict, value: Callable, ylabel: str, path: Path, title: str = "",
                 option: str = "--out") -> None:
    """One line per planner of ``value(TrackResult)`` against time, saved to ``path``."""
    fig, ax = plt.subplots(figsize=(8, 4))
    for name, (_, tr) in runs.items():
        colour = PLANNER_COLOURS.get(name)
        ax.plot(tr.t, value(tr), color=colour, label=name)
        if math.isfinite(tr.collision_time_s):
            ax.axvline(tr.collision_time_s, color=colour or "k", ls=":", lw=1.0)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    _save(fig, path, option)


def plot_tracking(setup, runs: dict, out_dir, option: str = "--out") -> list[Path]:
    """Write the tracking figures for ``runs`` = {planner: (PlanResult, TrackResult)}.

    Parameters
    ----------
    setup : pipeline.Setup
        The prepared scenario (world, problem).
    runs : dict
        Planner name to ``(PlanResult, TrackResult)``.
    out_dir : path-like
        Existing directory; ``tracking_3d.png``, ``heading.png`` and
        ``cross_track.png`` are written there atomically.
    option : str
        The option named if a file cannot be written.

    Returns
    -------
    list of Path
    """
    out = Path(out_dir)
    paths = {name: res.samples for name, (res, _) in runs.items()}
    fig = plt.figure(figsize=(8, 7))
    ax = fig.add_subplot(111, projection="3d")
    plot_scene(setup.world, paths, setup.problem.start_m, setup.problem.goal_m, ax=ax,
               title=f"{setup.scenario.name}: planned (solid) and flown (dashed)")
    for name, (_, tr) in runs.items():
        P = tr.position
        colour = PLANNER_COLOURS.get(name)
        ax.plot(P[:, 0], P[:, 1], P[:, 2], "--", color=colour, lw=1.2, label=f"{name} flown")
        if tr.collision_point is not None:
            c = tr.collision_point
            ax.scatter([c[0]], [c[1]], [c[2]], marker="x", s=60, color=colour or "k",
                       label=f"{name} collision t = {tr.collision_time_s:.1f} s")
    ax.legend(loc="upper left", fontsize=7)
    files = [out / "tracking_3d.png", out / "heading.png", out / "cross_track.png"]
    fig.tight_layout()
    _save(fig, files[0], option)
    _time_series(runs, lambda tr: np.degrees(np.unwrap(tr.eta[:, 3])), "heading angle (deg)", files[1],
                 "Heading angle over time (cf. paper Figure 5)", option)
    _time_series(runs, lambda tr: tr.cross_track_error_m, "cross-track error (m)", files[2], option=option)
    return files
