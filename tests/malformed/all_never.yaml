# an `all` condition holds only when every part does: one part that can never hold (longer
# than the timeout, a behavior that is never done) and it never holds
# expect: 21:27: tasks.0.until.0.all.1.target_seen: needs 400 steps (120 s at 0.3 s a step), more than the task's timeout of 60 s: it can never hold
# expect: 22:20: tasks.0.until.0.all.2.done: 'wander' is a stroll behavior: it is never done (transit, navigation are)
name: all_never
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
      - all:
          - {duration: 10}
          - {target_seen: 400}
          - {done: wander}
    timeout: 60
