"""Sensing speed and memory: a sonar ping, its fusion into the log-odds map, the sensed voxels' distance.

usage: .venv/bin/python benchmarks/bench_sensing.py [--quick]
A 400 x 400 x 100 m truth at 1 m with 40 seeded spheres; the vehicle flies a lawn of pings along x.
Prints a markdown table (times are medians over the pings / blocks, after a warm-up call).
"""

from __future__ import annotations

import sys
import time

import numpy as np

from ftastar.sensing import LogOddsMap, SensedVoxels, Sonar
from ftastar.world.grid import VoxelGrid
from ftastar.world.obstacles import Sphere
from ftastar.world.store import build_block_occupancy


def _block_axes(grid: VoxelGrid, lo):
    xs, ys, zs = (grid.axis_centres(a, int(lo[a]), int(lo[a]) + 16) for a in range(3))
    return xs[:, None, None], ys[None, :, None], zs[None, None, :]


def main(quick: bool = False) -> None:
    grid = VoxelGrid.from_size((400.0, 400.0, 100.0), 1.0)
    rng = np.random.default_rng(0)
    obs = [Sphere(tuple(rng.uniform([0, 0, 10], [400, 400, 90])), float(rng.uniform(5, 15))) for _ in range(40)]
    truth = build_block_occupancy(grid, obs, 0.0)
    rows = []
    for preset in ("fls-default", "fls-imaging"):
        sonar = Sonar(preset, seed=0)
        m = LogOddsMap(grid)
        t_ping, t_int = [], []
        n = 15 if quick else 60
        sonar.ping(truth, [10.0, 200.0, 50.0], 0.0)  # warm-up (kernel load)
        m.integrate(sonar.ping(truth, [10.0, 200.0, 50.0], 0.0))
        for k in range(n):
            pos = [20.0 + 6.0 * k, 200.0 + 20.0 * np.sin(k / 5.0), 50.0]
            t0 = time.perf_counter()
            p = sonar.ping(truth, pos, 0.0, 0.0)
            t1 = time.perf_counter()
            m.integrate(p)
            t2 = time.perf_counter()
            t_ping.append(t1 - t0)
            t_int.append(t2 - t1)
        vox = m.occupied_voxels()
        cloud = SensedVoxels.from_voxels(grid, vox)
        cloud.signed_distance(*_block_axes(grid, [0, 0, 0]))
        near, far = [], []
        for v in vox[rng.choice(len(vox), 20)]:
            a = _block_axes(grid, (v // 16) * 16)
            t0 = time.perf_counter()
            cloud.signed_distance(*a)
            near.append(time.perf_counter() - t0)
        for _ in range(20):
            a = _block_axes(grid, rng.integers(0, [384, 384, 84]))
            t0 = time.perf_counter()
            cloud.signed_distance(*a)
            far.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        build_block_occupancy(grid, [cloud], 2.0)
        t_store = time.perf_counter() - t0
        rows.append((preset, sonar.spec.beams, 1e3 * np.median(t_ping), 1e3 * np.median(t_int), m.allocated_blocks,
                     m.nbytes / 2**20, len(vox), 1e3 * np.median(near), 1e3 * np.median(far), t_store))
    print("| sonar | rays | ping ms | integrate ms | blocks | map MiB | occupied voxels | "
          "distance ms / 16^3 block near | far | store build (infl. 2 m) s |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r[0]} | {r[1]} | {r[2]:.2f} | {r[3]:.2f} | {r[4]} | {r[5]:.1f} | {r[6]} | {r[7]:.2f} | "
              f"{r[8]:.2f} | {r[9]:.2f} |")


if __name__ == "__main__":
    main(quick="--quick" in sys.argv)
