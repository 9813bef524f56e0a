name: paper-10-goal-region
description: 'paper-10 with a goal region instead of the goal point: a sphere of radius 15 m round the paper''s goal [380,
  380, 380] (docs/goal-regions.md).'
world:
  size: [400, 400, 400]
  resolution: 1.0
  obstacles:
  - type: sphere
    center: [115, 118, 112]
    radius: 32
  - type: box
    min: [180, 172, 185]
    max: [222, 232, 228]
  - type: cylinder
    center: [292, 285]
    radius: 24
    z_min: 220
    z_max: 340
  - type: ellipsoid
    center: [70, 150, 110]
    radii: [22, 35, 28]
  - type: sphere
    center: [240, 160, 150]
    radius: 30
  - type: box
    min: [150, 240, 110]
    max: [190, 300, 200]
  - type: ellipsoid
    center: [200, 158, 165]
    radii: [24, 30, 26]
  - type: cylinder
    center: [300, 262]
    radius: 22
    z_min: 190
    z_max: 330
  - type: sphere
    center: [160, 205, 158]
    radius: 27
  - type: box
    min: [250, 280, 230]
    max: [290, 330, 285]
start: [20, 20, 20]
goal_region:
  type: sphere
  centre: [380, 380, 380]
  radius: 15.0
vehicle:
  model: px210
  cruise_speed_m_s: 1.0289
  T_w_max: 230.0
  pitch_margin: 0.95
planner:
  name: astar
