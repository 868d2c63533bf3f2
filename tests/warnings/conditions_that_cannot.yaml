# a task meant to end on a collision, whose default abort (a collision) comes first; an
# abort on a wall distance no point of the 4.5 m tank reaches (it holds at the start)
# warn: 19:25: tasks.0.until.0.collision: the task's abort conditions hold at the same step (a collision, its default) and come first: it aborts, never succeeds on it (give it 'abort: []')
# warn: 23:35: tasks.1.abort.0.wall_distance_below: holds at every step: the hull is never 3 m from the wall (at most 2.075 m, at the tank's center)
name: conditions_that_cannot
vehicle: uris
world:
  tank: {shape: cylinder, diameter: 4.5, depth: 1.2}
  hold_depth: 0.6
  vehicle: {position: [1.0, 0.0, 0.6], yaw_deg: 0.0}
  target: {position: [-1.5, 0.0, 0.6]}
  teleoperation:
    - {at: 0, duration: 100, action: {x: 1.0}}
behaviors:
  op: {type: teleoperation}
priority: [op]
tasks:
  - name: hit_it
    until: [{collision: true}]
    timeout: 30
  - name: after
    until: [{duration: 3}]
    abort: [{wall_distance_below: 3}]
