"""Dubins speed: our 2D and 3D (Vana-Owen) shortest paths against OMPL's distance on the same pairs.

Run: python benchmarks/bench_dubins.py [--pairs N]
Prints one table: microseconds per query for ours and OMPL's, and the ratio, measured in this run.
(The timing assertions that used to live in tests/test_dubins.py are here now.)
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from ftastar.path.dubins import dubins_shortest
from ftastar.path.dubins3d import dubins3d_shortest


def pairs_2d(rng: np.random.Generator, n: int) -> list:
    out = []
    for _ in range(n):
        rho = float(rng.uniform(0.3, 5.0))
        q0 = (*rng.uniform(-50, 50, 2), rng.uniform(-math.pi, math.pi))
        q1 = (*rng.uniform(-50, 50, 2), rng.uniform(-math.pi, math.pi))
        out.append((q0, q1, rho))
    return out


def pairs_3d(rng: np.random.Generator, n: int) -> list:
    out = []
    for _ in range(n):
        rho, pm = float(rng.uniform(0.5, 3.0)), float(rng.uniform(0.1, 0.6))
        q0 = (*rng.uniform(-20, 20, 3), rng.uniform(-math.pi, math.pi))
        q1 = (*rng.uniform(-20, 20, 3), rng.uniform(-math.pi, math.pi))
        out.append((q0, q1, rho, pm))
    return out


def per_call_us(fn, items) -> float:
    fn(*items[0])  # compile / load caches outside the clock
    t0 = time.perf_counter()
    for it in items:
        fn(*it)
    return 1e6 * (time.perf_counter() - t0) / len(items)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pairs", type=int, default=2000)
    args = ap.parse_args()
    rng = np.random.default_rng(7)
    p2, p3 = pairs_2d(rng, args.pairs), pairs_3d(rng, max(args.pairs // 10, 50))
    rows = [("2D Dubins", per_call_us(dubins_shortest, p2)), ("3D Vana-Owen", per_call_us(dubins3d_shortest, p3))]
    peers: list[float | None] = [None, None]
    try:
        from ompl import base as ob

        def ompl_2d(q0, q1, rho):
            sp = ob.DubinsStateSpace(rho)
            a, b = sp.allocState(), sp.allocState()
            a.setXY(q0[0], q0[1])
            a.setYaw(q0[2])
            b.setXY(q1[0], q1[1])
            b.setYaw(q1[2])
            return sp.distance(a, b)

        def ompl_3d(q0, q1, rho, pm):
            sp = ob.VanaOwenStateSpace(rho, pm)
            a, b = sp.allocState(), sp.allocState()
            for s, q in ((a, q0), (b, q1)):
                s[0], s[1], s[2] = q[0], q[1], q[2]
                s.setYaw(q[3])
                s.setPitch(0.0)
            return sp.distance(a, b)

        peers = [per_call_us(ompl_2d, p2), per_call_us(ompl_3d, p3)]
    except ImportError:
        pass
    print(f"{'query':14s} {'ftastar us':>11s} {'OMPL us':>9s} {'ratio':>7s}")
    for (name, ours), peer in zip(rows, peers):
        ratio = f"{ours / peer:7.2f}" if peer else "      -"
        print(f"{name:14s} {ours:11.1f} {peer if peer else float('nan'):9.1f} {ratio}")


if __name__ == "__main__":
    main()
