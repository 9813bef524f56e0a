"""The safety field's Gaussian of a source's surface distance, computed only where it can reach the cut-off.

Eq. 18's surface form ``A exp(-d^2 / (2 sigma'^2))`` (:func:`gaussian`) as the field's window
evaluation uses it (:func:`ftastar.fields.safety._accumulate_window`): an ellipsoid's exact
distance is skipped where a cheap bound puts the voxel past the cut-off, and the Gaussian of a
primitive's (new) distance array is taken in place.  The values are those of the plain formula
bit for bit wherever they reach the cut-off; the rest the field sets to zero anyway.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..world.obstacles import Box, Cylinder, Ellipsoid, Sphere

__all__ = ["cut_limit", "gaussian", "surface_potential"]


def gaussian(d_m, sigma_m: float | np.ndarray, amplitude: float) -> np.ndarray:
    """``A exp(-d^2 / (2 sigma^2))`` for distances ``d`` (metres, clipped at 0 inside); sigma (metres) may be per point."""
    d = np.maximum(d_m, 0.0)
    return amplitude * np.exp(-(d * d) / (2.0 * sigma_m * sigma_m))


def cut_limit(cutoff: float, dcut_m: float) -> float:
    """A distance (metres) past which the Gaussian is surely below the cut-off after float32 rounding.

    ``cutoff`` is the field's relative cut-off, ``dcut_m`` its cut-off distance (metres) for the
    largest sigma'.  At ``dcut (1 + m)`` the field is ``cutoff^((1 + m)^2) A <= cutoff A (1 - 2 m ln(1/cutoff))``;
    ``m`` is chosen so that this is 1e-5 (relative) under the cut-off, far more than the float32
    rounding (6e-8) and the exponential's error the comparison with the cut-off sees.
    """
    m = max(1e-6, 1e-5 / (2.0 * math.log(1.0 / cutoff)))
    return dcut_m * (1.0 + m)


def _gaussian_in_place(d: np.ndarray, sigma_m, amplitude: float) -> np.ndarray:
    """:func:`gaussian` computed in ``d`` (a fresh float64 array of the result's shape): the same operations."""
    np.maximum(d, 0.0, out=d)
    np.multiply(d, d, out=d)
    np.negative(d, out=d)
    np.divide(d, 2.0 * sigma_m * sigma_m, out=d)
    np.exp(d, out=d)
    if amplitude != 1.0:  # A * x is x itself for A = 1
        np.multiply(d, amplitude, out=d)
    return d


def surface_potential(ob: Any, xs: np.ndarray, ys: np.ndarray, zs: np.ndarray, sig: float | np.ndarray, A: float,
                      lim: float) -> np.ndarray:
    """``gaussian(ob.signed_distance(xs, ys, zs), sig, A)`` on a broadcast slab, wherever it reaches the cut-off.

    Parameters
    ----------
    ob : Obstacle
        The source (a primitive, terrain, ...): its ``signed_distance`` (metres).
    xs, ys, zs : ndarray
        Voxel centre coordinates (metres), broadcasting to the slab.
    sig : float or ndarray
        sigma' (metres), a scalar or per voxel.
    A : float
        The amplitude.
    lim : float
        :func:`cut_limit`: past this distance (metres) the value is surely under the cut-off.

    Returns
    -------
    ndarray
        float64 of the slab's shape: the plain formula's values wherever they reach the cut-off.

    Notes
    -----
    An ellipsoid's distance is computed only where a bound lets it come within ``lim``
    (:meth:`~ftastar.world.obstacles.Ellipsoid.distance_within`; :func:`cut_limit` of the
    largest sigma's cut-off distance, so it bounds every voxel's): farther voxels read
    ``inf``, whose Gaussian 0 the caller's cut-off gives them anyway.  The primitives'
    distances are fresh arrays: the Gaussian is taken in place (the same operations).
    """
    if isinstance(ob, Ellipsoid):
        d = ob.distance_within(xs, ys, zs, lim)
    else:
        d = ob.signed_distance(xs, ys, zs)
    shape = np.broadcast_shapes(np.shape(xs), np.shape(ys), np.shape(zs), np.shape(sig))
    # these primitives return a new array (or a reshaped view of one) that nothing else holds
    if isinstance(ob, (Sphere, Box, Cylinder, Ellipsoid)) and isinstance(d, np.ndarray) and d.dtype == np.float64 \
            and d.shape == shape and d.flags.writeable:
        return _gaussian_in_place(d, sig, A)
    return gaussian(d, sig, A)
