"""Matplotlib drawing of a seabed terrain (the world package itself never imports matplotlib)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np


def plot_terrain_surface(terrain: Any, ax: Any, max_cells: int = 80, cmap: str = "viridis_r",
                         alpha: float = 0.85) -> Any:
    """Draw the seabed on a 3-D axis, decimated, coloured by depth; land and coast faint.

    Parameters
    ----------
    terrain : ftastar.world.terrain.Terrain
    ax : mpl_toolkits.mplot3d.Axes3D
    max_cells : int
        Most cells drawn per horizontal axis.
    cmap : str
        Colour map of the depth (metres).
    alpha : float
        Opacity of the water cells.

    Returns
    -------
    Poly3DCollection
        What ``ax.plot_surface`` returned.
    """
    import matplotlib.pyplot as plt
    from matplotlib.colors import Normalize

    b = terrain.bathy
    si = max(1, int(math.ceil((len(b.x_m) - 1) / max_cells)))
    sj = max(1, int(math.ceil((len(b.y_m) - 1) / max_cells)))
    ii = np.unique(np.r_[np.arange(0, len(b.x_m), si), len(b.x_m) - 1])
    jj = np.unique(np.r_[np.arange(0, len(b.y_m), sj), len(b.y_m) - 1])
    X, Y = np.meshgrid(b.x_m[ii], b.y_m[jj], indexing="ij")
    Z = np.minimum(b.elevation_m[np.ix_(ii, jj)], 0.0)
    Z = np.maximum(Z, terrain.grid.origin[2])
    depth = -Z
    norm = Normalize(vmin=0.0, vmax=max(float(depth.max()), 1e-9))
    colours = plt.get_cmap(cmap)(norm(depth))
    colours[..., 3] = alpha
    land = b.land_mask[np.ix_(ii, jj)]
    colours[land] = (0.55, 0.45, 0.3, 0.25)  # land and coast: faint, so paths stay visible
    return ax.plot_surface(X, Y, Z, facecolors=colours, rstride=1, cstride=1, linewidth=0,
                           antialiased=False, shade=False)
