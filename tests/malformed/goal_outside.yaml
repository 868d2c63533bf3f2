# points a guided behavior steers to that the vehicle cannot reach: outside the tank, or
# nearer the wall than its hull lets its center come (URIS: 0.175 m), less the tolerance
# expect: 13:29: behaviors.go.goal: the goal [3, 0, 0.6] is out of the vehicle's reach: it is 3 m from the tank axis, farther than 2.225 m (its hull keeps its center 0.175 m from the tank's sides, less the tolerance 0.15 m)
# expect: 17:34: behaviors.tour.waypoints.1: way-point 1 [0, 2.2, 0.6] is out of the vehicle's reach: it is 2.2 m from the tank axis, farther than 2.175 m (its hull keeps its center 0.175 m from the tank's sides, less the tolerance 0.1 m)
# expect: 20:15: behaviors.hold.position: the position to hold [0, 0, 1.1] is out of the vehicle's reach: its depth 1.1 m is more than 1.025 m (its hull keeps its center 0.175 m from the tank's sides)
name: goal_outside
vehicle: uris
world:
  tank: {shape: cylinder, diameter: 4.5, depth: 1.2}
  vehicle: {position: [-1.2, 0.0, 0.6]}
  target: {position: [0.4, 0.0, 0.6]}
behaviors:
  go: {type: transit, goal: [3.0, 0.0, 0.6], tolerance: 0.15}
  tour:
    type: navigation
    tolerance: 0.1
    waypoints: [[2.0, 0.0, 0.6], [0.0, 2.2, 0.6]]
  hold:
    type: hover
    position: [0.0, 0.0, 1.1]
priority: [go, tour, hold]
tasks:
  - name: go
    until: [{done: go}]
    timeout: 60
