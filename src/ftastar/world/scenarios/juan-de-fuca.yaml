name: juan-de-fuca
description: >-
  Real seabed: the Strait of Juan de Fuca (Vancouver Island / Olympic Peninsula) from
  matplotlib's bundled topobathy sample (~2.4 km cells). From the strait's mouth off
  Cape Flattery to the approaches of Victoria and Haro Strait, keeping 10 m above the
  seabed (plus the vehicle's radius and safety margin) and 5 m below the surface, round a
  restricted zone in mid-strait. The local frame (metres) is an azimuthal-equidistant
  projection centred on the region, origin at its south-west corner (docs/terrain.md).
world:
  resolution: [500, 500, 5]
  terrain:
    source: topobathy
    region: [-124.75, -123.0, 48.05, 48.65]   # lon_min, lon_max, lat_min, lat_max
    min_altitude_m: 10
    min_depth_m: 5
    max_depth_m: 300
  obstacles:
    # restricted zone in mid-strait (about 48.31 N, 123.97 W), the full water column
    - {type: cylinder, center: [57000, 28500], radius: 2500, z_min: -280, z_max: 0}
start_latlon: [48.45, -124.62, 200]   # lat, lon (deg), depth (m): the strait's mouth, north of Cape Flattery
goal_latlon: [48.36, -123.30, 40]     # off Victoria, at the southern entrance of Haro Strait
vehicle: {model: px210}
planner: {name: astar}
