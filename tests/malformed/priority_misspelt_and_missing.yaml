# a misspelt name in priority and another behavior left out of it: only the one the
# misspelling stands for is taken as said; the other is missing from priority (once, at
# its declaration, not again where a task names it)
# expect: 28:28: priority.1: 'target_folowing' is not a declared behavior (did you mean 'target_following'?)
# expect: 27:20: behaviors.target_recovery: behavior 'target_recovery' is not in priority: add it
name: m
vehicle: uris
world:
  tank: {shape: cylinder, diameter: 4.5, depth: 1.2}
  hold_depth: 0.6
  vehicle: {position: [-1.2, 0.0, 0.6]}
  target: {position: [0.4, 0.0, 0.6]}
behaviors:
  wall_avoidance: {type: repulsion}
  target_following:
    type: sonql
    dofs:
      yaw:
        state: [f_y, df_y]
        reward:
          regions:
            - {variable: f_y, interval: [-0.2, 0.2], reward: 1}
        sonql:
          alpha: 0.1
          gamma: 0.9
          epsilon: 0.3
  target_recovery: {type: recovery, complement_of: target_following}
priority: [wall_avoidance, target_folowing]
tasks:
  - name: learn_yaw
    behaviors: [target_following, target_recovery]
    learn: [target_following.yaw]
    until: [{converged: target_following.yaw}]
    timeout: 150
