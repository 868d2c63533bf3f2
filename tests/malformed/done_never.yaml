# a task ending when a behavior is done: one that never finishes, one that loops, one the
# task does not run, one that is not declared
# expect: 26:16: tasks.0.until.0.done: 'wander' is a stroll behavior: it is never done (transit, navigation are)
# expect: 27:16: tasks.0.until.1.done: 'patrol' loops over its way-points: it is never done
# expect: 31:16: tasks.1.until.0.done: 'go_home' does not run in this task: it is never done
# expect: 32:16: tasks.1.until.1.done: 'go_hom' is not a declared behavior (did you mean 'go_home'?)
name: done_never
vehicle: uris
world:
  tank: {shape: cylinder, diameter: 4.5, depth: 1.2}
  hold_depth: 0.6
  vehicle: {position: [-1.2, 0.0, 0.6]}
  target: {position: [0.4, 0.0, 0.6]}
behaviors:
  wall_avoidance: {type: repulsion}
  go_home: {type: transit, goal: [0.0, 0.0, 0.6]}
  patrol:
    type: navigation
    waypoints: [[1.0, 0.0, 0.6], [-1.0, 0.0, 0.6]]
    loop: true
  wander: {type: stroll}
priority: [wall_avoidance, go_home, patrol, wander]
tasks:
  - name: roam
    until:
      - {done: wander}
      - {done: patrol}
  - name: home
    behaviors: [wall_avoidance, patrol]
    until:
      - {done: go_home}
      - {done: go_hom}
    timeout: 60
