from pathlib import Path

import numpy as np
import pytest

SHARED = Path(__file__).resolve().parents[1].parent / "shared"
VOXEL3D = SHARED / "benchmarks" / "voxel3d"


def voxel3d(name: str) -> tuple[Path, Path]:
    m, s = VOXEL3D / f"{name}.3dmap", VOXEL3D / f"{name}.3dmap.3dscen"
    if not m.is_file() or not s.is_file():
        pytest.skip(f"MovingAI benchmark {name} not found under {VOXEL3D} (shared/ absent)")
    return m, s


def grid_graph(blocked: np.ndarray, resolution=(1.0, 1.0, 1.0), connectivity=26, node_cost=None, lam=0.0):
    """Independent oracle: the voxel graph under the bounding-box move rule as a scipy sparse matrix.

    Built with numpy per move direction (no code shared with the kernel).  With
    ``node_cost`` the edge weight is ``len * (1 + lam * (E[u] + E[v]) / 2)``.
    """
    import itertools

    from scipy.sparse import coo_matrix

    nx, ny, nz = blocked.shape
    free = ~blocked
    idx = np.arange(blocked.size).reshape(blocked.shape)
    rows, cols, w = [], [], []
    res = np.asarray(resolution, float)
    for d in itertools.product((-1, 0, 1), repeat=3):
        n = sum(abs(v) for v in d)
        if n == 0 or n > {6: 1, 18: 2, 26: 3}[connectivity]:
            continue
        ok = free.copy()
        # every voxel of the bounding box (source + offsets in {0, d_a} per axis) must be free
        for c in itertools.product(*[(0, v) if v else (0,) for v in d]):
            sh = np.ones_like(free)
            src = tuple(slice(max(0, -c[a]), (nx, ny, nz)[a] - max(0, c[a])) for a in range(3))
            dst = tuple(slice(max(0, c[a]), (nx, ny, nz)[a] - max(0, -c[a])) for a in range(3))
            sh[:] = False
            sh[src] = free[dst]
            ok &= sh
        u = idx[ok]
        ijk = np.argwhere(ok)
        v = idx[ijk[:, 0] + d[0], ijk[:, 1] + d[1], ijk[:, 2] + d[2]]
        L = float(np.sqrt(((np.asarray(d) * res) ** 2).sum()))
        if node_cost is None:
            ww = np.full(len(u), L)
        else:
            e = node_cost.reshape(-1)
            ww = L * (1 + lam * 0.5 * (e[u] + e[v]))
        rows.append(u)
        cols.append(v)
        w.append(ww)
    rows, cols, w = map(np.concatenate, (rows, cols, w))
    return coo_matrix((w, (rows, cols)), shape=(blocked.size, blocked.size)).tocsr()
