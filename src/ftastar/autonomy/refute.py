"""Refuting the prior map's phantom obstacles: sonar evidence that a charted obstacle is not there.

A chart whose obstacle was moved (a wreck charted 10 m off its real position) keeps a phantom at
the old place: the planner detours round water that is open, and a phantom that closes a passage
makes the goal unreachable in the map although the sea is open. The sonar sees through a phantom:
its beams cross voxels the chart says are solid. :class:`PhantomRefuter` counts, per prior
obstacle, the voxels the log-odds map holds as confidently free (``MapDelta.cleared``) whose centre
lies deeper inside the obstacle than the sonar's error can explain; at ``min_voxels`` such voxels
the obstacle is refuted and the caller removes it from the map (the obstacle as a whole: what is
really there is in the sensed voxels).

Why a depth: beams that end on a correctly charted surface mark the voxels before the echo free;
with the voxel size and the range noise those can reach a voxel or so into the charted solid.
Only evidence deeper than ``depth_m`` (default two voxels and four range-noise deviations) counts.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["PhantomRefuter"]


class PhantomRefuter:
    """Free-space evidence inside each prior obstacle; which obstacles it refutes.

    Parameters
    ----------
    grid : VoxelGrid
        The map's grid.
    obstacles : list
        The prior map's raw obstacles (``prior_raw_world(scenario).obstacles``), in the order of
        the vehicle map's first ``len(obstacles)`` obstacles.
    min_voxels : int
        Confidently free voxels deep inside an obstacle that refute it.
    depth_m : float, optional
        How deep inside (signed distance below ``-depth_m``) a free voxel's centre must lie, m
        (default ``max(2 x voxel size, 4 x range_noise_m)``).
    range_noise_m : float
        The sonar's range noise (standard deviation), m, for the default depth.
    """

    def __init__(self, grid: Any, obstacles: list, min_voxels: int = 20, depth_m: float | None = None,
                 range_noise_m: float = 0.0):
        self.grid = grid
        self.obstacles = list(obstacles)
        self.min_voxels = int(min_voxels)
        res = float(np.max(grid.resolution))
        self.depth_m = float(depth_m) if depth_m is not None else max(2.0 * res, 4.0 * float(range_noise_m))
        self.counts = np.zeros(len(self.obstacles), dtype=np.int64)
        self.refuted: list[int] = []
        self._boxes = [ob.aabb() for ob in self.obstacles]

    def observe(self, cleared_vox: np.ndarray) -> list[int]:
        """Count the cleared voxels ``(C, 3)`` of one map update; the obstacles refuted by it (indices)."""
        v = np.asarray(cleared_vox, dtype=np.int64).reshape(-1, 3)
        if len(v) == 0:
            return []
        P = self.grid.origin + (v + 0.5) * self.grid.resolution
        new: list[int] = []
        for k, ob in enumerate(self.obstacles):
            if self.counts[k] < 0:
                continue
            lo, hi = self._boxes[k]
            inside = np.all((lo <= P) & (hi >= P), axis=1)
            if not inside.any():
                continue
            Q = P[inside]
            sd = np.asarray(ob.signed_distance(Q[:, 0], Q[:, 1], Q[:, 2]), dtype=np.float64)
            self.counts[k] += int(np.count_nonzero(sd < -self.depth_m))
            if self.counts[k] >= self.min_voxels:
                self.counts[k] = -1  # refuted: counted no more
                self.refuted.append(k)
                new.append(k)
        return new

    def remaining(self) -> list:
        """The prior obstacles not refuted (in order)."""
        gone = set(self.refuted)
        return [ob for k, ob in enumerate(self.obstacles) if k not in gone]
