# A harbour survey (docs/missions.md): three transits, a lawnmower over a lat/lon polygon around a wreck's no-go
# zone read from a GeoJSON file, a loiter and a return home, then surfacing.
#   ftastar mission examples/missions/harbour-survey.yaml --fly --out out/harbour --export out/harbour/survey.gpx
name: harbour-survey
scenario: harbour-scenario.yaml
planner: improved-ft-astar
start: {latlon: [50.7800989, -1.0994187, 12], bearing_deg: 60}   # lat, lon (deg), depth (m); compass bearing
no_go:
  - {type: polygon, geojson: wreck-no-go.geojson, where: {restriction: no-go}}   # the whole water column
legs:
  - {type: goto, name: approach, latlon: [50.7802787, -1.0989366, 15]}
  - type: survey
    name: lawnmower
    polygon_latlon: [[50.7805393, -1.0988657], [50.7806292, -1.0965971], [50.781618, -1.0964552], [50.7815731, -1.0987239]]
    depth_m: 15
    line_spacing_m: 30          # wider than two turning radii: plain Dubins U-turns
    line_heading_deg: auto      # the direction that needs the fewest lines
    turn: dubins
    blocked: detour             # plan around the no-go zone and rejoin the line
    speed_m_s: 1.2
  - {type: goto, name: to station, latlon: [50.7818967, -1.0960157, 15]}
  - {type: loiter, name: station, duration_s: 120}
  - {type: goto, name: home, latlon: [50.7801348, -1.099362, 12]}
  - {type: surface, name: surface}
