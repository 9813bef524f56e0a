"""Plots of closed-loop tracking: planned vs flown, heading over time (paper Fig. 5), cross-track error."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from .scene import PLANNER_COLOURS, plot_scene


def _time_series(runs: dict, value, ylabel: str, path, title: str = "") -> None:
    """One line per planner of ``value(TrackResult)`` against time, saved to ``path``."""
    fig, ax = plt.subplots(figsize=(8, 4))
    for name, (_, tr) in runs.items():
        ax.plot(tr.t, value(tr), color=PLANNER_COLOURS.get(name), label=name)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_tracking(setup, runs: dict, out_dir) -> list[Path]:
    """``runs``: {planner: (PlanResult, TrackResult)}.  Writes three PNGs, returns their paths."""
    out = Path(out_dir)
    paths = {}
    for name, (res, tr) in runs.items():
        paths[name] = res.samples
    fig = plt.figure(figsize=(8, 7))
    ax = fig.add_subplot(111, projection="3d")
    plot_scene(setup.world, paths, setup.problem.start_m, setup.problem.goal_m, ax=ax,
               title=f"{setup.scenario.name}: planned (solid) and flown (dashed)")
    for name, (res, tr) in runs.items():
        P = tr.position
        ax.plot(P[:, 0], P[:, 1], P[:, 2], "--", color=PLANNER_COLOURS.get(name), lw=1.2, label=f"{name} flown")
    ax.legend(loc="upper left", fontsize=7)
    files = [out / "tracking_3d.png", out / "heading.png", out / "cross_track.png"]
    fig.tight_layout()
    fig.savefig(files[0], dpi=110)
    plt.close(fig)
    _time_series(runs, lambda tr: np.degrees(np.unwrap(tr.eta[:, 3])), "heading angle (deg)", files[1],
                 "Heading angle over time (cf. paper Figure 5)")
    _time_series(runs, lambda tr: tr.cross_track_error_m, "cross-track error (m)", files[2])
    return files
