# a misspelt name in priority (so the real one is missing from it)
# expect: 26:28: priority.1: 'target_folowing' is not a declared behavior (did you mean 'target_following'?)
# (the behavior it stands for is not said again to be missing from priority: one slip, one error)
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
priority: [wall_avoidance, target_folowing, target_recovery]
tasks:
  - name: learn_yaw
    learn: [target_following.yaw]
    until: [{converged: target_following.yaw}]
    timeout: 150
