# a transit goal at another depth than the one the depth hold keeps the vehicle at
# warn: 14:11: behaviors.go.goal: the goal is at a depth of 0.3 m, and world.hold_depth keeps the vehicle at 0.6 m: it never comes within 0.2 m of it
name: goal_depth
vehicle: uris
world:
  tank: {shape: cylinder, diameter: 4.5, depth: 1.2}
  hold_depth: 0.6
  vehicle: {position: [-1.2, 0.0, 0.6]}
  target: {position: [0.4, 0.0, 0.6]}
behaviors:
  wall_avoidance: {type: repulsion}
  go:
    type: transit
    goal: [0.5, -0.5, 0.3]
priority: [wall_avoidance, go]
tasks:
  - name: go
    until: [{duration: 30}]
