"""Wall time of a closed-loop simulation of a 700 m path (target: <= 1 s after JIT warm-up).

Run: ``.venv/bin/python benchmarks/bench_vehicle.py``
"""

from __future__ import annotations

import math
import time

import numpy as np

from ftastar.vehicle import px210, simulate_tracking


def benchmark_path(length_m: float = 700.0, ds: float = 0.5) -> np.ndarray:
    """A smooth 3-D path: gentle S-curves (radius >= 40 m) with a slow climb, ~``length_m`` long."""
    s = np.arange(0.0, length_m + ds / 2, ds)
    # heading varies sinusoidally: curvature = d(chi)/ds <= 0.6 * 2 pi / 150 ~ 1 / 40 m
    chi = 0.6 * np.sin(2.0 * math.pi * s / 150.0)
    gamma = math.radians(4.0) * np.sin(2.0 * math.pi * s / 350.0)
    dx = np.cos(chi) * np.cos(gamma) * ds
    dy = np.sin(chi) * np.cos(gamma) * ds
    dz = np.sin(gamma) * ds
    xyz = np.column_stack([np.cumsum(dx), np.cumsum(dy), 100.0 + np.cumsum(dz)])
    return np.vstack([[0.0, 0.0, 100.0], xyz[:-1]])


def main() -> None:
    vehicle = px210()
    path = benchmark_path()
    length = float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))
    t0 = time.perf_counter()
    simulate_tracking(vehicle, path[:20])  # JIT warm-up (or cache load)
    warm = time.perf_counter() - t0
    times = []
    for _ in range(5):
        t0 = time.perf_counter()
        res = simulate_tracking(vehicle, path, dt=0.05)
        times.append(time.perf_counter() - t0)
    steps = int(round(res.t[-1] / res.dt))
    print(f"path length            : {length:.1f} m ({len(path)} points)")
    print(f"warm-up (JIT/cache)    : {warm:.2f} s")
    print(f"simulated time         : {res.t[-1]:.1f} s ({steps} RK4 steps of dt = {res.dt} s)")
    print(f"wall time per run      : best {min(times) * 1e3:.1f} ms, median {np.median(times) * 1e3:.1f} ms "
          f"(target <= 1000 ms)")
    print(f"reached goal           : {res.reached_goal} (t = {res.time_to_goal_s:.1f} s)")
    print(f"cross-track error      : max {res.max_cross_track_error_m:.3f} m, rms {res.rms_cross_track_error_m:.3f} m")
    print(f"yaw-rate saturation    : {res.max_yaw_rate_saturation_s:.1f} s; heading oscillation on settled straight "
          f"legs: {res.heading_oscillation_deg:.3f} deg (nan: none)")


if __name__ == "__main__":
    main()
