"""The one frame convention: the local ENU frame of a world and its geographic position.

Every position ftastar computes is in a world's *local frame* (docs/frames.md):
``x`` east, ``y`` north, ``z`` up, metres.  A world has a geographic reference
when it is a terrain with a geographic source (the terrain's azimuthal-equidistant
projection, :mod:`ftastar.world.terrain.projection`) or when the scenario names a
``datum: {lat: .., lon: ..}`` (degrees; the local origin's geographic position,
projected the same way, AEQD centred on the datum).  :class:`LocalFrame` converts
between local metres and ``(lat, lon, depth)`` (degrees, degrees, metres positive
down below the sea surface) and between mathematical headings (radians from +x,
counter-clockwise) and compass bearings (degrees clockwise from true north,
``[0, 360)``).

Call :func:`frame_of` as ``frame_of(setup)`` (a :class:`ftastar.pipeline.Setup`)
or ``frame_of(world, scenario)`` (a :class:`~ftastar.world.world.World` and its
:class:`~ftastar.world.scenario.Scenario`); it returns ``None`` when the world has
no geographic reference.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import InputError

__all__ = ["NO_FRAME_HINT", "LocalFrame", "aeqd_frame", "frame_of"]

#: What a user must add for lat/lon outputs (used in error messages).
NO_FRAME_HINT = ("the world has no geographic reference; add a 'datum: {lat: .., lon: ..}' to the scenario "
                 "or use a terrain with a geographic source")


def _aeqd(lat0: float, lon0: float) -> str:
    return f"+proj=aeqd +lat_0={lat0:.10g} +lon_0={lon0:.10g} +datum=WGS84 +units=m +no_defs"


@dataclass
class LocalFrame:
    """The local ENU frame of a world with a geographic reference.

    ``local_xy = projected_xy(crs) - offset_m``; depth below the sea surface is
    ``surface_z_m - z`` (terrain worlds: ``surface_z_m = 0``, z is elevation).

    Attributes
    ----------
    crs : str or pyproj.CRS
        The projected CRS (metres) of the frame before the offset.
    offset_m : (2,) float
        The local origin's position in ``crs`` (metres).
    surface_z_m : float
        Local ``z`` of the sea surface (metres); depth ``= surface_z_m - z``.
    source : str
        Where the reference comes from: ``"terrain"`` or ``"datum"``.
    """

    crs: Any
    offset_m: np.ndarray
    surface_z_m: float = 0.0
    source: str = "datum"
    _tr: tuple | None = field(default=None, repr=False, compare=False)
    _geod: Any = field(default=None, repr=False, compare=False)

    def __post_init__(self) -> None:
        self.offset_m = np.asarray(self.offset_m, dtype=np.float64).reshape(2)
        self.surface_z_m = float(self.surface_z_m)

    # ------------------------------------------------------------ helpers
    def _transformers(self) -> tuple:
        if self._tr is None:
            from pyproj import Transformer

            self._tr = (Transformer.from_crs(self.crs, "EPSG:4326", always_xy=True),
                        Transformer.from_crs("EPSG:4326", self.crs, always_xy=True))
        return self._tr

    def _geodesic(self):
        if self._geod is None:
            from pyproj import Geod

            self._geod = Geod(ellps="WGS84")
        return self._geod

    @property
    def origin_latlon(self) -> tuple[float, float]:
        """``(lat, lon)`` degrees of the local origin ``x = y = 0``."""
        lat, lon, _ = self.to_latlon(np.array([0.0, 0.0, self.surface_z_m]))
        return float(lat), float(lon)

    def describe(self) -> dict:
        """A JSON-ready description: origin lat/lon, surface z, the CRS (proj string or WKT name)."""
        lat, lon = self.origin_latlon
        crs = self.crs if isinstance(self.crs, str) else str(getattr(self.crs, "name", self.crs))
        return {"axes": "ENU (x east, y north, z up), metres", "origin_lat": lat, "origin_lon": lon,
                "surface_z_m": self.surface_z_m, "source": self.source, "crs": crs,
                "offset_m": [float(self.offset_m[0]), float(self.offset_m[1])]}

    # ------------------------------------------------------------ positions
    def to_latlon(self, xyz) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Local points -> ``(lat, lon, depth)``.

        Parameters
        ----------
        xyz : array_like, shape (N, 3) or (3,)
            Local ENU metres.

        Returns
        -------
        lat, lon : ndarray, shape (N,) (or scalars' 0-d arrays for one point)
            WGS84 degrees.
        depth : ndarray
            Metres below the sea surface (positive down; ``surface_z_m - z``).
        """
        P = np.asarray(xyz, dtype=np.float64)
        one = P.ndim == 1
        P = np.atleast_2d(P)
        to_ll, _ = self._transformers()
        lon, lat = to_ll.transform(P[:, 0] + self.offset_m[0], P[:, 1] + self.offset_m[1])
        lat, lon = np.asarray(lat, dtype=np.float64), np.asarray(lon, dtype=np.float64)
        depth = self.surface_z_m - P[:, 2]
        if one:
            return lat[0], lon[0], depth[0]
        return lat, lon, depth

    def from_latlon(self, lat, lon, depth) -> np.ndarray:
        """``(lat, lon, depth)`` (degrees, degrees, metres positive down) -> local points (N, 3) metres."""
        lat_a, lon_a, d_a = np.broadcast_arrays(np.asarray(lat, np.float64), np.asarray(lon, np.float64),
                                                np.asarray(depth, np.float64))
        one = lat_a.ndim == 0
        _, from_ll = self._transformers()
        X, Y = from_ll.transform(np.atleast_1d(lon_a), np.atleast_1d(lat_a))
        out = np.column_stack([np.asarray(X, np.float64) - self.offset_m[0], np.asarray(Y, np.float64) - self.offset_m[1],
                               self.surface_z_m - np.atleast_1d(d_a)])
        return out[0] if one else out

    # ------------------------------------------------------------ headings
    def grid_convergence_deg(self, xy) -> np.ndarray:
        """True bearing of the frame's +y axis at local points ``xy`` (N, 2), degrees (east positive).

        Zero on the projection's central meridian; elsewhere the meridian convergence
        (about ``d/R * tan(lat)`` radians at a distance ``d`` east of it).
        """
        P = np.atleast_2d(np.asarray(xy, dtype=np.float64))[:, :2]
        to_ll, _ = self._transformers()
        x = P[:, 0] + self.offset_m[0]
        y = P[:, 1] + self.offset_m[1]
        lon0, lat0 = to_ll.transform(x, y)
        lon1, lat1 = to_ll.transform(x, y + 1.0)
        az, _, _ = self._geodesic().inv(np.asarray(lon0), np.asarray(lat0), np.asarray(lon1), np.asarray(lat1))
        return np.asarray(az, dtype=np.float64)

    def _convergence_like(self, b: np.ndarray, xy) -> np.ndarray:
        conv = self.grid_convergence_deg(xy)
        return conv[0] if b.ndim == 0 else conv.reshape(b.shape)

    def compass_bearing_deg(self, heading_rad_from_x_ccw, xy=None) -> np.ndarray:
        """Mathematical heading (radians from +x, counter-clockwise) -> compass bearing (degrees).

        Parameters
        ----------
        heading_rad_from_x_ccw : array_like
            Heading in the local frame, radians, 0 = east, pi/2 = north.
        xy : array_like (N, 2), optional
            Where the headings are; given, the bearing is from *true* north (the meridian
            convergence at each point added); omitted, from the frame's +y (grid north).

        Returns
        -------
        ndarray
            Degrees clockwise from north in ``[0, 360)``.
        """
        h = np.asarray(heading_rad_from_x_ccw, dtype=np.float64)
        b = 90.0 - np.degrees(h)
        if xy is not None:
            b = b + self._convergence_like(b, xy)
        return np.mod(b, 360.0)

    def heading_from_bearing_rad(self, bearing_deg, xy=None) -> np.ndarray:
        """Compass bearing (degrees clockwise from north) -> heading (radians from +x ccw, in (-pi, pi]).

        ``xy`` as in :meth:`compass_bearing_deg` (true north when given, grid north otherwise).
        """
        b = np.asarray(bearing_deg, dtype=np.float64)
        if xy is not None:
            b = b - self._convergence_like(b, xy)
        h = np.radians(90.0 - b)
        return np.asarray(np.pi - np.mod(np.pi - h, 2.0 * np.pi))


