"""Wall time of loading a synthetic 1,000 x 1,000 bathymetry grid and building the world and occupancy.

Run: ``.venv/bin/python benchmarks/bench_terrain.py``

Two copies of the same synthetic seabed (a sloping basin with ridges and an
island, 50..420 m deep) are written to a temporary directory: a metric ``.npz``
(50 m cells, 50 km square) and a geographic ``.npz`` (0.0006 deg lat x 0.0009 deg
lon, about the same size, near 48 N).  For each and for two world resolutions the
table gives the time to read and resample the bathymetry (``load``), to build the
whole world (``build_world``: load + terrain geometry + raw and inflated
occupancy, as timed by ``World.timings``) and the voxel count.  The safety field
is not part of this benchmark.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from ftastar.world.scenario import TerrainSpec, WorldSpec
from ftastar.world.terrain import load_bathymetry
from ftastar.world.world import build_world

N = 1000


def synthetic_rows(n: int = N) -> np.ndarray:
    """Elevation (rows = y), metres: a basin deepening eastwards, ridges, one island."""
    t = np.linspace(0.0, 1.0, n)
    X, Y = np.meshgrid(t, t)
    z = -50.0 - 300.0 * X + 40.0 * np.sin(14 * X) * np.cos(9 * Y) + 25.0 * np.sin(31 * Y + 3 * X)
    z += 330.0 * np.exp(-((X - 0.35) ** 2 + (Y - 0.6) ** 2) / (2 * 0.04**2))  # island
    return np.minimum(z, 150.0)


def write_sources(d: Path) -> dict[str, Path]:
    rows = synthetic_rows()
    metric = d / "metric.npz"
    np.savez(metric, elevation=rows, x_m=np.arange(N) * 50.0, y_m=np.arange(N) * 50.0)
    geo = d / "geo.npz"
    np.savez(geo, elevation=rows, lat=48.0 + np.arange(N) * 0.00045, lon=-124.0 + np.arange(N) * 0.00067)
    return {"metric": metric, "geographic": geo}


def run(src: Path, res) -> dict:
    spec = TerrainSpec(source=str(src), min_altitude_m=10.0, min_depth_m=5.0)
    t0 = time.perf_counter()
    load_bathymetry(spec, res[:2])
    load_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    w = build_world(WorldSpec(resolution=tuple(res), terrain=spec), 1.0, 1.0, conservative=True)
    total = time.perf_counter() - t0
    from ftastar.fields import Motion, SafetyFieldParams, build_safety_field

    _, fst = build_safety_field(w, SafetyFieldParams(), Motion(1.5433, 0.9, (12.7, 0.0, 0.0)))  # px210 at cruise
    return {"load_s": load_s, "world_s": total, "terrain_s": w.timings["load_s"], "field_s": fst["build_s"],
            "raster_s": w.timings["rasterize_s"] + w.timings["inflate_s"],
            "shape": w.grid.shape, "voxels": w.grid.n_voxels}


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        sources = write_sources(Path(tmp))
        run(sources["geographic"], (2000.0, 2000.0, 50.0))  # warm-up: imports, pyproj database
        rows = []
        for kind, path in sources.items():
            for res in ((100.0, 100.0, 5.0), (50.0, 50.0, 5.0)):
                rows.append((kind, res, run(path, res)))
    print(f"synthetic {N} x {N} bathymetry grid ({sys.platform}, numpy {np.__version__})")
    head = ("| source | resolution (m) | grid | voxels | load + resample (s) | build_world (s) | of which terrain (s) "
            "| occupancy (s) | safety field (s) |")
    print(head)
    print("|" + "---|" * 9)
    for kind, res, r in rows:
        shape = "x".join(str(n) for n in r["shape"])
        print(f"| {kind} | {res[0]:g} x {res[1]:g} x {res[2]:g} | {shape} | {r['voxels'] / 1e6:.1f} M | "
              f"{r['load_s']:.2f} | {r['world_s']:.2f} | {r['terrain_s']:.2f} | {r['raster_s']:.2f} | {r['field_s']:.2f} |")


if __name__ == "__main__":
    main()
