# an `all` of one condition is that condition: most likely a part was left out
# expect: 17:14: tasks.0.until.0.all: must have at least 2 items (got 1)
name: all_one
vehicle: uris
world:
  tank: {shape: cylinder, diameter: 4.5, depth: 1.2}
  hold_depth: 0.6
  vehicle: {position: [-1.2, 0.0, 0.6]}
  target: {position: [0.4, 0.0, 0.6]}
behaviors:
  wall_avoidance: {type: repulsion}
  wander: {type: stroll}
priority: [wall_avoidance, wander]
tasks:
  - name: roam
    until:
      - all: [{duration: 5}]
    timeout: 60
