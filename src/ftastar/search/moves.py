"""Move tables of the grid search: legal 26/18/6-neighbour steps, their lengths and bounding-box masks."""

from __future__ import annotations

import numpy as np


def move_tables(padded_shape, resolution, connectivity: int = 26):
    """Neighbour tables for a padded C-order grid.

    Returns
    -------
    offsets : int64[m]   flat index offset of each move
    deltas : int64[m,3]  voxel step (di, dj, dk)
    lengths : float64[m] metric step length, metres
    boxmask : int64[m]   bits of the 27-neighbourhood that must be free
    nbr27 : int64[27]    flat offsets of the 27-neighbourhood, bit b = (di+1)*9+(dj+1)*3+(dk+1)
    """
    if connectivity not in (6, 18, 26):
        raise ValueError(f"connectivity must be 6, 18 or 26 (got {connectivity})")
    _, py, pz = padded_shape
    res = np.asarray(resolution, dtype=np.float64)
    nbr27 = np.zeros(27, dtype=np.int64)
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            for dk in (-1, 0, 1):
                nbr27[(di + 1) * 9 + (dj + 1) * 3 + (dk + 1)] = (di * py + dj) * pz + dk
    offs, deltas, lens, masks = [], [], [], []
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            for dk in (-1, 0, 1):
                n = abs(di) + abs(dj) + abs(dk)
                if n == 0 or n > {6: 1, 18: 2, 26: 3}[connectivity]:
                    continue
                m = 0
                for ci in range(min(0, di), max(0, di) + 1):
                    for cj in range(min(0, dj), max(0, dj) + 1):
                        for ck in range(min(0, dk), max(0, dk) + 1):
                            if ci or cj or ck:
                                m |= 1 << ((ci + 1) * 9 + (cj + 1) * 3 + (ck + 1))
                offs.append((di * py + dj) * pz + dk)
                deltas.append((di, dj, dk))
                lens.append(float(np.sqrt((di * res[0]) ** 2 + (dj * res[1]) ** 2 + (dk * res[2]) ** 2)))
                masks.append(m)
    return (
        np.asarray(offs, np.int64),
        np.asarray(deltas, np.int64),
        np.asarray(lens, np.float64),
        np.asarray(masks, np.int64),
        nbr27,
    )


def octile_constants(resolution) -> np.ndarray:
    """Step lengths the octile heuristic needs: [l_xyz, l_yz, l_xz, l_xy, dx, dy, dz] (metres)."""
    r = np.asarray(resolution, dtype=np.float64)
    return np.array([np.sqrt((r**2).sum()), np.hypot(r[1], r[2]), np.hypot(r[0], r[2]), np.hypot(r[0], r[1]),
                     r[0], r[1], r[2]])
