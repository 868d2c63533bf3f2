# URIS in a box with a repulsion that reads the position only: it slides into corners
# warn: 11:48: behaviors.wall_avoidance.lookahead: 0 in a box, with a vehicle that cannot push sideways ('uris' controls no sway)
name: lookahead_box
vehicle: uris
world:
  tank: {shape: box, length: 4.0, width: 3.0, depth: 1.2}
  hold_depth: 0.6
  vehicle: {position: [0.0, 0.0, 0.6]}
  target: {position: [1.0, 0.0, 0.6]}
behaviors:
  wall_avoidance: {type: repulsion, lookahead: 0}
  wander: {type: stroll, speed: 1.0}
priority: [wall_avoidance, wander]
tasks:
  - {name: wander, until: [{duration: 20}]}
