"""Sensors against the truth (sonar, altimeter, ray casting), the log-odds map and the sensed-voxel obstacle.

The vehicle flies in the *truth* world and senses it: :class:`Sonar` and
:class:`Altimeter` cast rays through ``truth.occupancy`` (:func:`cast_rays`);
:class:`LogOddsMap` fuses the pings into occupied voxels (:class:`MapDelta` per
ping); :class:`SensedVoxels` turns them into an obstacle for the prior world.
docs/sensors.md describes the model, its defaults and conventions.
"""

from __future__ import annotations

from .altimeter import Altimeter
from .cloud import SensedEchoes, SensedVoxels
from .logodds import LogOddsMap, MapDelta
from .raycast import cast_rays, ray_voxels
from .sonar import Ping, Sonar, attitude_matrix, body_directions
from .spec import SONAR_PRESETS, AltimeterSpec, SonarSpec, altimeter_spec, sensor_spec

__all__ = [
    "SONAR_PRESETS", "Altimeter", "AltimeterSpec", "LogOddsMap", "MapDelta", "Ping", "SensedEchoes", "SensedVoxels", "Sonar",
    "SonarSpec", "altimeter_spec", "attitude_matrix", "body_directions", "cast_rays", "ray_voxels", "sensor_spec",
]
