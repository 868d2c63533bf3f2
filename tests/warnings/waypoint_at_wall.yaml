# a way-point 0.25 m from the wall: within its 0.2 m tolerance the hull is at best 0.275 m
# from the wall, where the repulsion is 79% active (uris_tour with it: 0 of 4 tours done)
# warn: 17:9: behaviors.tour.waypoints.1: way-point 1 is 0.25 m from the wall: within 0.2 m of it the hull is at best 0.275 m from the wall, where 'wall_avoidance' (of higher priority) is 79% active
name: waypoint_at_wall
vehicle: uris
world:
  tank: {shape: cylinder, diameter: 4.5, depth: 1.2}
  hold_depth: 0.6
  vehicle: {position: [-1.2, 0.0, 0.6]}
  target: {position: [0.4, 0.0, 0.6]}
behaviors:
  wall_avoidance: {type: repulsion, safety_distance: 0.2, influence_distance: 0.55}
  tour:
    type: navigation
    waypoints:
      - [0.0, -1.3, 0.6]
      - [0.0, 2.0, 0.6]
    tolerance: 0.2
    loop: false
priority: [wall_avoidance, tour]
tasks:
  - name: tour
    until: [{done: tour}]
    timeout: 300
