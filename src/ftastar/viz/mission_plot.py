"""Plan view of a mission: the seabed's depth, obstacles and no-go zones, survey polygons, the path by leg."""

from __future__ import annotations

import os
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np


def plot_mission(result: Any, out_path: str | os.PathLike | None = None, flight: Any = None,
                 survey_polygons: list | None = None, title: str | None = None):
    """Draw a :class:`~ftastar.mission.MissionResult` from above; save to ``out_path`` if given.

    Parameters
    ----------
    result : MissionResult
        The planned mission (its ``setup`` gives the world).
    out_path : path-like, optional
        PNG to write.
    flight : TrackResult, optional
        A flight of the mission, drawn as a thin black line.
    survey_polygons : list of (K, 2) arrays, optional
        Survey areas (local metres), drawn dashed; default: those of the result's survey legs.
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    world = result.setup.world
    g = world.grid
    lo, hi = g.origin, g.upper_m
    fig, ax = plt.subplots(figsize=(9, 7))
    if world.terrain is not None:
        xs = np.linspace(lo[0], hi[0], 200)
        ys = np.linspace(lo[1], hi[1], 160)
        X, Y = np.meshgrid(xs, ys)
        Z = np.asarray(world.terrain.bathy.reference(X.ravel(), Y.ravel())).reshape(X.shape)
        cs = ax.contourf(X, Y, -Z, levels=14, cmap="Blues")
        fig.colorbar(cs, ax=ax, label="seabed depth (m)")
    for ob in world.obstacles:
        V, _ = ob.mesh()
        poly = getattr(ob, "polygon", None)
        if poly is not None:
            for geom in getattr(poly, "geoms", [poly]):
                x, y = geom.exterior.xy
                ax.fill(x, y, color="tab:red", alpha=0.45, lw=1.5, ec="darkred")
                for h in geom.interiors:
                    ax.fill(*h.xy, color="white", alpha=0.9)
        else:
            from scipy.spatial import ConvexHull

            xy = V[:, :2]
            hull = ConvexHull(xy)
            ax.fill(xy[hull.vertices, 0], xy[hull.vertices, 1], color="tab:red", alpha=0.45, ec="darkred")
    if survey_polygons is None:
        survey_polygons = [np.asarray(leg.details["polygon_xy"]) for leg in result.legs if "polygon_xy" in leg.details]
    for P in survey_polygons:
        Q = np.vstack([P, P[:1]])
        ax.plot(Q[:, 0], Q[:, 1], "k--", lw=1, label="survey area")
    cmap = plt.get_cmap("tab10")
    S = result.samples
    for leg in result.legs:
        m = result.leg_index == leg.index
        if m.any():
            ax.plot(S[m, 0], S[m, 1], color=cmap(leg.index % 10), lw=2, label=f"{leg.index} {leg.name} ({leg.kind})")
    if flight is not None:
        ax.plot(flight.position[:, 0], flight.position[:, 1], color="black", lw=0.7, label="flown")
    if len(S):
        ax.scatter(S[0, 0], S[0, 1], color="green", s=60, zorder=5, label="start")
        W = S[result.waypoint]
        ax.scatter(W[:, 0], W[:, 1], color="black", s=6, zorder=5)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x east (m)")
    ax.set_ylabel("y north (m)")
    ax.set_title(title or f"mission {result.name}: {result.planner}")
    ax.legend(loc="upper left", fontsize=7, framealpha=0.85)
    fig.tight_layout()
    if out_path is not None:
        fig.savefig(out_path, dpi=110, format="png")
        plt.close(fig)
    return fig
