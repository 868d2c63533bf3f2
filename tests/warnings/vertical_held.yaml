# a vertical repulsion under world.hold_depth, the held depth within its reach of the surface:
# its push does nothing, its activation holds back the behaviors below it everywhere
# warn: 12:85: behaviors.wall.vertical: world.hold_depth keeps the vehicle at 0.6 m whatever z says: its push off the surface and the floor does nothing, and at that depth, 0.425 m from the nearer of them, within influence_distance 0.55, its activation stays at 0.36: the behaviors below it are held back by that much all over the tank
name: vertical_held
vehicle: uris
world:
  tank: {shape: cylinder, diameter: 4.5, depth: 1.2}
  hold_depth: 0.6
  vehicle: {position: [0.0, 0.0, 0.6], yaw_deg: 0.0}
  target: {position: [-1.5, 0.0, 0.6]}
behaviors:
  wall: {type: repulsion, safety_distance: 0.2, influence_distance: 0.55, vertical: true}
  go: {type: transit, goal: [1.5, 0.0, 0.6], tolerance: 0.15}
priority: [wall, go]
tasks:
  - name: go
    until: [{done: go}]
    timeout: 40
