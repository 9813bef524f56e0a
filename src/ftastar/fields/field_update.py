"""Safety-field map updates: bring a computed field up to date after the world's obstacles changed in a box.

Used through :meth:`ftastar.fields.safety.SafetyField.invalidate_box` (the hook
:func:`ftastar.world.update.apply_map_change` calls).  Appended obstacles are added to the
computed blocks in place (the sum or max over sources in list order, new ones last, is a
fresh build's value bit for bit); any other change resets the blocks of the box to unfilled
(a dense field recomputes the box).
"""

from __future__ import annotations

import numpy as np

from ..world.obstacles import voxel_range
from ..world.validity import FIELD_UNFILLED, FIELD_ZERO, FieldView

__all__ = ["invalidate_box"]


def invalidate_box(self, lo_vox, hi_vox, _accumulate_window, _field_sources) -> int:
    """After the world's obstacles changed: bring a field over the voxel box ``lo .. hi - 1`` up to date.

    ``self`` is the :class:`~ftastar.fields.safety.SafetyField` (this is its
    ``invalidate_box``); ``_accumulate_window`` and ``_field_sources`` are the field
    module's own evaluation helpers, passed in so the values are computed by the same code.
    The hook of :func:`ftastar.world.update.apply_map_change`.  When the change only
    appended obstacles to ``world.obstacles`` (and the field has no seabed source, or
    combines by ``max``), the new sources' potential is added to the computed blocks in
    place: the sum (or max) over sources in list order with the new ones last is what a
    fresh build computes, bit for bit.  Otherwise a sparse field sets the blocks meeting
    the box back to unfilled (their slots are reused by the next fills; a search fills
    them again on demand) and a dense field recomputes the box at once.  Returns the
    number of blocks updated or reset (1 for a dense field).
    """
    lo = np.maximum(np.asarray(lo_vox, dtype=np.int64), 0)
    hi = np.minimum(np.asarray(hi_vox, dtype=np.int64), np.asarray(self.world.grid.shape, dtype=np.int64))
    self._occ = self.world.occupancy
    now = list(self.world.obstacles)
    old = self._known
    appended = (len(now) > len(old) and all(a is b for a, b in zip(old, now))
                and (self.world.terrain is None or self.params.combine == "max"))
    added = now[len(old):] if appended else None
    self._known = now
    if self._occ.nblocks != (1, 1, 1):
        self._sources = _field_sources(self.world)
        self._ranges = []
        for ob in self._sources:
            a, b = ob.aabb()
            self._ranges.append(voxel_range(self.world.grid, a - self.cutoff_m, b + self.cutoff_m))
    if np.any(hi <= lo):
        return 0
    if self._occ.nblocks == (1, 1, 1):
        assert self._dense is not None
        inner = self._dense[lo[0] + 1:hi[0] + 1, lo[1] + 1:hi[1] + 1, lo[2] + 1:hi[2] + 1]
        if added is None:
            inner[...] = 0.0
        _accumulate_window(self.world, self.params, self.sigma_eff_m, self.cutoff_m, inner, (lo, hi),
                           added, self.motion)
        return 1
    e = np.asarray(self._occ.block, dtype=np.int64)
    b_lo = (lo + 1) // e
    b_hi = hi // e + 1  # the block of tiled coordinate hi (voxel hi - 1)
    nb = self._occ.nblocks
    sub = self._slot.reshape(nb)[b_lo[0]:b_hi[0], b_lo[1]:b_hi[1], b_lo[2]:b_hi[2]]
    self._dense = None  # a dense copy of a sparse field is rebuilt on next use
    if added is not None:
        n = _add_sources(self, added, b_lo, b_hi, sub, int(e[0]), _accumulate_window)
    else:
        freed = sub[sub >= 0]
        self._free = np.concatenate([self._free, freed.astype(np.int32)])
        n = int(sub.size)
        sub[...] = FIELD_UNFILLED
    self._view = FieldView(self._slot, self._data, self._view.need)
    return n

def _add_sources(self, added: list, b_lo: np.ndarray, b_hi: np.ndarray, sub: np.ndarray, e: int,
                 _accumulate_window) -> int:
    """Add new sources' potential to the computed blocks of the block box (in place); blocks changed."""
    computed = (sub >= 0) | (sub == FIELD_ZERO)
    if not computed.any():
        return 0
    grid = self.world.grid
    n = b_hi - b_lo
    bv = e**3
    box = np.zeros(tuple(int(v) for v in n * e), dtype=np.float32)
    view = box.reshape(n[0], e, n[1], e, n[2], e).transpose(0, 2, 4, 1, 3, 5)  # (bx, by, bz, lx, ly, lz)
    stored = sub >= 0
    view[stored] = self._data.reshape(-1, e, e, e)[sub[stored]]
    # the voxel window of the box (tiled t -> voxel t - 1), clipped to the grid
    w_lo = np.maximum(b_lo * e - 1, 0)
    w_hi = np.minimum(b_hi * e - 1, np.asarray(grid.shape, dtype=np.int64))
    o = w_lo + 1 - b_lo * e
    win = box[o[0]:o[0] + (w_hi - w_lo)[0], o[1]:o[1] + (w_hi - w_lo)[1], o[2]:o[2] + (w_hi - w_lo)[2]]
    before = box.copy()
    _accumulate_window(self.world, self.params, self.sigma_eff_m, self.cutoff_m, win, (w_lo, w_hi), added,
                       self.motion)
    blocks = box.reshape(n[0], e, n[1], e, n[2], e).transpose(0, 2, 4, 1, 3, 5).reshape(-1, bv)
    old_blocks = before.reshape(n[0], e, n[1], e, n[2], e).transpose(0, 2, 4, 1, 3, 5).reshape(-1, bv)
    flat = sub.reshape(-1)
    changed = computed.reshape(-1) & np.any(blocks != old_blocks, axis=1)
    idx = np.stack(np.unravel_index(np.arange(flat.size), tuple(int(v) for v in n)), axis=-1) + b_lo
    bids = np.ravel_multi_index(tuple(idx.T), self._occ.nblocks)
    upd = changed & (flat >= 0)
    self._data.reshape(-1, bv)[flat[upd]] = blocks[upd]
    grow = changed & (flat == FIELD_ZERO)
    k = int(grow.sum())
    if k:
        self.store_blocks(bids[grow], blocks[grow])
    return int(changed.sum())
