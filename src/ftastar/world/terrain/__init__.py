"""Real seabed terrain: bathymetry loaders, a local metric frame, occupancy with a safe altitude.

Conventions (see ``docs/terrain.md``)
-------------------------------------
* World ``z`` is *elevation* in metres: up positive, ``0`` is the sea surface,
  the seabed is negative; depth is ``-z``.
* Horizontal ``x`` is east and ``y`` north, metres, in a local metric frame whose
  origin is the south-west corner of the world (the region's south-west corner,
  up to the inscribed-rectangle trim described below).
* Arrays over the metric grid are indexed ``[i, j]`` = ``(x, y)`` like the voxel
  grid; 2-D arrays *in files* are ``(rows = y / latitude, columns = x /
  longitude)`` like GEBCO and matplotlib's ``topobathy`` sample.

The *reference seabed* is the source data interpolated bilinearly in the
source's own coordinates (longitude/latitude for geographic data, metres
otherwise), after the land handling below.  Geographic data are mapped to metres
with an azimuthal-equidistant projection centred on the region
(``+proj=aeqd +lat_0=<centre lat> +lon_0=<centre lon> +datum=WGS84``); the world
is the largest axis-aligned rectangle of that projection that lies inside the
region, trimmed to whole voxels, and ``offset_m`` is that rectangle's
south-west corner in projected metres (``local = projected - offset_m``).

The reference seabed is resampled (scipy ``RegularGridInterpolator``, linear) to
the world's horizontal resolution at the voxel *column corners*
(:attr:`Bathymetry.x_m`, :attr:`Bathymetry.y_m`); :meth:`Bathymetry.seabed`
interpolates that metric grid bilinearly (fast; used for the distance field),
:meth:`Bathymetry.reference` evaluates the reference seabed itself (used for
occupancy, endpoint checks and reports).

Land: source nodes that are NaN/no-data, equal to the *fill value*
(``land_value``; matplotlib's ``topobathy`` uses ``-1`` along the coast) or at
or above sea level are land.  Fill and no-data nodes take elevation 0 (sea
level) in the reference seabed, real land keeps its (positive) height, so the
reference seabed is never below the raw data.  A point is *on land* when its
nearest source node is land or the reference seabed there is at or above 0.

Altitude guarantee: the planners' occupancy blocks a voxel when its bottom face
is below ``max(seabed over its footprint) + min_altitude_m + clearance_m``, where
the maximum of the (piecewise-bilinear) reference seabed over the footprint is
computed exactly (footprint corners, source nodes inside and crossings of the
footprint's edges with the source grid lines; for geographic data over the
footprint's longitude/latitude bounding box, which contains it).  So every point
of every free voxel is at least ``min_altitude_m + clearance_m`` above the
seabed, and a path through free voxels (no corner cutting) is too.
"""

from __future__ import annotations

from .occupancy import Terrain, terrain_grid
from .projection import Bathymetry, aeqd_crs, load_bathymetry
from .readers import (
    TOPOBATHY,
    TOPOBATHY_FILL,
    SourceGrid,
    read_geotiff,
    read_netcdf,
    read_numpy,
    read_source,
    read_topobathy,
)

__all__ = [
    "TOPOBATHY",
    "TOPOBATHY_FILL",
    "Bathymetry",
    "SourceGrid",
    "Terrain",
    "aeqd_crs",
    "load_bathymetry",
    "read_geotiff",
    "read_netcdf",
    "read_numpy",
    "read_source",
    "read_topobathy",
    "terrain_grid",
]
