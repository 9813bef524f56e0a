"""The simulated altimeter / DVL bottom range: one ray straight down against the truth."""

from __future__ import annotations

import numpy as np

from ..world.validity import Occupancy
from .raycast import cast_rays
from .sonar import Ping, apply_errors
from .spec import AltimeterSpec, altimeter_spec

#: The altimeter's beam in the world frame (straight down; z is up).
DOWN = np.array([[0.0, 0.0, -1.0]])


class Altimeter:
    """A downward range sensor: the distance to the first blocked voxel below the vehicle.

    Parameters
    ----------
    spec : AltimeterSpec or mapping or None
    seed : int
        Seed of its own ``numpy.random.Generator`` (noise, dropouts).
    """

    def __init__(self, spec: AltimeterSpec | dict | None = None, seed: int = 0):
        self.spec = altimeter_spec(spec)
        self.rng = np.random.default_rng(seed)

    @property
    def period_s(self) -> float:
        """Seconds between measurements (``1 / ping_rate_hz``)."""
        return 1.0 / self.spec.ping_rate_hz

    def ping(self, truth_occ: Occupancy, position) -> Ping:
        """The measurement as a one-beam :class:`~ftastar.sensing.sonar.Ping` (for the log-odds map).

        Parameters
        ----------
        truth_occ : Occupancy
            The truth world's raw occupancy.
        position : array_like, (3,)
            The sensor's position, metres.
        """
        origin = np.asarray(position, dtype=np.float64).reshape(3).copy()
        true = cast_rays(truth_occ, origin, DOWN, self.spec.range_m)
        return apply_errors(true, origin, DOWN.copy(), self.spec.range_m, 0.0, self.spec.range_noise_m,
                            self.spec.range_noise_frac, self.spec.dropout, self.rng)

    def measure(self, truth_occ: Occupancy, position) -> float:
        """Range straight down to the bottom (or an obstacle), metres; ``nan`` when none within range.

        Parameters
        ----------
        truth_occ : Occupancy
            The truth world's raw occupancy (the seabed and obstacles, inflation 0).
        position : array_like, (3,)
            The sensor's position, metres.

        Returns
        -------
        float
            The measured range (Gaussian error, clipped to ``[0, range_m]``); ``nan`` when
            nothing is within ``range_m`` or the measurement dropped out.
        """
        r = float(self.ping(truth_occ, position).ranges[0])
        return r if np.isfinite(r) else float("nan")