def aeqd_frame(lat_deg: float, lon_deg: float, surface_z_m: float = 0.0, source: str = "datum") -> LocalFrame:
    """The frame with origin at ``(lat, lon)`` on an azimuthal-equidistant projection centred there."""
    if not (-90.0 < float(lat_deg) < 90.0) or not (-180.0 <= float(lon_deg) <= 360.0):
        raise InputError("datum", f"lat must be in (-90, 90) and lon in [-180, 360] degrees (got lat {lat_deg}, lon {lon_deg})")
    lon = ((float(lon_deg) + 180.0) % 360.0) - 180.0
    return LocalFrame(_aeqd(float(lat_deg), lon), np.zeros(2), surface_z_m, source)


def frame_of(setup_or_world: Any, scenario: Any = None) -> LocalFrame | None:
    """The geographic frame of a world, or ``None`` when it has none.

    Signature: ``frame_of(setup)`` with a :class:`ftastar.pipeline.Setup`, or
    ``frame_of(world, scenario)`` with a built world and its scenario.

    A terrain world with a geographic (or projected) source: the terrain's projection
    and offset, sea surface at ``z = 0``.  Otherwise a scenario ``datum:``: AEQD centred
    on the datum, the datum at the local origin, the sea surface at ``datum.surface_z_m``
    (default: the world's top face, so a box world ``0..Z`` has depth ``Z - z``).
    """
    world = getattr(setup_or_world, "world", setup_or_world)
    if scenario is None:
        scenario = getattr(setup_or_world, "scenario", None)
    terrain = getattr(world, "terrain", None)
    frame: LocalFrame | None = None
    bathy = getattr(terrain, "bathy", None)
    datum = getattr(scenario, "datum", None) if scenario is not None else None
    if bathy is not None and getattr(bathy, "crs", None) is not None:
        if datum is not None:
            raise InputError("datum", "the terrain's geographic source already fixes the local frame; remove 'datum'")
        frame = LocalFrame(bathy.crs, np.asarray(bathy.offset_m, dtype=np.float64), 0.0, "terrain")
    elif datum is not None:
        surface = getattr(datum, "surface_z_m", None)
        if surface is None:
            if terrain is not None:
                surface = 0.0
            else:
                grid = getattr(world, "grid", None)
                surface = float(grid.upper_m[2]) if grid is not None else 0.0
        frame = aeqd_frame(float(datum.lat), float(datum.lon), float(surface), "datum")
    return frame
