# A harbour approach on a synthetic seabed (320 m x 240 m, ~30 m deep, a ridge and three pinnacles), made with
#   ftastar generate --terrain --cells 161 121 --cell-size 2 --depth 30 --relief 2 --ridges 1 --pinnacles 3 \
#     --pinnacle-height 10 --seed 3 --out examples/missions/harbour-seabed.nc
# The netCDF is plain metric data; the datum puts its south-west corner (x = y = 0) at 50.78 N, 1.10 W, so every
# lat/lon in the mission (and every export) is geographic.  Used by harbour-survey.yaml (docs/missions.md).
name: harbour
description: synthetic harbour approach, 2 m voxels, 5 m above the seabed
datum: {lat: 50.78, lon: -1.10}
world:
  resolution: 2.0
  terrain:
    source: harbour-seabed.nc
    min_altitude_m: 5.0
start: [41, 11, -12]
goal: [45, 15, -12]
